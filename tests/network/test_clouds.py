"""The clouds (qcsnet.network.clouds): the two-state chain recovers its clear fraction and mean cloudy
spell from long series within their statistical error; the weather sky's limits end to end; the
shipped NOAA climatology (percent of possible sunshine) as read; where it applies and the ITU-R map
elsewhere: tests/network/test_cloud_climatology.py."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qcsnet.cli import main
from qcsnet.errors import InputError
from qcsnet.network.clouds import cloudy_series
from qcsnet.network.metrics import runs


def test_long_series_recover_clear_fraction_and_spell():
    p = np.array([0.3, 0.6, 0.8])
    spell_h, step = 12.0, 600.0
    t = np.arange(0, 2000 * 86400.0, step)
    cloudy = cloudy_series(p, spell_h, t, np.random.default_rng(1))
    span_h = t.size * step / 3600
    for g in range(p.size):
        # the time average of a two-state chain: variance 2 p (1 - p) tau / span, tau = 1/(lambda + mu) = p T_c
        sigma = np.sqrt(2 * p[g] * (1 - p[g]) * p[g] * spell_h / span_h)
        assert abs((1 - cloudy[g].mean()) - p[g]) < 5 * sigma
        _, lengths = runs(cloudy[g])
        spells_h = lengths * step / 3600
        assert abs(spells_h.mean() - spell_h) < 5 * spell_h / np.sqrt(lengths.size) + step / 3600
        _, clear = runs(~cloudy[g])
        mean_clear = spell_h * p[g] / (1 - p[g])
        assert abs(clear.mean() * step / 3600 - mean_clear) < 5 * mean_clear / np.sqrt(clear.size) + step / 3600


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.1, 1000.0), st.integers(0, 2**32 - 1))
def test_limits_and_seeding(p, spell_h, seed):
    t = np.arange(0, 86400.0, 300.0)
    a = cloudy_series([p, 0.0, 1.0], spell_h, t, np.random.default_rng(seed))
    b = cloudy_series([p, 0.0, 1.0], spell_h, t, np.random.default_rng(seed))
    assert np.array_equal(a, b)
    assert a[1].all() and not a[2].any()


@pytest.mark.parametrize(("p", "spell"), [(1.2, 10.0), (-0.1, 10.0), (0.5, 0.0), (0.5, -3.0), (np.nan, 1.0)])
def test_bad_cloud_values(p, spell):
    with pytest.raises(InputError, match="clear_fraction|cloud_spell_h"):
        cloudy_series([p], spell, np.arange(10.0), np.random.default_rng(0))


def _network(tmp_path, capsys, sky):
    f = tmp_path / "s.toml"
    f.write_text('days = 1.0\nrc = [200.0]\ntau_s = [100.0]\nstations = ["NYC", "ATL"]\n[sky]\n' + sky)
    assert main(["network", str(f), "--json"]) == 0
    return json.loads(capsys.readouterr().out)[0]


def test_weather_limits_end_to_end(tmp_path, capsys):
    """Always clear is the day-night sky; always cloudy never connects; in between, no more than clear."""
    day_night = _network(tmp_path, capsys, 'model = "day-night"\n')
    clear = _network(tmp_path, capsys, 'model = "weather"\nclear_fraction = 1.0\n')
    overcast = _network(tmp_path, capsys, 'model = "weather"\nclear_fraction = 0.0\n')
    some = _network(tmp_path, capsys, 'model = "weather"\nclear_fraction = [0.5, 0.5]\ncloud_spell_h = 6.0\n')
    assert {k: clear[k] for k in day_night} == day_night and day_night["percent_connected"] > 5
    assert clear["weather_seeds"] == 1 and clear["percent_connected_seeds_std"] is None
    assert overcast["percent_connected"] == 0
    assert some["percent_connected"] <= clear["percent_connected"]


@pytest.mark.parametrize(("sky", "needle"), [
    ('model = "weather"\nclear_fraction = [0.5, 0.5, 0.5]\n', "one per station"),
    ('model = "day-night"\nclear_fraction = 0.5\n', "not allowed"),
    ('model = "weather"\nclear_fraction = 0.5\ncloud_spell_h = 0.0\n', "cloud_spell_h"),
])
def test_bad_weather_scenarios_one_line_exit_2(sky, needle, tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('stations = ["NYC", "ATL"]\n[sky]\n' + sky)
    assert main(["network", str(f), "--json"]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


def test_climatology_rows_are_consistent_and_cover_catalogue_cities():
    """The shipped table as NOAA printed it: each station's annual percent of possible sunshine is
    within 3 points of the mean of its 12 months (the annual is the year's ratio, the months weigh by
    their possible hours), every code is a catalogue city, every fraction in (0, 1)."""
    import csv
    from importlib import resources

    from qcsnet.network.clouds import climatology_table
    from qcsnet.network.stations import city_catalog

    text = resources.files("qcsnet.data").joinpath("clear_fraction.csv").read_text()
    assert "ncei.noaa.gov" in text and "percent of possible" in text.lower()
    rows = list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))
    assert len(rows) == 15
    months = ("jan", "feb", "mar", "apr", "may", "jun", "jul", "aug", "sep", "oct", "nov", "dec")
    for r in rows:
        monthly = [int(r[f"pct_{m}"]) for m in months]
        assert abs(np.mean(monthly) - int(r["pct_annual"])) <= 3, r["code"]
        assert r["code"] in city_catalog()
    table = climatology_table()
    assert all(0 < p < 1 for v in table.values() for p in v)
    assert table["PHX"][5] == 0.95 and table["SEA"][11] == 0.20  # NOAA's rows: Phoenix June, Seattle December


def test_weather_without_clear_fraction_takes_the_climatology(tmp_path):
    from qcsnet.network.clouds import climatology_table
    from qcsnet.scenario import load_scenario
    from qcsnet.scenario.runner import _sky_options

    cfg = load_scenario(None, {"stations": ["NYC", "ATL"], "sky": {"model": "weather"}})
    table = climatology_table()
    assert _sky_options(cfg)["clouds"].clear_fraction == [table["NYC"], table["ATL"]]


def test_chain_spells_are_exponential():
    """The chain drawn by run lengths keeps the continuous chain's exponential spells: the median
    cloudy spell is T_c ln 2 and a third of the spells outlast T_c (exp(-1)), within their errors."""
    p, spell_h, step = 0.5, 12.0, 60.0
    t = np.arange(0, 3000 * 86400.0, step)
    cloudy = cloudy_series([p], spell_h, t, np.random.default_rng(9))[0]
    _, lengths = runs(cloudy)
    h = lengths * step / 3600
    n = h.size
    assert abs(np.median(h) - spell_h * np.log(2)) < 5 * spell_h / np.sqrt(n) + step / 3600
    frac = (h > spell_h).mean()
    assert abs(frac - np.exp(-1)) < 5 * np.sqrt(np.exp(-1) * (1 - np.exp(-1)) / n)
