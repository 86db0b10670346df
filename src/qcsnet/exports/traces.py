"""Link traces for quantum-network simulators: per link and time step, the geometry, the
loss of each direction, the background and whether the link passes the cut-off rate.

Only samples where the satellite is above the station's elevation mask are written (the
link budget is zero elsewhere), so a file holds the passes and nothing between them. The
formats (docs/exports.md has the column tables and worked examples):

``csv``
    ``links.csv``: one row per (satellite, station, time) sample, rows in that order, a
    header line, the columns of :data:`TRACE_COLUMNS` and one ``above_rc_<R>`` column per
    cut-off rate R (1 or 0); ``links.json`` names every column with its unit, the epoch,
    the cut-off rates and the link budget.
``netcdf``
    ``links.nc``: the same columns as variables on a ``sample`` dimension (``above_rc`` on
    (sample, rc_ebits_s)); ``time`` is CF time (seconds since the epoch), so xarray reads
    it as dates.
``quisp``
    The two-column traces that QuISP's free-space channels read (``FreeSpaceChannel``'s
    ``distance_csv`` and ``FreeSpaceQuantumChannel``'s ``t_atm_csv``, parsed by its
    ``OrbitalDataParser``): lines ``time_s,value`` without a header, times ascending in
    seconds since the epoch, the slant range in metres and the atmosphere's transmittance
    (linear, 0 to 1). QuISP treats a file's first to last time as the satellite's
    visibility window, so each pass of each link is a file pair of its own, listed in
    ``quisp/passes.csv``. QuISP computes its own beam loss from the distance and its
    telescope parameters; qcsnet's losses are in the ``csv`` and ``netcdf`` formats.

Values: range, elevation and rates are the samples' float32 numbers (written with 9
significant digits, which read back to the same float32); losses are
-10 log10(rate / source rate) of each direction [dB] (the figures' loss); the background
is the count rate at the receiving detector of each direction [1/s] (the satellite's for the
uplink, the station's for the downlink); a link is above R_c when its uplink's detected-pair
rate passes the cut-off (the paper's connection, :meth:`qcsnet.links.LinkSamples.usable_uplink`).

Under a sky other than the paper's (``[sky] model``, :mod:`qcsnet.scenario.sky_samples`) the
backgrounds are the sky's, ``above_rc_<R>`` is judged as the network run judges a link (R_c
follows the brighter receiver's background, R the cut-off at the dark counts), and each row
gains the station's sky (:data:`SKY_COLUMNS`): ``sun_elevation_deg`` where the Sun is
modelled (``day-night``, ``weather``) and ``cloudy`` under ``weather``, whose cloudy samples
keep their rows with both rates 0 (infinite loss) and, in the QuISP files, an atmosphere's
transmittance of 0. The paper's sky's files are unchanged.
"""

from __future__ import annotations

import json

import numpy as np

from qcsnet.errors import InputError
from qcsnet.exports.run import as_export_run, intervals
from qcsnet.exports.sizes import ExportResult, check_export_size
from qcsnet.network.link import loss_db
from qcsnet.output.files import atomic_write_text, check_unique, file_label, number_label, output_set, write_netcdf

TRACE_FORMATS = ("csv", "netcdf", "quisp")

# name -> (unit, description): the columns of links.csv and the variables of links.nc
TRACE_COLUMNS = {
    "time_utc": ("ISO 8601", "UTC date of the sample, epoch + time_s (no leap second inserted)"),
    "time_s": ("s", "time since the epoch (t = 0 of the scenario)"),
    "satellite": ("1", "satellite index in the constellation, from 0"),
    "plane": ("1", "orbital plane of the satellite, from 0"),
    "station": ("", "ground station name"),
    "range_m": ("m", "slant range satellite-station"),
    "elevation_deg": ("deg", "elevation of the satellite above the station's horizon"),
    "uplink_loss_db": ("dB", "loss station to satellite: -10 log10(uplink_hz / source_rate_hz)"),
    "downlink_loss_db": ("dB", "loss satellite to station: -10 log10(downlink_hz / source_rate_hz)"),
    "uplink_hz": ("1/s", "detected-pair rate, station's source to the satellite"),
    "downlink_hz": ("1/s", "detected-pair rate, satellite's source to the station"),
    "background_up_hz": ("1/s", "background count rate at the satellite's detector (the uplink's receiver)"),
    "background_down_hz": ("1/s", "background count rate at the station's detector (the downlink's receiver)"),
}
# name -> (unit, description): the station's sky, added under a sky other than the paper's (module docstring)
SKY_COLUMNS = {
    "sun_elevation_deg": ("deg", "elevation of the Sun's centre above the station's horizon (geometric, the "
                                 "network level's sphere)"),
    "cloudy": ("1", "1 while the station's sky is cloudy (its links cut: rates 0), else 0 ([sky] seed's clouds)"),
}
ABOVE_RC = "above_rc"  # + "_<R>" per cut-off rate in the CSV: 1 when the uplink passes R_c = R, else 0
CSV_ROW_BYTES = 190  # a links.csv row without the station name and the above_rc columns (measured: 150-180)
NETCDF_ROW_BYTES = 80  # a links.nc sample on disk, uncompressed, plus its strings
SKY_ROW_BYTES = {"sun_elevation_deg": 13, "cloudy": 2}  # each sky column in a CSV row (a 9-digit float, a flag)
BUILD_FACTOR = 4.0  # memory while a file is built, per byte of the file (columns, frame, text)
QUISP_LINE_BYTES = 2 * 34  # a line of each of the two QuISP files


