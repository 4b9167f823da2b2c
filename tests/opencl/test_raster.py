"""The rasterizer against the reference rasterizer: coverage, depth order, clipping, shared edges."""

import numpy as np
import pytest

from clshade.opencl import stages as ops

from clshade.reference import shading as reference
from clshade.scene import Light, LightType, Settings, make_camera
from clshade.scene.generate import make_scene

W, H = 80, 60
LIGHT = [Light(LightType.DIRECTIONAL, direction=(0, 0, -1))]


def scene_of(pos, tris, eye=(0, 0, 4), target=(0, 0, 0), double_sided=False, size=(W, H), near=0.1):
    cam = make_camera(eye, target, fovy=50, aspect=size[0] / size[1], near=near, far=50)
    return make_scene(pos, tris, normals=np.tile([0, 0, 1.0], (len(pos), 1)), camera=cam, lights=LIGHT,
                      double_sided=double_sided, settings=Settings(width=size[0], height=size[1]))


def vis(renderer, scene):
    f = renderer.render(scene, read_back=True)
    return f.vis_tri, f.vis_bary


def random_triangles(seed, n=12):
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-1.5, 1.5, (n, 3)) * (1, 1, 0.5)
    pos = np.concatenate([c + rng.normal(scale=0.6, size=(3, 3)) * (1, 1, 0.3) for c in centers])
    tris = np.arange(3 * n).reshape(n, 3)
    return pos, tris


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_coverage_and_depth_match_reference(renderer, seed):
    pos, tris = random_triangles(seed)
    s = scene_of(pos, tris, double_sided=True)
    k_tri, k_bary = vis(renderer, s)
    r_tri, r_bary = reference.rasterize(s)
    assert np.array_equal(k_tri, r_tri), f"{int((k_tri != r_tri).sum())} pixels differ"
    assert_barycentrics_match(k_tri, k_bary, r_bary)


def assert_barycentrics_match(k_tri, k_bary, r_bary, tol=1e-4):
    """The kernels' barycentrics are those of the pixel centre's ray in the triangle as given
    (not as snapped), so they match the reference's exact float64 ones to float32 rounding;
    a centre covered only through the snapping is moved onto the triangle (b >= 0, b1 + b2 <= 1)."""
    covered = k_tri >= 0
    r = np.clip(r_bary[covered], 0, None)
    total = r.sum(axis=1)
    r[total > 1] /= total[total > 1, None]
    d = np.abs(k_bary[covered] - r)
    assert np.median(d) < 1e-6 and d.max() < tol, (np.median(d), d.max())


def test_depth_order_independent_of_submission(renderer):
    quad = lambda z, s: [(-s, -s, z), (s, -s, z), (s, s, z), (-s, s, z)]  # noqa: E731
    pos = quad(0.5, 0.8) + quad(-0.5, 1.5)
    a = scene_of(pos, [(0, 1, 2), (0, 2, 3), (4, 5, 6), (4, 6, 7)])
    b = scene_of(pos, [(4, 5, 6), (4, 6, 7), (0, 1, 2), (0, 2, 3)])
    ta, _ = vis(renderer, a)
    tb, _ = vis(renderer, b)
    near_a = np.isin(ta, [0, 1])
    near_b = np.isin(tb, [2, 3])
    assert near_a.sum() > 100 and np.array_equal(near_a, near_b)       # the nearer quad wins
    r_tri, _ = reference.rasterize(a)
    assert np.array_equal(ta, r_tri)


def test_near_plane_clipping_keeps_triangles(renderer):
    """A floor reaching behind the camera is clipped, not dropped."""
    pos = [(-20, -1, 20), (20, -1, 20), (20, -1, -20), (-20, -1, -20)]
    s = scene_of(pos, [(0, 1, 2), (0, 2, 3)], eye=(0, 0, 0), target=(0, 0, -1))
    k_tri, k_bary = vis(renderer, s)
    r_tri, r_bary = reference.rasterize(s)
    assert (k_tri >= 0).sum() > W * H * 0.3
    assert np.all(k_tri[-1] >= 0)                   # the bottom row, right under the camera
    assert np.array_equal(k_tri, r_tri)
    assert_barycentrics_match(k_tri, k_bary, r_bary)     # of the whole triangle, behind the eye too


