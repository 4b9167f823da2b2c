"""The report's rows for coverage and transparency (docs/spec.md §8): the sample counts at the
edges, and the translucent layers' methods, each against the exact box-filtered, sorted image
(reference/coverage.py), and what each costs.

- samples 1, 4, 8, 16: error over the edge pixels (where some surface covers part of the
  pixel's square), Phong;
- transparency exact and layers=1, 2 (where the scene has translucent surfaces): one sample a
  pixel against the pixel centres' sorted composite, over the pixels no silhouette crosses, so
  that the rows measure the compositing and not the coverage.

A scene beyond MAX_TRIANGLES or MAX_PIXELS gets no rows (the dense reference is NumPy, per
pixel), and the report says so.
"""

from __future__ import annotations


import numpy as np

from ..reference import shading as reference
from ..reference.coverage import exact_image
from ..scene import SceneBuffers, ShadingMode, Transparency
from ..scene.samples import SAMPLE_COUNTS
from .measure import image_error

GROUPS = ("samples", "transparency")      # the rows' "shading" field: their points' colour in the plot
MAX_TRIANGLES = 20000
MAX_PIXELS = 320 * 240


def too_large(scene: SceneBuffers) -> str | None:
    """Why the scene gets no coverage rows, or None."""
    s = scene.settings
    if scene.num_triangles > MAX_TRIANGLES or s.width * s.height > MAX_PIXELS:
        return (f"coverage and transparency rows left out: the exact coverage is computed per pixel in NumPy, for "
                f"up to {MAX_TRIANGLES} triangles and {MAX_PIXELS} pixels (render at a smaller --resolution)")
    return None


def _error(image: np.ndarray, exact: np.ndarray, alpha: np.ndarray, mask: np.ndarray) -> dict:
    """measure.image_error over ``mask`` (as the report's error_* fields), and the alpha's RMS."""
    out = {f"error_{k}": v for k, v in image_error(image, exact, mask).items()}
    da = (image[..., 3].astype(np.float64) - alpha * 255.0)[mask]
    out["alpha_error_rms"] = float(np.sqrt(np.mean(da ** 2))) if mask.any() else 0.0
    return out


def _row(renderer, scene: SceneBuffers, name: str, group: str, exact, mask, timing) -> dict:
    first = renderer.render(scene)                                     # compiles
    repeats = timing.repeats(first.frame_s)
    frame = renderer.render(scene, repeat=repeats)
    color, alpha = exact
    shown = reference.display(scene, color)
    return {"config": name, "shading": group, "fog": "exact", "table": 0, "precision": "single", "specialize": True,
            "texture": "", "frame_median_ms": frame.frame_median_s * 1e3, "frame_best_ms": frame.frame_s * 1e3,
            "repeats": repeats, "compile_s": first.compile_s, "stages_ms": {k: v * 1e3 for k, v in frame.stages.items()},
            "covered_pixels": int(mask.sum()), "visible_triangles": 0,
            "layers": frame.stats.get("layers", 0), "samples": scene.settings.samples,
            **_error(frame.image, shown, alpha, mask), "_image": frame.image, "_exact": shown, "_covered": mask}


def rows(renderer, scene: SceneBuffers, timing) -> list[dict]:
    """The sample counts' rows, and the transparency methods' where the scene has translucency."""
    if too_large(scene):
        return []
    scene = scene.with_shading(ShadingMode.PHONG).with_settings(samples=1, transparency=Transparency.EXACT)
    color, alpha, edge = exact_image(scene)
    out = []
    if edge.any():
        for n in SAMPLE_COUNTS:
            out.append(_row(renderer, scene.with_settings(samples=n), f"phong, {n} sample{'s' * (n > 1)} (edges)",
                            "samples", (color, alpha), edge, timing))
    if scene.translucent_triangles().any():
        # the compositing alone: against the pixel centres' sorted composite (one sample each)
        centre_color, centre_alpha, _ = exact_image(scene, centre=True)
        inside = ~edge & (centre_alpha > 0)
        exact = (centre_color, centre_alpha)
        out.append(_row(renderer, scene, "phong, transparency exact (sorted layers)", "transparency", exact, inside,
                        timing))
        for n in (1, 2):
            s = scene.with_settings(transparency=Transparency.LAYERS, transparency_layers=n)
            out.append(_row(renderer, s, f"phong, transparency layers={n}", "transparency", exact, inside, timing))
    return out
