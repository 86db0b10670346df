"""Sweep worker processes die with their parent (SIGKILL, SIGTERM, Ctrl-C), release the
caller's stdout, and the killed sweep resumes to the same sweep.nc as an uninterrupted one;
--workers is capped at the CPUs; any number of workers gives the same Dataset."""

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import xarray as xr

from qcsnet.cli import main
from qcsnet.errors import InputError
from qcsnet.sweep import open_executor, parse_sweep, run_sweep
from qcsnet.sweep.executors import MAX_WORKERS_PER_CPU, check_workers, usable_cpus

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc to find the workers")

# 12 points of ~0.2 s each: long enough to kill a sweep while its workers are busy
SWEEP = ('[base]\nstations = ["NYC", "LA", "ATL"]\ndays = 4.0\nstep_s = 10.0\ntau_s = [300.0]\nrc = [200.0]\n'
         "[grid]\naltitude_km = [400.0, 500.0, 600.0, 700.0]\nsats_per_orbit = [3, 4, 5]\n")


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    f = tmp_path_factory.mktemp("sweep") / "s.toml"
    f.write_text(SWEEP)
    return f


@pytest.fixture(scope="module")
def uninterrupted(sweep_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("fresh")
    assert main(["sweep", str(sweep_file), "--out", str(out), "--no-plot"]) == 0
    return xr.load_dataset(out / "sweep.nc")


def _state(pid):
    """The process's state letter, or None when it is gone (a zombie counts as gone)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    state = stat.rsplit(")", 1)[1].split()[0]
    return None if state in "ZX" else state


def _descendants(pid):
    kids = {}
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                fields = (p / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            kids.setdefault(int(fields[1]), []).append(int(p.name))
    out, todo = [], [pid]
    while todo:
        for c in kids.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _start(sweep_file, out):
    cmd = [sys.executable, "-m", "qcsnet", "sweep", str(sweep_file), "--executor", "processes", "--workers", "2",
           "--out", str(out), "--no-plot", "--json"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    eof = threading.Event()
    captured = {}

    def drain(name, stream):
        captured[name] = stream.read()
        if name == "stdout":
            eof.set()

    for name in ("stdout", "stderr"):
        threading.Thread(target=drain, args=(name, getattr(proc, name)), daemon=True).start()
    deadline = time.monotonic() + 60
    workers = []
    while time.monotonic() < deadline and proc.poll() is None:
        done = len(list((out / "points").glob("*.json"))) if (out / "points").is_dir() else 0
        workers = [p for p in _descendants(proc.pid) if _state(p)]
        if done >= 2 and len(workers) >= 2:
            break
        time.sleep(0.02)
    assert proc.poll() is None and len(workers) >= 2, "the sweep ended or never started its workers"
    return proc, workers, eof, captured


def _assert_all_gone(workers, eof, within_s=5.0):
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline and any(_state(p) for p in workers):
        time.sleep(0.05)
    assert not [p for p in workers if _state(p)], "workers outlived their parent"
    assert eof.wait(max(0.1, deadline - time.monotonic())), "the sweep's stdout is still held open"


def _resume_and_compare(sweep_file, out, uninterrupted):
    first = {p.name: p.stat().st_mtime_ns for p in (out / "points").glob("*.json")}
    assert 2 <= len(first) < 12 and not (out / "sweep.nc").exists()
    r = subprocess.run([sys.executable, "-m", "qcsnet", "sweep", str(sweep_file), "--out", str(out), "--no-plot"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    after = {p.name: p.stat().st_mtime_ns for p in (out / "points").glob("*.json")}
    assert len(after) == 12 and all(after[k] == v for k, v in first.items())  # nothing recomputed
    xr.testing.assert_identical(xr.load_dataset(out / "sweep.nc"), uninterrupted)
    assert not list(out.glob(".qcsnet-staging-*")) and not list(out.glob(".*.tmp"))


class TestWorkersDieWithTheSweep:
    def test_sigkill_of_the_parent(self, sweep_file, tmp_path, uninterrupted):
        proc, workers, eof, _ = _start(sweep_file, tmp_path)
        os.kill(proc.pid, signal.SIGKILL)
        assert proc.wait(10) == -signal.SIGKILL
        _assert_all_gone(workers, eof)
        _resume_and_compare(sweep_file, tmp_path, uninterrupted)

    def test_sigterm_of_the_parent(self, sweep_file, tmp_path, uninterrupted):
        proc, workers, eof, captured = _start(sweep_file, tmp_path)
        os.kill(proc.pid, signal.SIGTERM)
        assert proc.wait(10) == 128 + signal.SIGTERM
        _assert_all_gone(workers, eof)
        time.sleep(0.2)
        err = captured.get("stderr", b"").decode()
        assert "qcsnet: terminated (SIGTERM); finished results are saved" in err and "Traceback" not in err
        _resume_and_compare(sweep_file, tmp_path, uninterrupted)

    def test_ctrl_c_to_the_process_group(self, sweep_file, tmp_path, uninterrupted):
        proc, workers, eof, captured = _start(sweep_file, tmp_path)
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal sends: parent and workers alike
        assert proc.wait(10) == 130
        _assert_all_gone(workers, eof)
        time.sleep(0.2)
        err = captured.get("stderr", b"").decode()
        assert "qcsnet: interrupted; finished results are saved" in err and "Traceback" not in err
        _resume_and_compare(sweep_file, tmp_path, uninterrupted)


class TestWorkers:
    def test_workers_above_the_cpus_are_capped_unless_forced(self, capsys):
        cpus = usable_cpus()
        assert check_workers(None) is None and check_workers(cpus) == cpus
        assert check_workers(cpus + 38) == cpus
        assert f"workers = {cpus + 38} is more than the {cpus} CPUs; using {cpus}" in capsys.readouterr().err
        assert check_workers(cpus + 1, force=True) == cpus + 1
        with pytest.raises(InputError, match=f"at most {MAX_WORKERS_PER_CPU * cpus}"):
            check_workers(MAX_WORKERS_PER_CPU * cpus + 1, force=True)
        for bad in (0, -2, 1.5, True, "2"):
            with pytest.raises(InputError, match="is not allowed; it must be an integer from 1"):
                check_workers(bad)

    def test_the_cli_warns_in_one_line_and_runs_on_the_cpus(self, tmp_path, capsys):
        f = tmp_path / "s.toml"
        f.write_text('[base]\nstations = ["NYC", "LA"]\ndays = 0.2\nstep_s = 60.0\ntau_s = [300.0]\nrc = [200.0]\n'
                     "[grid]\naltitude_km = [500.0, 600.0]\n")
        args = ["sweep", str(f), "--executor", "processes", "--out", str(tmp_path / "o"), "--no-plot", "--json"]
        assert main(args + ["--workers", "40"]) == 0
        err = capsys.readouterr().err
        assert [line for line in err.splitlines() if "warning" in line] == [
            f"qcsnet: warning: workers = 40 is more than the {usable_cpus()} CPUs; using {usable_cpus()} "
            "(give --force-workers to start 40)"]

    def test_any_number_of_workers_gives_the_same_dataset(self):
        spec = parse_sweep({"base": {"stations": ["NYC", "LA", "ATL"], "days": 0.5, "step_s": 30.0,
                                     "tau_s": [300.0], "rc": [200.0]},
                            "grid": {"altitude_km": [500.0, 800.0], "sats_per_orbit": [2, 3, 4]}}, "w")
        serial = run_sweep(spec)
        for n in (1, 2, 3):
            with open_executor("processes", n, force_workers=True) as ex:
                xr.testing.assert_identical(serial, run_sweep(spec, ex))
