"""``qcsnet export traces|czml|oem``: a scenario run in the formats of the neighbouring tools
(link traces for network simulators, CZML for 3-D viewers, CCSDS OEM ephemerides)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from qcsnet.cli.app import app, load_scenario_with, path_argument, path_option, scenario_default, scenario_overrides
from qcsnet.errors import InputError
from qcsnet.exports import (
    DEFAULT_ORBIT_STEP_S,
    EXPORTS,
    TRACE_FORMATS,
    check_orbit_step_s,
    export_czml,
    export_oem,
    export_traces,
    prepare_export,
)
from qcsnet.output.files import ensure_dir


@app.command()
def export(
    what: str = typer.Argument(..., help=f"What to write: {' | '.join(EXPORTS)}."),
    scenario: Optional[Path] = path_argument(None, help="TOML scenario file (see network --print-config); default: "
                                                        "the paper's contiguous-US design."),
    out: Optional[Path] = path_option(None, help="Folder to write into (required, no default; created if missing)."),
    format: Optional[str] = typer.Option(None, "--format",
                                         help=f"traces only: {' | '.join(TRACE_FORMATS)} (default csv)."),
    date: Optional[str] = typer.Option(None, help="ISO 8601 UTC date of t = 0; under a sky other than paper it "
                                       "also places the Sun and overrides [sky] start_utc (default: [sky] "
                                       "start_utc, else 2026-01-01T00:00Z)."),
    orbit_step_s: Optional[float] = typer.Option(
        None, help=f"czml and oem: time between orbit samples [s], 1 to 600 (default {DEFAULT_ORBIT_STEP_S:g})."),
    altitude_km: Optional[str] = typer.Option(None, help="Orbit altitude [km] (one: an export holds one "
                                                         f"constellation) ({scenario_default('altitude_km')})."),
    orbits: Optional[int] = typer.Option(None, help=f"Number of orbital planes ({scenario_default('orbits')})."),
    sats_per_orbit: Optional[int] = typer.Option(None, help="Satellites per plane "
                                                            f"({scenario_default('sats_per_orbit')})."),
    tilt_deg: Optional[str] = typer.Option(None, help="Tilt of each plane to Earth's axis [deg] (0 = polar) "
                                                       "(default: the scenario's, else the paper's +50/-50)."),
    walker: Optional[str] = typer.Option(None, help="Walker delta i:t/p/f instead of tilts "
                                                     "(default: the scenario's, else none)."),
    tau_s: Optional[str] = typer.Option(None, help="Satellite hold-over time(s) [s], or 'auto' (the clock's) "
                                                   f"({scenario_default('tau_s')})."),
    satellite_clock: Optional[str] = typer.Option(None, help="Satellite clock for --tau-s auto: preset or TOML file "
                                                             "(default: the scenario's, else none)."),
    rc: Optional[str] = typer.Option(None, help="Cut-off rate(s) [ebits/s], or 'auto' (from the photon level) "
                                                f"({scenario_default('rc')})."),
    rc_estimator: Optional[str] = typer.Option(None, help="With --rc auto: fft-emulated | fft | matched-filter "
                                                          "(default: the scenario's, else fft-emulated)."),
    stations: Optional[str] = typer.Option(None, help="Stations: codes or NAME:LAT:LON [deg], comma-separated "
                                                      f"({scenario_default('stations')})."),
    days: Optional[float] = typer.Option(None, help="Simulated span [days] (default 3)."),
    step_s: Optional[float] = typer.Option(None, help="Time step of the link samples [s] (default 10)."),
    j2: Optional[bool] = typer.Option(None, "--j2/--no-j2", help="Secular J2 drift of the orbits (default off)."),
    sky: Optional[str] = typer.Option(None, help="Sky: paper (dark counts only) | night | day-night (the Sun from "
                                      "--date / [sky] start_utc; adds sun_elevation_deg) | weather (and [sky] "
                                      "clear_fraction clouds, [sky] seed's; adds cloudy) (default: the scenario's "
                                      "[sky] model, else paper)."),
):
    """Write a scenario run for other tools: link traces (csv, netCDF, QuISP), CZML or CCSDS OEM."""
    if what not in EXPORTS:
        raise InputError(f"export = {what!r} is not known; allowed are {', '.join(EXPORTS)}")
    if format is not None and what != "traces":
        raise InputError(f"format = {format!r} is not allowed with export {what}; --format chooses the trace "
                         f"format ({', '.join(TRACE_FORMATS)})")
    if format is not None and format not in TRACE_FORMATS:
        raise InputError(f"format = {format!r} is not a trace format; allowed are {', '.join(TRACE_FORMATS)}")
    if orbit_step_s is not None and what == "traces":
        raise InputError(f"orbit_step_s = {orbit_step_s!r} is not allowed with export traces, whose samples are "
                         "every --step-s; it sets the orbit sampling of czml and oem")
    if out is None:
        raise InputError("out: missing; give --out DIR, the folder the export is written to")
    step = DEFAULT_ORBIT_STEP_S if orbit_step_s is None else check_orbit_step_s(orbit_step_s)
    cfg = load_scenario_with(scenario, scenario_overrides(
        altitude_km=altitude_km, orbits=orbits, sats_per_orbit=sats_per_orbit, tilt_deg=tilt_deg, walker=walker,
        tau_s=tau_s, rc=rc, satellite_clock=satellite_clock, stations=stations, days=days, step_s=step_s, j2=j2,
        rc_estimator=rc_estimator) | ({"sky": {"model": sky}} if sky is not None else {}))
    out = ensure_dir(out)
    run = prepare_export(cfg, date)
    if what == "traces":
        result = export_traces(run, out, format=format or "csv")
    elif what == "czml":
        result = export_czml(run, out, orbit_step_s=step)
    else:
        result = export_oem(run, out, orbit_step_s=step)
    typer.echo(result.summary())
