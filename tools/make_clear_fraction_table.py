"""Write qcsnet's clear-fraction climatology (src/qcsnet/data/clear_fraction.csv) from NOAA's
Comparative Climatic Data table "Sunshine - Average Percent of Possible" (CCD-2018, pctpos18.dat).

The table gives, per U.S. station and calendar month, the time the sunshine reaches the ground
as a percentage of the most possible from sunrise to sunset (NOAA's table notes). This script
copies the rows of the stations of the cities in ``src/qcsnet/data/cities.csv`` that the table
has (one station per city, named in :data:`STATIONS` by its WBAN number), with the values as
printed (whole percent), into a CSV that :mod:`qcsnet.network.cloud_climatology` reads. Nothing is
estimated: a city the table lacks is left out, and takes instead the annual clear fraction of
ITU-R P.840-7's cloud-liquid-water map at its place (``src/qcsnet/data/clouds/itu_r_p840_pclw.npz``,
written by its neighbour ``tools/make_clear_fraction_map.py``); NOAA's monthly values win where
both cover a station.

The table file is NOAA's (https://www.ncei.noaa.gov/products/land-based-station/comparative-climatic-data);
a copy is at https://github.com/noaaccd/noaaccd.github.io/blob/master/pctpos18.dat (the one read
for the shipped table, commit c353ae2b8e58cc8c1e20f5b86e2fb5492006de83).

Usage: python tools/make_clear_fraction_table.py PCTPOS18.DAT [--out src/qcsnet/data/clear_fraction.csv]
"""

import argparse
from pathlib import Path

SOURCE = ("NOAA NCEI, Comparative Climatic Data for the United States (CCD-2018), table 'Sunshine - Average "
          "Percent of Possible' (pctpos18.dat), https://www.ncei.noaa.gov/products/land-based-station/"
          "comparative-climatic-data; read from the copy at https://github.com/noaaccd/noaaccd.github.io "
          "(commit c353ae2b8e58cc8c1e20f5b86e2fb5492006de83)")
# city code of data/cities.csv -> WBAN number of the CCD station read for it (the city's own station)
STATIONS = {"NYC": "94728", "LA": "93134", "SEA": "24233", "ATL": "13874", "CHI": "94846", "HOU": "12960",
            "DEN": "23062", "MIA": "12839", "SF": "23272", "BOS": "14739", "DC": "13743", "DAL": "13960",
            "PHX": "23183", "HNL": "22521", "ANC": "26451"}
MONTHS = ("jan", "feb", "mar", "apr", "may", "jun", "jul", "aug", "sep", "oct", "nov", "dec")


def rows(path: Path) -> dict:
    """WBAN -> (station name, period of record, 12 monthly and the annual percent, as printed)."""
    out = {}
    for line in path.read_text(encoding="latin-1").splitlines()[1:]:
        if len(line) < 40 or not line[:5].isdigit():
            continue
        wban, name, rest = line[:5], line[5:37].strip(), line[37:].split()
        if len(rest) != 14 or not all(v.isdigit() for v in rest[1:]):
            continue  # a station with a missing month: not used
        out[wban] = (name, rest[0], rest[1:])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("table", type=Path)
    parser.add_argument("--out", type=Path, default=Path("src/qcsnet/data/clear_fraction.csv"))
    args = parser.parse_args()
    table = rows(args.table)
    lines = [
        "# Clear fraction by calendar month of the cities of cities.csv that NOAA's table covers (U.S. stations).",
        f"# Source: {SOURCE}.",
        "# Value: sunshine, average percent of possible: the time the sunshine reaches the ground as a percentage of "
        "the most possible from sunrise to sunset (whole percent, as printed; period of record por).",
        "# Used by qcsnet as the probability of a cloud-free line of sight at every hour and elevation (a proxy: "
        "it is measured by day and toward the Sun). Made by tools/make_clear_fraction_table.py.",
        "code,wban,station,por," + ",".join(f"pct_{m}" for m in MONTHS) + ",pct_annual",
    ]
    for code, wban in STATIONS.items():
        name, por, values = table[wban]
        lines.append(",".join([code, wban, name.replace(",", " "), por, *values]))
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
