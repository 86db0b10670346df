"""Estimators of the cross-correlation peak lag, and the two-way clock offset.

Sibling functions with one signature ``f(local_ps, remote_ps, *, resolution_ps,
lag_window_ps, acquisition_s, rng, **options) -> LagEstimate``:

``fft``
    The paper's method: circular FFT cross-correlation of the streams binned at the
    resolution over ``n_bins`` (2^27 by default, so 250 ms folds modulo ~6.7 ms),
    argmax over the whole correlation, SNR = (max - mean) / std, lag at the bin.
``fft_emulated``
    Statistically the same as ``fft`` without the 2^27-point transform: the bins inside
    the lag window are counted exactly from the pair lags, the folded background of the
    far lags is added as Poisson noise, and the maximum of the remaining ~n_bins
    background bins is drawn from its exact order-statistic distribution.
``best``
    As accurate as the statistics allow (module :mod:`qcsnet.best`): pair lags in the
    window by sorted search, a matched filter with a drift scan, a gated least-squares
    fit, and a significance from the unfolded background; "no significant peak"
    (``ok = False``) below ``min_significance``. With a round-trip prior,
    :func:`two_way_offset` searches both directions jointly.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from .best import best, best_two_way
from .correlation import circular_correlation, pair_lags, wrap_lag_bins
from .estimates import LagEstimate, OffsetEstimate, check_streams

ESTIMATORS = ("fft", "fft-emulated", "best")
DEFAULT_FFT_BINS = 2**27


def fft(local_ps, remote_ps, *, resolution_ps=50, lag_window_ps=None, acquisition_s=None, rng=None,
        n_bins=DEFAULT_FFT_BINS, workers=None):
    """The paper's circular-FFT estimator (see module docstring); ``lag_window_ps`` is unused."""
    check_streams(local_ps, remote_ps)
    c = circular_correlation(local_ps, remote_ps, resolution_ps, n_bins, workers=workers)
    k = int(np.argmax(c))
    mx = float(c[k])
    mean = float(c.mean())
    std = float(c.std())
    lag = float(wrap_lag_bins(k, n_bins)) * resolution_ps
    return LagEstimate(lag, True, (mx - mean) / std, float("nan"), extra={"n_bins": n_bins})


def fft_emulated(local_ps, remote_ps, *, resolution_ps=50, lag_window_ps=(-2_000_000, 2_000_000),
                 acquisition_s=None, rng=None, n_bins=DEFAULT_FFT_BINS, workers=None):
    """A fast statistical twin of :func:`fft` (see module docstring).

    Notes
    -----
    The circular correlation at lag k counts every pair whose binned lag is k modulo
    ``n_bins``. Inside the window those counts are computed exactly; pairs farther apart
    are uncorrelated and land uniformly, so each bin receives Poisson(lambda_far) more with
    lambda_far = (N_a N_b - n_window) / n_bins. Outside the window each of the M remaining
    bins is Poisson(lambda), lambda = N_a N_b / n_bins, and their maximum has the CDF
    F(m)^M. The mean of the correlation is exactly N_a N_b / n_bins.
    """
    check_streams(local_ps, remote_ps)
    rng = np.random.default_rng(rng)
    res = int(resolution_ps)
    lo, hi = lag_window_ps
    lo_b, hi_b = int(math.floor(lo / res)) - 1, int(math.ceil(hi / res)) + 1
    if hi_b - lo_b >= n_bins:
        raise ValueError("lag_window_ps is wider than the FFT window; use fft")
    # binned lag of a pair = floor(b / res) - floor(a / res), as the FFT bins it
    lag_bins = _binned_lags(local_ps, remote_ps, res, lo_b, hi_b)
    width = hi_b - lo_b + 1
    h = np.bincount(lag_bins - lo_b, minlength=width).astype(float)
    n_a, n_b = local_ps.size, remote_ps.size
    total = float(n_a) * float(n_b)
    lam = total / n_bins
    lam_far = max(total - h.sum(), 0.0) / n_bins
    window = h + rng.poisson(lam_far, width)
    m_out = n_bins - width
    u = rng.uniform()
    # max of m_out iid Poisson(lam): smallest m with F(m) >= u^(1/m_out)
    target = math.exp(math.log(u) / m_out) if u > 0 else 0.0
    max_out = float(stats.poisson.ppf(target, lam)) if lam > 0 else 0.0
    kw = int(np.argmax(window))
    if window[kw] >= max_out:
        mx, lag = float(window[kw]), float((kw + lo_b) * res)
    else:
        # the peak is a background bin somewhere in the folded window
        mx = max_out
        lag = float(wrap_lag_bins(rng.integers(n_bins), n_bins)) * res
        while lo_b * res <= lag <= hi_b * res:
            lag = float(wrap_lag_bins(rng.integers(n_bins), n_bins)) * res
    var = lam + float(np.sum((window - lam) ** 2) - width * lam) / n_bins
    return LagEstimate(lag, True, (mx - lam) / math.sqrt(max(var, 1e-12)), float("nan"),
                       extra={"n_bins": n_bins})


def _binned_lags(local_ps, remote_ps, res, lo_b, hi_b):
    """floor(b/res) - floor(a/res) for all pairs with that value in [lo_b, hi_b]."""
    a = np.asarray(local_ps) // res
    b = np.asarray(remote_ps) // res
    lags, _ = pair_lags(a, b, lo_b, hi_b)
    return lags


_DISPATCH = {"fft": fft, "fft-emulated": fft_emulated, "best": best}


def get_estimator(name: str):
    """The estimator function called ``name``; the error lists the valid names."""
    try:
        return _DISPATCH[name]
    except KeyError:
        raise ValueError(f"estimator = {name!r} is not known; allowed are {', '.join(ESTIMATORS)}") from None


def two_way_offset(alice_local, alice_remote, bob_local, bob_remote, method="best",
                   lag_window_ps=(-2_000_000, 2_000_000), rng=None, round_trip_ps=None,
                   round_trip_tol_ps=None, **options) -> OffsetEstimate:
    """Estimate the clock offset from the four streams of a two-way acquisition.

    tau_AB is the peak of Alice-local vs Bob-remote, tau_BA of Bob-local vs Alice-remote.
    With ``method="best"`` and a round-trip prior (``round_trip_ps`` known to within
    ``round_trip_tol_ps``, both [ps]), both directions are searched jointly
    (:func:`qcsnet.best.best_two_way`); otherwise each direction on its own.
    """
    f = get_estimator(method)
    rng = np.random.default_rng(rng)
    if method == "best" and round_trip_ps is not None and round_trip_tol_ps is not None \
            and math.isfinite(round_trip_tol_ps):
        return best_two_way(alice_local, alice_remote, bob_local, bob_remote, round_trip_ps=round_trip_ps,
                            round_trip_tol_ps=round_trip_tol_ps, lag_window_ps=lag_window_ps, **options)
    ab = f(alice_local, bob_remote, lag_window_ps=lag_window_ps, rng=rng, **options)
    ba = f(bob_local, alice_remote, lag_window_ps=lag_window_ps, rng=rng, **options)
    return OffsetEstimate(0.5 * (ab.lag_ps - ba.lag_ps), ab.lag_ps + ba.lag_ps, ab.ok and ba.ok, ab, ba)

