"""Result files: atomic writes, and each run's ``--out`` folder as one unit.

**One run's set.** Every command that writes into ``--out DIR`` does so through
:func:`output_set`::

    with output_set(out, "network") as staged:
        write_netcdf(ds, staged / "figures.nc")      # written into a staging folder
        atomic_write_text(staged / "figures.csv", ...)
    # here DIR holds exactly this run's files

The files go into a hidden staging folder *inside* DIR (``.qcsnet-staging-XXXXXXXX``),
so each later rename is on one file system and atomic. When the block ends without an
error, the staged files are flushed to disk and a manifest listing them is written last
into the staging folder: that write is the moment the new set becomes current. The files
are then renamed into DIR, every file the previous run's manifest listed and this run did
not write is removed, and the manifest replaces ``DIR/.qcsnet-manifest.json``. So
rerunning ``network --altitude-km 500`` after a 400 km run leaves no ``traces_400km.*``.

- An error or a kill *before* the manifest is written leaves the previous set untouched
  (the next run deletes the half-written staging folder).
- A kill *after* it (during the renames, a few milliseconds) is finished by the next run
  that opens DIR (roll forward: the staged manifest says exactly what to move and
  remove), so a mix of old and new files never outlives the next run.
- Temporary files of killed atomic writes (``.NAME.XXXXXXXX.tmp``), probe files and
  abandoned staging folders are removed on the next run.
- Files qcsnet did not write (no manifest lists them) are never touched, except files
  matching a command's own output patterns in a folder written before manifests existed
  (``replaces``).
- A lock (``DIR/.qcsnet.lock``, ``flock``; released by the kernel when the process dies)
  refuses a second run into the same folder while one is running.

Why a manifest rather than a temporary sibling folder renamed into place: ``--out`` may
be a folder that holds other things (``--out .``, a project's results folder), which a
folder swap would move aside or delete, and it needs write access to the parent; and a
sweep reads and extends ``DIR/points/`` (its resume cache) while it runs, which must
survive an interrupted run. The manifest keeps the user's files and the cache (``keep``)
where they are and still makes the set change in one step.

**File names.** :func:`number_label` and :func:`file_label` turn numbers and free text
(station names) into file-name parts that never collide (distinct values give distinct
names; a name is never a path), and :func:`check_unique` refuses names that only differ
in case (one file on macOS and Windows).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import re
import secrets
import shutil
import tempfile
from datetime import UTC, datetime
from pathlib import Path

from qcsnet.errors import InputError

MANIFEST = ".qcsnet-manifest.json"  # the current set of DIR
LOCK = ".qcsnet.lock"
STAGING_PREFIX = ".qcsnet-staging-"
READY = ".manifest.json"  # inside a staging folder, written last: the staged set is complete
_TMP = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")  # mkstemp names of atomic_write_bytes / write_netcdf
_PROBE = re.compile(r"^\.qcsnet-probe-[a-z0-9_]{8}$")  # ensure_dir's probe
_HELD_LOCKS: set[int] = set()  # lock fds of this process (a forked worker closes its copies)


def ensure_dir(path) -> Path:
    """Create ``path`` (and parents); a one-line error if it cannot be written."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=p, prefix=".qcsnet-probe-", delete=True)
        probe.close()
    except OSError as exc:
        raise InputError(f"out = {str(p)!r} cannot be written: {exc.strerror or exc}") from None
    return p


