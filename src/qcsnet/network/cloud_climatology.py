"""Clear-sky climatology of any place on Earth: the chance of a cloud-free line of sight.

Under ``[sky] model = "weather"`` without ``clear_fraction`` each station's clear fraction p comes
from one of two shipped climatologies (:func:`station_climatology`):

NOAA (``data/clear_fraction.csv``; :func:`climatology_table`), by calendar month, for the 15 U.S.
cities of ``data/cities.csv`` that NOAA's Comparative Climatic Data (CCD-2018) table "Sunshine -
Average Percent of Possible" covers: the time the sunshine reaches the ground as a fraction of the
most possible from sunrise to sunset, at the city's own weather station over its period of record.
A proxy: it is measured by day and toward the Sun, and used for every hour and elevation.

ITU-R P.840 (``data/clouds/itu_r_p840_pclw.npz``; :func:`clear_fraction_map`), annual, everywhere
else: Recommendation ITU-R P.840-7 (12/2017, "Attenuation due to clouds and fog"; P.840-8 (08/2019)
ships the same maps) gives P_clw, the annual probability [%] of cloud liquid water on the vertical
path (the "Pclw" coefficient of its log-normal model of the reduced total columnar content of cloud
liquid water, derived from reanalysis data), on a 1.125 deg grid. The clear fraction is p = 1 -
P_clw/100, the same in all 12 months (P_clw is annual; the Recommendation's monthly maps of the
liquid water content exceeded for 1-99 % of each month are not in itur, so not here). In P.840's
log-normal model most of P_clw is thick cloud: the median reduced liquid water of a cloudy sample,
exp(m), is 0.5 kg m^-2 at New York City (0.05 at Cairo). Liquid water cloud blocks a near-infrared
(810 nm) link: its optical depth is tau ~ 1.5 LWP / (rho_w r_e) (Stephens, J. Atmos. Sci. 35, 2123
(1978)), so a liquid water path LWP = 0.05 kg m^-2 with effective droplet radius r_e = 10 um and
rho_w = 1000 kg m^-3 gives tau ~ 7.5, a direct-beam transmittance exp(-tau) ~ 5e-4 (-33 dB): any
liquid-water cloud is optically thick here, so a sky with liquid water counts as cloudy. Ice clouds
(cirrus) hold no liquid water and are not in P_clw, though they cut or dim an optical link too: in
that respect 1 - P_clw/100 is an upper bound on the clear fraction (at the 15 NOAA cities it is
0.06 clearer than NOAA's sunshine on average). The other way: P_clw comes from reanalysis columns
1.125 deg (~125 km) wide, the chance of liquid water in a cell, so under broken cloud (trade
cumulus, the humid tropics) a single line of sight is clear more often than the map says (Singapore
0.18, Bogota 0.06: likely too cloudy). The NOAA proxy's caveat stays (a daytime measure toward the
Sun). P_clw is a fitted coefficient and passes 100 % at 82 of the 51,681 nodes (the wettest
tropics, up to 127 %); there the clear fraction is 0 (clipped to [0, 1]).

Interpolation as P.840 prescribes: bilinear between the four nearest grid points
(Recommendation ITU-R P.1144, "Guide to the application of the propagation methods of
Radiocommunication Study Group 3", the bilinear method for a regular lat-lon grid), longitude taken
modulo 360 deg (the map's 360 deg column repeats its 0 deg one).

Which source wins: a station exactly at a NOAA city's catalogue place (within
:data:`CLIMATOLOGY_MATCH_DEG`) and named by its code takes NOAA's monthly values (a measurement at
the place, by month, where ITU-R's is a 1.125 deg cell's annual mean; and weather runs of those
cities stay what they were); every other station (another catalogue city, a CSV or
``grid:<N>deg`` station, a city code moved elsewhere) takes ITU-R's at its place. Every station
with a latitude in [-90, 90] deg is covered. The tool ``tools/make_clear_fraction_map.py`` writes
the map from the MIT-licensed ``itur`` package and checks it against itur's own interpolation.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from qcsnet.bounds import check_number

CLIMATOLOGY_MATCH_DEG = 0.05  # a station takes a city's NOAA climatology only at the city's catalogue place
SOURCE_NOAA = "noaa-ccd-2018"
SOURCE_ITU = "itu-r-p840-7"
CLIMATOLOGY_SOURCES = {
    SOURCE_NOAA: ("NOAA NCEI Comparative Climatic Data (CCD-2018), Sunshine - Average Percent of Possible, "
                  "by month (data/clear_fraction.csv)"),
    SOURCE_ITU: ("Recommendation ITU-R P.840-7 (12/2017), annual probability of cloud liquid water P_clw, "
                 "clear fraction 1 - P_clw/100 (data/clouds/itu_r_p840_pclw.npz)"),
}
MAP_FILE = "clouds/itu_r_p840_pclw.npz"
MONTH_NAMES = ("jan", "feb", "mar", "apr", "may", "jun", "jul", "aug", "sep", "oct", "nov", "dec")  # the CSV's columns


@lru_cache(maxsize=1)
def _p840_map() -> tuple:
    """(P_clw [%] as float64, shape (161, 321), rows south to north; latitudes; longitudes [deg])."""
    from importlib import resources

    with resources.files("qcsnet.data").joinpath(MAP_FILE).open("rb") as f, np.load(f) as z:
        return z["pclw_percent"].astype(np.float64), z["lat_deg"].copy(), z["lon_deg"].copy()


def _check_places(lat, lon) -> None:
    """A one-line InputError at the first latitude outside [-90, 90] deg or non-finite longitude."""
    bad_lat = ~((lat >= -90.0) & (lat <= 90.0))
    if bad_lat.any():
        check_number("lat_deg", float(lat[bad_lat][0]), -90.0, 90.0, unit="deg")
    bad_lon = ~np.isfinite(lon)
    if bad_lon.any():
        check_number("lon_deg", float(lon[bad_lon][0]), unit="deg")


def cloud_liquid_water_probability(lat_deg, lon_deg):
    """ITU-R P.840-7's annual probability of cloud liquid water P_clw [%] at each place.

    Bilinear interpolation between the map's four nearest grid points (ITU-R P.1144), the
    longitude taken modulo 360 deg.

    Parameters
    ----------
    lat_deg : float or array_like
        Geodetic latitude [deg], in [-90, 90].
    lon_deg : float or array_like
        East longitude [deg], any finite value (broadcast against ``lat_deg``).

    Returns
    -------
    float or ndarray
        P_clw [%] (a fitted coefficient: above 100 in the wettest tropics).

    References
    ----------
    Recommendation ITU-R P.840-7 (12/2017), Attenuation due to clouds and fog;
    Recommendation ITU-R P.1144, Guide to the application of the propagation methods of
    Radiocommunication Study Group 3 (bilinear interpolation).
    """
    lat, lon = np.broadcast_arrays(np.asarray(lat_deg, dtype=float), np.asarray(lon_deg, dtype=float))
    _check_places(lat, lon)
    pclw, lats, lons = _p840_map()
    step_lat, step_lon = lats[1] - lats[0], lons[1] - lons[0]
    r = (lat - lats[0]) / step_lat
    c = np.mod(lon - lons[0], 360.0) / step_lon
    r0 = np.clip(np.floor(r).astype(np.intp), 0, lats.size - 2)
    c0 = np.clip(np.floor(c).astype(np.intp), 0, lons.size - 2)
    fr, fc = r - r0, c - c0
    out = (pclw[r0, c0] * (1 - fr) * (1 - fc) + pclw[r0 + 1, c0] * fr * (1 - fc)
           + pclw[r0, c0 + 1] * (1 - fr) * fc + pclw[r0 + 1, c0 + 1] * fr * fc)
    return out[()]


def clear_fraction_map(lat_deg, lon_deg):
    """Annual clear fraction p = 1 - P_clw/100 at each place, clipped to [0, 1] (see the module
    notes: an upper bound, cirrus not counted).

    Parameters
    ----------
    lat_deg : float or array_like
        Geodetic latitude [deg], in [-90, 90].
    lon_deg : float or array_like
        East longitude [deg].

    Returns
    -------
    float or ndarray
        The fraction of the year with no liquid-water cloud on the vertical path.
    """
    return np.clip(1.0 - np.asarray(cloud_liquid_water_probability(lat_deg, lon_deg)) / 100.0, 0.0, 1.0)[()]


def climatology_table() -> dict:
    """The shipped NOAA clear fractions by month (``data/clear_fraction.csv``): city code -> 12
    fractions (January first). NOAA's Comparative Climatic Data "Sunshine - Average Percent of
    Possible" of the city's station over its period of record, divided by 100 (see the file's
    header: a daytime measure toward the Sun, used as the chance of a cloud-free line of sight)."""
    import csv
    from importlib import resources

    text = resources.files("qcsnet.data").joinpath("clear_fraction.csv").read_text()
    rows = csv.DictReader(line for line in text.splitlines() if not line.startswith("#"))
    return {r["code"].upper(): [int(r[f"pct_{m}"]) / 100.0 for m in MONTH_NAMES] for r in rows}


def _at_noaa_city(station, table, catalog) -> bool:
    key = station.name.upper()
    city = catalog.get(key)
    return key in table and city is not None and abs(city.lat_deg - station.lat_deg) <= CLIMATOLOGY_MATCH_DEG and \
        abs((city.lon_deg - station.lon_deg + 180.0) % 360.0 - 180.0) <= CLIMATOLOGY_MATCH_DEG


def station_climatology(stations) -> tuple[list, list]:
    """Each station's 12 monthly clear fractions and the climatology they came from.

    NOAA's monthly values (:func:`climatology_table`) for a station named by a NOAA city's code at
    that city's catalogue place (within :data:`CLIMATOLOGY_MATCH_DEG`), else ITU-R P.840's annual
    value at the station's place (:func:`clear_fraction_map`) in all 12 months.

    Parameters
    ----------
    stations : sequence of GroundStation

    Returns
    -------
    fractions : list of list of float
        Per station, 12 clear fractions in [0, 1], January first.
    sources : list of str
        Per station, :data:`SOURCE_NOAA` or :data:`SOURCE_ITU` (cited in :data:`CLIMATOLOGY_SOURCES`).
    """
    from qcsnet.network.stations import city_catalog

    table, catalog = climatology_table(), city_catalog()
    noaa = [_at_noaa_city(s, table, catalog) for s in stations]
    others = [s for s, n in zip(stations, noaa, strict=True) if not n]
    itu = iter(np.atleast_1d(clear_fraction_map([s.lat_deg for s in others], [s.lon_deg for s in others]))
               if others else ())
    fractions, sources = [], []
    for s, n in zip(stations, noaa, strict=True):
        if n:
            fractions.append(table[s.name.upper()])
            sources.append(SOURCE_NOAA)
        else:
            fractions.append([float(next(itu))] * len(MONTH_NAMES))
            sources.append(SOURCE_ITU)
    return fractions, sources


def climatology_clear_fractions(stations) -> list:
    """Each station's 12 monthly clear fractions for ``[sky] model = "weather"`` without
    ``clear_fraction``: the fractions of :func:`station_climatology` (NOAA at its cities, ITU-R
    P.840 everywhere else; every station is covered)."""
    return station_climatology(stations)[0]


__all__ = ["CLIMATOLOGY_MATCH_DEG", "CLIMATOLOGY_SOURCES", "SOURCE_ITU", "SOURCE_NOAA", "clear_fraction_map",
           "climatology_clear_fractions", "climatology_table", "cloud_liquid_water_probability",
           "station_climatology"]
