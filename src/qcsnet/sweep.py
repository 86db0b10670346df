"""Design sweeps: a grid over scenario or hardware parameters, on any executor, resumable.

A sweep file (TOML) has a ``[base]`` table, a network scenario as ``qcsnet network``
reads it, and a ``[grid]`` table of parameter -> list of numbers. Every combination is
one design point; its figures of merit are those of ``qcsnet network``.

Parameter names are the scenario's keys (``altitude_km``, ``sats_per_orbit``,
``orbits``, ``tilt_deg``, ``tau_s``, ``rc``, ``days``, ...), dotted keys of its tables
(``hardware.satellite_aperture_m``, ``acquisition.jitter_fwhm_ps``), or a table key
alone where it is unambiguous (``satellite_aperture_m``). A swept value of a
list-valued key is that one value (``tau_s = [100, 500]`` sweeps two single hold-over
times); ``tilt_deg = T`` sweeps the paper's alternating +T/-T design.

Each finished point is written atomically to ``OUT/points/`` as it completes, keyed by
a hash of its full scenario, so an interrupted sweep resumes without recomputing or
losing any point; the grid then becomes one xarray Dataset (``OUT/sweep.nc``) with one
dimension per swept parameter (plus ``pair``, and ``rc_ebits_s`` / ``tau_s`` /
``altitude_km`` where the base holds several). Points are deterministic, so results do
not depend on the executor or the number of workers.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from concurrent.futures import Executor, Future, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import AcquisitionConfig, alternating_tilts, ConfigError, HardwareConfig, NetworkScenario, load_scenario, read_toml
from .io import atomic_write_text, ensure_dir, write_netcdf
from .scenario import FIGURE_COLUMNS

FIGURES = [c for c in FIGURE_COLUMNS if c not in ("altitude_km", "rc_ebits_s", "tau_s", "pair")]
_TABLES = {"hardware": HardwareConfig, "acquisition": AcquisitionConfig}
_LIST_KEYS = {"altitude_km", "tau_s", "rc"}


@dataclass
class SweepSpec:
    """A parsed sweep: the base scenario (as a dict) and the grid, in file order."""

    base: dict
    grid: dict  # canonical parameter name -> list of float
    name: str = "sweep"

    @property
    def shape(self):
        return tuple(len(v) for v in self.grid.values())

    def points(self):
        """(index tuple, {parameter: value}) for every grid point, C order."""
        keys = list(self.grid)
        for idx in itertools.product(*(range(n) for n in self.shape)):
            yield idx, {k: self.grid[k][i] for k, i in zip(keys, idx)}


def canonical_name(name: str) -> str:
    """The scenario key a grid parameter names, or a ConfigError listing what is allowed."""
    top = set(NetworkScenario.model_fields) - {"hardware", "acquisition", "stations", "planes",
                                                "walker", "loss_average"}
    if name in top:
        return name
    if "." in name:
        table, key = name.split(".", 1)
        if table in _TABLES and key in _TABLES[table].model_fields:
            return name
    owners = [t for t, model in _TABLES.items() if name in model.model_fields]
    if len(owners) == 1:
        return f"{owners[0]}.{name}"
    allowed = sorted(top) + [f"{t}.{k}" for t, m in _TABLES.items() for k in m.model_fields]
    raise ConfigError(f"grid parameter {name!r} is not known; allowed are {', '.join(allowed)}")


def parse_sweep(data: dict, name="sweep") -> SweepSpec:
    """Validate a sweep (the TOML's tables as a dict) into a :class:`SweepSpec`."""
    unknown = set(data) - {"base", "grid"}
    if unknown:
        raise ConfigError(f"sweep file: unknown table(s) {sorted(unknown)}; allowed are base, grid")
    base = data.get("base", {})
    grid_in = data.get("grid")
    if not grid_in:
        raise ConfigError("sweep file: [grid] is empty; give at least one parameter = [values]")
    grid = {}
    for key, values in grid_in.items():
        canon = canonical_name(key)
        if not isinstance(values, list):
            values = [values]
        if not values:
            raise ConfigError(f"grid.{key} is empty; give at least one value")
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"grid.{key} = {v!r} is not a number; grid values must be numbers")
        if len(set(values)) != len(values):
            raise ConfigError(f"grid.{key} = {values!r} repeats a value")
        grid[canon] = [float(v) for v in values]
    spec = SweepSpec(base, grid, name)
    for _, point in spec.points():  # every point must be a valid scenario
        point_scenario(spec, point)
    return spec


