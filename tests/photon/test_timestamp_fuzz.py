"""Fuzzed timestamp files: every file gives a correct result or one InputError line, never
another exception; and reading stays bounded in memory on multi-GB (sparse) files.

Seeded generator (reproducible): random bytes, truncations and bit flips of the real
sample files in ../shared (when present) and of files written here, each read as the
format its name says and as every other format.
"""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from qcsnet.errors import InputError
from qcsnet.photon.timestamp_files import FORMATS, read_timestamps, write_a0, write_a1, write_a2

TIMESTAMPS = Path(__file__).resolve().parents[2].parent / "shared" / "reference" / "timestamps"
SAMPLES = ("timestamp7_c14_rollover.Aa0f.ts", "timestamp7_c14_rollover.Aa1fX.ts",
           "timestamp7_c14_rollover.Aa2f.ts", "timestamp7_c1234.Aa1.ts")
SUFFIX = {"a0": ".Aa0.ts", "a1": ".Aa1.ts", "a2": ".Aa2.ts", "npy": ".npy", "csv": ".csv"}


def _read(path, fmt):
    """("ok", t, p) or ("error", message); any other exception fails the test."""
    try:
        t, p = read_timestamps(path, fmt)
    except InputError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg, msg
        return ("error", msg)
    assert t.dtype == np.int64 and p.dtype == np.uint8 and t.shape == p.shape and t.ndim == 1
    assert not (t[1:] < t[:-1]).any()  # sorted, compared exactly
    assert ((p >= 1) & (p <= 15)).all()
    return ("ok", t, p)


def _written(tmp, rng, k):
    """A valid file of each format with known events: {fmt: (path, t_ps)}."""
    n = int(rng.integers(1, 60))
    units = np.sort(rng.integers(0, 2**40, n)).astype(np.int64)
    t = (units * 125) // 32  # on the 1/256 ns grid, so a tagger file round-trips exactly
    out = {}
    for fmt, write in (("a0", write_a0), ("a1", write_a1), ("a2", write_a2)):
        path = tmp / f"w{k}{SUFFIX[fmt]}"
        write(path, t, channel=int(rng.integers(1, 5)))
        out[fmt] = (path, t)
    np.save(tmp / f"w{k}.npy", t)
    out["npy"] = (tmp / f"w{k}.npy", t)
    (tmp / f"w{k}.csv").write_text("".join(f"{v},{int(rng.integers(1, 5))}\n" for v in t))
    out["csv"] = (tmp / f"w{k}.csv", t)
    return out


def _mutants(data: bytes, rng, n_trunc=3, n_flip=3):
    for _ in range(n_trunc):
        yield "trunc", data[:int(rng.integers(0, max(len(data), 1)))]
    for _ in range(n_flip):
        b = bytearray(data)
        for _ in range(int(rng.integers(1, 4))):
            if b:
                i = int(rng.integers(0, len(b)))
                b[i] ^= 1 << int(rng.integers(0, 8))
        yield "flip", bytes(b)


