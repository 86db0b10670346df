"""``run_scenario``: the one place a validated scenario becomes a network run.

The CLI, sweeps, the report, the studies and the calibration tool all call it, so the
cut-off rate (``rc = "auto"`` included) and every other setting are resolved the same way.
"""

from __future__ import annotations

from qcsnet.cutoff import estimator_options, find_threshold, resolve_rc
from qcsnet.errors import InputError
from qcsnet.frames import SCENARIO_EPOCH_UTC, parse_utc
from qcsnet.network.runner import NetworkResult, run_network
from qcsnet.scenario.schema import NetworkScenario
from qcsnet.timing.clocks import load_clock

__all__ = ["check_runs_circular_orbits", "check_timing_scenario", "pass_link", "pass_sky", "run_pass_scenario",
           "run_scenario", "run_timing_scenario", "scenario_cutoff", "scenario_rc_hz", "scenario_tau_s"]


def scenario_rc_hz(cfg: NetworkScenario, progress: bool = False) -> list[float]:
    """The scenario's cut-off rates [1/s]; ``"auto"`` derived from its ``[acquisition]`` table
    (:func:`scenario_cutoff`)."""
    cutoff = scenario_cutoff(cfg, progress)
    return resolve_rc(cfg.rc, cfg.build_acquisition()) if cutoff is None else [cutoff.ebit_rate_hz]


def scenario_cutoff(cfg: NetworkScenario, progress: bool = False):
    """The cut-off search behind ``rc = "auto"`` (None for given rates): a
    :class:`~qcsnet.cutoff.CutoffResult` from ``acquisition.trials`` Monte Carlo trials per
    bisection step with ``acquisition.estimator`` at ``acquisition.precision_ns``.

    The search is deterministic (seeded), so its result is computed once per process for
    given settings and reused (a network run after its own ``rc`` report, a panel of
    traces). ``progress``: Monte Carlo progress bars on stderr, when it is a terminal.
    """
    if cfg.rc != "auto":
        return None
    a = cfg.acquisition
    key = (cfg.build_acquisition(), a.estimator, a.trials, a.round_trip_tol_ps, a.precision_ns)
    if key not in _CUTOFFS:
        _CUTOFFS[key] = find_threshold(key[0], precision_ns=a.precision_ns, method=a.estimator, trials=a.trials,
                                       progress=progress, **estimator_options(a.estimator, a.round_trip_tol_ps))
    return _CUTOFFS[key]


_CUTOFFS: dict = {}  # scenario_cutoff's results: (settings, estimator, trials, tolerance, precision) -> CutoffResult


def check_runs_circular_orbits(cfg: NetworkScenario, command: str) -> None:
    """Refuse a scenario's ``tle``, which only ``qcsnet pass`` reads: a network, timing or traces
    run uses the circular orbits and would ignore it (a one-line InputError naming the key)."""
    if cfg.tle is not None:
        raise InputError(f"tle = {cfg.tle[0][:24]!r}...: a {command} run uses the scenario's circular orbits "
                         "(altitude_km and tilt_deg, walker or planes) and would ignore the TLE, which only "
                         "`qcsnet pass` reads; remove tle from the scenario, or run `qcsnet pass`")


def scenario_tau_s(cfg: NetworkScenario) -> list[float]:
    """The scenario's hold-over times [s]; ``"auto"``: the satellite clock's rms hold-over at
    ``acquisition.precision_ns`` (capped at the simulated span, beyond which it changes nothing)."""
    if cfg.tau_s != "auto":
        return list(cfg.tau_s)
    holdover = load_clock(cfg.satellite_clock).holdover_s(cfg.acquisition.precision_ns * 1e-9, "rms")
    return [min(holdover, cfg.days * 86400.0)]


def check_timing_scenario(cfg: NetworkScenario) -> None:
    """The checks of a timing run that the schema alone cannot make: one constellation, a
    reference among at least two stations (a one-line InputError otherwise)."""
    if len(cfg.altitude_km) != 1 and not cfg.planes:
        raise InputError(f"altitude_km = {cfg.altitude_km}: a timing run takes one constellation; give one altitude")
    names = [s.name for s in cfg.build_stations()]
    if len(names) < 2:
        raise InputError(f"stations: {len(names)} given; time transfer needs a reference and another station")
    if cfg.timing.reference is not None and cfg.timing.reference not in names:
        raise InputError(f"reference = {cfg.timing.reference!r} is not one of the scenario's stations {names}")


