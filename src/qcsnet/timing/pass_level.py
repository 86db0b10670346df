"""Photon-level time transfer along a real satellite pass: every acquisition window
simulated photon by photon with the motion, light time, Sagnac, relativity and two-way
asymmetry of :mod:`~qcsnet.timing.kinematics` and :mod:`~qcsnet.timing.relativity`, and
the estimator's compensation of them (the paper's "real-time calculation of correlation
functions", its first named limitation).

Per window [t0, t0 + T_a] (coordinate time; Alice = the ground station, Bob = the
satellite):

* the link losses come from the link budget at the window's middle; with a fading channel
  (turbulence or a pointing error) each window's rates are multiplied by its own draw of
  the fading factor F / E[F] (:meth:`~qcsnet.network.link_budget.LinkBudget.window_factors`),
  frozen over the window (a pessimistic choice for fades shorter than it) and independent
  between windows, from a stream of its own (seed sequence ``[seed, 2]``), so a deep fade
  is a lost window and the paper's channel draws nothing;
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
    curvature of the range is left, a T^2 / 12 after the best line, a the range
    acceleration at closest approach (94-122 m/s^2 on overhead 500 km passes: 1.6-2.1 ns
    over 250 ms, 1.7 ns on the overhead New York pass).
``orbit``
    The full predicted delay d_pred(t) - d_pred(t0) and the predicted relativistic rate
    removed; the estimator searches a residual rate (clock noise, ephemeris velocity).

Then delta(t_m) = (tau_AB - tau_BA) / 2 - (d_up - d_down)_pred(t_m) / 2: the two-way
asymmetry is removed with the predicted orbit, and the relativistic drift since the
pass start is reported as its own correction. Windows run on threads, each with its own
spawned seed, so the numbers do not depend on the number of threads.

The steps of :func:`simulate_pass`, each callable on its own: :func:`plan_windows` (the
window times and seeds, the predicted ephemeris, the clocks' proper times and noise, the
rate bound and the losses: a frozen :class:`WindowPlan`), :func:`simulate_window` (one
window from the plan and a prior), :func:`track_windows` (acquisition, then tracking from
the last lock, :func:`tracking_prior`) and :func:`window_table`. The counts (losses from
rates, the prior lag window, the stream sizes, the Cramér-Rao bound) are those of the one
count model, :mod:`qcsnet.photon.counts`; the pass search judges the link through the
cut-off rule of :mod:`qcsnet.links`.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from functools import partial
from typing import NamedTuple

import numpy as np

from qcsnet.budget import check_allocation
from qcsnet.constants import SPEED_OF_LIGHT_M_S
from qcsnet.errors import InputError
from qcsnet.links import DEFAULT_DARK_HZ, as_cutoff, usable
from qcsnet.network.link_budget import as_link_budget
from qcsnet.photon.acquisition import AcquisitionSettings
from qcsnet.photon.counts import loss_from_rate_db, prior_half_width_ps, two_way_counts
from qcsnet.photon.crb import offset_crb_ps
from qcsnet.photon.estimators import canonical_estimator, get_estimator
from qcsnet.photon.montecarlo import SUCCESS_PS
from qcsnet.photon.simulation import simulate_streams
from qcsnet.timing.clocks import ClockModel
from qcsnet.timing.kinematics import PerturbedEphemeris, delay_polynomial, light_time_s, sagnac_s, two_way_delays
from qcsnet.timing.noise import simulate_phase
from qcsnet.timing.relativity import proper_time_offset_s, rate_offset

COMPENSATIONS = ("none", "linear", "orbit")
PASS_ESTIMATORS = ("matched-filter", "fft-emulated")
TRACK_BLOCK = 16  # windows tracked from the same earlier estimate, run in parallel (fixed: results do not
# depend on the number of threads)
TRACK_MARGIN_PS = 2_000.0  # tracking prior: +-2 ns around the last estimate, plus 3 sigma of the clocks' free running
SEARCH_STEP_S = 10.0  # coarse step of the pass search [s]
MIN_WINDOW_S, MAX_WINDOW_S = 1e-3, 10.0  # acquisition windows from 1 ms to 10 s
MAX_WINDOWS = 100_000  # windows simulated in one call at most (a 10 min pass at 10 ms is 60,000)
STREAM_BYTES_PER_STAMP = 8 * 8  # a local timestamp (int64) and its working copies (generation, shift, search)
MAX_LOSS_DB = 200.0  # a window's link loss is capped here [dB]: no pair crosses, and the streams stay finite
RELATIVISTIC_RATE_BOUND = 4e-10  # the relativistic rate a LEO clock runs at (~3e-10), scanned when not compensated


@dataclass(frozen=True)
class PassLink:
    """One satellite and one ground station: their ephemerides, the station's local vertical,
    the link hardware and the sky (None: the paper's, the detectors' dark counts alone; a
    :class:`~qcsnet.timing.pass_sky.PassSky`: its backgrounds, and its clouds cut the link)."""

    satellite: object  # state(t) -> (position, velocity), inertial
    station: object  # RotatingStation (state, up)
    hardware: object  # LinkHardware
    j2: bool = False
    sky: object = None  # PassSky or None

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
        up, down = self.hardware.uplink_rate_hz(rng, sin_el), self.hardware.downlink_rate_hz(rng, sin_el)
        if self.sky is not None and self.sky.cloudy is not None:  # a cloudy sky carries nothing
            clear = self.sky.clear(t_s)
            up, down = np.where(clear, up, 0.0), np.where(clear, down, 0.0)
        return up, down

    def backgrounds_hz(self, t_s, dark_hz=DEFAULT_DARK_HZ):
        """Background count rates at the satellite's and the station's receiver [1/s]: the sky's
        (its own dark counts included) or, without a sky, ``dark_hz``."""
        if self.sky is None:
            shape = np.shape(np.atleast_1d(t_s))
            return np.full(shape, float(dark_hz)), np.full(shape, float(dark_hz))
        return self.sky.backgrounds_hz(self, t_s)

    def judged_background_hz(self, t_s, dark_hz=DEFAULT_DARK_HZ):
        """The background a cut-off rule judges the link at [1/s]: ``dark_hz`` without a sky;
        under a sky the brighter receiver's, as the network level judges
        (:func:`qcsnet.network.runner.run_network`)."""
        if self.sky is None:
            return dark_hz
        return np.maximum(*self.sky.backgrounds_hz(self, t_s))


def find_pass(link: PassLink, start_s: float, search_s: float, rc_hz=0.0, min_duration_s: float = 0.0,
              background_up_hz=DEFAULT_DARK_HZ):
    """The first pass after ``start_s``: above the mask with an uplink that passes the cut-off.

    Parameters
    ----------
    rc_hz : float or cut-off rule
        A fixed R_c [1/s] (the uplink rate must exceed it) or a rule of :mod:`qcsnet.links`;
        the link is judged by :func:`qcsnet.links.usable`.
    min_duration_s : float
        Shortest pass accepted [s].
    background_up_hz : float
        Background at the satellite's receiving detector [1/s] (the rule's input; default the
        paper's dark counts); under the link's sky, the sky's at each time instead
        (:meth:`PassLink.judged_background_hz`).

    Returns (aos_s, los_s), refined to 10 ms; a one-line InputError when none within
    ``search_s`` lasts ``min_duration_s``.
    """
    rule = as_cutoff(rc_hz)
    t = start_s + np.arange(0.0, search_s + SEARCH_STEP_S, SEARCH_STEP_S)
    up, _ = link.rates_hz(t)
    on = np.asarray(usable(up, rule, link.judged_background_hz(t, background_up_hz)), dtype=bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[False], on, [False]]).astype(np.int8)))
    for a, b in zip(edges[0::2], edges[1::2], strict=True):
        def above(x):
            x = np.array([x])
            return bool(usable(link.rates_hz(x)[0], rule, link.judged_background_hz(x, background_up_hz))[0])

        lo = t[a - 1] if a > 0 else t[a]
        aos = _edge(above, lo, t[a]) if a > 0 else t[a]
        los = _edge(lambda x: not above(x), t[b - 1], t[b]) if b < t.size else t[-1]
        if los - aos >= min_duration_s and los > aos:
            return float(aos), float(los)
    raise InputError(f"station is never visible (above the mask with {_rule_text(rule)} for "
                     f"{min_duration_s:g} s) within {search_s / 3600:g} h of the search start")


def _rule_text(rule) -> str:
    """The cut-off rule in words, for messages: "uplink rate > R_c ebits/s" for a fixed R_c."""
    rc = getattr(rule, "rc_hz", None)
    if rc is not None and np.ndim(rc) == 0:
        return f"uplink rate > {float(rc):g} ebits/s"
    return f"an uplink passing the cut-off rule {type(rule).__name__}"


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
SKY_COLUMNS = {  # added under a sky other than the paper's: the Sun, and each receiver's background
    "sun_elevation_deg": "deg", "background_up_hz": "1/s", "background_down_hz": "1/s",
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
    sky: str = "paper"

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
            **self._sky_summary(),
        }

    def _sky_summary(self) -> dict:
        """Under a sky: the Sun's elevation range and the mean background of each receiver."""
        w = self.windows
        if "background_up_hz" not in w:
            return {}
        return {"sky": self.sky, "sun_elevation_min_deg": float(np.min(w["sun_elevation_deg"])),
                "sun_elevation_max_deg": float(np.max(w["sun_elevation_deg"])),
                "background_up_hz": float(np.mean(w["background_up_hz"])),
                "background_down_hz": float(np.mean(w["background_down_hz"]))}

    def to_dataset(self):
        import xarray as xr

        units = COLUMNS | SKY_COLUMNS
        ds = xr.Dataset({k: ("window", np.asarray(v), {"units": units[k]}) for k, v in self.windows.items()})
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


