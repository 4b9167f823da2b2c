"""Camera clipping planes (clshade/scene/clip.py): triangles clipped exactly on the host."""
import numpy as np

from clshade.scene.clip import clip_geometry


def quad_geometry():
    P = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float64)
    return dict(positions=P, normals=np.tile(np.float32([0, 0, 1]), (4, 1)),
                colors=np.float32([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]),
                vertex_material=np.zeros(4, np.int32), triangles=np.array([[0, 1, 2], [0, 2, 3]], np.int32),
                tri_material=np.array([0, 1], np.int32), tri_shading=np.full(2, 2, np.uint8),
                tri_double_sided=np.zeros(2, np.uint8))


def area(geo):
    p = geo["positions"][geo["triangles"]]
    return 0.5 * np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2]


def test_a_plane_through_the_quad_keeps_the_half_on_its_side():
    geo = clip_geometry(quad_geometry(), [(1, 0, 0, 0)])               # keep x >= 0
    a = area(geo)
    assert np.all(a > 0) and np.isclose(a.sum(), 2.0)                  # counter-clockwise kept, half of 4
    used = geo["positions"][np.unique(geo["triangles"])]
    assert used[:, 0].min() >= -1e-12
    # colours interpolate along the cut edges: red grows with x, so red = x / 2 + 1/2 on the bottom edge
    on_cut = np.isclose(geo["positions"][:, 0], 0)
    assert np.allclose(geo["colors"][on_cut, 0], 0.5)
    assert len(geo["tri_material"]) == len(geo["triangles"])


def test_planes_keep_everything_or_nothing():
    geo = quad_geometry()
    assert np.array_equal(clip_geometry(geo, [(0, 0, 1, 5)])["triangles"], geo["triangles"])     # all kept
    assert len(clip_geometry(geo, [(0, 0, 1, -5)])["triangles"]) == 0                          # all gone
    two = clip_geometry(geo, [(1, 0, 0, 0), (0, 1, 0, 0)])                                      # a quarter
    assert np.isclose(area(two).sum(), 1.0)


def test_the_camera_clipping_planes_are_applied(tmp_path):
    """UsdGeomCamera clippingPlanes, in the camera's space, cut the scene it renders."""
    from clshade import usd
    p = tmp_path / "s.usda"
    p.write_text('#usda 1.0\ndef Camera "Cam" {\n float4[] clippingPlanes = [(1, 0, 0, 0)]\n'
                 ' double3 xformOp:translate = (0.5, 0, 5)\n uniform token[] xformOpOrder = ["xformOp:translate"]\n}\n'
                 'def Mesh "Q" {\n point3f[] points = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]\n'
                 ' int[] faceVertexCounts = [4]\n int[] faceVertexIndices = [0, 1, 2, 3]\n}\n')
    s = usd.load(str(p))
    used = s.positions[np.unique(s.triangles)]
    assert np.isclose(used[:, 0].min(), 0.5) and np.isclose(used[:, 0].max(), 1)   # x >= 0.5 in the world
