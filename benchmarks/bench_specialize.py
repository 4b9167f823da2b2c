"""Specialised kernels against --no-specialize (prints figures; asserts nothing).

    python benchmarks/bench_specialize.py [--repeat 5]

Two scenes at 1920x1080 with the benchmark geometry (2 M triangles): one directional light
without fog, attenuation or ambient terms (where specialisation leaves out the most), and the
full benchmark scene (8 attenuated point and spot lights, exp2 fog). Both specialised and
generic builds run in the same process, frames interleaved per shading mode; compile time is
reported apart, and a second process shows what PoCL's and pyopencl's disk caches leave of it.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import FogMode, Light, LightType, ShadingMode  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_scaling import base_scene  # noqa: E402


def one_light(scene):
    """The benchmark geometry lit by one white directional light, no fog, no ambient."""
    sun = Light(LightType.DIRECTIONAL, direction=(-0.3, -0.9, -0.3), path="sun")
    return scene.with_lights([sun]).with_settings(global_ambient=(0.0, 0.0, 0.0)).with_fog(mode=FogMode.NONE)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--compile-only", action="store_true", help="(internal) report compile time and exit")
    a = p.parse_args()
    r = Renderer()
    full = base_scene()
    if a.compile_only:
        f = r.render(full, repeat=1)
        print(f"{f.compile_s:.3f}")
        return
    print(f"device {r.device_info}")
    for name, scene in (("one directional light, no fog", one_light(full)), ("benchmark scene, 8 lights, exp2 fog", full)):
        print(f"\n== {name}")
        for mode in (ShadingMode.PHONG, ShadingMode.GOURAUD, ShadingMode.FLAT):
            s = scene.with_shading(mode)
            spec = r.render(s, repeat=a.repeat)
            gen = r.render(s, repeat=a.repeat, specialize=False)
            ratio = gen.frame_median_s / spec.frame_median_s
            lit = {k: v for k, v in spec.stages.items() if k in ("light_vertices", "light_faces", "shade")}
            lit_gen = {k: gen.stages[k] for k in lit}
            print(f"{mode.name.lower():8s} specialised {spec.frame_median_s * 1e3:7.1f} ms, generic {gen.frame_median_s * 1e3:7.1f} ms: "
                  f"{ratio:.2f}x" + (f" (target 1.5x: {'met' if ratio >= 1.5 else f'{1.5 / ratio:.2f}x short'})" if 'one' in name else "")
                  + "; lighting stages " + ", ".join(f"{k} {lit[k] * 1e3:.0f} vs {lit_gen[k] * 1e3:.0f} ms" for k in lit)
                  + f"; compile {spec.compile_s:.2f} s / {gen.compile_s:.2f} s")
            if mode == ShadingMode.PHONG:
                print("         left out: " + ", ".join(spec.features.describe()["left_out"]))
    again = subprocess.run([sys.executable, __file__, "--compile-only"], capture_output=True, text=True)
    print(f"\ncompile time of the full scene's programs in a new process (disk caches warm): "
          f"{again.stdout.strip() or again.stderr.strip()[-200:]} s")


if __name__ == "__main__":
    main()
