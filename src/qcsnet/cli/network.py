"""``qcsnet network``: run a scenario, print its figures (the paper's Table II layout) and
save them with its traces."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from qcsnet.cli.app import (
    app,
    date_option,
    echo_json,
    load_scenario_with,
    path_argument,
    path_option,
    printable,
    scenario_default,
    scenario_overrides,
    sky_option,
    sky_overrides,
)
from qcsnet.cutoff import LOSS_SEARCH_DB, LOSS_TOLERANCE_DB, NETWORK_SUCCESS
from qcsnet.errors import InputError
from qcsnet.network.metrics import DAY_NIGHT_COLUMNS, FIGURE_COLUMNS
from qcsnet.output.files import atomic_write_text, ensure_dir, rows_to_csv, write_netcdf
from qcsnet.scenario import run_scenario, scenario_cutoff, to_toml

NO_LOSS = "—"  # a mean loss over no synchronised sample
NEVER = "never"  # the longest gap of a pair that never synchronises
LEGEND = (f"{NO_LOSS}: no synchronised sample, so no mean loss; {NEVER}: the pair never synchronises in the span "
          "(null in --json)")


def _fmt_loss(v):
    return NO_LOSS if not math.isfinite(v) else f"{v:.0f}"


def _fmt_pct(v):
    return f"{v:.1f}" if v < 10 else f"{v:.0f}"


def _spread(r, name: str, fmt) -> str:
    """A figure's cell: its value, or under the weather sky its mean±std over the seeds."""
    std = getattr(r, f"{name}_seeds_std", None)
    return fmt(getattr(r, name)) + ("" if std is None or not math.isfinite(std) else f"±{fmt(std)}")


def format_network_table(figures) -> str:
    """The paper's table layout: one block per (altitude, R_c, tau); a legend line below
    when a pair never synchronises (its losses and gap are undefined); under the weather sky
    a line first saying over how many cloud seeds the mean±std are."""
    lines = []
    n_seeds = getattr(figures[0], "weather_seeds", None) if figures else None
    if n_seeds is not None:
        lines.append(f"sky weather: mean±sample std over {n_seeds} cloud seeds ([sky] seed onward; losses and gaps "
                     "over the seeds where the pair synchronises; --json adds _seeds_std, _seeds_min, _seeds_max)"
                     if n_seeds > 1 else
                     "sky weather: one cloud seed ([sky] seed; --weather-seeds N gives the mean±std of N)")
    key = None
    undefined = False
    for r in figures:
        k = (r.altitude_km, r.rc_ebits_s, r.tau_s)
        if k != key:
            key = k
            lines.append("")
            lines.append(f"h = {k[0]:g} km, Rc = {k[1]:g} ebits/s, tau = {k[2]:g} s")
            lines.append(f"{'GS1/GS2':<10} {'uplink dB':>10} {'downlink dB':>12} {'% connected':>12} "
                         f"{'longest gap h':>14}")
        losses = (r.uplink_loss_db_gs1, r.uplink_loss_db_gs2, r.downlink_loss_db_gs1, r.downlink_loss_db_gs2)
        undefined |= not all(math.isfinite(v) for v in (*losses, r.longest_gap_h))
        up = f"{_fmt_loss(r.uplink_loss_db_gs1)}/{_fmt_loss(r.uplink_loss_db_gs2)}"
        down = f"{_fmt_loss(r.downlink_loss_db_gs1)}/{_fmt_loss(r.downlink_loss_db_gs2)}"
        gap = NEVER if not math.isfinite(r.longest_gap_h) else _spread(r, "longest_gap_h", "{:.1f}".format)
        lines.append(f"{printable(r.pair):<10} {up:>10} {down:>12} {_spread(r, 'percent_connected', _fmt_pct):>12} "
                     f"{gap:>14}")
    if undefined:
        lines.extend(["", LEGEND])
    return "\n".join(lines).lstrip("\n")


