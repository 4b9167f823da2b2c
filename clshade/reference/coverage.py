"""The exact image of docs/spec.md §8: each pixel the box-filtered integral over its square of
the surfaces seen there, translucent ones composited in depth order.

Coverage is computed in float64 on the triangles as projected (no snapping to sub-pixels):

- **analytic** where one surface meets the pixel: its weight is the area of the triangle
  clipped to the pixel's square (Sutherland-Hodgman against the square's four sides), exact to
  rounding;
- **densely supersampled** where several do (a mesh's shared edges, a silhouette over what lies
  behind, translucent layers): then which surface is seen, and in what order they composite,
  changes inside the pixel along curves of equal depth, which have no closed form; the pixel
  is sampled at the centres of a K x K grid (K = 32: under 1/32 of the pixel from the true
  area along an edge, a fraction of the 1/255 step) and at each point the surfaces covering it
  are sorted by depth and composited front to back (C += T a c, T *= 1 - a; opaque: a = 1).

A surface's colour is the float64 shading (shading.shade_fragments) at the pixel centre, moved
onto the triangle where the centre lies outside it (as the kernels' shading is: raster.h
ray_barycentrics), so that the samples' error measured against this image is coverage only.
Triangles that cross the near plane are clipped to it; back faces are culled as the kernels
cull them; the far plane is not applied.

    color, alpha, edge = exact_image(scene)     # (H, W, 3) linear, (H, W), (H, W) bool
"""

from __future__ import annotations

import numpy as np

from ..scene import Projection, SceneBuffers
from ..scene.textures import BindingRecord, TextureSlot
from .raster import centre_barycentrics
from .shading import shade_fragments
from .texture import slot_values

DENSE = 32                       # supersamples a side where several surfaces meet a pixel


def _pieces(scene: SceneBuffers):
    """Each front-facing (or double-sided) triangle's piece(s) in front of the near plane:
    (triangle, (3, 2) window positions in pixels (y down), (3,) depth keys, larger = nearer)."""
    cam, s = scene.camera, scene.settings
    clip = cam.world_to_clip(scene.positions)
    perspective = cam.projection == Projection.PERSPECTIVE
    out = []
    for t, corners in enumerate(scene.triangles):
        q = [clip[i] for i in corners]
        poly = []                                   # clipped to z >= -w (Sutherland-Hodgman)
        for i in range(3):
            a, b = q[i], q[(i + 1) % 3]
            da, db = a[2] + a[3], b[2] + b[3]
            if da >= 0:
                poly.append(a)
            if (da >= 0) != (db >= 0):
                poly.append(a + (da / (da - db)) * (b - a))
        if len(poly) < 3:
            continue
        P = np.array(poly)
        w = P[:, 3] if perspective else np.ones(len(P))
        if np.any(w <= 0):
            continue
        xy = np.stack([(P[:, 0] / w * 0.5 + 0.5) * s.width, (0.5 - P[:, 1] / w * 0.5) * s.height], axis=1)
        key = 1.0 / w if perspective else 0.5 * (1.0 - P[:, 2] / w)
        for k in range(1, len(P) - 1):
            tri = xy[[0, k, k + 1]]
            area = _signed_area(tri)              # window y down: a front face (CCW in NDC) is negative
            if area == 0 or (area > 0 and not scene.tri_double_sided[t]):
                continue
            out.append((t, tri, key[[0, k, k + 1]]))
    return out


def _signed_area(p: np.ndarray) -> float:
    return 0.5 * ((p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[1, 1] - p[0, 1]) * (p[2, 0] - p[0, 0]))


def _clipped_area(tri: np.ndarray, x0: float, y0: float) -> float:
    """Area of the triangle inside the square [x0, x0 + 1] x [y0, y0 + 1]."""
    poly = list(tri)
    for axis, bound, keep_below in ((0, x0, False), (0, x0 + 1, True), (1, y0, False), (1, y0 + 1, True)):
        out = []
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            da, db = (a[axis] - bound, b[axis] - bound) if not keep_below else (bound - a[axis], bound - b[axis])
            if da >= 0:
                out.append(a)
            if (da >= 0) != (db >= 0):
                out.append(a + (da / (da - db)) * (b - a))
        poly = out
        if len(poly) < 3:
            return 0.0
    p = np.array(poly)
    return 0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(p[:, 1], np.roll(p[:, 0], -1)))


