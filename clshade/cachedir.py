"""clshade's cache folder, and whether a folder can hold a cache: below every wing, since the
device wing keeps the probe's answers there and the USD wing the textures' mip chains.

Cache folders are only ever under a real home: ``$CLSHADE_CACHE_DIR``, else
``$XDG_CACHE_HOME/clshade`` (an absolute path), else ``$HOME/.cache/clshade`` ($HOME an existing
absolute folder). A folder that cannot be used is replaced, for this run, by a temporary one
(removed at exit), with one warning (docs/devices.md, Caches)."""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path

MIN_FREE_BYTES = 256 << 20        # a cache folder with less room would fail PoCL's builds half-way
_SUBSTITUTES: dict = {}           # a folder that cannot be used -> this run's temporary one


def unusable(path: Path, write: bool = True) -> str:
    """Why ``path`` cannot hold a cache ('' where it can): made if missing, read, and (``write``)
    written with room left. clshade's own folder is used read-only where it must (its writes
    are optional); PoCL's must take new builds."""
    if not path.is_absolute():
        return "not an absolute path"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        return "not a folder"
    except OSError as e:
        if not (path.is_dir() and not write):
            return e.strerror or str(e)
    if not path.is_dir():
        return "not a folder"
    if not os.access(path, os.R_OK | os.X_OK):
        return "not readable"
    if not write:
        return ""
    if not os.access(path, os.W_OK) or _read_only_mount(path):
        return "not writable"
    try:
        st = os.statvfs(path)
        free = st.f_bavail * st.f_frsize
    except OSError:
        return ""
    return f"only {free >> 20} MB free" if free < MIN_FREE_BYTES else ""


def _read_only_mount(path: Path) -> bool:
    """Whether ``path`` lies on a file system mounted read-only (os.access says yes to root)."""
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        return False


def home_cache() -> Path | None:
    """$XDG_CACHE_HOME where absolute, else $HOME/.cache where $HOME is an existing absolute
    folder, else None (HOME='' would put caches at /.cache)."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if xdg and os.path.isabs(xdg):
        return Path(xdg)
    home = os.environ.get("HOME", "")
    if home and os.path.isabs(home) and os.path.isdir(home):
        return Path(home) / ".cache"
    return None


def usable(path: Path | None, what: str, write: bool = True) -> Path:
    """``path``, or (one warning) a temporary folder of this run in its place."""
    if path is not None and str(path) in _SUBSTITUTES:
        return _SUBSTITUTES[str(path)]
    why = unusable(path, write) if path is not None else "there is no home folder: $HOME is not an existing absolute path"
    if not why:
        return path
    tmp = Path(tempfile.mkdtemp(prefix=f"clshade-{what}-"))
    atexit.register(shutil.rmtree, tmp, True)
    print(f"clshade: warning: the {what} cache {path or '~/.cache'} cannot be used ({why}); this run caches "
          "in a temporary folder (its first builds are slower)", file=sys.stderr)
    _SUBSTITUTES[str(path)] = tmp
    return tmp


def clshade_dir() -> Path:
    """$CLSHADE_CACHE_DIR, else <home cache>/clshade; a temporary folder where that cannot be used."""
    own = os.environ.get("CLSHADE_CACHE_DIR", "")
    home = home_cache()
    return usable(Path(own) if own else (home / "clshade" if home else None), "clshade", write=False)
