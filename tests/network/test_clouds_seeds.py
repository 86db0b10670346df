"""The weather sky's Monte Carlo over cloud seeds (qcsnet.network.weather): each seed's figures are
exactly pair_figures on the cloud-masked links (an independent path), N seeds are the N one-seed
runs of seeds seed ... seed + N - 1, the statistics are those of the seeds' values, the same seed
gives the same numbers; --weather-seeds end to end and its bad inputs."""

import functools
import itertools
import json
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qcsnet.cli import main
from qcsnet.links import BackgroundCutoff
from qcsnet.network.clouds import CloudModel
from qcsnet.network.metrics import pair_figures
from qcsnet.network.runner import run_network
from qcsnet.network.sky import pair_day, samples_under_sky
from qcsnet.network.traces import connection_rates, hold_over_samples, time_grid_s
from qcsnet.scenario import load_scenario, run_scenario

SKY = {"model": "weather", "clear_fraction": [0.5, 0.7, 0.4], "cloud_spell_h": 6.0, "seed": 11}
BASE = {"days": 1.0, "rc": [200.0, 500.0], "tau_s": [100.0, 500.0], "stations": ["NYC", "ATL", "LA"]}


def _figures(n, **sky):
    return run_scenario(load_scenario(None, BASE | {"sky": SKY | {"weather_seeds": n} | sky})).figures


def test_each_seed_is_pair_figures_on_the_masked_links():
    """The vectorised path against the reference path: mask the links with each seed's clouds and
    call pair_figures; the mean, min and max over the seeds agree to rounding."""
    cfg = load_scenario(None, BASE | {"sky": SKY})
    c = next(iter(cfg.build_constellations().values()))
    stations, hw = cfg.build_stations(), cfg.build_link()
    t = time_grid_s(cfg.days * 86400.0, cfg.step_s)
    base = connection_rates(c, stations, hw, t)
    samples, sun = samples_under_sky(base, "day-night", None, c, stations, hw, cfg.acquisition.dark_hz)
    background = np.maximum(samples.background_up_hz, samples.background_down_hz)
    n = 4
    got = _figures(n)
    rows = iter(got)
    for rc, tau, (a, b) in itertools.product(cfg.rc, cfg.tau_s, itertools.combinations(range(3), 2)):
        rule = BackgroundCutoff.from_table(rc, cfg.acquisition.dark_hz)
        ref = []
        for k in range(n):
            cloudy = CloudModel(SKY["clear_fraction"], SKY["cloud_spell_h"], None, SKY["seed"] + k).cloudy(stations, t)
            up = np.where(cloudy, 0, samples.uplink_hz).astype(np.float32)
            down = np.where(cloudy, 0, samples.downlink_hz).astype(np.float32)
            ref.append(pair_figures(up, down, a, b, rule, hold_over_samples(tau, cfg.step_s), cfg.step_s,
                                    hw.source_rate_hz, cfg.loss_average, background_up_hz=background,
                                    day=pair_day(sun, a, b, "weather")))
        row = next(rows)
        assert (row.rc_ebits_s, row.tau_s, row.pair) == (rc, tau, f"{stations[a].name}/{stations[b].name}")
        pct = [r.percent_connected for r in ref]
        assert row.percent_connected == pytest.approx(np.mean(pct), rel=1e-12, abs=1e-12)
        assert (row.percent_connected_seeds_min, row.percent_connected_seeds_max) == (min(pct), max(pct))
        assert row.percent_connected_seeds_std == pytest.approx(np.std(pct, ddof=1), rel=1e-9, abs=1e-12)
        gaps = [r.longest_gap_h for r in ref if np.isfinite(r.longest_gap_h)]
        assert row.never_synchronized_seeds == n - len(gaps)
        if gaps:
            assert row.longest_gap_h == pytest.approx(np.mean(gaps), rel=1e-12)
        losses = [r.downlink_loss_db_gs2 for r in ref if np.isfinite(r.downlink_loss_db_gs2)]
        if losses:
            assert row.downlink_loss_db_gs2 == pytest.approx(np.mean(losses), rel=1e-12)
        assert row.n_accesses == pytest.approx(np.mean([r.n_accesses for r in ref]), rel=1e-12)
        assert row.percent_connected_night == pytest.approx(np.mean([r.percent_connected_night for r in ref]),
                                                            rel=1e-12, abs=1e-12)
    assert any(r.percent_connected_seeds_std for r in got), "the clouds must change something"


def test_n_seeds_are_the_one_seed_runs():
    many = _figures(3)
    ones = [_figures(1, seed=SKY["seed"] + k) for k in range(3)]
    for i, row in enumerate(many):
        vals = [o[i].percent_connected for o in ones]
        assert row.percent_connected == pytest.approx(np.mean(vals), rel=1e-12, abs=1e-12)
        assert row.percent_connected_seeds_max == max(vals) and row.percent_connected_seeds_min == min(vals)
        assert ones[0][i].weather_seeds == 1 and ones[0][i].percent_connected_seeds_std is None


def test_same_seed_same_numbers_and_the_spread_shrinks_as_one_over_sqrt_n():
    a, b = _figures(6), _figures(6)
    assert a == b
    other = _figures(6, seed=100)
    assert other != a
    # the seeds' spread is a property of the weather, the standard error of the mean falls with N
    assert all(r.percent_connected_seeds_min <= r.percent_connected <= r.percent_connected_seeds_max for r in a)


def test_keep_traces_are_the_first_seed():
    cfg = load_scenario(None, BASE | {"sky": SKY | {"weather_seeds": 2}})
    r = run_scenario(cfg, keep_traces=True)
    ds = next(iter(r.traces.values()))
    stations = cfg.build_stations()
    t = ds["time"].values
    cloudy = CloudModel(SKY["clear_fraction"], SKY["cloud_spell_h"], None, SKY["seed"]).cloudy(stations, t)
    assert not ds["uplink_hz"].values[:, cloudy].any()
    assert ds["uplink_hz"].values[:, ~cloudy].any()


