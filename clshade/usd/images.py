"""Images that materials read, through USD's asset resolver, from regular files or package
members only, with bounds on their size; decoded once per process (``--frames`` renders every
frame from the same decoded images and mip chains)."""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import threading
import warnings
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np
from pxr import Ar

from .. import cachedir
from ..output import replace_whole
from ..scene.textures import mip_chain, srgb_decode
from ..scene import limits
from .reader import Reader

MAX_TEXTURE_BYTES = 512 << 20                     # larger files are not read
MAX_TEXTURE_PIXELS = 1 << 28                      # nor images of more pixels (decompression bombs)
CACHE_BYTES = 2 << 30                             # decoded images and mip chains kept at most

_cache: OrderedDict = OrderedDict()               # key -> (value, bytes), least recently used first


_LOCK = threading.Lock()                          # the cache's bookkeeping, from LevelBuilder's threads


def _cached(key, make, nbytes):
    """make(), kept under ``key`` while the cache holds at most CACHE_BYTES (by ``nbytes``)."""
    with _LOCK:
        if key in _cache:
            _cache.move_to_end(key)
            return _cache[key][0]
    value = make()
    with _LOCK:
        _cache[key] = (value, nbytes(value))
        while len(_cache) > 1 and sum(size for _, size in _cache.values()) > CACHE_BYTES:
            _cache.popitem(last=False)
    return value


def _stamp(path: str):
    """What identifies the file's contents: its (package's) modification time and size."""
    file = path.split("[", 1)[0] if path.endswith("]") else path
    try:
        st = os.stat(file)
        return st.st_mtime_ns, st.st_size
    except OSError:
        return None


def read_image(rd: Reader, prim, path: str, name: str):
    """(RGBA uint8 (H, W, 4) with the first row at the top, whether `auto` decodes it: an
    8-bit RGB(A) image) of the image at a resolved path, or None with a warning."""
    head = image_header(rd, prim, path, name)
    if head is None:
        return None
    return _read(rd, prim, path, name, lambda: (_decoded(path), head.eight_bit_rgb))


class ImageHeader(NamedTuple):
    width: int
    height: int
    eight_bit_rgb: bool              # 8-bit RGB(A): what `auto` decodes from sRGB


def image_header(rd: Reader, prim, path: str, name: str) -> ImageHeader | None:
    """The image's size and kind from its header (the pixels are not decoded: a mean whose
    histogram is kept needs no more), its texels charged to the load's memory budget; None with
    a warning where it cannot be read or would pass the budget."""
    failed = _failed(rd)
    if path:
        rd.__dict__.setdefault("images", set()).add(path.split("[")[0])   # a package member: the package
    if (path, name) in failed:
        return None
    is_member = path.endswith("]")                                   # a .usdz package member
    if not path:
        rd.warn("textures not found (their fallback used)", prim, name)
    elif not is_member and (not os.path.isfile(path) or os.path.getsize(path) > MAX_TEXTURE_BYTES):
        rd.warn("textures that are not regular files of at most 512 MB (their fallback used)", prim, path)
    else:
        budget = rd.__dict__.setdefault("texture_bytes", [0])          # what this load's images will take
        return _read(rd, prim, path, name, lambda: _kept_header(path, budget))
    failed.add((path, name))
    return None


def _read(rd: Reader, prim, path: str, name: str, read):
    """read(), or None with the warning that says why it failed (once: the image is then failed)."""
    try:
        return read()
    except OverBudget as e:
        rd.warn("textures beyond the memory budget (their fallback used; CLSHADE_MEMORY_GB)", prim, f"{name}: {e}")
    except Exception as e:  # noqa: BLE001  any unreadable image falls back, with a warning
        rd.warn("textures that cannot be read (their fallback used)", prim, f"{name}: {str(e)[:80]}")
    _failed(rd).add((path, name))
    return None


def _failed(rd: Reader) -> set:
    """The load's images that failed, (path, name) each: each is said once per load."""
    return rd.__dict__.setdefault("failed_images", set())