def _workers(workers) -> int:
    """Threads for the windows: up to 4 (or as many cores) by default, at least 1."""
    return min(4, os.cpu_count() or 1) if workers is None else max(1, int(workers))


def _check_stream_memory(acquisition: AcquisitionSettings, workers: int, background_up_hz=None,
                         background_down_hz=None) -> None:
    """The photon streams of ``workers`` windows at once fit the memory budget (one-line InputError);
    under a sky, the remote streams at the brightest window's backgrounds [1/s] too."""
    T = acquisition.acquisition_s
    stamps = float(sum(c.local for c in two_way_counts(acquisition)))  # both local streams of one window
    if background_up_hz is not None:  # the sky's light fills the receiving detectors' streams
        stamps += float(sum(c.remote for c in two_way_counts(acquisition, background_ab_hz=np.max(background_up_hz),
                                                              background_ba_hz=np.max(background_down_hz))))
    check_allocation(f"the photon streams of {workers} windows at once ({stamps:.3g} local timestamps per window of "
                     f"{T * 1e3:g} ms)", workers * stamps * STREAM_BYTES_PER_STAMP,
                     "shorten the window (acquisition_ms) or lower the source rate")


@dataclass(frozen=True, eq=False)
class WindowPlan:
    """Everything the windows of one pass share, fixed before any window is simulated
    (built by :func:`plan_windows`; :func:`simulate_window` reads it, never changes it).

    Attributes
    ----------
    link : PassLink
        The true link.
    settings : PassSettings
    predicted : PerturbedEphemeris
        The satellite's predicted ephemeris (the truth plus the orbit-determination error).
    start_s : ndarray, shape (n,)
        Start of each window [s] (coordinate time).
    window_seeds : tuple of numpy.random.SeedSequence
        One seed per window (spawned after the pass's and the clocks' seeds).
    proper_ground_s, proper_sat_s, proper_sat_pred_s : ndarray, shape (n + 1,)
        Proper time minus coordinate time accumulated since the pass start, at each window's
        start and at the last window's end [s]: of the ground clock, of the satellite clock,
        and of the satellite clock on the predicted orbit.
    noise_ground_s, noise_sat_s : ndarray, shape (n + 1,)
        Each clock's own power-law time error on the same grid [s] (zeros without a clock).
    rate_bound : float
        Largest residual rate the estimator scans (clocks, ephemeris velocity and, unless
        the streams are ``orbit``-compensated, the relativistic rate) [1].
    loss_up_db, loss_down_db : ndarray, shape (n,)
        Link losses of each window from the link budget at its middle [dB].
    method : str
        The canonical name of the estimator.
    background_up_hz, background_down_hz : ndarray, shape (n,), optional
        Under the link's sky: each window's background at the satellite's and the station's
        receiver at its middle [1/s] (None: the acquisition's dark counts on every detector).
    """

    link: PassLink
    settings: PassSettings
    predicted: PerturbedEphemeris
    start_s: np.ndarray
    window_seeds: tuple
    proper_ground_s: np.ndarray
    proper_sat_s: np.ndarray
    proper_sat_pred_s: np.ndarray
    noise_ground_s: np.ndarray
    noise_sat_s: np.ndarray
    rate_bound: float
    loss_up_db: np.ndarray
    loss_down_db: np.ndarray
    method: str
    background_up_hz: np.ndarray | None = None
    background_down_hz: np.ndarray | None = None

    @property
    def window_s(self) -> float:
        """Length of one acquisition window [s]."""
        return self.settings.acquisition.acquisition_s

    @property
    def n_windows(self) -> int:
        return int(self.start_s.size)


