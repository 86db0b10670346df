"""The clear-sky climatology (qcsnet.network.cloud_climatology): the shipped ITU-R P.840-7 map as itur
ships it, its bilinear interpolation against an independent formula, its climate against what is
known of the world's clouds, against NOAA's sunshine at 15 U.S. cities, and which source each station
takes (NOAA's cities keep their runs exactly; every other station is covered)."""

import json
from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qcsnet.cli import main
from qcsnet.errors import InputError
from qcsnet.network.cloud_climatology import (
    SOURCE_ITU,
    SOURCE_NOAA,
    clear_fraction_map,
    climatology_table,
    cloud_liquid_water_probability,
    station_climatology,
)
from qcsnet.network.stations import city_catalog, parse_station


def _shipped():
    with resources.files("qcsnet.data").joinpath("clouds/itu_r_p840_pclw.npz").open("rb") as f, np.load(f) as z:
        return z["pclw_percent"].astype(float), z["lat_deg"].copy(), z["lon_deg"].copy(), str(z["source"])


def test_shipped_map_is_itur_p840_7_at_every_node():
    """The shipped float32 map equals itur's v7_pclw at all 161 x 321 nodes to float32 rounding."""
    itur = pytest.importorskip("itur")
    from pathlib import Path

    folder = Path(itur.__file__).parent / "data" / "840"
    pclw, lat = (np.load(folder / f"v7_{n}.npz")["arr_0"] for n in ("pclw", "lat"))
    shipped, lats, _, _ = _shipped()
    order = np.argsort(lat[:, 0])
    assert np.array_equal(lat[order, 0], lats)
    assert np.max(np.abs(shipped - pclw[order])) < 1e-5  # [%]


def test_shipped_map_grid_and_source():
    """P.840-7's grid: 1.125 deg from pole to pole and 0 to 360 deg, the 360 deg column the 0 deg
    one; P_clw a percentage (>= 0; the fitted coefficient passes 100 only in a few tropical cells)."""
    pclw, lat, lon, source = _shipped()
    assert pclw.shape == (161, 321) and "P.840-7" in source and "itur" in source
    assert np.allclose(np.diff(lat), 1.125) and lat[0] == -90 and lat[-1] == 90
    assert np.allclose(np.diff(lon), 1.125) and lon[0] == 0 and lon[-1] == 360
    assert np.array_equal(pclw[:, 0], pclw[:, -1])
    assert pclw.min() >= 0 and np.mean(pclw > 100) < 0.005


def _bilinear(pclw, lat, lon, la, lo):
    """The textbook bilinear interpolation on the four nodes around (la, lo): weights the areas of
    the opposite sub-rectangles (written apart from the product's index arithmetic)."""
    lo = lo % 360.0
    i = min(int(np.searchsorted(lat, la, side="right")) - 1, lat.size - 2)
    j = min(int(np.searchsorted(lon, lo, side="right")) - 1, lon.size - 2)
    y1, y2, x1, x2 = lat[i], lat[i + 1], lon[j], lon[j + 1]
    area = (y2 - y1) * (x2 - x1)
    return (pclw[i, j] * (y2 - la) * (x2 - lo) + pclw[i + 1, j] * (la - y1) * (x2 - lo)
            + pclw[i, j + 1] * (y2 - la) * (lo - x1) + pclw[i + 1, j + 1] * (la - y1) * (lo - x1)) / area


@settings(max_examples=200, deadline=None)
@given(st.floats(-90.0, 90.0), st.floats(-360.0, 720.0))
def test_interpolation_is_bilinear_between_nodes(la, lo):
    pclw, lat, lon, _ = _shipped()
    assert cloud_liquid_water_probability(la, lo) == pytest.approx(_bilinear(pclw, lat, lon, la, lo), abs=1e-9)
    p = clear_fraction_map(la, lo)
    assert 0.0 <= p <= 1.0
    assert p == pytest.approx(min(1.0, max(0.0, 1 - _bilinear(pclw, lat, lon, la, lo) / 100)), abs=1e-11)


