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
    As accurate as the statistics allow: pair lags in the window by sorted search (a
    coarse FFT stage first when the window is wide), a matched-filter histogram with a
    drift scan, then a gated least-squares fit of lag and drift; the significance comes
    from the unfolded background with a look-elsewhere correction, and a peak below
    ``min_significance`` is reported as "no significant peak" (``ok = False``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from .correlation import circular_correlation, pair_lags, wrap_lag_bins

ESTIMATORS = ("fft", "fft-emulated", "best")
DEFAULT_FFT_BINS = 2**27


@dataclass
class LagEstimate:
    """Peak of one cross-correlation.

    Attributes
    ----------
    lag_ps : float
        Estimated lag remote - local [ps] (nan when ``ok`` is False).
    ok : bool
        A peak was found (``best``: significant).
    snr : float
        (max - mean) / std of the correlation (``fft``-style), or the matched-filter SNR.
    significance : float
        Gaussian-equivalent significance of the peak against the background [sigma].
    lag_std_ps : float
        1-sigma uncertainty of ``lag_ps`` [ps] (``best``; nan otherwise).
    drift : float
        Fitted relative frequency error (``best``; 0 otherwise).
    n_signal : float
        Estimated number of coincidences in the peak.
    """

    lag_ps: float
    ok: bool = True
    snr: float = float("nan")
    significance: float = float("nan")
    lag_std_ps: float = float("nan")
    drift: float = 0.0
    n_signal: float = float("nan")
    extra: dict = field(default_factory=dict)


def _check_streams(local_ps, remote_ps):
    for name, s in (("local", local_ps), ("remote", remote_ps)):
        if s.size == 0:
            raise ValueError(f"{name} stream is empty; an estimate needs detections on both sides")
        if s.size > 1 and np.any(np.diff(s) < 0):
            raise ValueError(f"{name} stream is not sorted in time; timestamps must be non-decreasing")


def fft(local_ps, remote_ps, *, resolution_ps=50, lag_window_ps=None, acquisition_s=None, rng=None,
        n_bins=DEFAULT_FFT_BINS, workers=None):
    """The paper's circular-FFT estimator (see module docstring); ``lag_window_ps`` is unused."""
    _check_streams(local_ps, remote_ps)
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
    _check_streams(local_ps, remote_ps)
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


def _coarse_window(local_ps, remote_ps, lo, hi, n_bins=2**22):
    """For a wide window: a coarse circular FFT locates the peak to one coarse bin."""
    span = hi - lo
    bin_ps = max(1, int(math.ceil(2 * span / n_bins)))
    c = circular_correlation(local_ps, remote_ps, bin_ps, n_bins)
    k = wrap_lag_bins(np.arange(n_bins), n_bins) * bin_ps
    inside = (k >= lo - bin_ps) & (k <= hi + bin_ps)
    idx = np.flatnonzero(inside)
    best = idx[np.argmax(c[idx])]
    centre = float(k[best])
    return centre - 3 * bin_ps, centre + 3 * bin_ps, n_bins / (2 * span / bin_ps)


def best(local_ps, remote_ps, *, resolution_ps=50, lag_window_ps=(-2_000_000, 2_000_000),
         acquisition_s=None, rng=None, jitter_fwhm_ps=100.0, max_drift=1e-9,
         min_significance=3.0, max_window_pairs=5_000_000):
    """Accurate lag and drift estimate with a significance (see module docstring).

    Parameters
    ----------
    jitter_fwhm_ps : float
        Expected per-detection jitter FWHM [ps]; sets the matched filter and the gate.
    max_drift : float
        Largest |relative frequency error| to scan for.
    min_significance : float
        Below this (Gaussian sigma, after the look-elsewhere correction) the result is
        "no significant peak".
    """
    _check_streams(local_ps, remote_ps)
    res = float(resolution_ps)
    lo, hi = (float(x) for x in lag_window_ps)
    t0 = float(min(local_ps[0], remote_ps[0]))
    T = float(max(local_ps[-1], remote_ps[-1]) - t0) if acquisition_s is None else acquisition_s * 1e12
    T = max(T, 1.0)
    n_a, n_b = local_ps.size, remote_ps.size
    density = n_a * n_b / T  # background pairs per ps of lag
    trials_factor = 1.0
    if density * (hi - lo) > max_window_pairs:
        lo, hi, trials_factor = _coarse_window(local_ps, remote_ps, lo, hi)
    lags, rid = pair_lags(local_ps, remote_ps, int(math.floor(lo)), int(math.ceil(hi)))
    if lags.size == 0:
        return LagEstimate(float("nan"), False, 0.0, 0.0, extra={"reason": "no pairs in window"})
    t_rel = (remote_ps[rid] - t0).astype(float)
    sigma = math.sqrt(2 * (jitter_fwhm_ps / 2.3548) ** 2 + 2 * res**2 / 12)
    # drift scan: steps small enough that the smear between steps stays below sigma
    smear_max = max_drift * T
    n_drift = 1 + 2 * int(math.ceil(smear_max / sigma)) if smear_max > 0.5 * sigma else 1
    drifts = np.linspace(-max_drift, max_drift, n_drift) if n_drift > 1 else np.array([0.0])
    bw = max(res, sigma)
    edges_lo = math.floor(lo / bw) * bw
    nbins = int(math.ceil((hi - edges_lo) / bw)) + 2
    best_score, best_y, best_k = -np.inf, 0.0, 0
    half = max(1, int(round(1.5 * sigma / bw)))
    kernel = np.ones(2 * half + 1)
    for y in drifts:
        corrected = lags - y * t_rel
        h = np.bincount(((corrected - edges_lo) // bw).astype(np.int64).clip(0, nbins - 1), minlength=nbins)
        f = np.convolve(h, kernel, mode="same")
        k = int(np.argmax(f))
        if f[k] > best_score:
            best_score, best_y, best_k = float(f[k]), float(y), k
    centre = edges_lo + (best_k + 0.5) * bw
    y = best_y
    gate = max(3.0 * sigma, res)
    est = centre
    for _ in range(6):  # gated least squares of lag = tau0 + y t
        corrected = lags - y * t_rel
        sel = np.abs(corrected - est) <= gate
        if sel.sum() < 3:
            break
        tt, ll = t_rel[sel], lags[sel].astype(float)
        if n_drift > 1 and sel.sum() >= 6 and np.ptp(tt) > 0:
            A = np.vstack([np.ones_like(tt), tt - tt.mean()]).T
            coef, *_ = np.linalg.lstsq(A, ll, rcond=None)
            y_new = float(np.clip(coef[1], -2 * max_drift, 2 * max_drift))
            y = y_new
            est = float(np.mean(ll - y * tt))
        else:
            est = float(np.mean(ll - y * tt))
    corrected = lags - y * t_rel
    sel = np.abs(corrected - est) <= gate
    n_gate = int(sel.sum())
    mu = density * 2 * gate
    n_sig = max(n_gate - mu, 0.0)
    # significance: Poisson tail of the gate count, corrected for the places looked at
    looks = max(1.0, (hi - lo) / (2 * gate)) * len(drifts) * trials_factor
    p_local = float(stats.poisson.sf(n_gate - 1, mu)) if n_gate > 0 else 1.0
    p_global = -math.expm1(looks * math.log1p(-min(p_local, 1 - 1e-16))) if p_local > 0 else 0.0
    z = float(stats.norm.isf(p_global)) if p_global > 0 else float(stats.norm.isf(1e-300))
    resid = corrected[sel] - est
    spread = float(np.std(resid)) if n_gate > 1 else sigma
    lag_std = max(spread, 0.3 * res) / math.sqrt(max(n_sig, 1.0))
    snr = (n_gate - mu) / math.sqrt(max(mu, 1e-12))
    ok = z >= min_significance
    return LagEstimate(est if ok else float("nan"), ok, snr, z, lag_std if ok else float("nan"),
                       y if n_drift > 1 else 0.0, n_sig,
                       extra={} if ok else {"reason": "no significant peak"})


_DISPATCH = {"fft": fft, "fft-emulated": fft_emulated, "best": best}


def get_estimator(name: str):
    """The estimator function called ``name``; the error lists the valid names."""
    try:
        return _DISPATCH[name]
    except KeyError:
        raise ValueError(f"estimator = {name!r} is not known; allowed are {', '.join(ESTIMATORS)}") from None


@dataclass
class OffsetEstimate:
    """Two-way result: offset delta = (tau_AB - tau_BA)/2 and round trip tau_AB + tau_BA [ps]."""

    offset_ps: float
    round_trip_ps: float
    ok: bool
    ab: LagEstimate
    ba: LagEstimate

    @property
    def offset_std_ps(self):
        return 0.5 * math.hypot(self.ab.lag_std_ps, self.ba.lag_std_ps)

    @property
    def drift(self):
        # Alice-born lags grow with +y t, Bob-born lags with -y t (Bob's clock fast by y)
        return 0.5 * (self.ab.drift - self.ba.drift)


def two_way_offset(alice_local, alice_remote, bob_local, bob_remote, method="best",
                   lag_window_ps=(-2_000_000, 2_000_000), rng=None, **options) -> OffsetEstimate:
    """Estimate the clock offset from the four streams of a two-way acquisition.

    tau_AB is the peak of Alice-local vs Bob-remote, tau_BA of Bob-local vs Alice-remote.
    """
    f = get_estimator(method)
    rng = np.random.default_rng(rng)
    ab = f(alice_local, bob_remote, lag_window_ps=lag_window_ps, rng=rng, **options)
    ba = f(bob_local, alice_remote, lag_window_ps=lag_window_ps, rng=rng, **options)
    return OffsetEstimate(0.5 * (ab.lag_ps - ba.lag_ps), ab.lag_ps + ba.lag_ps, ab.ok and ba.ok, ab, ba)
