"""`clshade info`: what a scene holds, its fog table and the features it compiles, as text."""

from __future__ import annotations

import numpy as np

from ..scene import fogtables
from ..opencl.features import features_of
from ..scene import FogMode, SceneBuffers, ShadingMode


def describe_scene(scene: SceneBuffers) -> str:
    s, cam, fog = scene.settings, scene.camera, scene.settings.fog
    fs = features_of(scene)
    d = fs.describe()
    counts = scene.light_counts_by_name()
    modes = {m.name.lower(): int(np.sum(scene.tri_shading == m)) for m in ShadingMode}
    lines = [
        f"scene      {scene.source}",
        f"meshes     {len(scene.mesh_paths)}: {', '.join(scene.mesh_paths[:6])}{' ...' if len(scene.mesh_paths) > 6 else ''}",
        f"triangles  {scene.num_triangles} ({scene.num_vertices} vertices); shading "
        + ", ".join(f"{k} {v}" for k, v in modes.items() if v)
        + f"; two-sided {int(scene.tri_double_sided.sum())}",
        f"lights     {scene.num_lights}: " + ", ".join(f"{v} {k}" for k, v in counts.items())
        + (f" ({', '.join(scene.light_paths)})" if scene.num_lights <= 8 else ""),
        f"materials  {len(scene.mat_diffuse)}: {', '.join(scene.material_names[:6])}{' ...' if len(scene.material_names) > 6 else ''}",
        f"camera     {cam.path}: eye {np.round(cam.eye, 4).tolist()}, looking {np.round(cam.forward, 4).tolist()}, "
        f"{cam.projection.name.lower()}, clipping [{cam.near:g}, {cam.far:g}]",
        f"image      {s.width}x{s.height}, background {s.background}, {s.samples} sample{'s' * (s.samples > 1)} a pixel"
        + (f"; {int(scene.translucent_triangles().sum())} translucent triangles, transparency {d['transparency']}"
           if fs.blend else ""),
        f"lighting   model {s.light_model.name.lower()}, global ambient {tuple(round(x, 4) for x in s.global_ambient)}, "
        f"exposure {s.exposure:g} EV, display {s.display.name.lower()}"
        + (", lights culled beyond their half-step range" if s.light_cull else ""),
        _textures_line(scene),
    ]
    if fog.mode == FogMode.NONE:
        lines.append("fog        none")
    else:
        z0, z1 = fogtables.table_range(cam, fog)
        n = fs.fog_table_size
        table = (f"table of {n} over [{z0:g}, {z1:g}], error bound {fogtables.error_bound(fog, z0, z1, n):.3g}"
                 if n >= 2 else "exact")
        lines.append(f"fog        {fog.mode.name.lower()}, color {fog.color}, start {fog.start:g}, end {fog.end:g}, "
                     f"density {fog.density:g}, {fog.distance.name.lower()} distance, per {fog.evaluation.name.lower()}, "
                     f"{table}" + (f" (tolerance {fog.tolerance:g})" if fog.tolerance > 0 else "")
                     + (" (fitted to the scene's depths)" if fog.fitted else ""))
    lines.append(f"features   in: {', '.join(d['compiled_in'])}")
    lines.append(f"           left out: {', '.join(d['left_out']) or '-'}")
    e = d["exponents"]
    lines.append(f"exponents  shininess {e['shininess']}, spot {e['spot']} "
                 "(a number: built into the kernels, shared by the whole scene)")
    for w in scene.warnings:
        lines.append(f"warning    {w}")
    return "\n".join(lines)


def _textures_line(scene) -> str:
    tex = scene.textures
    if tex is None or not tex.num_bindings:
        return "textures   none"
    images = len({int(b[0]) for b in tex.bindings})
    return (f"textures   {images} images, {tex.num_bindings} bindings, {tex.nbytes / 2**20:.1f} MiB "
            f"(8-bit RGBA with mip chains), filter {scene.settings.texture_filter.name.lower()}")
