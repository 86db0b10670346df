"""The network on a world map over time: where each satellite is, which links are above
the cut-off rate and which station pairs are in sync, sampled at the frames of an
animation (drawn by :func:`qcsnet.output.animation.render_animation`).

The data are the scenario run's own: the link samples of
:func:`qcsnet.network.traces.connection_rates` on the run's time grid, judged by the
cut-off rule of :mod:`qcsnet.links`, and the paper's sync rule
(:func:`qcsnet.network.traces.sync_trace`) on that whole grid, so a pair is in sync at a
frame exactly when its sync trace is non-zero at that instant (GS1's trace, the one the
figures of merit report). Sub-satellite points are the satellites' Earth-fixed positions
(:func:`qcsnet.network.geometry.satellite_eci`, :func:`qcsnet.frames.eci_to_ecef`) seen
from the Earth's centre: geocentric latitude and longitude on the spherical Earth.

Under a sky with the Sun (``day-night``, ``weather``) each frame also holds the subsolar point
(:func:`qcsnet.network.sun.sun_ecef` in the same Earth-fixed frame, from the sky's date of
t = 0, :func:`qcsnet.scenario.sky_samples.sky_start`), from which the map shades the night side, and
the Sun's elevation at each station; under ``weather`` each station's cloudy flag.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from qcsnet.bounds import check_number
from qcsnet.budget import check_allocation
from qcsnet.errors import InputError
from qcsnet.frames import eci_to_ecef
from qcsnet.network.geometry import mean_motion_rad_s, satellite_eci
from qcsnet.network.traces import hold_over_samples, time_grid_s
from qcsnet.scenario import NetworkScenario, scenario_rc_hz, scenario_tau_s

__all__ = ["DEFAULT_FRAMES", "MAX_FRAMES", "MAX_MAP_STATIONS", "TRACK_TAIL_ORBITS", "network_map",
           "sub_satellite_points", "subsolar_point"]

DEFAULT_FRAMES = 60  # frames of an animation when none are asked for (renders in seconds)
MAX_FRAMES = 5_000  # frames of one animation at most
MAX_MAP_STATIONS = 100  # stations on one map (4,950 pairs): every pair's sync trace is computed
TRACK_TAIL_ORBITS = 0.5  # each satellite's ground track is drawn this many orbits behind it
POINT_BYTES = 64  # working memory of one satellite-time sample of the sub-satellite points


def sub_satellite_points(constellation, t_s, j2=False):
    """Geocentric latitude and longitude of each satellite's nadir on the rotating Earth.

    Parameters
    ----------
    constellation : qcsnet.network.constellation.Constellation
        The satellites (circular orbits).
    t_s : array_like, shape (T,)
        Times since the scenario epoch [s].
    j2 : bool
        Apply the secular J2 drift of the orbits.

    Returns
    -------
    lat_deg, lon_deg : ndarray of float, shape (T, S)
        Latitude in [-90, 90] and east longitude in (-180, 180] [deg].

    Notes
    -----
    ``lat = asin(z / r)`` and ``lon = atan2(y, x)`` of the Earth-fixed position; on the
    spherical Earth of the network level the nadir is the radial projection.
    """
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    radius, inc, raan, u0, _ = constellation.elements()
    check_allocation(f"the sub-satellite points ({len(radius):,} satellites x {t.size:,} time steps)",
                     float(len(radius)) * t.size * POINT_BYTES,
                     "use fewer satellites, a shorter span or a longer step_s")
    ecef = eci_to_ecef(satellite_eci(radius, inc, raan, u0, t, j2=j2), t)
    r = np.linalg.norm(ecef, axis=-1)
    lat = np.degrees(np.arcsin(np.clip(ecef[..., 2] / r, -1.0, 1.0)))
    lon = np.degrees(np.arctan2(ecef[..., 1], ecef[..., 0]))
    return lat, lon


def subsolar_point(epoch, t_s):
    """Geocentric latitude and longitude of the point with the Sun at its zenith [deg].

    Parameters
    ----------
    epoch : qcsnet.frames.Epoch
        The date of t = 0.
    t_s : array_like, shape (T,)
        Times since the epoch [s].

    Returns
    -------
    lat_deg, lon_deg : ndarray, shape (T,)
        The Sun's declination (of date) and the east longitude where it culminates, in
        (-180, 180] [deg]: ``asin(z)`` and ``atan2(y, x)`` of
        :func:`qcsnet.network.sun.sun_ecef`, the Sun of the link backgrounds.
    """
    from qcsnet.network.sun import sun_ecef

    sun = sun_ecef(epoch, t_s)
    return np.degrees(np.arcsin(np.clip(sun[:, 2], -1.0, 1.0))), np.degrees(np.arctan2(sun[:, 1], sun[:, 0]))


def network_map(cfg: NetworkScenario | None = None, frames: int = DEFAULT_FRAMES, date=None):
    """The scenario's network sampled at ``frames`` instants spread evenly over its span.

    Parameters
    ----------
    cfg : NetworkScenario, optional
        A validated scenario (default the paper's). Its span is ``days``, sampled every
        ``step_s``; an animation shows one design, so its first ``altitude_km``, first cut-off
        rate (``rc = "auto"`` derived from ``[acquisition]``) and first hold-over ``tau_s``.
    frames : int
        Instants shown, in [2, MAX_FRAMES] and at most the time samples of the span
        (``days x 86400 / step_s + 1``): the first and last sample and evenly spaced ones
        between.
    date : str or datetime, optional
        ISO 8601 UTC date of t = 0 (:func:`qcsnet.scenario.sky_samples.sky_start`): under a sky other
        than the paper's it places the Sun and overrides ``[sky] start_utc``; under the
        paper's it only labels.

    Returns
    -------
    xarray.Dataset
        On dims ``time`` (the run's grid, T), ``frame`` (F), ``satellite`` (S), ``station``
        (G) and ``pair`` (G (G - 1) / 2, named ``"GS1/GS2"``):

        - ``sat_lat_deg``, ``sat_lon_deg`` (time, satellite): sub-satellite points [deg];
        - ``frame_index`` (frame): index of each frame on ``time``; ``frame_time_s``: its time [s];
        - ``link`` (frame, satellite, station): the uplink is above R_c (usable);
        - ``in_sync`` (frame, pair): GS1's sync trace is non-zero; ``sync_satellite``
          (frame, pair): the satellite it uses (-1 where not in sync);
        - coordinates ``lat_deg``, ``lon_deg`` of the stations and ``pair_a``, ``pair_b``
          (station indices of each pair);
        - attributes ``altitude_km``, ``rc_ebits_s``, ``tau_s``, ``step_s``, ``span_s``,
          ``period_s`` (orbital period of the median orbit), ``tail_samples`` (ground-track
          samples drawn behind each satellite: ``TRACK_TAIL_ORBITS`` orbits).

        Under a sky other than the paper's, also the attributes ``sky`` and ``epoch_utc``; with
        the Sun, ``sun_lat_deg``, ``sun_lon_deg`` (frame): the subsolar point [deg]
        (:func:`subsolar_point`), and ``sun_elevation_deg`` (frame, station) [deg]; under
        ``weather``, ``cloudy`` (frame, station).
    """
    import xarray as xr

    cfg = cfg if cfg is not None else NetworkScenario()
    constellations = cfg.build_constellations()
    alt_km = next(iter(constellations))
    constellation = constellations[alt_km]
    stations = cfg.build_stations()
    if len(stations) > MAX_MAP_STATIONS:
        raise InputError(f"stations: {len(stations):,} given; a map shows at most {MAX_MAP_STATIONS} stations "
                         f"({MAX_MAP_STATIONS * (MAX_MAP_STATIONS - 1) // 2:,} pairs, each a sync trace)")
    t = time_grid_s(cfg.days * 86400.0, cfg.step_s)
    check_number("frames", frames, 2, MAX_FRAMES, integer=True, fmt=",")
    if frames > t.size:
        raise InputError(f"frames = {frames} is more than the {t.size:,} time samples of the span "
                         f"({cfg.days * 24:g} h every {cfg.step_s:g} s); give fewer frames, a longer span or a "
                         "shorter step_s")
    from qcsnet.scenario.sky_samples import sky_samples

    rc_hz = scenario_rc_hz(cfg)[0]
    tau_s = scenario_tau_s(cfg)[0]
    hardware = cfg.build_link()
    sky = sky_samples(cfg, constellation, stations, hardware, t, date)
    lat, lon = sub_satellite_points(constellation, t, j2=cfg.j2)
    index = np.unique(np.round(np.linspace(0, t.size - 1, frames)).astype(int))
    link = sky.connected(rc_hz)[:, :, index].transpose(2, 0, 1)  # (F, S, G)
    pairs = list(itertools.combinations(range(len(stations)), 2))
    window = hold_over_samples(tau_s, cfg.step_s)
    sync_sat = np.full((index.size, len(pairs)), -1, dtype=np.int32)
    for k, (a, b) in enumerate(pairs):
        sync_sat[:, k] = sky.sync_satellite(a, b, rc_hz, window)[index]
    radius = float(np.median(constellation.elements()[0]))
    period_s = 2.0 * math.pi / float(mean_motion_rad_s(radius))
    ds = xr.Dataset(
        {
            "sat_lat_deg": (("time", "satellite"), lat.astype(np.float32), {"units": "deg"}),
            "sat_lon_deg": (("time", "satellite"), lon.astype(np.float32), {"units": "deg"}),
            "frame_index": ("frame", index),
            "frame_time_s": ("frame", t[index], {"units": "s"}),
            "link": (("frame", "satellite", "station"), link),
            "in_sync": (("frame", "pair"), sync_sat >= 0),
            "sync_satellite": (("frame", "pair"), sync_sat),
        },
        coords={
            "time": ("time", t, {"units": "s", "long_name": "time since epoch"}),
            "frame": np.arange(index.size),
            "satellite": np.arange(constellation.n_satellites),
            "station": [s.name for s in stations],
            "lat_deg": ("station", [s.lat_deg for s in stations]),
            "lon_deg": ("station", [s.lon_deg if s.lon_deg <= 180 else s.lon_deg - 360 for s in stations]),
            "pair": [f"{stations[a].name}/{stations[b].name}" for a, b in pairs],
            "pair_a": ("pair", np.array([a for a, _ in pairs], dtype=int)),
            "pair_b": ("pair", np.array([b for _, b in pairs], dtype=int)),
        },
    )
    ds.attrs.update(altitude_km=float(alt_km), rc_ebits_s=float(rc_hz), tau_s=float(tau_s),
                    step_s=float(cfg.step_s), span_s=float(t[-1]), period_s=period_s,
                    tail_samples=int(max(1, round(TRACK_TAIL_ORBITS * period_s / cfg.step_s))),
                    satellites=int(constellation.n_satellites))
    if sky.model != "paper":
        ds.attrs.update(sky=sky.model, epoch_utc=sky.epoch.utc.isoformat().replace("+00:00", "Z"))
    if sky.has_sun:
        sun_lat, sun_lon = subsolar_point(sky.epoch, t[index])
        ds["sun_lat_deg"] = ("frame", sun_lat, {"units": "deg", "long_name": "latitude of the subsolar point"})
        ds["sun_lon_deg"] = ("frame", sun_lon, {"units": "deg", "long_name": "longitude of the subsolar point"})
        ds["sun_elevation_deg"] = (("frame", "station"), sky.sun_elevation_deg[:, index].T,
                                   {"units": "deg", "long_name": "the Sun's elevation at the station"})
    if sky.cloudy is not None:
        ds["cloudy"] = (("frame", "station"), sky.cloudy[:, index].T, {"long_name": "the station's sky is cloudy"})
    return ds