def format_station_summary(station_rows) -> str:
    """A culled run without pair figures: per (altitude, R_c), the spread of the stations'
    figures (``stations.csv`` of ``--out`` holds every row)."""
    import numpy as np

    groups: dict = {}
    for r in station_rows:
        groups.setdefault((r["altitude_km"], r["rc_ebits_s"]), []).append(r)
    lines = []
    for (alt, rc), rows in groups.items():
        pc = np.array([r["percent_connected"] for r in rows])
        gap = np.array([r["longest_gap_s"] for r in rows]) / 3600.0
        ppd = np.array([r["passes_per_day"] for r in rows])
        worst = rows[int(np.argmax(gap))]["station"]  # inf (never connected) is the longest
        longest = NEVER if not np.isfinite(gap.max()) else f"{gap.max():.1f} h"
        lines.append(f"h = {alt:g} km, Rc = {rc:g} ebits/s: {len(rows):,} stations, % connected min/median/max "
                     f"{pc.min():.1f}/{np.median(pc):.1f}/{pc.max():.1f}, longest gap {longest} "
                     f"({printable(worst)}), passes/day median {np.median(ppd):.1f}")
    lines.append("no pair figures (--pairs none, or a culled run above 200 stations without --pairs); per-station "
                 "figures in --out's stations.csv")
    return "\n".join(lines)


def bisection_step_db(lo_db: float = LOSS_SEARCH_DB[0], hi_db: float = LOSS_SEARCH_DB[1],
                      tol_db: float = LOSS_TOLERANCE_DB) -> float:
    """Width of the loss bracket the cut-off bisection ends with [dB] (it halves the search
    range until it is at most the tolerance): the resolution of a derived R_c."""
    width = hi_db - lo_db
    while width > tol_db:
        width /= 2
    return width


def describe_auto_rc(cfg, cutoff) -> str:
    """The text of an ``rc = "auto"`` cut-off: the rate, how it was searched (trials, estimator,
    precision), its resolution and the Monte Carlo uncertainty of the success behind it."""
    from scipy.stats import beta

    a = cfg.acquisition
    step = bisection_step_db()
    k = round(cutoff.success_pct / 100 * a.trials)
    lo = float(beta.ppf(0.025, k, a.trials - k + 1)) if k > 0 else 0.0
    hi = float(beta.ppf(0.975, k + 1, a.trials - k)) if k < a.trials else 1.0
    return (f"rc = auto: R_c = {cutoff.ebit_rate_hz:.1f} ebits/s at {cutoff.link_loss_db:.2f} dB, the highest link "
            f"loss at which >= {100 * NETWORK_SUCCESS:g}% of {a.trials} Monte Carlo trials (acquisition.trials) land "
            f"within {a.precision_ns:g} ns with {a.estimator}; {k}/{a.trials} did (95% interval of the success "
            f"{100 * lo:.1f}-{100 * hi:.1f}%). Resolution: the bisection's {step:.2f} dB step, "
            f"{100 * (1 - 10 ** (-step / 10)):.1f}% in R_c. A Monte Carlo estimate: another seed or trial count "
            "(`qcsnet threshold` uses 100) moves it by a step or more (see --help).")


