"""Procedural meshes for tests, benchmarks and demo scenes (plain numpy, no pxr)."""

from __future__ import annotations

import numpy as np


def uv_sphere(center=(0.0, 0.0, 0.0), radius=1.0, rings=16, segments=32):
    """(positions (V, 3), triangles (T, 3), normals (V, 3)) of a UV sphere, CCW outward."""
    theta = np.linspace(0, np.pi, rings + 1)
    phi = np.linspace(0, 2 * np.pi, segments + 1)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(th) * np.cos(ph), np.cos(th), -np.sin(th) * np.sin(ph)], axis=-1).reshape(-1, 3)
    pos = np.asarray(center, np.float64) + radius * n
    idx = np.arange((rings + 1) * (segments + 1)).reshape(rings + 1, segments + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    tris = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])
    # drop the degenerate triangles at the poles
    p = pos[tris]
    area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    tris = tris[area > 1e-12 * radius * radius]
    return pos, tris.astype(np.int32), n


def grid(size=(2.0, 2.0), cells=(1, 1), center=(0.0, 0.0, 0.0), axis="y"):
    """A flat grid of quads facing +axis ('y': the floor, 'z': a wall facing the viewer)."""
    nx, ny = cells
    u = np.linspace(-size[0] / 2, size[0] / 2, nx + 1)
    v = np.linspace(-size[1] / 2, size[1] / 2, ny + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    zeros = np.zeros_like(uu)
    if axis == "y":
        pos = np.stack([uu, zeros, -vv], axis=-1)
        normal = (0.0, 1.0, 0.0)
    else:
        pos = np.stack([uu, vv, zeros], axis=-1)
        normal = (0.0, 0.0, 1.0)
    pos = pos.reshape(-1, 3) + np.asarray(center, np.float64)
    idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int32)
    return pos, tris, np.tile(np.asarray(normal), (len(pos), 1))
