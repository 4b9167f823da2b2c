"""The float64 reference of texture sampling (docs/spec.md §7), written to be read.

- ``st_at(scene, tri, px, py)``: st and its derivatives per pixel step, exactly, from the
  triangle's clip-space corners (2D homogeneous interpolation).
- ``sample(textures, b, st)``: binding b at those coordinates, filtered nearest, bilinear or
  trilinear from the same 8-bit texels the kernels read.
- ``footprint_mean(...)``: the exact value the report measures against: the mean of the
  level-0 texture over the pixel's square, from n x n bilinear lookups.
- ``slot_values(scene, tri, px, py, filter)``: every textured slot's value at the pixels.
"""

from __future__ import annotations

import numpy as np

from ..scene import Projection, SceneBuffers
from ..scene.textures import BindingRecord as R
from ..scene.textures import Channel, TextureFilter, TextureSlot, Wrap, srgb_decode

FOOTPRINT = "footprint"          # the filter name of the exact value


def _clip_corners(scene: SceneBuffers, tri: np.ndarray) -> np.ndarray:
    """(N, 3, 3): each triangle's corners as (x_clip, y_clip, w_clip)."""
    corners = scene.triangles[tri]                                   # (N, 3)
    clip = scene.camera.world_to_clip(scene.positions[corners.ravel()]).reshape(-1, 3, 4)
    w = clip[..., 3] if scene.camera.projection == Projection.PERSPECTIVE else np.ones(clip.shape[:2])
    return np.stack([clip[..., 0], clip[..., 1], w], axis=-1)


def st_at(scene: SceneBuffers, tri: np.ndarray, x: np.ndarray, y: np.ndarray) -> dict:
    """st at window points (x, y) (pixel units, y down; a pixel centre is i + 0.5) of triangles
    ``tri``, with d/dx and d/dy per pixel: st = sum E_i st_i / sum E_i, E_i = (c_j x c_k) . P."""
    width, height = scene.settings.width, scene.settings.height
    c = _clip_corners(scene, tri)
    uv = scene.uv[scene.triangles[tri]].astype(np.float64)          # (N, 3, 2)
    P = np.stack([x / width * 2 - 1, 1 - y / height * 2, np.ones_like(x)], axis=-1)
    g = np.stack([np.cross(c[:, (i + 1) % 3], c[:, (i + 2) % 3]) for i in range(3)], axis=1)   # (N, 3, 3)
    E = np.einsum("nic,nc->ni", g, P)
    D = E.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        st = np.einsum("ni,nik->nk", E, uv) / D[:, None]
        dx = np.einsum("ni,nik->nk", g[..., 0], uv - st[:, None]) / D[:, None] * (2 / width)
        dy = np.einsum("ni,nik->nk", g[..., 1], uv - st[:, None]) / D[:, None] * (-2 / height)
    ok = np.isfinite(st).all(axis=1) & np.isfinite(dx).all(axis=1) & np.isfinite(dy).all(axis=1)
    zero = lambda a: np.where(ok[:, None], a, 0.0)  # noqa: E731
    return {"st": zero(st), "dx": zero(dx), "dy": zero(dy)}


# ------------------------------------------------------------------------------------------------
# Texels
# ------------------------------------------------------------------------------------------------

def _level(textures, b: int, k: int) -> np.ndarray:
    """Level k of binding b's image as (h, w, 4) float64, decoded (alpha raw)."""
    row = textures.bindings[b]
    first, w, h, _ = textures.levels[int(row[R.LEVEL0]) + k]
    a = textures.texels[first:first + w * h].reshape(h, w, 4).astype(np.float64) / 255
    if row[R.DECODE]:
        a[..., :3] = srgb_decode(a[..., :3])
    return a


def _wrap(i: np.ndarray, n: int, mode: int):
    """(index within [0, n), inside) of integer texel indices i under a wrap mode."""
    if mode == Wrap.REPEAT:
        return np.mod(i, n), np.ones(i.shape, bool)
    if mode == Wrap.MIRROR:
        m = np.mod(i, 2 * n)
        return np.where(m >= n, 2 * n - 1 - m, m), np.ones(i.shape, bool)
    inside = (i >= 0) & (i < n)
    return np.clip(i, 0, n - 1), inside if mode == Wrap.BLACK else np.ones(i.shape, bool)


def _lookup(img: np.ndarray, s, t, wrap, nearest: bool) -> np.ndarray:
    """(N, 4) texels of one level at st, nearest or bilinear (texel centres at half-integers)."""
    h, w = img.shape[:2]
    x, y = s * w, t * h

    def texel(i, j):
        (ii, ok_i), (jj, ok_j) = _wrap(i, w, wrap[0]), _wrap(j, h, wrap[1])
        return img[jj, ii] * (ok_i & ok_j)[:, None]
    if nearest:
        return texel(np.floor(x).astype(np.int64), np.floor(y).astype(np.int64))
    x, y = x - 0.5, y - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    i, j = x0.astype(np.int64), y0.astype(np.int64)
    return ((1 - fx) * (1 - fy) * texel(i, j) + fx * (1 - fy) * texel(i + 1, j)
            + (1 - fx) * fy * texel(i, j + 1) + fx * fy * texel(i + 1, j + 1))


