"""Images that materials read (until textures are sampled per pixel: their mean), through
USD's asset resolver, from regular files or package members only, with bounds on their size."""

from __future__ import annotations

import io
import os
import warnings

import numpy as np
from pxr import Ar

from .reader import Reader

MAX_TEXTURE_BYTES = 512 << 20                     # larger files are not read
MAX_TEXTURE_PIXELS = 1 << 28                      # nor images of more pixels (decompression bombs)


def image_mean(rd: Reader, prim, path: str, name: str) -> np.ndarray | None:
    """Mean RGBA in [0, 1] of the image at a resolved path, read through USD's asset resolver
    from a regular file or a package member, with bounds on its size."""
    if not path:
        rd.warn("textures not found (their fallback used)", prim, name)
        return None
    is_member = path.endswith("]")                                   # a .usdz package member
    if not is_member and (not os.path.isfile(path) or os.path.getsize(path) > MAX_TEXTURE_BYTES):
        rd.warn("textures that are not regular files of at most 512 MB (their fallback used)", prim, path)
        return None
    try:
        from PIL import Image
        data = Ar.GetResolver().OpenAsset(Ar.ResolvedPath(path))
        if data is None or data.GetSize() > MAX_TEXTURE_BYTES:
            raise OSError("cannot be opened")
        blob = bytes(memoryview(data.GetBuffer())[:data.GetSize()])
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(blob)) as im:
                if im.width * im.height > MAX_TEXTURE_PIXELS:
                    raise OSError(f"{im.width}x{im.height} is too large")
                im.draft("RGB", (256, 256))
                im = im.convert("RGBA")
                im.thumbnail((64, 64))
                return np.asarray(im, np.float64).reshape(-1, 4).mean(axis=0) / 255.0
    except Exception as e:  # noqa: BLE001  any unreadable image falls back, with a warning
        rd.warn("textures that cannot be read (their fallback used)", prim, f"{name}: {str(e)[:80]}")
        return None


def srgb_to_linear(c):
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