def load_sweep(path) -> SweepSpec:
    """Read and validate a sweep TOML file."""
    return parse_sweep(read_toml(path, "sweep"), Path(path).stem)


def point_scenario(spec: SweepSpec, point: dict) -> NetworkScenario:
    """The full scenario of one grid point (base with the point's values applied)."""
    data = json.loads(json.dumps(spec.base))
    for key, value in point.items():
        if "." in key:
            table, sub = key.split(".", 1)
            data.setdefault(table, {})[sub] = int(value) if _is_int_field(table, sub) else value
        elif key in _LIST_KEYS:
            data[key] = [value]
        elif key == "tilt_deg":
            orbits = int(point.get("orbits", data.get("orbits", 2)))
            data[key] = alternating_tilts(value, orbits)
        elif key in ("orbits", "sats_per_orbit"):
            if not float(value).is_integer():
                raise ConfigError(f"grid.{key} = {value!r} is not allowed; it must be a whole number")
            data[key] = int(value)
            if key == "orbits" and "tilt_deg" not in point and "tilt_deg" in data:
                data["tilt_deg"] = alternating_tilts(abs(data["tilt_deg"][0]), int(value))
        else:
            data[key] = value
    data.pop("rc_estimator", None)
    return load_scenario(None, data)


def _is_int_field(table, key):
    return _TABLES[table].model_fields[key].annotation is int


def point_key(scenario: NetworkScenario) -> str:
    """Content hash of a point's scenario (the resume key)."""
    return hashlib.sha256(json.dumps(scenario.model_dump(), sort_keys=True).encode()).hexdigest()[:16]


def evaluate_point(scenario_json: str) -> list[dict]:
    """Figures of merit of one design point (runs in a worker; JSON in, rows out)."""
    from .network_cli import resolve_rc
    from .scenario import run_network

    cfg = NetworkScenario.model_validate_json(scenario_json)
    result = run_network(cfg.build_constellations(), cfg.build_stations(), cfg.hardware.build(),
                         rc_hz=resolve_rc(cfg), tau_s=cfg.tau_s, duration_s=cfg.days * 86400.0,
                         step_s=cfg.step_s, j2=cfg.j2, loss_average=cfg.loss_average, keep_traces=False)
    return result.figures


class SerialExecutor(Executor):
    """Runs each task at submit time, in this process (the ``serial`` executor);
    :func:`run_sweep` runs its points one at a time, saving each as it finishes."""

    def submit(self, fn, /, *args, **kwargs):
        f = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001  (delivered through the future)
            f.set_exception(exc)
        return f


def run_sweep(spec: SweepSpec, executor: Executor | None = None, out: Path | str | None = None,
              progress=False, on_point=None):
    """Run every grid point not already finished in ``out``; return the sweep Dataset.

    Parameters
    ----------
    spec : SweepSpec
    executor : concurrent.futures.Executor, optional
        Where points run (serial in this process by default). A Dask
        ``Client.get_executor()`` works as well as a ``ProcessPoolExecutor``.
    out : path, optional
        Folder for finished points (``points/``) and ``sweep.nc``; enables resuming.
    on_point : callable, optional
        Called as ``on_point(params, rows)`` for each point in grid order at the end.
    """
    executor = executor or SerialExecutor()
    points_dir = ensure_dir(Path(out) / "points") if out is not None else None
    if points_dir is not None:
        for stale in points_dir.glob(".*.tmp"):  # left by a run killed mid-write
            stale.unlink(missing_ok=True)
    todo, done = [], {}
    for idx, point in spec.points():
        cfg = point_scenario(spec, point)
        key = point_key(cfg)
        path = points_dir / f"{key}.json" if points_dir else None
        if path is not None and path.is_file():
            try:
                done[idx] = json.loads(path.read_text())["rows"]
                continue
            except (ValueError, KeyError):
                pass  # a damaged file: compute the point again
        todo.append((idx, point, cfg, path))
    bar = None
    if progress:
        from tqdm import tqdm
        import sys

        bar = tqdm(total=len(todo) + len(done), initial=len(done), desc=f"sweep {spec.name}", unit="point",
                   file=sys.stderr)
    try:
        for (idx, point, _, path), rows in _completed(executor, todo):
            done[idx] = rows
            if path is not None:
                atomic_write_text(path, json.dumps({"params": point, "rows": rows}, default=_json_default))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    ds = sweep_dataset(spec, done)
    if out is not None:
        write_netcdf(ds, Path(out) / "sweep.nc")
    if on_point is not None:
        for idx, point in spec.points():
            on_point(point, done[idx])
    return ds


