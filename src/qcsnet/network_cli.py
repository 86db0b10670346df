"""The ``network`` command's work: run a scenario, print and save its figures."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from .io import atomic_write_text, ensure_dir, json_number, rows_to_csv, write_netcdf
from .scenario import FIGURE_COLUMNS, run_network


def resolve_rc(cfg):
    """Cut-off rates [1/s]: the scenario's list, or 'auto' derived from the photon level."""
    if cfg.rc != "auto":
        return list(cfg.rc)
    from .threshold import cutoff_rate_for_network

    a = cfg.acquisition
    options = {"round_trip_tol_ps": a.round_trip_tol_ps} if a.estimator == "best" else {}
    return [cutoff_rate_for_network(cfg.hardware.source_rate_hz, method=a.estimator, trials=a.trials,
                                    options=options, jitter_fwhm_ps=a.jitter_fwhm_ps,
                                    resolution_ps=a.resolution_ps, acquisition_s=a.acquisition_ms / 1e3,
                                    dark_hz=a.dark_hz, efficiency=a.detector_efficiency, drift=a.drift)]


def figures_dataset(rows):
    """Figures of merit as an xarray Dataset indexed by row."""
    import numpy as np
    import xarray as xr

    cols = list(rows[0].keys())
    return xr.Dataset({c: ("row", np.array([r[c] for r in rows])) for c in cols})


def run_network_command(cfg, as_json=False, out: Path | None = None):
    stations = cfg.build_stations()
    constellations = cfg.build_constellations()
    hardware = cfg.hardware.build()
    if out is not None:
        out = ensure_dir(out)
    result = run_network(constellations, stations, hardware, rc_hz=resolve_rc(cfg), tau_s=cfg.tau_s,
                         duration_s=cfg.days * 86400.0, step_s=cfg.step_s, j2=cfg.j2,
                         loss_average=cfg.loss_average, keep_traces=out is not None)
    if as_json:
        typer.echo(json.dumps([{c: json_number(r[c]) for c in FIGURE_COLUMNS} for r in result.figures]))
    else:
        from .cli import format_network_table

        typer.echo(format_network_table(result.figures))
    if out is not None:
        from .config import to_toml

        atomic_write_text(out / "scenario.toml", to_toml(cfg))
        atomic_write_text(out / "figures.csv", rows_to_csv(result.figures))
        write_netcdf(figures_dataset(result.figures), out / "figures.nc")
        for alt, ds in result.traces.items():
            write_netcdf(ds, out / f"traces_{alt:g}km.nc")
            atomic_write_text(out / f"traces_{alt:g}km.csv", ds.to_dataframe().reset_index().to_csv(index=False))
    return result
