"""What the sky does at a few of a scenario's stations, for the study figures: the Sun's
elevation, day and night, the clouds, and the links judged at the sky's background.

The studies (``qcsnet traces``, ``qcsnet solar-time``) run on a subset of a scenario's
stations; this module puts them under the scenario's ``[sky]`` exactly as ``qcsnet network``
does (:func:`qcsnet.network.sky.samples_under_sky`): the backgrounds of both receivers, the
link judged at the brighter one's with the cut-off that follows the background
(:class:`qcsnet.links.BackgroundCutoff` at the detectors' dark counts), and, under
``"weather"``, the clouds of the scenario's stations drawn for *all* of its stations with the
scenario's seed (:class:`qcsnet.network.clouds.CloudModel`, as the network run draws them:
monthly, correlated or from the climatology) so that a station's clouds are
the ones ``qcsnet network`` gives it, whichever stations a study shows.

Day and night follow ``qcsnet network --sky``: a station's day is its Sun above
:data:`qcsnet.network.sky.CIVIL_TWILIGHT_DEG` (-6 deg, the end of civil twilight), its night
the rest (twilight's sky, brighter than the night's, is counted as night).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qcsnet.links import BackgroundCutoff, as_cutoff


@dataclass
class StationSky:
    """The sky at the studied stations (G of them) on a time grid (T samples).

    Attributes
    ----------
    model : str
        The scenario's ``[sky] model``.
    epoch_utc : str
        ISO 8601 UTC date of t = 0 ("" under the paper's sky, which has no Sun).
    sun_elevation_deg : ndarray, shape (G, T), or None
        The Sun's elevation at each station [deg] (None under ``"paper"`` and ``"night"``).
    night : ndarray of bool, shape (G, T)
        The Sun below -6 deg (all True under ``"night"``, all False under ``"paper"``).
    cloudy : ndarray of bool, shape (G, T)
        The station's sky cloudy (``"weather"`` only; all False otherwise).
    background_hz : float or ndarray, shape (S, G, T)
        Background a link is judged at: the brighter of its two receivers' [1/s].
    """

    model: str
    epoch_utc: str
    sun_elevation_deg: np.ndarray | None
    night: np.ndarray
    cloudy: np.ndarray
    background_hz: object


def station_cloudy(cfg, names, t_s) -> np.ndarray:
    """Cloudy (True) at each of the stations ``names`` of scenario ``cfg`` and time, shape (G, T):
    the ``"weather"`` sky's clouds drawn for all of the scenario's stations (its seed), the
    rows of ``names`` taken."""
    from qcsnet.scenario.runner import _sky_options

    stations = cfg.build_stations()
    every = [s.name for s in stations]
    cloudy = _sky_options(cfg)["clouds"].cloudy(stations, t_s, cfg.sky.start_utc)  # the network run's model
    return cloudy[[every.index(n) for n in names]]


def under_sky(cfg, samples, constellation, stations):
    """``samples`` (:class:`~qcsnet.links.LinkSamples` of ``stations``, a subset of ``cfg``'s,
    under the paper's sky) put under ``cfg``'s sky.

    Returns
    -------
    samples : LinkSamples
        With the sky's backgrounds and, under ``"weather"``, the cloudy stations' rates 0.
    sky : StationSky
    """
    names = [s.name for s in stations]
    G, T = len(stations), samples.time_s.size
    none = np.zeros((G, T), dtype=bool)
    if cfg.sky_model == "paper":
        return samples, StationSky("paper", "", None, none, none, samples.background_up_hz)
    from qcsnet.network.sky import CIVIL_TWILIGHT_DEG, samples_under_sky

    model = "day-night" if cfg.sky_model == "weather" else cfg.sky_model  # the clouds: below, all stations' draw
    samples, sun_el = samples_under_sky(samples, model, cfg.sky.start_utc, constellation, stations,
                                        cfg.build_link(), cfg.acquisition.dark_hz, cfg.j2)
    cloudy = none
    if cfg.sky_model == "weather":
        cloudy = station_cloudy(cfg, names, samples.time_s)
        samples.uplink_hz[:, cloudy] = 0.0
        samples.downlink_hz[:, cloudy] = 0.0
    if cfg.sky_model == "night":
        sun, night = None, np.ones((G, T), dtype=bool)
    else:
        sun, night = sun_el, ~(sun_el > CIVIL_TWILIGHT_DEG)
    background = np.maximum(samples.background_up_hz, samples.background_down_hz)
    return samples, StationSky(cfg.sky_model, samples.epoch_utc, sun, night, cloudy, background)


def sky_rule(cfg, rc_hz):
    """The cut-off rule of fixed ``rc_hz`` [1/s] under ``cfg``'s sky: itself under the paper's,
    else a :class:`~qcsnet.links.BackgroundCutoff` at the detectors' dark counts (as ``qcsnet
    network`` judges links)."""
    rule = as_cutoff(rc_hz)
    if cfg.sky_model == "paper" or isinstance(rule, BackgroundCutoff):
        return rule
    return BackgroundCutoff.from_table(rule.rc_hz, cfg.acquisition.dark_hz)


__all__ = ["StationSky", "sky_rule", "station_cloudy", "under_sky"]