class OverBudget(OSError):
    """An image whose texels would pass the memory budget (scene/limits.py) with those before it."""


def _file_bytes(path: str) -> bytes:
    data = Ar.GetResolver().OpenAsset(Ar.ResolvedPath(path))
    if data is None or data.GetSize() > MAX_TEXTURE_BYTES:
        raise OSError("cannot be opened")
    return bytes(memoryview(data.GetBuffer())[:data.GetSize()])


_HEADERS: dict = {}                               # (path, stamp) -> ImageHeader: small, never evicted


def _kept_header(path: str, budget: list) -> ImageHeader:
    """The header, read (and its texels charged to ``budget``) once per process and file."""
    key = (path, _stamp(path))
    if key not in _HEADERS:
        _HEADERS[key] = _header(path, budget)
    return _HEADERS[key]


def _header(path: str, budget: list) -> ImageHeader:
    """The image's header, once its size fits the budget with the load's images before it; the
    digest of its bytes is noted (the disk cache's key)."""
    from PIL import Image
    blob = _file_bytes(path)
    _DIGESTS[path] = hashlib.blake2b(blob, digest_size=16).hexdigest()
    with warnings.catch_warnings():
        warnings.simplefilter("error", Image.DecompressionBombWarning)
        with Image.open(io.BytesIO(blob)) as im:
            if im.width * im.height > MAX_TEXTURE_PIXELS:
                raise OSError(f"{im.width}x{im.height} is too large")
            need, room = budget[0] + im.width * im.height * limits.BYTES_PER_TEXEL, limits.budget_bytes()
            if need > room:
                raise OverBudget(f"{im.width}x{im.height}: {need / limits.GIB:.3g} GiB with the images before it, "
                                 f"more than the {room / limits.GIB:.3g} GiB budget")
            budget[0] = need
            return ImageHeader(im.width, im.height, im.mode in ("RGB", "RGBA", "P", "PA", "CMYK", "YCbCr"))


def _decoded(path: str) -> np.ndarray:
    """The image's pixels, decoded once per process (while the cache holds them)."""
    return _cached(("pixels", path, _stamp(path)), lambda: _pixels(path), lambda v: v.nbytes)


def _pixels(path: str) -> np.ndarray:
    """The image decoded to RGBA uint8 (16-bit and integer grey scaled to 8 bits)."""
    from PIL import Image
    with warnings.catch_warnings():
        warnings.simplefilter("error", Image.DecompressionBombWarning)
        with Image.open(io.BytesIO(_file_bytes(path))) as im:
            if im.mode.startswith("I;16") or im.mode == "I":
                a = np.asarray(im, np.float64)
                a = np.rint(np.clip(a / (65535.0 if a.max(initial=0) > 255 else 255.0), 0, 1) * 255).astype(np.uint8)
                rgba = np.dstack([a, a, a, np.full_like(a, 255)])
            else:
                rgba = np.asarray(im.convert("RGBA"), np.uint8)
    return np.ascontiguousarray(rgba)


def decodes(color_space: str, eight_bit_rgb: bool) -> bool:
    """docs/spec.md §7: sRGB decodes, raw does not, auto decodes 8-bit RGB(A) images."""
    return color_space == "sRGB" or (color_space == "auto" and eight_bit_rgb)


def mip_levels(path: str, rgba8: np.ndarray, decode: bool) -> list:
    """The image's mip chain (textures.mip_chain: rows bottom first), built once per process and
    kept on disk, keyed by the image file's bytes (a 2048² chain takes 250-450 ms to build, 5 ms
    to read back)."""
    return _cached(_levels_key(path, decode), lambda: _disk_levels(path, rgba8, decode),
                   lambda levels: sum(x.nbytes for x in levels))


def _levels_key(path: str, decode: bool) -> tuple:
    return ("levels", path, _stamp(path), decode)