def test_shared_edges_neither_gaps_nor_double_hits(renderer):
    """Every pixel inside a jittered grid is hit by exactly one of its triangles."""
    rng = np.random.default_rng(7)
    n = 6
    xs, ys = np.meshgrid(np.linspace(-2, 2, n + 1), np.linspace(-1.5, 1.5, n + 1), indexing="ij")
    jitter = rng.uniform(-0.2, 0.2, (n + 1, n + 1, 2))
    jitter[[0, -1], :, :] = 0
    jitter[:, [0, -1], :] = 0
    pos = np.stack([xs + jitter[..., 0], ys + jitter[..., 1], np.zeros_like(xs)], -1).reshape(-1, 3)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    tris = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
            tris += [(a, b, c), (a, c, d)]
    hits = np.zeros((H, W), int)
    for t in tris:
        k_tri, _ = vis(renderer, scene_of(pos, [t]))
        hits += k_tri >= 0
    full, _ = vis(renderer, scene_of(pos, tris))
    assert hits.max() == 1, "a pixel was hit by two triangles"
    assert np.array_equal(hits == 1, full >= 0), "a pixel inside the mesh was missed"
    assert (full >= 0).sum() > W * H * 0.5


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("view", ["perspective", "near plane crossing", "orthographic", "1080p guard band"])
def test_coverage_equals_the_reference_rasterizer(renderer, seed, view):
    """The twin in clshade/reference/raster.py snaps, clips and breaks ties as the kernels: every pixel
    is covered by the same triangle, small (setup's path) and large (the tiles') alike."""
    from clshade.scene import Camera, Projection
    pos, tris = random_triangles(100 + seed, n=30)
    if view == "near plane crossing":
        s = scene_of(pos, tris, double_sided=True, eye=(0, 0, 1.0), near=0.6)
    elif view == "1080p guard band":
        s = scene_of(pos * 6, tris, double_sided=seed % 2 == 0, size=(480, 270), eye=(0, 0, 3))
    else:
        s = scene_of(pos, tris, double_sided=seed % 2 == 0)
    if view == "orthographic":
        cam = s.camera
        proj = np.diag([1 / 2.5, 1 / (2.5 * H / W), -2 / 49.9, 1.0])
        proj[2, 3] = -(50 + 0.1) / 49.9
        s = s.with_camera(Camera(cam.eye, cam.rotation, proj, 0.1, 50, Projection.ORTHOGRAPHIC))
    k_tri, k_bary = vis(renderer, s)
    r_tri, r_bary = reference.rasterize(s)
    assert (k_tri >= 0).sum() > 100
    assert np.array_equal(k_tri, r_tri), f"{int((k_tri != r_tri).sum())} pixels differ"
    assert_barycentrics_match(k_tri, k_bary, r_bary)


def test_back_faces_culled_unless_double_sided(renderer):
    pos = [(-1, -1, 0), (1, -1, 0), (1, 1, 0)]
    front = vis(renderer, scene_of(pos, [(0, 1, 2)]))[0]
    back = vis(renderer, scene_of(pos, [(0, 2, 1)]))[0]
    both = vis(renderer, scene_of(pos, [(0, 2, 1)], double_sided=True))[0]
    assert (front >= 0).sum() > 100
    assert (back >= 0).sum() == 0
    assert np.array_equal(front >= 0, both >= 0)


def test_deterministic_across_runs_and_chunks(renderer, monkeypatch):
    pos, tris = random_triangles(3, n=40)
    s = scene_of(pos, tris, double_sided=True)
    a = renderer.render(s, read_back=True)
    b = renderer.render(s, read_back=True)
    monkeypatch.setattr(ops, "MAX_PAIRS", 16)       # force many small chunks
    renderer.forget()                               # the room the first frames needed is remembered
    c = renderer.render(s, read_back=True)
    assert c.stats["chunks"] > 1
    for x in (b, c):
        assert np.array_equal(a.vis_tri, x.vis_tri) and np.array_equal(a.image, x.image)


