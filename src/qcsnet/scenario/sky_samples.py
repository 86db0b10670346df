"""The sky's link samples for the exports and the animated map: the backgrounds, the clouds,
the cut-off rule and the epoch that ``qcsnet export`` and ``qcsnet animate`` share with the
network run (:func:`qcsnet.network.runner.run_network`, its dense path).

Under ``[sky] model`` ``"paper"`` nothing changes: the link samples of
:func:`qcsnet.network.traces.connection_rates` (the detectors' dark counts at every
receiver) judged by the scenario's fixed R_c. Under ``"night"``, ``"day-night"`` and
``"weather"`` (:mod:`qcsnet.network.sky`):

- the samples carry the sky's background at both receivers of every link and time
  (:func:`qcsnet.network.sky.samples_under_sky`), plus the detectors' dark counts;
- each fixed R_c becomes :meth:`qcsnet.links.BackgroundCutoff.from_table` at the dark counts
  (``[acquisition] dark_hz``), and a link is judged at the brighter of its two receivers'
  backgrounds, ``max(background_up_hz, background_down_hz)``, as the network run judges it;
- under ``"weather"`` every link of a cloudy station is cut (rates 0) by the clouds of the
  first seed (``[sky] seed``; :meth:`qcsnet.network.clouds.CloudModel.cloudy`), the draw the
  network run keeps as its traces; the figures' Monte Carlo over more seeds is the network's.

So an export's connected intervals are the network run's traces under the same scenario.

The date of t = 0 (:func:`sky_start`). Under the paper's sky ``date`` only labels the times
(and places the inertial frame of CZML and OEM). Under another sky t = 0 is one date for the
Sun, the clouds' calendar months and the labels: ``date`` if given (it overrides
``[sky] start_utc``), else ``[sky] start_utc``, else :data:`qcsnet.frames.SCENARIO_EPOCH_UTC`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from qcsnet.frames import Epoch
from qcsnet.links import DEFAULT_DARK_HZ, BackgroundCutoff, LinkSamples, as_cutoff
from qcsnet.network.traces import check_connection_memory, connection_rates, sync_trace

__all__ = ["SKY_ARRAYS", "WEATHER_ARRAYS", "SkySamples", "sky_samples", "sky_start"]

SKY_ARRAYS = 4  # (S, G, T) float32 arrays a sky adds: both receivers' backgrounds, their maximum, a judgement's copy
WEATHER_ARRAYS = 3  # and under weather: the rates cut by the clouds (two) and the mask above the horizon (bytes)


def sky_start(cfg, date=None) -> tuple[Epoch, str | None]:
    """The epoch of t = 0 and the ``start_utc`` the sky's models are given (module docstring).

    Parameters
    ----------
    cfg : NetworkScenario
    date : str or datetime, optional
        ISO 8601 UTC date of t = 0 (``--date``).

    Returns
    -------
    epoch : qcsnet.frames.Epoch
    start_utc : str or None
        What the sky's functions read as ``start_utc``: None under the paper's sky, and under
        another without a date or ``[sky] start_utc`` (their default epoch).
    """
    if cfg.sky_model == "paper":
        return Epoch.at(date), None
    from qcsnet.network.sky import sky_epoch
    from qcsnet.network.sun import check_sun_date

    if date is None:
        start = cfg.sky.start_utc
        return sky_epoch(start), start
    epoch = Epoch.at(date)
    check_sun_date(epoch.utc, "date")
    return epoch, epoch.utc.isoformat().replace("+00:00", "Z")


@dataclass(frozen=True)
class SkySamples:
    """One constellation's link samples under the scenario's sky, and how a link is judged.

    Attributes
    ----------
    model : str
        ``[sky] model``.
    samples : LinkSamples
        The links, their rates cut (0) while a station is cloudy (``"weather"``).
    epoch : Epoch
        The date of t = 0.
    start_utc : str or None
        As :func:`sky_start` returns it.
    dark_hz : float
        The detectors' dark counts [1/s]: the background a scenario's R_c is stated at.
    background_hz : float or ndarray
        The background each link is judged at [1/s] (the satellite receiver's under the paper's
        sky; the brighter receiver's, (S, G, T), under another).
    sun_elevation_deg : ndarray, shape (G, T), or None
        The Sun's elevation at each station [deg] (``"day-night"``, ``"weather"``).
    cloudy : ndarray of bool, shape (G, T), or None
        Each station's sky is cloudy (``"weather"``).
    visible_mask : ndarray of bool, shape (S, G, T), or None
        Above the station's elevation mask, clouds or not (``"weather"``; else the samples'
        non-zero rates say it).
    """

    model: str
    samples: LinkSamples
    epoch: Epoch
    start_utc: str | None = None
    dark_hz: float = DEFAULT_DARK_HZ
    background_hz: object = DEFAULT_DARK_HZ
    sun_elevation_deg: np.ndarray | None = None
    cloudy: np.ndarray | None = None
    visible_mask: np.ndarray | None = None

    @property
    def has_sun(self) -> bool:
        """Whether the Sun is modelled (``"day-night"``, ``"weather"``)."""
        return self.sun_elevation_deg is not None

    def visible(self) -> np.ndarray:
        """(S, G, T) True where the satellite is above the station's mask (under a cloud too)."""
        return self.samples.visible() if self.visible_mask is None else self.visible_mask

    def rule(self, rc_hz: float):
        """The cut-off rule of the scenario's R_c ``rc_hz`` [1/s] under this sky (module docstring)."""
        return as_cutoff(rc_hz) if self.model == "paper" else BackgroundCutoff.from_table(rc_hz, self.dark_hz)

    def connected(self, rc_hz: float) -> np.ndarray:
        """(S, G, T) True where the uplink passes the cut-off of ``rc_hz`` at the link's background."""
        if self.model == "paper":
            return self.samples.usable_uplink(as_cutoff(rc_hz))
        return self.rule(rc_hz).usable(self.samples.uplink_hz, self.background_hz)

    def station_background(self, g: int):
        """Station ``g``'s links' backgrounds [1/s]: a float, or (S, T)."""
        bg = self.background_hz
        return bg if np.ndim(bg) == 0 else np.broadcast_to(np.asarray(bg), self.samples.shape)[:, g, :]

    def sync_satellite(self, a: int, b: int, rc_hz: float, window: int) -> np.ndarray:
        """(T,) The satellite of station ``a``'s sync trace for the pair (a, b), -1 where it is zero
        (:func:`qcsnet.network.traces.sync_trace`, the figures' GS1 trace)."""
        up = self.samples.uplink_hz
        _, sat = sync_trace(up[:, a, :], up[:, b, :], self.rule(rc_hz), window, self.station_background(a),
                            self.station_background(b))
        return sat


