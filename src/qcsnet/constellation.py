"""Constellations of circular orbits: explicit planes, Walker i:t/p/f, and the paper's tilts.

The paper (Haldar et al.) describes each orbit as a polar orbit "tilted" by an angle T
relative to Earth's axis (T = 0 is polar; the contiguous-US design is a +50/-50 pair).
qcsnet reads that precisely as a rotation of the polar plane about its line of nodes:

    inclination = 90 deg - T,   RAAN = common RAAN of the set (default 0),

so +50 gives a 40 deg prograde plane and -50 a 140 deg retrograde plane through the same
nodes (their ground tracks cross at the nodes, forming an X). This is the only rotation
that changes the angle to Earth's axis (a rotation about the axis only moves the RAAN),
and it is the reading that reproduces the paper's contiguous-US table (docs/design.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .constants import EARTH_RADIUS_M


@dataclass(frozen=True)
class OrbitalPlane:
    """A circular orbital plane with satellites evenly spaced in argument of latitude.

    Parameters
    ----------
    altitude_m : float
        Height above the spherical Earth [m], > 0.
    inclination_deg : float
        Inclination in [0, 180] [deg].
    raan_deg : float
        Right ascension of the ascending node at epoch [deg].
    phase_deg : float
        Argument of latitude of the plane's first satellite at epoch [deg].
    satellites : int
        Number of satellites, >= 1, spaced 360/satellites deg apart.
    """

    altitude_m: float
    inclination_deg: float
    raan_deg: float = 0.0
    phase_deg: float = 0.0
    satellites: int = 1

    def __post_init__(self):
        if not (isinstance(self.altitude_m, (int, float)) and math.isfinite(self.altitude_m)
                and self.altitude_m > 0):
            raise ValueError(f"altitude_m = {self.altitude_m!r} is not allowed; it must be > 0 m")
        if not 0.0 <= self.inclination_deg <= 180.0:
            raise ValueError(f"inclination_deg = {self.inclination_deg} is outside the allowed range [0, 180]")
        if int(self.satellites) != self.satellites or self.satellites < 1:
            raise ValueError(f"satellites = {self.satellites!r} is not allowed; it must be an integer >= 1")


def tilt_to_inclination_deg(tilt_deg: float) -> float:
    """Inclination [deg] of a polar orbit tilted by ``tilt_deg`` about its line of nodes."""
    if not -90.0 <= tilt_deg <= 90.0:
        raise ValueError(f"tilt_deg = {tilt_deg} is outside the allowed range [-90, 90]")
    return 90.0 - tilt_deg


@dataclass(frozen=True)
class Constellation:
    """A set of orbital planes; satellites are numbered plane by plane."""

    planes: tuple[OrbitalPlane, ...] = field(default_factory=tuple)

    def __post_init__(self):
        if len(self.planes) == 0 or self.n_satellites == 0:
            raise ValueError("constellation: it is empty; give at least one plane with >= 1 satellite")

    @property
    def n_satellites(self) -> int:
        return int(sum(p.satellites for p in self.planes))

    @classmethod
    def from_tilts(cls, altitude_m, tilts_deg, satellites_per_orbit, raan_deg=0.0, phase_deg=0.0):
        """The paper's description: one plane per tilt angle (0 = polar), common nodes."""
        tilts = list(tilts_deg)
        if not tilts:
            raise ValueError("tilt_deg: the list is empty; give at least one tilt angle")
        return cls(tuple(
            OrbitalPlane(altitude_m, tilt_to_inclination_deg(t), raan_deg, phase_deg, satellites_per_orbit)
            for t in tilts
        ))

    @classmethod
    def walker(cls, altitude_m, inclination_deg, total, planes, phasing, pattern="delta"):
        """Walker constellation i:t/p/f.

        Parameters
        ----------
        total, planes, phasing : int
            t satellites in p equally spaced planes; f in [0, p-1] sets the phase offset
            360 f / t deg between adjacent planes.
        pattern : {"delta", "star"}
            Planes spread over 360 deg (delta) or 180 deg (star) of RAAN.
        """
        if planes < 1 or total < planes or total % planes:
            raise ValueError(f"walker: t/p = {total}/{planes} is not allowed; p >= 1 must divide t")
        if not 0 <= phasing < planes:
            raise ValueError(f"walker: f = {phasing} is outside the allowed range [0, {planes - 1}]")
        spread = {"delta": 360.0, "star": 180.0}.get(pattern)
        if spread is None:
            raise ValueError(f"walker: pattern = {pattern!r}; allowed are 'delta', 'star'")
        s = total // planes
        return cls(tuple(
            OrbitalPlane(altitude_m, inclination_deg, spread * k / planes, 360.0 * phasing * k / total, s)
            for k in range(planes)
        ))

    def elements(self):
        """Per-satellite arrays (radius_m, inclination_rad, raan_rad, arg_lat0_rad, plane index)."""
        rad, inc, raan, u0, plane = [], [], [], [], []
        for k, p in enumerate(self.planes):
            for j in range(p.satellites):
                rad.append(EARTH_RADIUS_M + p.altitude_m)
                inc.append(math.radians(p.inclination_deg))
                raan.append(math.radians(p.raan_deg))
                u0.append(math.radians(p.phase_deg + 360.0 * j / p.satellites))
                plane.append(k)
        return (np.array(rad), np.array(inc), np.array(raan), np.array(u0), np.array(plane))
