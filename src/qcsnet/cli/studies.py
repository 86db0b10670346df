"""Study commands: ``dual-link``, ``shadow``, ``traces``, ``solar-time``. Each draws its figure (PNG), saves
its data beside it (netCDF) and, with ``--json``, prints its key numbers."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from qcsnet.cli.app import (
    app,
    date_option,
    echo_json,
    parse_floats,
    path_argument,
    path_option,
    printable,
    sky_option,
    sky_overrides,
)
from qcsnet.errors import InputError
from qcsnet.output.files import ensure_dir, output_set, write_netcdf
from qcsnet.output.plots import save_plot

RC = typer.Option("200", help="Cut-off rate R_c [ebits/s], or 'auto' (from the scenario's [acquisition], a "
                              "Monte Carlo search of about a minute).")
SCENARIO = path_option(None, "--scenario", help="Scenario TOML whose [hardware] and [channel] (and, for --rc auto, "
                                                "[acquisition]) to use; its constellation, stations and spans are "
                                                "not read (default: the paper's hardware).")
JSON = typer.Option(False, "--json", help="Print the key numbers as one JSON object (default: a summary).")


def _out(out: Optional[Path], default: str) -> Path:
    return ensure_dir(out if out is not None else Path(default))


def _hardware_and_rc(scenario, rc: str):
    """The scenario's link hardware and the one cut-off rate ``rc`` names ('auto' derived from it)."""
    from qcsnet.cli.app import parse_rc
    from qcsnet.scenario import load_scenario, scenario_rc_hz

    value = parse_rc(rc)
    if value != "auto" and len(value) != 1:
        raise InputError(f"rc = {rc!r} is not allowed; give one cut-off rate [ebits/s] or 'auto'")
    cfg = load_scenario(scenario, {"rc": value})
    if cfg.tle is not None:  # a TLE would be ignored as silently as the orbits are not
        raise InputError(f"tle = {cfg.tle[0][:24]!r}...: this study uses the scenario's [hardware] and [channel] "
                         "only and would ignore the TLE, which only `qcsnet pass` reads; remove tle from the "
                         "scenario")
    return cfg.build_link(), scenario_rc_hz(cfg, progress=True)[0]


@app.command("dual-link")
def dual_link_command(
    distance_km: str = typer.Option("500,750,1000,1500,2000,2500,3000,3500,4000,4500,5000",
                                    help="Station arc distances along the equator [km], comma-separated."),
    altitude_km: str = typer.Option("400,500,800,1200", help="Satellite altitudes [km], comma-separated."),
    rc: str = RC,
    scenario: Optional[Path] = SCENARIO,
    out: Optional[Path] = path_option(None, help="Folder for dual_link.png / .nc (default: ./dual-link)."),
    as_json: bool = JSON,
):
    """Two equatorial stations under one equatorial satellite: rate product and pass fraction vs distance.

    The defaults take about 10 s (progress on a terminal)."""
    from qcsnet.output.plots import plot_dual_link
    from qcsnet.studies import dual_link

    hardware, rc_hz = _hardware_and_rc(scenario, rc)
    ds = dual_link(parse_floats(distance_km, "distance_km", distinct=True),
                   parse_floats(altitude_km, "altitude_km", distinct=True), rc_hz,
                   hardware, progress=True)
    folder = _out(out, "dual-link")
    with output_set(folder, "dual-link") as staged:
        write_netcdf(ds, staged / "dual_link.nc")
        save_plot(staged / "dual_link.png", plot_dual_link, ds)
    if as_json:
        echo_json({
            "rc_ebits_s": rc_hz, "distance_km": ds["distance_km"].values.tolist(),
            "altitudes": [{"altitude_km": float(h),
                           "critical_distance_km": float(ds["critical_distance_km"].sel(altitude_km=h)),
                           "rate_product_hz2": ds["rate_product_hz2"].sel(altitude_km=h).values.tolist(),
                           "both_connected_fraction": ds["both_connected_fraction"].sel(altitude_km=h).values.tolist()}
                          for h in ds["altitude_km"].values]})
        return
    for h in ds["altitude_km"].values:
        typer.echo(f"{h:6g} km: both connected up to {float(ds['critical_distance_km'].sel(altitude_km=h)):g} km apart")
    typer.echo(f"wrote {printable(folder / 'dual_link.png')}")


