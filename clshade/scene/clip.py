"""A camera's clipping planes (UsdGeomCamera ``clippingPlanes``), applied to the geometry.

A plane (a, b, c, d) keeps the points where a x + b y + c z + d >= 0. Each triangle is clipped
exactly, on the host, before anything is uploaded: a triangle wholly on the kept side stays as
it is, one wholly outside goes, and one that straddles the plane becomes one or two triangles
whose new corners interpolate position, normal and colour along the cut edges. The kernels and
the reference then see the same clipped geometry.
"""

from __future__ import annotations

import numpy as np


def clip_geometry(geo: dict, planes) -> dict:
    """The SceneBuffers geometry fields of ``geo`` clipped by every world-space plane."""
    for plane in planes:
        geo = _clip_one(geo, np.asarray(plane, np.float64))
    return geo


def _clip_one(geo: dict, plane: np.ndarray) -> dict:
    P, T = geo["positions"], geo["triangles"]
    s = P @ plane[:3] + plane[3]                              # signed distance of every vertex
    inside = s[T] >= 0                                        # (T, 3)
    n_in = inside.sum(axis=1)
    keep = T[n_in == 3]
    tri_fields = [f for f in ("tri_material", "tri_shading", "tri_double_sided", "tri_prim") if f in geo]
    kept = {f: geo[f][n_in == 3] for f in tri_fields}

    # straddling triangles, rotated (cyclically: the winding is kept) so that corner 0 is the
    # odd one out: inside when one corner is, outside when two are
    cut = np.nonzero((n_in == 1) | (n_in == 2))[0]
    one_in = n_in[cut] == 1
    odd = np.where(one_in, np.argmax(inside[cut], axis=1), np.argmin(inside[cut], axis=1))
    order = (odd[:, None] + np.arange(3)[None, :]) % 3
    C = np.take_along_axis(T[cut], order, axis=1)             # (K, 3): odd, next, next
    vertex_fields = [f for f in ("positions", "normals", "colors", "uv", "vertex_material")
                     if f in geo and len(geo[f]) == len(P)]
    new = {f: [geo[f]] for f in vertex_fields}
    base = len(P)

    def cut_point(a, b):
        """New vertices on edges a -> b where the plane crosses (indices, appended)."""
        t = (s[a] / (s[a] - s[b]))[:, None]
        for f in vertex_fields:
            va, vb = geo[f][a], geo[f][b]
            value = va if f == "vertex_material" else va + (vb - va) * t.astype(va.dtype)
            new[f].append(value)
        nonlocal base
        idx = np.arange(base, base + len(a))
        base += len(a)
        return idx

    o, n1, n2 = C[:, 0], C[:, 1], C[:, 2]
    e1, e2 = cut_point(o, n1), cut_point(o, n2)               # where the cut crosses the two edges
    tris = [keep]
    fields = {f: [kept[f]] for f in tri_fields}
    # one corner inside: the triangle (odd, e1, e2)
    tris.append(np.stack([o, e1, e2], axis=1)[one_in])
    # two inside: the quad (e1, n1, n2, e2) as two triangles
    two = ~one_in
    tris.append(np.stack([e1, n1, n2], axis=1)[two])
    tris.append(np.stack([e1, n2, e2], axis=1)[two])
    for f in tri_fields:
        fields[f] += [geo[f][cut][one_in], geo[f][cut][two], geo[f][cut][two]]
    out = dict(geo)
    for f in vertex_fields:
        out[f] = np.concatenate(new[f]).astype(geo[f].dtype)
    if "normals" in vertex_fields:
        n = out["normals"].astype(np.float64)
        length = np.linalg.norm(n, axis=1, keepdims=True)
        out["normals"] = np.where(length > 0, n / np.where(length > 0, length, 1), 0).astype(geo["normals"].dtype)
    out["triangles"] = np.concatenate(tris).astype(T.dtype)
    for f in tri_fields:
        out[f] = np.concatenate(fields[f]).astype(geo[f].dtype)
    return out
