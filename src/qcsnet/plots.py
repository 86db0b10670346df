"""Figures of the studies and sweeps, drawn with matplotlib's object API (no pyplot, no
display needed) and written atomically as PNG."""

from __future__ import annotations

import io

import numpy as np

from .io import atomic_write_bytes


def new_figure(width=8.0, height=4.5):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save(fig, path, dpi=110):
    """Write ``fig`` as PNG to ``path`` atomically."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write_bytes(path, buf.getvalue())


def plot_sweep(ds, path):
    """Percent of time synchronised against the swept parameters (line or map)."""
    swept = [d for d in ds["percent_connected_mean"].dims]
    fig = new_figure()
    ax = fig.add_subplot()
    v = ds["percent_connected_mean"]
    for d in swept[2:]:
        v = v.isel({d: 0})
    if len(swept) == 1:
        x = ds[swept[0]].values
        ax.plot(x, v.values, "o-", color="k", label="mean over pairs")
        for p in ds["pair"].values:
            ax.plot(x, ds["percent_connected"].sel(pair=p).squeeze().values, ".-", alpha=0.6, label=p)
        ax.set_xlabel(swept[0])
        ax.set_ylabel("time synchronised [%]")
        ax.legend(fontsize=7)
    else:
        y, x = swept[0], swept[1]
        im = ax.pcolormesh(np.arange(ds.sizes[x] + 1), np.arange(ds.sizes[y] + 1), v.transpose(y, x).values,
                           cmap="viridis", shading="flat")
        ax.set_xticks(np.arange(ds.sizes[x]) + 0.5, [f"{t:g}" for t in ds[x].values])
        ax.set_yticks(np.arange(ds.sizes[y]) + 0.5, [f"{t:g}" for t in ds[y].values])
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        fig.colorbar(im, ax=ax, label="mean time synchronised [%]")
        rest = ", ".join(f"{d} = {ds[d].values[0]:g}" for d in swept[2:])
        if rest:
            ax.set_title(rest, fontsize=9)
    save(fig, path)