@app.command()
def shadow(
    altitude_km: float = typer.Option(500.0, help="Orbit altitude [km]."),
    rc: str = RC,
    tau_s: float = typer.Option(0.0, help="Satellite clock hold-over tau [s]."),
    inclination_deg: float = typer.Option(40.0, help="Orbit inclination (40 = the paper's tilt 50) [deg]."),
    lat_deg: float = typer.Option(38.0, help="Sub-satellite latitude at the instant shown [deg]."),
    lon_deg: float = typer.Option(-97.0, help="Sub-satellite longitude at the instant shown [deg]."),
    stations: str = typer.Option("NYC,LA,SEA,ATL", help="Cities to mark (codes or NAME:LAT:LON [deg], "
                                                        "comma-separated; '' marks none)."),
    scenario: Optional[Path] = SCENARIO,
    out: Optional[Path] = path_option(None, help="Folder for shadow.png / .nc (default: ./shadow)."),
    as_json: bool = JSON,
):
    """Where one satellite's uplink rate exceeds R_c, now and swept along the track within tau.

    A few seconds at tau = 0; about a second more per 100 s of tau (progress on a terminal)."""
    from qcsnet.network.stations import parse_station
    from qcsnet.output.plots import plot_shadow
    from qcsnet.studies.shadow import covered
    from qcsnet.studies.shadow import shadow as shadow_study

    names = [s.strip() for s in stations.split(",")] if stations.strip() else []  # '': mark none
    if "" in names:
        raise InputError(f"stations = {stations!r} is not allowed; it has an empty name (give codes or NAME:LAT:LON, "
                         "comma-separated, or '' to mark none)")
    marks = [parse_station(s) for s in names]
    hardware, rc_hz = _hardware_and_rc(scenario, rc)
    ds = shadow_study(altitude_km, rc_hz, tau_s, hardware, inclination_deg, lat_deg, lon_deg, progress=True)
    folder = _out(out, "shadow")
    with output_set(folder, "shadow") as staged:
        write_netcdf(ds, staged / "shadow.nc")
        save_plot(staged / "shadow.png", plot_shadow, ds, stations=marks)
    inside = [s.name for s, ok in zip(marks, covered(ds, [s.lat_deg for s in marks], [s.lon_deg for s in marks]),
                                      strict=True)
              if ok]
    keys = ("altitude_km", "rc_ebits_s", "tau_s", "angular_radius_deg", "angular_diameter_deg",
            "track_angle_deg", "angular_length_deg", "instantaneous_area_km2", "swept_area_km2")
    result = {k: float(ds.attrs[k]) for k in keys} | {"stations_in_swept_shadow": inside}
    if as_json:
        echo_json(result)
        return
    typer.echo(f"shadow {result['angular_diameter_deg']:.2f} deg across; {result['angular_length_deg']:.2f} deg "
               f"along track with tau = {tau_s:g} s; stations inside: {printable(', '.join(inside)) or 'none'}")
    typer.echo(f"wrote {printable(folder / 'shadow.png')}")


PANEL_HEADINGS = {"tau_s": "tau [s]", "sats_per_orbit": "satellites per orbit", "orbits": "orbits",
                  "tilt_deg": "tilt [deg] (+T/-T)"}


