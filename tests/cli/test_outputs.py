"""What the commands leave in --out: exactly one run's set (a rerun leaves no other run's
files, a crash mid-write leaves the previous set), file names that never collide, and a
scenario.toml that is valid TOML whatever the station names."""

import subprocess
import sys
import textwrap
import tomllib

import pytest
import xarray as xr

from qcsnet.cli import main
from qcsnet.output.files import read_manifest

NET = ["network", "--stations", "NYC,LA", "--days", "0.05", "--step-s", "120", "--tau-s", "100", "--rc", "200"]


def names(folder):
    return sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))


class TestNetworkOut:
    def test_a_rerun_leaves_no_other_altitude_and_keeps_foreign_files(self, tmp_path, capsys):
        (tmp_path / "notes.md").write_text("mine")
        assert main([*NET, "--altitude-km", "400", "--out", str(tmp_path)]) == 0
        assert "traces_400km.nc" in names(tmp_path)
        assert main([*NET, "--altitude-km", "500", "--out", str(tmp_path)]) == 0
        assert names(tmp_path) == ["figures.csv", "figures.nc", "notes.md", "scenario.toml", "traces_500km.csv",
                                   "traces_500km.nc"]
        assert tomllib.loads((tmp_path / "scenario.toml").read_text())["altitude_km"] == [500.0]
        assert read_manifest(tmp_path)["command"] == "network"

    def test_close_altitudes_get_their_own_files(self, tmp_path, capsys):
        assert main([*NET, "--altitude-km", "500.0001,500.0002", "--out", str(tmp_path)]) == 0
        a, b = (xr.load_dataset(tmp_path / f"traces_{h}km.nc") for h in ("500.0001", "500.0002"))
        assert names(tmp_path) == ["figures.csv", "figures.nc", "scenario.toml", "traces_500.0001km.csv",
                                   "traces_500.0001km.nc", "traces_500.0002km.csv", "traces_500.0002km.nc"]
        assert a.attrs != b.attrs or not a.identical(b)  # two runs, not one written twice

    def test_a_crash_mid_write_leaves_the_previous_set_and_a_rerun_replaces_it(self, tmp_path, capsys):
        out = tmp_path / "o"
        assert main([*NET, "--altitude-km", "600", "--out", str(out)]) == 0
        before = {n: (out / n).read_bytes() for n in names(out)}
        crash = textwrap.dedent("""
            import os, sys
            import qcsnet.cli.network as network
            real, calls = network.write_netcdf, []
            def dying(ds, path):  # the process dies after writing the second netCDF file
                real(ds, path)
                calls.append(path)
                if len(calls) == 2:
                    os._exit(9)
            network.write_netcdf = dying
            from qcsnet.cli import main
            sys.exit(main(sys.argv[1:]))
        """)
        args = [a if a != "0.05" else "0.1" for a in NET] + ["--altitude-km", "600", "--out", str(out)]
        assert subprocess.run([sys.executable, "-c", crash, *args], capture_output=True).returncode == 9
        assert {n: (out / n).read_bytes() for n in names(out)} == before  # the old set, whole
        assert main(args) == 0
        assert tomllib.loads((out / "scenario.toml").read_text())["days"] == 0.1
        nc = xr.load_dataset(out / "traces_600km.nc")
        csv_lines = (out / "traces_600km.csv").read_text().count("\n") - 1
        assert csv_lines == nc.to_dataframe().shape[0] and nc.sizes["time"] > 40  # .nc and .csv of one run
        assert not list(out.glob(".qcsnet-staging-*"))

    def test_station_names_with_quotes_and_unicode_give_valid_toml(self, tmp_path, capsys):
        scenario = tmp_path / "s.toml"
        scenario.write_text('stations = ["NYC", { name = "Q\\"uote \U0001F600 Zürich", lat_deg = 47.4, '
                            'lon_deg = 8.5 }]\ndays = 0.05\nstep_s = 120.0\ntau_s = [100.0]\nrc = [200.0]\n')
        assert main(["network", str(scenario), "--out", str(tmp_path / "o")]) == 0
        written = tomllib.loads((tmp_path / "o" / "scenario.toml").read_text(encoding="utf-8"))
        assert written["stations"][1]["name"] == 'Q"uote \U0001F600 Zürich'
        assert main(["network", str(tmp_path / "o" / "scenario.toml"), "--print-config"]) == 0

    @pytest.mark.parametrize("name", ["A\nB", 'Q"x', "back\\slash", "del\x7f", "nul\x00", "tab\t", "\U0001F600",
                                      "\u2028", "é"])
    def test_toml_strings_round_trip(self, name):
        from qcsnet.scenario.files import _toml_string

        assert tomllib.loads(f"k = {_toml_string(name)}")["k"] == name


def test_timing_figures_are_named_by_an_encoded_station_name(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    scenario.write_text('stations = ["NYC", { name = "Zürich Ost", lat_deg = 35.0, lon_deg = -100.0 }]\n'
                        "days = 0.2\n")
    assert main(["timing", str(scenario), "--out", str(tmp_path / "o")]) == 0
    assert names(tmp_path / "o") == ["time_error_Z%C3%BCrich%20Ost.png", "timing.nc"]