def _completed(executor, todo):
    """(task, rows) as points finish: inline one by one for the serial executor (so each
    is saved before the next starts), else all submitted and taken as they complete."""
    if isinstance(executor, SerialExecutor):
        for task in todo:
            yield task, evaluate_point(task[2].model_dump_json())
        return
    futures = {executor.submit(evaluate_point, task[2].model_dump_json()): task for task in todo}
    try:
        for fut in as_completed(futures):
            yield futures[fut], fut.result()
    finally:  # interrupted or failed: do not leave queued points running behind our back
        for fut in futures:
            fut.cancel()


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    raise TypeError(type(v).__name__)


def sweep_dataset(spec: SweepSpec, done: dict):
    """The grid's figures as an xarray Dataset: swept dims, then the base's extra axes, then pair."""
    import xarray as xr

    first = next(iter(done.values()))
    auto_rc = spec.base.get("rc") == "auto" and "rc" not in spec.grid  # R_c derived per point
    extra = {}
    for col in ("altitude_km", "rc_ebits_s", "tau_s"):
        if _swept_column(col) not in spec.grid and not (col == "rc_ebits_s" and auto_rc):
            values = sorted({r[col] for r in first})
            if len(values) > 1 or col == "rc_ebits_s":
                extra[col] = values
    pairs = list(dict.fromkeys(r["pair"] for r in first))
    dims = [_dim_name(k) for k in spec.grid] + list(extra) + ["pair"]
    shape = spec.shape + tuple(len(v) for v in extra.values()) + (len(pairs),)
    data = {c: np.full(shape, np.nan) for c in FIGURES}
    cutoff = np.full(spec.shape, np.nan)
    for idx, rows in done.items():
        for r in rows:
            sub = tuple(values.index(r[col]) for col, values in extra.items())
            j = pairs.index(r["pair"])
            for c in FIGURES:
                v = r[c]
                data[c][idx + sub + (j,)] = np.nan if v is None else v
            cutoff[idx] = r["rc_ebits_s"]
    coords = {_dim_name(k): np.array(v) for k, v in spec.grid.items()}
    coords.update({k: np.array(v) for k, v in extra.items()})
    coords["pair"] = np.array(pairs, dtype=object).astype(str)
    ds = xr.Dataset({c: (dims, a) for c, a in data.items()}, coords=coords)
    if auto_rc:
        ds["rc_ebits_s"] = ([_dim_name(k) for k in spec.grid], cutoff)
    ds["percent_connected_mean"] = ds["percent_connected"].mean("pair")
    ds["percent_connected_min"] = ds["percent_connected"].min("pair")
    ds["longest_gap_h_max"] = ds["longest_gap_h"].max("pair", skipna=False)
    units = {"percent_connected": "%", "longest_gap_h": "h"}
    for c in ds.data_vars:
        ds[c].attrs["units"] = "dB" if "loss_db" in c else units.get(c.split("_mean")[0].split("_min")[0]
                                                                        .split("_max")[0], "")
    if auto_rc:
        ds["rc_ebits_s"].attrs.update(units="1/s", long_name="cut-off rate derived from the photon level")
    ds.attrs.update(sweep=spec.name, base=json.dumps(spec.base), grid=json.dumps(spec.grid))
    return ds


def _swept_column(col):
    return {"rc_ebits_s": "rc"}.get(col, col)


def _dim_name(key):
    return {"rc": "rc_ebits_s"}.get(key, key)


def point_summary(point: dict, rows: list[dict]) -> dict:
    """One JSON object per grid point: its parameters, network-wide figures, and the pairs."""
    pct = [r["percent_connected"] for r in rows]
    gaps = [r["longest_gap_h"] for r in rows]
    finite_gaps = [g for g in gaps if g is not None and math.isfinite(g)]
    return {**point,
            "percent_connected_mean": float(np.mean(pct)),
            "percent_connected_min": float(np.min(pct)),
            "longest_gap_h_max": (max(finite_gaps) if len(finite_gaps) == len(gaps) else None),
            "pairs": rows}
