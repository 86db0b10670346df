"""The sky over one pass (``qcsnet pass --sky``): the background at both receivers of the
link at any time, and the station's clouds.

The models are the network level's (:mod:`qcsnet.network.sky`, :mod:`qcsnet.network.clouds`),
evaluated on the pass's own geometry instead of the network's grid:

* the Sun's direction at ``epoch + t`` (:func:`qcsnet.network.sun.sun_ecef`) is turned into the
  link's inertial frame by the station's own Earth rotation angle
  (:meth:`~qcsnet.timing.kinematics.RotatingStation.angle`: the network's ``omega t`` for the
  scenario's circular orbits, GMST for a TLE's TEME frame), so that the Sun stands where it
  stands over the Earth-fixed station whatever the frame;
* the station's receiver sees the clear sky in the direction of the satellite, the
  satellite's receiver the sunlit ground around the station
  (:func:`~qcsnet.network.sky.receiver_backgrounds_hz`);
* under ``"weather"`` the station's clear/cloudy series is drawn as the network run draws it
  (every station of the scenario, the scenario's time grid from ``[sky] start_utc``, seed
  ``[sky] seed``; the grid is lengthened to the end of the pass search when that lies beyond
  the scenario's days), so a pass inside the scenario's span sees the weather that
  ``qcsnet network --sky weather`` sees for the first seed; a cloudy link carries nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qcsnet.frames import Epoch
from qcsnet.network.link_budget import as_link_budget
from qcsnet.network.sky import check_sky_model, receiver_backgrounds_hz
from qcsnet.network.sun import ASTRONOMICAL_UNIT_M, sun_ecef, sun_equatorial

__all__ = ["PassSky"]


@dataclass(frozen=True, eq=False)
class PassSky:
    """A sky model at the pass level.

    Attributes
    ----------
    model : {"night", "day-night", "weather"}
        The sky (:data:`qcsnet.network.sky.SKY_MODELS` but ``"paper"``, which needs none).
    epoch : Epoch
        The date of the pass's t = 0.
    dark_hz : float
        The detectors' dark counts [1/s], added to the sky's light.
    cloud_time_s, cloudy : ndarray, optional
        The station's clear/cloudy series: sample times [s] of an even grid and cloudy flags
        (each holds from its sample to the next); None: a sky without clouds.
    """

    model: str
    epoch: Epoch
    dark_hz: float
    cloud_time_s: np.ndarray | None = None
    cloudy: np.ndarray | None = None

    def __post_init__(self):
        check_sky_model(self.model)

    def sun(self, station, t_s):
        """The Sun's unit vector in the link's inertial frame, shape (T, 3), and its distance [au]."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        e = sun_ecef(self.epoch, t)
        th = station.angle(t)
        c, s = np.cos(th), np.sin(th)
        inertial = np.stack([c * e[:, 0] - s * e[:, 1], s * e[:, 0] + c * e[:, 1], e[:, 2]], axis=-1)
        day0, frac = self.epoch.jd_utc_split
        return inertial, sun_equatorial(day0 + frac + t / 86_400.0)[1] / ASTRONOMICAL_UNIT_M

    def sun_elevation_deg(self, link, t_s):
        """The Sun's elevation at the station [deg] (geometric, from its local vertical); -90 under
        ``"night"``, which darkens the whole run (as the network level reports it)."""
        if self.model == "night":
            return np.full(np.shape(np.atleast_1d(t_s)), -90.0)
        sun, _ = self.sun(link.station, t_s)
        return np.degrees(np.arcsin(np.clip(np.sum(link.station.up(t_s) * sun, axis=-1), -1.0, 1.0)))

    def backgrounds_hz(self, link, t_s):
        """Background count rates at the satellite's and the station's receiver [1/s] at ``t_s``."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        sun, dist_au = self.sun(link.station, t)
        up = link.station.up(t)
        rs, _ = link.satellite.state(t)
        rg, _ = link.station.state(t)
        los = rs - rg
        los /= np.linalg.norm(los, axis=-1, keepdims=True)
        sun_el = np.degrees(np.arcsin(np.clip(np.sum(up * sun, axis=-1), -1.0, 1.0)))
        hardware = as_link_budget(link.hardware).hardware
        return receiver_backgrounds_hz(self.model, hardware, self.dark_hz, sun_el, np.sum(los * up, axis=-1),
                                       np.sum(los * sun, axis=-1), dist_au)

    def clear(self, t_s):
        """True where the station's sky is clear at ``t_s`` (always without clouds)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if self.cloudy is None:
            return np.ones(t.shape, dtype=bool)
        i = np.clip(np.searchsorted(self.cloud_time_s, t, side="right") - 1, 0, self.cloud_time_s.size - 1)
        return ~self.cloudy[i]