def _ordinary_file_mode(path) -> None:
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)  # mkstemp makes it 0600; results are ordinary files


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and os.replace."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        _ordinary_file_mode(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def write_netcdf(ds, path) -> None:
    """Save an xarray Dataset to netCDF-4 (h5netcdf engine), atomically."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="h5netcdf")
        _ordinary_file_mode(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


# --- one run's set ------------------------------------------------------------------------


@contextlib.contextmanager
def output_set(out, command: str, *, keep=(), replaces=()):
    """Write one run's files into ``out`` as a unit (module docstring); yields the staging folder.

    Parameters
    ----------
    out : path
        The ``--out`` folder (created if missing).
    command : str
        The command writing it (recorded in the manifest).
    keep : sequence of str
        Names in ``out`` this run uses in place (a sweep's ``points/`` cache): not staged,
        not removed, and listed so that a later run of another command removes them.
    replaces : sequence of str
        Glob patterns of this command's outputs; in a folder without a manifest (written
        by an older qcsnet) files matching them count as the previous run's.

    Files written under the yielded folder become ``out``'s set when the block ends
    without an exception; on an exception (or a kill) the previous set stays as it was.
    """
    folder = ensure_dir(out)
    lock = _lock(folder)
    try:
        recover(folder)
        staging = folder / f"{STAGING_PREFIX}{secrets.token_hex(4)}"
        staging.mkdir()
        try:
            yield staging
            _commit(folder, staging, command, list(keep), list(replaces))
        except BaseException:
            if not (staging / READY).is_file():  # the new set never became current: drop it
                shutil.rmtree(staging, ignore_errors=True)
            raise  # (interrupted while moving a complete set in: the next run finishes the move)
    finally:
        _unlock(lock)


def recover(folder) -> None:
    """Finish or discard what a killed run left in ``folder``: a complete staged set is moved
    into place, an incomplete one deleted, and temporary and probe files removed (also in
    the folders a manifest keeps, e.g. ``points/``)."""
    folder = Path(folder)
    for d in sorted(folder.glob(f"{STAGING_PREFIX}*")):
        if not d.is_dir():
            continue
        if (d / READY).is_file():
            try:
                _apply(folder, d)
                continue
            except (OSError, ValueError):  # a damaged staged manifest: the set never became current
                pass
        shutil.rmtree(d, ignore_errors=True)
    current = _read_manifest(folder / MANIFEST)
    for d in [folder] + [folder / k for k in current.get("keep", []) if (folder / k).is_dir()]:
        for p in d.iterdir():
            if (_TMP.match(p.name) or _PROBE.match(p.name)) and p.is_file():
                p.unlink(missing_ok=True)


def read_manifest(out) -> dict:
    """The manifest of ``out``'s current set (``{}`` when there is none): command, files, keep."""
    return _read_manifest(Path(out) / MANIFEST)


def _read_manifest(path) -> dict:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict) or not isinstance(data.get("files"), list):
        return {}
    for k in ("files", "keep"):  # only names: a damaged manifest must not stop the next run
        data[k] = [n for n in data.get(k, []) if isinstance(n, str)] if isinstance(data.get(k), list) else []
    return data


def _commit(folder: Path, staging: Path, command: str, keep: list, replaces: list) -> None:
    files = sorted(p.relative_to(staging).as_posix() for p in staging.rglob("*") if p.is_file())
    overlap = sorted(set(files) & set(keep))
    if overlap:
        raise InputError(f"output {overlap[0]!r} is both written and kept in place")
    for f in files:  # on disk before the manifest says the set is complete
        _fsync_file(staging / f)
    manifest = {"format": 1, "command": command, "files": files, "keep": keep, "replaces": replaces,
                "written_utc": datetime.now(UTC).isoformat(timespec="seconds")}
    _fsync_dir(staging)
    atomic_write_text(staging / READY, json.dumps(manifest, indent=1) + "\n")
    _fsync_dir(staging)
    _apply(folder, staging)


