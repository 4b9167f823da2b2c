"""The probe's child process: build every stage at one vector width, render small scenes that
use every stage and term, and compare them with the references (see clshade/opencl/probe.py).

    python -m clshade.commands.probe_child P:D IDENTITY_JSON single|double WIDTH [specialized|generic|coverage] [SCENES]

(SCENES: which of probe_scenes(), as "0,1,2"; the builds: each scene's own, the generic
builds that serve every scene, or the coverage builds: several samples and blending, on
coverage_scenes())

prints one line of JSON, {"ok": ..., "reason": ...}; a crash is the parent's to read.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import sys

import numpy as np

from ..opencl import probe

from ..reference import shading as reference
from ..opencl.devices import choose_device
from ..reference.coverage import exact_image
from ..scene.generate import halfplane_scene, layered_quads, quad_scene, sphere_scene
from ..opencl.renderer import Renderer
from ..scene import Fog, FogEvaluation, FogMode, Light, LightType, Material, Settings, ShadingMode


def probe_scenes():
    """Three small scenes that use every stage and term: the three light types, the three
    shading modes in one mesh set, two-sided faces, per-pixel exp2 fog; per-vertex fog from a
    table; and two large triangles, which the tiles rasterize (the others are small), lit by a
    point and a spot light that are culled by range (the light tiles)."""
    lights = [Light(LightType.DIRECTIONAL, direction=(-0.4, -0.6, -1), diffuse=(0.7, 0.6, 0.5), specular=(1, 1, 1)),
              Light(LightType.POINT, position=(1.5, 1.5, 2), diffuse=(0.8, 0.9, 0.6), specular=(0.7, 0.7, 0.7),
                    ambient=(0.1, 0.1, 0.1), attenuation=(0.3, 0.2, 0.1)),
              Light(LightType.SPOT, position=(0, 2.5, 1.5), direction=(0, -1, -0.5), diffuse=(1, 1, 1),
                    specular=(1, 1, 1), spot_cutoff=25, spot_exponent=8, attenuation=(1, 0, 0.05))]
    material = Material(ambient=(0.2, 0.1, 0.1), diffuse=(0.8, 0.5, 0.3), specular=(0.9, 0.9, 0.9),
                        emissive=(0.05, 0.0, 0.02), shininess=40.0)
    fog = Fog(mode=FogMode.EXP2, density=0.15, color=(0.5, 0.6, 0.7))
    base = sphere_scene(lights, material, size=(50, 38), rings=12,
                        settings=Settings(50, 38, global_ambient=(0.2, 0.2, 0.2), fog=fog))
    modes = np.arange(base.num_triangles) % 3                     # flat, Gouraud, Phong in turn
    sides = (np.arange(base.num_triangles) % 2).astype(np.uint8)
    first = dataclasses.replace(base, tri_shading=modes.astype(np.uint8), tri_double_sided=sides)
    second = base.with_shading(ShadingMode.GOURAUD).with_fog(evaluation=FogEvaluation.VERTEX, table_size=32)
    third = quad_scene(lights[1:3], material, size=(40, 30), eye_z=2.2).with_settings(light_cull=True)
    return first, second, third


def coverage_scenes():
    """The builds of anti-aliasing and blending (docs/spec.md §8): a half-plane's edge at 20
    degrees at 4 samples, whose covered areas are known in closed form; three translucent quads
    over an opaque one, unlit, each one colour, at 4 samples."""
    layers = [(0.2, (1, 0, 0), 0.5), (0.4, (0, 1, 0), 0.3), (0.6, (0.2, 0.4, 1), 0.6), (-0.5, (0.9, 0.9, 0.2), 1.0)]
    quads = layered_quads(layers, size=(40, 30), shifts=[(0, 0), (0.35, 0.25), (-0.3, 0.3), (0, 0)],
                          background=(0.1, 0.1, 0.1))
    return halfplane_scene(20, (48, 36)).with_settings(samples=4), quads.with_settings(samples=4)


def check_coverage(index: str, double: bool, width: int) -> tuple[bool, str]:
    """In the child: the coverage builds at ``width`` against the closed form and the float64
    sorted composite (reference/coverage.py)."""
    renderer = Renderer(index, lanes=width)
    precision = "double" if double else "single"
    edge_scene, quads = coverage_scenes()
    exact_alpha = exact_image(edge_scene)[1]
    alpha = renderer.render(edge_scene, precision=precision).image[..., 3] / 255.0
    part = (exact_alpha > 1e-9) & (exact_alpha < 1 - 1e-9)
    err = np.abs(alpha - exact_alpha)[part]
    if not part.any() or not (np.sqrt(np.mean(err ** 2)) < 0.13 and err.max() < 0.3):
        return False, f"wrong coverage at 4 samples (largest error {err.max(initial=1):.3f})"
    exact, exact_alpha, edge = exact_image(quads)
    frame = renderer.render(quads, precision=precision, read_back=True)
    inside = ~edge
    err = float(max(np.abs(frame.color[..., :3] - exact)[inside].max(), np.abs(frame.color[..., 3] - exact_alpha)[inside].max()))
    if not err <= (1e-9 if double else 1e-5):
        return False, f"blended layers off the float64 composite by {err:.3g}"
    return True, ""


def check_width(index: str, double: bool, width: int, builds=(False, True), which=(0, 1, 2)) -> tuple[bool, str]:
    """In the child: render the probe scenes ``which`` at ``width`` with the ``builds``
    (specialised: True, generic: False) and compare with the reference."""
    renderer = Renderer(index, lanes=width)
    precision = "double" if double else "single"
    tol = 1e-9 if double else 1e-4
    scenes = [(scene, reference.rasterize(scene)[0]) for k, scene in enumerate(probe_scenes()) if k in which]
    for (scene, ref_tri), specialize in itertools.product(scenes, builds):
        frame = renderer.render(scene, precision=precision, specialize=specialize, read_back=True)
        covered = frame.vis_tri >= 0
        same = float(np.mean(frame.vis_tri == ref_tri))
        if covered.sum() < 200 or same < 0.97:
            return False, f"wrong coverage ({covered.sum()} pixels, {same:.1%} as the reference)"
        b = frame.vis_bary[covered]
        if not np.all(np.isfinite(b)) or np.any(b < -1e-3) or np.any(b.sum(axis=1) > 1 + 1e-3):
            return False, "barycentrics outside the triangle"
        ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary,
                                         fog_table_n=frame.stats["fog_table_size"])
        err = float(np.max(np.abs(frame.color[..., :3][covered] - ref[covered])))
        if not err <= tol:
            return False, f"colours off the float64 reference by {err:.3g}"
    return True, ""


def build_render(index: str, width: int, path: str) -> tuple[bool, str]:
    """In the child: render the asking render's scene (probe.Prebuild's file) at ``width``, which
    builds its programs and work-group functions into this child's PoCL cache; the image is not
    looked at (the check beside it decides the width)."""
    import pickle
    with open(path, "rb") as f:
        job = pickle.load(f)
    Renderer(index, lanes=width).render(job["scene"], precision=job["precision"], specialize=job["specialize"],
                                        aovs=job["aovs"])
    return True, ""


def child_main(argv) -> int:
    index, ident, precision, width = argv[0], json.loads(argv[1]), argv[2], int(argv[3])
    _, device = choose_device(index)
    if probe.identity(device) != ident:
        print(json.dumps({"ok": False, "reason": f"device {index} is another device in the child"}))
        return 0
    try:
        kind = argv[4] if len(argv) > 4 else ""
        if kind == "build":
            ok, reason = build_render(index, width, argv[5])
        elif kind == "coverage":
            ok, reason = check_coverage(index, precision == "double", width)
        else:
            builds = {"specialized": (True,), "generic": (False,)}.get(kind, (False, True))
            which = tuple(int(k) for k in argv[5].split(",")) if len(argv) > 5 else (0, 1, 2)
            ok, reason = check_width(index, precision == "double", width, builds, which)
    except Exception as e:                  # noqa: BLE001 -- any failure rejects the width
        ok, reason = False, f"{type(e).__name__}: {str(e).splitlines()[0][:160] if str(e) else ''}"
    print(json.dumps({"ok": ok, "reason": reason}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(child_main(sys.argv[1:]))