def test_a_frame_whose_counts_do_not_fit_runs_again(renderer, monkeypatch):
    """The counts stay on the device and arrive with the image: a frame whose larger pieces or
    tile pairs exceed the room it guessed runs again with the room they need, same image."""
    pos, tris = random_triangles(4, n=40)
    s = scene_of(pos, tris, double_sided=True)
    a = renderer.render(s, read_back=True)
    assert a.stats["large_pieces"] > 1 and a.stats["pairs"] > a.stats["large_pieces"]
    runs = []
    frame_once = type(renderer)._frame_once
    monkeypatch.setattr(ops, "first_caps", lambda ds: (1, 1))
    monkeypatch.setattr(type(renderer), "_frame_once", lambda self, *x: runs.append(1) or frame_once(self, *x))
    renderer.forget()
    b = renderer.render(s, read_back=True)
    assert len(runs) > 3                # the warm-up frame ran again; the timed one did not
    assert b.stats["chunks"] == 1 and b.stats["pairs"] == a.stats["pairs"]
    assert np.array_equal(a.vis_tri, b.vis_tri) and np.array_equal(a.image, b.image)


def test_triangles_crossing_the_guard_band(renderer):
    """Huge triangles far outside the image are clipped to the guard band and still cover it."""
    pos = [(-1e4, -1e4, 0), (1e4, -1e4, 0), (0, 1e4, 0)]
    k_tri, _ = vis(renderer, scene_of(pos, [(0, 1, 2)]))
    assert np.all(k_tri == 0)


def test_large_triangles_whose_edges_need_64_bits_match_the_reference(renderer):
    """Rows of the tiles' pass step their edge functions as ints where they fit in 32 bits and
    as 64-bit integers where not (clshade/opencl/cl/raster.cl): triangles hundreds of pixels across, in
    a large image, have both kinds of row, and overlap in depth."""
    rng = np.random.default_rng(7)
    pos = np.concatenate([c + rng.normal(scale=1.2, size=(3, 3)) * (1, 1, 0.2)
                          for c in rng.uniform(-1, 1, (6, 3)) * (1, 1, 0.3)])
    s = scene_of(pos, np.arange(18).reshape(6, 3), double_sided=True, size=(1280, 960))
    k_tri, _ = vis(renderer, s)
    r_tri, _ = reference.rasterize(s)
    assert (k_tri >= 0).sum() > 200_000
    assert np.array_equal(k_tri, r_tri), f"{int((k_tri != r_tri).sum())} pixels differ"


def test_degenerate_triangles_draw_nothing(renderer):
    pos = [(-1, -1, 0), (1, 1, 0), (0, 0, 0), (2, 2, 0)]
    k_tri, _ = vis(renderer, scene_of(pos, [(0, 1, 2), (0, 0, 3), (1, 1, 1)]))
    assert np.all(k_tri < 0)


def test_the_transform_snaps_each_vertex_as_the_reference_does(renderer):
    """The window records setup reads (cl/raster.h window_vertices): every vertex's outcode
    bits, and where it lies inside the near plane and the guard band the reference's snapped
    position and depth key (0 elsewhere: its triangles are clipped from clip space)."""
    import pyopencl as cl
    from clshade.opencl.features import features_of
    from clshade.reference import raster as ref
    rng = np.random.default_rng(5)
    pos = rng.uniform(-40, 40, (600, 3))
    pos[:4] = [(0, 0, 4), (0.5, 0.2, 9), (3e38, 0, 0), (0, -3e38, 3e38)]     # the eye, behind it, overflowing
    s = scene_of(pos, np.arange(600).reshape(-1, 3))
    ds = renderer._upload(s, features_of(s), renderer.lanes())
    clip, window = ops.transform(ops.StageContext(renderer.programs, renderer.queue, ds, renderer.frame_buffers))
    got = np.empty((len(pos), 4), np.int32)
    cl.enqueue_copy(renderer.queue, got, window)
    with np.errstate(over="ignore", invalid="ignore"):
        q = ref.clip_space(s)
        x, y, z, w = q.T
        g = ref.GUARD * w
        clipped = (z + w < 0) | (g - x < 0) | (g + x < 0) | (g - y < 0) | (g + y < 0)
        bad = ~np.isfinite(((x + y) + z) + w)
    out = sum(b << k for k, b in enumerate([x > w, x < -w, y > w, y < -w, z > w, z < -w, clipped, bad]))
    assert np.array_equal(got[:, 3], out)
    assert out[1] & 64 and out[2] & 128 and out[3] & 128 and (out & 192 == 0).sum() > 100
    for i in np.flatnonzero(out & 192 == 0):
        X, Y, key = ref._snap(q[i], W, H, perspective=True)
        assert (got[i, 0], got[i, 1], got[i, 2:3].view(np.float32)[0]) == (X, Y, key), i
    assert not got[out & 192 != 0, :3].any()
