"""Animated world map of a network run: ground tracks, satellites, links above the cut-off
rate and station pairs in sync, one frame per instant of a
:func:`qcsnet.studies.network_map.network_map` Dataset.

Drawn with matplotlib's object API on the project's map (:func:`qcsnet.output.plots.new_figure`,
the Natural Earth coastlines of :mod:`qcsnet.output.coastlines`), and written frame by
frame with matplotlib's movie writers: a GIF with ``PillowWriter`` always, an MP4 with
``FFMpegWriter`` where ``ffmpeg`` is on PATH. The size of what the writers hold is checked
against the memory budget before the first frame is drawn (:func:`check_animation_size`).

Under a sky other than the paper's (the Dataset's ``sky`` attribute) each frame also shows
the date and the sky; with the Sun (``sun_lat_deg``) the night side of the Earth is shaded
from the subsolar point (:func:`night_alpha`: nothing where the Sun is up, a light shade from
the terminator to astronomical twilight, the full shade beyond), and under ``weather`` the
stations under cloud are ringed in grey. The paper's sky's frames are unchanged.
"""

from __future__ import annotations

import shutil
import sys

import numpy as np

from qcsnet.bounds import check_number
from qcsnet.budget import check_allocation

__all__ = ["DEFAULT_DPI", "DEFAULT_FPS", "MAP_SIZE_IN", "NIGHT_ALPHA", "NIGHT_GRID_DEG", "animation_bytes",
           "check_animation_size", "draw_frame", "ffmpeg_available", "frame_size_px", "new_map", "night_alpha",
           "night_grid", "render_animation", "sun_elevation_on_map"]

MAP_SIZE_IN = (8.0, 4.6)  # figure width, height [inch]: the 2:1 world map, its title and legend
DEFAULT_DPI = 72  # [dots per inch]: 576 x 332 pixels a frame
DEFAULT_FPS = 10  # frames per second
MAX_FPS = 50  # a GIF's frame delay is in hundredths of a second, and viewers slow delays under 20 ms
DPI_RANGE = (20, 300)
FRAME_BYTES_PER_PIXEL = 4  # a frame held by the writer (RGBA from savefig, RGB kept) plus its palette copy
SYNC_COLOR, LINK_COLOR, SAT_COLOR = "#2ca02c", "#1f77b4", "#d62728"
CLOUD_COLOR = "0.45"  # the ring on a station under cloud
NIGHT_COLOR = (0.05, 0.05, 0.2)  # the night side's shade (RGB)
NIGHT_ALPHA = 0.45  # its opacity beyond astronomical twilight; from the terminator to there, half of it
NIGHT_GRID_DEG = 0.5  # cells of the night shade [deg]
ASTRONOMICAL_TWILIGHT_DEG = -18.0  # the Sun's elevation where the night sky is reached


def sun_elevation_on_map(sun_lat_deg: float, sun_lon_deg: float, lon_deg, lat_deg):
    """The Sun's elevation [deg] at map points, from the subsolar point (the network level's sphere).

    ``sin h = sin(lat) sin(lat_s) + cos(lat) cos(lat_s) cos(lon - lon_s)``: the angle between a
    point's vertical and the Sun's direction, 90 deg minus the Sun's zenith angle.
    """
    la, lo = np.radians(np.asarray(lat_deg, dtype=float)), np.radians(np.asarray(lon_deg, dtype=float))
    ls, os_ = np.radians(sun_lat_deg), np.radians(sun_lon_deg)
    s = np.sin(la) * np.sin(ls) + np.cos(la) * np.cos(ls) * np.cos(lo - os_)
    return np.degrees(np.arcsin(np.clip(s, -1.0, 1.0)))


def night_alpha(sun_lat_deg: float, sun_lon_deg: float, lon_deg, lat_deg):
    """Opacity of the night shade at map points: 0 where the Sun is up (elevation >= 0), from
    ``NIGHT_ALPHA / 2`` at the terminator to ``NIGHT_ALPHA`` at astronomical twilight (-18 deg)
    and beyond."""
    h = sun_elevation_on_map(sun_lat_deg, sun_lon_deg, lon_deg, lat_deg)
    depth = np.clip(h / ASTRONOMICAL_TWILIGHT_DEG, 0.0, 1.0)
    return np.where(h < 0.0, NIGHT_ALPHA * (0.5 + 0.5 * depth), 0.0)


