"""One run's set in an --out folder (qcsnet.output.files.output_set): a rerun removes the
previous run's other files, a crash before the commit leaves the previous set, a crash
during it is finished by the next run, stale temporary files are cleaned; and file-name
labels that never collide."""

import json
import os
import random
import subprocess
import sys
import textwrap

import pytest

from qcsnet.errors import InputError
from qcsnet.output import files
from qcsnet.output.files import (
    MANIFEST,
    STAGING_PREFIX,
    atomic_write_text,
    check_unique,
    file_label,
    number_label,
    output_set,
    read_manifest,
    recover,
)


def write_set(out, names, command="cmd", text="x", **kw):
    with output_set(out, command, **kw) as staged:
        for n in names:
            atomic_write_text(staged / n, f"{text} {n}")


def visible(out):
    return sorted(p.name for p in out.iterdir() if not p.name.startswith(".qcsnet"))


class TestOneRunsSet:
    def test_rerun_removes_the_previous_runs_other_files_and_keeps_foreign_ones(self, tmp_path):
        (tmp_path / "notes.txt").write_text("mine")
        write_set(tmp_path, ["scenario.toml", "traces_400km.nc", "traces_400km.csv"], text="old")
        write_set(tmp_path, ["scenario.toml", "traces_500km.nc", "traces_500km.csv"], text="new")
        assert visible(tmp_path) == ["notes.txt", "scenario.toml", "traces_500km.csv", "traces_500km.nc"]
        assert (tmp_path / "scenario.toml").read_text() == "new scenario.toml"
        assert (tmp_path / "notes.txt").read_text() == "mine"
        assert read_manifest(tmp_path)["files"] == ["scenario.toml", "traces_500km.csv", "traces_500km.nc"]
        assert not list(tmp_path.glob(f"{STAGING_PREFIX}*"))

    def test_an_error_while_writing_leaves_the_previous_set(self, tmp_path):
        write_set(tmp_path, ["a.nc", "a.csv"], text="old")
        with pytest.raises(RuntimeError), output_set(tmp_path, "cmd") as staged:
            atomic_write_text(staged / "a.nc", "new")
            atomic_write_text(staged / "b.nc", "new")
            raise RuntimeError("disk on fire")
        assert visible(tmp_path) == ["a.csv", "a.nc"]
        assert (tmp_path / "a.nc").read_text() == "old a.nc"
        assert not list(tmp_path.glob(f"{STAGING_PREFIX}*"))

    def test_a_kill_mid_write_leaves_the_previous_set_and_the_next_run_cleans_up(self, tmp_path):
        write_set(tmp_path, ["a.nc", "a.csv"], text="old")
        (tmp_path / ".sweep.nc.abc12_xy.tmp").write_text("killed atomic write of an older qcsnet")
        (tmp_path / ".qcsnet-probe-zz9_8a7b").write_text("")
        script = textwrap.dedent(f"""
            import os
            from qcsnet.output.files import atomic_write_text, output_set
            with output_set({str(tmp_path)!r}, "cmd") as staged:
                atomic_write_text(staged / "a.nc", "new")
                os._exit(9)  # SIGKILL-like: no cleanup runs
        """)
        assert subprocess.run([sys.executable, "-c", script]).returncode == 9
        assert visible(tmp_path) == ["a.csv", "a.nc"] and (tmp_path / "a.nc").read_text() == "old a.nc"
        assert len(list(tmp_path.glob(f"{STAGING_PREFIX}*"))) == 1  # the killed run's staging folder
        write_set(tmp_path, ["b.nc"], text="next")
        assert visible(tmp_path) == ["b.nc"]
        assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == [".qcsnet-manifest.json",
                                                                                          ".qcsnet.lock"]

    def test_a_kill_during_the_commit_is_finished_by_the_next_run(self, tmp_path):
        write_set(tmp_path, ["a.nc", "a.csv", "old_only.csv"], text="old")
        script = textwrap.dedent(f"""
            import os
            from qcsnet.output import files
            real_apply, real_replace = files._apply, os.replace
            def dying_apply(folder, staging):
                calls = []
                def replace(src, dst):
                    calls.append(src)
                    if len(calls) == 2:
                        os._exit(9)  # killed after moving one file of the new set
                    real_replace(src, dst)
                files.os.replace = replace
                real_apply(folder, staging)
            files._apply = dying_apply
            with files.output_set({str(tmp_path)!r}, "cmd") as staged:
                for n in ("a.csv", "a.nc", "b.nc"):
                    files.atomic_write_text(staged / n, "new " + n)
        """)
        assert subprocess.run([sys.executable, "-c", script]).returncode == 9
        assert (tmp_path / "a.csv").read_text() == "new a.csv" and (tmp_path / "a.nc").read_text() == "old a.nc"
        recover(tmp_path)  # what the next run does first
        assert visible(tmp_path) == ["a.csv", "a.nc", "b.nc"]
        assert all((tmp_path / n).read_text() == f"new {n}" for n in visible(tmp_path))
        assert read_manifest(tmp_path)["files"] == ["a.csv", "a.nc", "b.nc"]
        assert not list(tmp_path.glob(f"{STAGING_PREFIX}*"))

    def test_ctrl_c_during_the_commit_leaves_the_complete_set_to_be_finished(self, tmp_path, monkeypatch):
        write_set(tmp_path, ["a.nc", "a.csv"], text="old")
        real_apply, real_replace = files._apply, os.replace

        def interrupted_apply(folder, staging):
            calls = []

            def replace(src, dst):
                calls.append(src)
                if len(calls) == 2:
                    raise KeyboardInterrupt
                real_replace(src, dst)

            monkeypatch.setattr(files.os, "replace", replace)
            try:
                real_apply(folder, staging)
            finally:
                monkeypatch.setattr(files.os, "replace", real_replace)

        monkeypatch.setattr(files, "_apply", interrupted_apply)
        with pytest.raises(KeyboardInterrupt):
            write_set(tmp_path, ["a.csv", "a.nc"], text="new")
        monkeypatch.setattr(files, "_apply", real_apply)
        assert len(list(tmp_path.glob(f"{STAGING_PREFIX}*"))) == 1  # kept: it holds the rest of the new set
        recover(tmp_path)
        assert [(tmp_path / n).read_text() for n in visible(tmp_path)] == ["new a.csv", "new a.nc"]
        write_set(tmp_path, ["c.nc"], text="next")
        assert visible(tmp_path) == ["c.nc"]
        assert not list(tmp_path.glob(f"{STAGING_PREFIX}*"))

    def test_kept_folders_stay_for_their_command_and_go_with_the_next(self, tmp_path):
        (tmp_path / "points").mkdir()
        (tmp_path / "points" / "p.json").write_text("{}")
        (tmp_path / "points" / ".p.json.abcdefgh.tmp").write_text("")
        write_set(tmp_path, ["sweep.nc"], "sweep", keep=("points",))
        write_set(tmp_path, ["sweep.nc"], "sweep", keep=("points",))
        assert (tmp_path / "points" / "p.json").is_file()
        assert not (tmp_path / "points" / ".p.json.abcdefgh.tmp").exists()
        write_set(tmp_path, ["figures.nc"], "network")
        assert visible(tmp_path) == ["figures.nc"]
        with pytest.raises(InputError, match="both written and kept"), \
                output_set(tmp_path, "sweep", keep=("x.nc",)) as staged:
            atomic_write_text(staged / "x.nc", "")

    def test_a_folder_from_before_manifests_loses_only_the_commands_patterns(self, tmp_path):
        for n in ("traces_400km.nc", "traces_400km.csv", "figures.nc", "mine.csv"):
            (tmp_path / n).write_text("legacy")
        write_set(tmp_path, ["figures.nc", "traces_500km.nc"], replaces=("traces_*km.nc", "traces_*km.csv"))
        assert visible(tmp_path) == ["figures.nc", "mine.csv", "traces_500km.nc"]

    def test_a_damaged_or_hostile_manifest_deletes_nothing_outside(self, tmp_path):
        out, victim = tmp_path / "out", tmp_path / "victim.txt"
        victim.write_text("keep me")
        out.mkdir()
        for text in ("not json", json.dumps({"files": 5}), json.dumps([1]),
                     json.dumps({"files": ["../victim.txt", str(victim), ".qcsnet.lock", 3, ["x"]], "keep": "points"})):
            (out / MANIFEST).write_text(text)
            write_set(out, ["a.nc"])
            assert victim.read_text() == "keep me" and visible(out) == ["a.nc"]

    def test_a_second_run_into_a_busy_folder_is_refused(self, tmp_path):
        with output_set(tmp_path, "cmd"):
            with pytest.raises(InputError, match="is being written by another qcsnet run"):
                write_set(tmp_path, ["a.nc"])
        write_set(tmp_path, ["a.nc"])  # released afterwards
        assert not files._HELD_LOCKS

    def test_unwritable_out_is_one_line(self, tmp_path):
        blocker = tmp_path / "file"
        blocker.write_text("")
        with pytest.raises(InputError, match="cannot be written"):
            write_set(blocker / "sub", ["a.nc"])


