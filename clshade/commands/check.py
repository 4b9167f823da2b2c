"""`clshade check`: stiff and extreme scenes against the float64 reference (README: numerically stable).

Each case is a small generated scene. clshade renders it in single precision; the reference
(``reference.shade_visibility``, float64) shades the same visibility buffer. The error is
measured on clshade's colours before quantisation, in 8-bit steps (1 step = 1/255).

The bound is docs/spec.md §1's precision clause: within one step of the exact value *wherever
the exact value's own sensitivity allows it*. The sensitivity is measured, not guessed: the
reference is shaded again with each pixel's barycentrics and each light's position and
direction moved by ``EPS`` (relative; about what float32 carries), and the spread of those answers is added to the one-step bound, pixel by
pixel. A pixel on a spot cone's edge or in a fog front narrower than a pixel may change by
a whole light there, and is allowed to; a well-conditioned pixel gets one step.

Beside each case, the naive formulation (``naive.py``: world-space float32 positions,
``pow(dot(n, h), s)``, unguarded normalisation and attenuation) on the same visibility.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..reference import naive, shading as reference
from ..scene.generate import make_scene, quad_scene, sphere_scene
from ..scene import (Fog, FogDistance, FogMode, Light, LightType, Material, SceneBuffers, Settings,
                    ShadingMode, make_camera, perspective_matrix)

STEP = 1 / 255
EPS = 2.0 ** -20          # barycentric perturbation for the sensitivity (~1e-6)


@dataclass(frozen=True)
class Case:
    name: str
    group: str
    scene: SceneBuffers


def _dark(size=(64, 48)):
    return Settings(width=size[0], height=size[1], global_ambient=(0, 0, 0))


def _shifted(scene: SceneBuffers, offset: float) -> SceneBuffers:
    shift = np.array([offset, -offset, offset])
    cam = dataclasses.replace(scene.camera, eye=scene.camera.eye + shift)
    return dataclasses.replace(scene, positions=scene.positions + shift,
                               light_position=scene.light_position + shift, camera=cam)


def _floor_fog(fog: Fog, size=(64, 48)) -> SceneBuffers:
    """A floor one unit below the eye, receding to the horizon, with fog."""
    pos = [(-2e4, -1, 1), (2e4, -1, 1), (2e4, -1, -2e4), (-2e4, -1, -2e4)]
    cam = make_camera((0, 0, 0), (0, -0.15, -1), fovy=40, aspect=size[0] / size[1], near=0.05, far=4e4)
    return make_scene(pos, [(0, 1, 2), (0, 2, 3)], normals=[(0, 1, 0)] * 4, camera=cam,
                      lights=[Light(LightType.DIRECTIONAL, direction=(0, -1, 0))],
                      settings=Settings(size[0], size[1], fog=fog))


def _highlight(shininess: float) -> SceneBuffers:
    """A quad seen head-on with a light beside the eye, the camera zoomed in so far that the
    Blinn highlight, sqrt(2 / shininess) radians wide, fills the view (n . h within 1e-6 of 1)."""
    fovy = min(45.0, math.degrees(4 * math.sqrt(2 / shininess)))
    light = Light(LightType.POINT, position=(1e-4, 2e-4, 3), diffuse=(0, 0, 0), specular=(1, 1, 1))
    mat = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=shininess)
    s = quad_scene([light], mat, settings=_dark())
    return s.with_camera(make_camera((0, 0, 3), (0, 0, 0), fovy=fovy, aspect=64 / 48))


def _slivers(shading) -> SceneBuffers:
    """A quad cut into a fan of 400 slivers from one corner, with needles (1e-6 wide) and
    zero-area triangles (a repeated vertex, three collinear vertices) between them."""
    k = 200
    rim = [(-1 + 2 * i / k, 1.0, 0.0) for i in range(k)] + [(1.0, 1 - 2 * i / k, 0.0) for i in range(k + 1)]
    pos = [(-1.0, -1.0, 0.0)] + rim + [(0.0, 1.0 + 1e-6, 0.0), (0.5, 1.0, 0.0)]
    tris = [(0, i + 1, i) for i in range(1, len(rim))]          # counter-clockwise seen from +z
    needle, extra = len(pos) - 2, len(pos) - 1
    tris += [(0, needle, k // 2 + 1), (0, 1, 1), (1, k // 4 + 1, k // 2 + 1), (extra, extra, 0)]
    cam = make_camera((0, 0, 3), (0, 0, 0), fovy=45, aspect=64 / 48, near=0.1, far=100)
    light = Light(LightType.POINT, position=(0.3, 0.5, 1.0))
    return make_scene(pos, tris, normals=[(0, 0, 1)] * len(pos), camera=cam, lights=[light],
                      materials=[Material(specular=(1, 1, 1), shininess=30)], shading=shading, settings=_dark())


def cases() -> list[Case]:
    white = Light(LightType.POINT, position=(1.5, 1.5, 2.5), diffuse=(0.6, 0.6, 0.6), specular=(1, 1, 1))
    shiny = lambda s: Material(ambient=(0, 0, 0), diffuse=(0.3, 0.3, 0.3), specular=(1, 1, 1), shininess=s)  # noqa: E731
    out = []
    for s in (0, 1, 128):
        out.append(Case(f"shininess {s:g}", "exponents",
                        sphere_scene([white], shiny(s), size=(80, 60), settings=_dark((80, 60)))))
    for s in (1e4, 1e6):
        out.append(Case(f"shininess {s:g}, highlight filling the view", "exponents", _highlight(s)))

    def spot(cutoff=30.0, exponent=0.0, fovy=45.0):
        light = Light(LightType.SPOT, position=(0.05, 0.03, 1), direction=(0, 0, -1), specular=(0, 0, 0),
                      spot_cutoff=cutoff, spot_exponent=exponent)
        s = quad_scene([light], Material(ambient=(0, 0, 0)), settings=_dark())
        return s.with_camera(make_camera((0.05, 0.03, 3), (0.05, 0.03, 0), fovy=fovy, aspect=64 / 48))
    for e in (0, 1e3, 1e6):
        # the camera zooms in on the cone's axis so that the spot's falloff spans the image
        fovy = 45.0 if e == 0 else math.degrees(4 * math.sqrt(2 / e)) / 3
        out.append(Case(f"spot exponent {e:g}", "exponents", spot(cutoff=60, exponent=e, fovy=fovy)))
    for c in (0, 0.001, 45, 89.999, 90, 179.9, 180):
        out.append(Case(f"spot cutoff {c:g} deg", "spot cutoffs", spot(cutoff=c, exponent=2)))

    lit = Material(specular=(1, 1, 1), shininess=10)
    # an odd image puts the centre pixel's shading point exactly on the light: r = 0
    out.append(Case("light on the surface", "light placement",
                    quad_scene([Light(LightType.POINT, position=(0, 0, 0))], lit, size=(63, 47),
                               settings=_dark((63, 47)))))
    out.append(Case("light 1e-6 above the surface", "light placement",
                    quad_scene([Light(LightType.POINT, position=(0.1, 0.1, 1e-6), attenuation=(1, 0, 1))], lit,
                               settings=_dark())))
    out.append(Case("light 1e7 away", "light placement",
                    quad_scene([Light(LightType.POINT, position=(3e6, 4e6, 5e6))], lit, settings=_dark())))
    for att in ((1e-30, 0, 0), (0, 0, 1e30), (0, 0, 0)):
        out.append(Case(f"attenuation {att}", "attenuation",
                        quad_scene([Light(LightType.POINT, position=(0.3, 0.2, 1), attenuation=att)], lit,
                                   settings=_dark())))

    # exp2 fog whose whole front (f from 0.99 at 200 units to 0.01 at 4300) lies inside the
    # footprint of one pixel row: the floor's last row spans distances from about 90 to 2e4
    out.append(Case("exp2 fog, front inside one pixel", "fog",
                    _floor_fog(Fog(mode=FogMode.EXP2, density=5e-4, color=(0.6, 0.7, 0.8)))))
    out.append(Case("exp2 fog, density 1e4", "fog",
                    _floor_fog(Fog(mode=FogMode.EXP2, density=1e4, color=(0.6, 0.7, 0.8)))))
    out.append(Case("linear fog, start = end", "fog",
                    _floor_fog(Fog(mode=FogMode.LINEAR, start=20, end=20, distance=FogDistance.DEPTH))))

    base = sphere_scene([Light(LightType.POINT, position=(1.5, 1.5, 2), attenuation=(1, 0, 0.1))],
                        size=(80, 60))
    for off in (1e6, 1e8):
        out.append(Case(f"scene and camera at {off:g}", "coordinates", _shifted(base, off)))
    cam = dataclasses.replace(base.camera, near=1e-4, far=1e7,
                              projection_matrix=perspective_matrix(45, 80 / 60, 1e-4, 1e7))
    out.append(Case("near 1e-4, far 1e7", "coordinates", dataclasses.replace(base, camera=cam)))

    out.append(Case("slivers and degenerate triangles, phong", "geometry", _slivers(ShadingMode.PHONG)))
    out.append(Case("slivers and degenerate triangles, flat", "geometry", _slivers(ShadingMode.FLAT)))
    q = quad_scene([Light(LightType.POINT, position=(0.5, 0.5, 2))], lit, settings=_dark())
    out.append(Case("zero normals", "geometry", dataclasses.replace(q, normals=np.zeros((4, 3), np.float32))))
    odd = np.array([[0, 0, 7], [0, 0, 1e-30], [1e30, 0, 1e30], [0, 0, 0.5]], np.float32)
    out.append(Case("non-unit normals (7, 1e-30, 1e30, 0.5)", "geometry", dataclasses.replace(q, normals=odd)))
    grazing = Light(LightType.DIRECTIONAL, direction=(1, 0, -1e-7), specular=(1, 1, 1))
    out.append(Case("grazing light, n.l = 1e-7", "light placement",
                    quad_scene([grazing], Material(ambient=(0, 0, 0), specular=(1, 1, 1), shininess=50),
                               settings=_dark())))
    huge = Light(LightType.POINT, position=(1, 1, 2), diffuse=(1e30,) * 3, specular=(1e30,) * 3,
                 attenuation=(1, 0, 1))
    out.append(Case("intensity 1e30", "intensity", sphere_scene([huge], size=(80, 60))))
    return out


# ------------------------------------------------------------------------------------------------

def sensitivity(scene: SceneBuffers, vis_tri, vis_bary, exact, fog_table_n: int = 0) -> np.ndarray:
    """Per pixel, how far the exact value moves when its inputs move by float32's rounding:
    the shading point (barycentrics +- EPS), each light's position (+- EPS times its distance
    from the eye) and direction (+- EPS), along each axis, one input at a time and every light at
    once (two lights that each saturate a pixel can both switch off). (H, W), in colour units."""
    spread = np.zeros(vis_tri.shape)
    bary = vis_bary.astype(np.float64)

    def widen(s, b):
        nonlocal spread
        moved = reference.shade_visibility(s, vis_tri, b, fog_table_n=fog_table_n)
        spread = np.maximum(spread, np.abs(moved - exact).max(axis=-1))

    for db in ((EPS, 0), (-EPS, 0), (0, EPS), (0, -EPS)):
        widen(scene, bary + np.array(db))
    if scene.num_lights:
        scale = EPS * (np.linalg.norm(scene.light_position - scene.camera.eye, axis=1, keepdims=True) + 1.0)
        for axis in range(3):
            for sign in (1, -1):
                shift = np.zeros(3)
                shift[axis] = sign
                if np.any(scene.light_type != LightType.DIRECTIONAL):
                    widen(dataclasses.replace(scene, light_position=scene.light_position + scale * shift), bary)
                if np.any(scene.light_type != LightType.POINT):          # directions, turned
                    d = scene.light_direction + EPS * shift
                    d /= np.linalg.norm(d, axis=1, keepdims=True)
                    widen(dataclasses.replace(scene, light_direction=d), bary)
                if scene.num_lights > 1:            # every light at once (rounding moves them all)
                    d = scene.light_direction - EPS * shift      # towards the shift, as the positions
                    d /= np.linalg.norm(d, axis=1, keepdims=True)
                    widen(dataclasses.replace(scene, light_position=scene.light_position + scale * shift,
                                              light_direction=d), bary)
    return spread


def run_case(renderer, case: Case, specialize: bool = True) -> dict:
    scene = case.scene
    frame = renderer.render(scene, read_back=True, specialize=specialize)
    covered = frame.vis_tri >= 0
    table_n = frame.stats["fog_table_size"]             # a fog table is compared with the same table
    exact = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary, fog_table_n=table_n)
    color = frame.color[..., :3].astype(np.float64)
    bad = ~np.isfinite(color).all(axis=-1)
    err = np.abs(np.where(np.isfinite(color), color, 0) - exact).max(axis=-1)          # (H, W)
    allowed = STEP + sensitivity(scene, frame.vis_tri, frame.vis_bary, exact, table_n)
    ok_pixels = (err <= allowed * (1 + 1e-9)) & ~bad
    n = int(covered.sum())

    nv = naive.shade_visibility(scene, frame.vis_tri, frame.vis_bary).astype(np.float64)
    naive_bad = ~np.isfinite(nv).all(axis=-1) & covered
    naive_err = np.abs(np.clip(np.nan_to_num(nv, nan=0.0), 0, 1) - exact).max(axis=-1)
    naive_ok = (naive_err <= allowed * (1 + 1e-9)) & ~naive_bad
    in_range = bool(np.all(color[~bad] >= 0) and np.all(color[~bad] <= 1))
    return {
        "case": case.name, "group": case.group, "pixels": n,
        "max_error_steps": float(err[covered].max() / STEP) if n else 0.0,
        "nonfinite": int(bad.sum()),
        "ill_conditioned": int((allowed[covered] > 2 * STEP).sum()),
        "pass": bool(n == 0 or ok_pixels[covered].all()) and int(bad.sum()) == 0 and in_range,
        "naive_max_error_steps": float(naive_err[covered & ~naive_bad].max() / STEP) if (covered & ~naive_bad).any() else math.nan,
        "naive_nonfinite": int(naive_bad.sum()),
        "naive_pass": bool(n == 0 or naive_ok[covered].all()),
    }


def selected_cases(names=None) -> list[Case]:
    """The cases whose name contains one of ``names`` (all without)."""
    return [c for c in cases() if not names or any(s in c.name for s in names)]


def table(rows: list[dict]) -> str:
    """A Markdown table of the results."""
    lines = ["| case | pixels | max error (steps) | NaN/Inf | ill-conditioned px | pass | naive: max error | naive: NaN/Inf | naive: pass |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['pixels']} | {r['max_error_steps']:.3g} | {r['nonfinite']} | "
                     f"{r['ill_conditioned']} | {'yes' if r['pass'] else 'NO'} | {r['naive_max_error_steps']:.3g} | "
                     f"{r['naive_nonfinite']} | {'yes' if r['naive_pass'] else 'no'} |")
    return "\n".join(lines)