def sky_samples(cfg, constellation, stations, link, t_s, date=None, with_geometry: bool = False) -> SkySamples:
    """The link samples of ``constellation`` under ``cfg``'s sky (module docstring).

    Parameters
    ----------
    cfg : NetworkScenario
        The scenario: its ``[sky]`` table, ``[acquisition] dark_hz`` and ``j2``.
    constellation, stations, link, t_s
        As :func:`qcsnet.network.traces.connection_rates` takes them.
    date : str or datetime, optional
        The date of t = 0 (:func:`sky_start`).
    with_geometry : bool
        Keep the slant range and elevation.

    Returns
    -------
    SkySamples
    """
    epoch, start = sky_start(cfg, date)
    if cfg.sky_model != "paper":  # the sky's arrays beside the rates, checked before any is allocated
        arrays = (4 if with_geometry else 2) + SKY_ARRAYS + (WEATHER_ARRAYS if cfg.sky_model == "weather" else 0)
        check_connection_memory(constellation.n_satellites, len(stations), len(t_s), arrays,
                                what=f"the link samples under the {cfg.sky_model} sky")
    samples = connection_rates(constellation, stations, link, t_s, j2=cfg.j2, with_geometry=with_geometry,
                               epoch_utc=epoch.utc.isoformat())
    if cfg.sky_model == "paper":
        return SkySamples("paper", samples, epoch, background_hz=samples.background_up_hz)
    from qcsnet.network.sky import samples_under_sky
    from qcsnet.scenario.runner import _sky_options

    options = _sky_options(cfg)
    model, dark_hz = options["sky"], float(options["dark_hz"])
    samples, sun_el = samples_under_sky(samples, model, start, constellation, stations, link, dark_hz, cfg.j2,
                                        None, False)
    cloudy = visible = None
    if model == "weather":  # the first seed's clouds cut the links, as the network run's kept traces
        cloudy = options["clouds"].cloudy(stations, samples.time_s, start)
        visible = samples.visible()
        samples = replace(samples,
                          uplink_hz=np.where(cloudy, 0, samples.uplink_hz).astype(samples.uplink_hz.dtype),
                          downlink_hz=np.where(cloudy, 0, samples.downlink_hz).astype(samples.downlink_hz.dtype))
    background = np.maximum(samples.background_up_hz, samples.background_down_hz)
    return SkySamples(model, samples, epoch, start, dark_hz, background, None if model == "night" else sun_el, cloudy,
                      visible)
