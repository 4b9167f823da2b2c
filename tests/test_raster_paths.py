"""The rasterizer's two paths (small triangles one work-item each with a 64-bit atomic max;
larger ones by tiles) and the tiles-only fallback for devices without 64-bit atomics give the
same visibility buffer, bit for bit."""
import numpy as np
import pytest

from clshade import generate, ops
from clshade.scene import Light, LightType


def _frame(renderer, scene, monkeypatch, small):
    monkeypatch.setenv("CLSHADE_SMALL_AREA", str(small))
    return renderer.render(scene, read_back=True)


@pytest.mark.parametrize("rings,size", [(96, (160, 120)), (8, (160, 120)), (200, (64, 48))])
def test_small_triangle_path_equals_tiles_only(renderer, monkeypatch, rings, size):
    scene = generate.sphere_scene([Light(LightType.POINT, position=(1, 2, 3))], size=size, rings=rings)
    tiles = _frame(renderer, scene, monkeypatch, 0)
    for small in (4, 32, 10_000):
        hybrid = _frame(renderer, scene, monkeypatch, small)
        assert np.array_equal(hybrid.vis_tri, tiles.vis_tri)
        assert np.array_equal(hybrid.vis_bary, tiles.vis_bary)
        assert np.array_equal(hybrid.image, tiles.image)
    assert tiles.stats["small_area"] == 0 and hybrid.stats["small_area"] == 10_000


def test_default_uses_the_small_path_where_the_device_has_64_bit_atomics(renderer, monkeypatch):
    monkeypatch.delenv("CLSHADE_SMALL_AREA", raising=False)
    has = "cl_khr_int64_extended_atomics" in renderer.device.extensions
    assert ops.small_area(renderer.device) == (ops.SMALL_AREA if has else 0)