@app.command()
def traces(
    scenario: Optional[Path] = path_argument(None, help="Scenario TOML (default: the paper's CONUS design); its first "
                                                        "altitude, R_c and tau are used."),
    pair: str = typer.Option("NYC,LA", help="The two stations, comma-separated (codes or the scenario's names)."),
    days: Optional[float] = typer.Option(None, help="Span [days] (default: the scenario's, else 3)."),
    tau_s: Optional[float] = typer.Option(None, help="Hold-over [s] (default: the scenario's first tau_s, else 100)."),
    panel: Optional[str] = typer.Option(None, help="Vary one of: tau_s, sats_per_orbit, orbits, tilt_deg (default: "
                                                   "none, the scenario's design alone)."),
    values: Optional[str] = typer.Option(None, help="Values of --panel, comma-separated, in its unit (tau_s [s], "
                                                    "tilt_deg [deg]) (default: none; needs --panel)."),
    sky: Optional[str] = sky_option("other than paper, the panels shade night and clouds"),
    date: Optional[str] = date_option(),
    out: Optional[Path] = path_option(None, help="Folder for traces.png / .nc (default: ./traces)."),
    as_json: bool = JSON,
):
    """Connection and sync traces of a station pair, optionally a panel over one parameter.

    Under a sky other than the paper's the links see its background and the panels shade
    each station's night (the Sun below -6 deg) and clouds. A few seconds per design
    (progress over a panel's designs on a terminal)."""
    from qcsnet.output.plots import plot_traces
    from qcsnet.scenario import load_scenario
    from qcsnet.studies.pair_traces import pair_traces

    names = [s.strip() for s in pair.split(",")]
    overrides = {"days": days, "tau_s": [tau_s] if tau_s is not None else None,
                 "sky": sky_overrides(sky, date)}
    cfg = load_scenario(scenario, overrides)
    if values is not None and panel is None:
        raise InputError("--values needs --panel")
    stations = [s if isinstance(s, str) else s.name for s in cfg.stations]
    if scenario is None and not set(names) <= set(stations):
        cfg = load_scenario(None, {**overrides, "stations": list(dict.fromkeys(stations + names))})
    ds = pair_traces(cfg, names, panel, parse_floats(values, "values", distinct=True) if values else None,
                     progress=True)
    folder = _out(out, "traces")
    with output_set(folder, "traces") as staged:
        write_netcdf(ds, staged / "traces.nc")
        save_plot(staged / "traces.png", plot_traces, ds)
    label = ds.attrs["panel"]
    parts = [k for k in ("percent_synchronised", "percent_synchronised_day", "percent_synchronised_night") if k in ds]
    rows = [{label: float(v), **{f"{k}_{s}": _number(ds[k].sel({label: v, "station": s})) for k in parts
                                 for s in names}} for v in ds[label].values]
    design = {"altitude_km": ds.attrs["altitude_km"], "rc_ebits_s": ds.attrs["rc_ebits_s"],
              "tau_s": None if label == "tau_s" else ds.attrs["tau_s"], "days": cfg.days, "step_s": cfg.step_s,
              "sky": ds.attrs["sky"], "epoch_utc": ds.attrs["epoch_utc"] or None}
    if as_json:
        echo_json({"pair": names, **design, "panel": None if label == "design" else label, "rows": rows})
        return
    shown = [printable(n) for n in names]
    tau = "" if label == "tau_s" else f", tau = {design['tau_s']:g} s"
    typer.echo(f"% of the span each station is synchronised ({'/'.join(shown)}; h = {design['altitude_km']:g} km, "
               f"R_c = {design['rc_ebits_s']:g} ebits/s{tau}; a {design['days']:g}-day span at {design['step_s']:g} s "
               "steps)")
    if design["sky"] != "paper":
        typer.echo(f"sky {design['sky']}" + (f" from {design['epoch_utc']}" if design["epoch_utc"] else "")
                   + ("; day: either station's Sun above -6 deg" if len(parts) > 1 else ""))
    heads = {"percent_synchronised": "% synchronised", "percent_synchronised_day": "% of day",
             "percent_synchronised_night": "% of night"}
    table = [[PANEL_HEADINGS.get(label, "design")] + [f"{heads[k]} {n}" for k in parts for n in shown]]
    for r in rows:
        first = "the scenario's" if label == "design" else f"{r[label]:g}"
        table.append([first] + [_pct(r[f"{k}_{n}"]) for k in parts for n in names])
    width = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    for row in table:
        typer.echo("  ".join(f"{c:>{w}}" for c, w in zip(row, width, strict=True)))
    typer.echo(f"wrote {printable(folder / 'traces.png')}")


SOLAR_COLUMNS = ("solar_time_h", "background_zenith_hz", "background_up_hz", "background_link_hz",
                 "connected_fraction", "connected_fraction_paper", "sun_elevation_deg", "samples")


