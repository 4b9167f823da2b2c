"""`clshade report SCENE -o DIR`: error against run time for every approximation (README: error against run time).

For each configuration (shading mode, fog evaluation and table, texture filter, precision,
specialised or generic kernels) clshade renders the scene, times it warm, and measures its 8-bit
image against the exact image: float64 (``reference.shade_visibility``), Phong, exact per-pixel
fog, textures as the mean over each pixel's footprint (docs/spec.md §7), shading the
configuration's own visibility buffer, so that the error is the shading's and not the
coverage's.

    rows = run(scene, renderer)                   # one dict per configuration
    write(rows, scene, "out/report", renderer)    # report.md, report.json, PNGs

Errors are over the covered pixels and the three channels, in 8-bit steps (1 step = 1/255),
against the unquantised exact value: so even the exact configuration shows up to half a step,
its rounding to 8 bits.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..scene import fogtables
from . import report_coverage
from .measure import QUICK, Timing, image_error  # noqa: F401 -- (QUICK: the report's --quick, from here)
from ..reference import shading as reference
from ..scene.generate import sphere_scene
from ..output import write_atomic
from ..scene.lights import light_ranges
from ..reference.texture import FOOTPRINT
from ..scene import FogEvaluation, FogMode, Light, LightType, Material, SceneBuffers, Settings, ShadingMode
from ..scene.textures import TextureFilter

TABLE_SIZES = (8, 32, 128)                 # plus the size a half-step tolerance picks


@dataclass(frozen=True)
class Config:
    shading: ShadingMode | None            # None: as the scene authors it, per mesh
    fog: str = "exact"                     # "exact" | "vertex" | "table"
    table: int = 0
    precision: str = "single"
    specialize: bool = True
    texture: TextureFilter | None = None   # None: the scene's filter (trilinear unless set)
    light_cull: bool | None = None         # None: as the scene says

    @property
    def name(self) -> str:
        shading = self.shading.name.lower() if self.shading is not None else "as authored"
        fog = {"exact": "", "vertex": ", vertex fog", "table": f", fog table {self.table}"}[self.fog]
        tex = f", {self.texture.name.lower()} textures" if self.texture is not None else ""
        cull = {None: "", True: ", lights culled", False: ", lights unculled"}[self.light_cull]
        return (f"{shading}{fog}{tex}{cull}, {self.precision}" + ("" if self.specialize else ", generic"))

    def apply(self, scene: SceneBuffers) -> SceneBuffers:
        if self.shading is not None:
            scene = scene.with_shading(self.shading)
        if self.texture is not None:
            scene = scene.with_settings(texture_filter=self.texture)
        if self.light_cull is not None:
            scene = scene.with_settings(light_cull=self.light_cull)
        if scene.settings.fog.mode != FogMode.NONE:
            evaluation = FogEvaluation.VERTEX if self.fog == "vertex" else FogEvaluation.PIXEL
            scene = scene.with_fog(evaluation=evaluation, table_size=self.table, tolerance=0.0)
        return scene


def configurations(scene: SceneBuffers, fp64: bool) -> list[Config]:
    """The matrix, less what the scene makes meaningless: fog rows only with fog, an
    'as authored' row only where meshes differ in shading, double only where the device has it."""
    shadings = [ShadingMode.FLAT, ShadingMode.GOURAUD, ShadingMode.PHONG]
    if len(np.unique(scene.tri_shading)) > 1:
        shadings.insert(0, None)
    fog = scene.settings.fog
    fogs = [("exact", 0)]
    if fog.mode != FogMode.NONE:
        z0, z1 = fogtables.table_range(scene.camera, fog)
        tables = set(TABLE_SIZES)
        tolerated = fogtables.table_size(fog, z0, z1, 0.5 / 255)
        if tolerated >= 2:
            tables.add(tolerated)
        fogs += [("vertex", 0)] + [("table", n) for n in sorted(tables)]
    out = [Config(s, f, n) for s in shadings for f, n in fogs]
    out += [Config(s, precision="double") for s in shadings if fp64]
    out += [Config(s, specialize=False) for s in shadings]
    if np.isfinite(light_ranges(scene.with_settings(light_cull=True))).any():   # light culling, both ways
        out += [Config(s, light_cull=not scene.settings.light_cull) for s in (ShadingMode.GOURAUD, ShadingMode.PHONG)]
    if has_textures(scene):           # the filters, in the reference mode (trilinear is its row above)
        out += [Config(ShadingMode.PHONG, texture=f) for f in (TextureFilter.NEAREST, TextureFilter.BILINEAR)]
    return out


def has_textures(scene: SceneBuffers) -> bool:
    return scene.textures is not None and scene.textures.num_bindings > 0 and len(scene.uv) > 0


def exact_scene(scene: SceneBuffers) -> SceneBuffers:
    """What the exact image shades: Phong, exact per-pixel fog, a textured dome's map integrated
    exactly rather than through its nine coefficients (the visibility comes apart)."""
    scene = Config(ShadingMode.PHONG).apply(scene)
    return dataclasses.replace(scene, domes=tuple(d.integrated() for d in scene.domes)) if scene.domes else scene


class _Exact:
    """Exact images by visibility buffer (configurations that share one share the image)."""

    def __init__(self, scene: SceneBuffers):
        self.scene = exact_scene(scene)
        self.cache: dict = {}

    def __call__(self, vis_tri, vis_bary) -> np.ndarray:
        key = hashlib.sha1(vis_tri.tobytes() + vis_bary.astype(np.float64).tobytes()).hexdigest()
        if key not in self.cache:
            self.cache[key] = reference.shade_visibility(self.scene, vis_tri, vis_bary, ShadingMode.PHONG,
                                                         texture_filter=FOOTPRINT)
        return self.cache[key]


def measure(renderer, scene: SceneBuffers, config: Config, exact: _Exact, timing: Timing = Timing(),
            keep_images=False) -> dict:
    s = config.apply(scene)
    first = renderer.render(s, precision=config.precision, specialize=config.specialize)   # compiles
    repeats = timing.repeats(first.frame_s)
    frame = renderer.render(s, precision=config.precision, specialize=config.specialize,
                            repeat=repeats, read_back=True)
    ref = exact(frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    row = {"config": config.name, "shading": config.shading.name.lower() if config.shading is not None else "authored",
           "fog": config.fog, "table": frame.stats["fog_table_size"] if config.fog == "table" else 0,
           "precision": config.precision, "specialize": config.specialize,
           "texture": s.settings.texture_filter.name.lower() if has_textures(s) else "",
           "frame_median_ms": frame.frame_median_s * 1e3, "frame_best_ms": frame.frame_s * 1e3,
           "repeats": repeats, "compile_s": first.compile_s,
           "stages_ms": {k: v * 1e3 for k, v in frame.stages.items()},
           "covered_pixels": int(covered.sum()), "visible_triangles": int(len(np.unique(frame.vis_tri[covered]))),
           **{f"error_{k}": v for k, v in image_error(frame.image, ref, covered).items()}}
    if keep_images:
        row["_image"], row["_exact"], row["_covered"] = frame.image, ref, covered
    return row


def pareto(rows: list[dict], key: str = "error_rms") -> list[dict]:
    """The shading configurations that no other beats on both time and error (the coverage and
    transparency rows measure their error over other pixels: report_coverage.py)."""
    front, best = [], math.inf
    rows = [r for r in rows if r.get("shading") not in report_coverage.GROUPS]
    for r in sorted(rows, key=lambda r: (r["frame_median_ms"], r[key])):
        if r[key] < best:
            front.append(r)
            best = r[key]
    return front


# ------------------------------------------------------------------------------------------------
# Tessellation sweep: Gouraud against Phong as triangles shrink to pixel size
# ------------------------------------------------------------------------------------------------

SWEEP_RINGS = (4, 8, 16, 32, 64, 128, 256, 512)


def sweep_scene(rings: int, size=(256, 256), light_model=None) -> SceneBuffers:
    """A sphere with a tight highlight and a spot edge: where Gouraud loses most."""
    lights = [Light(LightType.POINT, position=(2, 2, 3), diffuse=(0.6, 0.6, 0.6), specular=(1, 1, 1)),
              Light(LightType.SPOT, position=(-2, 1, 3), direction=(0.55, -0.3, -0.78), diffuse=(0.5, 0.3, 0.1),
                    specular=(0, 0, 0), spot_cutoff=12, spot_exponent=4)]
    mat = Material(ambient=(0.1, 0.1, 0.12), diffuse=(0.6, 0.6, 0.7), specular=(0.9, 0.9, 0.9), shininess=80)
    settings = Settings(size[0], size[1], global_ambient=(0.1, 0.1, 0.1))
    if light_model is not None:
        settings = dataclasses.replace(settings, light_model=light_model)
    return sphere_scene(lights, mat, shading=ShadingMode.GOURAUD, size=size, rings=rings, settings=settings)


def mean_triangle_area(scene: SceneBuffers) -> float:
    """Mean screen area, in pixels, of the triangles that face the camera and lie in front of it."""
    cam, s = scene.camera, scene.settings
    clip = cam.world_to_clip(scene.positions)
    ok = clip[:, 3] > 0
    xy = clip[:, :2] / np.where(ok, clip[:, 3], 1.0)[:, None] * 0.5 * np.array([s.width, s.height])
    a, b, c = (xy[scene.triangles[:, k]] for k in range(3))
    area = 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    front = (area > 0) & ok[scene.triangles].all(axis=1)
    return float(area[front].mean()) if front.any() else 0.0


def tessellation_sweep(renderer, rings=SWEEP_RINGS, size=(256, 256), light_model=None, timing: Timing = Timing(),
                       progress=None) -> list[dict]:
    rows = []
    for r in rings:
        scene = sweep_scene(r, size, light_model)
        exact = _Exact(scene)
        for mode in (ShadingMode.GOURAUD, ShadingMode.PHONG):
            row = measure(renderer, scene, Config(mode), exact, timing)
            row.update(rings=r, triangles=scene.num_triangles, pixels_per_triangle=mean_triangle_area(scene))
            rows.append(row)
            if progress:
                progress()
    return rows


# ------------------------------------------------------------------------------------------------
# The whole report
# ------------------------------------------------------------------------------------------------

def run(scene: SceneBuffers, renderer, *, configs=None, sweep=True, sweep_rings=SWEEP_RINGS,
        timing: Timing = Timing(), progress=None) -> dict:
    """Measure every configuration (and the tessellation sweep); ``progress()`` is called after
    each of the len(configs) + 2 len(sweep_rings) steps."""
    configs = configs if configs is not None else configurations(scene, renderer.fp64)
    exact = _Exact(scene)
    rows = []
    t0 = time.perf_counter()
    for c in configs:
        rows.append(measure(renderer, scene, c, exact, timing, keep_images=True))
        if progress:
            progress()
    rows += report_coverage.rows(renderer, scene, timing)       # samples at the edges, translucent layers
    sweep_rows = tessellation_sweep(renderer, sweep_rings, light_model=scene.settings.light_model,
                                    timing=timing, progress=progress) if sweep else []
    return {"rows": rows, "sweep": sweep_rows, "seconds": time.perf_counter() - t0, "timing": timing,
            "dome": dome_error(renderer, scene, exact) if scene.domes else None}


def dome_error(renderer, scene: SceneBuffers, exact: "_Exact") -> dict:
    """The textured domes' nine coefficients against the exact integral of their maps: the
    float64 Phong image with each, on the same visibility, in 8-bit steps over covered pixels."""
    fitted = Config(ShadingMode.PHONG).apply(scene)
    frame = renderer.render(fitted, read_back=True)
    covered = frame.vis_tri >= 0
    sh = reference.shade_visibility(fitted, frame.vis_tri, frame.vis_bary, ShadingMode.PHONG, texture_filter=FOOTPRINT)
    err = np.abs(sh - exact(frame.vis_tri, frame.vis_bary))[covered] * 255.0
    return {"max": float(err.max(initial=0.0)), "rms": float(np.sqrt(np.mean(err ** 2))) if err.size else 0.0,
            "domes": [d.path for d in scene.domes]}


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name).strip("_").replace("__", "_")


def write(result: dict, scene: SceneBuffers, out_dir: str, renderer) -> list[str]:
    """report.md, report.json, error_vs_time.png, a heat map of each shading mode's worst configuration and,
    with a sweep, tessellation.png. Returns the paths written."""
    from . import plots
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = sorted(result["rows"], key=lambda r: r["frame_median_ms"])
    front = {r["config"] for r in pareto(rows)}      # (shading rows only: the others measure other pixels)
    written = []

    # every file written whole, and only the files this report writes (the folder may hold others)
    write_atomic(out / "error_vs_time.png",
                 lambda tmp: plots.error_vs_time(rows, pareto(rows), pareto(rows, "error_max"), scene, tmp))
    written.append(str(out / "error_vs_time.png"))
    heat = []                                               # the worst configuration of each shading
    for shading in dict.fromkeys(r["shading"] for r in rows):
        heat.append(max((r for r in rows if r["shading"] == shading), key=lambda r: r["error_max"]))
    for r in heat:
        path = out / f"heatmap_{_slug(r['config'])}.png"
        write_atomic(path, lambda tmp, r=r: plots.error_heat_map(r["_image"], r["_exact"], r["_covered"], r["config"], tmp))
        r["heat_map"] = path.name
        written.append(str(path))
    if result["sweep"]:
        write_atomic(out / "tessellation.png", lambda tmp: plots.tessellation(result["sweep"], tmp))
        written.append(str(out / "tessellation.png"))

    s = scene.settings
    meta = {"scene": scene.source, "device": str(renderer.device_info), "resolution": [s.width, s.height],
            "triangles": scene.num_triangles, "lights": scene.light_counts_by_name(),
            "fog": s.fog.mode.name.lower(), "seconds": result["seconds"],
            "repeats": f"{result['timing'].min_frames}..{result['timing'].max_frames} warm frames per configuration, "
                       f"about {result['timing'].seconds:g} s of them; the median is reported",
            "exact": "float64 reference, Phong, exact per-pixel fog" + (
                ", textures as their footprint mean (16x16 bilinear lookups per pixel)" if has_textures(scene) else "")
            + ", on each configuration's own visibility buffer; the sample counts' rows: the box-filtered, "
            "depth-sorted image (analytic or 32x32-supersampled coverage) over the edge pixels; the transparency "
            "rows: the pixel centres' sorted composite, over the pixels no silhouette crosses",
            "coverage_note": report_coverage.too_large(scene)}
    clean = lambda r: {k: v for k, v in r.items() if not k.startswith("_")}  # noqa: E731
    doc = {**meta, "configurations": [clean(r) | {"pareto": r["config"] in front} for r in rows],
           "tessellation_sweep": [clean(r) for r in result["sweep"]], "dome_irradiance": result.get("dome")}
    meta["dome"] = result.get("dome")
    write_atomic(str(out / "report.json"), lambda tmp: Path(tmp).write_text(json.dumps(doc, indent=2)))
    written.append(str(out / "report.json"))
    write_atomic(str(out / "report.md"), lambda tmp: Path(tmp).write_text(markdown(rows, front, result["sweep"], meta, heat)))
    written.append(str(out / "report.md"))
    return written


def markdown(rows, front, sweep, meta, heat) -> str:
    lines = [f"# clshade report: {meta['scene']}", "",
             f"- device: {meta['device']}",
             f"- image {meta['resolution'][0]}x{meta['resolution'][1]}, {meta['triangles']} triangles, lights "
             + ", ".join(f"{v} {k}" for k, v in meta["lights"].items() if v) + f", fog {meta['fog']}",
             f"- exact image: {meta['exact']}",
             f"- cost: {meta['repeats']}; compile time apart",
             *([f"- {meta['coverage_note']}"] if meta.get("coverage_note") else []),
             "- error: over covered pixels and channels, in 8-bit steps against the unquantised exact value "
             "(rounding to 8 bits alone gives up to 0.5)",
             "- ★ = on the Pareto front (no configuration is both faster and more accurate, by RMS error)", "",
             "| # | configuration | frame (ms, median) | frames | compile (s) | max error | RMS error | PSNR (dB) | pixels > 1 step |",
             "|---|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(rows):
        star = " ★" if r["config"] in front else ""
        lines.append(f"| {i + 1} | {r['config']}{star} | {r['frame_median_ms']:.2f} | {r['repeats']} | {r['compile_s']:.2f} | "
                     f"{r['error_max']:.2f} | {r['error_rms']:.3f} | {r['error_psnr']:.1f} | "
                     f"{100 * r['error_over_one_step']:.2f}% |")
    if meta.get("dome"):
        d = meta["dome"]
        lines += ["", f"- textured domes ({', '.join(d['domes'])}): their diffuse light from nine spherical-harmonic "
                      f"coefficients, against the exact cosine-weighted integral of their maps: max {d['max']:.2f}, "
                      f"RMS {d['rms']:.3f} steps (part of every row's error: the exact image integrates the maps; "
                      "the coefficients cost a polynomial per pixel)"]
    lines += ["", "![error against time](error_vs_time.png)", "",
              "## Where each shading mode's worst configuration loses", ""]
    for r in heat:
        lines += [f"**{r['config']}**: max {r['error_max']:.1f} steps", "", f"![{r['config']}]({r['heat_map']})", ""]
    if sweep:
        lines += ["## Tessellation sweep: Gouraud against Phong as triangles shrink", "",
                  "A generated sphere (a tight highlight, shininess 80, and a spot edge) at 256x256; error against "
                  "the exact Phong image.", "",
                  "| rings | triangles | pixels per triangle (mean, front-facing) | shading | frame (ms) | max error | RMS error | pixels > 1 step |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in sweep:
            lines.append(f"| {r['rings']} | {r['triangles']} | {r['pixels_per_triangle']:.2f} | {r['shading']} | "
                         f"{r['frame_median_ms']:.2f} | {r['error_max']:.2f} | {r['error_rms']:.3f} | "
                         f"{100 * r['error_over_one_step']:.2f}% |")
        lines += ["", "![tessellation sweep](tessellation.png)", ""]
    return "\n".join(lines) + "\n"
