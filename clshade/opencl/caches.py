"""Where clshade, PoCL and pyopencl keep their caches, and what keeps a cache from failing a run.

A cache is an optimisation, never a point of failure. Three caches serve a render: clshade's
own (the probe's answers), PoCL's kernel cache (each program's bitcode and compiled work-group
functions, ``POCL_CACHE_DIR``) and pytools' sqlite file of pyopencl's kernel invokers. Before
the OpenCL platform starts (``choose()``, from devices.all_devices):

- **Locations** are only ever under a real home: ``$CLSHADE_CACHE_DIR``, else
  ``$XDG_CACHE_HOME/clshade`` (an absolute path), else ``$HOME/.cache/clshade`` ($HOME an
  existing absolute folder). PoCL's cache is ``$POCL_CACHE_DIR``, else PoCL's own default
  (``pocl/kcache`` in the same cache home). Where PoCL's cannot take new builds (no real home,
  not a folder, read-only, under ``cachedir.MIN_FREE_BYTES`` free), or clshade's cannot be read, this
  run caches in a temporary folder, removed at exit, with one warning. clshade's own folder is
  used read-only where it must be (the probe's answers are read; new ones are not kept).
- **pytools' sqlite files** that are not sqlite databases (garbage, truncated) are removed.
- **PoCL's entries** that clshade recorded after a good run (the manifest: each file's size
  and modification time) and that have changed since (flipped bits, garbage, truncation, an
  emptied file) are removed before PoCL can load them, so it builds them again: a damaged
  shared object would take the process down (SIGSEGV) when PoCL loads it. What a run leaves
  in PoCL's cache is recorded at exit (``note_good_run``).

Programs.program (programs.py) covers the rest: a build that fails is built again past every
cache before the device is declared unable.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import os
import shutil
import sqlite3
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from ..cachedir import clshade_dir, home_cache, unusable, usable
from ..output import replace_whole

MANIFEST = "pocl_manifest.json"
SQLITE_MAGIC = b"SQLite format 3\x00"

try:
    import fcntl
except ImportError:               # pragma: no cover
    fcntl = None


@dataclass(frozen=True)
class Caches:
    clshade: Path                 # clshade's folder when PoCL's was chosen: the manifest
    pocl: Path                    # PoCL's kernel cache (POCL_CACHE_DIR)
    temporary: bool               # PoCL's is this run's own, removed at exit


_STARTED = time.time()            # entries PoCL touched since were used by this process
_CHOSEN: list = []                # the one Caches of this process (PoCL reads its folder once)
_GOOD_RUN: list = []


def choose() -> Caches:
    """PoCL's cache for this process, chosen once before the platform starts (see the module's
    docstring): POCL_CACHE_DIR is set to it, and XDG_CACHE_HOME to a usable folder where the
    home's is not (pytools' invoker cache and platformdirs follow it)."""
    if _CHOSEN:
        return _CHOSEN[0]
    home = home_cache()
    if home is None or unusable(home):                     # pytools and platformdirs write there
        os.environ["XDG_CACHE_HOME"] = str(usable(home, "home"))
    pocl_env = os.environ.get("POCL_CACHE_DIR", "")
    wanted = Path(pocl_env) if pocl_env else (home / "pocl" / "kcache" if home else None)
    pocl = usable(wanted, "PoCL kernel")
    os.environ["POCL_CACHE_DIR"] = str(pocl)
    chosen = Caches(clshade=clshade_dir(), pocl=pocl, temporary=pocl != wanted)
    _CHOSEN.append(chosen)
    _clean_sqlite(Path(os.environ.get("XDG_CACHE_HOME") or home) / "pytools")
    if not chosen.temporary:
        _verify_pocl(chosen)
    return chosen


# ------------------------------------------------------------------------------------------------
# pytools' sqlite files
# ------------------------------------------------------------------------------------------------

def _clean_sqlite(folder: Path) -> None:
    """Remove pytools' cache files that are not whole sqlite databases (garbage or truncated:
    pytools would raise sqlite3.DatabaseError in the middle of a render)."""
    for f in folder.glob("pdict-*.sqlite") if folder.is_dir() else ():
        try:
            with open(f, "rb") as fh:
                head = fh.read(len(SQLITE_MAGIC))
            bad = bool(head) and head != SQLITE_MAGIC          # empty: pytools makes it anew
            if not bad and head:
                with contextlib.closing(sqlite3.connect(f"file:{f}?mode=ro", uri=True, timeout=1)) as db:
                    bad = db.execute("pragma quick_check").fetchone()[0] != "ok"
        except (OSError, sqlite3.Error):
            bad = True
        if bad:
            with contextlib.suppress(OSError):
                f.unlink()


# ------------------------------------------------------------------------------------------------
# PoCL's entries, checked against what a good run left
# ------------------------------------------------------------------------------------------------

def _signature(entry: Path) -> dict:
    """{file: [size, mtime_ns]} of an entry's files (PoCL rewrites last_accessed on every use)."""
    out = {}
    for root, _, files in os.walk(entry):
        for name in files:
            if name == "last_accessed" or name.startswith("."):
                continue
            p = Path(root) / name
            with contextlib.suppress(OSError):
                st = p.stat()
                out[str(p.relative_to(entry))] = [st.st_size, st.st_mtime_ns]
    return out


