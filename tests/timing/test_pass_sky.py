"""``qcsnet pass`` under a sky (qcsnet.timing.pass_sky): the Sun in the pass's own frames against
pvlib, each window's backgrounds against the network level's, the network run's clouds, and
the pass search judged at the sky's background."""

import datetime as dt
import json
from dataclasses import replace

import numpy as np
import pytest

from qcsnet.cli import main
from qcsnet.links import BackgroundCutoff
from qcsnet.network.sky import link_backgrounds
from qcsnet.network.traces import time_grid_s
from qcsnet.scenario import load_scenario
from qcsnet.scenario.runner import pass_link, pass_sky, run_pass_scenario, scenario_rc_hz
from qcsnet.timing.pass_level import find_pass

ISS = ("1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927",
       "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537")


def _link(sky, date=None, tle=None, extra=None):
    cfg = load_scenario(None, {"sky": {"model": sky, **(extra or {})}})
    link, epoch, name = pass_link(cfg, None, None, tle, date)
    return cfg, replace(link, sky=pass_sky(cfg, name, epoch)), epoch


def test_tle_pass_sun_matches_pvlib_spa_within_0_05_deg():
    """A TLE pass (WGS-84 station, TEME frame by GMST): the Sun's elevation at the station from the
    pass's inertial frame against pvlib's NREL SPA (geometric, no refraction) over a day."""
    pvlib = pytest.importorskip("pvlib")
    pd = pytest.importorskip("pandas")
    cfg, link, epoch = _link("day-night", "2026-06-21T00:00:00Z", ISS)
    t = np.arange(0.0, 86_400.0, 1_800.0)
    ours = link.sky.sun_elevation_deg(link, t)
    station = cfg.build_stations()[0]
    times = pd.DatetimeIndex([epoch + dt.timedelta(seconds=float(s)) for s in t])
    spa = pvlib.solarposition.get_solarposition(times, station.lat_deg, station.lon_deg, method="nrel_numpy")
    assert np.max(np.abs(ours - (90.0 - spa["zenith"].to_numpy()))) < 0.05


def test_circular_pass_backgrounds_equal_the_network_levels():
    """The scenario's circular orbits: each time's backgrounds at both receivers of satellite 0 and
    the first station equal the network level's link_backgrounds on its grid (float32 there)."""
    for sky in ("night", "day-night"):
        cfg, link, _ = _link(sky, "2026-03-20T06:00:00Z")
        t = time_grid_s(86_400.0, 600.0)
        hw = cfg.build_link()
        up, down, _ = link_backgrounds(sky, "2026-03-20T06:00:00Z", next(iter(cfg.build_constellations().values())),
                                       cfg.build_stations(), hw.hardware, t, cfg.acquisition.dark_hz)
        ours_up, ours_down = link.backgrounds_hz(t)
        np.testing.assert_allclose(ours_up, up[0, 0], rtol=2e-5)
        np.testing.assert_allclose(ours_down, down[0, 0], rtol=2e-5)
        if sky == "day-night":  # the day's light is many times the night's over the day
            assert ours_down.max() > 1e3 * ours_down.min()


def test_weather_pass_is_clear_where_the_network_run_is():
    """Under weather the pass's clouds are the network run's first seed (every station's series on the
    scenario's grid): the pass found lies in clear sky, and the day-night sky's pass (the same
    backgrounds without clouds), when earlier, lies wholly under cloud."""
    from qcsnet.scenario.runner import _sky_options

    extra = {"clear_fraction": 0.5, "cloud_spell_h": 6.0, "seed": 3}
    cfg, link, _ = _link("weather", extra=extra)
    t = time_grid_s(cfg.days * 86400.0, cfg.step_s)
    cloudy = _sky_options(cfg)["clouds"].cloudy(cfg.build_stations(), t, None)[0]
    rule = BackgroundCutoff.from_table(scenario_rc_hz(cfg)[0], cfg.acquisition.dark_hz)
    aos, los = find_pass(link, 0.0, 86_400.0, rule, background_up_hz=cfg.acquisition.dark_hz)
    step = cfg.step_s
    assert not cloudy[int(aos // step):int(np.ceil(los / step))].any()
    clear_link = replace(link, sky=replace(link.sky, model="day-night", cloud_time_s=None, cloudy=None))
    dn_aos, dn_los = find_pass(clear_link, 0.0, 86_400.0, rule, background_up_hz=cfg.acquisition.dark_hz)
    assert dn_aos <= aos + 0.02
    if dn_aos < aos - 600.0:  # an earlier pass lost to the clouds: cloudy from its first to its last sample
        assert cloudy[int(dn_aos // step):int(np.ceil(dn_los / step))].all()


def test_daytime_pass_is_judged_at_its_background():
    """Under day-night with the paper's receivers a link is judged at the brighter receiver's
    background: at the pass's windows the uplink rate exceeds R_c there, and the pass found is not
    earlier than the paper sky's (daylight only removes time)."""
    cfg, link, _ = _link("day-night", "2026-06-01T12:00:00Z")
    rc = scenario_rc_hz(cfg)[0]
    rule = BackgroundCutoff.from_table(rc, cfg.acquisition.dark_hz)
    aos, los = find_pass(link, 0.0, 86_400.0, rule, background_up_hz=cfg.acquisition.dark_hz)
    t = np.linspace(aos + 0.05, los - 0.05, 50)
    up, _ = link.rates_hz(t)
    assert np.all(up > rule.rc_at(link.judged_background_hz(t)))
    paper_aos, _ = find_pass(replace(link, sky=None), 0.0, 86_400.0, rc)
    assert aos >= paper_aos - 0.02


def test_pass_windows_carry_the_backgrounds(tmp_path):
    """The simulated windows see the sky: a night pass's windows report the Sun at -90 deg (the night
    sky darkens the whole run) and backgrounds just above the dark counts, and every window succeeds."""
    cfg = load_scenario(None, {"sky": {"model": "night"}})
    result, _ = run_pass_scenario(cfg, max_windows=4, workers=1)
    w = result.windows
    dark = cfg.acquisition.dark_hz
    assert np.all(w["sun_elevation_deg"] == -90.0)
    assert np.all((w["background_up_hz"] > dark) & (w["background_up_hz"] < dark + 100.0))
    assert np.all((w["background_down_hz"] > dark) & (w["background_down_hz"] < dark + 1000.0))
    s = result.summary()
    assert s["sky"] == "night" and s["success_rate"] == 1.0
    assert "sky" not in run_pass_scenario(load_scenario(None), max_windows=2, workers=1)[0].summary()


def test_pass_cli_sky_end_to_end(tmp_path, capsys):
    code = main(["pass", "--sky", "day-night", "--date", "2026-01-01T14:00:00Z", "--max-windows", "2", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    s = json.loads(out)
    assert s["sky"] == "day-night" and s["background_down_hz"] > s["background_up_hz"] > 1000.0
    assert -18.0 < s["sun_elevation_min_deg"] < 0.0  # the pass found is in twilight, the day's light too bright
    code = main(["pass", "--sky", "cloudy", "--max-windows", "2"])
    err = capsys.readouterr().err
    assert code == 2 and "cloudy" in err and len(err.strip().splitlines()) == 1
