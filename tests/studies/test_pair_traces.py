"""The traces study (pair_traces): sync traces against the connection traces, offline."""

import numpy as np
import pytest

from qcsnet.scenario import load_scenario
from qcsnet.studies.pair_traces import pair_traces


def test_traces_panels_monotone_in_tau_and_satellites():
    cfg = load_scenario(None, {"days": 1.0, "stations": ["NYC", "LA"]})
    ds = pair_traces(cfg, ("NYC", "LA"), "tau_s", [0, 200, 600])
    pct = ds["percent_synchronised"].sel(station="NYC").values
    assert np.all(np.diff(pct) >= 0) and pct[-1] > 0
    # a sync trace is a chopped connection trace: where it is non-zero it equals some satellite's uplink
    sync = ds["sync_hz"].sel(tau_s=600.0, station="NYC").values
    up = ds["uplink_hz"].sel(station="NYC").values
    on = sync > 0
    assert np.all(np.isclose(sync[on][None, :], up[:, on]).any(axis=0))
    sats = pair_traces(cfg.model_copy(update={"tau_s": [600.0]}), ("NYC", "LA"), "sats_per_orbit", [1, 3, 5])
    assert np.all(np.diff(sats["percent_synchronised"].sel(station="LA").values) >= 0)


# --- under a real sky (issue 18, item 6): the panels' day, night and cloud spans --------------------------------

def _pvlib_elevation_deg(epoch_utc, t_s, lat_deg, lon_deg):
    """The Sun's geometric elevation [deg] from pvlib's NREL SPA (an independent implementation)."""
    import datetime as dt

    pvlib = pytest.importorskip("pvlib")
    pd = pytest.importorskip("pandas")
    t0 = dt.datetime.fromisoformat(epoch_utc.replace("Z", "+00:00"))
    times = pd.DatetimeIndex([t0 + dt.timedelta(seconds=float(s)) for s in t_s])
    spa = pvlib.solarposition.get_solarposition(times, lat_deg, lon_deg, method="nrel_numpy")
    return 90.0 - spa["zenith"].to_numpy()


def _crossings_h(t_s, x, level):
    """Times [h] where the sampled ``x`` crosses ``level`` (linear between samples)."""
    s = x - level
    i = np.flatnonzero(np.sign(s[:-1]) != np.sign(s[1:]))
    return (t_s[i] + (t_s[i + 1] - t_s[i]) * s[i] / (s[i] - s[i + 1])) / 3600.0


@pytest.mark.parametrize("start_utc", ["2026-01-01T00:00:00Z", "2026-06-21T05:00:00Z"])
def test_night_spans_follow_the_suns_elevation_from_pvlib(start_utc):
    """The shaded night spans begin and end where pvlib's Sun crosses -6 deg at the stations
    (within 1 min: the Almanac's Sun is good to 0.01 deg, ~3 s of its motion; the grid is 10 s)."""
    from qcsnet.output.plots import trace_sky_spans

    cfg = load_scenario(None, {"days": 2.0, "tau_s": [500.0], "sky": {"model": "day-night", "start_utc": start_utc}})
    ds = pair_traces(cfg, ("NYC", "LA"))
    t = ds["time"].values
    fine = np.arange(0.0, t[-1] + 1.0, 30.0)
    stations = {s.name: s for s in cfg.build_stations()}
    el = np.array([_pvlib_elevation_deg(ds.attrs["epoch_utc"], fine, stations[n].lat_deg, stations[n].lon_deg)
                   for n in ("NYC", "LA")])
    spans = trace_sky_spans(ds)
    for name, level in (("night", el.max(axis=0)), ("one station's night", None)):
        edges = np.array(sorted({e for span in spans[name] for e in span} - {t[0] / 3600, t[-1] / 3600}))
        if level is None:  # one station's night: its edges are either station's crossings
            ref = np.sort(np.concatenate([_crossings_h(fine, el[0], -6.0), _crossings_h(fine, el[1], -6.0)]))
        else:  # the pair's night: the higher of the two Suns below -6 deg
            ref = _crossings_h(fine, level, -6.0)
        assert edges.size == ref.size > 0
        assert np.max(np.abs(edges - ref)) * 60 < 1.0
    # and the samples: a station's night is its pvlib Sun below -6 deg (off by at most a sample per crossing)
    for j in (0, 1):
        pv = np.interp(t, fine, el[j]) <= -6.0
        assert np.count_nonzero(pv != ds["night"].values[j]) <= 2 * (_crossings_h(fine, el[j], -6.0).size)