def trace_columns(run) -> dict:
    """The written samples as columns (module docstring), in (satellite, station, time) order.

    Parameters
    ----------
    run : ExportRun

    Returns
    -------
    dict
        Column name -> ndarray; ``above_rc`` is (samples, rates) of bool, its rates are
        ``run.rc_hz``.
    """
    s = run.samples
    sat, sta, ti = np.nonzero(run.visible())
    source = run.link.source_rate_hz
    up, down = s.uplink_hz[sat, sta, ti], s.downlink_hz[sat, sta, ti]
    plane = run.constellation.elements()[4]
    cols = {
        "time_utc": run.utc_iso(s.time_s[ti]),
        "time_s": s.time_s[ti],
        "satellite": sat.astype(np.int32),
        "plane": plane[sat].astype(np.int32),
        "station": np.asarray(s.station, dtype=object)[sta],
        "range_m": s.range_m[sat, sta, ti],
        "elevation_deg": s.elevation_deg[sat, sta, ti],
        "uplink_loss_db": loss_db(up, source),
        "downlink_loss_db": loss_db(down, source),
        "uplink_hz": up,
        "downlink_hz": down,
        "background_up_hz": np.broadcast_to(np.asarray(s.background_up_at((sat, sta, ti)), dtype=float), sat.shape),
        "background_down_hz": np.broadcast_to(np.asarray(s.background_down_at((sat, sta, ti)), dtype=float),
                                              sat.shape),
    }
    sky = run.sky
    if sky is not None and sky.has_sun:
        cols["sun_elevation_deg"] = sky.sun_elevation_deg[sta, ti].astype(np.float32)
    if sky is not None and sky.cloudy is not None:
        cols["cloudy"] = sky.cloudy[sta, ti].astype(np.int8)
    cols[ABOVE_RC] = np.stack([run.connected(rc)[sat, sta, ti] for rc in run.rc_hz], axis=-1)
    return cols


def column_meta(cols) -> dict:
    """Name -> (unit, description) of the written columns other than ``above_rc``."""
    return {k: v for k, v in (TRACE_COLUMNS | SKY_COLUMNS).items() if k in cols}


def _above_text(run, rc_hz: float) -> str:
    if run.sky_model == "paper":
        return f"1 when the uplink passes R_c = {rc_hz:g} ebits/s, else 0"
    return (f"1 when the uplink passes R_c at the link's background (the brighter receiver's), R_c = {rc_hz:g} "
            f"ebits/s at the dark counts {run.sky.dark_hz:g}/s, else 0")


def rc_column(rc_hz: float) -> str:
    """The CSV column of cut-off rate ``rc_hz``: ``above_rc_200`` for 200 ebits/s."""
    return f"{ABOVE_RC}_{number_label(rc_hz)}"


def _meta(run) -> dict:
    import qcsnet

    meta = {"qcsnet_version": qcsnet.__version__, "epoch_utc": run.epoch.utc.isoformat(), "step_s": run.step_s,
            "rc_ebits_s": [float(r) for r in run.rc_hz], "source_rate_hz": float(run.link.source_rate_hz),
            "elevation_mask_deg": float(run.link.elevation_mask_deg),
            "link_budget": {k: (v if isinstance(v, str) else float(v)) for k, v in run.link.attrs().items()}}
    if run.sky_model != "paper":  # the paper's sky's files stay as they were
        meta |= {"sky": run.sky_model, "dark_hz": float(run.sky.dark_hz)}
        if run.sky_model == "weather":
            meta["cloud_seed"] = int(run.cfg.sky.seed)
    return meta


