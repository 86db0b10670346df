"""The exports under every sky: the links an export marks connected are the network run's
(the same traces, R_c at the link's background, the first seed's clouds), the pairs' sync time
is the network's figures, the date of t = 0 follows ``--date`` over ``[sky] start_utc``, the
Sun's elevation agrees with pvlib, and the paper's sky's files carry nothing new."""

import datetime as dt
import json

import numpy as np
import pandas as pd
import pytest

from qcsnet.cli import main
from qcsnet.exports import czml_document, export_traces, prepare_export
from qcsnet.frames import Epoch
from qcsnet.links import BackgroundCutoff
from qcsnet.network.link_budget import as_link_budget
from qcsnet.network.sky import link_backgrounds, pair_day
from qcsnet.scenario import load_scenario, run_scenario

from .conftest import SMALL

START = "2026-03-20T10:00:00Z"  # the six hours cross sunrise on the US east coast and the west stays dark
SKIES = {
    "night": {"model": "night"},
    "day-night": {"model": "day-night", "start_utc": START},
    "weather": {"model": "weather", "start_utc": START, "clear_fraction": 0.5, "cloud_spell_h": 1.0, "seed": 3},
}


def _cfg(model, **sky):
    return load_scenario(None, dict(SMALL) | {"sky": SKIES[model] | sky})


@pytest.fixture(scope="module", params=list(SKIES))
def sky_case(request):
    cfg = _cfg(request.param)
    return request.param, cfg, prepare_export(cfg), run_scenario(cfg, keep_traces=True)


def _expected_connected(cfg, traces, rc_hz):
    """The network's link rule, rebuilt from its kept traces: the sky's backgrounds at both
    receivers (qcsnet.network.sky) and R_c tabulated against the background at the dark counts."""
    (constellation,) = cfg.build_constellations().values()
    dark = cfg.acquisition.dark_hz
    up, down, _ = link_backgrounds(cfg.sky.model, cfg.sky.start_utc, constellation, cfg.build_stations(),
                                   as_link_budget(cfg.build_link()).hardware, traces["time"].values, dark, cfg.j2)
    return BackgroundCutoff.from_table(rc_hz, dark).usable(traces["uplink_hz"].values, np.maximum(up, down))


def test_export_links_are_the_network_traces(sky_case):
    """Same signal as the network's kept traces (the first seed's clouds cut), and each link
    connected exactly where the network's rule connects it; nights connect links (the test has
    something to compare)."""
    model, cfg, run, result = sky_case
    (traces,) = result.traces.values()
    np.testing.assert_array_equal(run.samples.uplink_hz, traces["uplink_hz"].values)
    np.testing.assert_array_equal(run.samples.downlink_hz, traces["downlink_hz"].values)
    for rc in run.rc_hz:
        expected = _expected_connected(cfg, traces, rc)
        assert expected.sum() > 10
        np.testing.assert_array_equal(run.connected(rc), expected)


def test_export_sync_time_is_the_network_figures(sky_case):
    """Each pair's percent connected (and its day and night parts) from the export's sync
    traces equals the network run's figure row, for every R_c and tau."""
    model, cfg, run, result = sky_case
    names = [s.name for s in run.stations]
    for row in result.rows():
        a, b = (names.index(n) for n in row["pair"].split("/"))
        on = run.synced(row["rc_ebits_s"], row["tau_s"])[(a, b)]
        assert 100.0 * on.mean() == pytest.approx(row["percent_connected"], abs=1e-9)
        if model != "night":
            day = pair_day(run.sky.sun_elevation_deg, a, b, model)
            assert 0 < day.sum() < day.size
            assert 100.0 * on[day].mean() == pytest.approx(row["percent_connected_day"], abs=1e-9, nan_ok=True)
            assert 100.0 * on[~day].mean() == pytest.approx(row["percent_connected_night"], abs=1e-9)


