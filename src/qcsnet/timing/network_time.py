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
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from qcsnet.budget import check_allocation
from qcsnet.errors import InputError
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
from qcsnet.timing.noise import simulate_phase
from qcsnet.timing.stability import stability

PRIOR_TIME_ERROR_NS = 1000.0  # initial time offset of every clock: 1 us (1 sigma), before any sync
PRIOR_FREQUENCY_DAYS = 1.0  # initial frequency uncertainty: the clock's ADEV at one day (1 sigma)
DEFAULT_WARMUP_S = 43_200.0  # filter converges over half a day before statistics start
LINK_BYTES_PER_SAMPLE = 40  # measurement arrays per satellite-station-time sample (counts, sigma, noise, masks)
SURROGATE_CHUNK = 4_096  # link samples evaluated by the surrogate at once (each holds an 801-point integrand)
SURROGATE_BYTES_PER_SAMPLE = 801 * 8 * 6  # working memory of one link sample in the surrogate
LARGE_FILTER_CLOCKS = 100  # clocks in the filter above which a run warns: each step costs (3 N)^3


def timing_memory_bytes(n_satellites: int, n_stations: int, n_times: int) -> float:
    """Peak memory of :func:`run_timing` [bytes]: the connection traces, the measurement arrays,
    every clock's simulated noise, the filter's covariance and one surrogate chunk."""
    sgt = float(n_satellites) * n_stations * n_times
    clocks = n_satellites + n_stations - 1
    noise = 8.0 * n_times * (clocks + 3 * n_stations) + 16.0 * 4 * n_times * 3  # truth, outputs, one FFT
    filt = 4 * 8.0 * (3 * clocks) ** 2  # P, F, Q and a product
    return (connection_memory_bytes(n_satellites, n_stations, n_times) + sgt * LINK_BYTES_PER_SAMPLE + noise + filt
            + min(sgt, SURROGATE_CHUNK) * SURROGATE_BYTES_PER_SAMPLE)


def _performance_in_chunks(acquisition, up, down):
    """:func:`performance_from_rates` over link samples in chunks (memory independent of their number;
    every sample is computed on its own, so the values are those of one call)."""
    if up.size <= SURROGATE_CHUNK:
        return performance_from_rates(acquisition, up, down)
    parts = [performance_from_rates(acquisition, up[i:i + SURROGATE_CHUNK], down[i:i + SURROGATE_CHUNK])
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
        Share of the span with |time error| <= the precision [%].
    te_rms_ns, te_p95_ns, te_p999_ns, te_max_ns : float
        RMS, 95th and 99.9th percentiles and maximum of |time error| [ns].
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
                        satellite_clock=self.satellite_clock.name, precision_ns=self.precision_ns)
        return ds


def _steps(n: int, large: bool):
    """range(n), with a progress bar on a terminal when the run is large."""
    if large:
        try:
            from tqdm import tqdm

            return tqdm(range(n), desc="timing steps", unit="step", disable=None, leave=False)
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


