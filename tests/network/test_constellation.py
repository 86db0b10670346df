import re

import numpy as np
import pytest

from qcsnet.errors import InputError
from qcsnet.network.constellation import Constellation, OrbitalPlane, alternating_tilts, tilt_to_inclination_deg
from qcsnet.network.stations import GroundStation


def test_paper_tilt_reading():
    assert tilt_to_inclination_deg(0) == 90 and tilt_to_inclination_deg(50) == 40
    assert tilt_to_inclination_deg(-50) == 140
    c = Constellation.from_tilts(500e3, [50, -50], 5)
    _, inc, raan, u0, plane = c.elements()
    assert c.n_satellites == 10 and np.allclose(np.degrees(inc), [40] * 5 + [140] * 5)
    assert np.allclose(np.diff(np.degrees(u0[:5])), 72)


def test_walker_delta():
    c = Constellation.walker(550e3, 53, 24, 3, 1)
    _, inc, raan, u0, plane = c.elements()
    assert c.n_satellites == 24
    assert np.allclose(np.unique(np.degrees(raan)), [0, 120, 240])
    # adjacent planes phased by 360 f / t = 15 deg
    assert np.degrees(u0[8]) - np.degrees(u0[0]) == pytest.approx(15)
    with pytest.raises(ValueError, match="walker: f = 3 is outside"):
        Constellation.walker(550e3, 53, 24, 3, 3)


def test_empty_constellation_error():
    with pytest.raises(ValueError, match="constellation: it is empty"):
        Constellation(())


@pytest.mark.parametrize("build, text", [
    (lambda: Constellation.walker(550e3, 53, 10**12, 1, 0), "at most 100,000 satellites"),
    (lambda: Constellation.from_common_tilt(500e3, 50, 10**20, 5), "orbits = 100000000000000000000"),
    (lambda: Constellation.from_tilts(500e3, [50], 10**6), "satellites per orbit"),
    (lambda: Constellation.from_tilts(500e3, [50] * 1000, 1000), "orbits x sats_per_orbit"),
    (lambda: OrbitalPlane(1e300, 50), "altitude_m = 1e+300"),
    (lambda: OrbitalPlane(500e3, float("nan")), "inclination_deg = nan"),
    (lambda: OrbitalPlane(500e3, 50, raan_deg=float("inf")), "raan_deg = inf"),
    (lambda: OrbitalPlane(500e3, 50, satellites=2.5), "satellites = 2.5"),
    (lambda: OrbitalPlane(500e3, 50, satellites=True), "satellites = True"),
])
def test_constellation_bounds_before_anything_is_built(build, text):
    """Counts and ceilings are checked before a list of that length is made (instantly)."""
    with pytest.raises(InputError, match=re.escape(text)):
        build()


def test_alternating_tilts_refuses_a_huge_count():
    with pytest.raises(InputError, match="orbits"):
        alternating_tilts(50, 10**20)


@pytest.mark.parametrize("name", ["A/B", "A\nB", "", " A", "A\\B", "A:B", "A,B", "x" * 65, "A\x00"])
def test_station_names_that_break_pairs_or_files_are_refused(name):
    with pytest.raises(InputError, match="station name"):
        GroundStation(name, 0.0, 0.0)
    assert GroundStation("São Paulo", 0.0, 0.0).name == "São Paulo"