def _ephemeris_error(settings: PassSettings, rng):
    """Position [m] and velocity [m/s] error of the predicted ephemeris (inertial axes): the
    deliberate velocity error if given, else drawn from ``rng`` (position first)."""
    if settings.velocity_error_m_s is not None:
        return np.zeros(3), np.asarray(settings.velocity_error_m_s, dtype=float)
    pos_err = rng.normal(0.0, settings.ephemeris_error_m, 3)
    vel_err = rng.normal(0.0, settings.ephemeris_error_m_s, 3)
    return pos_err, vel_err


def _clock_noise(settings: PassSettings, n: int, window_s: float, rng):
    """Each clock's power-law time error at window cadence [s] (ground first, zeros without a clock)."""
    s = settings
    noise_g = simulate_phase(s.ground_clock, n, window_s, rng, deterministic=False) if s.ground_clock \
        else np.zeros(n)
    noise_s = simulate_phase(s.satellite_clock, n, window_s, rng, deterministic=False) if s.satellite_clock \
        else np.zeros(n)
    return noise_g, noise_s


def _rate_bound(settings: PassSettings, vel_err) -> float:
    """Largest residual rate the estimator scans [1]: 3 sigma of the clocks over a window, 6 sigma
    of the ephemeris velocity error over c, and the relativistic rate where it is left in the streams."""
    s = settings
    T = s.acquisition.acquisition_s
    rate_bound = 3 * math.hypot(float(s.ground_clock.adev(T)) if s.ground_clock else 0.0,
                                float(s.satellite_clock.adev(T)) if s.satellite_clock else 0.0)
    rate_bound += 6 * (s.ephemeris_error_m_s if s.velocity_error_m_s is None
                       else float(np.linalg.norm(vel_err))) / SPEED_OF_LIGHT_M_S + 1e-12
    if s.compensation != "orbit":  # the relativistic rate (~3e-10 in LEO) is left in the streams
        rate_bound += RELATIVISTIC_RATE_BOUND
    return rate_bound


