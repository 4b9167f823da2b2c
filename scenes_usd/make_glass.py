"""Writes scenes_usd/glass.usda, the anti-aliasing and transparency demo (run from the project
root: python scenes_usd/make_demos.py, which calls it; or python scenes_usd/make_glass.py).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from pxr import Sdf, Gf

sys.path.insert(0, str(Path(__file__).resolve().parent))
from make_demos import (HERE, camera, distant_light, grid, instance, material, mesh, new_stage,  # noqa: E402
                        prototype, sphere_light, uv_sphere)


def box(size, center):
    """(positions, triangles, normals) of an axis-aligned box, faces split (flat normals)."""
    c, h = np.asarray(center, float), np.asarray(size, float) / 2
    pos, tris, nrm = [], [], []
    for axis in range(3):
        for sign in (-1, 1):
            n = np.zeros(3)
            n[axis] = sign
            u, v = np.roll(np.eye(3), 1, 0)[axis], np.roll(np.eye(3), 2, 0)[axis]
            if sign < 0:
                u, v = v, u
            base = len(pos)
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                pos.append(c + h * (n + du * u + dv * v))
                nrm.append(n)
            tris += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.array(pos), np.array(tris), np.array(nrm)


def glass():
    """Anti-aliasing and blended transparency: coloured balls behind a glass pane and inside a
    glass ball, thin posts and a slanting wire against the sky, 4 samples a pixel."""
    stage, rs = new_stage(HERE / "glass.usda", (640, 360),
                          globalAmbient=(Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.15, 0.15, 0.15)),
                          background=(Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.55, 0.7, 0.9)),
                          samples=(Sdf.ValueTypeNames.Int, 4))
    camera(stage, rs, (0, 1.6, 6.5), (0, 0.8, 0), focal=32)
    ball = prototype(stage, "Ball", *uv_sphere(rings=16, segments=32))
    for k, (x, c) in enumerate(((-1.6, (0.8, 0.15, 0.1)), (0.0, (0.15, 0.6, 0.2)), (1.6, (0.15, 0.3, 0.85)))):
        m = material(stage, f"/Materials/Ball{k}", c, specular=(0.6, 0.6, 0.6), shininess=60)
        instance(stage, f"/World/Ball{k}", ball, m, translate=(x, 0.6, -0.8), scale=0.6)
    pane = material(stage, "/Materials/Glass", (0.6, 0.75, 0.8), specular=(0.9, 0.9, 0.9), shininess=90, opacity=0.3)
    pp, pt, pn = grid(size=(2.2, 1.6), cells=(1, 1), center=(-0.8, 0.85, 0.6), axis="z")
    mesh(stage, "/World/Pane", pp, pt, pn, pane)
    tinted = material(stage, "/Materials/TintedGlass", (0.9, 0.7, 0.3), specular=(0.9, 0.9, 0.9), shininess=90,
                      opacity=0.45)
    instance(stage, "/World/GlassBall", ball, tinted, translate=(0.45, 0.55, 1.3), scale=0.5)   # over the pane
    post = material(stage, "/Materials/Post", (0.25, 0.22, 0.2), specular=(0.2, 0.2, 0.2), shininess=20)
    for k, x in enumerate((-3.0, -2.4, 2.4, 3.0)):
        mesh(stage, f"/World/Post{k}", *box((0.04, 3.2, 0.04), (x, 1.6, -2.0)), post)
    wp = np.array([[-3.0, 2.9, -2.0], [3.0, 2.5, -2.0], [3.0, 2.52, -2.0], [-3.0, 2.92, -2.0]])
    mesh(stage, "/World/Wire", wp, [(0, 1, 2), (0, 2, 3)], [(0, 0, 1)] * 4, post, double_sided=True)
    floor_m = material(stage, "/Materials/Floor", (0.55, 0.55, 0.5), specular=(0.1, 0.1, 0.1), shininess=10)
    fp, ft, fn = grid(size=(12, 10), cells=(12, 10), axis="y")
    mesh(stage, "/World/Floor", fp, ft, fn, floor_m)
    sphere_light(stage, "/Lights/Key", (3, 5, 4), (1, 1, 1), intensity=22)
    distant_light(stage, "/Lights/Fill", (0.5, -0.4, -1), (0.3, 0.3, 0.35))
    stage.GetRootLayer().Save()


if __name__ == "__main__":
    glass()