def _csv_text(run, cols) -> str:
    import pandas as pd

    frame = {k: v for k, v in cols.items() if k != ABOVE_RC}
    frame["time_s"] = [repr(float(t)) for t in cols["time_s"]]  # exact: the shortest text of the float
    for j, rc in enumerate(run.rc_hz):
        frame[rc_column(rc)] = cols[ABOVE_RC][:, j].astype(np.int8)
    return pd.DataFrame(frame).to_csv(index=False, float_format="%.9g", lineterminator="\n")


def _csv_meta(run, cols) -> str:
    columns = {k: {"unit": u, "description": d} for k, (u, d) in column_meta(cols).items()}
    for rc in run.rc_hz:
        columns[rc_column(rc)] = {"unit": "1", "description": _above_text(run, rc)}
    return json.dumps({"format": "qcsnet link traces 1", "file": "links.csv", "columns": columns,
                       "rows": "samples with the satellite above the station's elevation mask, ordered by "
                               "satellite, station, time"} | _meta(run), indent=1) + "\n"


def _netcdf_dataset(run, cols):
    import xarray as xr

    epoch = run.epoch.utc.isoformat().replace("+00:00", "Z")
    data = {}
    for k, (unit, desc) in column_meta(cols).items():
        if k in ("time_utc", "time_s"):
            continue
        values = cols[k].astype(str) if k == "station" else cols[k]
        attrs = {"long_name": desc} | ({"units": unit} if unit else {})
        data[k] = (("sample",), values, attrs)
    above = ("1 when the uplink passes the cut-off rate R_c, else 0" if run.sky_model == "paper" else
             "1 when the uplink passes the cut-off rate R_c at the link's background (the brighter receiver's; "
             "rc_ebits_s: R_c at the dark counts), else 0")
    data[ABOVE_RC] = (("sample", "rc_ebits_s"), cols[ABOVE_RC].astype(np.int8),
                      {"long_name": above,
                       "flag_values": np.array([0, 1], dtype=np.int8), "flag_meanings": "below_rc above_rc"})
    ds = xr.Dataset(data, coords={"time": (("sample",), np.asarray(cols["time_s"], dtype=float),
                                           {"units": f"seconds since {epoch}", "calendar": "standard",
                                            "long_name": TRACE_COLUMNS["time_s"][1]}),
                                  "rc_ebits_s": ("rc_ebits_s", np.asarray(run.rc_hz, dtype=float), {"units": "1/s"})})
    meta = _meta(run)
    ds.attrs.update({"title": "qcsnet link traces", "Conventions": "CF-1.8",
                     "qcsnet_version": meta["qcsnet_version"], "epoch_utc": meta["epoch_utc"],
                     "step_s": meta["step_s"], "source_rate_hz": meta["source_rate_hz"],
                     "elevation_mask_deg": meta["elevation_mask_deg"]})
    ds.attrs.update({k: meta[k] for k in ("sky", "dark_hz", "cloud_seed") if k in meta})
    ds.attrs.update(meta["link_budget"])
    return ds


def quisp_passes(run):
    """The passes of every link, as QuISP reads them (module docstring).

    Returns
    -------
    list of dict
        One per pass: ``satellite``, ``station`` (index), ``pass`` (from 0 per link) and
        ``index`` (the pass's time indices).
    """
    vis = run.visible()
    out = []
    for s_ in range(vis.shape[0]):
        for g in range(vis.shape[1]):
            for k, (start, stop) in enumerate(intervals(vis[s_, g], np.arange(vis.shape[2]), 1)):
                out.append({"satellite": s_, "station": g, "pass": k, "index": np.arange(int(start), int(stop))})
    return out


