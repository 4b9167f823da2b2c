"""The AOVs in float64 (docs/spec.md §8): what the kernels' aov.cl computes, from a
visibility (each pixel's triangle and barycentrics) read back or from the reference rasterizer."""

from __future__ import annotations

import numpy as np

from ..scene import SceneBuffers


def aovs(scene: SceneBuffers, vis_tri: np.ndarray, vis_bary: np.ndarray) -> tuple:
    """(depth (H, W), unit normal (H, W, 3), prim id (H, W)): the distance along the camera's
    viewing direction of the point the pixel sees (+Inf on the background), the normal
    interpolated there and made unit (0 where it is 0, and on the background), the triangle's
    prim (-1 on the background)."""
    covered = vis_tri >= 0
    t = np.where(covered, vis_tri, 0)
    corners = scene.triangles[t]                                  # (H, W, 3)
    b1, b2 = vis_bary[..., 0].astype(np.float64), vis_bary[..., 1].astype(np.float64)
    w = np.stack([1 - b1 - b2, b1, b2], axis=-1)[..., None]       # (H, W, 3, 1)
    p = (scene.positions[corners] * w).sum(axis=2)
    depth = np.where(covered, (p - scene.camera.eye) @ scene.camera.forward, np.inf)
    n = (scene.normals[corners].astype(np.float64) * w).sum(axis=2)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    normal = np.where(covered[..., None] & (length > 0), n / np.where(length > 0, length, 1), 0.0)
    prim = np.where(covered, scene.prim_of_triangles()[t], -1)
    return depth, normal, prim
