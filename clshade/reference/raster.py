"""The reference rasterizer: setup.cl and raster.cl again in NumPy, step for step, so that its
coverage equals the kernels' to the pixel (tests/opencl/test_raster.py asserts it).

It reproduces the kernels' arithmetic where coverage depends on it, in the same precision and
order: the clip-space transform in float32 (transform.cl; the geometry stages are compiled
without contracting a * b + c into one rounding), the trivial reject, near-plane and
guard-band clipping (Sutherland-Hodgman in float32), snapping to 1/256 pixel, the integer edge
functions with the top-left rule, back-face culling, the depth key in float32 and the
visibility word (depth key over the complement of the triangle id, the larger word wins).
Barycentrics are not the kernels': they are the exact float64 perspective-correct ones of the
pixel centre in the original triangle, which the kernels' are compared against.

    vis_tri, vis_bary = rasterize(scene)      # (H, W) int32, -1 = background; (H, W, 2)
"""

from __future__ import annotations

import numpy as np

from ..scene import Projection, SceneBuffers

SUBPIXEL_BITS = 8                   # clshade/opencl/cl/raster.h
SUBPIXEL = 1 << SUBPIXEL_BITS
GUARD = np.float32(4.0)
F = np.float32


def clip_space(scene: SceneBuffers) -> np.ndarray:
    """(V, 4) float32 clip-space positions, as transform.cl computes them."""
    cam = scene.camera
    p = (scene.positions - cam.eye).astype(np.float32)        # eye-relative, subtracted in float64
    m = cam.clip_matrix().astype(np.float32)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    return np.stack([((m[r, 0] * x + m[r, 1] * y) + m[r, 2] * z) + m[r, 3] for r in range(4)], axis=1)


def _plane_distance(k: int, q: np.ndarray) -> np.float32:
    """Signed distance to clipping plane k (inside >= 0): near, then the guard band's four."""
    x, y, z, w = q
    return [z + w, GUARD * w - x, GUARD * w + x, GUARD * w - y, GUARD * w + y][k]


def _clip_polygon(q: list, planes: int) -> list:
    """Sutherland-Hodgman against the planes whose bit is set, in float32."""
    for k in range(5):
        if not planes & (1 << k) or not q:
            continue
        out = []
        for i in range(len(q)):
            a, b = q[i], q[(i + 1) % len(q)]
            da, db = _plane_distance(k, a), _plane_distance(k, b)
            if da >= 0:
                out.append(a)
            if (da >= 0) != (db >= 0):
                out.append(a + (da / (da - db)) * (b - a))
        q = out
    return q


def _snap(q: np.ndarray, width: int, height: int, perspective: bool):
    """(X, Y) in 1/SUBPIXEL pixels, y down, and the depth key, as raster.h's snap."""
    iw = F(1) / q[3] if perspective else F(1)
    sx = (q[0] * iw * F(0.5) + F(0.5)) * F(width)
    sy = (F(0.5) - q[1] * iw * F(0.5)) * F(height)
    key = iw if perspective else F(0.5) * (F(1) - q[2] * iw)
    return int(np.rint(sx * F(SUBPIXEL))), int(np.rint(sy * F(SUBPIXEL))), key


def _setup(q3, two_sided: bool, width: int, height: int, perspective: bool, sample=(0, 0)):
    """setup.cl's setup_one: (edges a, b, c, keys, box, inv_area), or None if it covers nothing;
    ``sample``: the coverage sample's offset in sub-pixels, taken by moving the corners by minus it."""
    X, Y, key = zip(*(_snap(q, width, height, perspective) for q in q3))
    X, Y = tuple(x - sample[0] for x in X), tuple(y - sample[1] for y in Y)
    area2 = (X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0])
    if area2 == 0 or (area2 > 0 and not two_sided):
        return None                                    # degenerate, or a culled back face
    o = [0, 1, 2] if area2 > 0 else [0, 2, 1]
    area2 = abs(area2)
    half = SUBPIXEL // 2
    x0, x1 = max(-((-(min(X) - half)) >> SUBPIXEL_BITS), 0), min((max(X) - half) >> SUBPIXEL_BITS, width - 1)
    y0, y1 = max(-((-(min(Y) - half)) >> SUBPIXEL_BITS), 0), min((max(Y) - half) >> SUBPIXEL_BITS, height - 1)
    if x0 > x1 or y0 > y1:
        return None
    edges = []
    for e in range(3):                                 # edge e is opposite vertex o[e]
        ia, ib = o[(e + 1) % 3], o[(e + 2) % 3]
        A, B = Y[ia] - Y[ib], X[ib] - X[ia]
        dx, dy = X[ib] - X[ia], Y[ib] - Y[ia]
        top_left = dy < 0 or (dy == 0 and dx > 0)
        edges.append((A, B, -(A * X[ia] + B * Y[ia]) - (0 if top_left else 1), key[o[e]]))
    return edges, (x0, y0, x1, y1), F(1) / F(area2)