class TestFileLabels:
    def test_numbers_never_share_a_label(self):
        rng = random.Random(1)
        values = [500.0, 500.0001, 500.0002, 1e-300, 5e-324, 1e6, 1e300, 0.1 + 0.2, 0.3, 123456789.0, -1.5]
        values += [rng.uniform(100, 2000) for _ in range(2000)]
        values += [round(rng.uniform(100, 2000), 4) for _ in range(2000)]
        labels = {v: number_label(v) for v in values}
        assert len(set(labels.values())) == len(labels)
        assert all(float(lab) == v for v, lab in labels.items())
        assert number_label(500.0) == "500" and number_label(500.0001) == "500.0001"

    def test_names_never_share_a_label_nor_become_paths(self):
        names = ["A/B", "A%2FB", "A B", "A_B", "a/b", "..", ".", "", "x\ny", "日本", "\\", "NYC", "../../etc"]
        labels = [file_label(n) for n in names]
        assert len(set(labels)) == len(labels)
        for lab in labels:
            assert "/" not in lab and "\\" not in lab and lab not in (".", "..") and lab.isascii()
        assert file_label("NYC") == "NYC" and file_label("A/B") == "A%2FB"

    def test_names_differing_only_in_case_are_refused(self):
        check_unique(["a.png", "b.png"])
        with pytest.raises(InputError, match="'time_error_NYC.png' and 'time_error_nyc.png' would be the same"):
            check_unique(["time_error_NYC.png", "time_error_nyc.png"])


def test_result_files_are_ordinary_files(tmp_path):
    write_set(tmp_path, ["a.nc"])
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "a.nc").stat().st_mode & 0o777 == 0o666 & ~umask
