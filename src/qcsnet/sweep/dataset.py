"""The sweep's results as one xarray Dataset: one dimension per swept parameter, then the
base's extra axes (R_c, tau, altitude where it holds several), then the station pair.

Each point's figures go through the one converter
(:func:`qcsnet.network.metrics.figures_arrays`) and are stacked on the grid.
"""

from __future__ import annotations

import json
import math

import numpy as np

from qcsnet.errors import InputError
from qcsnet.network.metrics import figure_units, figures_arrays
from qcsnet.sweep.spec import SweepSpec

DESIGN_AXES = ("altitude_km", "rc_ebits_s", "tau_s")  # the figures' own design axes, besides pair


def sweep_dataset(spec: SweepSpec, done: dict):
    """The grid's figures as an xarray Dataset: swept dims, then the base's extra axes, then pair.

    Parameters
    ----------
    spec : SweepSpec
    done : dict
        Grid index tuple -> that point's figure rows (:class:`~qcsnet.network.metrics.PairFigures`
        or their dicts).
    """
    import xarray as xr

    if spec.kind == "timing":
        return timing_sweep_dataset(spec, done)
    # axes derived per point (rc = "auto", tau_s = "auto") become variables over the grid
    derived = [c for c, key in (("rc_ebits_s", "rc"), ("tau_s", "tau_s"))
               if spec.base.get(key) == "auto" and key not in spec.grid]
    swept = [_dim_name(k) for k in spec.grid]
    points = {idx: figures_arrays(rows) for idx, rows in done.items()}  # refuses pairs sharing a name
    first_axes, _ = next(iter(points.values()))
    # an axis stays when it is not swept and the base holds several values (R_c always, unless derived)
    drop = [c for c in DESIGN_AXES
            if c in swept or c in derived or (c != "rc_ebits_s" and len(first_axes[c]) == 1)]
    kept = [c for c in DESIGN_AXES if c not in drop]
    dims = swept + kept + ["pair"]
    values = {c: np.full(spec.shape, np.nan) for c in derived}
    take = tuple(0 if c in drop else slice(None) for c in DESIGN_AXES) + (slice(None),)
    data = {}
    for idx, (axes, arrays) in points.items():
        for c in derived:
            values[c][idx] = float(axes[c][0])
        for name, a in arrays.items():
            a = a[take]
            if name not in data:
                data[name] = np.full(spec.shape + a.shape, np.nan)
            data[name][idx] = a
    coords = {_dim_name(k): np.array(v) for k, v in spec.grid.items()}
    coords.update({c: np.asarray(first_axes[c], dtype=float) for c in kept})
    coords["pair"] = np.asarray(first_axes["pair"], dtype=str)
    out = xr.Dataset({name: (dims, a, {"units": figure_units(name)}) for name, a in data.items()}, coords=coords)
    labels = {"rc_ebits_s": ("1/s", "cut-off rate derived from the photon level"),
              "tau_s": ("s", "hold-over derived from the satellite clock")}
    for c in derived:
        out[c] = (swept, values[c], {"units": labels[c][0], "long_name": labels[c][1]})
    out["percent_connected_mean"] = out["percent_connected"].mean("pair").assign_attrs(units="%")
    out["percent_connected_min"] = out["percent_connected"].min("pair").assign_attrs(units="%")
    out["longest_gap_h_max"] = out["longest_gap_h"].max("pair", skipna=False).assign_attrs(units="h")
    out.attrs.update(sweep=spec.name, base=json.dumps(spec.base), grid=json.dumps(spec.grid))
    return out


TIMING_COLUMNS = ("percent_within_precision", "te_rms_ns", "te_p95_ns", "te_p999_ns", "te_max_ns",
                  "filter_sigma_rms_ns", "longest_unsynced_h", "n_measurements")
TIMING_UNITS = {"percent_within_precision": "%", "longest_unsynced_h": "h", "n_measurements": "1"}


def timing_sweep_dataset(spec: SweepSpec, done: dict):
    """A timing sweep as a Dataset: swept dims, then station (and tau for MTIE/TDEV)."""
    import xarray as xr

    first = next(iter(done.values()))
    stations = [r["station"] for r in first]
    if len(set(stations)) != len(stations):
        raise InputError(f"stations = {stations!r} repeats a name; every station needs its own name")
    taus = list(first[0]["mtie_ns"])
    swept = [_dim_name(k) for k in spec.grid]
    data = {c: np.full(spec.shape + (len(stations),), np.nan) for c in TIMING_COLUMNS}
    data |= {c: np.full(spec.shape + (len(stations), len(taus)), np.nan) for c in ("mtie_ns", "tdev_ns")}
    for idx, rows in done.items():
        for j, r in enumerate(rows):
            for c in TIMING_COLUMNS:
                data[c][idx + (j,)] = np.nan if r[c] is None else r[c]
            for c in ("mtie_ns", "tdev_ns"):
                data[c][idx + (j,)] = [np.nan if r[c][t] is None else r[c][t] for t in taus]
    coords = {_dim_name(k): np.array(v) for k, v in spec.grid.items()}
    coords |= {"station": np.asarray(stations, dtype=str), "tau_s": np.asarray(taus, dtype=float)}
    variables = {c: (swept + ["station"], a, {"units": TIMING_UNITS.get(c, "ns")}) for c, a in data.items()
                 if c in TIMING_COLUMNS}
    variables |= {c: (swept + ["station", "tau_s"], data[c], {"units": "ns"}) for c in ("mtie_ns", "tdev_ns")}
    out = xr.Dataset(variables, coords=coords)
    out["percent_within_precision_mean"] = out["percent_within_precision"].mean("station").assign_attrs(units="%")
    out.attrs.update(sweep=spec.name, kind=spec.kind, base=json.dumps(spec.base), grid=json.dumps(spec.grid))
    return out


def _dim_name(key):
    return {"rc": "rc_ebits_s"}.get(key, key)


def point_summary(point: dict, rows: list[dict]) -> dict:
    """One JSON object per grid point: its parameters, network-wide figures, and the pairs
    (or, for a timing sweep, the stations)."""
    if rows and "percent_within_precision" in rows[0]:
        return {**point,
                "percent_within_precision_mean": float(np.mean([r["percent_within_precision"] for r in rows])),
                "te_p95_ns_max": float(np.max([r["te_p95_ns"] for r in rows])),
                "stations": rows}
    pct = [r["percent_connected"] for r in rows]
    gaps = [r["longest_gap_h"] for r in rows]
    finite_gaps = [g for g in gaps if g is not None and math.isfinite(g)]
    return {**point,
            "percent_connected_mean": float(np.mean(pct)),
            "percent_connected_min": float(np.min(pct)),
            "longest_gap_h_max": (max(finite_gaps) if len(finite_gaps) == len(gaps) else None),
            "pairs": rows}
