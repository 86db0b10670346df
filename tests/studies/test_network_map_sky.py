"""The animated map under every sky (``qcsnet animate --sky``): its link flags are the network
run's at the frames, the night shade's terminator is where pvlib puts the Sun on the horizon,
the subsolar point is under pvlib's Sun, cloudy stations are the first seed's, and the paper's
sky's map carries nothing new."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qcsnet.cli import main
from qcsnet.exports import prepare_export
from qcsnet.links import BackgroundCutoff
from qcsnet.network.link_budget import as_link_budget
from qcsnet.network.sky import link_backgrounds
from qcsnet.output.animation import draw_frame, new_map, night_alpha, night_grid
from qcsnet.scenario import load_scenario, run_scenario
from qcsnet.studies.network_map import network_map

START = "2026-03-20T10:00:00Z"
BASE = {"days": 0.25, "step_s": 30.0, "stations": ["NYC", "LA", "SEA", "ATL"], "rc": [200.0], "tau_s": [100.0]}
SKIES = {
    "night": {"model": "night"},
    "day-night": {"model": "day-night", "start_utc": START},
    "weather": {"model": "weather", "start_utc": START, "clear_fraction": 0.5, "cloud_spell_h": 1.0, "seed": 5},
}


def _cfg(model):
    return load_scenario(None, dict(BASE) | {"sky": SKIES[model]})


@pytest.fixture(scope="module", params=list(SKIES))
def case(request):
    cfg = _cfg(request.param)
    return request.param, cfg, network_map(cfg, frames=60)


def _pvlib_elevation(when, lat, lon):
    pvlib = pytest.importorskip("pvlib")
    return float(pvlib.solarposition.get_solarposition(pd.DatetimeIndex([when]), lat, lon)["elevation"].iloc[0])


def test_link_flags_are_the_network_traces_at_the_frames(case):
    """Each frame's links are the network run's kept traces judged by the network's rule (the
    sky's backgrounds, R_c at the brighter receiver's), and its pairs in sync the export's sync
    traces (which equal the network figures, tests/exports/test_sky_exports.py)."""
    model, cfg, ds = case
    (traces,) = run_scenario(cfg, keep_traces=True).traces.values()
    (constellation,) = cfg.build_constellations().values()
    dark = cfg.acquisition.dark_hz
    up, down, _ = link_backgrounds(model, cfg.sky.start_utc, constellation, cfg.build_stations(),
                                   as_link_budget(cfg.build_link()).hardware, traces["time"].values, dark)
    usable = BackgroundCutoff.from_table(ds.attrs["rc_ebits_s"], dark).usable(traces["uplink_hz"].values,
                                                                              np.maximum(up, down))
    index = ds["frame_index"].values
    assert usable[:, :, index].any()
    np.testing.assert_array_equal(ds["link"].values, usable[:, :, index].transpose(2, 0, 1))
    synced = prepare_export(cfg).synced(ds.attrs["rc_ebits_s"], ds.attrs["tau_s"])
    for k, (a, b) in enumerate(zip(ds["pair_a"].values, ds["pair_b"].values, strict=True)):
        np.testing.assert_array_equal(ds["in_sync"].values[:, k], synced[(a, b)][index])
    if model == "weather":
        cloudy = _sky_cloudy(cfg, traces["time"].values)
        np.testing.assert_array_equal(ds["cloudy"].values, cloudy[:, index].T)
        assert not ds["link"].values[np.broadcast_to(ds["cloudy"].values[:, None, :], ds["link"].shape)].any()


def _sky_cloudy(cfg, t):
    from qcsnet.network.clouds import CloudModel

    s = cfg.sky
    return CloudModel(s.clear_fraction, s.cloud_spell_h, s.cloud_correlation_km, s.seed).cloudy(
        cfg.build_stations(), t, s.start_utc)


def test_subsolar_point_is_under_pvlibs_sun(case):
    """pvlib puts the Sun within 0.3 deg of the zenith at each frame's subsolar point."""
    model, _, ds = case
    if model == "night":
        assert "sun_lat_deg" not in ds and ds.attrs["sky"] == "night"
        return
    t0 = pd.Timestamp(ds.attrs["epoch_utc"])
    for i in (0, 25, 59):
        when = t0 + pd.Timedelta(seconds=float(ds["frame_time_s"].values[i]))
        lat, lon = float(ds["sun_lat_deg"].values[i]), float(ds["sun_lon_deg"].values[i])
        assert _pvlib_elevation(when, lat, lon) == pytest.approx(90.0, abs=0.3)
    assert abs(float(ds["sun_lat_deg"].values[0])) < 0.5  # the March equinox: the Sun over the equator


