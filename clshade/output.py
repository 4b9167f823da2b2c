"""Writing output files whole or not at all: a temporary file in the same folder, then rename.

``check_output(path)`` refuses, before any work is done, what could not be written: a format
clshade cannot write, a folder, a missing or read-only folder. ``write_atomic`` then writes:
- a regular file (or a new name): through a temporary file beside it, renamed over it;
- a symbolic link: its target is written (the same way), the link stays;
- a device, FIFO or other non-regular file: written through directly, never replaced (as
  root, replacing ``/dev/null`` would destroy it).
"""

from __future__ import annotations

import glob
import os
import stat
import tempfile
from pathlib import Path

import numpy as np

from . import png
from .errors import SceneError

IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".ppm": "PPM", ".bmp": "BMP",
                 ".tif": "TIFF", ".tiff": "TIFF", ".exr": "OPENEXR"}       # EXR: through OpenImageIO
WITHOUT_ALPHA = {"JPEG", "PPM"}


def _special(path: Path) -> bool:
    """An existing file that is neither regular nor a directory (a device, a FIFO, a socket)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def check_output(path: str, image: bool = True) -> None:
    """Refuse (SceneError, exit status 2) an output that cannot be written, before rendering."""
    p = Path(path)
    if image and not _special(p) and p.suffix.lower() not in IMAGE_FORMATS:
        raise SceneError(str(path), "", "", f"clshade writes {', '.join(sorted(IMAGE_FORMATS))} images, "
                                            f"not {p.suffix or 'a name without an extension'}")
    if p.is_dir():
        raise SceneError(str(path), "", "", "is a folder, not a file")
    target = Path(os.path.realpath(p))
    folder = target.parent
    if not _special(target):
        if not folder.is_dir():
            raise SceneError(str(path), "", "", f"the folder {folder} does not exist")
        if not os.access(folder, os.W_OK):
            raise SceneError(str(path), "", "", f"the folder {folder} is not writable")


def write_atomic(path: str, write):
    """Write whole or not at all (see the module's docstring for links and devices)."""
    target = Path(os.path.realpath(path))                # a link's target, not the link
    if _special(target):
        write(str(target))                               # a device or FIFO: through it
        return
    _beside(target, write)


def replace_whole(path, write) -> None:
    """Write one of clshade's own cache files whole or not at all: ``write(tmp)`` fills a
    temporary beside ``path``, renamed over whatever stands at the name (a link, a FIFO or a
    device there is replaced, never followed or written through). Raises OSError."""
    _beside(Path(path), write)


def _beside(target: Path, write) -> None:
    """write(tmp) into a temporary file beside ``target``, then renamed over it; the temporary
    is removed if anything fails."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(target), suffix=target.suffix, dir=target.parent)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())     # mkstemp makes 0600; give the usual permissions
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def remove_orphans(path: str) -> int:
    """Remove the temporaries write_atomic left for ``path`` in a process that was killed (SIGKILL
    runs no clean-up); call only when no writer of ``path`` can still be running. How many."""
    target = Path(os.path.realpath(path))
    removed = 0
    for tmp in target.parent.glob(f"{glob.escape(_temp_prefix(target))}*{glob.escape(target.suffix)}"):
        try:
            tmp.unlink()
            removed += 1
        except OSError:
            pass
    return removed


TEMP_RANDOM = 8              # the characters mkstemp adds
NAME_MAX = 255               # bytes in a file name, on every common file system


def _temp_prefix(target: Path) -> str:
    """".NAME." for NAME's temporary file, NAME shortened (whole characters) where the
    temporary's name would pass the file system's limit: a legal 255-byte output keeps a
    legal temporary beside it."""
    room = NAME_MAX - 2 - TEMP_RANDOM - len(os.fsencode(target.suffix))
    name = target.name
    while len(os.fsencode(name)) > room:
        name = name[:-1]
    return f".{name}."


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


PNG_COMPRESSION = 1        # zlib's level: 1 writes a 1080p frame in a sixth of the time of Pillow's 6 (bench_frames.py)


def save_image(path: str, image: np.ndarray, png_compression: int = PNG_COMPRESSION):
    """An (H, W, 4) uint8 image; formats without alpha get RGB."""
    from PIL import Image
    fmt = image_format(path)
    pixels = image[..., :3] if fmt in WITHOUT_ALPHA else image
    if fmt == "PNG" and png.handles(pixels):
        data = png.encode(pixels, int(png_compression))        # before the file is opened: whole or nothing
        write_atomic(path, lambda tmp: Path(tmp).write_bytes(data))
        return
    options = {"compress_level": int(png_compression)} if fmt == "PNG" else {}
    write_atomic(path, lambda tmp: Image.fromarray(np.ascontiguousarray(pixels)).save(tmp, format=fmt, **options))


def image_format(path) -> str:
    """PIL's format for the name's extension (a device or FIFO without one gets PNG)."""
    return IMAGE_FORMATS.get(Path(path).suffix.lower(), "PNG")