class LevelBuilder:
    """The images of a load's textures decoded and their mip chains built side by side in the
    background, a thread per core (Pillow's decoding and numpy's array work release the GIL),
    from when each textured material is met
    (``start``, materials.py) until the textures are assembled (``finish``, texture_slots.py):
    the chains of the first materials build while the later ones and the meshes are read. The
    OpenChessSet's 24 chains, cold, take 3.7 s in one thread. Nothing is said here: a chain that
    fails is built again, and fails, where mip_levels asks for it. As a context manager (the
    load), leaving cancels the chains not begun."""

    def __init__(self):
        self._pool: ThreadPoolExecutor | None = None
        self._started: set = set()

    def start(self, path: str, decode: bool) -> None:
        """Decode the image (read_image keeps it) and build its chain, on a thread."""
        key = _levels_key(path, decode)
        if key in self._started or key in _cache:           # (a range's later frames: every chain kept)
            return
        self._started.add(key)
        if self._pool is None:
            workers = min(os.cpu_count() or 1, 8)
            if workers < 2:
                return                                      # one core: each built where it is asked for
            self._pool = ThreadPoolExecutor(workers, thread_name_prefix="clshade-mips")
        self._pool.submit(_quietly_built, path, decode)

    def finish(self, cancel: bool = False) -> None:
        """Wait for the chains started (``cancel``: only for those begun)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=cancel)
            self._pool = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.finish(cancel=True)


def _quietly_built(path: str, decode: bool) -> None:
    with contextlib.suppress(Exception):            # said where the image is read (read_image)
        mip_levels(path, _decoded(path), decode)


_DIGESTS: dict = {}                                  # resolved path -> digest of the file's bytes
DISK_CACHE_BYTES = 2 << 30                           # the mip chains kept on disk at most


def _disk_levels(path: str, rgba8: np.ndarray, decode: bool) -> list:
    """Levels 1.. from clshade's cache folder (mips/DIGEST.D.npy, all levels' texels in one
    array), else built and written there (whole or not at all; oldest removed past
    DISK_CACHE_BYTES). Level 0 is the image itself."""
    base = rgba8[::-1]                               # a view: the texels are copied once, into the scene's buffer
    digest = _DIGESTS.get(path)
    file = cachedir.clshade_dir() / "mips" / f"{digest}.{int(decode)}.{base.shape[0]}x{base.shape[1]}.npy"
    shapes = [(h, w) for h, w in _level_shapes(*base.shape[:2])][1:]
    if digest is not None and file.is_file():
        try:
            flat = np.load(file, allow_pickle=False)
            if flat.dtype == np.uint8 and flat.size == sum(h * w * 4 for h, w in shapes):
                cuts = np.cumsum([0] + [h * w * 4 for h, w in shapes])
                return [base] + [flat[a:b].reshape(h, w, 4) for (a, b), (h, w) in zip(zip(cuts[:-1], cuts[1:]), shapes)]
        except (OSError, ValueError):
            pass                                     # damaged: built again and rewritten
    levels = [base] + mip_chain(base, decode)[1:]
    if digest is not None:
        _keep(file, np.concatenate([x.ravel() for x in levels[1:]]) if len(levels) > 1 else np.zeros(0, np.uint8))
    return levels


def _level_shapes(h: int, w: int) -> list:
    """(height, width) of each level, as mip_chain halves them (odd sizes round down)."""
    shapes = [(h, w)]
    while h > 1 or w > 1:
        h, w = max(1, h // 2), max(1, w // 2)
        shapes.append((h, w))
    return shapes


def _keep(file, array: np.ndarray) -> None:
    """``array`` as ``file`` in the mips folder (whole or not at all), the oldest files removed
    past DISK_CACHE_BYTES (not the temporaries, dot-named, that other processes are writing)."""
    try:
        replace_whole(file, lambda tmp: np.save(tmp, array, allow_pickle=False))
        kept = sorted((p for p in file.parent.glob("*.npy") if not p.name.startswith(".")),
                      key=lambda p: p.stat().st_mtime)
        total = sum(p.stat().st_size for p in kept)
        while kept and total > DISK_CACHE_BYTES:
            total -= kept[0].stat().st_size
            kept.pop(0).unlink()
    except OSError:
        pass                                         # a cache that cannot be written: built next time


def image_mean(rd: Reader, prim, path: str, name: str, color_space: str = "raw") -> np.ndarray | None:
    """Mean RGBA of the image, decoded as ``color_space`` says (alpha never), or None."""
    head = image_header(rd, prim, path, name)
    if head is None:
        return None
    eight = head.eight_bit_rgb
    hist = _read(rd, prim, path, name, lambda: _cached(("histogram", path, _stamp(path)),
                                                       lambda: _histogram(path, head),
                                                       lambda h: h.nbytes))
    if hist is None:
        return None
    codes = np.arange(256) / 255.0
    value = [srgb_decode(codes) if decodes(color_space, eight) and ch < 3 else codes for ch in range(4)]
    # the mean through each channel's histogram: one pass over the texels, no float copy
    return np.array([hist[ch] @ value[ch] for ch in range(4)]) / hist[0].sum()


def _histogram(path: str, head: ImageHeader) -> np.ndarray:
    """(4, 256) int64: how many texels have each code in each channel; kept on disk beside the
    mip chains (mips/DIGEST.hist.npy), keyed by the file's bytes: a kept one needs no decoding."""
    digest = _DIGESTS.get(path)
    file = cachedir.clshade_dir() / "mips" / f"{digest}.hist.npy"
    if digest is not None and file.is_file():
        try:
            hist = np.load(file, allow_pickle=False)
            if hist.shape == (4, 256) and hist.dtype == np.int64 and hist[0].sum() == head.width * head.height:
                return hist
        except (OSError, ValueError):
            pass
    return count_codes(_decoded(path), file if digest is not None else None)


