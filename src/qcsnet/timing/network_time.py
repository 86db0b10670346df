"""The network's time error: every ground clock against the reference station, estimated
from the satellite passes and steered, over days (the quantity the paper's proxies stand
in for: "rate > R_c" and a free hold-over tau).

At each step of the connection traces, every satellite-station link above the mask is an
acquisition opportunity: ``step / acquisition_s`` two-way windows, each a measurement of
(station clock - satellite clock) that succeeds with the probability, and has the error,
of the estimator surrogate (:mod:`qcsnet.photon.surrogate`). The successful windows of a
step are averaged into one measurement. A Kalman filter of all clocks
(:mod:`qcsnet.timing.clock_filter`) estimates each clock against the reference, carrying
the satellites' clocks between stations (the hold-over, now computed rather than
assumed). Each station steers to its estimate, so its time error is the true clock error
minus the filter's estimate. Truth clocks are simulated with power-law noise
(:mod:`qcsnet.timing.noise`), their initial state drawn from the filter's prior, so a
well-tuned filter's predicted sigma matches the actual error.

With a fading channel (turbulence or a pointing error,
:attr:`~qcsnet.network.link_budget.LinkBudget.fades`) the windows of a step do not share
one rate: the step's windows are split into at most :data:`FADING_GROUPS` groups of
consecutive windows, each group draws its own fading factor F / E[F] for each direction
(:meth:`~qcsnet.network.link_budget.LinkBudget.window_factors`; frozen over the group,
independent between groups and steps), and the surrogate judges each group at its faded
rates, so a deep fade loses its windows instead of being averaged away; the successful
windows of a step are then combined with inverse-variance weights. The paper's channel
draws nothing and its numbers are unchanged.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from qcsnet.budget import check_allocation
from qcsnet.errors import InputError
from qcsnet.links import LinkSamples
from qcsnet.network.link_budget import as_link_budget
from qcsnet.network.metrics import runs
from qcsnet.network.traces import (
    LARGE_STATIONS,
    connection_memory_bytes,
    connection_rates,
    time_grid_s,
    time_grid_size,
    warn_large,
)
from qcsnet.photon.acquisition import AcquisitionSettings
from qcsnet.photon.surrogate import performance_from_rates
from qcsnet.timing.clock_filter import NS, ClockFilter, state_noise
from qcsnet.timing.clocks import ClockModel
from qcsnet.timing.holdover import REPORT_TAUS_S
from qcsnet.timing.link_table import LinkTable
from qcsnet.timing.noise import simulate_phase
from qcsnet.timing.schmidt_filter import (
    DEFAULT_BACKBONE_STATIONS,
    SchmidtClockFilter,
    backbone_stations,
    schmidt_memory_bytes,
)
from qcsnet.timing.stability import stability

PRIOR_TIME_ERROR_NS = 1000.0  # initial time offset of every clock: 1 us (1 sigma), before any sync
PRIOR_FREQUENCY_DAYS = 1.0  # initial frequency uncertainty: the clock's ADEV at one day (1 sigma)
DEFAULT_WARMUP_S = 43_200.0  # filter converges over half a day before statistics start
LINK_BYTES_PER_SAMPLE = 40  # measurement arrays per satellite-station-time sample (counts, sigma, noise, masks)
FADING_GROUPS = 8  # a step's windows draw at most this many fading factors (groups of consecutive windows)
GEOMETRY_BYTES_PER_SAMPLE = 8  # range and elevation (float32) kept per sample when the channel fades
SURROGATE_CHUNK = 4_096  # link samples evaluated by the surrogate at once (each holds an 801-point integrand)
SURROGATE_BYTES_PER_SAMPLE = 801 * 8 * 6  # working memory of one link sample in the surrogate
LARGE_FILTER_CLOCKS = 100  # clocks in the filter above which a run warns: each step costs (3 N)^3
LARGE_BACKBONE_CLOCKS = 400  # clocks in the Schmidt filter's backbone above which a run warns: (3 n_b)^2 per link
FILTER_METHODS = ("auto", "dense", "schmidt")  # the clock filter: auto = dense up to LARGE_FILTER_CLOCKS clocks
TIMING_VISIBILITY = ("dense", "culled", "auto")  # how link samples are found (auto: culled from the next size)
AUTO_CULLED_SAMPLES = 2e8  # satellites x stations x time steps above which "auto" finds the samples culled


def timing_memory_bytes(n_satellites: int, n_stations: int, n_times: int, filter_bytes: float | None = None,
                        dense_samples: bool = True) -> float:
    """Peak memory of :func:`run_timing` [bytes]: the connection traces and the measurement arrays
    (with ``dense_samples``; the culled path's are sized apart), every clock's simulated noise,
    the filter's covariance (default the dense filter's) and one surrogate chunk."""
    sgt = float(n_satellites) * n_stations * n_times
    clocks = n_satellites + n_stations - 1
    noise = 8.0 * n_times * (clocks + 3 * n_stations) + 16.0 * 4 * n_times * 3  # truth, outputs, one FFT
    filt = 4 * 8.0 * (3 * clocks) ** 2 if filter_bytes is None else filter_bytes  # P, F, Q and a product
    samples = connection_memory_bytes(n_satellites, n_stations, n_times) + sgt * LINK_BYTES_PER_SAMPLE
    return ((samples if dense_samples else 0.0) + noise + filt
            + min(sgt, SURROGATE_CHUNK) * SURROGATE_BYTES_PER_SAMPLE)


def choose_filter(method: str, n_clocks: int) -> str:
    """``"dense"`` or ``"schmidt"`` for ``method`` (``"auto"``: dense up to ``LARGE_FILTER_CLOCKS`` clocks)."""
    if method not in FILTER_METHODS:
        raise InputError(f"filter = {method!r} is not allowed; allowed are {', '.join(FILTER_METHODS)}")
    if method == "auto":
        return "dense" if n_clocks <= LARGE_FILTER_CLOCKS else "schmidt"
    return method


def choose_timing_visibility(mode: str, n_satellites: int, n_stations: int, n_times: int, sky: str,
                             fades: bool) -> str:
    """``"dense"`` or ``"culled"`` link samples for ``mode``: culled needs the paper's sky and a
    channel that does not fade (one-line InputError otherwise); ``"auto"`` is culled from
    ``AUTO_CULLED_SAMPLES`` satellites x stations x time steps where it can be."""
    if mode not in TIMING_VISIBILITY:
        raise InputError(f"visibility = {mode!r} is not allowed; allowed are {', '.join(TIMING_VISIBILITY)}")
    can_cull = sky == "paper" and not fades
    if mode == "auto":
        return "culled" if can_cull and float(n_satellites) * n_stations * n_times >= AUTO_CULLED_SAMPLES else "dense"
    if mode == "culled" and not can_cull:
        what = f'sky = "{sky}"' if sky != "paper" else "a fading channel (turbulence or pointing error)"
        raise InputError(f"visibility = culled is not allowed with {what}: culled timing runs the paper's sky on a "
                         "channel that does not fade; use visibility = dense")
    return mode


def _performance_in_chunks(acquisition, up, down, background_up=None, background_down=None):
    """:func:`performance_from_rates` over link samples in chunks (memory independent of their number;
    every sample is computed on its own, so the values are those of one call). The backgrounds at
    the satellite's and at the station's receiver [1/s] are floats or arrays like ``up``."""
    if up.size <= SURROGATE_CHUNK:
        return performance_from_rates(acquisition, up, down, background_up, background_down)

    def part(b, i):
        return b if b is None or np.ndim(b) == 0 else b[i:i + SURROGATE_CHUNK]

    parts = [performance_from_rates(acquisition, up[i:i + SURROGATE_CHUNK], down[i:i + SURROGATE_CHUNK],
                                    part(background_up, i), part(background_down, i))
             for i in range(0, up.size, SURROGATE_CHUNK)]
    return type(parts[0])(*(np.concatenate([getattr(p, f) for p in parts])
                            for f in ("success_probability", "sigma_ps", "bias_ps")))


@dataclass(frozen=True)
class StationTimeError:
    """Time error of one station's steered clock against the reference.

    Attributes
    ----------
    station : str
    percent_within_precision : float
        Share of the span with ``|time error|`` <= the precision [%].
    te_rms_ns, te_p95_ns, te_p999_ns, te_max_ns : float
        RMS, 95th and 99.9th percentiles and maximum of ``|time error|`` [ns].
    filter_sigma_rms_ns : float
        RMS over the span of the filter's own 1-sigma [ns] (consistency: ~ te_rms_ns).
    mtie_ns, tdev_ns : dict
        MTIE and TDEV of the time error at observation intervals [s] -> [ns]; None where
        the interval is shorter than the step or too long for the span.
    longest_unsynced_h : float
        Longest interval without a successful measurement at the station [h].
    n_measurements : int
        Steps with at least one successful window at the station.
    """

    station: str
    percent_within_precision: float
    te_rms_ns: float
    te_p95_ns: float
    te_p999_ns: float
    te_max_ns: float
    filter_sigma_rms_ns: float
    mtie_ns: dict
    tdev_ns: dict
    longest_unsynced_h: float
    n_measurements: int

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class TimingResult:
    """Result of :func:`run_timing`.

    Attributes
    ----------
    stations : list of StationTimeError
        Every station but the reference.
    reference : str
    ground_clock, satellite_clock : ClockModel
    precision_ns : float
    time_s : ndarray, shape (T,)
        Times of the reported span [s] (after the warm-up).
    time_error_ns, sigma_ns : ndarray, shape (G - 1, T)
        Steered time error and the filter's 1-sigma of each station [ns].
    measured : ndarray of bool, shape (G - 1, T)
        Steps with a successful measurement at the station.
    filter_method, visibility : str
        The clock filter ("dense" or "schmidt") and how the link samples were found
        ("dense" or "culled").
    backbone : tuple of str
        The stations in the filter's backbone (every station with the dense filter).
    weather_rows : list of dict, optional
        Under the weather sky over N > 1 cloud seeds: each station's mean figures and their
        spread (:func:`qcsnet.timing.weather_seeds.weather_seed_rows`); the series above are
        the first seed's. None otherwise.
    """

    stations: list
    reference: str
    ground_clock: ClockModel
    satellite_clock: ClockModel
    precision_ns: float
    time_s: np.ndarray = field(repr=False)
    time_error_ns: np.ndarray = field(repr=False)
    sigma_ns: np.ndarray = field(repr=False)
    measured: np.ndarray = field(repr=False)
    filter_method: str = "dense"
    visibility: str = "dense"
    backbone: tuple = ()
    weather_rows: list | None = None

    def to_dataset(self):
        """The time-error series as an xarray Dataset (station, time), with MTIE and TDEV
        curves (station, tau_s)."""
        import xarray as xr

        names = [s.station for s in self.stations]
        step = float(self.time_s[1] - self.time_s[0]) if self.time_s.size > 1 else 1.0
        tau = step * np.unique(np.round(np.logspace(0, np.log10(max(2, self.time_s.size // 3)), 30)))
        curves = {k: np.stack([stability(te * 1e-9, step, tau, k) * NS for te in self.time_error_ns])
                  for k in ("mtie", "tdev")}
        ds = xr.Dataset(
            {"time_error_ns": (("station", "time"), self.time_error_ns, {"units": "ns"}),
             "filter_sigma_ns": (("station", "time"), self.sigma_ns, {"units": "ns"}),
             "measured": (("station", "time"), self.measured),
             "mtie_ns": (("station", "tau_s"), curves["mtie"], {"units": "ns"}),
             "tdev_ns": (("station", "tau_s"), curves["tdev"], {"units": "ns"})},
            coords={"station": names, "time": ("time", self.time_s, {"units": "s"}),
                    "tau_s": ("tau_s", tau, {"units": "s", "long_name": "observation interval"})})
        ds.attrs.update(reference=self.reference, ground_clock=self.ground_clock.name,
                        satellite_clock=self.satellite_clock.name, precision_ns=self.precision_ns,
                        filter=self.filter_method, visibility=self.visibility,
                        backbone_stations=", ".join(self.backbone))
        return ds


def _steps(n: int, shown: bool):
    """range(n), with a progress bar on stderr when ``shown`` and stderr is a terminal."""
    if shown:
        try:
            import sys

            from tqdm import tqdm

            return tqdm(range(n), desc="timing filter", unit="step", disable=None, leave=False, file=sys.stderr)
        except ImportError:  # pragma: no cover
            pass
    return range(n)


def _by_tau(values) -> dict:
    return {f"{tau:g}": (None if np.isnan(v) else float(v)) for tau, v in zip(REPORT_TAUS_S, values, strict=True)}


def _prior(clock: ClockModel):
    sy = float(clock.adev(PRIOR_FREQUENCY_DAYS * 86_400.0)) * NS
    return (PRIOR_TIME_ERROR_NS, sy, abs(clock.drift_per_s) * NS)


def _longest_run_h(measured: np.ndarray, step_s: float) -> float:
    """Longest run of steps without a measurement [h] (0 if measured at every step)."""
    _, lengths = runs(~measured)
    return float(lengths.max()) * step_s / 3600.0 if lengths.size else 0.0


def _check_timing_inputs(stations, reference, precision_ns, warmup_s, duration_s, step_s) -> tuple[list, str]:
    """The station names and the reference (default the first); one-line InputErrors for fewer
    than two stations, an unknown reference, a precision or warm-up out of range, or a span
    that holds fewer than two steps."""
    names = [s.name for s in stations]
    if len(stations) < 2:
        raise InputError(f"stations: {len(stations)} given; time transfer needs a reference and another station")
    reference = names[0] if reference is None else reference
    if reference not in names:
        raise InputError(f"reference = {reference!r} is not one of the scenario's stations {names}")
    if not (isinstance(precision_ns, (int, float)) and math.isfinite(precision_ns) and precision_ns > 0):
        raise InputError(f"precision_ns = {precision_ns!r} is not allowed; it must be a finite number > 0 ns")
    if not (math.isfinite(warmup_s) and warmup_s >= 0):
        raise InputError(f"warmup = {warmup_s!r} s is not allowed; it must be >= 0")
    time_grid_size(duration_s, step_s)  # the reported span alone must hold at least two steps
    return names, reference


def _check_timing_memory(n_sat: int, n_stations: int, n_t: int, with_geometry: bool = False,
                         method: str = "dense", n_backbone: int = 0, dense_samples: bool = True) -> bool:
    """The run fits the memory budget (one-line InputError otherwise); True (with a warning)
    when it is large enough to take a long time. ``with_geometry``: the samples keep their
    range and elevation (a fading channel); ``method``: the clock filter (``n_backbone``
    clocks in the Schmidt filter's backbone); ``dense_samples``: (S, G, T) link arrays."""
    n_clocks = n_sat + n_stations - 1
    geometry = n_sat * n_stations * n_t * GEOMETRY_BYTES_PER_SAMPLE if with_geometry and dense_samples else 0
    filter_bytes = None if method == "dense" else schmidt_memory_bytes(n_backbone, n_clocks - n_backbone)
    what = (f"{n_clocks:,} clocks in the filter" if method == "dense"
            else f"{n_clocks:,} clocks, {n_backbone:,} in the Schmidt filter's backbone")
    check_allocation(f"the timing run ({n_sat:,} satellites x {n_stations:,} stations x {n_t:,} time steps, {what})",
                     timing_memory_bytes(n_sat, n_stations, n_t, filter_bytes, dense_samples) + geometry,
                     "use fewer satellites or stations, a shorter span (days) or a longer step_s")
    if method != "dense":
        large = n_backbone > LARGE_BACKBONE_CLOCKS
        if large:
            warn_large(f"the Schmidt filter's backbone holds {n_backbone:,} clocks ({n_sat:,} satellites); each of "
                       f"the {n_t:,} steps costs (3 x {n_backbone:,})^2 operations per link, so this run may take a "
                       "long time")
        return large or n_stations > LARGE_STATIONS
    large = n_stations > LARGE_STATIONS or n_clocks > LARGE_FILTER_CLOCKS
    if large:
        warn_large(f"the clock filter holds {n_clocks:,} clocks ({n_stations:,} stations, {n_sat:,} satellites); "
                   f"each of the {n_t:,} steps costs (3 x {n_clocks:,})^3 operations, so this run may take a long time")
    return large


def simulate_truth_clocks(clocks, t_s, step_s: float, seeds) -> np.ndarray:
    """The true time error of each clock on the grid ``t_s`` [ns], shape (len(clocks), T).

    Each clock draws from its own seed (``seeds[k]``): its initial time error, frequency
    offset and drift from the filter's prior (:func:`_prior`: x0, y0, d0, in this order), then
    its power-law noise (:func:`~qcsnet.timing.noise.simulate_phase`, noise terms only) at
    ``step_s``; truth = x0 + y0 t + d0 t^2 / 2 + noise.
    """
    t = np.asarray(t_s, dtype=float)
    truth = np.empty((len(clocks), t.size))
    for k, c in enumerate(clocks):
        rng = np.random.default_rng(seeds[k])
        sx, sy, sd = _prior(c)
        x0, y0, d0 = rng.normal(0.0, 1.0, 3) * (sx, sy, sd)
        noise = simulate_phase(c.with_noise_only(), t.size, step_s, rng, deterministic=False) * NS
        truth[k] = x0 + y0 * t + 0.5 * d0 * t**2 + noise
    return truth


@dataclass(frozen=True, eq=False)
class Measurements:
    """The acquisition windows of every link sample, drawn once for the whole run.

    Attributes
    ----------
    windows : int
        Acquisition windows per step (step / acquisition_s, at least 1).
    successes : ndarray of int32, shape (S, G, T)
        Successful windows of each satellite-station sample (0 where not visible).
    sigma_window_ns : ndarray, shape (S, G, T)
        1-sigma offset error of one successful window [ns] (0 where not visible).
    noise : ndarray, shape (S, G, T)
        Standard-normal draw of each sample's measurement error (scaled by the filter's
        sigma of the mean of the successful windows).
    """

    windows: int
    successes: np.ndarray = field(repr=False)
    sigma_window_ns: np.ndarray = field(repr=False)
    noise: np.ndarray = field(repr=False)

    def variance_ns2(self, s: int, g: int, i: int) -> float:
        """Variance of the mean of the successful windows of sample (s, g, i) [ns^2]."""
        return (self.sigma_window_ns[s, g, i] ** 2) / self.successes[s, g, i]

    def links(self) -> np.ndarray:
        """(time, satellite, station) of every sample with a success, time-sorted, shape (L, 3)."""
        return np.argwhere(self.successes.transpose(2, 0, 1) > 0)

    def table(self) -> LinkTable:
        """The samples with a success as a :class:`~qcsnet.timing.link_table.LinkTable`."""
        t, s, g = self.links().T
        return LinkTable(t, s, g, self.sigma_window_ns[s, g, t] ** 2 / self.successes[s, g, t], self.noise[s, g, t])


def simulate_measurements(samples: LinkSamples, acquisition: AcquisitionSettings, step_s: float,
                          rng, fading=None) -> Measurements:
    """Successful windows of every visible link sample and their error (module docstring).

    The estimator surrogate gives each visible sample's success probability and error from
    its signal rates and the background at each receiver (uplink: station to satellite,
    the station's source as Alice, background at the satellite; downlink: at the station).
    ``rng`` draws, in this order: the successes of the visible samples (binomial over the
    step's windows, in (S, G, T) order), then a standard normal for every sample.

    ``fading``: the :class:`~qcsnet.network.link_budget.LinkBudget` when its channel fades
    (the samples then carry their geometry); ``rng`` first draws the fading factors (every
    group's uplink, then downlink), then each group's successes, then the normals.
    """
    up, down = samples.uplink_hz, samples.downlink_hz  # (S, G, T)
    windows = max(1, int(math.floor(step_s / acquisition.acquisition_s)))
    visible = samples.visible()
    bg_up, bg_down = samples.background_up_at(visible), samples.background_down_at(visible)
    n_ok = np.zeros(up.shape, dtype=np.int32)
    sigma_w_ns = np.zeros(up.shape)
    if fading is None:
        perf = _performance_in_chunks(acquisition, up[visible], down[visible], bg_up, bg_down)
        n_ok[visible] = rng.binomial(windows, np.clip(perf.success_probability, 0.0, 1.0))
        sigma_w_ns[visible] = perf.sigma_ps * 1e-3
    else:
        n_ok[visible], sigma_w_ns[visible] = _faded_windows(samples, visible, fading, acquisition, windows, rng,
                                                            bg_up, bg_down)
    noise_draw = rng.standard_normal(up.shape)
    return Measurements(windows, n_ok, sigma_w_ns, noise_draw)


def _faded_windows(samples, visible, link, acquisition, windows, rng, bg_up, bg_down):
    """(successes, error of one successful window [ns]) of the visible samples when each group
    of windows draws its own fading factor (module docstring). The successful windows of a
    step are combined with inverse-variance weights, as their estimated precisions allow:
    the returned error is sqrt(n_ok / sum_g k_g / sigma_g^2), so that Measurements' variance
    of the mean, error^2 / n_ok, is 1 / sum_g k_g / sigma_g^2 (a false alarm in a faded group
    barely counts)."""
    groups = min(windows, FADING_GROUPS)
    sizes = np.full(groups, windows // groups) + (np.arange(groups) < windows % groups)
    rng_m = samples.range_m[visible].astype(float)
    sin_el = np.sin(np.radians(samples.elevation_deg[visible].astype(float)))
    f_up = link.window_factors("uplink", rng_m, sin_el, rng, groups)
    f_down = link.window_factors("downlink", rng_m, sin_el, rng, groups)
    up, down = samples.uplink_hz[visible], samples.downlink_hz[visible]
    n_ok = np.zeros(up.shape, dtype=np.int64)
    weight = np.zeros(up.shape)  # sum of k_g / sigma_g^2 [1/ns^2]
    for g in range(groups):
        perf = _performance_in_chunks(acquisition, up * f_up[g], down * f_down[g], bg_up, bg_down)
        k = rng.binomial(int(sizes[g]), np.clip(perf.success_probability, 0.0, 1.0))
        sigma_ns = perf.sigma_ps * 1e-3
        usable = np.isfinite(sigma_ns) & (sigma_ns > 0)
        n_ok += np.where(usable, k, 0)
        weight += np.where(usable, k / np.where(usable, sigma_ns, 1.0) ** 2, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        sigma = np.where(n_ok > 0, np.sqrt(n_ok / weight), 0.0)
    return n_ok.astype(np.int32), sigma


@dataclass(frozen=True, eq=False)
class FilterRun:
    """The filter's output at every step, for each non-reference station.

    Attributes
    ----------
    time_error_ns, sigma_ns : ndarray, shape (G - 1, T)
        Steered time error (true clock minus the filter's estimate) and the filter's 1-sigma [ns].
    measured : ndarray of bool, shape (G - 1, T)
        Steps with a successful measurement at the station.
    """

    time_error_ns: np.ndarray
    sigma_ns: np.ndarray
    measured: np.ndarray


def run_filter(measurements: Measurements, truth_ns: np.ndarray, clocks, ground, step_s: float,
               noiseless: bool = False, progress: bool = False) -> FilterRun:
    """Kalman filter of all clocks over the steps, each station steered to its estimate.

    Parameters
    ----------
    measurements : Measurements
    truth_ns : ndarray, shape (len(clocks), T)
        True time error of each clock [ns] (:func:`simulate_truth_clocks`).
    clocks : sequence of ClockModel
        The non-reference stations' clocks (in the order of ``ground``), then the satellites'.
    ground : sequence of int
        Station index (the G axis of the samples) of each non-reference station.
    noiseless : bool
        Measurements without error.
    progress : bool
        A progress bar on a terminal.

    Each step: predict, then one update per satellite-station sample with a success
    (z = station clock - satellite clock + the noise of the mean of its successful windows;
    the reference station's clock is 0), then each station's time error and sigma.
    """
    T = truth_ns.shape[1]
    n_ground = len(ground)
    index = {g: k for k, g in enumerate(ground)}
    filt = ClockFilter([state_noise(c, step_s) for c in clocks], [_prior(c) for c in clocks], step_s)
    te = np.empty((n_ground, T))
    sig = np.empty((n_ground, T))
    measured = np.zeros((n_ground, T), dtype=bool)
    table = measurements if isinstance(measurements, LinkTable) else measurements.table()
    t_idx, sat, sta = table.time_index, table.satellite, table.station
    variance, noise = table.variance_ns2, table.noise
    cursor = 0
    for i in _steps(T, progress):
        if i:
            filt.predict()
        while cursor < len(t_idx) and t_idx[cursor] == i:
            s, g = int(sat[cursor]), int(sta[cursor])
            k_sat = n_ground + s
            a = index.get(g)  # None: the reference station
            r = 0.0 if noiseless else variance[cursor]
            x_station = truth_ns[a, i] if a is not None else 0.0
            z = x_station - truth_ns[k_sat, i] + (0.0 if noiseless else math.sqrt(r) * noise[cursor])
            cursor += 1
            filt.update(a, k_sat, z, r)
            if a is not None:
                measured[a, i] = True
        for a in range(n_ground):
            te[a, i] = truth_ns[a, i] - filt.time_error_ns(a)
            sig[a, i] = filt.sigma_ns(a)
    return FilterRun(te, sig, measured)


def run_schmidt_filter(table: LinkTable, truth_ns: np.ndarray, clocks, ground, step_s: float, backbone,
                       noiseless: bool = False, progress: bool = False) -> FilterRun:
    """:func:`run_filter` with the :class:`~qcsnet.timing.schmidt_filter.SchmidtClockFilter`.

    ``backbone``: bool per entry of ``clocks`` (the stations in it; every satellite must be).
    Each step: predict, one joint update by the backbone's links (the reference's and the
    backbone stations'), then each leaf by its own links of the step, jointly.
    """
    T = truth_ns.shape[1]
    n_ground = len(ground)
    mask = np.asarray(backbone, dtype=bool)
    filt = SchmidtClockFilter([state_noise(c, step_s) for c in clocks], [_prior(c) for c in clocks], step_s, mask)
    n_sta = int(max(max(ground, default=-1), int(table.station.max(initial=-1)))) + 1
    clock_of_station = np.full(n_sta, -1, dtype=np.int64)
    clock_of_station[np.asarray(ground, dtype=np.int64)] = np.arange(n_ground)
    a_clock = clock_of_station[table.station]  # -1: the reference station
    s_clock = n_ground + table.satellite
    t_idx = table.time_index
    r = np.zeros(len(table)) if noiseless else np.asarray(table.variance_ns2, dtype=float)
    z = np.where(a_clock >= 0, truth_ns[np.maximum(a_clock, 0), t_idx], 0.0)  # the station's clock (0: reference)
    z -= truth_ns[s_clock, t_idx]
    if not noiseless:
        z += np.sqrt(r) * table.noise
    leaf = (a_clock >= 0) & ~mask[np.maximum(a_clock, 0)]
    slot_a = np.where(a_clock >= 0, filt.slot[np.maximum(a_clock, 0)], -1)
    slot_s = filt.slot[s_clock]
    te = np.empty((n_ground, T))
    sig = np.empty((n_ground, T))
    measured = np.zeros((n_ground, T), dtype=bool)
    station_link = a_clock >= 0
    measured[a_clock[station_link], t_idx[station_link]] = True
    bounds = np.searchsorted(t_idx, np.arange(T + 1))
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1, user_api="blas"):  # small products: threads cost more than they give (and stay exact)
        _schmidt_steps(filt, T, bounds, leaf, slot_a, slot_s, z, r, truth_ns, n_ground, te, sig, progress)
    return FilterRun(te, sig, measured)


def _schmidt_steps(filt, T, bounds, leaf, slot_a, slot_s, z, r, truth_ns, n_ground, te, sig, progress):
    """The steps of :func:`run_schmidt_filter` (outputs written into ``te`` and ``sig``)."""
    for i in _steps(T, progress):
        if i:
            filt.predict()
        lo, hi = bounds[i], bounds[i + 1]
        if hi > lo:
            rows = np.arange(lo, hi)
            bb, lf = rows[~leaf[lo:hi]], rows[leaf[lo:hi]]
            if bb.size:
                filt.update_backbone(slot_a[bb], slot_s[bb], z[bb], r[bb])
            if lf.size:
                filt.update_leaves(slot_a[lf], slot_s[lf], z[lf], r[lf])
        te[:, i] = truth_ns[:n_ground, i] - filt.time_error_ns()[:n_ground]
        sig[:, i] = filt.sigma_ns()[:n_ground]


def summarize_station(station: str, time_error_ns, sigma_ns, measured, step_s: float,
                      precision_ns: float) -> StationTimeError:
    """The figures of one station's time-error series [ns] at ``step_s`` [s] (:class:`StationTimeError`)."""
    te = np.asarray(time_error_ns, dtype=float)
    err = np.abs(te)
    mtie = stability(te * 1e-9, step_s, REPORT_TAUS_S, "mtie") * NS
    tdev = stability(te * 1e-9, step_s, REPORT_TAUS_S, "tdev") * NS
    return StationTimeError(
        station=station,
        percent_within_precision=float(100.0 * np.mean(err <= precision_ns)),
        te_rms_ns=float(np.sqrt(np.mean(te ** 2))),
        te_p95_ns=float(np.quantile(err, 0.95)),
        te_p999_ns=float(np.quantile(err, 0.999)),
        te_max_ns=float(err.max()),
        filter_sigma_rms_ns=float(np.sqrt(np.mean(sigma_ns ** 2))),
        mtie_ns=_by_tau(mtie), tdev_ns=_by_tau(tdev),
        longest_unsynced_h=_longest_run_h(measured, step_s),
        n_measurements=int(measured.sum()))


def summarize(station_names, run: FilterRun, step_s: float, precision_ns: float) -> list:
    """:func:`summarize_station` of each station of ``run`` (names in the run's order)."""
    return [summarize_station(name, run.time_error_ns[a], run.sigma_ns[a], run.measured[a], step_s, precision_ns)
            for a, name in enumerate(station_names)]


def run_timing(constellation, stations, hardware, acquisition: AcquisitionSettings, ground_clock: ClockModel,
               satellite_clock: ClockModel, reference: str | None = None, duration_s=3 * 86_400.0,
               step_s=10.0, precision_ns=1.0, warmup_s=DEFAULT_WARMUP_S, seed=0, noiseless=False,
               j2=False, sky="paper", start_utc=None, clouds=None, progress=False, filter="auto",
               backbone_stations=None, visibility="dense") -> TimingResult:
    """Time error of every station against ``reference`` over ``duration_s`` (module docstring).

    Parameters
    ----------
    constellation : Constellation
    stations : sequence of GroundStation
        At least two; ``reference`` (default the first) defines time.
    hardware : LinkBudget or LinkHardware
        The links (bare hardware: the paper's channel); a fading channel is drawn per group
        of windows (module docstring).
    acquisition : AcquisitionSettings
        Settings of one acquisition window (jitter, resolution, dark counts, window length);
        its dark counts are the background at every receiver.
    ground_clock, satellite_clock : ClockModel
        Clocks of the non-reference stations and of every satellite.
    duration_s, step_s, warmup_s : float
        Reported span, step, and the span simulated before it while the filter converges [s].
    precision_ns : float
        The time-error budget [ns].
    seed : int
        Seed of the SeedSequence every clock and measurement draws from.
    noiseless : bool
        Measurements without error (a check: with perfect clocks the time error is 0).
    sky : {"paper", "night", "day-night", "weather"}
        The sky (:mod:`qcsnet.network.sky`): other than ``"paper"``, its background at both
        receivers of every link and time (``start_utc`` places the Sun) is added to the dark
        counts, and each window's surrogate sees it; ``"weather"`` also cuts cloudy stations' links
        (``clouds``: see :func:`qcsnet.network.runner.run_network`).
    progress : bool
        A progress bar over the filter's steps on stderr, when it is a terminal (always for a
        large filter). The results do not depend on it.
    filter : {"auto", "dense", "schmidt"}
        The clock filter: ``"dense"`` (every clock in one Kalman filter,
        :class:`~qcsnet.timing.clock_filter.ClockFilter`), ``"schmidt"`` (a backbone of the
        satellites, the reference and ``backbone_stations`` well-spread stations in a Kalman
        filter, the other stations leaves: :mod:`qcsnet.timing.schmidt_filter`) or ``"auto"``
        (dense up to ``LARGE_FILTER_CLOCKS`` clocks, else schmidt).
    backbone_stations : int, optional
        Stations besides the reference in the Schmidt filter's backbone (default
        ``DEFAULT_BACKBONE_STATIONS``; at least the number of other stations: every station,
        the dense filter's result to rounding).
    visibility : {"dense", "culled", "auto"}
        How the link samples are found: the (S, G, T) traces, or the culled passes' visible
        samples only (:func:`~qcsnet.timing.link_table.sparse_link_samples`; the paper's sky on
        a channel that does not fade). The culled path draws the same successes but its own
        measurement noise (:func:`~qcsnet.timing.link_table.simulate_sparse_measurements`).

    Notes
    -----
    The steps: :func:`simulate_truth_clocks`, :func:`simulate_measurements` on the link
    samples of :func:`~qcsnet.network.traces.connection_rates`, :func:`run_filter` and
    :func:`summarize` over the span after the warm-up.
    """
    names, reference = _check_timing_inputs(stations, reference, precision_ns, warmup_s, duration_s, step_s)
    n_t = time_grid_size(duration_s + warmup_s, step_s)
    link = as_link_budget(hardware)
    n_sat = constellation.n_satellites
    method = choose_filter(filter, n_sat + len(stations) - 1)
    chosen = _backbone(stations, names.index(reference), backbone_stations) if method == "schmidt" else None
    vis = choose_timing_visibility(visibility, n_sat, len(stations), n_t, sky, link.fades)
    large = _check_timing_memory(n_sat, len(stations), n_t, link.fades, method,
                                 n_sat + (0 if chosen is None else chosen.size - 1), vis == "dense")
    t = time_grid_s(duration_s + warmup_s, step_s)
    ground = [g for g in range(len(names)) if names[g] != reference]
    clocks = [ground_clock] * len(ground) + [satellite_clock] * n_sat  # stations, then satellites
    clock_seeds = np.random.SeedSequence(int(seed)).spawn(len(clocks) + 1)
    if vis == "culled":
        from qcsnet.timing.link_table import simulate_sparse_measurements, sparse_link_samples

        sparse = sparse_link_samples(constellation, stations, hardware, t, j2=j2, progress=progress or large)
        truth = simulate_truth_clocks(clocks, t, step_s, clock_seeds[:-1])
        measurements = simulate_sparse_measurements(sparse, acquisition, step_s,
                                                    np.random.default_rng(clock_seeds[-1]))
        del sparse  # the passes' rates: not needed by the filter
    else:
        samples = connection_rates(constellation, stations, hardware, t, j2=j2,
                                   background_up_hz=acquisition.dark_hz, background_down_hz=acquisition.dark_hz,
                                   with_geometry=link.fades)
        if sky != "paper":
            from qcsnet.network.sky import samples_under_sky

            samples, _ = samples_under_sky(samples, sky, start_utc, constellation, stations, hardware,
                                           acquisition.dark_hz, j2, clouds=clouds)
        truth = simulate_truth_clocks(clocks, t, step_s, clock_seeds[:-1])
        measurements = simulate_measurements(samples, acquisition, step_s, np.random.default_rng(clock_seeds[-1]),
                                             link if link.fades else None)
    if method == "dense":
        run = run_filter(measurements, truth, clocks, ground, step_s, noiseless, progress or large)
    else:
        table = measurements if isinstance(measurements, LinkTable) else measurements.table()
        del measurements
        in_backbone = set(chosen.tolist())
        mask = np.array([g in in_backbone for g in ground] + [True] * n_sat)
        run = run_schmidt_filter(table, truth, clocks, ground, step_s, mask, noiseless, progress or large)
    start = int(round(warmup_s / step_s))
    span = FilterRun(run.time_error_ns[:, start:], run.sigma_ns[:, start:], run.measured[:, start:])
    return TimingResult(summarize([names[g] for g in ground], span, step_s, precision_ns), reference, ground_clock,
                        satellite_clock, float(precision_ns), t[start:] - t[start], span.time_error_ns,
                        span.sigma_ns, span.measured, method, vis,
                        tuple(names[g] for g in chosen.tolist()) if chosen is not None else tuple(names))


def _backbone(stations, reference: int, n_extra) -> np.ndarray:
    """Indices of the backbone's stations: the reference and ``n_extra`` (default
    ``DEFAULT_BACKBONE_STATIONS``) others spread over the network (one-line InputError for a
    negative or non-integer count)."""
    from qcsnet.network.stations import stations_ecef

    n = DEFAULT_BACKBONE_STATIONS if n_extra is None else n_extra
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise InputError(f"backbone_stations = {n_extra!r} is not allowed; it must be an integer >= 0 (stations "
                         "besides the reference in the Schmidt filter's backbone)")
    g = stations_ecef(stations)
    return backbone_stations(g / np.linalg.norm(g, axis=1)[:, None], reference, 1 + int(n))