def test_interpolation_at_nodes_wraps_and_is_continuous():
    pclw, lat, lon, _ = _shipped()
    rng = np.random.default_rng(3)
    i, j = rng.integers(0, lat.size, 500), rng.integers(0, lon.size, 500)
    assert np.allclose(cloud_liquid_water_probability(lat[i], lon[j]), pclw[i, j], rtol=0, atol=1e-12)
    assert np.allclose(cloud_liquid_water_probability(lat[i], lon[j] - 360.0), pclw[i, j], rtol=0, atol=1e-9)
    # across the 0/360 deg seam and within a cell the field moves by no more than its nodes do
    la = rng.uniform(-89, 89, 300)
    a, b = cloud_liquid_water_probability(la, -1e-9), cloud_liquid_water_probability(la, 1e-9)
    assert np.max(np.abs(a - b)) < 1e-6


@pytest.mark.parametrize(("lat", "lon", "field"), [(90.5, 0.0, "lat_deg"), (np.nan, 0.0, "lat_deg"),
                                                   (10.0, np.inf, "lon_deg")])
def test_bad_places_are_one_line(lat, lon, field):
    with pytest.raises(InputError, match=field) as e:
        clear_fraction_map([0.0, lat], [0.0, lon])
    assert len(str(e.value).splitlines()) == 1


# (lat, lon) [deg] of a few places whose skies are known apart
DESERTS = {"Cairo": (30.04, 31.24), "Atacama (Chajnantor)": (-23.02, -67.75), "central Sahara": (23.0, 10.0),
           "Riyadh": (24.71, 46.68), "Phoenix": (33.45, -112.07)}
CLOUDY = {"London": (51.51, -0.13), "Bergen": (60.39, 5.32)}
TROPICS = {"Singapore": (1.35, 103.82), "Manaus": (-3.12, -60.02), "Congo basin": (0.0, 20.0)}


def test_deserts_are_clearer_than_north_west_europe_and_the_wet_tropics():
    """Subtropical deserts (under the Hadley cells' descent) are clear most of the year (> 75 %);
    London and Bergen, on the North Atlantic storm track, have liquid cloud about half the time or
    more (clear < 60 %); the equatorial rain forests are cloudier still (< 40 % clear)."""
    def cf(places):
        return {k: float(clear_fraction_map(*v)) for k, v in places.items()}

    deserts, cloudy, tropics = cf(DESERTS), cf(CLOUDY), cf(TROPICS)
    assert min(deserts.values()) > 0.75, deserts
    assert max(cloudy.values()) < 0.6, cloudy
    assert max(tropics.values()) < 0.4, tropics
    assert cloudy["Bergen"] < cloudy["London"]


def test_zonal_means_follow_the_general_circulation():
    """Area-weighted zonal means of P_clw: the ITCZ (10 S - 10 N) and the Southern Ocean (50 - 65 S)
    are cloudier than the subtropics (15 - 35 deg, both hemispheres); over the Antarctic plateau
    (70 - 90 S) clouds are ice, so liquid water is rare (< 20 %). The global mean is below the
    satellite climatologies' total cloud amount, 0.68 +- 0.03 (Stubenrauch et al., Bull. Am. Meteorol.
    Soc. 94, 1031 (2013)), since liquid cloud is part of all cloud, and above ISCCP's low (all liquid)
    cloud amount of about 0.27 (Rossow and Schiffer, Bull. Am. Meteorol. Soc. 80, 2261 (1999))."""
    pclw, lat, _, _ = _shipped()
    w = np.cos(np.radians(lat))

    def band(a, b):
        m = (lat >= a) & (lat <= b)
        return float(np.sum(pclw[m, :-1].mean(axis=1) * w[m]) / np.sum(w[m])) / 100

    subtropics = max(band(15, 35), band(-35, -15))
    assert band(-10, 10) > subtropics + 0.1 and band(-65, -50) > subtropics + 0.1
    assert band(-90, -70) < 0.2
    assert 0.27 < band(-90, 90) < 0.68 - 0.03