def _transform(row, st):
    A = row[R.XFORM:R.XFORM + 6].reshape(2, 3)
    return st @ A[:, :2].T + A[:, 2]


def _value(row, texel: np.ndarray) -> np.ndarray:
    """scale * (rgb, or one channel for all three) + bias."""
    ch = int(row[R.CHANNEL])
    v = texel[:, :3] if ch == Channel.RGB else np.repeat(texel[:, ch:ch + 1], 3, axis=1)
    return row[R.SCALE:R.SCALE + 3] * v + row[R.BIAS:R.BIAS + 3]


def _reduced(st, wrap):
    """Coordinates far from the origin brought near it where that changes no texel (as the
    kernels do, so that float32 keeps them exact): repeat modulo 1, mirror modulo 2."""
    out = np.array(st, np.float64)
    for a in range(2):
        if wrap[a] == Wrap.REPEAT:
            out[:, a] = out[:, a] - np.floor(out[:, a])
        elif wrap[a] == Wrap.MIRROR:
            out[:, a] = out[:, a] - 2 * np.floor(out[:, a] / 2)
        else:
            out[:, a] = np.clip(out[:, a], -1, 2)
    return out


def sample(textures, b: int, frame: dict, filt: TextureFilter) -> np.ndarray:
    """(N, 3) value of binding b at the pixels of ``frame`` (st_at's output)."""
    row = textures.bindings[b]
    wrap = (int(row[R.WRAP_S]), int(row[R.WRAP_T]))
    st = _reduced(_transform(row, frame["st"]), wrap)
    s, t = st[:, 0], st[:, 1]
    if filt != TextureFilter.TRILINEAR:
        return _value(row, _lookup(_level(textures, b, 0), s, t, wrap, filt == TextureFilter.NEAREST))
    A = row[R.XFORM:R.XFORM + 6].reshape(2, 3)[:, :2]
    img0 = _level(textures, b, 0)
    size = np.array([img0.shape[1], img0.shape[0]], np.float64)
    dx, dy = frame["dx"] @ A.T * size, frame["dy"] @ A.T * size            # in level-0 texels
    rho = np.maximum(np.linalg.norm(dx, axis=1), np.linalg.norm(dy, axis=1))
    top = int(row[R.LEVELS]) - 1
    with np.errstate(divide="ignore"):
        lod = np.clip(np.log2(rho), 0, top)                                # level of detail
    lo = np.floor(lod).astype(np.int64)
    frac = (lod - lo)[:, None]
    out = np.zeros((len(s), 4))
    for k in np.unique(lo):
        sel = lo == k
        c0 = _lookup(_level(textures, b, k), s[sel], t[sel], wrap, False)
        c1 = _lookup(_level(textures, b, min(k + 1, top)), s[sel], t[sel], wrap, False)
        out[sel] = (1 - frac[sel]) * c0 + frac[sel] * c1
    return _value(row, out)


def footprint_mean(scene: SceneBuffers, b: int, tri, px, py, n: int = 16) -> np.ndarray:
    """(N, 3) mean value of binding b over each pixel's square (px, py integer pixels), from
    n x n bilinear level-0 lookups on the pixel's triangle's plane."""
    textures = scene.textures
    row = textures.bindings[b]
    wrap = (int(row[R.WRAP_S]), int(row[R.WRAP_T]))
    img = _level(textures, b, 0)
    total = np.zeros((len(tri), 3))
    offsets = (np.arange(n) + 0.5) / n
    for oy in offsets:
        for ox in offsets:
            st = st_at(scene, tri, px + ox, py + oy)["st"]
            st = _reduced(_transform(row, st), wrap)
            total += _value(row, _lookup(img, st[:, 0], st[:, 1], wrap, False))
    return total / (n * n)


def slot_values(scene: SceneBuffers, tri: np.ndarray, px: np.ndarray, py: np.ndarray, filt) -> dict:
    """{slot: (values (N, 3), mask (N,))} for the textured slots of the pixels' materials;
    ``filt`` a TextureFilter or FOOTPRINT (the exact mean)."""
    textures = scene.textures
    if textures is None or not textures.num_bindings or not len(scene.uv):
        return {}
    slots = textures.mat_slots[scene.tri_material[tri]]                    # (N, NUM_SLOTS)
    frame = st_at(scene, tri, px + 0.5, py + 0.5) if filt != FOOTPRINT else None
    out = {}
    for slot in TextureSlot:
        has = slots[:, slot] >= 0
        if not np.any(has):
            continue
        values = np.zeros((len(tri), 3))
        for b in np.unique(slots[has, slot]):
            sel = slots[:, slot] == b
            if filt == FOOTPRINT:
                values[sel] = footprint_mean(scene, int(b), tri[sel], px[sel], py[sel])
            else:
                values[sel] = sample(textures, int(b), {k: v[sel] for k, v in frame.items()}, filt)
        out[TextureSlot(slot)] = (values, has)
    return out