def _faded_rates(link: PassLink, t_s, seed):
    """Uplink and downlink rates of the windows centred at ``t_s``, each times its own fading
    draw when the channel fades (module docstring); the mean rates otherwise."""
    up, down = link.rates_hz(t_s)
    budget = as_link_budget(link.hardware)
    if not budget.fades:
        return up, down
    rng_m, _, sin_el = link.look(t_s)
    frng = np.random.default_rng(np.random.SeedSequence([int(seed), 2]))
    return (up * budget.window_factors("uplink", rng_m, sin_el, frng)[0],
            down * budget.window_factors("downlink", rng_m, sin_el, frng)[0])


def plan_windows(link: PassLink, settings: PassSettings, aos_s: float, los_s: float, start_s: float | None = None,
                 stop_s: float | None = None, workers=None) -> WindowPlan:
    """The windows of the pass [aos, los] (or of [start, stop] in it) and everything they share.

    Checks the number of windows (1 to ``MAX_WINDOWS``) and the memory of ``workers``
    windows' streams at once, then draws, in this order from the settings' seed: the
    ephemeris error, the clocks' noise (ground, then satellite); each window has its own seed.
    """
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
    t0s = t_first + T * np.arange(n)
    bg_up = bg_down = None
    if link.sky is not None:  # each window's backgrounds at its middle
        bg_up, bg_down = link.backgrounds_hz(t0s + 0.5 * T)
    _check_stream_memory(acq, _workers(workers), bg_up, bg_down)
    pass_seed, clock_seed, *window_seeds = np.random.SeedSequence([int(s.seed), 1]).spawn(n + 2)
    pos_err, vel_err = _ephemeris_error(s, np.random.default_rng(pass_seed))
    predicted = PerturbedEphemeris(link.satellite, tuple(pos_err), tuple(vel_err), 0.5 * (aos_s + los_s))
    # clocks: proper time since the pass start, plus each clock's noise at window cadence
    grid = np.concatenate([[aos_s], t0s, [t0s[-1] + T]])
    proper_ground_s = proper_time_offset_s(link.station, grid, link.j2)[1:]
    proper_sat_s = proper_time_offset_s(link.satellite, grid, link.j2)[1:]
    proper_sat_pred_s = proper_time_offset_s(predicted, grid, link.j2)[1:]
    noise_ground_s, noise_sat_s = _clock_noise(s, n + 1, T, np.random.default_rng(clock_seed))
    up_rate, down_rate = _faded_rates(link, t0s + 0.5 * T, s.seed)
    return WindowPlan(link, s, predicted, t0s, tuple(window_seeds), proper_ground_s, proper_sat_s, proper_sat_pred_s,
                      noise_ground_s, noise_sat_s, _rate_bound(s, vel_err), loss_from_rate_db(acq, up_rate),
                      loss_from_rate_db(acq, down_rate), canonical_estimator(s.estimator), bg_up, bg_down)


