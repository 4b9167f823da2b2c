"""Many lights: the city street demo (256 point and spot lights, attenuated as 1 / (1 + r^2)) at
1920x1080, culled and unculled, against the same street lit by 8 of its lights (prints figures;
asserts nothing).

    python benchmarks/bench_lights.py [--resolution 1920x1080] [--repeat 3]

Target (issue 15): the 256-light frame, culled, in at most 2x the 8-light frame, with the
culling's error at most half an 8-bit step per culled light, measured against the unculled
image.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from clshade import usd  # noqa: E402
from clshade.scene.lights import CULL_STEP  # noqa: E402
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import ShadingMode  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--resolution", default="1920x1080")
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    w, h = (int(x) for x in a.resolution.split("x"))
    street = usd.load(str(ROOT / "scenes_usd" / "city_street.usda"), resolution=(w, h))
    eight = street.with_lights(street.lights()[::32])
    r = Renderer()
    print(f"device {r.device_info}; city street, {street.num_triangles} triangles, {w}x{h}")
    print("| shading | lights | culling | frame ms (best) | shade or light stage ms | max error (steps) | mean error | pixels changed |")
    print("|---|---|---|---|---|---|---|---|")
    for mode in (ShadingMode.PHONG, ShadingMode.GOURAUD):
        stage = "shade" if mode == ShadingMode.PHONG else "light_vertices"
        f8 = r.render(eight.with_shading(mode).with_settings(light_cull=False), repeat=a.repeat)
        exact = r.render(street.with_shading(mode).with_settings(light_cull=False), repeat=a.repeat, read_back=True)
        culled = r.render(street.with_shading(mode).with_settings(light_cull=True), repeat=a.repeat, read_back=True)
        covered = exact.vis_tri >= 0
        err = np.abs(culled.color[..., :3] - exact.color[..., :3])[covered] * 255
        changed = np.mean(np.any(culled.image[covered] != exact.image[covered], axis=1))
        for n, label, f in ((8, "none", f8), (256, "none", exact), (256, "culled", culled)):
            extra = (f"| {err.max():.2f} | {err.mean():.3f} | {100 * changed:.1f}% |" if f is culled else "| | | |")
            print(f"| {mode.name.lower()} | {n} | {label} | {f.frame_s * 1e3:.1f} | {f.stages.get(stage, 0) * 1e3:.1f} {extra}")
        ratio = culled.frame_s / f8.frame_s
        print(f"  {mode.name.lower()}: 256 culled / 8 lights = {ratio:.2f}x (target <= 2x: "
              f"{'met' if ratio <= 2 else f'missed by {ratio / 2:.2f}x'}); culled / unculled = "
              f"{culled.frame_s / exact.frame_s:.2f}x; the error bound per culled light is {CULL_STEP * 255:.1f} step, "
              f"the largest error over all {street.num_lights} lights {err.max():.2f} steps")


if __name__ == "__main__":
    main()
