"""Fog factor tables: their range, their interpolation error bound, and the size a tolerance needs.

A table of N samples of f, evenly spaced over the distances the camera can see [z0, z1]
(docs/spec.md §4), is looked up with linear interpolation. For a function with a continuous
second derivative, linear interpolation on a step h errs by at most h^2/8 max|f''| (the
classic bound), so:

- exp:   f'' = d^2 e^{-d z},                 max over [z0, z1] is d^2 e^{-d z0}
- exp2:  f'' = d^2 (4u^2 - 2) e^{-u^2}, u = d z; |.| peaks at u = 0 (2 d^2) and at
         u = sqrt(3/2) (4 e^{-3/2} d^2), and is monotone between, so its maximum over the
         interval is at an end or at sqrt(3/2)
- linear: f is piecewise linear; only a kink (at z_start or z_end) inside the range errs,
          by at most h |slope change| / 4 = h / (4 |z_end - z_start|); a step (start = end)
          inside the range errs by up to 1 whatever N is, so no table meets a tolerance < 1.

``table_size(fog, z0, z1, tolerance)`` inverts these bounds; 0 (exact evaluation) where no
table up to MAX_TABLE meets the tolerance.
"""

from __future__ import annotations

import math

from . import Camera, Fog, FogDistance, FogMode

MAX_TABLE = 1 << 22


def table_range(camera: Camera, fog: Fog) -> tuple[float, float]:
    """[z0, z1]: from the near clipping distance to the largest visible distance."""
    z1 = camera.max_visible_distance(fog.distance == FogDistance.RADIAL)
    return float(camera.near), float(max(z1, camera.near * (1 + 1e-6)))


def fitted_fog(fog: Fog, camera: Camera, positions) -> Fog:
    """Fog parameters fitted to the depths [z_near, z_far] at which the camera sees the scene's
    vertices (docs/spec.md §5): linear start = z_near, end = z_far; exp density 2 / z_far;
    exp2 density sqrt(2) / z_far (f at the far side is e^-2)."""
    import dataclasses

    import numpy as np
    clip = camera.world_to_clip(positions) if len(positions) else np.zeros((0, 4))
    w = clip[:, 3]
    inside = (np.abs(clip[:, 0]) <= w) & (np.abs(clip[:, 1]) <= w) & (np.abs(clip[:, 2]) <= w)
    rel = np.asarray(positions, np.float64) - camera.eye if len(positions) else np.zeros((0, 3))
    z = (np.linalg.norm(rel, axis=1) if fog.distance == FogDistance.RADIAL else rel @ camera.forward)
    z = z[inside] if np.any(inside) else np.clip(z, camera.near, camera.far)
    z_near, z_far = (float(z.min()), float(z.max())) if len(z) else (camera.near, camera.far)
    z_far = max(z_far, z_near * (1 + 1e-6), 1e-30)
    if fog.mode == FogMode.LINEAR:
        return dataclasses.replace(fog, start=z_near, end=z_far, fitted=True)
    density = (2.0 if fog.mode == FogMode.EXP else math.sqrt(2.0)) / z_far
    return dataclasses.replace(fog, density=density, fitted=True)


def _exp2_g(u: float) -> float:
    return abs(4 * u * u - 2) * math.exp(-u * u)


def max_second_derivative(fog: Fog, z0: float, z1: float) -> float:
    d = float(fog.density)
    if fog.mode == FogMode.EXP:
        return d * d * math.exp(-d * max(z0, 0.0))
    if fog.mode == FogMode.EXP2:
        u0, u1 = sorted((abs(d * z0), abs(d * z1)))
        if z0 < 0 < z1:
            u0 = 0.0
        g = max(_exp2_g(u0), _exp2_g(u1))
        if u0 < math.sqrt(1.5) < u1:
            g = max(g, _exp2_g(math.sqrt(1.5)))
        return d * d * g
    return 0.0


def error_bound(fog: Fog, z0: float, z1: float, n: int) -> float:
    """Largest |f_table(z) - f(z)| over the range for a table of n >= 2 samples."""
    h = (z1 - z0) / (n - 1)
    if fog.mode == FogMode.LINEAR:
        kinks = [k for k in (fog.start, fog.end) if z0 < k < z1]
        if not kinks:
            return 0.0
        if fog.end == fog.start:
            return 1.0
        return h / (4 * abs(fog.end - fog.start))
    return h * h / 8 * max_second_derivative(fog, z0, z1)


def table_size(fog: Fog, z0: float, z1: float, tolerance: float) -> int:
    """Smallest N >= 2 whose bound is within ``tolerance``; 0 (exact) if none up to MAX_TABLE."""
    if fog.mode == FogMode.NONE:
        return 0
    if error_bound(fog, z0, z1, 2) <= tolerance:
        return 2
    span = z1 - z0
    if fog.mode == FogMode.LINEAR:
        if fog.end == fog.start:
            return 0
        steps = span / (4 * abs(fog.end - fog.start) * tolerance)
    else:
        steps = span * math.sqrt(max_second_derivative(fog, z0, z1) / (8 * tolerance))
    if not steps < MAX_TABLE:                  # (a tiny tolerance: steps overflow to inf or beyond any table)
        return 0
    n = int(math.ceil(steps)) + 1
    while n > 2 and error_bound(fog, z0, z1, n - 1) <= tolerance:   # guard ceil() rounding
        n -= 1
    while error_bound(fog, z0, z1, n) > tolerance and n <= MAX_TABLE:
        n += 1
    return n if n <= MAX_TABLE else 0


def resolved_table_size(camera: Camera, fog: Fog) -> int:
    """The table size a frame uses: --fog-tolerance's choice if set, else table_size; 0 = exact."""
    if fog.mode == FogMode.NONE:
        return 0
    n = fog.table_size
    if fog.tolerance > 0:
        z0, z1 = table_range(camera, fog)
        n = table_size(fog, z0, z1, fog.tolerance)
    return n if n >= 2 else 0