def night_grid():
    """Cell centres of the night shade: longitudes (W,) and latitudes (H,) [deg], south first."""
    lon = np.arange(-180.0 + NIGHT_GRID_DEG / 2, 180.0, NIGHT_GRID_DEG)
    lat = np.arange(-90.0 + NIGHT_GRID_DEG / 2, 90.0, NIGHT_GRID_DEG)
    return lon, lat


def _night_rgba(ds, i: int) -> np.ndarray:
    """The night shade of frame ``i`` as an RGBA image (H, W, 4), row 0 the south."""
    lon, lat = night_grid()
    alpha = night_alpha(float(ds["sun_lat_deg"].values[i]), float(ds["sun_lon_deg"].values[i]), lon[None, :],
                        lat[:, None])
    rgba = np.empty(alpha.shape + (4,))
    rgba[..., :3] = NIGHT_COLOR
    rgba[..., 3] = alpha
    return rgba


def frame_size_px(dpi: float = DEFAULT_DPI) -> tuple[int, int]:
    """Width and height of one frame [pixels] at ``dpi``: :data:`MAP_SIZE_IN` rounded to even
    numbers of pixels (H.264 needs them, and FFMpegWriter would otherwise resize the figure
    under the GIF writer)."""
    return 2 * round(MAP_SIZE_IN[0] * dpi / 2), 2 * round(MAP_SIZE_IN[1] * dpi / 2)


def animation_bytes(frames: int, dpi: float = DEFAULT_DPI) -> float:
    """Memory the writers hold for ``frames`` frames at ``dpi`` [bytes] (PillowWriter keeps
    every frame until it writes the GIF); also an upper bound of the GIF's size."""
    w, h = frame_size_px(dpi)
    return float(frames) * w * h * FRAME_BYTES_PER_PIXEL


def check_animation_size(frames: int, fps: float, dpi: float = DEFAULT_DPI) -> None:
    """Refuse, before drawing, frame rates and resolutions outside the allowed ranges and an
    animation above the memory budget (one-line InputError)."""
    check_number("fps", fps, 1, MAX_FPS, unit="frames/s")
    check_number("dpi", dpi, *DPI_RANGE, unit="dots/inch")
    w, h = frame_size_px(dpi)
    check_allocation(f"the animation ({frames:,} frames of {w} x {h} pixels)", animation_bytes(frames, dpi),
                     "give fewer --frames or a lower --dpi")


def ffmpeg_available() -> bool:
    """Whether an ``ffmpeg`` executable is on PATH (MP4 output)."""
    return shutil.which("ffmpeg") is not None


def new_map(ds, dpi: float = DEFAULT_DPI):
    """A figure with the world map of ``ds`` (coastlines, stations, axes, legend) and the
    artists that :func:`draw_frame` moves.

    The map that stays the same is drawn once and kept as the figure's background image
    (``figimage``), under a transparent axes at its place with the moving artists, so a
    frame draws only what moves.

    Returns
    -------
    fig : matplotlib.figure.Figure
    artists : dict
        ``tails``, ``satellites``, ``links``, ``pairs`` and ``title``.
    """
    from matplotlib.collections import LineCollection

    from qcsnet.output.plots import new_figure

    w, h = frame_size_px(dpi)
    base = new_figure(w / dpi, h / dpi)
    base.set_dpi(dpi)
    ax = base.subplots()
    _draw_static_map(ds, ax)
    base.canvas.draw()
    background = np.asarray(base.canvas.buffer_rgba()).copy()
    box = ax.get_position()  # after the layout and the equal aspect are applied
    title = ax.title.get_position()  # in axes coordinates

    fig = new_figure(w / dpi, h / dpi)
    fig.set_layout_engine("none")
    fig.set_dpi(dpi)
    fig.figimage(background, 0, 0, origin="upper", zorder=0)
    top = fig.add_axes(box, zorder=1)
    top.set_xlim(ax.get_xlim())
    top.set_ylim(ax.get_ylim())
    top.set_axis_off()
    top.patch.set_alpha(0.0)
    artists = {
        "pairs": top.add_collection(LineCollection([], colors=SYNC_COLOR, linewidths=2.0, alpha=0.8, zorder=3)),
        "links": top.add_collection(LineCollection([], colors=LINK_COLOR, linewidths=0.8, zorder=4)),
        "tails": top.plot([], [], "-", color=SAT_COLOR, lw=0.6, alpha=0.6, zorder=2)[0],
        "satellites": top.plot([], [], "o", color=SAT_COLOR, ms=4, zorder=6)[0],
        "title": top.text(*title, "", transform=top.transAxes, ha="center", va="baseline", fontsize=8),
    }
    if "sky" in ds.attrs:
        artists["clock"] = top.text(0.99, 0.015, "", transform=top.transAxes, ha="right", va="bottom", fontsize=6,
                                    zorder=7, bbox={"facecolor": "white", "alpha": 0.8, "lw": 0, "pad": 1.5})
    if "sun_lat_deg" in ds:
        artists["night"] = top.imshow(_night_rgba(ds, 0), extent=(-180, 180, -90, 90), origin="lower",
                                      interpolation="nearest", aspect="auto", zorder=1)
    if "cloudy" in ds:
        artists["cloudy"] = top.plot([], [], "o", mfc="none", mec=CLOUD_COLOR, mew=1.5, ms=9, zorder=5)[0]
    return fig, artists