def _apply(folder: Path, staging: Path) -> None:
    """Move a complete staged set into ``folder`` and remove the previous set's other files.
    Idempotent: a run killed half-way through is finished by calling it again."""
    new = json.loads((staging / READY).read_text())
    files, keep = list(new["files"]), list(new.get("keep", []))
    for f in files:
        src = staging / f
        if src.is_file():  # not yet moved
            (folder / f).parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, folder / f)
    old = _read_manifest(folder / MANIFEST)
    stale = set(old.get("files", [])) | set(old.get("keep", []))
    if not old:  # written by an older qcsnet: its files are those that look like this command's
        stale |= {p.name for pattern in new.get("replaces", []) for p in folder.glob(pattern) if p.is_file()}
    for name in sorted(stale - set(files) - set(keep)):
        if not _inside(name):
            continue
        p = folder / name
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        elif p.is_file() or p.is_symlink():
            p.unlink(missing_ok=True)
    os.replace(staging / READY, folder / MANIFEST)
    shutil.rmtree(staging, ignore_errors=True)
    _fsync_dir(folder)


def _inside(name) -> bool:
    """A manifest's name stays inside its folder and off qcsnet's own files (a damaged or
    hand-edited manifest cannot delete anything else)."""
    if not isinstance(name, str) or not name:
        return False
    p = Path(name)
    return not p.is_absolute() and ".." not in p.parts and not p.parts[0].startswith(".qcsnet")


def _fsync_file(path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def _fsync_dir(path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # Windows cannot open a folder; its renames are durable enough
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _lock(folder: Path):
    """An exclusive lock on ``folder`` (None where the system has no flock)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover  (Windows: no lock; runs into one folder must not overlap)
        return None
    fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise InputError(f"out = {str(folder)!r} is being written by another qcsnet run; wait for it to "
                         "finish or give another --out") from None
    except OSError:  # a file system without locks (some network mounts): go on unlocked
        os.close(fd)
        return None
    _HELD_LOCKS.add(fd)
    return fd


def _unlock(fd) -> None:
    if fd is not None:
        _HELD_LOCKS.discard(fd)
        os.close(fd)  # closing the last descriptor releases the flock


def close_inherited_locks() -> None:
    """In a forked worker: close this process's copies of the parent's folder locks."""
    for fd in list(_HELD_LOCKS):
        with contextlib.suppress(OSError):
            os.close(fd)
    _HELD_LOCKS.clear()


# --- file names ---------------------------------------------------------------------------

_SAFE = re.compile(r"[A-Za-z0-9_.+-]")


def number_label(v: float) -> str:
    """A number as a file-name part: ``500`` for 500.0, ``500.0001`` for 500.0001 (the shortest
    text that reads back as the same float, so distinct values never share a name)."""
    v = float(v)
    short = f"{v:g}"
    return short if float(short) == v else repr(v)


def file_label(text: str) -> str:
    """Free text (a station name) as a file-name part: letters, digits and ``_.+-`` kept,
    everything else (``/``, spaces, ``%``, newlines, non-ASCII) as ``%XX`` of its UTF-8
    bytes, so distinct names stay distinct and a name never becomes a path."""
    out = []
    for ch in str(text):
        if _SAFE.fullmatch(ch):
            out.append(ch)
        else:
            out.extend(f"%{b:02X}" for b in ch.encode("utf-8", "surrogatepass"))
    label = "".join(out)
    return label if label.strip(".") else label.replace(".", "%2E")  # never "." or ".."


def check_unique(names, what: str = "output files") -> None:
    """Refuse file names that coincide, also where only their case differs (one file on
    case-insensitive systems)."""
    seen = {}
    for n in names:
        k = str(n).casefold()
        if k in seen:
            raise InputError(f"{what}: {seen[k]!r} and {n!r} would be the same file; rename one so that the "
                             "names differ in more than letter case")
        seen[k] = n


def rows_to_csv(rows: list[dict], columns=None) -> str:
    """CSV text of a list of dicts; non-finite numbers as ``inf``/``nan``."""
    columns = list(columns or (rows[0].keys() if rows else []))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in columns])
    return buf.getvalue()


def _cell(v):
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf"
        return f"{v:.6g}"
    return v


def json_number(v):
    """A float for JSON, ``None`` where it is not finite (JSON has no inf)."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v
