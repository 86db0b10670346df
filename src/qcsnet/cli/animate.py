"""``qcsnet animate``: an animated map of a scenario run (GIF, and MP4 where ffmpeg is on PATH)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from qcsnet.bounds import check_number
from qcsnet.cli.app import (
    app,
    load_scenario_with,
    parse_auto,
    parse_floats,
    parse_rc,
    path_argument,
    path_option,
    scenario_overrides,
)
from qcsnet.errors import InputError
from qcsnet.frames import parse_utc
from qcsnet.output.animation import DEFAULT_DPI, DEFAULT_FPS, check_animation_size, ffmpeg_available
from qcsnet.output.files import atomic_write_text, ensure_dir, output_set
from qcsnet.scenario import to_toml
from qcsnet.studies.network_map import DEFAULT_FRAMES, MAX_FRAMES

DEFAULT_HOURS = 3.0  # about two orbits at 500 km
MAX_HOURS = 3660 * 24.0  # the scenario's longest span (ten years)


def _one(values, field: str):
    """A list option that takes one value here (a constellation, a design): the list or None."""
    if isinstance(values, list) and len(values) != 1:
        raise InputError(f"{field} = {','.join(f'{v:g}' for v in values)} is not allowed; an animation shows one "
                         "design: give one value")
    return values


@app.command()
def animate(
    scenario: Optional[Path] = path_argument(None, help="TOML scenario file (see `qcsnet network --print-config`); "
                                              "default: the paper's contiguous-US design."),
    hours: float = typer.Option(DEFAULT_HOURS, help="Animated span [h] (replaces the scenario's days); default 3."),
    step_s: Optional[float] = typer.Option(None, help="Time step of the run [s]; default the scenario's (10)."),
    frames: int = typer.Option(DEFAULT_FRAMES, help=f"Frames, spread evenly over the span [2, {MAX_FRAMES:,}]; "
                               f"default {DEFAULT_FRAMES}."),
    fps: float = typer.Option(DEFAULT_FPS, help=f"Frames per second [1/s]; default {DEFAULT_FPS}."),
    dpi: float = typer.Option(DEFAULT_DPI, help=f"Resolution [dots/inch] of the 8 x 4.6 inch map; default "
                              f"{DEFAULT_DPI}."),
    altitude_km: Optional[str] = typer.Option(None, help="Orbit altitude [km], one value; default the "
                                              "scenario's first (500)."),
    orbits: Optional[int] = typer.Option(None, help="Number of orbital planes; default the scenario's (2)."),
    sats_per_orbit: Optional[int] = typer.Option(None, help="Satellites per plane; default the scenario's (5)."),
    tilt_deg: Optional[str] = typer.Option(None, help="Tilt of each plane to Earth's axis [deg] (0 = polar); "
                                           "default +50/-50 alternating."),
    walker: Optional[str] = typer.Option(None, help="Walker delta i:t/p/f instead of tilts; default none."),
    tau_s: Optional[str] = typer.Option(None, help="Satellite hold-over [s], one value, or 'auto' (the clock's); "
                                        "default the scenario's first (100)."),
    satellite_clock: Optional[str] = typer.Option(None, help="Satellite clock for --tau-s auto: preset or TOML "
                                                  "file; default csac."),
    rc: Optional[str] = typer.Option(None, help="Cut-off rate [ebits/s], one value, or 'auto' (from the photon "
                                     "level); default the scenario's first (200)."),
    stations: Optional[str] = typer.Option(None, help="Stations: codes or NAME:LAT:LON, comma-separated; default "
                                           "NYC,LA,SEA,ATL."),
    j2: Optional[bool] = typer.Option(None, "--j2/--no-j2", help="Secular J2 drift of the orbits; default off."),
    sky: Optional[str] = typer.Option(None, help="Sky: paper (dark counts only) | night | day-night (the Sun from "
                                      "--date / [sky] start_utc: the night side shaded) | weather (and [sky] "
                                      "clear_fraction clouds, [sky] seed's: cloudy stations ringed); default the "
                                      "scenario's [sky] model, else paper."),
    date: Optional[str] = typer.Option(None, help="ISO 8601 UTC date of t = 0; under a sky other than paper it "
                                       "places the Sun and overrides [sky] start_utc; default [sky] start_utc, "
                                       "else 2026-01-01T00:00Z."),
    out: Path = path_option(Path("animate"), help="Folder for animation.gif (and .mp4) and scenario.toml; "
                             "default ./animate."),
):
    """Animated world map: ground tracks, satellites, uplinks above R_c and pairs in sync over a span."""
    from qcsnet.output.animation import render_animation
    from qcsnet.studies.network_map import network_map

    check_number("hours", hours, 0, MAX_HOURS, lo_open=True, unit="h", fmt=",g")
    check_number("frames", frames, 2, MAX_FRAMES, integer=True, fmt=",")
    check_animation_size(frames, fps, dpi)  # before any orbit is computed
    overrides = scenario_overrides(orbits=orbits, sats_per_orbit=sats_per_orbit, tilt_deg=tilt_deg, walker=walker,
                                   satellite_clock=satellite_clock, stations=stations, days=hours / 24.0,
                                   step_s=step_s, j2=j2)
    overrides |= {"altitude_km": _one(parse_floats(altitude_km, "altitude_km"), "altitude_km"),
                  "tau_s": _one(parse_auto(tau_s, "tau_s"), "tau_s"), "rc": _one(parse_rc(rc), "rc")}
    if sky is not None:
        overrides["sky"] = {"model": sky}
    cfg = load_scenario_with(scenario, overrides)
    if date is not None:
        parse_utc(date, "date")  # before the run: a bad date is one line
    folder = ensure_dir(out)
    ds = network_map(cfg, frames, date)
    if date is not None and cfg.sky_model != "paper":  # the written scenario runs again under the same Sun
        cfg = cfg.model_copy(update={"sky": cfg.sky.model_copy(update={"start_utc": ds.attrs["epoch_utc"]})})
    mp4 = ffmpeg_available()
    with output_set(folder, "animate") as staged:
        atomic_write_text(staged / "scenario.toml", to_toml(cfg))
        n = render_animation(ds, staged / "animation.gif", staged / "animation.mp4" if mp4 else None, fps=fps,
                             dpi=dpi, progress=True)
    typer.echo(f"wrote {folder / 'animation.gif'} ({n} frames, {n / fps:g} s at {fps:g} frames/s, "
               f"{hours:g} h of the run)")
    if mp4:
        typer.echo(f"wrote {folder / 'animation.mp4'}")
    else:
        typer.echo("skipped animation.mp4: no ffmpeg on PATH (install ffmpeg for MP4)")
