"""clshade/png.py: the PNG writer's files decode (with Pillow) to the very pixels, at every size,
channel count, level and thread count, in one piece or many."""
import io

import numpy as np
import pytest
from PIL import Image

from clshade import png


@pytest.mark.parametrize("shape", [(1, 1, 4), (1, 9, 3), (7, 1, 4), (33, 17, 3), (300, 200, 4)])
@pytest.mark.parametrize("level,threads", [(0, 1), (1, 1), (1, 3), (3, 2), (9, 2)])
def test_a_file_decodes_to_its_pixels(shape, level, threads, monkeypatch):
    monkeypatch.setattr(png, "PIECE_BYTES", 1000)               # many pieces, and rows that span one
    pixels = np.random.default_rng(sum(shape) + level).integers(0, 256, shape, dtype=np.uint8)
    pixels[: shape[0] // 2] = pixels[0, 0]                       # flat runs, as frames have
    with Image.open(io.BytesIO(png.encode(pixels, level, threads))) as im:
        assert im.mode == ("RGBA" if shape[2] == 4 else "RGB")
        assert np.array_equal(np.asarray(im), pixels)


def test_what_it_does_not_handle_goes_to_pillow():
    assert png.handles(np.zeros((2, 2, 4), np.uint8))
    assert not png.handles(np.zeros((2, 2, 4), np.uint16))
    assert not png.handles(np.zeros((2, 2), np.uint8)) and not png.handles(np.zeros((0, 2, 3), np.uint8))


@pytest.mark.parametrize("level", [1, 3])
def test_zlib_decodes_isal_pieces(level, monkeypatch):
    """Levels 1-3 deflate with ISA-L where it is installed; zlib (which every PNG reader uses)
    inflates its pieces to the very bytes, and without isal the same call deflates with zlib."""
    import zlib
    monkeypatch.setattr(png, "PIECE_BYTES", 5000)
    pixels = np.random.default_rng(level).integers(0, 8, (120, 90, 3), dtype=np.uint8)
    for codec in (png.isal_zlib, None):
        monkeypatch.setattr(png, "isal_zlib", codec)
        data = png.encode(pixels, level, 2)
        body = data[data.index(b"IDAT") + 4:data.index(b"IEND") - 8]
        rows = np.frombuffer(zlib.decompress(body), np.uint8).reshape(120, 90 * 3 + 1)
        assert (rows[:, 0] == 1).all()                              # the "sub" filter on every row
        assert np.array_equal(np.cumsum(rows[:, 1:].reshape(120, 90, 3), axis=1, dtype=np.uint8), pixels)
    assert png.deflater(0) is zlib and png.deflater(9) is zlib