def run_timing_scenario(cfg: NetworkScenario, satellite_clock: str | None = None, progress: bool = False):
    """The network's time error for a scenario (``qcsnet timing``): one constellation (one
    ``altitude_km``), the ``[timing]`` table's reference and clocks, ``satellite_clock``
    (default ``csac``, the paper's), ``acquisition`` settings and precision, ``days``.

    Returns
    -------
    qcsnet.timing.network_time.TimingResult
    """
    from qcsnet.timing.network_time import run_timing

    check_timing_scenario(cfg)
    check_runs_circular_orbits(cfg, "timing")
    constellations = cfg.build_constellations()
    sat = satellite_clock or cfg.satellite_clock or DEFAULT_SATELLITE_CLOCK
    a, tm = cfg.acquisition, cfg.timing
    sky = {k: v for k, v in _sky_options(cfg).items() if k != "dark_hz"}

    def one(options):
        return run_timing(next(iter(constellations.values())), cfg.build_stations(), cfg.build_link(),
                          cfg.build_acquisition(), load_clock(tm.ground_clock), load_clock(sat),
                          reference=tm.reference, duration_s=cfg.days * 86400.0, step_s=cfg.step_s,
                          precision_ns=a.precision_ns, warmup_s=tm.warmup_days * 86400.0, seed=tm.seed, j2=cfg.j2,
                          progress=progress, filter=tm.filter, backbone_stations=tm.backbone_stations,
                          visibility=tm.visibility, **options)

    n_seeds = cfg.sky.weather_seeds if cfg.sky_model == "weather" else 1
    if n_seeds == 1:
        return one(sky)
    from dataclasses import replace

    from qcsnet.timing.weather_seeds import weather_seed_rows

    results = [one({**sky, "clouds": replace(sky["clouds"], seed=sky["clouds"].seed + k)}) for k in range(n_seeds)]
    return replace(results[0], weather_rows=weather_seed_rows(results))


def run_scenario(cfg: NetworkScenario | None = None, keep_traces: bool = False,
                 progress: bool = False, visibility: str = "dense", pairs: str | None = None, executor=None,
                 blocks: int = 1) -> NetworkResult:
    """Run a network scenario (the defaults: the paper's contiguous-US design).

    Parameters
    ----------
    cfg : NetworkScenario, optional
        A validated scenario (:func:`qcsnet.scenario.load_scenario`).
    keep_traces : bool
        Keep the connection traces (an xarray Dataset per altitude) in the result.
    progress : bool
        Progress bars (the ``rc = "auto"`` search, the figure rows) on stderr, when it is a
        terminal; the results do not depend on it.
    visibility : {"dense", "culled", "auto"}
        How passes are found (:func:`~qcsnet.network.runner.run_network`); the figures are
        the same, culled runs add per-station figures.
    pairs : str, optional
        The station pairs with figures (:func:`~qcsnet.network.global_run.select_pairs`).
    executor, blocks : optional
        A culled run split into ``blocks`` time blocks on this executor (same figures).

    Returns
    -------
    NetworkResult
        Its figures record the cut-off rate and hold-over used (the derived ones for
        ``rc = "auto"`` and ``tau_s = "auto"``).
    """
    cfg = cfg if cfg is not None else NetworkScenario()
    check_runs_circular_orbits(cfg, "network")
    if cfg.tle_catalogue is not None:
        constellations = dict([cfg.build_catalogue()])
        _check_catalogue_run(cfg, visibility, keep_traces, executor, blocks)
        visibility = "culled"
    else:
        constellations = cfg.build_constellations()
    return run_network(constellations, cfg.build_stations(), cfg.build_link(),
                       rc_hz=scenario_rc_hz(cfg, progress), tau_s=scenario_tau_s(cfg), duration_s=cfg.days * 86400.0,
                       step_s=cfg.step_s, j2=cfg.j2, loss_average=cfg.loss_average, keep_traces=keep_traces,
                       progress=progress, visibility=visibility, pairs=pairs, executor=executor, blocks=blocks,
                       **_sky_options(cfg),
                       **({"weather_seeds": cfg.sky.weather_seeds} if cfg.sky_model == "weather" else {}))


def _check_catalogue_run(cfg: NetworkScenario, visibility: str, keep_traces: bool, executor, blocks: int) -> None:
    """A TLE catalogue runs culled (its positions feed the k-d tree sieve), in this process,
    without dense traces, under the paper's sky: a one-line InputError otherwise."""
    where = f"tle_catalogue = {cfg.tle_catalogue!r}"
    if visibility not in ("culled", "auto"):
        raise InputError(f"visibility = {visibility!r} is not allowed with {where}: a catalogue runs culled; give "
                         "visibility culled")
    if keep_traces:
        raise InputError(f"traces are not allowed with {where}: its pass tables hold the passes; leave --traces "
                         "out")
    if executor is not None or blocks > 1:
        raise InputError(f"an executor is not allowed with {where} yet: its passes run in this process; give "
                         "executor serial")
    if cfg.sky_model != "paper":
        raise InputError(f"sky = {cfg.sky_model!r} is not allowed with {where}: the culled path models the paper's "
                         "sky only; give sky paper, or leave the [sky] table out")