@pytest.mark.filterwarnings("ignore:timestamp file")  # a1 word order warnings of flipped files
def test_fuzzed_files(tmp_path, timestamp_dir_or_none):
    rng = np.random.default_rng(20240612)
    outcomes = {"ok": 0, "error": 0}
    files = 0

    def check(path, fmt, expect=None):
        nonlocal files
        files += 1
        r = _read(path, fmt)
        outcomes[r[0]] += 1
        if expect is not None:
            assert r[0] == "ok" and np.array_equal(r[1], expect), (path, fmt, r[:1])
        return r

    # 1. valid files written here: exact round trip as their format; as any other format
    #    either refused or (never silently) decoded into sorted events
    for k in range(12):
        for fmt, (path, t) in _written(tmp_path, rng, k).items():
            check(path, fmt, t)
            for other in FORMATS:
                if other != fmt:
                    check(path, other)
            # 2. truncations and bit flips of them
            for kind, data in _mutants(path.read_bytes(), rng):
                mpath = tmp_path / f"m{files}{SUFFIX[fmt]}"
                mpath.write_bytes(data)
                r = check(mpath, fmt)
                if kind == "trunc" and r[0] == "ok" and fmt in ("a0", "a1", "a2"):
                    # a cut tagger file decodes to whole events of the original only
                    assert np.isin(r[1], t).all() and r[1].size <= t.size
    # 3. random bytes, as every format
    for k in range(40):
        size = int(rng.choice([0, 1, 7, 8, 16, 17, 64, 1000, 4096]))
        alphabet = rng.choice(["bytes", "hex", "csv"])
        if alphabet == "bytes":
            data = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
        elif alphabet == "hex":
            data = bytes(rng.choice(list(b"0123456789abcdef\n\n-x"), size).astype(np.uint8))
        else:
            data = bytes(rng.choice(list(b"0123456789,\n-+. #e"), size).astype(np.uint8))
        for fmt in FORMATS:
            path = tmp_path / f"r{k}{SUFFIX[fmt]}"
            path.write_bytes(data)
            check(path, fmt)
    # 4. the real sample files: truncations and bit flips, as their own and other formats
    if timestamp_dir_or_none is not None:
        for name in SAMPLES:
            src = timestamp_dir_or_none / name
            fmt = "a" + name.split(".Aa")[1][0]
            full = check(src, fmt)
            assert full[0] == "ok"
            for other in FORMATS:
                check(src, other)
            for kind, data in _mutants(src.read_bytes(), rng, 8, 8):
                mpath = tmp_path / f"s{files}{SUFFIX[fmt]}"
                mpath.write_bytes(data)
                r = check(mpath, fmt)
                if kind == "trunc" and r[0] == "ok":
                    assert np.isin(r[1], full[1]).all()
    assert files >= 300, files
    print(json.dumps({"files": files, **outcomes}))


@pytest.fixture
def timestamp_dir_or_none():
    """../shared/reference/timestamps, or None when absent (those cases are then skipped)."""
    return TIMESTAMPS if TIMESTAMPS.is_dir() else None


def test_memory_bounded_on_large_files(tmp_path):
    """A 4 GiB sparse a1 file and ~40 MB text files read in a few chunks' memory."""
    script = textwrap.dedent("""
        import json, resource, sys, time
        import numpy as np
        from pathlib import Path
        from qcsnet.errors import InputError
        from qcsnet.photon.timestamp_files import read_timestamps, write_a1
        d = Path(sys.argv[1])
        t0 = np.arange(1000, dtype=np.int64) * 1_000_000
        write_a1(d / "part.Aa1.ts", t0, channel=2)
        part = (d / "part.Aa1.ts").read_bytes()
        with open(d / "big.Aa1.ts", "wb") as fh:  # 4 GiB, data at four places, holes between
            for k in range(4):
                fh.seek(k * 2**30)
                fh.write(part)
            fh.truncate(4 * 2**30)
        (d / "dummies.Aa2.ts").write_bytes(b"edae1bd74ce88f31\\n" * 2_400_000)  # 41 MB, all rollover dummies
        (d / "dummies.Aa0.ts").write_bytes(b"4ce88f31\\nedae1bd7\\n" * 1_200_000)
        (d / "ch2.csv").write_bytes(b"123456789012,2\\n" * 2_400_000)  # 36 MB, all on channel 2
        with open(d / "hole.csv", "wb") as fh:  # 2 GiB: 120 kB of csv, then a hole (NUL bytes)
            fh.write(b"1,1\\n" * 30_000)
            fh.truncate(2 * 2**30)
        read_timestamps(d / "part.Aa1.ts")  # warm up: imports and first allocations
        out = {"base_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
        t, p = read_timestamps(d / "big.Aa1.ts")
        out["a1"] = [int(t.size), bool(np.array_equal(t[::4], t0)), int(np.unique(p)[0])]
        out["a2"] = int(read_timestamps(d / "dummies.Aa2.ts")[0].size)
        out["a0"] = int(read_timestamps(d / "dummies.Aa0.ts")[0].size)
        out["csv"] = int(read_timestamps(d / "ch2.csv", channel=1)[0].size)
        try:
            read_timestamps(d / "hole.csv")
        except InputError as exc:
            out["hole"] = str(exc)
        out["maxrss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(json.dumps(out))
    """)
    r = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["a1"] == [4000, True, 2]
    assert out["a2"] == out["a0"] == out["csv"] == 0
    assert "not text" in out["hole"] and "line 30001" in out["hole"]
    # the files total 6 GiB; reading them adds a few 1-4 MiB chunks' worth of temporaries
    assert out["maxrss_mib"] - out["base_mib"] < 100, out