class WindowRow(NamedTuple):
    """One simulated window: its table row, and the lock it gives the tracking.

    Attributes
    ----------
    columns : dict
        The window's values of :data:`COLUMNS` but the kinematic ones (added by
        :func:`window_table`).
    lock : tuple or None
        When the peaks were found: each lag's excess over its predicted delay at the
        window's middle [ps] and the two measured rates [1]; None otherwise.
    """

    columns: dict
    lock: tuple | None


def simulate_window(plan: WindowPlan, k: int, prior=None) -> WindowRow:
    """Simulate and estimate window ``k`` of ``plan`` (module docstring), from its own seed.

    ``prior`` when tracking: (each lag's excess over its predicted delay, at the middle,
    and the half-width) [ps] (:func:`tracking_prior`); None: acquire over the whole
    offset prior (:func:`~qcsnet.photon.counts.prior_half_width_ps`).
    """
    link, predicted, s = plan.link, plan.predicted, plan.settings
    acq = s.acquisition
    T = acq.acquisition_s
    pg, ps, ps_pred = plan.proper_ground_s, plan.proper_sat_s, plan.proper_sat_pred_s
    noise_g, noise_s = plan.noise_ground_s, plan.noise_sat_s
    t0 = float(plan.start_s[k])
    mid = 0.5 * T  # every quantity refers to the pairs born at the window's middle
    wrng = np.random.default_rng(plan.window_seeds[k])
    d_up = delay_polynomial(link.station, link.satellite, t0, T)
    d_dn = delay_polynomial(link.satellite, link.station, t0, T)
    ground_drift = (pg[k + 1] - pg[k] + noise_g[k + 1] - noise_g[k]) / T
    sat_drift = (ps[k + 1] - ps[k] + noise_s[k + 1] - noise_s[k]) / T
    offset_ps = (s.satellite_offset_ps + (ps[k] + noise_s[k] - pg[k] - noise_g[k]) * 1e12)
    true_mid_ps = offset_ps + (sat_drift - ground_drift) * mid * 1e12
    a = replace(acq, link_loss_db=float(min(plan.loss_up_db[k], MAX_LOSS_DB)),
                link_loss_ba_db=float(min(plan.loss_down_db[k], MAX_LOSS_DB)))
    # the receiving detectors' backgrounds: the satellite's for the station's pairs, the station's for the satellite's
    bg_ab = None if plan.background_up_hz is None else float(plan.background_up_hz[k])
    bg_ba = None if plan.background_down_hz is None else float(plan.background_down_hz[k])
    st = simulate_streams(a, wrng, (ground_drift, 0.0), (sat_drift, offset_ps),
                          lambda b: b + d_up(b * 1e-12) * 1e12, lambda b: b + d_dn(b * 1e-12) * 1e12, bg_ab, bg_ba)
    p_up = delay_polynomial(link.station, predicted, t0, T)
    p_dn = delay_polynomial(predicted, link.station, t0, T)
    rate_g = (pg[k + 1] - pg[k]) / T
    rel_pred = (ps_pred[k + 1] - ps_pred[k]) / T - rate_g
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
        half = prior_half_width_ps()
        excess_ab, excess_ba = 0.0, 0.0
    else:  # tracking: each lag's excess over the predicted delay (offset and range error) carried forward
        excess_ab, excess_ba, half = prior
    windows = ((up_mid * 1e12 + excess_ab - half, up_mid * 1e12 + excess_ab + half),
               (dn_mid * 1e12 + excess_ba - half, dn_mid * 1e12 + excess_ba + half))
    f = get_estimator(plan.method)
    options = {"resolution_ps": acq.resolution_ps, "acquisition_s": T}
    if plan.method == "matched-filter":
        options |= {"jitter_fwhm_ps": max(acq.jitter_fwhm_ps, 1.0), "max_drift": plan.rate_bound,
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
    ok = bool(found and abs(error) <= SUCCESS_PS)
    std = 0.5 * math.hypot(ab.lag_std_ps, ba.lag_std_ps)
    columns = {
        "t_s": t0 + mid, "asymmetry_ns": asym_true * 1e-3, "asymmetry_prediction_error_ps": asym_pred - asym_true,
        "curvature_residual_ns": _fit_line_residual_s(link, t0, T, "up") * 1e9,
        "relativistic_rate": (ps[k + 1] - ps[k] - pg[k + 1] + pg[k]) / T,
        "relativistic_correction_ns": (ps_pred[k] - pg[k] + rel_pred * mid) * 1e9,
        "offset_true_ps": true_mid_ps, "offset_estimate_ps": estimate if found else math.nan,
        "offset_std_ps": std, "offset_error_ps": error if found else math.nan,
        "residual_rate": residual_rate,
        "residual_rate_std": math.sqrt(12.0) * std / (T * 1e12) if math.isfinite(std) else math.nan,
        "crb_ps": offset_crb_ps(a, bg_ab, bg_ba), "success": ok,
        "uplink_loss_db": a.link_loss_db, "downlink_loss_db": a.link_loss_ba_db,
    }
    lock = (tau_ab - up_mid * 1e12, tau_ba - dn_mid * 1e12, ab.drift, ba.drift) if found else None
    return WindowRow(columns, lock)


def tracking_prior(plan: WindowPlan, k: int, last: tuple) -> tuple:
    """Tracking prior of window ``k`` from ``last`` = (index, lock) of the latest window that
    found the peaks (:attr:`WindowRow.lock`): each lag's expected excess over its predicted
    delay and the half-width [ps]; the width covers 3 sigma of the clocks' free running."""
    s = plan.settings
    T = plan.window_s
    pg, ps_pred = plan.proper_ground_s, plan.proper_sat_pred_s
    clocks = [c for c in (s.ground_clock, s.satellite_clock) if c is not None]
    k0, (ex_ab, ex_ba, rate_ab, rate_ba) = last
    dt = (k - k0) * T
    # each lag's excess moves at the measured common rate of the two (the ephemeris velocity error),
    # plus, where the streams were compensated for it, the predicted relativistic drift
    rel = (ps_pred[k] - pg[k] - ps_pred[k0] + pg[k0]) * 1e12 if s.compensation == "orbit" else 0.0
    free = math.hypot(*(float(c.time_error_rms_s(dt)) for c in clocks)) if clocks else 0.0
    half = min(TRACK_MARGIN_PS + 3e12 * free, prior_half_width_ps())
    common = 0.5 * (rate_ab + rate_ba)  # the range-error rate; the clocks' part (+y, -y) is noise per window
    return ex_ab + rel + common * dt * 1e12, ex_ba - rel + common * dt * 1e12, half


def track_windows(plan: WindowPlan, workers=None, progress: bool = False) -> list:
    """Every window of ``plan``, acquired then tracked: windows search the whole offset prior
    until one finds the peaks; then each block of ``TRACK_BLOCK`` windows is tracked from the
    latest window that found them (a narrow prior: far fewer pair lags); a block that loses
    the lock acquires again. Returns each window's columns (:attr:`WindowRow.columns`), in order.
    ``progress``: a bar over the windows on stderr, when it is a terminal (results unchanged)."""
    n = plan.n_windows
    rows = [None] * n
    with _pool(_workers(workers)) as pool, _window_bar(n, plan.settings.compensation, progress) as bar:
        last, k = None, 0
        while k < n:
            batch = list(range(k, min(n, k + TRACK_BLOCK)))
            priors = [None if last is None else tracking_prior(plan, j, last) for j in batch]
            lost = False
            for j, row in zip(batch, pool.map(partial(simulate_window, plan), batch, priors), strict=True):
                rows[j] = row.columns
                if row.lock is not None:
                    last = (j, row.lock)
                else:
                    lost = True
                bar.update(1)
            if lost and all(p is not None for p in priors):
                last = None  # lock lost (e.g. a wrong ephemeris): acquire again over the whole prior
            k = batch[-1] + 1
    return rows


def _window_bar(n: int, compensation: str, shown: bool):
    """A progress bar over a pass's ``n`` windows (tqdm on stderr, only on a terminal), closed
    and cleared on leaving; a no-op one when not ``shown``."""
    import sys

    from tqdm import tqdm

    return tqdm(total=n, desc=f"pass, {compensation} compensation", unit="window", file=sys.stderr, leave=False,
                disable=None if shown else True)


def window_table(plan: WindowPlan, rows: list) -> dict:
    """The per-window table (:data:`COLUMNS`, in its order): the simulated windows' columns and
    the true kinematics at each window's middle."""
    link = plan.link
    mids = plan.start_s + 0.5 * plan.window_s
    rng_m, rate, sin_el = link.look(mids)
    rs, _ = link.satellite.state(mids)
    rg, _ = link.station.state(mids)
    delays = two_way_delays(link.satellite, link.station, mids)
    windows = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    windows |= {"elevation_deg": np.degrees(np.arcsin(np.clip(sin_el, -1, 1))), "range_km": rng_m / 1e3,
                "range_rate_m_s": rate, "up_delay_rate": delays.up_rate, "down_delay_rate": delays.down_rate,
                "sagnac_up_ns": sagnac_s(rg, rs) * 1e9}
    table = {k: windows[k] for k in COLUMNS}
    if plan.background_up_hz is not None:
        table |= {"sun_elevation_deg": link.sky.sun_elevation_deg(link, mids),
                  "background_up_hz": np.asarray(plan.background_up_hz, dtype=float),
                  "background_down_hz": np.asarray(plan.background_down_hz, dtype=float)}
    return table


def simulate_pass(link: PassLink, settings: PassSettings, aos_s: float, los_s: float, station_name="",
                  start_s: float | None = None, stop_s: float | None = None, workers=None,
                  progress: bool = False) -> PassResult:
    """Simulate and estimate every window of the pass [aos, los] (or of [start, stop] in it).

    The steps: :func:`plan_windows` (the windows and what they share), :func:`track_windows`
    (each window by :func:`simulate_window`, acquired then tracked; ``progress``: a bar over
    them on a terminal), :func:`window_table` and :func:`pass_kinematics`.
    """
    plan = plan_windows(link, settings, aos_s, los_s, start_s, stop_s, workers)
    rows = track_windows(plan, workers, progress)
    windows = window_table(plan, rows)
    kinematics = pass_kinematics(link, aos_s, los_s, plan.window_s)
    return PassResult(station_name, aos_s, los_s, settings, windows, kinematics,
                      "paper" if link.sky is None else link.sky.model)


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