def _pieces(q3):
    """The triangle, or the fan of its clipped polygon; [] when trivially outside or not finite."""
    codes = [(q[0] > q[3]) | (q[0] < -q[3]) << 1 | (q[1] > q[3]) << 2 | (q[1] < -q[3]) << 3
             | (q[2] > q[3]) << 4 | (q[2] < -q[3]) << 5 for q in q3]
    if codes[0] & codes[1] & codes[2]:
        return []
    if not all(np.isfinite(q[0] + q[1] + q[2] + q[3]) for q in q3):
        return []
    planes = 0
    for q in q3:
        for k in range(5):
            planes |= int(_plane_distance(k, q) < 0) << k
    if not planes:
        return [q3]
    poly = _clip_polygon(list(q3), planes)
    return [(poly[0], poly[i], poly[i + 1]) for i in range(1, len(poly) - 1)]


def visibility_words(scene: SceneBuffers, sample=(0, 0)) -> np.ndarray:
    """(H, W) uint64: the kernels' visibility words, 0 = background; ``sample``: the coverage
    sample's offset from the pixel centre in 1/SUBPIXEL pixels (scene/samples.py)."""
    s, cam = scene.settings, scene.camera
    W, H = s.width, s.height
    perspective = cam.projection == Projection.PERSPECTIVE
    key_min = F(1.0 / cam.far) if perspective else F(0.0)
    clip = clip_space(scene)
    vis = np.zeros((H, W), np.uint64)
    for t, corners in enumerate(scene.triangles):
        for piece in _pieces([clip[i] for i in corners]):
            setup = _setup(piece, bool(scene.tri_double_sided[t]), W, H, perspective, sample)
            if setup is None:
                continue
            edges, (x0, y0, x1, y1), inv_area = setup
            px = np.arange(x0, x1 + 1, dtype=np.int64)[None, :] * SUBPIXEL + SUBPIXEL // 2
            py = np.arange(y0, y1 + 1, dtype=np.int64)[:, None] * SUBPIXEL + SUBPIXEL // 2
            E = [a * px + (b * py + c) for a, b, c, _ in edges]
            inside = (E[0] | E[1] | E[2]) >= 0
            key = (E[0].astype(F) * edges[0][3] + E[1].astype(F) * edges[1][3]
                   + E[2].astype(F) * edges[2][3]) * inv_area
            word = ((key.view(np.uint32) & np.uint32(0x7FFFFFFF)).astype(np.uint64) << np.uint64(32)) \
                | np.uint64(0xFFFFFFFF - t)
            word = np.where(inside & (key >= key_min), word, np.uint64(0))
            box = vis[y0:y1 + 1, x0:x1 + 1]
            np.maximum(box, word, out=box)
    return vis


def rasterize(scene: SceneBuffers):
    """(vis_tri (H, W) int32, -1 = background, vis_bary (H, W, 2) float64 barycentrics b1, b2)."""
    s = scene.settings
    words = visibility_words(scene)
    vis_tri = np.where(words == 0, -1, (np.uint64(0xFFFFFFFF) - (words & np.uint64(0xFFFFFFFF))).astype(np.int64))
    vis_tri = vis_tri.astype(np.int32)
    vis_bary = np.zeros((s.height, s.width, 2))
    covered = vis_tri >= 0
    if covered.any():
        ys, xs = np.nonzero(covered)
        vis_bary[covered] = centre_barycentrics(scene, vis_tri[covered], xs, ys)[:, 1:]
    return vis_tri, vis_bary


def centre_barycentrics(scene: SceneBuffers, tri: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """(N, 3) float64 perspective-correct barycentrics of the centres of pixels (px, py) in the
    triangles ``tri``, by 2D homogeneous barycentrics (Olano and Greer 1997): e_i = (c_j x c_k) . P
    at the pixel centre P = (x_ndc, y_ndc, 1), over the float64 clip-space corners c = (x, y, w)."""
    s, cam = scene.settings, scene.camera
    P = np.stack([(px + 0.5) / s.width * 2 - 1, 1 - (py + 0.5) / s.height * 2, np.ones(len(px))], axis=1)
    c = cam.world_to_clip(scene.positions)[scene.triangles[tri]][..., [0, 1, 3]]      # (N, 3 corners, 3)
    if cam.projection != Projection.PERSPECTIVE:
        c[..., 2] = 1.0
    e = np.stack([np.einsum("nk,nk->n", np.cross(c[:, (i + 1) % 3], c[:, (i + 2) % 3]), P) for i in range(3)], 1)
    return e / e.sum(axis=1, keepdims=True)