@contextlib.contextmanager
def _manifest(caches: Caches):
    """The manifest {entry: signature}, locked against other processes; written back whole."""
    path = caches.clshade / MANIFEST
    try:
        lock = open(caches.clshade / f".{MANIFEST}.lock", "a")
    except OSError:
        yield {}
        return
    with lock:
        if fcntl is not None:
            fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            data = json.loads(path.read_text()) if path.is_file() and path.stat().st_size < (64 << 20) else {}
            entries = data.get(str(caches.pocl), {}) if isinstance(data, dict) else {}
            entries = entries if isinstance(entries, dict) else {}
        except (OSError, ValueError):
            data, entries = {}, {}
        before = json.dumps(entries, sort_keys=True)
        yield entries
        if json.dumps(entries, sort_keys=True) != before:
            data = {k: v for k, v in (data if isinstance(data, dict) else {}).items() if Path(k).is_dir()}
            data[str(caches.pocl)] = entries
            with contextlib.suppress(OSError):
                replace_whole(path, lambda tmp: Path(tmp).write_text(json.dumps(data)))


def _verify_pocl(caches: Caches) -> int:
    """Remove the recorded entries whose files changed since; how many. One stat per recorded
    file (about 10 microseconds each; 6000 files, a heavy test machine's, take 70 ms)."""
    removed = 0
    with _manifest(caches) as entries:
        for rel, recorded in list(entries.items()):
            entry = os.path.join(caches.pocl, rel)
            if not isinstance(recorded, dict):
                entries.pop(rel)
                continue
            for f, sig in recorded.items():
                try:
                    st = os.stat(os.path.join(entry, f))
                    same = [st.st_size, st.st_mtime_ns] == sig
                except OSError:
                    same = False
                if not same:
                    shutil.rmtree(entry, ignore_errors=True)
                    entries.pop(rel)
                    removed += 1
                    break
    return removed


def note_good_run() -> None:
    """A frame rendered: record PoCL's entries at exit (what they hold now is what works)."""
    if not _GOOD_RUN and _CHOSEN and not _CHOSEN[0].temporary and os.environ.get("CLSHADE_RECORD_POCL") != "0":
        _GOOD_RUN.append(True)
        atexit.register(record_pocl, _CHOSEN[0])


def interrupted() -> None:
    """A signal ends the run: what PoCL was writing may be cut short, so nothing is recorded."""
    _GOOD_RUN.append(False)


def record_pocl(caches: Caches) -> int:
    """Record the signature of each PoCL entry that this process used (PoCL touches an entry's
    last_accessed on use) or that is not recorded yet; how many entries are recorded."""
    if not caches.pocl.is_dir() or False in _GOOD_RUN:
        return 0
    with _manifest(caches) as entries:
        for sub in os.scandir(caches.pocl):
            if not sub.is_dir() or sub.name.startswith("."):
                continue
            for entry in os.scandir(sub.path):
                rel = f"{sub.name}/{entry.name}"
                if entry.name.startswith(".") or not entry.is_dir():
                    continue
                try:
                    used = os.stat(os.path.join(entry.path, "last_accessed")).st_mtime >= _STARTED
                except OSError:
                    used = True
                if used or rel not in entries:
                    entries[rel] = _signature(Path(entry.path))
        return len(entries)


def keep_builds(child_cache: Path, dest: Path | None = None) -> int:
    """Copy each program of a passing child's PoCL cache (``XX/HASH/``: the bitcode and each
    kernel's compiled work-group function) into the user's PoCL cache where it is not there yet,
    whole or not at all (copied beside, then renamed). Returns how many programs joined."""
    dest, joined = dest or choose().pocl, 0
    for entry in sorted(child_cache.glob("*/*")):
        target = dest / entry.parent.name / entry.name
        if not entry.is_dir() or target.exists():
            continue
        staging = target.with_name(f".{entry.name}.{os.getpid()}.{threading.get_ident()}")
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copytree(entry, staging)
            os.rename(staging, target)
            joined += 1
        except OSError:            # no room, read-only, or another process put it there first
            shutil.rmtree(staging, ignore_errors=True)
    return joined
