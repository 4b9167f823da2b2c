"""usd/cache.py: the frames of a range share what does not vary. Every frame read through a
RangeCache is the scene a fresh load of that frame gives, field for field (warnings and the
order of the materials included), and what varies is read again."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from clshade import usd
from clshade.usd.cache import RangeCache

ROOT = Path(__file__).resolve().parents[2]

# A static mesh under a moving transform with a static material; a mesh whose points move; a
# mesh whose material's colour varies; a mesh that is visible only at some times (so the
# materials' order changes under the kept mesh); a cube of two subsets; a missing texture.
STAGE = """#usda 1.0
(
    startTimeCode = 0
    endTimeCode = 3
)
def Material "Still" {
    token outputs:surface.connect = </Still/S.outputs:surface>
    def Shader "S" {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.connect = </Still/T.outputs:rgb>
        token outputs:surface
    }
    def Shader "T" {
        uniform token info:id = "UsdUVTexture"
        asset inputs:file = @missing.png@
        float3 inputs:fallback = (0.2, 0.4, 0.6)
        float3 outputs:rgb
    }
}
def Material "Pulse" {
    token outputs:surface.connect = </Pulse/S.outputs:surface>
    def Shader "S" {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.timeSamples = { 0: (1, 0, 0), 3: (0, 0, 1) }
        token outputs:surface
    }
}
def Material "Blink" {
    token outputs:surface.connect = </Blink/S.outputs:surface>
    def Shader "S" {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor = (0, 1, 0)
        token outputs:surface
    }
}
def Mesh "Sometimes" (prepend apiSchemas = ["MaterialBindingAPI"]) {
    token visibility.timeSamples = { 0: "inherited", 1: "invisible", 2: "inherited" }
    point3f[] points = [(-3, 0, 0), (-2, 0, 0), (-2, 1, 0)]
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
    rel material:binding = </Blink>
}
def Xform "Spin" {
    float xformOp:rotateZ.timeSamples = { 0: 0, 3: 90 }
    uniform token[] xformOpOrder = ["xformOp:rotateZ"]
    def Mesh "Kept" (prepend apiSchemas = ["MaterialBindingAPI"]) {
        point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 1, 2, 3]
        texCoord2f[] primvars:st = [(0, 0), (1, 0), (1, 1), (0, 1)] (interpolation = "vertex")
        rel material:binding = </Still>
    }
}
def Mesh "Moving" {
    point3f[] points.timeSamples = { 0: [(0, 2, 0), (1, 2, 0), (1, 3, 0)], 3: [(0, 2, 1), (1, 2, 1), (1, 3, 1)] }
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
    color3f[] primvars:displayColor = [(0.5, 0.5, 0)]
}
def Mesh "Tinted" (prepend apiSchemas = ["MaterialBindingAPI"]) {
    point3f[] points = [(2, 0, 0), (3, 0, 0), (3, 1, 0)]
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
    rel material:binding = </Pulse>
}
def Cube "Box" (prepend apiSchemas = ["MaterialBindingAPI"]) {
    double size = 0.5
    double3 xformOp:translate = (0, -2, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]
    rel material:binding = </Blink>
}
def Camera "Cam" {
    double3 xformOp:translate = (0, 0, 10)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def SphereLight "Lamp" {
    float inputs:intensity.timeSamples = { 0: 1, 3: 4 }
    double3 xformOp:translate = (0, 0, 5)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
"""


def assert_same(a, b, where=""):
    """Two values equal: dataclasses field by field, arrays by dtype and value."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            if f.name != "load_seconds":
                assert_same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and np.array_equal(a, b), where
    elif isinstance(a, (tuple, list)) and a and any(dataclasses.is_dataclass(x) or isinstance(x, np.ndarray) for x in a):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{k}]")
    else:
        assert a == b, (where, a, b)


def range_and_fresh(path, times, **kw):
    cache = RangeCache()
    for t in times:
        yield t, usd.load(path, time=t, cache=cache, **kw), usd.load(path, time=t, **kw), cache


def test_every_frame_is_a_fresh_load(tmp_path):
    path = tmp_path / "range.usda"
    path.write_text(STAGE)
    for t, kept, fresh, cache in range_and_fresh(str(path), [0, 1, 2, 3, 1.5, 0]):
        assert_same(kept, fresh, f"t={t}")
    assert any("textures not found" in w for w in kept.warnings)      # said again from what was kept
    names = {str(k[0]) for k in cache.meshes}
    assert names == {"/Spin/Kept", "/Sometimes", "/Box"}               # not /Moving, nor /Tinted (its material varies)
    assert {str(p) for p in cache.materials} == {"/Still", "/Blink"}


def test_what_varies_is_read_again(tmp_path):
    path = tmp_path / "range.usda"
    path.write_text(STAGE)
    frames = {t: kept for t, kept, _, _ in range_and_fresh(str(path), [0, 3])}
    moving = [frames[t].mesh_paths.index("/Moving") for t in (0, 3)]
    z = [frames[t].positions[frames[t].triangles[frames[t].tri_prim == m]].reshape(-1, 3)[:, 2] for t, m in zip((0, 3), moving)]
    assert np.allclose(z[0], 0) and np.allclose(z[1], 1)
    red, blue = (frames[t].mat_diffuse[frames[t].tri_material[frames[t].tri_prim == frames[t].mesh_paths.index("/Tinted")]]
                 for t in (0, 3))
    assert red[0][0] > 0.5 > red[0][2] and blue[0][2] > 0.5 > blue[0][0]


@pytest.mark.parametrize("scene", ["carousel.usda", "city_street.usda", "textured.usda"])
def test_demos_over_a_range(scene):
    textures = set()
    for t, kept, fresh, _ in range_and_fresh(str(ROOT / "scenes_usd" / scene), [0, 5, 6, 30], resolution=(64, 36)):
        assert_same(kept, fresh, f"{scene} t={t}")
        textures.add(id(kept.textures))
    assert len(textures) == 1               # one Textures for the range: its texels stay on the device


def test_one_frame_keeps_no_meshes(tmp_path):
    path = tmp_path / "range.usda"
    path.write_text(STAGE)
    cache = RangeCache(meshes=False)
    usd.load(str(path), time=0, cache=cache)
    assert not cache.meshes and cache.materials