def test_czml_intervals_are_the_network_links(sky_case):
    """The CZML link packets' availability is the run of the network's connected samples,
    each holding one step, on the sky's clock."""
    model, cfg, run, result = sky_case
    (traces,) = result.traces.values()
    rc = run.rc_hz[0]
    expected = _expected_connected(cfg, traces, rc)
    doc = json.loads(czml_document(run, orbit_step_s=300.0).model_dump_json(exclude_none=True))
    epoch = run.epoch.utc
    assert doc[0]["clock"]["currentTime"].startswith(epoch.strftime("%Y-%m-%dT%H:%M:%S"))
    if model != "night":
        assert epoch == dt.datetime(2026, 3, 20, 10, tzinfo=dt.UTC)
    packets = {p["id"]: p for p in doc}
    for i in range(expected.shape[0]):
        for g in range(expected.shape[1]):
            p = packets.get(f"link/rc{rc:g}/sat{i}/station{g}")
            if not expected[i, g].any():
                assert p is None
                continue
            spans = p["availability"] if isinstance(p["availability"], list) else [p["availability"]]
            starts = [(dt.datetime.fromisoformat(s.split("/")[0].replace("Z", "+00:00")) - epoch).total_seconds()
                      for s in spans]
            d = np.diff(np.concatenate([[0], expected[i, g].astype(int), [0]]))
            np.testing.assert_allclose(starts, traces["time"].values[np.flatnonzero(d == 1)], atol=1e-3)


def test_weather_cloud_packets_and_rows(sky_case, tmp_path):
    """Under weather the CSV keeps a cloudy pass's rows, with both rates 0, cloudy = 1 and never
    above R_c; the CZML rings each station while cloudy; the cloudy fraction is near the clear
    fraction asked for (0.5, 6 h of 1 h spells: a loose bound)."""
    model, cfg, run, _ = sky_case
    if model != "weather":
        pytest.skip("clouds are the weather sky's")
    cloudy = run.sky.cloudy
    assert 0.1 < cloudy.mean() < 0.9
    export_traces(run, tmp_path, format="csv")
    df = pd.read_csv(tmp_path / "links.csv")
    assert set(df["cloudy"]) == {0, 1}
    under = df[df["cloudy"] == 1]
    assert (under["uplink_hz"] == 0).all() and (under["downlink_hz"] == 0).all()
    assert (under[[c for c in df if c.startswith("above_rc_")]] == 0).all().all()
    assert len(df) == np.count_nonzero(run.sky.visible_mask) > np.count_nonzero(run.samples.visible())
    doc = json.loads(czml_document(run, orbit_step_s=300.0).model_dump_json(exclude_none=True))
    ids = {p["id"] for p in doc}
    assert {f"clouds/station{g}" for g in range(len(run.stations)) if cloudy[g].any()} <= ids
    import xarray as xr

    export_traces(run, tmp_path / "nc", format="netcdf")
    with xr.open_dataset(tmp_path / "nc" / "links.nc") as ds:
        np.testing.assert_array_equal(ds["cloudy"].values, df["cloudy"].values)
        np.testing.assert_allclose(ds["sun_elevation_deg"].values, df["sun_elevation_deg"].values, atol=1e-4)
        assert ds.attrs["sky"] == "weather" and ds.attrs["cloud_seed"] == 3


def test_day_kills_links_with_the_papers_receivers(sky_case):
    """With the paper's wide field of view and filter the daytime sky (1e5-1e8 counts/s) lifts
    R_c far above the links' rates: under day-night nearly no link is connected while the
    station's Sun is up, and links are connected in the dark."""
    model, cfg, run, _ = sky_case
    if model != "day-night":
        pytest.skip("the Sun is the day-night sky's")
    sun = run.sky.sun_elevation_deg  # (G, T)
    conn = run.connected(run.rc_hz[0])
    vis = run.visible()
    day, night = np.broadcast_to(sun[None] > 10, vis.shape), np.broadcast_to(sun[None] < -18, vis.shape)
    assert conn[night & vis].mean() > 0.05
    assert conn[day & vis].mean() < 0.1 * conn[night & vis].mean()


def test_the_sun_column_agrees_with_pvlib(tmp_path):
    """sun_elevation_deg of the CSV at a few rows against pvlib's solar position (its geometric
    elevation; the network's sphere and the Almanac formulas agree within 0.3 deg)."""
    pvlib = pytest.importorskip("pvlib")
    run = prepare_export(_cfg("day-night"))
    export_traces(run, tmp_path, format="csv")
    df = pd.read_csv(tmp_path / "links.csv").iloc[::97]
    lat = {s.name: s.lat_deg for s in run.stations}
    lon = {s.name: s.lon_deg for s in run.stations}
    for _, r in df.iterrows():
        when = pd.DatetimeIndex([pd.Timestamp(r["time_utc"])])
        ref = pvlib.solarposition.get_solarposition(when, lat[r["station"]], lon[r["station"]])["elevation"].iloc[0]
        assert r["sun_elevation_deg"] == pytest.approx(ref, abs=0.3)


