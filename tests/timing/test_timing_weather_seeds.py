"""``qcsnet timing --sky weather --weather-seeds N``: each station's figures over N cloud seeds are
the mean and spread of the N one-seed runs (seeds [sky] seed ... seed + N - 1)."""

import json

import numpy as np
import pytest

from qcsnet.cli import main
from qcsnet.scenario import load_scenario, run_timing_scenario
from qcsnet.timing.weather_seeds import SEED_FIGURES

SKY = {"model": "weather", "clear_fraction": 0.6, "cloud_spell_h": 4.0, "seed": 5}


def _cfg(**sky):
    return load_scenario(None, {"days": 0.5, "sky": {**SKY, **sky}})


def test_seed_rows_are_the_mean_and_spread_of_the_one_seed_runs():
    many = run_timing_scenario(_cfg(weather_seeds=3))
    singles = [run_timing_scenario(_cfg(seed=SKY["seed"] + k)) for k in range(3)]
    assert [s.as_dict() for s in many.stations] == [s.as_dict() for s in singles[0].stations]  # the first seed
    for i, row in enumerate(many.weather_rows):
        assert row["weather_seeds"] == 3 and row["station"] == singles[0].stations[i].station
        for f in SEED_FIGURES:
            vals = np.array([getattr(r.stations[i], f) for r in singles], dtype=float)
            assert row[f] == pytest.approx(vals.mean(), rel=1e-12, abs=1e-12)
            assert row[f"{f}_seeds_min"] == vals.min() and row[f"{f}_seeds_max"] == vals.max()
            assert row[f"{f}_seeds_std"] == pytest.approx(vals.std(ddof=1), rel=1e-9, abs=1e-12)
    # the weather draws differ, so the spread is real for this scenario: some station's share moves
    assert any(r["percent_within_precision_seeds_max"] > r["percent_within_precision_seeds_min"]
               for r in many.weather_rows)


def test_timing_cli_weather_seeds_end_to_end(tmp_path, capsys):
    f = tmp_path / "w.toml"
    f.write_text('days = 0.5\n[sky]\nmodel = "weather"\nclear_fraction = 0.6\ncloud_spell_h = 4.0\n')
    code = main(["timing", str(f), "--weather-seeds", "2", "--json", "--out", str(tmp_path / "o")])
    out, err = capsys.readouterr()
    assert code == 0, err
    rows = json.loads(out)
    assert all(r["weather_seeds"] == 2 and "percent_within_precision_seeds_std" in r for r in rows)
    text = (tmp_path / "o" / "timing_weather_seeds.csv").read_text().splitlines()
    assert text[0].startswith("station,") and len(text) == len(rows) + 1
    code = main(["timing", str(f), "--weather-seeds", "0"])
    err = capsys.readouterr().err
    assert code == 2 and "weather_seeds" in err and len(err.strip().splitlines()) == 1
    code = main(["timing", "--weather-seeds", "3"])  # the paper's sky has no clouds
    err = capsys.readouterr().err
    assert code == 2 and "weather_seeds" in err and len(err.strip().splitlines()) == 1
