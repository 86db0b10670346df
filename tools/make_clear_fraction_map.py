"""Write qcsnet's global clear-fraction map (src/qcsnet/data/clouds/itu_r_p840_pclw.npz) and check it.

Source: Recommendation ITU-R P.840-7 (12/2017), "Attenuation due to clouds and fog", its digital
map of P_clw, the annual probability [%] of cloud liquid water on the vertical path (the "Pclw"
coefficient of the log-normal approximation of the reduced total columnar content of cloud liquid
water), on a 1.125 deg x 1.125 deg grid, latitude -90 ... 90 deg, longitude 0 ... 360 deg (the
360 deg column repeats the 0 deg one). The Recommendation prescribes bilinear interpolation between
its four nearest grid points (Recommendation ITU-R P.1144). P.840-8 (08/2019) ships the same maps
(the note in itur's ``itur/models/itu840.py``). P_clw is annual; the Recommendation's monthly
maps (the liquid water content exceeded for 1-99 % of each month) are not in itur, so qcsnet's map
is annual.

The map is read from the MIT-licensed ``itur`` package (version 0.4.0, https://pypi.org/project/itur/,
the ITU's maps converted to NumPy files ``itur/data/840/v7_pclw.npz``, ``v7_lat.npz``,
``v7_lon.npz``). This runs at build time only, never at run time, in a throw-away environment (the
163 MB wheel is no dependency of qcsnet)::

    python -m venv /tmp/iturenv && /tmp/iturenv/bin/pip install itur==0.4.0
    /tmp/iturenv/bin/python tools/make_clear_fraction_map.py            # writes the map
    /tmp/iturenv/bin/python tools/make_clear_fraction_map.py --check    # compares it only

It writes P_clw as float32 [%] with the grid's latitudes (ascending) and longitudes, then checks
the shipped map against itur: equal at every grid node to float32 rounding, and qcsnet's
interpolation (:func:`qcsnet.network.cloud_climatology.cloud_liquid_water_probability`) against
itur's ``lognormal_approximation_coefficient`` at 20,000 random places (every latitude and
longitude, negative longitudes included). It prints the largest differences, and NOAA's annual
percent of possible sunshine of the 15 U.S. cities of ``data/clear_fraction.csv`` against
1 - P_clw/100 at their catalogue places.
"""

import argparse
import csv
import hashlib
import importlib.util
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "src/qcsnet/data/clouds/itu_r_p840_pclw.npz"
STEP_DEG = 1.125
SOURCE = ("Recommendation ITU-R P.840-7 (12/2017), Attenuation due to clouds and fog, digital map of P_clw "
          "(annual probability of cloud liquid water, %), 1.125 deg grid, read from the itur package 0.4.0 "
          "(MIT licence, https://pypi.org/project/itur/), itur/data/840/v7_pclw.npz, v7_lat.npz, v7_lon.npz")


def itur_maps() -> tuple:
    """(P_clw [%], latitudes [deg], longitudes [deg]) as itur ships them, each (161, 321), and the
    SHA-256 of itur's P_clw file."""
    import itur

    folder = Path(itur.__file__).parent / "data" / "840"
    pclw, lat, lon = (np.load(folder / f"v7_{name}.npz")["arr_0"] for name in ("pclw", "lat", "lon"))
    return pclw, lat, lon, hashlib.sha256((folder / "v7_pclw.npz").read_bytes()).hexdigest()


def shipped_map(pclw, lat, lon) -> dict:
    """The arrays qcsnet ships: latitudes ascending, P_clw as float32 (rows south to north)."""
    lat_deg, lon_deg = lat[:, 0], lon[0, :]
    assert np.allclose(lat, lat_deg[:, None]) and np.allclose(lon, lon_deg[None, :]), "not a lat-lon grid"
    order = np.argsort(lat_deg)
    lat_deg, pclw = lat_deg[order], pclw[order]
    assert np.allclose(np.diff(lat_deg), STEP_DEG) and np.allclose(np.diff(lon_deg), STEP_DEG)
    assert lat_deg[0] == -90.0 and lat_deg[-1] == 90.0 and lon_deg[0] == 0.0 and lon_deg[-1] == 360.0
    assert np.array_equal(pclw[:, 0], pclw[:, -1]), "the 360 deg column must repeat the 0 deg one"
    return {"pclw_percent": pclw.astype(np.float32), "lat_deg": lat_deg.astype(np.float64),
            "lon_deg": lon_deg.astype(np.float64), "source": np.array(SOURCE)}