def test_itu_r_against_noaa_sunshine_at_15_us_cities():
    """NOAA's annual percent of possible sunshine vs 1 - P_clw/100 at the 15 cities: the same
    climate ranked alike (correlation > 0.6; 0.79 measured, its standard error ~(1 - r^2)/sqrt(14)
    ~ 0.1), within 0.12 on average (0.08 measured), and ITU-R the clearer on average: a sunshine
    recorder is also dimmed by cirrus, which P_clw leaves out (the upper bound of the notes)."""
    import csv

    text = resources.files("qcsnet.data").joinpath("clear_fraction.csv").read_text()
    rows = list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))
    cat = city_catalog()
    sun = np.array([int(r["pct_annual"]) / 100 for r in rows])
    itu = clear_fraction_map([cat[r["code"]].lat_deg for r in rows], [cat[r["code"]].lon_deg for r in rows])
    assert len(rows) == 15
    assert np.corrcoef(itu, sun)[0, 1] > 0.6
    assert np.mean(np.abs(itu - sun)) < 0.12
    assert np.mean(itu - sun) > 0


def test_sources_noaa_at_its_cities_itu_r_everywhere_else():
    table = climatology_table()
    names = ["NYC", "PHX", "LON", "TYO", "NYC:10.0:10.0", "MYSITE:-33.9:18.4"]
    fractions, sources = station_climatology([parse_station(n) for n in names])
    assert sources == [SOURCE_NOAA, SOURCE_NOAA, SOURCE_ITU, SOURCE_ITU, SOURCE_ITU, SOURCE_ITU]
    assert fractions[0] == table["NYC"] and fractions[1] == table["PHX"]
    cat = city_catalog()
    places = [None, None, (cat["LON"].lat_deg, cat["LON"].lon_deg), (cat["TYO"].lat_deg, cat["TYO"].lon_deg),
              (10.0, 10.0), (-33.9, 18.4)]
    for f, place in zip(fractions[2:], places[2:], strict=True):
        assert len(f) == 12 and len(set(f)) == 1 and 0 < f[0] < 1
        assert f[0] == pytest.approx(float(clear_fraction_map(*place)), abs=1e-12)


def test_every_grid_station_is_covered():
    from qcsnet.network.station_grid import grid_stations

    stations = grid_stations("grid:10deg:all")
    fractions, sources = station_climatology(stations)
    assert len(fractions) == len(stations) > 300 and set(sources) == {SOURCE_ITU}
    f = np.array(fractions)
    assert f.shape == (len(stations), 12) and np.all((f >= 0) & (f <= 1))


def _network(tmp_path, capsys, stations, sky):
    f = tmp_path / "s.toml"
    f.write_text(f"days = 1.0\nrc = [200.0]\ntau_s = [100.0]\nstations = {json.dumps(stations)}\n[sky]\n"
                 'model = "weather"\n' + sky)
    assert main(["network", str(f), "--json", "--weather-seeds", "2"]) == 0
    return capsys.readouterr().out


def test_noaa_cities_run_as_with_their_table_given(tmp_path, capsys):
    """Weather without clear_fraction at NOAA's cities prints exactly the run with NOAA's monthly
    values given as clear_fraction (what the climatology gave before ITU-R's map came)."""
    table = climatology_table()
    names = ["NYC", "SEA", "PHX"]
    default = _network(tmp_path, capsys, names, "")
    given_ = _network(tmp_path, capsys, names, f"clear_fraction = {json.dumps([table[n] for n in names])}\n")
    assert default == given_


def test_weather_anywhere_takes_the_itu_r_map(tmp_path, capsys):
    """A station NOAA does not cover (London, a place given by coordinates) now runs, with ITU-R's
    annual value in every month: the same output as those values given as clear_fraction."""
    names = ["NYC", "LON", "SITE:-24.63:-70.40"]
    fractions, sources = station_climatology([parse_station(n) for n in names])
    assert sources == [SOURCE_NOAA, SOURCE_ITU, SOURCE_ITU]
    default = _network(tmp_path, capsys, names, "")
    given_ = _network(tmp_path, capsys, names, f"clear_fraction = {json.dumps(fractions)}\n")
    assert default == given_ and len(json.loads(default)) == 3