@app.command("solar-time")
def solar_time(
    scenario: Optional[Path] = path_argument(None, help="Scenario TOML (default: the paper's CONUS design); its first "
                                                        "altitude and R_c, span, hardware and [sky] are used."),
    station: Optional[str] = typer.Option(None, help="The station (a code or the scenario's name; default: the "
                                                     "scenario's first)."),
    sky: Optional[str] = sky_option(default="the scenario's [sky], day-night where that is the paper's, which has "
                                            "no Sun"),
    date: Optional[str] = date_option(),
    days: Optional[float] = typer.Option(None, help="Span [days] (default: the scenario's, else 3)."),
    bins: int = typer.Option(24, help="Bins of solar time over 24 h (default 24: one an hour)."),
    out: Optional[Path] = path_option(None, help="Folder for background.png, solar_time.csv and solar_time.nc "
                                                 "(default: ./solar-time)."),
    as_json: bool = JSON,
):
    """A station's background count rate and connected fraction against local solar time.

    Apparent solar time (12 h = the Sun's transit; mean solar time is UTC + longitude/15 h,
    the equation of time apart). About a second for the default 3 days."""
    from qcsnet.output.files import atomic_write_text, rows_to_csv
    from qcsnet.output.plots import plot_solar_time
    from qcsnet.scenario import load_scenario
    from qcsnet.studies.solar_time import solar_time_profile

    overrides = {"days": days, "sky": sky_overrides(sky, date)}
    cfg = load_scenario(scenario, overrides)
    if cfg.sky_model == "paper" and sky is None:  # the scenario's sky has no Sun: the study's default
        cfg = load_scenario(scenario, {**overrides, "sky": sky_overrides("day-night", date)})
    names = [s if isinstance(s, str) else s.name for s in cfg.stations]
    name = (station if station is not None else names[0]).strip()
    if scenario is None and name not in names:
        cfg = load_scenario(None, {**overrides, "sky": sky_overrides(cfg.sky_model, date),
                                   "stations": list(dict.fromkeys(names + [name]))})
    ds = solar_time_profile(cfg, name, bins)
    rows = [{c: float(ds[c].values[i]) for c in SOLAR_COLUMNS} for i in range(ds.sizes["solar_time_h"])]
    folder = _out(out, "solar-time")
    with output_set(folder, "solar-time") as staged:
        write_netcdf(ds, staged / "solar_time.nc")
        atomic_write_text(staged / "solar_time.csv", rows_to_csv(rows, SOLAR_COLUMNS))
        save_plot(staged / "background.png", plot_solar_time, ds)
    keys = ("station", "lat_deg", "lon_deg", "sky", "epoch_utc", "days", "step_s", "altitude_km", "rc_ebits_s",
            "dark_hz", "night_background_zenith_hz", "solar_time", "equation_of_time_min", "percent_connected",
            "percent_connected_paper")
    head = {k: ds.attrs[k] for k in keys}
    if as_json:
        echo_json({**head, "rows": [{k: _number(v) for k, v in r.items()} for r in rows]})
        return
    typer.echo(f"{printable(name)} ({head['lat_deg']:g}, {head['lon_deg']:g} deg), sky {head['sky']} from "
               f"{head['epoch_utc']}, {head['days']:g} days: connected {head['percent_connected']:.1f}% of the time "
               f"({head['percent_connected_paper']:.1f}% under the paper's sky); apparent solar time "
               f"(equation of time {head['equation_of_time_min']:+.1f} min)")
    table = [["solar time h", "sun el deg", "zenith bkg /s", "satellite bkg /s", "link bkg /s", "% connected",
              "% paper's sky"]]
    for r in rows:
        table.append([f"{r['solar_time_h']:.2f}", f"{r['sun_elevation_deg']:.1f}", f"{r['background_zenith_hz']:.3g}",
                      f"{r['background_up_hz']:.3g}", "—" if r["background_link_hz"] != r["background_link_hz"]
                      else f"{r['background_link_hz']:.3g}", f"{100 * r['connected_fraction']:.1f}",
                      f"{100 * r['connected_fraction_paper']:.1f}"])
    width = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    for row in table:
        typer.echo("  ".join(f"{c:>{w}}" for c, w in zip(row, width, strict=True)))
    typer.echo(f"wrote {printable(folder / 'background.png')}")


def _number(value):
    """A scalar as a float, None where it is nan (JSON has no nan)."""
    v = float(value)
    return None if v != v else v


def _pct(value) -> str:
    return "—" if value is None else f"{value:.2f}"


@app.command()
def reproduce(
    out: Path = path_option(Path("reproduce"), help="Folder for index.html, figures and data."),
    as_json: bool = typer.Option(False, "--json", help="Print the checks as JSON (default: one line per check)."),
    only: Optional[str] = typer.Option(None, help="Build only these sections, comma-separated: network, calibration, "
                                                  "static, estimator, studies, beyond, sky (default: all)."),
):
    """Regenerate the paper's tables and figures qcsnet covers into OUT/index.html; exit 1 on a failed check.

    Runs every section's simulations: tens of minutes on a laptop core (progress by section
    on a terminal); ``--only sky`` takes about ten seconds."""
    from qcsnet.paper import report
    from qcsnet.paper.report import reproduce as run

    if only is None:
        checks = run(out)
    else:
        known = {s.__name__.removesuffix("_section"): s for s in report.SECTIONS}
        names = [n.strip() for n in only.split(",")]
        bad = [n for n in names if n not in known]
        if bad or not names:
            raise InputError(f"only = {only!r} is not allowed; give sections among {', '.join(known)}, "
                             "comma-separated")
        checks = run(out, sections=tuple(known[n] for n in dict.fromkeys(names)))
    if as_json:
        echo_json([{"name": c.name, "value": c.value, "limit": c.limit, "passed": c.passed} for c in checks])
    else:
        for c in checks:
            typer.echo(f"{'pass' if c.passed else 'FAIL'}  {c.name}: {c.value:.3g} (tolerance {c.tolerance})")
        typer.echo(f"wrote {printable(Path(out) / 'index.html')}")
    if not all(c.passed for c in checks):
        raise typer.Exit(1)
