"""Timing commands: ``qcsnet clock`` (a clock's stability and hold-over) and ``qcsnet timing``
(the network's time error against the reference over days)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from qcsnet.bounds import check_number
from qcsnet.cli.app import (
    app,
    date_option,
    echo_json,
    path_argument,
    path_option,
    printable,
    scenario_default,
    sky_option,
    sky_overrides,
)
from qcsnet.constants import MAX_SEED, PRECISION_RANGE_NS
from qcsnet.errors import InputError
from qcsnet.frames import SCENARIO_EPOCH_UTC
from qcsnet.output.files import output_set, write_netcdf
from qcsnet.output.plots import save_plot
from qcsnet.timing.schmidt_filter import DEFAULT_BACKBONE_STATIONS

PRECISION = typer.Option(1.0, "--precision-ns", help="Time-error budget [ns].")


def _default_window_ms() -> float:
    """The scenario's default acquisition window [ms]."""
    from qcsnet.scenario import AcquisitionConfig

    return AcquisitionConfig.model_fields["acquisition_s"].default * 1e3


def _precision(precision_ns: float) -> float:
    """A time-error budget [ns] in the range the scenario's ``precision_ns`` takes."""
    return check_number("precision_ns", precision_ns, *PRECISION_RANGE_NS, unit="ns", note="(1 ps to 1 ms)")


@app.command()
def clock(
    clock_name: str = typer.Option("csac", "--clock",
                                   help="Preset (csac, ocxo, rb, cs, hmaser) or a TOML file with a [clock] table."),
    precision_ns: float = PRECISION,
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (default: a table)."),
    out: Optional[Path] = path_option(None, help="Write clock.png (ADEV and time-error curves) and clock.nc here "
                                                 "(default: nothing written)."),
):
    """A clock's Allan deviation, free-running time error and hold-over at a precision."""
    from qcsnet.output.plots import plot_clock
    from qcsnet.timing import holdover_report, load_clock

    report = holdover_report(load_clock(clock_name), _precision(precision_ns))
    if out is not None:
        curves = report.curves()
        with output_set(out, "clock") as staged:
            write_netcdf(curves, staged / "clock.nc")
            save_plot(staged / "clock.png", plot_clock, curves)
    if as_json:
        echo_json(report.as_json())
        return
    c = report.clock
    typer.echo(f"clock {printable(c.name)}: {printable(c.source)}")
    typer.echo(f"{'tau s':>8} {'ADEV':>10} {'TE rms ns':>10} {'TE 95% ns':>10}")
    for t, a, r, p in zip(report.taus_s, report.adev, report.te_rms_ns, report.te_p95_ns, strict=True):
        typer.echo(f"{t:>8g} {a:>10.3g} {r:>10.3g} {p:>10.3g}")
    typer.echo(f"hold-over at {report.precision_ns:g} ns: {report.holdover_rms_s:.4g} s (rms), "
               f"{report.holdover_p95_s:.4g} s (95th percentile)")
    if out is not None:
        typer.echo(f"wrote {printable(Path(out) / 'clock.png')}")


