"""``--sky`` and ``[sky]`` end to end: the paper's sky is byte-identical, the day-night sky adds the
day and night split, and bad inputs are one line and exit 2."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from qcsnet.cli import main

REF = Path("/work/ref/network.json")


def run(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.skipif(not REF.exists(), reason="the reference output of the paper's design is not on this machine")
def test_sky_paper_is_byte_identical_to_the_reference():
    out = subprocess.run([sys.executable, "-m", "qcsnet", "network", "--json", "--sky", "paper"],
                         capture_output=True, check=True).stdout
    assert out == REF.read_bytes()


def test_day_night_columns_and_daylight_costs_connection(capsys):
    args = ["network", "--json", "--days", "1", "--rc", "200", "--tau-s", "100", "--stations", "NYC,LA"]
    code, out, err = run(args + ["--sky", "day-night"], capsys)
    assert code == 0, err
    (row,) = json.loads(out)
    assert 0 <= row["percent_connected_day"] <= 100 and 0 <= row["percent_connected_night"] <= 100
    code, out, _ = run(args + ["--sky", "night"], capsys)
    (night,) = json.loads(out)
    assert "percent_connected_day" not in night  # no Sun, no split
    code, out, _ = run(args, capsys)
    (paper,) = json.loads(out)
    assert "percent_connected_day" not in paper
    # the moonless night adds tens of counts/s to 1000 dark counts: the paper's coverage stays within a few
    # samples; daylight (1e6-1e8 counts/s at the receivers) only removes connection
    assert night["percent_connected"] == pytest.approx(paper["percent_connected"], abs=1.0)
    assert row["percent_connected_day"] < row["percent_connected_night"]
    assert row["percent_connected"] <= night["percent_connected"]


@pytest.mark.parametrize(("toml", "needle"), [
    ("[hardware]\nground_fov_urad = -5.0\n", "ground_fov_urad"),
    ("[hardware]\nsatellite_filter_nm = 0.0\n", "satellite_filter_nm"),
    ('[sky]\nmodel = "day-night"\nstart_utc = "2080-01-01T00:00:00Z"\n', "1950 to 2050"),
    ('[sky]\nmodel = "day-night"\nstart_utc = "yesterday"\n', "start_utc"),
    ('[sky]\nmodel = "cloudy"\n', "model"),
    ('[sky]\nmodel = "day-night"\n[hardware]\nwavelength_nm = 5000.0\n', "wavelength_nm"),
])
def test_bad_sky_inputs_one_line_exit_2(toml, needle, tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(toml)
    code, out, err = run(["network", str(f), "--days", "0.1"], capsys)
    assert code == 2 and out == ""
    assert needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_weather_covers_every_station_and_bad_sky_option_is_one_line(capsys):
    """London is not in NOAA's table: it takes the ITU-R P.840 map's clear fraction and runs."""
    code, out, err = run(["network", "--sky", "weather", "--stations", "NYC,LON", "--days", "0.1", "--json"], capsys)
    assert code == 0, err and json.loads(out)
    code, _, err = run(["network", "--sky", "cloudy", "--days", "0.1"], capsys)
    assert code == 2 and "cloudy" in err and len(err.strip().splitlines()) == 1


def test_timing_under_daylight_measures_less(tmp_path, capsys):
    """The timing surrogate sees each window's background: a day-night sky (the Sun's 1e5-1e8 counts/s
    at the receivers by day) leaves fewer successful windows and a longer unsynchronized spell than the
    moonless night, with the same seed."""
    out = {}
    for model in ("night", "day-night"):
        f = tmp_path / f"{model}.toml"
        f.write_text(f'days = 1.0\n[sky]\nmodel = "{model}"\n')
        code, text, err = run(["timing", str(f), "--json"], capsys)
        assert code == 0, err
        out[model] = {r["station"]: r for r in json.loads(text)}
    for name, night in out["night"].items():
        day = out["day-night"][name]
        assert day["n_measurements"] < night["n_measurements"]
        assert day["longest_unsynced_h"] >= night["longest_unsynced_h"]