def _draw_static_map(ds, ax) -> None:
    """What every frame shares: coastlines, stations, axes and the legend."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    from qcsnet.output.coastlines import coastlines

    ax.add_collection(LineCollection(coastlines(), colors="0.45", linewidths=0.5))
    slon, slat = ds["lon_deg"].values, ds["lat_deg"].values
    ax.plot(slon, slat, "k^", ms=4, zorder=5)
    if slon.size <= 20:
        for name, x, y in zip(ds["station"].values, slon, slat, strict=True):
            ax.annotate(str(name), (x, y), fontsize=6, xytext=(3, 3), textcoords="offset points", zorder=5)
    ax.set_xlim(-180, 180)
    ax.set_ylim(-90, 90)
    ax.set_aspect("equal")
    ax.set_xticks(np.arange(-180, 181, 60))
    ax.set_yticks(np.arange(-90, 91, 30))
    ax.set_xlabel("longitude [deg]", fontsize=8)
    ax.set_ylabel("latitude [deg]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title(" ", fontsize=8)  # keeps the title's room in the layout; each frame writes its own
    tail_min = ds.attrs["tail_samples"] * ds.attrs["step_s"] / 60.0
    handles = [Line2D([], [], color=SAT_COLOR, marker="o", lw=0.6, ms=4),
               Line2D([], [], color=LINK_COLOR, lw=0.8), Line2D([], [], color=SYNC_COLOR, lw=2.0),
               Line2D([], [], color="k", marker="^", lw=0, ms=4)]
    labels = [f"satellite, last {tail_min:.0f} min of ground track", "uplink above R_c", "pair in sync", "station"]
    if "sun_lat_deg" in ds:
        from matplotlib.patches import Patch

        handles.append(Patch(facecolor=NIGHT_COLOR, alpha=NIGHT_ALPHA, lw=0))
        labels.append("night (Sun below the horizon; darker below -18 deg)")
    if "cloudy" in ds:
        handles.append(Line2D([], [], marker="o", mfc="none", mec=CLOUD_COLOR, mew=1.5, ms=7, lw=0))
        labels.append("station under cloud (links cut)")
    ax.legend(handles, labels, loc="lower left", fontsize=6, framealpha=0.85)


def _broken(lon, lat):
    """Polylines (rows of ``lon``, ``lat``) as one NaN-separated path, also broken where a
    row crosses the antimeridian (the sample after the jump is dropped)."""
    lon = np.asarray(lon, dtype=float)
    lat = np.asarray(lat, dtype=float)
    lon = np.concatenate([lon, np.full((lon.shape[0], 1), np.nan)], axis=1)
    lat = np.concatenate([lat, np.full((lat.shape[0], 1), np.nan)], axis=1)
    jump = np.zeros(lon.shape, dtype=bool)
    jump[:, 1:] = np.abs(np.diff(lon, axis=1)) > 180.0
    lon[jump] = np.nan
    return lon.ravel(), lat.ravel()


def _segments(lon_a, lat_a, lon_b, lat_b):
    """Line segments a -> b on the map, b's longitude shifted by 360 deg where that is shorter."""
    lon_b = lon_b + 360.0 * np.round((lon_a - lon_b) / 360.0)
    return np.stack([np.stack([lon_a, lat_a], -1), np.stack([lon_b, lat_b], -1)], axis=1)