@app.command()
def timing(
    scenario: Optional[Path] = path_argument(None, help="TOML scenario (default: the paper's CONUS design)."),
    reference: Optional[str] = typer.Option(None, help="Reference station (default: the scenario's timing.reference, "
                                                       "else its first station)."),
    ground_clock: Optional[str] = typer.Option(None, help="Clock of the other stations: preset or TOML file "
                                                          "(default: the scenario's timing.ground_clock, else "
                                                          "hmaser)."),
    satellite_clock: Optional[str] = typer.Option(None, help="Clock of every satellite: preset or TOML file "
                                                             "(default: the scenario's, else csac)."),
    days: Optional[float] = typer.Option(None, help="Reported span [days], after a warm-up of timing.warmup_days "
                                                    f"({scenario_default('days')})."),
    precision_ns: Optional[float] = typer.Option(None, "--precision-ns", help="Time-error budget [ns] (default: the "
                                                                              "scenario's acquisition.precision_ns, "
                                                                              "else 1)."),
    seed: Optional[int] = typer.Option(None, help="Seed of the clocks' noise and the measurements (default: the "
                                                  "scenario's timing.seed, else 0)."),
    sky: Optional[str] = sky_option(),
    date: Optional[str] = date_option(),
    weather_seeds: Optional[int] = typer.Option(None, help="With --sky weather: cloud draws (seeds [sky] seed, "
                                                "seed+1, ...; the clocks keep --seed) each station's figures are "
                                                "the mean of, with their spread (--json adds <figure>_seeds_std, "
                                                "_seeds_min, _seeds_max; N time-error runs) (default: the "
                                                "scenario's [sky] weather_seeds, else 1)."),
    filter_method: Optional[str] = typer.Option(None, "--filter", help="Clock filter: dense (every clock in one "
                                                "Kalman filter) | schmidt (a backbone of the satellites and "
                                                "--backbone-stations stations, the others leaves; scales to "
                                                "thousands of stations) | auto (dense up to 100 clocks). Default: "
                                                "the scenario's timing.filter, else auto."),
    backbone_stations: Optional[int] = typer.Option(None, help="Stations besides the reference in the Schmidt "
                                                    "filter's backbone, spread over the network (default: the "
                                                    "scenario's timing.backbone_stations, else "
                                                    f"{DEFAULT_BACKBONE_STATIONS})."),
    visibility: Optional[str] = typer.Option(None, help="How link samples are found: dense (every pair at every "
                                             "step) | culled (the visible passes only; paper sky) | auto (culled "
                                             "from 2e8 satellite x station x time samples). Default: the "
                                             "scenario's timing.visibility, else auto."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object per station (default: a table)."),
    out: Optional[Path] = path_option(None, help="Write timing.nc and one figure per station here (default: "
                                                 "nothing written)."),
):
    """Time error of every station's steered clock against the reference (Kalman filter of all clocks).

    The default scenario (3 days at 10 s) takes seconds, with progress on a terminal."""
    from qcsnet.output.plots import plot_time_error
    from qcsnet.scenario import load_scenario, run_timing_scenario

    if precision_ns is not None:
        _precision(precision_ns)
    table = {k: v for k, v in (("reference", reference), ("ground_clock", ground_clock), ("seed", seed),
                               ("filter", filter_method), ("backbone_stations", backbone_stations),
                               ("visibility", visibility))
             if v is not None}
    overrides = {"days": days, "satellite_clock": satellite_clock, "timing": table or None,
                 "acquisition": {"precision_ns": precision_ns} if precision_ns is not None else None,
                 "sky": sky_overrides(sky, date, weather_seeds)}
    cfg = load_scenario(scenario, overrides)
    result = run_timing_scenario(cfg, progress=True)
    seeds = result.weather_rows  # the weather sky over N > 1 cloud seeds: each station's mean and spread
    if out is not None:
        from qcsnet.output.files import check_unique, file_label

        ds = result.to_dataset()
        pngs = {s.station: f"time_error_{file_label(s.station)}.png" for s in result.stations}
        check_unique(pngs.values(), "time-error figures")
        with output_set(out, "timing", replaces=("time_error_*.png",)) as staged:
            write_netcdf(ds, staged / "timing.nc")
            for s in result.stations:
                save_plot(staged / pngs[s.station], plot_time_error, ds, station=s.station)
            if seeds:
                from qcsnet.output.files import atomic_write_text, rows_to_csv

                flat = [{k: v for k, v in r.items() if not isinstance(v, dict)} for r in seeds]
                atomic_write_text(staged / "timing_weather_seeds.csv", rows_to_csv(flat))
    clocks = {"reference": result.reference, "ground_clock": result.ground_clock.name,
              "satellite_clock": result.satellite_clock.name, "precision_ns": result.precision_ns}
    if as_json:
        echo_json([{**r, **clocks} for r in seeds] if seeds else [{**s.as_dict(), **clocks} for s in result.stations])
        return
    typer.echo(f"reference {printable(result.reference)}; ground clocks {printable(result.ground_clock.name)}, "
               f"satellite clocks {printable(result.satellite_clock.name)}; precision {result.precision_ns:g} ns")
    if result.filter_method != "dense" or result.visibility != "dense":
        typer.echo(f"filter {result.filter_method} ({len(result.backbone)} stations in the backbone); "
                   f"link samples {result.visibility}")
    if seeds:
        typer.echo(f"sky weather: mean (min-max) over {seeds[0]['weather_seeds']} cloud seeds ([sky] seed onward; "
                   "the clocks keep the timing seed)")
        typer.echo(f"{'station':<10} {'% within':>15} {'rms ns':>21} {'unsynced h':>17}")
        for r in seeds:
            typer.echo(f"{printable(r['station']):<10} {_spread(r, 'percent_within_precision', '.1f'):>15} "
                       f"{_spread(r, 'te_rms_ns', '.3f'):>21} {_spread(r, 'longest_unsynced_h', '.1f'):>17}")
    else:
        typer.echo(f"{'station':<10} {'% within':>9} {'rms ns':>8} {'p95 ns':>8} {'max ns':>8} {'filter ns':>10} "
                   f"{'unsynced h':>11}")
        for s in result.stations:
            typer.echo(f"{printable(s.station):<10} {s.percent_within_precision:>9.1f} {s.te_rms_ns:>8.3f} "
                       f"{s.te_p95_ns:>8.3f} {s.te_max_ns:>8.3f} {s.filter_sigma_rms_ns:>10.3f} "
                       f"{s.longest_unsynced_h:>11.1f}")
    if out is not None:
        typer.echo(f"wrote {printable(Path(out) / 'timing.nc')}")


def _spread(row: dict, figure: str, fmt: str) -> str:
    """A station's figure over the weather seeds: its mean (min-max)."""
    return (f"{row[figure]:{fmt}} ({row[figure + '_seeds_min']:{fmt}}-{row[figure + '_seeds_max']:{fmt}})")


@app.command("pass")
def pass_command(
    scenario: Optional[Path] = path_argument(None, help="TOML scenario (default: the paper's CONUS design)."),
    station: Optional[str] = typer.Option(None, help="Ground station (default: the scenario's first)."),
    satellite: Optional[int] = typer.Option(None, help="Satellite index in the scenario's constellation (default 0, "
                                                       "the first; not with --tle or a scenario's tle)."),
    tle: Optional[Path] = path_option(None, help="TLE file (two element lines) instead of the scenario's orbits "
                                                 "(default: the scenario's tle, else its circular orbits)."),
    date: Optional[str] = typer.Option(None, help="ISO 8601 UTC: the search start of a TLE pass (default: [sky] "
                                                  "start_utc, else its epoch); for the scenario's orbits, the date "
                                                  "of t = 0 (default: [sky] start_utc, else "
                                                  f"{SCENARIO_EPOCH_UTC}); the Sun's and the clouds' date under "
                                                  "--sky."),
    sky: Optional[str] = sky_option("other than paper, the pass is the next one above R_c at the sky's background "
                                    "(and clear), every window with its backgrounds"),
    acquisition_ms: Optional[float] = typer.Option(None, help="Window length [ms] (default: the scenario's "
                                                              "acquisition.acquisition_s, else "
                                                              f"{_default_window_ms():g} ms)."),
    compensation: str = typer.Option("orbit", help="none | linear | orbit, or several comma-separated, or all."),
    ephemeris_error_m: float = typer.Option(1.0, help="Orbit-determination error per axis [m] (1 sigma)."),
    ephemeris_error_mm_s: float = typer.Option(1.0, help="Velocity error per axis [mm/s] (1 sigma)."),
    estimator: str = typer.Option("matched-filter", help="matched-filter (alias best) | fft-emulated."),
    seed: int = typer.Option(0, help="Seed of the photons, clocks and ephemeris error."),
    search_h: float = typer.Option(24.0, help="How far ahead to search for a pass [h]."),
    max_windows: Optional[int] = typer.Option(None, help="Simulate only this many windows around closest approach "
                                                         "(default: every window of the pass, ~2,000 of 250 ms over "
                                                         "a 500 km pass: minutes per mode)."),
    dut1_s: Optional[float] = typer.Option(None, help="UT1 - UTC [s] of a TLE pass, |value| < 0.9 (default: the "
                                                      "bundled IERS table at the epoch)."),
    as_json: bool = typer.Option(False, "--json", help="Print the pass's figures as JSON, a list for several modes "
                                                       "(default: a summary)."),
    out: Optional[Path] = path_option(None, help="Write the per-window table (netCDF, CSV) and pass.png here "
                                                 "(default: nothing written)."),
):
    """Photon timestamps along the next pass of a satellite over a station: motion, light time, Sagnac,
    relativity and two-way asymmetry, and how the estimator compensates them.

    Every window is simulated photon by photon: a whole pass takes minutes per compensation
    mode (progress on a terminal); --max-windows 20 gives a quick look in well under a minute."""
    from qcsnet.output.files import atomic_write_text
    from qcsnet.output.plots import plot_pass
    from qcsnet.scenario import load_scenario, run_pass_scenario
    from qcsnet.timing.kinematics import read_tle
    from qcsnet.timing.pass_level import COMPENSATIONS, MAX_WINDOW_S, MAX_WINDOWS, MIN_WINDOW_S

    modes = [m.strip() for m in compensation.split(",")]
    for m in modes:
        if m not in COMPENSATIONS + ("all",):
            raise InputError(f"compensation = {m!r} is not known; allowed are {', '.join(COMPENSATIONS)}, all")
    modes = list(COMPENSATIONS) if "all" in modes else list(dict.fromkeys(modes))
    # ephemeris_error_m, the seed's sign and the window are PassSettings' own checks; the flags
    # given in other units than PassSettings' are checked here, so that the message names them
    # (the window: AcquisitionSettings would refuse a long one as acquisition_s first)
    check_number("ephemeris_error_mm_s", ephemeris_error_mm_s, 0)
    if acquisition_ms is not None:
        check_number("acquisition_ms", acquisition_ms, 0, lo_open=True, unit="ms")
        if not MIN_WINDOW_S <= acquisition_ms / 1e3 <= MAX_WINDOW_S:
            raise InputError(f"acquisition window = {acquisition_ms:g} ms is not allowed; it must be in "
                             f"[{MIN_WINDOW_S * 1e3:g}, {MAX_WINDOW_S * 1e3:g}] ms")
    check_number("search_h", search_h, 0, 24 * 30, lo_open=True, unit="h")
    if station is not None and not station.strip():
        raise InputError("station = '' is not allowed; give a station name of the scenario")
    if not 0 <= seed <= MAX_SEED:
        raise InputError(f"seed = {seed} is not allowed; it must be an integer in [0, 2**64 - 1]")
    if max_windows is not None and not 1 <= max_windows <= MAX_WINDOWS:
        raise InputError(f"max_windows = {max_windows!r} is not allowed; it must be an integer in [1, {MAX_WINDOWS:,}]")
    cfg = load_scenario(scenario, {"sky": sky_overrides(sky)})
    lines = read_tle(tle) if tle is not None else None
    passes, start = run_pass_scenario(cfg, station, satellite, lines, date, acquisition_ms, modes, ephemeris_error_m,
                                      ephemeris_error_mm_s, estimator, seed, search_h, max_windows=max_windows,
                                      dut1_s=dut1_s, progress=True)
    results = [(m, r, start) for m, r in zip(modes, passes, strict=True)]
    summaries = [{**r.summary(), "start_utc": start.isoformat().replace("+00:00", "Z")} for _, r, start in results]
    if out is not None:
        import xarray as xr

        with output_set(out, "pass", replaces=("pass_*.nc", "pass_*.csv")) as staged:
            for m, r, _ in results:
                ds = r.to_dataset()
                write_netcdf(ds, staged / f"pass_{m}.nc")
                atomic_write_text(staged / f"pass_{m}.csv", ds.to_dataframe().reset_index().to_csv(index=False))
            both = xr.concat([r.to_dataset().expand_dims(compensation=[m]) for m, r, _ in results], "compensation",
                             combine_attrs="drop_conflicts")
            save_plot(staged / "pass.png", plot_pass, both)
    if as_json:
        echo_json(summaries[0] if len(summaries) == 1 else summaries)
        return
    s0 = summaries[0]
    which = "from TLE" if lines is not None or cfg.tle is not None else (satellite or 0)
    typer.echo(f"pass of satellite {which} over {printable(s0['station'])}: start {s0['start_utc']}, "
               f"{s0['duration_s']:.0f} s, max elevation {s0['max_elevation_deg']:.1f} deg, min range "
               f"{s0['min_range_km']:.0f} km, peak range "
               f"rate {s0['peak_range_rate_m_s']:.0f} m/s")
    typer.echo(f"two-way asymmetry up to {s0['max_asymmetry_ns']:.1f} ns; range curvature over one window up to "
               f"{s0['max_curvature_residual_ns']:.3g} ns; satellite - ground clock rate {s0['relativistic_rate']:.3g}")
    if "sky" in s0:
        typer.echo(f"sky {s0['sky']}: the Sun at {s0['sun_elevation_min_deg']:.1f} to "
                   f"{s0['sun_elevation_max_deg']:.1f} deg; mean background {s0['background_up_hz']:.3g} /s at the "
                   f"satellite, {s0['background_down_hz']:.3g} /s at the station")
    for s in summaries:
        rms = "-" if s["rms_error_ps"] is None else f"{s['rms_error_ps']:.2f}"
        bias = "-" if s["bias_ps"] is None else f"{s['bias_ps']:+.2f}"
        crb = "-" if s["crb_rms_ps"] is None else f"{s['crb_rms_ps']:.2f}"
        typer.echo(f"{s['compensation']:>7}: {s['windows']} windows, {100 * s['success_rate']:.1f}% within 1 ns, "
                   f"rms {rms} ps, bias {bias} ps (CRB {crb} ps)")
    if out is not None:
        typer.echo(f"wrote {printable(Path(out) / 'pass.png')}")
