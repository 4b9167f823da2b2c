"""The rasterizer's two paths (small triangles one work-item each with a 64-bit atomic max;
larger ones by tiles) and the tiles-only fallback for devices without 64-bit atomics give the
same visibility buffer, bit for bit."""
import numpy as np
import pytest

from clshade.scene import generate

from clshade.opencl import stages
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
    assert stages.small_area(renderer.device) == (stages.SMALL_AREA if has else 0)


@pytest.mark.parametrize("mode", ["GOURAUD", "FLAT"])
def test_setup_marks_what_the_lighting_stages_need(renderer, monkeypatch, mode):
    """Setup marks the corners (Gouraud) or faces (flat) of the triangles it draws; the lighting
    stages skip the rest (the back of a sphere), and the image is the one every vertex or face
    lit would give (the parity tests compare it with the reference)."""
    import pyopencl as cl
    from clshade.scene import ShadingMode
    scene = generate.sphere_scene([Light(LightType.POINT, position=(1, 2, 3))], size=(96, 72), rings=24)
    scene = scene.with_shading(ShadingMode[mode])
    for small in (0, 64):                       # the tiles' path and setup's lanes
        frame = _frame(renderer, scene, monkeypatch, small)
        name, n = ("vertex_used", scene.num_vertices) if mode == "GOURAUD" else ("tri_used", scene.num_triangles)
        used = np.empty(n, np.uint8)
        cl.enqueue_copy(renderer.queue, used, renderer.frame_buffers.bufs[name])
        visible = np.unique(frame.vis_tri[frame.vis_tri >= 0])
        needed = np.unique(scene.triangles[visible]) if mode == "GOURAUD" else visible
        assert used[needed].all(), "a drawn triangle's vertex or face was not marked"
        assert used.mean() < 0.7, f"{used.mean():.0%} marked: the back of the sphere should not be"