def run_timing(constellation, stations, hardware, acquisition: AcquisitionSettings, ground_clock: ClockModel,
               satellite_clock: ClockModel, reference: str | None = None, duration_s=3 * 86_400.0,
               step_s=10.0, precision_ns=1.0, warmup_s=DEFAULT_WARMUP_S, seed=0, noiseless=False,
               j2=False) -> TimingResult:
    """Time error of every station against ``reference`` over ``duration_s`` (module docstring).

    Parameters
    ----------
    constellation : Constellation
    stations : sequence of GroundStation
        At least two; ``reference`` (default the first) defines time.
    hardware : LinkHardware
    acquisition : AcquisitionSettings
        Settings of one acquisition window (jitter, resolution, dark counts, window length).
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
    """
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
    n_t = time_grid_size(duration_s + warmup_s, step_s)
    n_sat, n_clocks = constellation.n_satellites, constellation.n_satellites + len(stations) - 1
    check_allocation(f"the timing run ({n_sat:,} satellites x {len(stations):,} stations x {n_t:,} time steps, "
                     f"{n_clocks:,} clocks in the filter)", timing_memory_bytes(n_sat, len(stations), n_t),
                     "use fewer satellites or stations, a shorter span (days) or a longer step_s")
    large = len(stations) > LARGE_STATIONS or n_clocks > LARGE_FILTER_CLOCKS
    if large:
        warn_large(f"the clock filter holds {n_clocks:,} clocks ({len(stations):,} stations, {n_sat:,} satellites); "
                   f"each of the {n_t:,} steps costs (3 x {n_clocks:,})^3 operations, so this run may take a long time")
    t = time_grid_s(duration_s + warmup_s, step_s)
    start = int(round(warmup_s / step_s))
    rates = connection_rates(constellation, stations, hardware, t, j2=j2)
    up, down = rates["uplink_hz"], rates["downlink_hz"]  # (S, G, T)
    S, G, T = up.shape
    ground = [g for g in range(G) if names[g] != reference]
    # clocks: the non-reference stations, then the satellites
    clocks = [ground_clock] * len(ground) + [satellite_clock] * S
    index = {g: k for k, g in enumerate(ground)}
    ss = np.random.SeedSequence(int(seed))
    clock_seeds = ss.spawn(len(clocks) + 1)
    filt = ClockFilter([state_noise(c, step_s) for c in clocks], [_prior(c) for c in clocks], step_s)
    truth = np.empty((len(clocks), T))
    for k, c in enumerate(clocks):
        rng = np.random.default_rng(clock_seeds[k])
        sx, sy, sd = _prior(c)
        x0, y0, d0 = rng.normal(0.0, 1.0, 3) * (sx, sy, sd)
        noise = simulate_phase(c.with_noise_only(), T, step_s, rng, deterministic=False) * NS
        truth[k] = x0 + y0 * t + 0.5 * d0 * t**2 + noise
    # measurements: successful windows per (satellite, station, step) and their mean error
    rng = np.random.default_rng(clock_seeds[-1])
    windows = max(1, int(math.floor(step_s / acquisition.acquisition_s)))
    visible = up > 0
    perf = _performance_in_chunks(acquisition, up[visible], down[visible])
    n_ok = np.zeros(up.shape, dtype=np.int32)
    n_ok[visible] = rng.binomial(windows, np.clip(perf.success_probability, 0.0, 1.0))
    sigma_w_ns = np.zeros(up.shape)
    sigma_w_ns[visible] = perf.sigma_ps * 1e-3
    noise_draw = rng.standard_normal(up.shape)
    te = np.empty((len(ground), T))
    sig = np.empty((len(ground), T))
    measured = np.zeros((len(ground), T), dtype=bool)
    links = np.argwhere(n_ok.transpose(2, 0, 1) > 0)  # (time, satellite, station), time-sorted
    cursor = 0
    for i in _steps(T, large):
        if i:
            filt.predict()
        while cursor < len(links) and links[cursor, 0] == i:
            _, s, g = links[cursor]
            cursor += 1
            k_sat = len(ground) + s
            a = index.get(g)  # None: the reference station
            r = 0.0 if noiseless else (sigma_w_ns[s, g, i] ** 2) / n_ok[s, g, i]
            x_station = truth[a, i] if a is not None else 0.0
            z = x_station - truth[k_sat, i] + (0.0 if noiseless else math.sqrt(r) * noise_draw[s, g, i])
            filt.update(a, k_sat, z, r)
            if a is not None:
                measured[a, i] = True
        for a in range(len(ground)):
            te[a, i] = truth[a, i] - filt.time_error_ns(a)
            sig[a, i] = filt.sigma_ns(a)
    te, sig, measured, t_out = te[:, start:], sig[:, start:], measured[:, start:], t[start:] - t[start]
    summaries = []
    for a, g in enumerate(ground):
        err = np.abs(te[a])
        mtie = stability(te[a] * 1e-9, step_s, REPORT_TAUS_S, "mtie") * NS
        tdev = stability(te[a] * 1e-9, step_s, REPORT_TAUS_S, "tdev") * NS
        summaries.append(StationTimeError(
            station=names[g],
            percent_within_precision=float(100.0 * np.mean(err <= precision_ns)),
            te_rms_ns=float(np.sqrt(np.mean(te[a] ** 2))),
            te_p95_ns=float(np.quantile(err, 0.95)),
            te_p999_ns=float(np.quantile(err, 0.999)),
            te_max_ns=float(err.max()),
            filter_sigma_rms_ns=float(np.sqrt(np.mean(sig[a] ** 2))),
            mtie_ns=_by_tau(mtie), tdev_ns=_by_tau(tdev),
            longest_unsynced_h=_longest_run_h(measured[a], step_s),
            n_measurements=int(measured[a].sum())))
    return TimingResult(summaries, reference, ground_clock, satellite_clock, float(precision_ns), t_out, te, sig,
                        measured)