def _sky_options(cfg: NetworkScenario) -> dict:
    """run_network's sky keywords: none under the paper's sky (its call stays the paper's)."""
    if cfg.sky_model == "paper":
        return {}
    out = {"sky": cfg.sky_model, "start_utc": cfg.sky.start_utc, "dark_hz": cfg.acquisition.dark_hz}
    if cfg.sky_model == "weather":
        from qcsnet.network.clouds import CloudModel, climatology_clear_fractions

        cf = cfg.sky.clear_fraction
        out["clouds"] = CloudModel(climatology_clear_fractions(cfg.build_stations()) if cf is None else cf,
                                   cfg.sky.cloud_spell_h, cfg.sky.cloud_correlation_km, cfg.sky.seed)
    return out


DEFAULT_SATELLITE_CLOCK = "csac"  # the paper's on-board clock, when a scenario names none
PASS_SEARCH_H = 24.0  # how far ahead a pass is searched [h]


def pass_link(cfg: NetworkScenario, station: str | None = None, satellite: int | None = None, tle=None, date=None,
              dut1_s: float | None = None):
    """The satellite-station link of a pass (``qcsnet pass``): the scenario's circular orbits
    (satellite by index, None: the first, the paper's spherical Earth) or a TLE ``(line1, line2)``
    (given, or the scenario's ``tle``; a WGS-84 station and UT1 - UTC ``dut1_s`` [s], None: the
    bundled IERS table at the epoch); the station by name (default the first). An option of the
    other form is refused: ``satellite`` with a TLE, ``dut1_s`` with the circular orbits.

    Returns (PassLink, epoch datetime of t = 0, station name).
    """
    from qcsnet.frames import Epoch, local_vertical, station_ecef, utc_from_julian_date
    from qcsnet.timing.kinematics import CircularOrbit, RotatingStation, TLEOrbit
    from qcsnet.timing.pass_level import PassLink

    stations = {s.name: s for s in cfg.build_stations()}
    name = next(iter(stations)) if station is None else station
    if name not in stations:
        raise InputError(f"station = {name!r} is not one of the scenario's stations {list(stations)}")
    g = stations[name]
    hardware = cfg.build_link()
    when = parse_utc(date)
    if when is None and cfg.sky is not None and cfg.sky.start_utc is not None:  # the scenario's own date
        when = parse_utc(cfg.sky.start_utc, "start_utc")
    if tle is not None:
        if satellite is not None:
            raise InputError(f"satellite = {satellite!r}: --satellite picks one of the scenario's circular orbits "
                             "and does not apply to a TLE pass (the TLE is the satellite)")
        orbit = TLEOrbit.from_lines(*tle)
        epoch = when or utc_from_julian_date(orbit.epoch_jd)
        t0 = Epoch.at(epoch, dut1_s)  # UT1 - UTC at t = 0, held over the pass search (it drifts < 5 ms a day)
        orbit = TLEOrbit.from_lines(*tle, epoch_jd=t0.jd_utc)
        site = RotatingStation(tuple(station_ecef(g.lat_deg, g.lon_deg, g.altitude_m, earth="wgs84")),
                               epoch_jd=orbit.epoch_jd, dut1_s=t0.dut1_s,
                               normal_ecef=tuple(local_vertical(g.lat_deg, g.lon_deg, earth="wgs84")))
        return PassLink(orbit, site, hardware, True), epoch, name  # SGP4 includes J2: so do the clock rates
    if dut1_s is not None:
        raise InputError(f"dut1_s = {dut1_s!r}: --dut1-s applies to TLE passes only; the scenario's circular "
                         "orbits turn the Earth from their node longitudes at t = 0")
    constellations = cfg.build_constellations()
    if len(constellations) != 1:
        raise InputError(f"altitude_km = {list(constellations)}: a pass takes one constellation; give one altitude")
    constellation = next(iter(constellations.values()))
    satellite = 0 if satellite is None else satellite
    if not (isinstance(satellite, int) and 0 <= satellite < constellation.n_satellites):
        raise InputError(f"satellite = {satellite!r} is not allowed; the scenario has satellites 0 to "
                         f"{constellation.n_satellites - 1}")
    rad, inc, raan, u0, _ = constellation.elements()
    orbit = CircularOrbit(float(rad[satellite]), float(inc[satellite]), float(raan[satellite]),
                          float(u0[satellite]), cfg.j2)
    site = RotatingStation(tuple(station_ecef(g.lat_deg, g.lon_deg, g.altitude_m, earth="sphere").ravel()))
    return PassLink(orbit, site, hardware, cfg.j2), when or parse_utc(SCENARIO_EPOCH_UTC), name