def test_weather_traces_cloud_spans_are_the_networks_clouds():
    """Clouds at the pair are those `qcsnet network --sky weather` draws for all the scenario's stations
    (same seed): a station's sync trace is 0 while it is cloudy, the hatched spans are its cloudy runs,
    and each station's synchronised time is the network run's percent connected of the pair."""
    from qcsnet.network.clouds import cloudy_series
    from qcsnet.output.plots import trace_sky_spans
    from qcsnet.scenario import run_scenario

    p = [0.3, 0.5, 0.7, 0.9]  # NYC, LA, SEA, ATL (the default stations)
    cfg = load_scenario(None, {"days": 2.0, "tau_s": [500.0],
                               "sky": {"model": "weather", "clear_fraction": p, "cloud_spell_h": 6.0, "seed": 5}})
    ds = pair_traces(cfg, ("LA", "ATL"))
    t = ds["time"].values
    every = cloudy_series(p, 6.0, t, np.random.default_rng(5))
    assert np.array_equal(ds["cloudy"].values, every[[1, 3]])
    assert 0 < ds["cloudy"].values[0].mean() < 1
    for j, name in enumerate(("LA", "ATL")):
        assert not np.any(ds["sync_hz"].isel(design=0, station=j).values[every[[1, 3]][j]])
        runs = trace_sky_spans(ds)[f"cloudy at {name}"]
        covered = np.zeros(t.size, dtype=bool)
        for a, b in runs:
            covered |= (t / 3600 >= a) & (t / 3600 <= b)  # edges half a step from the samples (or the ends)
        assert np.array_equal(covered, every[[1, 3]][j])
    rows = {r.pair: r for r in run_scenario(cfg).figures if r.rc_ebits_s == 200.0}
    assert ds["percent_synchronised"].sel(station="LA").item() == pytest.approx(rows["LA/ATL"].percent_connected,
                                                                               abs=1e-9)
    assert ds["percent_synchronised_day"].sel(station="LA").item() == pytest.approx(
        rows["LA/ATL"].percent_connected_day, abs=1e-9)


def test_traces_cli_takes_a_sky_and_reports_day_and_night(tmp_path, capsys):
    import json

    from qcsnet.cli import main

    assert main(["traces", "--days", "1", "--tau-s", "500", "--sky", "day-night", "--json",
                 "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    row = out["rows"][0]
    assert out["sky"] == "day-night" and out["epoch_utc"].startswith("2026-01-01")
    assert row["percent_synchronised_night_NYC"] > row["percent_synchronised_day_NYC"]  # the paper's receivers
    assert (tmp_path / "traces.png").stat().st_size > 10_000
    assert main(["traces", "--sky", "cloudy", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "cloudy" in err and err.count("\n") == 1


def test_station_clouds_are_the_network_runs_with_climatology_and_correlation():
    """The studies' clouds (station_cloudy) are the network run's for any cloud model: with the
    shipped climatology (no clear_fraction) and correlated stations, every sample a study calls
    cloudy has no link in the network's kept traces, and every sample with a link is clear."""

    from qcsnet.scenario import load_scenario, run_scenario
    from qcsnet.studies.station_sky import station_cloudy

    cfg = load_scenario(None, {"days": 1.0, "sky": {"model": "weather", "cloud_correlation_km": 800.0, "seed": 4}})
    ds = next(iter(run_scenario(cfg, keep_traces=True).traces.values()))
    names = [s.name for s in cfg.build_stations()]
    cloudy = station_cloudy(cfg, names, ds["time"].values)
    linked = (ds["uplink_hz"].values > 0).any(axis=0)  # (station, time)
    assert cloudy.any() and linked.any()
    assert not (cloudy & linked).any()