def test_night_shade_terminator_is_pvlibs_horizon(case):
    """Along several parallels the shade starts where pvlib's Sun crosses the horizon (its
    geometric elevation within 0.3 deg of 0 at the shade's edge), and at points away from the
    terminator the map is shaded exactly where pvlib's Sun is below the horizon."""
    model, _, ds = case
    if model == "night":
        pytest.skip("no Sun under the night sky")
    t0 = pd.Timestamp(ds.attrs["epoch_utc"])
    lon = np.linspace(-180.0, 180.0, 36_001)
    rng = np.random.default_rng(1)
    for i in (0, 40):
        when = t0 + pd.Timedelta(seconds=float(ds["frame_time_s"].values[i]))
        slat, slon = float(ds["sun_lat_deg"].values[i]), float(ds["sun_lon_deg"].values[i])
        for lat in (-50.0, 0.0, 40.7, 60.0):
            shaded = night_alpha(slat, slon, lon, lat) > 0
            edges = np.flatnonzero(np.diff(shaded.astype(int)))
            assert len(edges) == 2
            for e in edges:
                assert _pvlib_elevation(when, lat, lon[e]) == pytest.approx(0.0, abs=0.3)
        for lat, x in zip(rng.uniform(-80, 80, 12), rng.uniform(-180, 180, 12), strict=True):
            el = _pvlib_elevation(when, lat, x)
            if abs(el) > 0.5:
                assert (night_alpha(slat, slon, x, lat) > 0) == (el < 0), (lat, x, el)


def test_the_drawn_frame_holds_the_shade_and_the_clouds(case):
    """The frame's night image is night_alpha on the shade's grid, and the grey rings sit on the
    stations under cloud."""
    model, _, ds = case
    fig, artists = new_map(ds, dpi=30)
    i = 30
    draw_frame(ds, artists, i)
    if model == "night":
        assert "night" not in artists and "clock" in artists
        return
    lon, lat = night_grid()
    expected = night_alpha(float(ds["sun_lat_deg"].values[i]), float(ds["sun_lon_deg"].values[i]), lon[None, :],
                           lat[:, None])
    np.testing.assert_array_equal(np.asarray(artists["night"].get_array())[..., 3], expected)
    assert 0.2 < (expected > 0).mean() < 0.8  # about half the Earth is in the night (twilight widens it)
    if model == "weather":
        cloudy = ds["cloudy"].values[i]
        x, y = artists["cloudy"].get_data()
        np.testing.assert_array_equal(x, ds["lon_deg"].values[cloudy])
        np.testing.assert_array_equal(y, ds["lat_deg"].values[cloudy])
    when = pd.Timestamp(ds.attrs["epoch_utc"]) + pd.Timedelta(seconds=float(ds["frame_time_s"].values[i]))
    assert artists["clock"].get_text().startswith(when.strftime("%Y-%m-%dT%H:%M UTC, sky "))


def test_the_papers_sky_map_has_no_sky():
    ds = network_map(load_scenario(None, dict(BASE)), frames=5)
    assert not {"sun_lat_deg", "sun_lon_deg", "sun_elevation_deg", "cloudy"} & set(ds.data_vars)
    assert "sky" not in ds.attrs and "epoch_utc" not in ds.attrs
    _, artists = new_map(ds, dpi=30)
    assert set(artists) == {"pairs", "links", "tails", "satellites", "title"}


def test_date_places_the_sun_over_start_utc():
    """--date overrides [sky] start_utc: the Sun and the labels follow it."""
    cfg = _cfg("day-night")
    ds = network_map(cfg, frames=5, date="2026-06-21T12:00:00Z")
    assert ds.attrs["epoch_utc"] == "2026-06-21T12:00:00Z"
    assert float(ds["sun_lat_deg"].values[0]) == pytest.approx(23.44, abs=0.05)  # the June solstice's declination
    assert network_map(cfg, frames=5).attrs["epoch_utc"] == START


def test_cli_animate_under_weather(tmp_path, capsys):
    out = tmp_path / "a"
    f = tmp_path / "s.toml"
    f.write_text('[sky]\nmodel = "weather"\nclear_fraction = 0.5\n')
    assert main(["animate", str(f), "--hours", "0.5", "--frames", "4", "--dpi", "30", "--stations", "NYC,LA",
                 "--date", "2026-06-21T12:00Z", "--out", str(out)]) == 0
    from PIL import Image

    assert Image.open(out / "animation.gif").n_frames == 4
    assert 'start_utc = "2026-06-21T12:00:00Z"' in (out / "scenario.toml").read_text()


@settings(max_examples=200, deadline=None)
@given(slat=st.floats(-23.5, 23.5), slon=st.floats(-180, 180), lat=st.floats(-90, 90), lon=st.floats(-180, 180))
def test_night_shade_is_the_far_hemisphere(slat, slon, lat, lon):
    """The shade covers exactly the points more than 90 deg of arc from the subsolar point (the
    unit vectors' dot product < 0), is never above NIGHT_ALPHA, and is at least half of it."""
    from qcsnet.output.animation import NIGHT_ALPHA

    def unit(la, lo):
        la, lo = np.radians(la), np.radians(lo)
        return np.array([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)])

    dot = float(unit(slat, slon) @ unit(lat, lon))
    a = float(night_alpha(slat, slon, lon, lat))
    if abs(dot) > 1e-9:
        assert (a > 0) == (dot < 0)
    assert a == 0 or NIGHT_ALPHA / 2 <= a <= NIGHT_ALPHA