def _barycentric(tri: np.ndarray, x: np.ndarray, y: np.ndarray):
    """(l0, l1, l2) of window points (x, y) in the window triangle ``tri``."""
    (ax, ay), (bx, by), (cx, cy) = tri
    d = (by - cy) * (ax - cx) + (cx - bx) * (ay - cy)
    l0 = ((by - cy) * (x - cx) + (cx - bx) * (y - cy)) / d
    l1 = ((cy - ay) * (x - cx) + (ax - cx) * (y - cy)) / d
    return l0, l1, 1 - l0 - l1


def _fragments(scene: SceneBuffers, pieces) -> dict:
    """{pixel index: [(piece index, analytic area)]} of every piece meeting the pixel."""
    W, H = scene.settings.width, scene.settings.height
    frags: dict = {}
    for i, (_, tri, _) in enumerate(pieces):
        x0, y0 = np.floor(tri.min(axis=0)).astype(int)
        x1, y1 = np.ceil(tri.max(axis=0)).astype(int)
        for y in range(max(y0, 0), min(y1, H)):
            xs = np.arange(max(x0, 0), min(x1, W))
            if not len(xs):
                continue
            # a square whose four corners lie inside is covered whole
            inside = np.ones(len(xs), bool)
            for cx, cy in ((0, 0), (1, 0), (0, 1), (1, 1)):
                lam = _barycentric(tri, xs + cx, np.full(len(xs), y + cy, float))
                inside &= (lam[0] >= 0) & (lam[1] >= 0) & (lam[2] >= 0)
            for x, whole in zip(xs, inside):
                area = 1.0 if whole else _clipped_area(tri, float(x), float(y))
                if area > 0:
                    frags.setdefault(y * W + int(x), []).append((i, area))
    return frags


def _fragment_alpha(scene: SceneBuffers, pieces, frags: dict) -> dict:
    """{(pixel, piece): alpha}: the material's opacity where it is translucent, else 1; where a
    texture feeds the opacity, its value at the pixel (sampled as the kernels sample it);
    0 where a cut-out's texture lies below its threshold there (the fragment is not seen)."""
    W = scene.settings.width
    keys = [(pix, i) for pix, here in frags.items() for i, _ in here]
    if not keys:
        return {}
    pix = np.array([k[0] for k in keys])
    tri = np.array([pieces[k[1]][0] for k in keys])
    mat = scene.tri_material[tri]
    translucent = scene.translucent_materials()[mat]
    alpha = np.where(translucent, scene.opacity()[mat], 1.0).astype(np.float64)
    tex = scene.textures
    if tex is not None and len(scene.uv) and len(tex.mat_slots):
        bound = tex.mat_slots[mat, TextureSlot.OPACITY] >= 0
        if bound.any():
            value = slot_values(scene, tri[bound], pix[bound] % W, pix[bound] // W,
                                scene.settings.texture_filter)[TextureSlot.OPACITY][0][:, 0]
            b = tex.mat_slots[mat[bound], TextureSlot.OPACITY]
            threshold = tex.bindings[b, BindingRecord.THRESHOLD]
            cut = np.where(value < threshold * (1 - 1e-6), 0.0, 1.0)      # as cutout.cl decides
            alpha[bound] = np.where(translucent[bound], np.clip(value, 0, 1), cut)
    return dict(zip(keys, alpha))


