"""The matched-filter estimator (CLI name ``matched-filter``, alias ``best``): a peak
search at the statistical limit, in three stages.

1. **Window** (:func:`window_lags`): every pair lag remote - local inside the prior
   window by sorted search; a coarse circular FFT first narrows a window too wide to
   enumerate.
2. **Detect** (:func:`detect`): a histogram at max(resolution, sigma), a boxcar matched
   filter of +-1.5 sigma, and a scan over the relative frequency error (drift) when
   ``max_drift * T`` exceeds the peak width.
3. **Refine** (:func:`refine`): a gated least-squares fit of lag (and drift) within
   +-3 sigma of the peak, and its significance against the unfolded background with a
   look-elsewhere correction (:func:`significance`).

A peak is a detection when its significance reaches ``min_significance`` (3 sigma) **and**
its gate holds at least ``min_coincidences`` (:data:`MIN_COINCIDENCES`, 5) counts. The
significance alone would call 3 coincidences in a nearly empty background a detection at
7 sigma, however they arose (a stream against a copy of itself, a few events on a regular
grid): with so few counts the verdict rests on the tail of the background model alone,
and the peak's width, hence the lag's uncertainty, cannot be measured. With the paper's
hardware the significance already needs 6 to 13 counts (tests/photon/test_matched_filter.py),
so the floor binds only on nearly background-free streams.

:func:`matched_filter` runs the stages on one direction. :func:`matched_filter_two_way` searches both
directions at once when the round trip is known to within ``round_trip_tol_ps`` (from
the orbit, or co-located static hardware): tau_AB = RT/2 + delta and
tau_BA = RT/2 - delta, so both peaks map to the same offset delta and their counts add,
which roughly halves the link budget a detection needs (+3 dB). Each direction is then
refined on its own, so the offset stays (tau_AB - tau_BA) / 2.

Here sigma is the spread of one pair's lag (:func:`~qcsnet.photon.acquisition.lag_sigma_ps`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from qcsnet.bounds import check_number
from qcsnet.budget import check_allocation
from qcsnet.errors import InputError
from qcsnet.photon.acquisition import lag_sigma_ps
from qcsnet.photon.correlation import (
    BYTES_PER_HIST_BIN,
    DEFAULT_LAG_WINDOW_PS,
    check_lag_search,
    check_stamp_range,
    circular_correlation,
    pair_lags,
    wrap_lag_bins,
)
from qcsnet.photon.results import MAX_SIGNIFICANCE, P_VALUE_FLOOR, LagEstimate, OffsetEstimate, check_streams

ROUND_TRIP_TOL_PS = 1000.0  # default round-trip prior of the joint search: +-1 ns (orbit determination)
MIN_SIGNIFICANCE = 3.0  # a peak below this (Gaussian sigma, after the look-elsewhere correction) is "no peak"
MIN_COINCIDENCES = 5  # ... and so is a peak whose +-3 sigma gate holds fewer counts (module docstring)
MAX_SHIFT_BINS = 10_000  # round-trip errors (one histogram bin each way) the joint search may scan
LOG_P_SMALL = -30.0  # below this log p-value, 1 - (1 - p)^looks = looks * p to 1e-13 (computed in logs)
MAX_WINDOW_PAIRS = 5_000_000  # pair lags enumerated at most; a wider window is narrowed by a coarse FFT first
COARSE_FFT_BINS = 2**23  # bins of the coarse FFT's circular period (_coarse_window; ~200 MB of transforms)


@dataclass
class WindowLags:
    """Pair lags of one direction inside the search window."""

    lags_ps: np.ndarray  # remote - local [ps], int64
    time_ps: np.ndarray  # remote detection time since the start [ps], float
    lo_ps: float
    hi_ps: float
    density_per_ps: float  # background pairs per ps of lag
    trials_factor: float  # extra look-elsewhere factor from the coarse stage


def _coarse_window(local_ps, remote_ps, lo, hi, min_bin_ps=1.0, n_bins=COARSE_FFT_BINS):
    """For a wide window: a coarse circular FFT locates the peak to one coarse bin.

    The bins are at least ``min_bin_ps`` wide (the peak's spread: a narrower bin splits the
    peak's counts) and ``n_bins`` of them make the circular period P, at least twice the
    window. Every pair of the streams folds into some bin modulo P, so the background per
    bin is n_local n_remote / n_bins: a period much longer than the window keeps it near the
    window's own (a period of twice the window would fold a 0.25 s acquisition's every lag
    onto it and bury the peak under a bright sky). A window beyond the circular lags' +-P/2
    (a pass's lags sit at the light time, milliseconds) is correlated with the remote stamps
    moved back by its centre."""
    span = hi - lo
    bin_ps = max(1, int(math.ceil(2 * span / n_bins)), int(round(min_bin_ps)))
    reach = (n_bins // 2) * bin_ps
    shift = 0 if -reach <= lo - bin_ps and hi + bin_ps <= reach else int(round(0.5 * (lo + hi)))
    c = circular_correlation(local_ps, remote_ps - shift if shift else remote_ps, bin_ps, n_bins)
    k = wrap_lag_bins(np.arange(n_bins), n_bins) * bin_ps + shift
    idx = np.flatnonzero((k >= lo - bin_ps) & (k <= hi + bin_ps))
    centre = float(k[idx[np.argmax(c[idx])]])
    return centre - 3 * bin_ps, centre + 3 * bin_ps, idx.size / 6.0


def window_lags(local_ps, remote_ps, lag_window_ps, acquisition_s=None, max_window_pairs=MAX_WINDOW_PAIRS,
                sigma_ps=1.0):
    """Stage 1: pair lags in the window (narrowed by a coarse FFT, in bins of at least
    ``sigma_ps``, the pair lag's spread [ps], when too wide)."""
    lo, hi = (float(x) for x in lag_window_ps)
    t0 = min(local_ps[0], remote_ps[0])  # differences in int64 first (exact), then float
    T = float(max(local_ps[-1], remote_ps[-1]) - t0) if acquisition_s is None else acquisition_s * 1e12
    density = local_ps.size * remote_ps.size / max(T, 1.0)
    factor = 1.0
    if density * (hi - lo) > max_window_pairs:
        lo, hi, factor = _coarse_window(local_ps, remote_ps, lo, hi, sigma_ps)
    lags, rid = pair_lags(local_ps, remote_ps, int(math.floor(lo)), int(math.ceil(hi)))
    return WindowLags(lags, (remote_ps[rid] - t0).astype(float), lo, hi, density, factor)


def drift_grid(max_drift, duration_ps, sigma_ps):
    """Drift values to scan: steps small enough that the smear between them stays < sigma."""
    smear = max_drift * duration_ps
    if smear <= 0.5 * sigma_ps:
        return np.zeros(1)
    return np.linspace(-max_drift, max_drift, 1 + 2 * int(math.ceil(smear / sigma_ps)))


def _filtered_histogram(values_ps, edge_ps, bw_ps, nbins, kernel):
    idx = ((values_ps - edge_ps) // bw_ps).astype(np.int64).clip(0, nbins - 1)
    return np.convolve(np.bincount(idx, minlength=nbins), kernel, mode="same")


def _grid(lo_ps, hi_ps, sigma_ps, resolution_ps):
    """Histogram bins (edge, width, count) and the +-1.5 sigma boxcar of the matched filter."""
    bw = max(float(resolution_ps), sigma_ps)
    edge = math.floor(lo_ps / bw) * bw
    nbins = int(math.ceil((hi_ps - edge) / bw)) + 2
    return edge, bw, nbins, np.ones(2 * max(1, int(round(1.5 * sigma_ps / bw))) + 1)


def detect(values_ps, time_ps, lo_ps, hi_ps, sigma_ps, resolution_ps, drifts, progress=None):
    """Stage 2: matched-filter peak of ``values - y t`` over the drift grid.

    Returns (centre_ps, drift, score), the score being the counts in the filter.
    ``progress(done, total)`` is called after each drift value.
    """
    edge, bw, nbins, kernel = _grid(lo_ps, hi_ps, sigma_ps, resolution_ps)
    best = (-np.inf, 0.0, 0)
    for i, y in enumerate(drifts):
        f = _filtered_histogram(values_ps - y * time_ps if y else values_ps, edge, bw, nbins, kernel)
        k = int(np.argmax(f))
        if f[k] > best[0]:
            best = (float(f[k]), float(y), k)
        if progress is not None:
            progress(i + 1, len(drifts))
    score, y, k = best
    return edge + (k + 0.5) * bw, y, score


def detect_joint(values_a, time_a, values_b, time_b, lo_ps, hi_ps, sigma_ps, resolution_ps, drifts, max_shift_ps,
                 progress=None):
    """Stage 2 for two peaks that coincide up to a shift of at most ``max_shift_ps``.

    Maximises f_a(x + s) + f_b(x) over x, the shift s (steps of one bin) and the drift.
    Returns (centre_a_ps, centre_b_ps, drift, score, n_shifts). ``progress(done, total)``
    is called after each drift value.
    """
    edge, bw, nbins, kernel = _grid(lo_ps, hi_ps, sigma_ps, resolution_ps)
    n_shift = int(math.ceil(max_shift_ps / bw)) if max_shift_ps > 0.5 * sigma_ps else 0
    best = (-np.inf, 0.0, 0, 0)
    for i, y in enumerate(drifts):
        fa = _filtered_histogram(values_a - y * time_a if y else values_a, edge, bw, nbins, kernel)
        fb = _filtered_histogram(values_b - y * time_b if y else values_b, edge, bw, nbins, kernel)
        for k in range(-n_shift, n_shift + 1):
            combined = fa[max(k, 0):nbins + min(k, 0)] + fb[max(-k, 0):nbins - max(k, 0)]
            j = int(np.argmax(combined))
            if combined[j] > best[0]:
                best = (float(combined[j]), float(y), j + max(-k, 0), k)
        if progress is not None:
            progress(i + 1, len(drifts))
    score, y, ib, k = best
    return edge + (ib + k + 0.5) * bw, edge + (ib + 0.5) * bw, y, score, 2 * n_shift + 1


def refine(lags_ps, time_ps, centre_ps, drift, gate_ps, fit_drift, max_drift):
    """Stage 3: gated least squares of lag = tau0 + y t around ``centre_ps``.

    Returns (tau0_ps, drift, in_gate mask).
    """
    est, y = float(centre_ps), float(drift)
    for _ in range(6):
        sel = np.abs(lags_ps - y * time_ps - est) <= gate_ps
        n = int(sel.sum())
        if n < 1:
            break
        tt, ll = time_ps[sel], lags_ps[sel].astype(float)
        if fit_drift and n >= 6 and np.ptp(tt) > 0:
            slope = np.polyfit(tt - tt.mean(), ll, 1)[0]
            y = float(np.clip(slope, -2 * max_drift, 2 * max_drift))
        est = float(np.mean(ll - y * tt))
    sel = np.abs(lags_ps - y * time_ps - est) <= gate_ps
    return est, y, sel


def significance(n_gate, mu, looks):
    """Gaussian-equivalent significance of ``n_gate`` counts over a Poisson mean ``mu``,
    corrected for ``looks`` independent places searched [sigma].

    The global p-value is 1 - (1 - p)^looks, p = P(N >= n_gate | mu), computed from
    log p (no underflow to 0 before the correction). It is floored at
    :data:`~qcsnet.photon.results.P_VALUE_FLOOR` (1e-300, near the smallest normal double),
    so the result is at most :data:`~qcsnet.photon.results.MAX_SIGNIFICANCE` (37.05), where
    it is a lower bound; a p-value of 1/2 or more (no excess over the background) gives 0.
    """
    from scipy import stats  # here, not at import: scipy.stats costs every command ~1 s to load

    if n_gate <= 0:
        return 0.0
    log_p = float(stats.poisson.logsf(n_gate - 1, mu))
    if log_p < LOG_P_SMALL:
        log_global = math.log(looks) + log_p
        p_global = math.exp(log_global) if log_global > math.log(P_VALUE_FLOOR) else 0.0
    else:
        p_global = -math.expm1(looks * math.log1p(-min(math.exp(log_p), 1 - 1e-16)))
    if p_global <= P_VALUE_FLOOR:
        return MAX_SIGNIFICANCE
    return min(MAX_SIGNIFICANCE, max(0.0, float(stats.norm.isf(p_global))))


def detection(z, n_gate, min_significance, min_coincidences):
    """(ok, reason): a peak is a detection when its significance ``z`` [sigma] reaches
    ``min_significance`` and its gate holds at least ``min_coincidences`` counts."""
    if z < min_significance:
        return False, "no significant peak"
    if n_gate < min_coincidences:
        return False, (f"only {n_gate} coincidence{'s' if n_gate != 1 else ''} in the peak; a detection needs at "
                       f"least {min_coincidences}")
    return True, ""


def gate_half_width_ps(sigma_ps, resolution_ps):
    """Half-width of the refinement gate: 3 sigma, at least one resolution step [ps]."""
    return max(3.0 * sigma_ps, float(resolution_ps))


def _lag_result(w, est, y, sel, sigma, res, gate, z, ok, fit_drift, reason="no significant peak"):
    n_gate = int(sel.sum())
    mu = w.density_per_ps * 2 * gate
    n_sig = max(n_gate - mu, 0.0)
    resid = w.lags_ps[sel] - y * w.time_ps[sel] - est
    spread = float(np.std(resid)) if n_gate > 1 else sigma
    lag_std = max(spread, 0.3 * res) / math.sqrt(max(n_sig, 1.0))
    tt = w.time_ps[sel].astype(float)
    if fit_drift and n_gate > 2 and np.ptp(tt) > 0:
        # the intercept at t = 0 of a fitted line: var = s^2/n (1 + n tbar^2 / sum (t - tbar)^2)
        # (4x the variance of the mean for times spread evenly over the acquisition)
        lag_std *= math.sqrt(1.0 + n_gate * tt.mean() ** 2 / float(np.sum((tt - tt.mean()) ** 2)))
    snr = (n_gate - mu) / math.sqrt(max(mu, 1e-12))
    return LagEstimate(est if ok else float("nan"), ok, snr, z, lag_std if ok else float("nan"),
                       y if fit_drift else 0.0, n_sig,
                       extra={"gate_counts": n_gate} if ok else {"gate_counts": n_gate, "reason": reason})


def _check_search(lag_window_ps, resolution_ps, jitter_fwhm_ps, max_drift, max_window_pairs, *pairs):
    """Bounds and memory of the search before anything is allocated (Python callers too)."""
    lo, hi = (float(v) for v in lag_window_ps)
    duration = max((float(max(a[-1], b[-1]) - min(a[0], b[0])) for a, b in pairs if a.size and b.size),
                   default=0.0)
    n_local = max((a.size for a, _ in pairs), default=0)
    n_remote = max((b.size for _, b in pairs), default=0)
    check_lag_search(max(0.5 * (hi - lo), 1.0), resolution_ps, jitter_fwhm_ps, max_drift, duration, n_local,
                     n_remote, max_window_pairs)


def matched_filter(local_ps, remote_ps, *, resolution_ps=50, lag_window_ps=DEFAULT_LAG_WINDOW_PS,
         acquisition_s=None, rng=None, jitter_fwhm_ps=100.0, max_drift=1e-9,
         min_significance=MIN_SIGNIFICANCE, max_window_pairs=MAX_WINDOW_PAIRS, sorted_check=True,
         min_coincidences=MIN_COINCIDENCES, progress=None):
    """Accurate lag and drift of one direction, with a significance (module docstring).

    Parameters
    ----------
    jitter_fwhm_ps : float
        Expected per-detection jitter FWHM [ps]; sets the matched filter and the gate.
    max_drift : float
        Largest |relative frequency error| to scan for.
    min_significance : float
        Below this (Gaussian sigma, after the look-elsewhere correction) the result is
        "no significant peak" (``ok`` False, ``lag_ps`` nan).
    sorted_check : bool
        Check that the streams are sorted (False for streams sorted by construction).
    min_coincidences : int
        A peak whose gate holds fewer counts is no detection either (``ok`` False, the
        ``reason`` says so); :data:`MIN_COINCIDENCES`.
    progress : callable, optional
        ``progress(done, total)`` after each drift value of the scan (a progress bar).
    """
    check_number("min_coincidences", min_coincidences, 0, 1e15, integer=True)
    check_streams(local_ps, remote_ps, sorted_check)
    check_stamp_range(local_ps, "local_ps", is_sorted=True)
    check_stamp_range(remote_ps, "remote_ps", is_sorted=True)
    _check_search(lag_window_ps, resolution_ps, jitter_fwhm_ps, max_drift, max_window_pairs,
                  (np.asarray(local_ps), np.asarray(remote_ps)))
    res = float(resolution_ps)
    sigma = lag_sigma_ps(jitter_fwhm_ps, res)
    w = window_lags(local_ps, remote_ps, lag_window_ps, acquisition_s, max_window_pairs, sigma)
    if w.lags_ps.size == 0:
        return LagEstimate(float("nan"), False, 0.0, 0.0, extra={"gate_counts": 0, "reason": "no pairs in window"})
    duration = float(np.ptp(w.time_ps)) if w.time_ps.size > 1 else 0.0
    drifts = drift_grid(max_drift, duration, sigma)
    centre, y, _ = detect(w.lags_ps, w.time_ps, w.lo_ps, w.hi_ps, sigma, res, drifts, progress)
    gate = gate_half_width_ps(sigma, res)
    est, y, sel = refine(w.lags_ps, w.time_ps, centre, y, gate, drifts.size > 1, max_drift)
    looks = max(1.0, (w.hi_ps - w.lo_ps) / (2 * gate)) * drifts.size * w.trials_factor
    n_gate = int(sel.sum())
    z = significance(n_gate, w.density_per_ps * 2 * gate, looks)
    ok, reason = detection(z, n_gate, min_significance, min_coincidences)
    return _lag_result(w, est, y, sel, sigma, res, gate, z, ok, drifts.size > 1, reason)


def check_joint_search(lag_window_ps, round_trip_ps, round_trip_tol_ps, jitter_fwhm_ps, resolution_ps):
    """Bounds of the joint two-way search before anything is allocated.

    The search scans the round-trip error in steps of one histogram bin up to
    ``round_trip_tol_ps`` (at most :data:`MAX_SHIFT_BINS` steps each way), over a histogram
    spanning the lag window, half the round trip and the tolerance (checked against the
    memory budget). All in [ps].

    Raises
    ------
    InputError
        Too many round-trip steps for the bin width max(resolution, sigma).
    MemoryBudgetError
        The histograms would not fit the memory budget.
    """
    sigma = lag_sigma_ps(jitter_fwhm_ps, resolution_ps)
    bw = max(float(resolution_ps), sigma)
    tol = float(round_trip_tol_ps)
    if tol / bw > MAX_SHIFT_BINS:
        raise InputError(f"round_trip_tol_ps = {tol:g} is not allowed with a resolution of "
                         f"{float(resolution_ps):g} ps and a jitter of {float(jitter_fwhm_ps):g} ps FWHM: the joint "
                         f"search scans at most {MAX_SHIFT_BINS} bins of {bw:.3g} ps each way (round_trip_tol_ps <= "
                         f"{MAX_SHIFT_BINS * bw:.3g} ps)")
    lo, hi = (float(v) for v in lag_window_ps)
    half = 0.5 * float(round_trip_ps)
    span = max(hi - half, half - lo) - min(lo - half, half - hi) + 2 * tol
    n_bins = span / bw + 3
    check_allocation(f"the {n_bins:.3g}-bin histograms of the joint two-way search", 2 * BYTES_PER_HIST_BIN * n_bins,
                     "narrow the lag window or the round-trip tolerance")


def matched_filter_two_way(alice_local, alice_remote, bob_local, bob_remote, *, round_trip_ps=0.0,
                 round_trip_tol_ps=ROUND_TRIP_TOL_PS, resolution_ps=50, lag_window_ps=DEFAULT_LAG_WINDOW_PS,
                 acquisition_s=None, rng=None, jitter_fwhm_ps=100.0, max_drift=1e-9,
                 min_significance=MIN_SIGNIFICANCE, max_window_pairs=MAX_WINDOW_PAIRS, sorted_check=True,
                 min_coincidences=MIN_COINCIDENCES, progress=None):
    """Joint two-way search with a round-trip prior RT = ``round_trip_ps`` +- ``round_trip_tol_ps``.

    Both directions' lags are mapped to offset candidates (tau_AB - RT/2 and
    RT/2 - tau_BA), searched together over the round-trip error and the drift, and then
    each direction is refined on its own. ``lag_window_ps`` bounds each lag, as in
    :func:`matched_filter`; a detection needs ``min_coincidences`` counts in the two gates
    together; ``progress`` as in :func:`matched_filter`. Returns an :class:`~qcsnet.photon.results.OffsetEstimate`.
    """
    check_number("min_coincidences", min_coincidences, 0, 1e15, integer=True)
    check_streams(alice_local, bob_remote, sorted_check)
    check_streams(bob_local, alice_remote, sorted_check)
    for name, s in (("alice_local", alice_local), ("alice_remote", alice_remote), ("bob_local", bob_local),
                    ("bob_remote", bob_remote)):
        check_stamp_range(s, name, is_sorted=True)
    _check_search(lag_window_ps, resolution_ps, jitter_fwhm_ps, max_drift, max_window_pairs,
                  (np.asarray(alice_local), np.asarray(bob_remote)), (np.asarray(bob_local), np.asarray(alice_remote)))
    check_joint_search(lag_window_ps, round_trip_ps, round_trip_tol_ps, jitter_fwhm_ps, resolution_ps)
    res = float(resolution_ps)
    sigma = lag_sigma_ps(jitter_fwhm_ps, res)
    gate = gate_half_width_ps(sigma, res)
    ab = window_lags(alice_local, bob_remote, lag_window_ps, acquisition_s, max_window_pairs, sigma)
    ba = window_lags(bob_local, alice_remote, lag_window_ps, acquisition_s, max_window_pairs, sigma)
    half = 0.5 * float(round_trip_ps)
    # offset candidates: delta + y t from each direction
    d_ab = ab.lags_ps - half
    d_ba = half - ba.lags_ps
    lo = min(ab.lo_ps - half, half - ba.hi_ps) - round_trip_tol_ps
    hi = max(ab.hi_ps - half, half - ba.lo_ps) + round_trip_tol_ps
    t_all = np.concatenate([ab.time_ps, ba.time_ps])
    duration = float(np.ptp(t_all)) if t_all.size > 1 else 0.0
    drifts = drift_grid(max_drift, duration, sigma)
    # a round-trip error e puts the AB candidates at delta + e/2 and the BA ones at delta - e/2
    c_ab, c_ba, y, _, n_eps = detect_joint(d_ab, ab.time_ps, d_ba, ba.time_ps, lo, hi, sigma, res, drifts,
                                           round_trip_tol_ps, progress)
    fit = drifts.size > 1
    # AB lags rise with +y t, BA lags with -y t (Bob's clock fast by y)
    est_ab, y_ab, sel_ab = refine(ab.lags_ps, ab.time_ps, half + c_ab, y, gate, fit, max_drift)
    est_ba, y_ba, sel_ba = refine(ba.lags_ps, ba.time_ps, half - c_ba, -y, gate, fit, max_drift)
    n_gate = int(sel_ab.sum() + sel_ba.sum())
    mu = (ab.density_per_ps + ba.density_per_ps) * 2 * gate
    looks = max(1.0, (hi - lo) / (2 * gate)) * n_eps * drifts.size * max(ab.trials_factor, ba.trials_factor)
    z = significance(n_gate, mu, looks)
    ok, reason = detection(z, n_gate, min_significance, min_coincidences)
    if ok and not (sel_ab.any() and sel_ba.any()):
        ok, reason = False, f"no coincidence in the {'Alice-to-Bob' if not sel_ab.any() else 'Bob-to-Alice'} gate"
    r_ab = _lag_result(ab, est_ab, y_ab, sel_ab, sigma, res, gate, z, ok, fit, reason)
    r_ba = _lag_result(ba, est_ba, y_ba, sel_ba, sigma, res, gate, z, ok, fit, reason)
    return OffsetEstimate(0.5 * (r_ab.lag_ps - r_ba.lag_ps), r_ab.lag_ps + r_ba.lag_ps, ok, r_ab, r_ba)