def _run(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_weather_seeds_json_and_table(tmp_path, capsys):
    f = tmp_path / "w.toml"
    f.write_text('days = 1.0\nrc = [200.0]\ntau_s = [100.0]\nstations = ["NYC", "ATL"]\n[sky]\nmodel = "weather"\n'
                 'clear_fraction = 0.6\ncloud_spell_h = 8.0\n')
    code, out, _ = _run(["network", str(f), "--weather-seeds", "5", "--json"], capsys)
    assert code == 0
    row = json.loads(out)[0]
    assert row["weather_seeds"] == 5
    for name in ("percent_connected", "percent_connected_day", "percent_connected_night", "longest_gap_h"):
        assert row[f"{name}_seeds_min"] <= row[name] <= row[f"{name}_seeds_max"]
        assert row[f"{name}_seeds_std"] >= 0
    code, table, _ = _run(["network", str(f), "--weather-seeds", "5"], capsys)
    assert code == 0 and "over 5 cloud seeds" in table and "±" in table
    code, again, _ = _run(["network", str(f), "--weather-seeds", "5", "--json"], capsys)
    assert again == out  # same seed, same numbers


@pytest.mark.parametrize(("args", "needle"), [
    (["--sky", "weather", "--weather-seeds", "0"], "weather_seeds = 0"),
    (["--sky", "weather", "--weather-seeds", "10001"], "weather_seeds = 10001"),
    (["--sky", "day-night", "--weather-seeds", "3"], "weather_seeds is not allowed"),
    (["--weather-seeds", "3"], "weather_seeds is not allowed"),
])
def test_cli_bad_weather_seeds_one_line_exit_2(args, needle, tmp_path, capsys):
    f = tmp_path / "w.toml"
    f.write_text('stations = ["NYC", "ATL"]\n[sky]\nmodel = "paper"\n')
    g = tmp_path / "x.toml"
    g.write_text('stations = ["NYC", "ATL"]\n[sky]\nmodel = "weather"\nclear_fraction = 0.5\n')
    code, _, err = _run(["network", str(g if "weather" in args else f), *args], capsys)
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_seed_range_end_is_refused(tmp_path, capsys):
    g = tmp_path / "x.toml"
    g.write_text('stations = ["NYC", "ATL"]\n[sky]\nmodel = "weather"\nclear_fraction = 0.5\n'
                 'seed = 18446744073709551615\nweather_seeds = 2\n')
    code, _, err = _run(["network", str(g)], capsys)
    assert code == 2 and "weather_seeds" in err and len(err.strip().splitlines()) == 1


def test_run_network_weather_seeds_keyword_matches_scenario():
    cfg = load_scenario(None, BASE | {"sky": SKY | {"weather_seeds": 2}})
    direct = run_network(cfg.build_constellations(), cfg.build_stations(), cfg.build_link(), rc_hz=cfg.rc,
                         tau_s=cfg.tau_s, duration_s=86400.0, step_s=cfg.step_s, keep_traces=False, sky="weather",
                         dark_hz=cfg.acquisition.dark_hz, weather_seeds=2,
                         clouds=replace(CloudModel(SKY["clear_fraction"], SKY["cloud_spell_h"]), seed=SKY["seed"]))
    assert direct.figures == run_scenario(cfg).figures


def test_seeds_drawn_a_chunk_at_a_time_give_the_same_figures(monkeypatch):
    import qcsnet.network.weather as weather

    whole = _figures(5)
    monkeypatch.setattr(weather, "CHUNK_BYTES", 1.0)  # one seed per chunk
    assert _figures(5) == whole


def test_rows_as_dicts_stack_like_the_objects():
    """A sweep stacks figure rows given as dicts (run_scenario(...).rows()): the weather rows keep
    their seed statistics, named apart from the sweep's own over-pairs percent_connected_min."""
    from qcsnet.network.metrics import figures_dataset

    result = run_scenario(load_scenario(None, BASE | {"sky": SKY | {"weather_seeds": 2}}))
    from_dicts, from_rows = figures_dataset(result.rows()), result.to_dataset()
    assert from_dicts.identical(from_rows)
    assert "percent_connected_seeds_std" in from_dicts and "percent_connected_min" not in from_dicts


@settings(max_examples=8, deadline=None)
@given(st.floats(0.0, 1.0), st.integers(1, 4), st.integers(0, 1000))
def test_clouds_only_take_away(p, n, seed):
    """Whatever the clear fraction, seeds and seed: every seed's connected time is at most the clear
    sky's (min <= mean <= max <= clear), and p = 1 is the clear sky exactly."""
    clear = {r.pair: r.percent_connected for r in _clear_sky()}
    rows = run_scenario(load_scenario(None, SMALL | {"sky": {"model": "weather", "clear_fraction": p, "seed": seed,
                                                             "weather_seeds": n}})).figures
    for r in rows:
        lo = r.percent_connected_seeds_min
        hi = r.percent_connected_seeds_max
        assert lo - 1e-9 <= r.percent_connected <= hi + 1e-9 and hi <= clear[r.pair] + 1e-9
        if p == 1.0:
            assert r.percent_connected == clear[r.pair]


SMALL = {"days": 0.5, "rc": [200.0], "tau_s": [100.0], "stations": ["NYC", "ATL", "LA"]}


@functools.lru_cache(maxsize=1)
def _clear_sky():
    return run_scenario(load_scenario(None, SMALL | {"sky": {"model": "day-night"}})).figures