def pass_sky(cfg: NetworkScenario, station: str, epoch, dut1_s: float | None = None, search_s: float = 0.0):
    """The scenario's sky over a pass of ``station`` whose t = 0 is ``epoch`` (a datetime): a
    :class:`~qcsnet.timing.pass_sky.PassSky` (:mod:`qcsnet.timing.pass_sky`). Under ``"weather"``
    the station's clouds are the network run's first seed: every station's series on the
    scenario's grid from ``epoch``, lengthened to ``search_s`` [s] when the search reaches beyond
    the scenario's days. ``dut1_s``: UT1 - UTC [s] of the Sun's Earth rotation angle (None: the
    bundled table, as the network level takes it)."""
    from qcsnet.frames import Epoch
    from qcsnet.network.sun import check_sun_date
    from qcsnet.network.traces import time_grid_s
    from qcsnet.timing.pass_sky import PassSky

    check_sun_date(epoch, "date")
    t0 = Epoch.at(epoch, dut1_s)
    options = _sky_options(cfg)
    if cfg.sky_model != "weather":
        return PassSky(cfg.sky_model, t0, options["dark_hz"])
    stations = cfg.build_stations()
    t = time_grid_s(max(cfg.days * 86400.0, search_s + PASS_SEARCH_MARGIN_S), cfg.step_s)
    cloudy = options["clouds"].cloudy(stations, t, t0.utc.isoformat())
    return PassSky("weather", t0, options["dark_hz"], t, cloudy[[s.name for s in stations].index(station)])


PASS_SEARCH_MARGIN_S = 3600.0  # the clouds' grid reaches an hour past the pass search, for the pass's end


def run_pass_scenario(cfg: NetworkScenario, station=None, satellite=None, tle=None, date=None, acquisition_ms=None,
                      compensation="orbit", ephemeris_error_m=1.0, ephemeris_error_mm_s=1.0,
                      estimator="matched-filter", seed=0, search_h=PASS_SEARCH_H, velocity_error_m_s=None,
                      workers=None, max_windows=None, dut1_s=None, progress=False):
    """Find the next pass of a satellite over a station and simulate every window along it.

    ``compensation`` is one mode, or a sequence of modes run on the same pass (the link, the
    cut-off rate and the pass are found once). ``satellite``: index in the scenario's
    constellation (None: the first; refused with a TLE). ``dut1_s``: UT1 - UTC [s] of a TLE pass
    (None: the bundled IERS table; refused for the circular orbits; see :func:`pass_link`).
    ``progress``: a progress bar over each mode's windows on stderr, when it is a terminal
    (the results do not depend on it).

    Returns
    -------
    (PassResult or list of PassResult, start datetime of the pass)
    """
    import datetime as dt
    from dataclasses import replace

    from qcsnet.timing.pass_level import PassSettings, find_pass, simulate_pass

    link, epoch, name = pass_link(cfg, station, satellite, tle if tle is not None else cfg.tle, date, dut1_s)
    acq = cfg.build_acquisition()
    if acquisition_ms is not None:
        acq = replace(acq, acquisition_s=float(acquisition_ms) / 1e3)
    rc = scenario_rc_hz(cfg, progress)[0]
    if cfg.sky_model != "paper":  # the sky's backgrounds and clouds on the link; R_c follows the background
        from qcsnet.links import BackgroundCutoff

        link = replace(link, sky=pass_sky(cfg, name, epoch, dut1_s, search_h * 3600.0))
        rc = BackgroundCutoff.from_table(rc, acq.dark_hz)
    modes = [compensation] if isinstance(compensation, str) else list(compensation)
    clocks = load_clock(cfg.timing.ground_clock), load_clock(cfg.satellite_clock or DEFAULT_SATELLITE_CLOCK)
    settings = [PassSettings(acq, m, ephemeris_error_m, ephemeris_error_mm_s * 1e-3, velocity_error_m_s, estimator,
                             *clocks, seed=seed) for m in modes]
    aos, los = find_pass(link, 0.0, search_h * 3600.0, rc, min_duration_s=0.0, background_up_hz=acq.dark_hz)
    start = stop = None
    if max_windows is not None:  # the windows centred on closest approach
        import numpy as np

        t = np.linspace(aos, los, 2001)
        tca = float(t[np.argmin(link.look(t)[0])])
        half = 0.5 * max_windows * acq.acquisition_s
        start, stop = max(aos, tca - half), min(los, tca + half + 0.5 * acq.acquisition_s)
    results = [simulate_pass(link, st, aos, los, name, start_s=start, stop_s=stop, workers=workers,
                             progress=progress)
               for st in settings]
    return (results[0] if isinstance(compensation, str) else results), epoch + dt.timedelta(seconds=aos)
