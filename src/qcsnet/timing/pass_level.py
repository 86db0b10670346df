"""Photon-level time transfer along a real satellite pass: every acquisition window
simulated photon by photon with the motion, light time, Sagnac, relativity and two-way
asymmetry of :mod:`~qcsnet.timing.kinematics` and :mod:`~qcsnet.timing.relativity`, and
the estimator's compensation of them (the paper's "real-time calculation of correlation
functions", its first named limitation).

Per window [t0, t0 + T_a] (coordinate time; Alice = the ground station, Bob = the
satellite):

* the link losses come from the link budget at the window's middle;
* each photon flies for the exact light time, evaluated per photon from a Chebyshev
  polynomial fitted to the light-time solution (error < 1 ps, checked);
* each clock reads its proper time (rates from :mod:`~qcsnet.timing.relativity`) plus its
  own power-law noise and the satellite's offset delta0, so the true offset of a window is
  delta(t_m) = (satellite reading - ground reading) at its middle t_m;
* pairs born at the station give lags tau_AB(t) = d_up(t) + delta(t), pairs born on the
  satellite tau_BA(t) = d_down(t) - delta(t) (Haldar et al., Sec. II, with motion).

Compensation of the streams before correlation, using a predicted ephemeris (the truth
plus an orbit-determination error, default 1 m and 1 mm/s per axis):

``none``
    The paper's static estimator as is: the lags drift by d' T_a (~6 us) in a window.
``linear``
    The predicted delay rate at the middle removed (the paper's "constant velocity"): the
    curvature of the range (~9 ns over 250 ms near closest approach) is left.
``orbit``
    The full predicted delay d_pred(t) - d_pred(t0) and the predicted relativistic rate
    removed; the estimator searches a residual rate (clock noise, ephemeris velocity).

Then delta(t_m) = (tau_AB - tau_BA) / 2 - (d_up - d_down)_pred(t_m) / 2: the two-way
asymmetry is removed with the predicted orbit, and the relativistic drift since the
pass start is reported as its own correction. Windows run on threads, each with its own
spawned seed, so the numbers do not depend on the number of threads.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from qcsnet.budget import check_allocation
from qcsnet.constants import SPEED_OF_LIGHT_M_S
from qcsnet.errors import InputError
from qcsnet.photon.acquisition import AcquisitionSettings
from qcsnet.photon.crb import offset_crb_ps
from qcsnet.photon.estimators import canonical_estimator, get_estimator
from qcsnet.photon.simulation import simulate_streams
from qcsnet.timing.clocks import ClockModel
from qcsnet.timing.kinematics import PerturbedEphemeris, delay_polynomial, light_time_s, sagnac_s, two_way_delays
from qcsnet.timing.noise import simulate_phase
from qcsnet.timing.relativity import proper_time_offset_s, rate_offset

COMPENSATIONS = ("none", "linear", "orbit")
PASS_ESTIMATORS = ("matched-filter", "fft-emulated")
SUCCESS_NS = 1.0  # a window succeeds when |offset error| <= 1 ns (the paper's criterion)
OFFSET_PRIOR_PS = 1.0e6  # the satellite clock's offset is known to within 1 us before the pass (acquisition)
TRACK_BLOCK = 16  # windows tracked from the same earlier estimate, run in parallel (fixed: results do not
# depend on the number of threads)
TRACK_MARGIN_PS = 2_000.0  # tracking prior: +-2 ns around the last estimate, plus 3 sigma of the clocks' free running
SEARCH_STEP_S = 10.0  # coarse step of the pass search [s]
MIN_WINDOW_S, MAX_WINDOW_S = 1e-3, 10.0  # acquisition windows from 1 ms to 10 s
MAX_WINDOWS = 100_000  # windows simulated in one call at most (a 10 min pass at 10 ms is 60,000)
STREAM_BYTES_PER_STAMP = 8 * 8  # a local timestamp (int64) and its working copies (generation, shift, search)


@dataclass(frozen=True)
class PassLink:
    """One satellite and one ground station: their ephemerides, the station's local vertical
    and the link hardware."""

    satellite: object  # state(t) -> (position, velocity), inertial
    station: object  # RotatingStation (state, up)
    hardware: object  # LinkHardware
    j2: bool = False

    def look(self, t_s):
        """Range [m], range rate [m/s] and sine of elevation at times ``t_s`` (instantaneous)."""
        rs, vs = self.satellite.state(t_s)
        rg, vg = self.station.state(t_s)
        d = rs - rg
        rng = np.linalg.norm(d, axis=-1)
        return rng, np.sum(d * (vs - vg), axis=-1) / rng, np.sum(d * self.station.up(t_s), axis=-1) / rng

    def rates_hz(self, t_s):
        """Uplink and downlink detected-pair rates of the link budget [1/s] (0 below the mask)."""
        rng, _, sin_el = self.look(t_s)
        return self.hardware.uplink_rate_hz(rng, sin_el), self.hardware.downlink_rate_hz(rng, sin_el)


def find_pass(link: PassLink, start_s: float, search_s: float, rc_hz: float = 0.0, min_duration_s: float = 0.0):
    """The first pass after ``start_s``: above the mask with uplink rate > ``rc_hz``.

    Returns (aos_s, los_s), refined to 10 ms; a one-line InputError when none within
    ``search_s`` lasts ``min_duration_s``.
    """
    t = start_s + np.arange(0.0, search_s + SEARCH_STEP_S, SEARCH_STEP_S)
    up, _ = link.rates_hz(t)
    on = up > rc_hz
    edges = np.flatnonzero(np.diff(np.concatenate([[False], on, [False]]).astype(np.int8)))
    for a, b in zip(edges[0::2], edges[1::2], strict=True):
        def above(x):
            return float(link.rates_hz(np.array([x]))[0][0]) > rc_hz

        lo = t[a - 1] if a > 0 else t[a]
        aos = _edge(above, lo, t[a]) if a > 0 else t[a]
        los = _edge(lambda x: not above(x), t[b - 1], t[b]) if b < t.size else t[-1]
        if los - aos >= min_duration_s and los > aos:
            return float(aos), float(los)
    raise InputError(f"station is never visible (above the mask with uplink rate > {rc_hz:g} ebits/s for "
                     f"{min_duration_s:g} s) within {search_s / 3600:g} h of the search start")


def _edge(inside, lo, hi, tol=0.01):
    """Bisection for the first time in (lo, hi] where ``inside`` holds (it does at hi)."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if inside(mid) else (mid, hi)
    return hi