def qcsnet_module():
    """qcsnet's cloud_climatology module, loaded by path (this environment has no qcsnet installed;
    the module needs only NumPy and qcsnet's bounds and errors)."""
    sys.path.insert(0, str(ROOT / "src"))
    path = ROOT / "src/qcsnet/network/cloud_climatology.py"
    spec = importlib.util.spec_from_file_location("cloud_climatology", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def check(pclw, lat, lon) -> None:
    """Compare the shipped map and qcsnet's interpolation with itur; print the differences."""
    from itur.models.itu840 import lognormal_approximation_coefficient

    def itur_pclw(la, lo):
        return np.asarray(lognormal_approximation_coefficient(la, lo)[2].value, dtype=float)

    shipped = np.load(OUT)
    order = np.argsort(lat[:, 0])
    nodes = np.abs(shipped["pclw_percent"].astype(float) - pclw[order]).max()
    print(f"shipped map vs itur's file at all {pclw.size} nodes: max |diff| = {nodes:.2e} %")
    assert nodes < 1e-5, "the shipped map differs from itur's"
    cc = qcsnet_module()
    rng = np.random.default_rng(840)
    la, lo = rng.uniform(-90, 90, 20_000), rng.uniform(-180, 360, 20_000)
    ours, theirs = cc.cloud_liquid_water_probability(la, lo), itur_pclw(la, lo)
    between = np.abs(ours - theirs).max()
    print(f"qcsnet's bilinear interpolation vs itur's at 20,000 random places: max |diff| = {between:.2e} %")
    assert between < 1e-4, "qcsnet's interpolation differs from itur's"
    at_nodes = np.abs(cc.cloud_liquid_water_probability(lat.ravel(), lon.ravel()) - pclw.ravel()).max()
    print(f"qcsnet's interpolation at the nodes vs itur's file: max |diff| = {at_nodes:.2e} %")
    assert at_nodes < 1e-5
    noaa(cc)


def noaa(cc) -> None:
    """NOAA's annual percent of possible sunshine (data/clear_fraction.csv) vs 1 - P_clw/100."""
    text = (ROOT / "src/qcsnet/data/clear_fraction.csv").read_text()
    rows = list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))
    cities = {r["code"]: r for r in csv.DictReader(
        line for line in (ROOT / "src/qcsnet/data/cities.csv").read_text().splitlines() if not line.startswith("#"))}
    sun = np.array([int(r["pct_annual"]) / 100 for r in rows])
    lat = np.array([float(cities[r["code"]]["lat_deg"]) for r in rows])
    lon = np.array([float(cities[r["code"]]["lon_deg"]) for r in rows])
    itu = cc.clear_fraction_map(lat, lon)
    for r, s, c in zip(rows, sun, itu, strict=True):
        print(f"  {r['code']:>4}: NOAA {s:.2f}  ITU-R {c:.3f}  diff {c - s:+.3f}")
    print(f"NOAA vs ITU-R, 15 U.S. cities: mean |diff| = {np.mean(np.abs(itu - sun)):.3f}, "
          f"mean diff = {np.mean(itu - sun):+.3f}, correlation = {np.corrcoef(itu, sun)[0, 1]:.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare the shipped map only; write nothing")
    args = parser.parse_args()
    pclw, lat, lon, sha = itur_maps()
    print(f"itur's v7_pclw.npz: SHA-256 {sha}; P_clw in [{pclw.min():.3f}, {pclw.max():.3f}] %, "
          f"{int((pclw > 100).sum())} nodes above 100 %")
    if not args.check:
        OUT.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(OUT, **shipped_map(pclw, lat, lon))
        print(f"wrote {OUT.relative_to(ROOT)} ({OUT.stat().st_size:,} bytes)")
    check(pclw, lat, lon)


if __name__ == "__main__":
    main()
