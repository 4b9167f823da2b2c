"""Back-face culling by cluster (issue 15): every CLUSTER consecutive triangles share a record,
the bounding sphere of their corners and the cone of their normals, and setup.cl skips the
clusters that the eye sees wholly from behind before it reads a single corner.

A triangle with unit normal n (counter-clockwise = front) and a point p, eye-relative, faces
away where p . n > 0. For every point of the cluster's sphere (centre m, radius R, seen under
at most alpha = asin(R / |m|)) and every normal of its cone (axis a, half-angle theta), the
angle between p and n is at most phi + alpha + theta, with phi the angle between m and a. The
cluster is culled where that is at most 90 degrees less a margin delta: every triangle is then
turned away by delta or more, so the rounding of its snapped corners cannot turn it to the
front (a triangle setup would draw is never culled). With s = sin(theta + delta),
c = cos(theta + delta) and q = sqrt(|m|^2 - R^2) the test is

    m . a >= s q + c R   and   c q > s R     (cos(phi) >= sin(theta + delta + alpha) < 1)

cl/clusters.cl builds the records once per upload and evaluates the test on each in float32
(cluster_faces_away there), a verdict byte per cluster that setup reads; `pack_clusters`
and `faces_away` below are the same in float64, the reference the tests compare them with.
"""

from __future__ import annotations

import numpy as np

from .layout import ClusterRecord
from ..scene import SceneBuffers

CLUSTER = 8                    # triangles a cluster (cl/defs.h CLUSTER)
MARGIN = 0.05                  # sin(delta): how far past edge-on every triangle must face away
NEVER = 2.0                    # CLUSTER_SIN of a cluster that is never culled


def pack_clusters(scene: SceneBuffers) -> np.ndarray:
    """(ceil(T / CLUSTER), ClusterRecord.STRIDE) float32: the clusters' spheres (eye-relative)
    and normal cones, in float64 (cl/clusters.cl computes the same per upload; this is its
    reference). A cluster with a double-sided, degenerate or thin triangle is never culled."""
    R = ClusterRecord
    nt = scene.num_triangles
    n_clusters = -(-nt // CLUSTER)
    out = np.zeros((max(n_clusters, 1), R.STRIDE), np.float64)
    out[:, R.SIN] = NEVER
    if nt == 0:
        return out.astype(np.float32)
    # pad the last cluster with its own last triangle (the same test then)
    idx = np.minimum(np.arange(n_clusters * CLUSTER), nt - 1)
    tri = scene.triangles[idx]
    p = scene.positions - scene.camera.eye                       # eye-relative, in float64
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    u, v = b - a, c - a
    n = np.stack([u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1], u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2],
                  u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]], axis=1)      # the face normals
    n2 = _dot(n, n)
    length = np.sqrt(n2)
    thin = n2 <= 1e-6 * _dot(u, u) * _dot(v, v)                   # a corner angle's sine under 1e-3
    good = np.isfinite(length) & (length > 0) & ~thin & (scene.tri_double_sided[idx] == 0)
    n = (n / np.where(good, length, 1.0)[:, None]).reshape(n_clusters, CLUSTER, 3)
    good = _fold(good.reshape(n_clusters, CLUSTER), np.logical_and)
    axis = _fold(n, np.add)
    axis_len = np.sqrt(_dot(axis, axis))
    good &= axis_len > 1e-6
    axis = axis / np.where(good, axis_len, 1.0)[:, None]
    cos_theta = np.clip(_fold(np.einsum("ckj,cj->ck", n, axis), np.minimum), -1.0, 1.0)
    half = np.arccos(cos_theta) + np.arcsin(MARGIN)
    good &= half < np.pi / 2
    corners = [x.reshape(n_clusters, CLUSTER, 3) for x in (a, b, c)]
    lo = np.minimum.reduce([_fold(x, np.minimum) for x in corners])
    hi = np.maximum.reduce([_fold(x, np.maximum) for x in corners])
    centre = 0.5 * (lo + hi)
    radius = np.maximum.reduce([_fold(np.einsum("ckj,ckj->ck", x - centre[:, None, :], x - centre[:, None, :]), np.maximum)
                                for x in corners])
    radius = np.sqrt(radius)
    radius = radius * (1 + 1e-5) + 1e-30                          # float32's rounding, outwards
    good &= np.isfinite(centre).all(axis=1) & np.isfinite(radius)
    out[:, R.CENTER:R.CENTER + 3] = np.where(good[:, None], centre, 0.0)
    out[:, R.RADIUS] = np.where(good, radius, 0.0)
    out[:, R.AXIS:R.AXIS + 3] = np.where(good[:, None], axis, 0.0)
    out[:, R.SIN] = np.where(good, np.sin(np.minimum(half, np.pi / 2)), NEVER)
    big = float(np.finfo(np.float32).max)
    return np.clip(out, -big, big).astype(np.float32)


def _dot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", x, y)


def _fold(x: np.ndarray, op) -> np.ndarray:
    """op over axis 1 (CLUSTER long) by halving: numpy's reductions over a short middle axis
    are slow."""
    while x.shape[1] > 1:
        x = op(x[:, 0::2], x[:, 1::2])
    return x[:, 0]


def faces_away(records: np.ndarray) -> np.ndarray:
    """(clusters,) bool: the test of cl/raster.h in float64 (eye at the origin)."""
    R = ClusterRecord
    r = records.astype(np.float64)
    m, radius, axis, s = r[:, R.CENTER:R.CENTER + 3], r[:, R.RADIUS], r[:, R.AXIS:R.AXIS + 3], r[:, R.SIN]
    d2 = (m * m).sum(axis=1)
    ok = (s < 1) & (d2 > radius * radius)
    s = np.where(ok, s, 0.0)
    c = np.sqrt(1 - s * s)
    q = np.sqrt(np.where(ok, d2 - radius * radius, 0.0))
    return ok & ((m * axis).sum(axis=1) >= s * q + c * radius) & (c * q > s * radius)