def write_network_outputs(cfg, result, out: Path) -> None:
    """``--out``: the scenario, the figures (CSV, netCDF) and the traces of each altitude, as
    one set (:func:`~qcsnet.output.files.output_set`: a rerun leaves no other run's traces)."""
    from qcsnet.output.files import check_unique, number_label, output_set

    names = {alt: f"traces_{number_label(alt)}km" for alt in result.traces}
    check_unique(names.values(), "traces files")
    rows = result.rows()
    # refuses pairs that share a name before anything is written; no pairs (--pairs none): no figures.nc
    figures = result.to_dataset() if rows else None
    with output_set(out, "network", replaces=("traces_*km.nc", "traces_*km.csv", "passes_*km.csv",
                                              "passes_*km.nc")) as staged:
        atomic_write_text(staged / "scenario.toml", to_toml(cfg))
        atomic_write_text(staged / "figures.csv", rows_to_csv(rows, None if rows else FIGURE_COLUMNS))
        if figures is not None:
            write_netcdf(figures, staged / "figures.nc")
        if result.stations:  # culled runs: per-station figures (qcsnet.network.intervals.StationFigures)
            atomic_write_text(staged / "stations.csv", rows_to_csv(result.stations))
        for alt, table in result.passes.items():  # culled runs: the pass table (global_run.PassTable)
            table.write_csv(staged / f"passes_{number_label(alt)}km.csv")  # in the staging folder: a set or nothing
            write_netcdf(table.dataset(alt), staged / f"passes_{number_label(alt)}km.nc")
        for alt, ds in result.traces.items():
            write_netcdf(ds, staged / f"{names[alt]}.nc")
            atomic_write_text(staged / f"{names[alt]}.csv", ds.to_dataframe().reset_index().to_csv(index=False))


BLOCKS_PER_WORKER = 2  # time blocks per worker of a split culled run: a slow block leaves less idle


def _run_on(executor: str, workers, force_workers: bool, cfg, **kw):
    """run_scenario, split over ``executor`` (not serial) in BLOCKS_PER_WORKER time blocks per worker."""
    name = executor.strip()
    if name.lower() == "serial":
        if workers is not None or force_workers:
            option = f"workers = {workers}" if workers is not None else "--force-workers"
            raise InputError(f"{option} is not allowed with --executor serial, which runs the passes in this "
                             "process; give --executor processes (or dask) to split them, or leave it out")
        return run_scenario(cfg, **kw)
    from qcsnet.sweep.executors import Terminated, check_workers, open_executor, terminate_as_interrupt, usable_cpus

    if kw.get("visibility") == "dense":  # refused before a pool or a cluster is started (run_network says why)
        raise InputError(f"executor = {name!r} is not allowed with visibility = 'dense': the dense path runs in this "
                         "process; give --visibility culled to split the run into blocks")
    n = check_workers(workers, force_workers) or usable_cpus()
    try:
        with terminate_as_interrupt(), open_executor(name, workers, force_workers=force_workers) as ex:
            return run_scenario(cfg, executor=ex, blocks=BLOCKS_PER_WORKER * n, **kw)
    except Terminated as exc:
        typer.echo(f"qcsnet: terminated ({exc})", err=True)
        raise typer.Exit(128 + exc.signum) from None
    except KeyboardInterrupt:
        raise typer.Abort() from None


