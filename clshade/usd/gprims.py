"""Implicit surfaces (Cube, Sphere, Cylinder, Cone, Capsule, Plane) as polygon meshes, the way
UsdImaging tessellates them for Storm (its GeomUtil mesh generators at their default counts:
10 segments around the axis, 10 divisions along a sphere, 4 per capsule cap).

Each generator returns a ``Polys``: points (N, 3) float64 in the prim's space, face vertex
counts and indices (counter-clockwise seen from outside: right-handed, normals outward), and a
normal per face-vertex corner: smooth on curved surfaces, flat on caps and cube faces. Built
around +Z and turned to the prim's ``axis`` by a cyclic change of basis (which keeps the
handedness).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

RADIAL = 10            # segments around the axis (UsdImaging's numRadial)
SPHERE_AXIAL = 10      # divisions from pole to pole (numAxial)
CAPSULE_CAP_AXIAL = 4  # divisions of each hemisphere (numCapAxial)


@dataclass(frozen=True)
class Polys:
    points: np.ndarray          # (N, 3) float64
    counts: np.ndarray          # (F,) int64
    indices: np.ndarray         # (sum counts,) int64
    corner_normals: np.ndarray  # (sum counts, 3) float64, unit


def _ring_angles(n=RADIAL):
    a = 2 * math.pi * np.arange(n) / n
    return np.cos(a), np.sin(a)


class _Builder:
    """Points with their normals; faces as lists of point indices (the corner's normal is the
    point's normal, so a flat cap gets points of its own)."""

    def __init__(self):
        self.pts, self.nrm, self.faces = [], [], []

    def ring(self, radius, z, normals) -> int:
        """A ring of RADIAL points at height z; normals (RADIAL, 3). Returns the first index."""
        c, s = _ring_angles()
        first = len(self.pts)
        for i in range(RADIAL):
            self.pts.append((radius * c[i], radius * s[i], z))
            self.nrm.append(normals[i])
        return first

    def point(self, p, n) -> int:
        self.pts.append(p)
        self.nrm.append(n)
        return len(self.pts) - 1

    def band(self, lo: int, hi: int):
        """Quads between two rings (lo below hi), counter-clockwise seen from outside."""
        for i in range(RADIAL):
            j = (i + 1) % RADIAL
            self.faces.append([lo + i, lo + j, hi + j, hi + i])

    def fan(self, ring: int, pole: int, top: bool):
        for i in range(RADIAL):
            j = (i + 1) % RADIAL
            self.faces.append([ring + i, ring + j, pole] if top else [ring + j, ring + i, pole])

    def polys(self) -> Polys:
        pts, nrm = np.array(self.pts, np.float64), np.array(self.nrm, np.float64)
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
        idx = np.array([i for f in self.faces for i in f], np.int64)
        return Polys(pts, np.array([len(f) for f in self.faces], np.int64), idx, nrm[idx])


def _radial(z_component=0.0, scale=1.0):
    c, s = _ring_angles()
    return np.stack([c * scale, s * scale, np.full(RADIAL, z_component)], axis=1)


def sphere(radius: float) -> Polys:
    b = _Builder()
    bottom = b.point((0.0, 0.0, -radius), (0.0, 0.0, -1.0))
    rings = []
    for k in range(1, SPHERE_AXIAL):
        lat = (k / SPHERE_AXIAL - 0.5) * math.pi
        rings.append(b.ring(radius * math.cos(lat), radius * math.sin(lat),
                            _radial(math.sin(lat), math.cos(lat))))
    top = b.point((0.0, 0.0, radius), (0.0, 0.0, 1.0))
    b.fan(rings[0], bottom, top=False)
    for lo, hi in zip(rings, rings[1:]):
        b.band(lo, hi)
    b.fan(rings[-1], top, top=True)
    return b.polys()


def _capped_side(b: _Builder, r_bottom: float, r_top: float, height: float):
    """The side of a cylinder or cone (radii at z = -h/2 and +h/2) with flat caps of their own
    points; a cone's apex (radius 0) is a ring of coincident points, as GeomUtil makes it."""
    h2 = height / 2
    slope = (r_bottom - r_top) / height if height else 0.0
    side_n = _radial(slope)                      # outward, tilted up for a cone
    down, up = np.tile((0.0, 0.0, -1.0), (RADIAL, 1)), np.tile((0.0, 0.0, 1.0), (RADIAL, 1))
    bottom_centre = b.point((0.0, 0.0, -h2), (0.0, 0.0, -1.0))
    cap_lo = b.ring(r_bottom, -h2, down)
    side_lo = b.ring(r_bottom, -h2, side_n)
    side_hi = b.ring(r_top, h2, side_n)
    b.fan(cap_lo, bottom_centre, top=False)
    b.band(side_lo, side_hi)
    if r_top > 0:
        cap_hi = b.ring(r_top, h2, up)
        top_centre = b.point((0.0, 0.0, h2), (0.0, 0.0, 1.0))
        b.fan(cap_hi, top_centre, top=True)


def cylinder(radius: float, height: float, radius_top: float | None = None) -> Polys:
    b = _Builder()
    _capped_side(b, radius, radius if radius_top is None else radius_top, height)
    return b.polys()


def cone(radius: float, height: float) -> Polys:
    b = _Builder()
    _capped_side(b, radius, 0.0, height)
    return b.polys()


def capsule(radius: float, height: float) -> Polys:
    """A cylinder of ``height`` between two hemispheres of ``radius``."""
    b = _Builder()
    h2 = height / 2
    bottom = b.point((0.0, 0.0, -(radius + h2)), (0.0, 0.0, -1.0))
    rings = []
    for k in range(1, CAPSULE_CAP_AXIAL + 1):            # bottom hemisphere, up to the equator
        lat = -0.5 * math.pi * (1 - k / CAPSULE_CAP_AXIAL)
        rings.append(b.ring(radius * math.cos(lat), -h2 + radius * math.sin(lat),
                            _radial(math.sin(lat), math.cos(lat))))
    for k in range(CAPSULE_CAP_AXIAL):                   # top hemisphere, from the equator
        lat = 0.5 * math.pi * k / CAPSULE_CAP_AXIAL
        rings.append(b.ring(radius * math.cos(lat), h2 + radius * math.sin(lat),
                            _radial(math.sin(lat), math.cos(lat))))
    top = b.point((0.0, 0.0, radius + h2), (0.0, 0.0, 1.0))
    b.fan(rings[0], bottom, top=False)
    for lo, hi in zip(rings, rings[1:]):
        b.band(lo, hi)
    b.fan(rings[-1], top, top=True)
    return b.polys()


def cube(size: float) -> Polys:
    h = size / 2
    pts = np.array([[x, y, z] for z in (-h, h) for y in (-h, h) for x in (-h, h)], np.float64)
    # point i has x = bit 0, y = bit 1, z = bit 2; faces counter-clockwise seen from outside
    faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    normals = [(0, 0, -1), (0, 0, 1), (0, -1, 0), (0, 1, 0), (-1, 0, 0), (1, 0, 0)]
    idx = np.array(faces, np.int64).ravel()
    return Polys(pts, np.full(6, 4, np.int64), idx, np.repeat(np.array(normals, np.float64), 4, axis=0))


def plane(width: float, length: float) -> Polys:
    """A quad in the XY plane (width along X, length along Y), facing +Z."""
    w, l_ = width / 2, length / 2
    pts = np.array([[-w, -l_, 0], [w, -l_, 0], [w, l_, 0], [-w, l_, 0]], np.float64)
    return Polys(pts, np.array([4], np.int64), np.arange(4, dtype=np.int64), np.tile((0.0, 0.0, 1.0), (4, 1)))


def to_axis(polys: Polys, axis: str) -> Polys:
    """Turn a +Z-aligned surface to ``axis`` (X, Y or Z) by a cyclic change of basis."""
    # the generator's (u, v, w) with w along the axis becomes: X: (w, u, v); Y: (v, w, u)
    perm = {"Z": [0, 1, 2], "X": [2, 0, 1], "Y": [1, 2, 0]}[axis]
    return Polys(polys.points[:, perm], polys.counts, polys.indices, polys.corner_normals[:, perm])


IMPLICIT_TYPES = ("Cube", "Sphere", "Cylinder", "Cylinder_1", "Cone", "Capsule", "Capsule_1", "Plane")