def test_date_overrides_start_utc():
    """--date places the Sun and labels t = 0 over [sky] start_utc; without it start_utc; without
    either the default epoch; under the paper's sky the date only labels."""
    date = "2026-06-21T18:00:00Z"
    cfg = _cfg("day-night")
    given = prepare_export(cfg, date)
    assert given.epoch.utc == dt.datetime(2026, 6, 21, 18, tzinfo=dt.UTC)
    assert given.cfg.sky.start_utc == date  # the written scenario.toml runs the same Sun
    same = prepare_export(_cfg("day-night", start_utc=date))
    np.testing.assert_array_equal(given.sky.sun_elevation_deg, same.sky.sun_elevation_deg)
    np.testing.assert_array_equal(given.connected(200.0), same.connected(200.0))
    assert not np.array_equal(given.sky.sun_elevation_deg, prepare_export(cfg).sky.sun_elevation_deg)
    assert prepare_export(cfg).epoch.utc == dt.datetime(2026, 3, 20, 10, tzinfo=dt.UTC)
    default = prepare_export(load_scenario(None, dict(SMALL) | {"sky": {"model": "day-night"}}))
    assert default.epoch.utc == Epoch.at(None).utc
    paper = load_scenario(None, dict(SMALL))
    labelled = prepare_export(paper, date)
    assert labelled.epoch.utc == given.epoch.utc and labelled.sky.sun_elevation_deg is None
    np.testing.assert_array_equal(labelled.connected(200.0), prepare_export(paper).connected(200.0))


def test_the_papers_sky_adds_nothing(small_run, tmp_path):
    """Under the paper's sky the files hold only the documented columns and keys: no sky
    columns, no sky metadata, R_c fixed (above_rc is the uplink above R)."""
    from qcsnet.exports import TRACE_COLUMNS

    export_traces(small_run, tmp_path, format="csv")
    df = pd.read_csv(tmp_path / "links.csv")
    assert list(df.columns) == list(TRACE_COLUMNS) + ["above_rc_200", "above_rc_500"]
    meta = json.loads((tmp_path / "links.json").read_text())
    assert "sky" not in meta and "dark_hz" not in meta
    np.testing.assert_array_equal(df["above_rc_200"] == 1, df["uplink_hz"] > 200.0)


SKY_ARGS = ["--days", "0.1", "--step-s", "60", "--stations", "NYC,LA"]


def test_cli_export_under_a_sky(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(f'[sky]\nmodel = "night"\nstart_utc = "{START}"\n')
    assert main(["export", "traces", str(f), *SKY_ARGS, "--sky", "day-night", "--date", "2026-06-21T18:00Z",
                 "--out", str(tmp_path / "o")]) == 0
    df = pd.read_csv(tmp_path / "o" / "links.csv")
    assert df["time_utc"].iloc[0].startswith("2026-06-21T18:") and "sun_elevation_deg" in df
    assert 'start_utc = "2026-06-21T18:00:00Z"' in (tmp_path / "o" / "scenario.toml").read_text()
    assert main(["export", "czml", *SKY_ARGS, "--sky", "night", "--out", str(tmp_path / "c")]) == 0


BAD = [
    (["--sky", "day-night", "--date", "yesterday"], "date = 'yesterday' is not an ISO 8601 date-time"),
    (["--sky", "weather", "--date", "2060-01-01"], "date = '2060-01-01T00:00:00+00:00' is not allowed; the Sun's "
                                                    "position"),
    (["--sky", "foggy"], "sky"),
    (["--sky", "weather", "--date", "2026-01-01", "--stations", "NYC,XQ:95:10"], "lat"),
]


@pytest.mark.parametrize("args, text", BAD, ids=[" ".join(a) for a, _ in BAD])
@pytest.mark.parametrize("command", [["export", "traces"], ["animate", "--frames", "3", "--hours", "0.1"]])
def test_bad_sky_input_is_one_line_exit_2(command, args, text, tmp_path, capsys):
    out = tmp_path / "o"
    assert main([*command, *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("qcsnet: error: ") and text in err, err
    assert not out.exists() or not [p for p in out.iterdir() if not p.name.startswith(".qcsnet")]


def test_the_skys_arrays_are_held_to_the_memory_budget(tmp_path, capsys):
    """The sky's backgrounds and their judgement add arrays beside the rates: refused in one
    line before any is allocated when they pass the budget (the paper's sky needs less)."""
    argv = ["--max-memory", "48MiB", "export", "traces", "--days", "1", "--out", str(tmp_path / "o")]
    assert main([*argv, "--sky", "day-night"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "the link samples under the day-night sky" in err, err
    assert main(argv) == 0