def _quisp_files(run, staged) -> tuple[list, int]:
    """Write the QuISP traces under ``staged/quisp``; returns (file names, samples)."""
    s = run.samples
    folder = staged / "quisp"
    folder.mkdir()
    passes = quisp_passes(run)
    wsat = max(3, len(str(max(0, s.n_satellites - 1))))
    wpass = max(3, len(str(max([p["pass"] for p in passes], default=0))))
    labels = [file_label(n) for n in s.station]
    index_rows, names, samples = [], [], 0
    for p in passes:
        i, sat, g = p["index"], p["satellite"], p["station"]
        stem = f"sat{sat:0{wsat}d}_{labels[g]}_pass{p['pass']:0{wpass}d}"
        t = s.time_s[i]
        rng = s.range_m[sat, g, i]
        el = s.elevation_deg[sat, g, i]
        t_atm = run.link.channel.transmittance(np.sin(np.radians(el.astype(float))))
        if run.sky is not None and run.sky.cloudy is not None:  # a cloud carries nothing
            t_atm = np.where(run.sky.cloudy[g, i], 0.0, t_atm)
        times = [repr(float(x)) for x in t]
        atomic_write_text(folder / f"{stem}_distance.csv", "".join(f"{a},{b:.9g}\n" for a, b in zip(times, rng,
                                                                                                     strict=True)))
        atomic_write_text(folder / f"{stem}_t_atm.csv", "".join(f"{a},{b:.9g}\n" for a, b in zip(times, t_atm,
                                                                                                  strict=True)))
        names += [f"quisp/{stem}_distance.csv", f"quisp/{stem}_t_atm.csv"]
        iso = run.utc_iso([t[0], t[-1]])
        index_rows.append({"satellite": sat, "station": s.station[g], "pass": p["pass"], "start_s": times[0],
                           "stop_s": times[-1], "start_utc": iso[0], "stop_utc": iso[1], "samples": len(i),
                           "max_elevation_deg": float(el.max()), "min_range_m": float(rng.min()),
                           "distance_csv": f"{stem}_distance.csv", "t_atm_csv": f"{stem}_t_atm.csv"})
        samples += len(i)
    check_unique(names, "QuISP trace files")
    import pandas as pd

    columns = ["satellite", "station", "pass", "start_s", "stop_s", "start_utc", "stop_utc", "samples",
               "max_elevation_deg", "min_range_m", "distance_csv", "t_atm_csv"]
    atomic_write_text(folder / "passes.csv", pd.DataFrame(index_rows, columns=columns).to_csv(
        index=False, float_format="%.9g", lineterminator="\n"))
    return names + ["quisp/passes.csv"], samples


def export_traces(source=None, out=None, format: str = "csv", date=None) -> ExportResult:
    """Write a scenario's link traces into ``out`` as one output set (module docstring).

    Parameters
    ----------
    source : NetworkScenario, ExportRun or None
        The scenario (run now; None: the paper's) or a prepared run
        (:func:`~qcsnet.exports.run.prepare_export`).
    out : path
        The folder (created if missing); it then holds exactly this export and
        ``scenario.toml`` (:func:`qcsnet.output.files.output_set`).
    format : {"csv", "netcdf", "quisp"}
    date : str, optional
        ISO 8601 UTC date of t = 0 (with a scenario; default 2026-01-01T00:00Z).

    Returns
    -------
    ExportResult
    """
    if format not in TRACE_FORMATS:
        raise InputError(f"format = {format!r} is not a trace format; allowed are {', '.join(TRACE_FORMATS)}")
    if out is None:
        raise InputError("out is required: the folder the traces are written to")
    run = as_export_run(source, date)
    n = int(np.count_nonzero(run.visible()))
    name_bytes = max((len(x.encode()) for x in run.samples.station), default=0)
    sky = run.sky
    sky_bytes = (SKY_ROW_BYTES["sun_elevation_deg"] if sky is not None and sky.has_sun else 0) \
        + (SKY_ROW_BYTES["cloudy"] if sky is not None and sky.cloudy is not None else 0)
    disk = n * {"csv": CSV_ROW_BYTES + name_bytes + 2 * len(run.rc_hz) + sky_bytes,
                "netcdf": NETCDF_ROW_BYTES + name_bytes + sky_bytes, "quisp": QUISP_LINE_BYTES}[format]
    check_export_size(out, f"the {format} link traces ({n:,} samples)", disk * BUILD_FACTOR, disk)
    from qcsnet.scenario import to_toml

    with output_set(out, f"export traces --format {format}") as staged:
        atomic_write_text(staged / "scenario.toml", to_toml(run.cfg))
        if format == "quisp":
            names, records = _quisp_files(run, staged)
        else:
            cols = trace_columns(run)
            records = len(cols["time_s"])
            if format == "csv":
                atomic_write_text(staged / "links.csv", _csv_text(run, cols))
                atomic_write_text(staged / "links.json", _csv_meta(run, cols))
                names = ["links.csv", "links.json"]
            else:
                write_netcdf(_netcdf_dataset(run, cols), staged / "links.nc")
                names = ["links.nc"]
    return ExportResult(f"traces ({format})", out, sorted(names + ["scenario.toml"]), records)