def count_codes(rgba: np.ndarray, file=None) -> np.ndarray:
    """The (4, 256) histogram of an RGBA uint8 image, kept as ``file`` where one is named."""
    # two channels a count: the texels' (R, G) and (B, A) byte pairs as little-endian 16-bit
    # codes (low byte first), one bincount of 65536 each, summed over the other channel (a
    # bincount casts its input to 64-bit integers: two such casts of the image, not four)
    pairs = np.ascontiguousarray(rgba).view(np.dtype("<u2")).reshape(-1, 2)
    hist = np.empty((4, 256), np.int64)
    for k in range(2):
        joint = np.bincount(pairs[:, k], minlength=65536).reshape(256, 256)    # [high byte, low byte]
        hist[2 * k], hist[2 * k + 1] = joint.sum(axis=0), joint.sum(axis=1)
    if file is not None:
        _keep(file, hist)
    return hist


def environment(rd: Reader, prim, path: str, name: str, color_space: str = "auto") -> np.ndarray | None:
    """A dome's lat-long image as linear RGB floats (H, W, 3), or None with a warning: HDR and
    EXR files through OpenImageIO (the ``exr`` extra; their values are linear), others through
    Pillow, decoded as ``color_space`` says."""
    if path.lower().endswith((".hdr", ".exr")) and not path.endswith("]"):
        try:
            import OpenImageIO as oiio
        except ImportError:
            rd.warn("dome textures in HDR or EXR without OpenImageIO (pip install 'clshade[exr]'; "
                    "the dome's colour used)", prim, path)
            return None
        inp = oiio.ImageInput.open(path)
        if inp is None:
            rd.warn("textures that cannot be read (their fallback used)", prim, f"{name}: {oiio.geterror()[:80]}")
            return None
        try:
            pixels = np.asarray(inp.read_image("float"), np.float64)
        finally:
            inp.close()
        rgb = pixels[..., :3] if pixels.shape[-1] >= 3 else np.repeat(pixels[..., :1], 3, axis=-1)
        return np.nan_to_num(np.maximum(rgb, 0.0), posinf=0.0)
    img = read_image(rd, prim, path, name)
    if img is None:
        return None
    rgba, eight = img
    rgb = rgba[..., :3] / 255.0
    return srgb_decode(rgb) if decodes(color_space, eight) else rgb
