"""SPEC section 5: meshes, transforms and normals (clshade/usd/mesh.py)."""
import math

import numpy as np
import pytest

from usd_scenes import load, quad


# --- meshes -------------------------------------------------------------------------------------

def test_fan_triangulation_holes_and_winding(tmp_path):
    body = """
    def Mesh "Poly" {
        point3f[] points = [(0, 0, 0), (1, 0, 0), (2, 1, 0), (1, 2, 0), (0, 1, 0), (5, 5, 0), (6, 5, 0), (5, 6, 0)]
        int[] faceVertexCounts = [5, 3]
        int[] faceVertexIndices = [0, 1, 2, 3, 4, 5, 6, 7]
        int[] holeIndices = [1]
    }
    """
    s = load(tmp_path, body)
    assert s.num_triangles == 3
    p = s.positions[s.triangles]
    g = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(g[:, 2] > 0)                                          # counter-clockwise kept
    s = load(tmp_path, body.replace('def Mesh "Poly" {', 'def Mesh "Poly" {\n uniform token orientation = "leftHanded"'))
    p = s.positions[s.triangles]
    assert np.all(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] < 0)   # flipped


def test_negative_determinant_flips_winding(tmp_path):
    """A mirror turns the winding over; flipping it back keeps the front towards +Z."""
    s = load(tmp_path, quad('float3 xformOp:scale = (-1, 1, 1)\n uniform token[] xformOpOrder = ["xformOp:scale"]'))
    p = s.positions[s.triangles]
    assert np.all(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] > 0)
    assert np.isclose(s.positions[:, 0].min(), -1)


def test_world_transform_and_instance_proxies(tmp_path):
    body = """
    def Xform "Proto" (instanceable = true) {
        def Mesh "M" {
            point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
            int[] faceVertexCounts = [3]
            int[] faceVertexIndices = [0, 1, 2]
        }
    }
    def Xform "A" (prepend references = </Proto>) {
        double3 xformOp:translate = (10, 0, 0)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    """
    s = load(tmp_path, body)
    assert s.num_triangles == 2                      # the prototype and the instance proxy
    assert np.isclose(s.positions[:, 0].max(), 11)


def test_purpose_guide_and_invisible_skipped(tmp_path):
    s = load(tmp_path, quad('uniform token purpose = "guide"'))
    assert s.num_triangles == 0
    s = load(tmp_path, quad('token visibility = "invisible"'))
    assert s.num_triangles == 0
    s = load(tmp_path, quad('uniform token purpose = "render"'))
    assert s.num_triangles == 2


@pytest.mark.parametrize("interp, values", [
    ("constant", "[(0, 0, 2)]"),
    ("uniform", "[(0, 0, 2)]"),
    ("vertex", "[(0, 0, 2), (0, 0, 2), (0, 0, 2), (0, 0, 2)]"),
    ("faceVarying", "[(0, 0, 2), (0, 0, 2), (0, 0, 2), (0, 0, 2)]"),
])
def test_normals_every_interpolation(tmp_path, interp, values):
    for attr in ("normal3f[] normals", "normal3f[] primvars:normals"):
        s = load(tmp_path, quad(f'{attr} = {values} (interpolation = "{interp}")'))
        assert np.allclose(s.normals, (0, 0, 1))


def test_primvars_normals_win_over_normals(tmp_path):
    s = load(tmp_path, quad('normal3f[] normals = [(1, 0, 0)] (interpolation = "constant")\n'
                            'normal3f[] primvars:normals = [(0, 1, 0)] (interpolation = "constant")'))
    assert np.allclose(s.normals, (0, 1, 0))


def test_computed_normals_smooth_or_faceted(tmp_path):
    tent = """
    def Mesh "Tent" {
        point3f[] points = [(-1, 0, 0), (0, 1, 0), (0, 1, -1), (-1, 0, -1), (1, 0, 0), (1, 0, -1)]
        int[] faceVertexCounts = [4, 4]
        int[] faceVertexIndices = [0, 1, 2, 3, 1, 4, 5, 2]
        %s
    }
    """
    smooth = load(tmp_path, tent % "")
    assert smooth.num_vertices == 6
    ridge = np.isclose(smooth.positions[:, 1], 1)
    assert np.allclose(smooth.normals[ridge], (0, 1, 0), atol=1e-6)
    faceted = load(tmp_path, tent % 'uniform token subdivisionScheme = "none"')
    assert faceted.num_vertices == 8
    assert np.allclose(np.abs(faceted.normals[:, 0]), math.sqrt(0.5), atol=1e-6)


def test_double_sided(tmp_path):
    assert load(tmp_path, quad("uniform bool doubleSided = 1")).tri_double_sided.all()
    assert not load(tmp_path, quad()).tri_double_sided.any()


def test_time_code(tmp_path):
    body = quad('double3 xformOp:translate.timeSamples = {1: (0, 0, 0), 2: (5, 0, 0)}\n uniform token[] xformOpOrder = ["xformOp:translate"]')
    assert load(tmp_path, body, time=2).positions[:, 0].max() == pytest.approx(6)
    assert load(tmp_path, body, time=1).positions[:, 0].max() == pytest.approx(1)


@pytest.mark.parametrize("xform", ["float xformOp:rotateX = 90", "float xformOp:rotateZ = 30",
                                   "float3 xformOp:scale = (1, 4, 0.25)"])
def test_authored_normals_follow_the_transform(tmp_path, xform):
    """Authored normals are transformed by the inverse transpose: under any transform they stay
    perpendicular to the transformed surface (they were rotated backwards before)."""
    op = xform.split()[1]
    s = load(tmp_path, quad(f'normal3f[] normals = [(0, 0, 1), (0, 0, 1), (0, 0, 1), (0, 0, 1)]  '
                            f'{xform}  uniform token[] xformOpOrder = ["{op}"]'))
    p = s.positions[s.triangles[0]]
    geometric = np.cross(p[1] - p[0], p[2] - p[0])
    geometric /= np.linalg.norm(geometric)
    assert np.allclose(s.normals, geometric, atol=1e-6)