def _dense_weights(pieces, opacity, frags_here, x: int, y: int, prim, k: int = DENSE) -> tuple:
    """Per piece the weight of its colour, the background's, and whether the pixel is an edge
    (the prims seen front to back differ among the K x K points: a silhouette, not two
    triangles of one mesh meeting), from the K x K points; ``prim``: each piece's prim."""
    g = (np.arange(k) + 0.5) / k
    px, py = np.meshgrid(x + g, y + g)
    px, py = px.ravel(), py.ravel()
    keys, alphas = [], []
    for i, _ in frags_here:
        _, tri, key = pieces[i]
        lam = _barycentric(tri, px, py)
        inside = (lam[0] >= 0) & (lam[1] >= 0) & (lam[2] >= 0)
        keys.append(np.where(inside, lam[0] * key[0] + lam[1] * key[1] + lam[2] * key[2], -np.inf))
        alphas.append(opacity[i])
    keys = np.array(keys)                                   # (F, K^2)
    order = np.argsort(-keys, axis=0, kind="stable")        # nearest first
    T = np.ones(len(px))
    weights = np.zeros(len(frags_here))
    prims = np.array([prim[i] for i, _ in frags_here])
    edge = False
    for rank in range(len(frags_here)):
        f = order[rank]
        here = np.isfinite(keys[f, np.arange(len(px))])
        a = np.asarray(alphas)[f] * here
        seen = np.where((T > 0) & here, prims[f], -1)           # the prim at this depth rank, or none
        edge |= bool(np.any(seen != seen[0]))
        np.add.at(weights, f, T * a)
        T = T * (1 - a)
    n = len(px)
    return weights / n, T.sum() / n, edge


def exact_image(scene: SceneBuffers, centre: bool = False) -> tuple:
    """(colour (H, W, 3) float64 linear, alpha (H, W), edge (H, W) bool: the pixels whose value
    depends on coverage, where some prim covers only part of the square: a silhouette, the
    background beside a surface, not two triangles of one mesh meeting). ``centre``: the
    pixel centres' composite instead (one sample: what the kernels' compositing gives with
    one sample, the transparency rows' reference; ``edge`` is then not computed)."""
    s = scene.settings
    W, H = s.width, s.height
    pieces = _pieces(scene)
    frags = _fragments(scene, pieces)
    alpha_of = _fragment_alpha(scene, pieces, frags)
    prim = scene.prim_of_triangles()[[t for t, _, _ in pieces]] if pieces else np.zeros(0, np.int32)
    # the fragments' weights: analytic for a lone surface, else the dense composite
    rows = []                                                # (pixel, triangle, piece, weight)
    background = np.ones(W * H)
    edge = np.zeros(W * H, bool)
    for pix, here in frags.items():
        x, y = pix % W, pix // W
        opacity = {i: alpha_of[(pix, i)] for i, _ in here}
        if centre:
            weights, bg, _ = _dense_weights(pieces, opacity, here, x, y, prim, k=1)
        elif len(here) == 1:
            (i, area), = here
            weights, bg = np.array([area * opacity[i]]), 1 - area * opacity[i]
            edge[pix] = area < 1 - 1e-12
        else:
            weights, bg, edge[pix] = _dense_weights(pieces, opacity, here, x, y, prim)
        background[pix] = bg
        rows += [(pix, pieces[i][0], i, w) for (i, _), w in zip(here, weights) if w > 0]
    color = np.zeros((W * H, 3))
    color += background[:, None] * np.asarray(s.background, np.float64)
    if rows:
        pix, tri, piece, w = (np.array(c) for c in zip(*rows))
        px, py = pix % W, pix // W
        bary = _centre_barycentrics(scene, tri, px, py)
        c = shade_fragments(scene, tri, bary, px, py)
        np.add.at(color, pix, w[:, None] * c)
    return color.reshape(H, W, 3), (1 - background).reshape(H, W), edge.reshape(H, W)


def _centre_barycentrics(scene: SceneBuffers, tri, px, py) -> np.ndarray:
    """(N, 2) perspective-correct (b1, b2) of the pixel centres in the triangles, moved onto the
    triangle where the centre lies outside it (b >= 0, b1 + b2 <= 1), as the kernels do."""
    b = centre_barycentrics(scene, tri, px, py)
    b1, b2 = np.maximum(b[:, 1], 0), np.maximum(b[:, 2], 0)
    over = b1 + b2 > 1
    total = np.where(over, b1 + b2, 1)
    return np.stack([b1 / total, b2 / total], axis=1)