@dataclass(frozen=True)
class PassSettings:
    """How a pass is simulated and estimated.

    Parameters
    ----------
    acquisition : AcquisitionSettings
        Source, detectors, dark counts, jitter, resolution and the window length
        ``acquisition_s``; the losses come from the link budget.
    compensation : {"none", "linear", "orbit"}
    ephemeris_error_m, ephemeris_error_m_s : float
        1-sigma orbit-determination error per axis of the predicted ephemeris [m, m/s].
    velocity_error_m_s : tuple, optional
        A deliberate velocity error of the prediction [m/s] (inertial axes), instead of a
        random one.
    estimator : {"matched-filter", "fft-emulated"}
    ground_clock, satellite_clock : ClockModel
    satellite_offset_ps : float
        The satellite clock's offset delta0 at the pass start [ps].
    seed : int
    """

    acquisition: AcquisitionSettings
    compensation: str = "orbit"
    ephemeris_error_m: float = 1.0
    ephemeris_error_m_s: float = 1e-3
    velocity_error_m_s: tuple | None = None
    estimator: str = "matched-filter"
    ground_clock: ClockModel | None = None
    satellite_clock: ClockModel | None = None
    satellite_offset_ps: float = 4.2e5
    seed: int = 0

    def __post_init__(self):
        if self.compensation not in COMPENSATIONS:
            raise InputError(f"compensation = {self.compensation!r} is not known; allowed are "
                             f"{', '.join(COMPENSATIONS)}")
        for name, top in (("ephemeris_error_m", 1e4), ("ephemeris_error_m_s", 10.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 <= v <= top):
                raise InputError(f"{name} = {v!r} is not allowed; it must be in [0, {top:g}] (an orbit "
                                 "determination error, 1 sigma per axis)")
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            raise InputError(f"seed = {self.seed!r} is not allowed; it must be an integer >= 0")
        if not MIN_WINDOW_S <= self.acquisition.acquisition_s <= MAX_WINDOW_S:
            raise InputError(f"acquisition window = {self.acquisition.acquisition_s * 1e3:g} ms is not allowed; it "
                             f"must be in [{MIN_WINDOW_S * 1e3:g}, {MAX_WINDOW_S * 1e3:g}] ms")
        if canonical_estimator(self.estimator) not in PASS_ESTIMATORS:
            raise InputError(f"estimator = {self.estimator!r} is not allowed for a pass; allowed are "
                             f"{', '.join(PASS_ESTIMATORS)}")


COLUMNS = {  # per-window table: name -> unit
    "t_s": "s", "elevation_deg": "deg", "range_km": "km", "range_rate_m_s": "m/s",
    "uplink_loss_db": "dB", "downlink_loss_db": "dB", "up_delay_rate": "1", "down_delay_rate": "1",
    "asymmetry_ns": "ns", "asymmetry_prediction_error_ps": "ps", "curvature_residual_ns": "ns",
    "sagnac_up_ns": "ns", "relativistic_rate": "1", "relativistic_correction_ns": "ns",
    "offset_true_ps": "ps", "offset_estimate_ps": "ps", "offset_std_ps": "ps", "offset_error_ps": "ps",
    "residual_rate": "1", "residual_rate_std": "1", "crb_ps": "ps", "success": "1",
}


@dataclass
class PassResult:
    """Every window of a pass, and the pass's figures (:meth:`summary`)."""

    station: str
    aos_s: float
    los_s: float
    settings: PassSettings
    windows: dict = field(repr=False)
    kinematics: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """Per-pass figures: the kinematics of the whole pass (1 s grid), the estimation
        statistics of the simulated windows (errors over the successful ones)."""
        w = self.windows
        ok = w["success"].astype(bool)
        err = w["offset_error_ps"][ok]
        return {
            "station": self.station, "aos_s": self.aos_s, "duration_s": self.los_s - self.aos_s, **self.kinematics,
            "windows": int(ok.size), "success_rate": float(ok.mean()),
            "rms_error_ps": float(np.sqrt(np.mean(err**2))) if err.size else None,
            "bias_ps": float(np.mean(err)) if err.size else None,
            "crb_rms_ps": float(np.sqrt(np.mean(w["crb_ps"][ok] ** 2))) if err.size else None,
            "compensation": self.settings.compensation, "estimator": self.settings.estimator,
            "acquisition_ms": self.settings.acquisition.acquisition_s * 1e3,
        }

    def to_dataset(self):
        import xarray as xr

        ds = xr.Dataset({k: ("window", np.asarray(v), {"units": COLUMNS[k]}) for k, v in self.windows.items()})
        ds.attrs.update({k: ("" if v is None else v) for k, v in self.summary().items()})
        return ds


class _Inline:
    """A stand-in for a thread pool of one: map in this thread (profilers see the work)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def map(self, fn, *items):
        return map(fn, *items)


def _pool(workers):
    return _Inline() if workers == 1 else ThreadPoolExecutor(workers)


def _power_series(cheb, span_s, t_ref_s):
    """Coefficients [s, s/s, ...] of cheb(t) - cheb(t_ref) as a power series in t [s]."""
    coef = cheb.convert(kind=np.polynomial.Polynomial, domain=[0.0, span_s], window=[0.0, span_s]).coef.copy()
    coef[0] -= cheb(t_ref_s)
    return list(coef)


def _shift_ps(t_s, coef):
    """round(sum_k coef[k] t^k) [ps] as int64 (in-place Horner: the streams hold millions of stamps)."""
    acc = np.full(t_s.shape, coef[-1])
    for c in coef[-2::-1]:
        acc *= t_s
        acc += c
    acc *= 1e12
    return np.round(acc, out=acc).astype(np.int64)


def _fit_line_residual_s(link, t0, span, direction):
    """Largest deviation of the true delay from its best straight line over the window [s]."""
    tt = np.linspace(t0, t0 + span, 33)
    src, dst = (link.station, link.satellite) if direction == "up" else (link.satellite, link.station)
    d = light_time_s(src, dst, tt)
    coef = np.polyfit(tt - t0, d, 1)
    return float(np.max(np.abs(d - np.polyval(coef, tt - t0))))


def simulate_pass(link: PassLink, settings: PassSettings, aos_s: float, los_s: float, station_name="",
                  start_s: float | None = None, stop_s: float | None = None, workers=None) -> PassResult:
    """Simulate and estimate every window of the pass [aos, los] (or of [start, stop] in it)."""
    s = settings
    acq = s.acquisition
    T = acq.acquisition_s
    t_first = aos_s if start_s is None else max(aos_s, start_s)
    t_last = los_s if stop_s is None else min(los_s, stop_s)
    n = int(math.floor((t_last - t_first) / T))
    if n > MAX_WINDOWS:
        raise InputError(f"the pass holds {n:,} windows of {T * 1e3:g} ms, more than {MAX_WINDOWS:,}; lengthen "
                         "the window or give max_windows")
    if n < 1:
        raise InputError(f"acquisition window = {T * 1e3:g} ms is longer than the pass ({(t_last - t_first):.3g} s); "
                         "shorten the window")
    workers = min(4, os.cpu_count() or 1) if workers is None else max(1, int(workers))
    stamps = 2 * (acq.source_rate_hz * acq.efficiency * 10 ** (-acq.local_loss_db / 10) + acq.dark_hz) * T
    check_allocation(f"the photon streams of {workers} windows at once ({stamps:.3g} local timestamps per window of "
                     f"{T * 1e3:g} ms)", workers * stamps * STREAM_BYTES_PER_STAMP,
                     "shorten the window (acquisition_ms) or lower the source rate")
    t0s = t_first + T * np.arange(n)
    ss = np.random.SeedSequence([int(s.seed), 1])
    pass_seed, clock_seed, *window_seeds = ss.spawn(n + 2)
    rng = np.random.default_rng(pass_seed)
    if s.velocity_error_m_s is not None:
        vel_err = np.asarray(s.velocity_error_m_s, dtype=float)
        pos_err = np.zeros(3)
    else:
        pos_err = rng.normal(0.0, s.ephemeris_error_m, 3)
        vel_err = rng.normal(0.0, s.ephemeris_error_m_s, 3)
    predicted = PerturbedEphemeris(link.satellite, tuple(pos_err), tuple(vel_err), 0.5 * (aos_s + los_s))
    pred_link = replace(link, satellite=predicted)
    # clocks: proper time since the pass start, plus each clock's noise at window cadence
    grid = np.concatenate([[aos_s], t0s, [t0s[-1] + T]])
    tau_g = proper_time_offset_s(link.station, grid, link.j2)[1:]
    tau_s = proper_time_offset_s(link.satellite, grid, link.j2)[1:]
    tau_s_pred = proper_time_offset_s(predicted, grid, link.j2)[1:]
    crng = np.random.default_rng(clock_seed)
    noise_g = simulate_phase(s.ground_clock, n + 1, T, crng, deterministic=False) if s.ground_clock else np.zeros(n + 1)
    noise_s = simulate_phase(s.satellite_clock, n + 1, T, crng, deterministic=False) if s.satellite_clock \
        else np.zeros(n + 1)
    rate_bound = 3 * math.hypot(float(s.ground_clock.adev(T)) if s.ground_clock else 0.0,
                                float(s.satellite_clock.adev(T)) if s.satellite_clock else 0.0)
    rate_bound += 6 * (s.ephemeris_error_m_s if s.velocity_error_m_s is None
                       else float(np.linalg.norm(vel_err))) / SPEED_OF_LIGHT_M_S + 1e-12
    if s.compensation != "orbit":  # the relativistic rate (~3e-10 in LEO) is left in the streams
        rate_bound += 4e-10
    up_rate, down_rate = link.rates_hz(t0s + 0.5 * T)
    detectors = acq.source_rate_hz * acq.efficiency**2 * 10 ** (-acq.local_loss_db / 10)
    with np.errstate(divide="ignore"):
        loss_up = -10 * np.log10(np.maximum(up_rate, 1e-300) / detectors)
        loss_down = -10 * np.log10(np.maximum(down_rate, 1e-300) / detectors)
    method = canonical_estimator(s.estimator)

    def one(k, prior=None):
        """Window k; ``prior`` when tracking: (each lag's excess over its predicted delay, at the middle,
        and the half-width) [ps]; None: acquire over the +-1 us offset prior."""
        t0 = float(t0s[k])
        mid = 0.5 * T  # every quantity refers to the pairs born at the window's middle
        wrng = np.random.default_rng(window_seeds[k])
        d_up = delay_polynomial(link.station, link.satellite, t0, T)
        d_dn = delay_polynomial(link.satellite, link.station, t0, T)
        ground_drift = (tau_g[k + 1] - tau_g[k] + noise_g[k + 1] - noise_g[k]) / T
        sat_drift = (tau_s[k + 1] - tau_s[k] + noise_s[k + 1] - noise_s[k]) / T
        offset_ps = (s.satellite_offset_ps + (tau_s[k] + noise_s[k] - tau_g[k] - noise_g[k]) * 1e12)
        true_mid_ps = offset_ps + (sat_drift - ground_drift) * mid * 1e12
        a = replace(acq, link_loss_db=float(min(loss_up[k], 200.0)), link_loss_ba_db=float(min(loss_down[k], 200.0)))
        st = simulate_streams(a, wrng, (ground_drift, 0.0), (sat_drift, offset_ps),
                              lambda b: b + d_up(b * 1e-12) * 1e12, lambda b: b + d_dn(b * 1e-12) * 1e12)
        p_up = delay_polynomial(pred_link.station, predicted, t0, T)
        p_dn = delay_polynomial(predicted, pred_link.station, t0, T)
        rate_g = (tau_g[k + 1] - tau_g[k]) / T
        rel_pred = (tau_s_pred[k + 1] - tau_s_pred[k]) / T - rate_g
        a_local, a_remote = st.alice_local, st.alice_remote
        up_mid, dn_mid = p_up(mid), p_dn(mid)  # predicted delays of the middle pairs [s]
        if s.compensation != "none":
            # the predicted change of each lag from the middle, as power-series coefficients in t [s]
            if s.compensation == "linear":
                r_up, r_dn = p_up.deriv()(mid), p_dn.deriv()(mid)
                c_up, c_dn = [-r_up * mid, r_up], [-r_dn * mid, r_dn]
            else:
                c_up, c_dn = _power_series(p_up, T, mid), _power_series(p_dn, T, mid)
                c_up[0] += -rel_pred * mid
                c_up[1] += rel_pred
                c_dn[0] -= -rel_pred * mid
                c_dn[1] -= rel_pred
            # Alice-born pairs: shift her local stamps (ground time ~ the birth time)
            a_local = a_local + _shift_ps(a_local * 1e-12, c_up)
            # Bob-born pairs: shift her remote stamps, evaluated at the birth time t = arrival - d_down(t)
            # (one fixed-point step: a birth time off by d_down' (t - mid) would leave a rate error d_down'^2)
            arrival = a_remote * 1e-12
            a_remote = a_remote - _shift_ps(arrival - p_dn(arrival - dn_mid), c_dn)
        asym_true = (d_up(mid) * (1 + sat_drift) - d_dn(mid) * (1 + ground_drift)) * 1e12
        if prior is None:  # acquisition: the offset anywhere in its prior (within 1 us of zero), as a static row
            half = OFFSET_PRIOR_PS * 1.1 + 1e4
            excess_ab, excess_ba = 0.0, 0.0
        else:  # tracking: each lag's excess over the predicted delay (offset and range error) carried forward
            excess_ab, excess_ba, half = prior
        windows = ((up_mid * 1e12 + excess_ab - half, up_mid * 1e12 + excess_ab + half),
                   (dn_mid * 1e12 + excess_ba - half, dn_mid * 1e12 + excess_ba + half))
        f = get_estimator(method)
        options = {"resolution_ps": acq.resolution_ps, "acquisition_s": T}
        if method == "matched-filter":
            options |= {"jitter_fwhm_ps": max(acq.jitter_fwhm_ps, 1.0), "max_drift": rate_bound,
                        "sorted_check": False}
        ab = f(a_local, st.bob_remote, lag_window_ps=windows[0], rng=wrng, **options)
        ba = f(st.bob_local, a_remote, lag_window_ps=windows[1], rng=wrng, **options)
        # the intercepts refer to each stream pair's first stamp; move them to the pairs born mid-window
        mid_ps = mid * 1e12
        tau_ab = ab.lag_ps + ab.drift * (mid_ps + ab.lag_ps - min(a_local[0], st.bob_remote[0]))
        tau_ba = ba.lag_ps + ba.drift * (mid_ps + ba.lag_ps + st.bob_local[0] - min(st.bob_local[0], a_remote[0]))
        residual_rate = 0.5 * (ab.drift - ba.drift)  # clock noise (and ephemeris) left after compensation
        # each delay is read on the receiving clock: d_up in satellite seconds, d_down in ground seconds; the
        # measured residual rate is the clocks' own frequency error over the window
        rel_removed = rel_pred if s.compensation == "orbit" else 0.0  # otherwise the residual rate holds it
        asym_pred = (up_mid * (1 + rate_g + rel_removed + residual_rate) - dn_mid * (1 + rate_g)) * 1e12
        estimate = 0.5 * (tau_ab - tau_ba) - 0.5 * asym_pred
        error = estimate - true_mid_ps
        # found: both peaks significant and inside their windows (fft-emulated always returns some peak)
        found = bool(ab.ok and ba.ok and windows[0][0] <= ab.lag_ps <= windows[0][1]
                     and windows[1][0] <= ba.lag_ps <= windows[1][1])
        ok = bool(found and abs(error) <= SUCCESS_NS * 1e3)
        std = 0.5 * math.hypot(ab.lag_std_ps, ba.lag_std_ps)
        return {
            "t_s": t0 + mid, "asymmetry_ns": asym_true * 1e-3, "asymmetry_prediction_error_ps": asym_pred - asym_true,
            "curvature_residual_ns": _fit_line_residual_s(link, t0, T, "up") * 1e9,
            "relativistic_rate": (tau_s[k + 1] - tau_s[k] - tau_g[k + 1] + tau_g[k]) / T,
            "relativistic_correction_ns": (tau_s_pred[k] - tau_g[k] + rel_pred * mid) * 1e9,
            "offset_true_ps": true_mid_ps, "offset_estimate_ps": estimate if found else math.nan,
            "offset_std_ps": std, "offset_error_ps": error if found else math.nan,
            "residual_rate": residual_rate,
            "residual_rate_std": math.sqrt(12.0) * std / (T * 1e12) if math.isfinite(std) else math.nan,
            "crb_ps": offset_crb_ps(a), "success": ok,
            "uplink_loss_db": a.link_loss_db, "downlink_loss_db": a.link_loss_ba_db,
            "_excess": (tau_ab - up_mid * 1e12, tau_ba - dn_mid * 1e12, ab.drift, ba.drift) if found else None,
        }

    clocks = [c for c in (s.ground_clock, s.satellite_clock) if c is not None]

    def prior_for(k, last):
        """Tracking prior of window k from the last window that found the peaks (index, lag excesses
        over the predicted delays and their rates): the width covers 3 sigma of the clocks' free running."""
        k0, (ex_ab, ex_ba, rate_ab, rate_ba) = last
        dt = (k - k0) * T
        # each lag's excess moves at the measured common rate of the two (the ephemeris velocity error),
        # plus, where the streams were compensated for it, the predicted relativistic drift
        rel = (tau_s_pred[k] - tau_g[k] - tau_s_pred[k0] + tau_g[k0]) * 1e12 if s.compensation == "orbit" else 0.0
        free = math.hypot(*(float(c.time_error_rms_s(dt)) for c in clocks)) if clocks else 0.0
        half = min(TRACK_MARGIN_PS + 3e12 * free, OFFSET_PRIOR_PS * 1.1 + 1e4)
        common = 0.5 * (rate_ab + rate_ba)  # the range-error rate; the clocks' part (+y, -y) is noise per window
        return ex_ab + rel + common * dt * 1e12, ex_ba - rel + common * dt * 1e12, half

    rows = [None] * n
    with _pool(workers) as pool:
        # acquisition: windows search the whole +-1 us prior until one finds the peak; then each block of
        # windows is tracked from the latest window that found it (a narrow prior: far fewer pair lags)
        last, k = None, 0
        while k < n:
            batch = list(range(k, min(n, k + TRACK_BLOCK)))
            priors = [None if last is None else prior_for(j, last) for j in batch]
            lost = False
            for j, row in zip(batch, pool.map(one, batch, priors), strict=True):
                rows[j] = row
                excess = row.pop("_excess")
                if excess is not None:
                    last = (j, excess)
                else:
                    lost = True
            if lost and all(p is not None for p in priors):
                last = None  # lock lost (e.g. a wrong ephemeris): acquire again over the whole prior
            k = batch[-1] + 1
    mids = t0s + 0.5 * T
    rng_m, rate, sin_el = link.look(mids)
    rs, _ = link.satellite.state(mids)
    rg, _ = link.station.state(mids)
    delays = two_way_delays(link.satellite, link.station, mids)

    windows = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    windows |= {"elevation_deg": np.degrees(np.arcsin(np.clip(sin_el, -1, 1))), "range_km": rng_m / 1e3,
                "range_rate_m_s": rate, "up_delay_rate": delays.up_rate, "down_delay_rate": delays.down_rate,
                "sagnac_up_ns": sagnac_s(rg, rs) * 1e9}
    windows = {k: windows[k] for k in COLUMNS}
    return PassResult(station_name, aos_s, los_s, settings, windows, pass_kinematics(link, aos_s, los_s, T))


def pass_kinematics(link: PassLink, aos_s: float, los_s: float, window_s: float) -> dict:
    """The whole pass's figures on a 1 s grid: elevation, range, range rate, two-way asymmetry,
    relativistic rate, and the range curvature over one window at closest approach."""
    t = np.linspace(aos_s, los_s, max(3, int(los_s - aos_s) + 1))
    rng, rate, sin_el = link.look(t)
    asym = two_way_delays(link.satellite, link.station, t).asymmetry_s
    rs, rg = rate_offsets(link, t)
    tca = float(t[np.argmin(rng)])
    start = min(max(aos_s, tca - 0.5 * window_s), max(aos_s, los_s - window_s))
    return {"max_elevation_deg": float(np.degrees(np.arcsin(np.clip(sin_el.max(), -1, 1)))),
            "min_range_km": float(rng.min() / 1e3), "peak_range_rate_m_s": float(np.max(np.abs(rate))),
            "max_asymmetry_ns": float(np.max(np.abs(asym)) * 1e9),
            "max_curvature_residual_ns": _fit_line_residual_s(link, start, window_s, "up") * 1e9,
            "relativistic_rate": float(np.mean(rs - rg))}


def rate_offsets(link: PassLink, t_s):
    """Satellite and ground clock rate offsets d tau / dt - 1 at ``t_s`` (for reports)."""
    ps, vs = link.satellite.state(t_s)
    pg, vg = link.station.state(t_s)
    return rate_offset(ps, vs, link.j2), rate_offset(pg, vg, link.j2)
