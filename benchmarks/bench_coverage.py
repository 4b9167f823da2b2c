"""What anti-aliasing and blended transparency cost (prints figures; asserts nothing).

    python benchmarks/bench_coverage.py [--resolution 1920x1080] [--repeat 5]

- the benchmark scene (2 M triangles) at 1, 4, 8 and 16 samples, Phong and Gouraud, with the
  stage breakdown: each sample is one more setup and raster pass, the shading adds only where
  a pixel's samples see different triangles;
- the same scene with a translucent material on half its spheres, exact and layers=1;
- the glass demo (scenes_usd/glass.usda: 4 samples and translucent panes) and the same with
  one sample and without translucency: what a scene that uses neither pays (nothing: the
  build has today's options).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))
from make_benchmark_scene import from_command_line  # noqa: E402
from clshade import usd  # noqa: E402
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import ShadingMode, Transparency  # noqa: E402


def line(label: str, f, base=None) -> str:
    stages = ", ".join(f"{k} {v * 1e3:.1f}" for k, v in f.stages.items())
    ratio = f" ({f.frame_s / base:.2f}x)" if base else ""
    return f"{label:44s} frame {f.frame_s * 1e3:8.1f} ms{ratio}; stages ms: {stages}"


def main():
    a, scene, (w, h) = from_command_line(__doc__)
    r = Renderer()
    print(f"device {r.device_info}; benchmark scene {scene.num_triangles} triangles at {w}x{h}, best of {a.repeat}")
    for mode in (ShadingMode.PHONG, ShadingMode.GOURAUD):
        s = scene.with_shading(mode)
        base = None
        for n in (1, 4, 8, 16):
            f = r.render(s.with_settings(samples=n), repeat=a.repeat)
            base = base or f.frame_s
            print(line(f"{mode.name.lower()}, {n} sample(s)", f, base))
    opacity = np.ones(len(scene.mat_diffuse), np.float32)
    opacity[::2] = 0.5
    glassy = dataclasses.replace(scene, mat_opacity=opacity).with_shading(ShadingMode.PHONG)
    base = r.render(scene.with_shading(ShadingMode.PHONG), repeat=a.repeat).frame_s
    for label, s in (("phong, half translucent, exact", glassy),
                     ("phong, half translucent, layers=1",
                      glassy.with_settings(transparency=Transparency.LAYERS, transparency_layers=1)),
                     ("phong, half translucent, exact, 4 samples", glassy.with_settings(samples=4))):
        f = r.render(s, repeat=a.repeat)
        print(line(label, f, base) + f"; layers {f.stats.get('layers')}")
    demo = usd.load(str(ROOT / "scenes_usd" / "glass.usda"), resolution=(w, h))
    plain = dataclasses.replace(demo, mat_opacity=np.ones(len(demo.mat_diffuse), np.float32)).with_settings(samples=1)
    f0 = r.render(plain, repeat=a.repeat)
    print(line("glass demo, 1 sample, opaque", f0))
    print(line("glass demo, 4 samples, translucent", r.render(demo, repeat=a.repeat), f0.frame_s))


if __name__ == "__main__":
    main()