def draw_frame(ds, artists, i: int) -> None:
    """Move the artists of :func:`new_map` to frame ``i`` of ``ds``."""
    k = int(ds["frame_index"].values[i])
    lat, lon = ds["sat_lat_deg"].values, ds["sat_lon_deg"].values  # (T, S)
    lo = max(0, k - int(ds.attrs["tail_samples"]))
    artists["tails"].set_data(*_broken(lon[lo:k + 1].T, lat[lo:k + 1].T))
    artists["satellites"].set_data(lon[k], lat[k])
    slon, slat = ds["lon_deg"].values, ds["lat_deg"].values
    sat, sta = np.nonzero(ds["link"].values[i])
    artists["links"].set_segments(_segments(slon[sta], slat[sta], lon[k, sat], lat[k, sat]))
    on = ds["in_sync"].values[i]
    a, b = ds["pair_a"].values[on], ds["pair_b"].values[on]
    artists["pairs"].set_segments(_segments(slon[a], slat[a], slon[b], slat[b]))
    t_h = float(ds["frame_time_s"].values[i]) / 3600.0
    at = ds.attrs
    artists["title"].set_text(
        f"t = {t_h:6.2f} h   h = {at['altitude_km']:g} km, {at['satellites']} satellites, R_c = {at['rc_ebits_s']:g} "
        f"ebits/s, tau = {at['tau_s']:g} s: {int(on.sum())} of {on.size} pairs in sync, {sat.size} links up")
    if "night" in artists:
        artists["night"].set_data(_night_rgba(ds, i))
    if "cloudy" in artists:
        cloudy = ds["cloudy"].values[i]
        artists["cloudy"].set_data(slon[cloudy], slat[cloudy])
    if "clock" in artists:
        when = np.datetime64(at["epoch_utc"].replace("Z", "")) + np.timedelta64(
            int(round(float(ds["frame_time_s"].values[i]))), "s")
        extra = f", {int(ds['cloudy'].values[i].sum())} of {ds.sizes['station']} stations under cloud" \
            if "cloudy" in ds else ""
        artists["clock"].set_text(f"{np.datetime_as_string(when, unit='m')} UTC, sky {at['sky']}{extra}")


def render_animation(ds, gif_path, mp4_path=None, fps: float = DEFAULT_FPS, dpi: float = DEFAULT_DPI,
                     progress: bool = False) -> int:
    """Draw every frame of ``ds`` and write the GIF (and the MP4 where ``mp4_path`` is given).

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`qcsnet.studies.network_map.network_map`.
    gif_path, mp4_path : path
        Files written by ``PillowWriter`` and ``FFMpegWriter`` (which needs ``ffmpeg`` on
        PATH: see :func:`ffmpeg_available`). Write them into a staging folder
        (:func:`qcsnet.output.files.output_set`) for an atomic result.
    fps : float
        Frames per second of the files [1/s].
    dpi : float
        Resolution [dots per inch] of the :data:`MAP_SIZE_IN` figure.
    progress : bool
        A progress bar over the frames on stderr (on a terminal only).

    Returns
    -------
    int
        Frames written.
    """
    import contextlib

    from matplotlib.animation import FFMpegWriter, PillowWriter

    n = ds.sizes["frame"]
    check_animation_size(n, fps, dpi)
    fig, artists = new_map(ds, dpi)
    frames = range(n)
    if progress:
        from tqdm import tqdm

        frames = tqdm(frames, desc="animate", unit="frame", disable=None, leave=False, file=sys.stderr)
    with contextlib.ExitStack() as stack:
        writers = [stack.enter_context(PillowWriter(fps=fps).saving(fig, str(gif_path), dpi))]
        if mp4_path is not None:
            writers.append(stack.enter_context(FFMpegWriter(fps=fps).saving(fig, str(mp4_path), dpi)))
        for i in frames:
            draw_frame(ds, artists, i)
            for w in writers:
                w.grab_frame()
    return n
