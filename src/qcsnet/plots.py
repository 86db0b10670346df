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
    ds = ds.squeeze()  # axes of one value (a single R_c, say) are not worth a dimension
    swept = list(ds["percent_connected_mean"].dims)
    fig = new_figure()
    ax = fig.add_subplot()
    v = ds["percent_connected_mean"]
    if not swept:
        ax.bar([0], [float(v)], color="k")
        ax.set_ylabel("mean time synchronised [%]")
        save(fig, path)
        return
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


def _draw_coastlines(ax):
    from .coastlines import coastlines

    for line in coastlines():
        ax.plot(line[:, 0], line[:, 1], color="0.45", lw=0.5)


def _wrapped(ax, lon, lat, **kw):
    """Plot a lon/lat polyline, breaking it where it crosses the antimeridian."""
    lon = np.asarray(lon)
    lat = np.asarray(lat)
    cuts = np.flatnonzero(np.abs(np.diff(lon)) > 180.0) + 1
    first = True
    for a, b in zip(np.split(lon, cuts), np.split(lat, cuts)):
        ax.plot(a, b, **(kw if first else {k: v for k, v in kw.items() if k != "label"}))
        first = False


def plot_shadow(ds, path, stations=()):
    """World map: instantaneous and swept shadow, ground track, satellite, coastlines, cities."""
    fig = new_figure(10, 5.2)
    ax = fig.add_subplot()
    lon, lat = ds["lon"].values, ds["lat"].values
    ax.contourf(lon, lat, ds["swept"].values.astype(float), levels=[0.5, 1.5], colors=["#9ecae1"], alpha=0.7)
    ax.contourf(lon, lat, ds["instantaneous"].values.astype(float), levels=[0.5, 1.5], colors=["#3182bd"],
                alpha=0.8)
    _draw_coastlines(ax)
    _wrapped(ax, ds["track_lon"].values, ds["track_lat"].values, color="r", lw=0.8, ls="--",
             label="ground track (one orbit)")
    a = ds.attrs
    if a["tau_s"] > 0:
        t = ds["track_time"].values
        sel = np.abs(t) <= a["tau_s"] / 2
        _wrapped(ax, ds["track_lon"].values[sel], ds["track_lat"].values[sel], color="r", lw=2.5,
                 label=f"track within tau = {a['tau_s']:g} s")
    ax.plot(a["sub_satellite_lon_deg"], a["sub_satellite_lat_deg"], "o", color="r", ms=7, label="satellite")
    for s in stations:
        ax.plot(s.lon_deg if s.lon_deg <= 180 else s.lon_deg - 360, s.lat_deg, "k.", ms=6)
        ax.annotate(s.name, (s.lon_deg if s.lon_deg <= 180 else s.lon_deg - 360, s.lat_deg), fontsize=7,
                    xytext=(3, 3), textcoords="offset points")
    ax.set_xlim(-180, 180)
    ax.set_ylim(-90, 90)
    ax.set_aspect("equal")
    ax.set_xlabel("longitude [deg]")
    ax.set_ylabel("latitude [deg]")
    ax.set_title(f"Shadow at {a['altitude_km']:g} km, R_c = {a['rc_ebits_s']:g} ebits/s: "
                 f"{a['angular_diameter_deg']:.1f} deg across, {a['angular_length_deg']:.1f} deg along track "
                 f"with tau = {a['tau_s']:g} s", fontsize=9)
    ax.legend(loc="lower left", fontsize=7)
    save(fig, path)


def plot_dual_link(ds, path):
    """Rate product and both-connected fraction against distance, one line per altitude."""
    fig = new_figure(10, 4)
    ax1, ax2 = fig.subplots(1, 2)
    d = ds["distance_km"].values
    for h in ds["altitude_km"].values:
        ax1.semilogy(d, np.maximum(ds["rate_product_hz2"].sel(altitude_km=h).values, 1e-3), "o-", ms=3,
                     label=f"{h:g} km")
        ax2.plot(d, 100 * ds["both_connected_fraction"].sel(altitude_km=h).values, "o-", ms=3, label=f"{h:g} km")
    ax1.set_xlabel("station arc distance d [km]")
    ax1.set_ylabel("day-averaged Q1 Q2 [1/s^2]")
    ax2.set_xlabel("station arc distance d [km]")
    ax2.set_ylabel(f"pass both connected (R_c = {ds.attrs['rc_ebits_s']:g}) [%]")
    ax1.legend(fontsize=8, title="altitude")
    ax2.legend(fontsize=8, title="altitude")
    save(fig, path)


def plot_traces(ds, path):
    """Connection traces of both stations, then one sync-trace row per panel value."""
    panel = ds.attrs["panel"]
    n = ds.sizes[panel]
    fig = new_figure(10, 2.0 * (n + 1) + 0.5)
    axes = fig.subplots(n + 1, 1, sharex=True, squeeze=False)[:, 0]
    t_h = ds["time"].values / 3600
    for j, st in enumerate(ds["station"].values):
        up = ds["uplink_hz"].isel(station=j).max("satellite").values
        axes[0].plot(t_h, up, lw=0.6, label=f"{st} (best satellite)")
    axes[0].set_ylabel("uplink [1/s]")
    axes[0].set_title("connection trace", fontsize=9)
    axes[0].legend(fontsize=7, loc="upper right")
    for i in range(n):
        ax = axes[i + 1]
        for j, st in enumerate(ds["station"].values):
            ax.plot(t_h, ds["sync_hz"].isel({panel: i, "station": j}).values, lw=0.6,
                    label=f"{st}: {ds['percent_synchronised'].isel({panel: i, 'station': j}).item():.1f}% synced")
        what = "" if panel == "design" else f"{panel} = {ds[panel].values[i]:g}, "
        ax.set_title(f"sync trace, {what}R_c = {ds.attrs['rc_ebits_s']:g}", fontsize=9)
        ax.set_ylabel("uplink [1/s]")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time [h]")
    save(fig, path)
