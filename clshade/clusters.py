"""Clusters of consecutive triangles with a bounding sphere and a normal cone, so that a
cluster wholly outside the frustum or wholly facing away is dropped before any of its
triangles is set up (kernels/setup.cl cull_clusters).

    bounds = cluster_bounds(scene)        # (C, CLUSTER_STRIDE) float64, eye-relative

A cluster faces away when every triangle in it does at every point: with its unit normals n
within angle alpha of the axis a, and its points within r of the centre c (eye-relative, the
eye at the origin), n . (q - eye) >= n . c - r >= |c| cos(theta + alpha) - r, theta the angle
between a and c; so it is dropped where

    (a . c) cos(alpha) - sqrt(|c|^2 - (a . c)^2) sin(alpha) >= r + margin,

the margin (1e-4 |c|) keeping a cluster of nearly edge-on triangles, whose snapped windings
the setup stage decides. Clusters with double-sided triangles, or whose normals spread over
90 degrees or more, have no cone.
"""

from __future__ import annotations

import numpy as np

CLUSTER = 64               # triangles per cluster (triangle t is in cluster t / CLUSTER)


class ClusterRecord:
    """One cluster's bounds, in reals (defs.h CLUSTER_*)."""
    CENTER = 0             # 3: eye-relative
    RADIUS = 3
    AXIS = 4               # 3: the normal cone's axis (unit)
    COS = 7                # cos(alpha), sin(alpha) of the cone's half angle; COS = -2: no cone
    SIN = 8
    STRIDE = 9


def cluster_bounds(scene) -> np.ndarray:
    R = ClusterRecord
    tris = scene.triangles
    T = len(tris)
    C = -(-T // CLUSTER)
    out = np.zeros((max(C, 1), R.STRIDE))
    out[:, R.COS] = -2.0
    if T == 0:
        return out
    pad = C * CLUSTER - T
    idx = np.concatenate([np.arange(T), np.full(pad, T - 1)]).reshape(C, CLUSTER)
    P = (scene.positions - scene.camera.eye)[tris[idx]]                       # (C, K, 3, 3)
    lo, hi = P.min(axis=(1, 2)), P.max(axis=(1, 2))
    center = (lo + hi) / 2
    radius = np.sqrt(((P - center[:, None, None]) ** 2).sum(axis=-1)).max(axis=(1, 2))
    out[:, R.CENTER:R.CENTER + 3], out[:, R.RADIUS] = center, radius * (1 + 1e-6)
    n = np.cross(P[:, :, 1] - P[:, :, 0], P[:, :, 2] - P[:, :, 0])             # (C, K, 3)
    length = np.linalg.norm(n, axis=-1)
    ok = length > 0
    n = np.where(ok[..., None], n / np.where(ok, length, 1)[..., None], 0.0)
    axis = n.sum(axis=1)
    alen = np.linalg.norm(axis, axis=-1)
    axis = np.where(alen[:, None] > 0, axis / np.where(alen > 0, alen, 1)[:, None], 0.0)
    cos = np.where(ok, np.einsum("ckd,cd->ck", n, axis), 1.0).min(axis=1)
    two_sided = scene.tri_double_sided[idx].any(axis=1)
    has_cone = (cos > 1e-3) & (alen > 0) & ~two_sided & ok.any(axis=1)
    out[:, R.AXIS:R.AXIS + 3] = axis
    out[:, R.COS] = np.where(has_cone, cos, -2.0)
    out[:, R.SIN] = np.where(has_cone, np.sqrt(np.maximum(0.0, 1 - cos * cos)), 0.0)
    return out


def frustum_planes(clip_matrix: np.ndarray) -> np.ndarray:
    """(6, 4) the planes (normal, offset) of the clip volume -w <= x, y, z <= w in eye-relative
    world space, normalised: a point x is inside where n . x + d >= 0 for all six."""
    M = np.asarray(clip_matrix, np.float64)
    planes = np.array([M[3] + M[0], M[3] - M[0], M[3] + M[1], M[3] - M[1], M[3] + M[2], M[3] - M[2]])
    norm = np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
    return planes / np.where(norm > 0, norm, 1.0)