@app.command()
def network(
    scenario: Optional[Path] = path_argument(None, help="TOML scenario file (see --print-config); default: the "
                                                        "paper's contiguous-US design."),
    altitude_km: Optional[str] = typer.Option(None, help="Orbit altitude(s) [km], comma-separated "
                                                         f"({scenario_default('altitude_km')})."),
    orbits: Optional[int] = typer.Option(None, help=f"Number of orbital planes ({scenario_default('orbits')})."),
    sats_per_orbit: Optional[int] = typer.Option(None, help="Satellites per plane "
                                                            f"({scenario_default('sats_per_orbit')})."),
    tilt_deg: Optional[str] = typer.Option(None, help="Tilt of each plane to Earth's axis [deg] (0 = polar), one "
                                                      "per orbit or one for all (default: the scenario's, else the "
                                                      "paper's alternating +50/-50)."),
    walker: Optional[str] = typer.Option(None, help="Walker delta i:t/p/f (inclination [deg]: total satellites/"
                                                    "planes/phasing) instead of orbits and tilts (default: the "
                                                    "scenario's, else none)."),
    tau_s: Optional[str] = typer.Option(None, help="Satellite hold-over time(s) [s], comma-separated, or 'auto' "
                                                   f"(the satellite clock's) ({scenario_default('tau_s')})."),
    satellite_clock: Optional[str] = typer.Option(None, help="Satellite clock for --tau-s auto: preset or TOML file "
                                                             "(default: the scenario's, else none)."),
    rc: Optional[str] = typer.Option(None, help="Cut-off rate(s) [ebits/s], comma-separated, or 'auto': derived "
                                                "from the photon level by a bisection with acquisition.trials "
                                                "(default 50) Monte Carlo trials per step, printed with the trial "
                                                "count and the uncertainty of the success. A Monte Carlo estimate: "
                                                "it varies by several % (1 sigma) between seeds, and at 50 trials "
                                                "the 99% target means all 50 succeed, so `qcsnet threshold`'s 100 "
                                                "(99 of 100) give a few % lower R_c (docs/reliability.md) "
                                                f"({scenario_default('rc')})."),
    rc_estimator: Optional[str] = typer.Option(None, help="With --rc auto: fft-emulated | fft | matched-filter "
                                                          "(default: the scenario's acquisition.estimator, else "
                                                          "fft-emulated)."),
    stations: Optional[str] = typer.Option(None, help="Stations: codes or NAME:LAT:LON [deg], comma-separated, "
                                                      "or a CSV file FILE.csv (columns name, lat_deg, lon_deg[, "
                                                      "altitude_m]; the scenario's stations_csv), or "
                                                      "grid:<N>deg[:all]: an equal-area grid of spacing N "
                                                      "[deg], its land points (or all) "
                                                      f"({scenario_default('stations')})."),
    days: Optional[float] = typer.Option(None, help=f"Simulated span [days] ({scenario_default('days')})."),
    step_s: Optional[float] = typer.Option(None, help=f"Time step [s] ({scenario_default('step_s')})."),
    j2: Optional[bool] = typer.Option(None, "--j2/--no-j2", help="Secular J2 drift of the orbits (default: the "
                                                                 "scenario's, else off)."),
    sky: Optional[str] = sky_option("other than paper adds percent_connected_day/night"),
    date: Optional[str] = date_option(),
    weather_seeds: Optional[int] = typer.Option(None, help="With --sky weather: cloud draws (seeds [sky] seed, "
                                                "seed+1, ...) the figures are the mean of, with their spread "
                                                "(--json adds <figure>_seeds_std, _seeds_min, _seeds_max) "
                                                "(default: the scenario's [sky] weather_seeds, else 1)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON array of figure rows (default: a table)."),
    out: Optional[Path] = path_option(None, help="Write traces (netCDF, CSV; see --traces), figures (CSV, "
                                                 "netCDF), scenario.toml and, for a culled run, stations.csv and "
                                                 "passes_<h>km.csv/.nc here (default: nothing written)."),
    print_config: bool = typer.Option(False, "--print-config", help="Print the scenario as TOML, complete and "
                                                                    "exactly as it would run, and exit."),
    visibility: str = typer.Option("dense", help="How passes are found: dense (every pair at every step, the "
                                   "reference), culled (k-d tree + time sieve; same figures, adds stations.csv "
                                   "to --out) or auto (culled from 500 satellite-station pairs). Default dense."),
    pairs: Optional[str] = typer.Option(None, help="Station pairs with figures: all | none | ref:NAME (every "
                                        "station against NAME) | A/B,C/D (or A-B) (default: all up to 200 "
                                        "stations, none above in a culled run: its per-station figures only)."),
    executor: str = typer.Option("serial", help="Where a culled run's blocks run: serial (in this process, one "
                                 "block) | processes | dask | tcp://HOST:PORT | SCHEDULER.json (as qcsnet sweep's; "
                                 "the time grid split into 2 blocks per worker, merged exactly). Default serial."),
    workers: Optional[int] = typer.Option(None, help="Workers for processes / dask, not serial (default: one per "
                                          "CPU; more than the CPUs needs --force-workers)."),
    force_workers: bool = typer.Option(False, "--force-workers", help="Start --workers processes even when they "
                                       "outnumber the CPUs (default off)."),
    tle_catalogue: Optional[Path] = path_option(None, help="A TLE file (2LE or 3LE) whose satellites replace the "
                                                "circular orbits; needs --visibility culled; t = 0 is [sky] "
                                                "start_utc, else its latest element-set epoch (the scenario's "
                                                "tle_catalogue; default none)."),
    traces: Optional[bool] = typer.Option(None, "--traces/--no-traces", help="With --out: also write the dense "
                                          "(satellite, station, time) traces (default: on for a dense run, off for "
                                          "a culled one, whose pass tables hold the same passes)."),
):
    """Connection and sync traces and figures of merit of a constellation (paper's Table II).

    The default table takes well under a second; --rc auto adds a photon-level Monte Carlo
    search (about a minute, with progress on a terminal)."""
    from qcsnet.network.station_files import is_stations_file

    csv_file = stations if stations is not None and is_stations_file(stations) else None
    overrides = scenario_overrides(altitude_km=altitude_km, orbits=orbits, sats_per_orbit=sats_per_orbit,
                                   tilt_deg=tilt_deg, walker=walker, tau_s=tau_s, rc=rc,
                                   satellite_clock=satellite_clock, stations=None if csv_file else stations,
                                   days=days, step_s=step_s, j2=j2, rc_estimator=rc_estimator)
    if csv_file is not None:
        overrides["stations_csv"] = csv_file
    if tle_catalogue is not None:
        overrides["tle_catalogue"] = str(tle_catalogue)
    if sky_overrides(sky, date, weather_seeds) is not None:
        overrides["sky"] = sky_overrides(sky, date, weather_seeds)
    cfg = load_scenario_with(scenario, overrides)
    if print_config:
        if as_json or out is not None:  # --print-config runs nothing: an output option would be ignored
            raise InputError(f"{'--json' if as_json else '--out'} is not allowed with --print-config, which prints "
                             "the scenario and runs nothing; give one or the other")
        typer.echo(to_toml(cfg), nl=False)
        return
    if out is not None:
        out = ensure_dir(out)
    from qcsnet.scenario import check_runs_circular_orbits

    check_runs_circular_orbits(cfg, "network")  # before the rc = auto search
    cutoff = scenario_cutoff(cfg, progress=True)  # rc = auto: searched once, reused by the run
    if traces and out is None:
        raise InputError("--traces is not allowed without --out, where the traces are written; give --out DIR")
    if traces is None and out is not None and cfg.tle_catalogue is not None:
        traces = False  # a catalogue runs culled: its pass tables hold the passes
    if traces is None and out is not None:
        from qcsnet.network.global_run import choose_visibility

        n_sat = max(c.n_satellites for c in cfg.build_constellations().values())
        traces = choose_visibility(visibility, n_sat, len(cfg.build_stations())) == "dense" \
            or cfg.sky_model != "paper"  # another sky runs dense (run_network)
    result = _run_on(executor, workers, force_workers, cfg, keep_traces=bool(traces), progress=True,
                     visibility=visibility, pairs=pairs)
    if as_json:
        cols = FIGURE_COLUMNS + tuple(c for c in DAY_NIGHT_COLUMNS if any(getattr(f, c) is not None
                                                                          for f in result.figures))
        if result.figures and hasattr(result.figures[0], "weather_seeds"):  # the weather sky's mean and spread
            from qcsnet.network.weather import WEATHER_COLUMNS

            cols += WEATHER_COLUMNS
        echo_json([{c: getattr(f, c) for c in cols} for f in result.figures])
    else:
        if cutoff is not None:
            typer.echo(describe_auto_rc(cfg, cutoff) + "\n")
        if result.figures or not result.stations:
            typer.echo(format_network_table(result.figures))
        else:
            typer.echo(format_station_summary(result.stations))
    if out is not None:
        write_network_outputs(cfg, result, out)
