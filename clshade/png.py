"""A fast 8-bit PNG writer for rendered frames (RGB or RGBA, uint8).

Pillow's encoder tries every PNG row filter on every row and deflates in one thread; for a
1920x1080 RGBA frame at zlib level 1 that is about 100 ms, the largest part of a frame's wall
time in an animation. A rendered frame compresses as well with the one "sub" filter
(each byte less the byte one pixel to its left), which numpy applies to the whole image at
once, and deflate's output can be made of independently compressed pieces: each but the last
ends with a sync flush (a byte-aligned, non-final block), so the pieces, compressed in parallel
threads (zlib releases the GIL), concatenate into one valid zlib stream under one Adler-32, as
pigz does. Levels 1-3 deflate with ISA-L (python-isal: a 1080p frame in about 10 ms in one
thread, where zlib's level 1 takes about 38 ms, and a few percent smaller); level 0 (stored) and
4-9 (smaller files, slower) with zlib, as does every level where isal is not installed. Pieces
are deflated in ``CLSHADE_PNG_THREADS`` threads (default: one with ISA-L, whose 13 ms for a
1080p frame a second thread cuts by 2 ms and an animation's render would lose; with zlib the
cores, at most 8; a Dask worker gets its share of the cores). Every other format, bit depth and
channel count goes through Pillow.
"""

from __future__ import annotations

import os
import struct
import zlib
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .errors import environment_number

try:                                # ISA-L's deflate: the same stream as zlib's, 3-4x faster
    from isal import isal_zlib
except ImportError:                 # pragma: no cover  (a dependency; zlib does the same work slower)
    isal_zlib = None

SIGNATURE = b"\x89PNG\r\n\x1a\n"
COLOUR_TYPE = {3: 2, 4: 6}          # channels -> PNG colour type: truecolour, truecolour with alpha
PIECE_BYTES = 1 << 20               # rows are deflated in pieces of about this many bytes
_POOL = None


def handles(image: np.ndarray) -> bool:
    return image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] in COLOUR_TYPE and image.size > 0


def encode(image: np.ndarray, level: int = 1, threads: int | None = None) -> bytes:
    """The PNG file of an (H, W, 3 or 4) uint8 image at zlib ``level`` (0-9)."""
    h, w, c = image.shape
    rows = np.ascontiguousarray(image).reshape(h, w * c)
    filtered = np.empty((h, w * c + 1), np.uint8)
    filtered[:, 0] = 1                                      # filter type 1, "sub"
    filtered[:, 1:c + 1] = rows[:, :c]
    np.subtract(rows[:, c:], rows[:, :-c], out=filtered[:, c + 1:])   # modulo 256, as PNG defines it
    data = memoryview(filtered.reshape(-1))
    step = max(1, PIECE_BYTES // filtered.shape[1]) * filtered.shape[1]
    pieces = [data[i:i + step] for i in range(0, len(data), step)]
    last = len(pieces) - 1

    codec = deflater(level)

    def deflate(k):
        z = codec.compressobj(level, codec.DEFLATED, -15)   # raw deflate: the header is written once below
        return z.compress(pieces[k]) + z.flush(codec.Z_FINISH if k == last else codec.Z_SYNC_FLUSH)

    threads = (threads or environment_number("CLSHADE_PNG_THREADS", 0, integer=True, low=0, high=256)
               or (1 if codec is isal_zlib else min(os.cpu_count() or 1, 8)))
    if threads > 1 and len(pieces) > 1:
        compressed = b"".join(_pool(threads).map(deflate, range(len(pieces))))
    else:
        compressed = b"".join(deflate(k) for k in range(len(pieces)))
    stream = b"\x78\x01" + compressed + struct.pack(">I", (isal_zlib or zlib).adler32(data))   # zlib header, deflate, Adler-32
    header = struct.pack(">IIBBBBB", w, h, 8, COLOUR_TYPE[c], 0, 0, 0)
    return SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", stream) + _chunk(b"IEND", b"")


def deflater(level: int):
    """The module that deflates at zlib ``level``: isal_zlib for 1-3 (its levels), else zlib."""
    return isal_zlib if isal_zlib is not None and 1 <= level <= 3 else zlib


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def _pool(threads: int) -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None or _POOL._max_workers != threads:
        _POOL = ThreadPoolExecutor(threads, thread_name_prefix="clshade-png")
    return _POOL
