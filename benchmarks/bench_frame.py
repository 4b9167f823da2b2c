"""Frame times and peak memory of the benchmark scene (prints figures; asserts nothing).

    python benchmarks/bench_frame.py [--resolution 1920x1080] [--repeat 5]

Builds benchmarks/out/benchmark.usdc first if it is missing (about 2 million triangles).
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from make_benchmark_scene import add_arguments, load as benchmark_scene  # noqa: E402
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import ShadingMode  # noqa: E402



def main():
    p = argparse.ArgumentParser()
    add_arguments(p)
    a = p.parse_args()
    w, h = (int(x) for x in a.resolution.split("x"))
    t = time.perf_counter()
    scene = benchmark_scene(a.scene, (w, h))
    print(f"scene {a.scene}: {scene.num_triangles} triangles, {scene.num_vertices} vertices, "
          f"{scene.num_lights} lights {scene.light_counts_by_name()}, load {time.perf_counter() - t:.2f} s")
    r = Renderer()
    print(f"device {r.device_info}")
    for mode in (ShadingMode.PHONG, ShadingMode.GOURAUD, ShadingMode.FLAT):
        s = scene.with_shading(mode)
        for specialize in (True, False):
            f = r.render(s, repeat=a.repeat, specialize=specialize)
            stages = ", ".join(f"{k} {v * 1e3:.1f}" for k, v in f.stages.items())
            print(f"{mode.name.lower():8s} {'specialised' if specialize else 'generic    '} {w}x{h}: "
                  f"frame {f.frame_s * 1e3:7.1f} ms (median {f.frame_median_s * 1e3:7.1f}), "
                  f"compile {f.compile_s:.2f} s; stages ms: {stages}; pairs {f.stats.get('pairs')}")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory {peak:.0f} MiB")


if __name__ == "__main__":
    main()
