"""The benchmark scene's frame at every vector width of every OpenCL device (prints figures;
asserts nothing): the cost of portability, measured.

    python benchmarks/bench_widths.py [--resolution 1920x1080] [--repeat 5] [--device P:D]

For each device (or the one named) and each width in 16, 8, 4, 2, 1, it asks the probe whether
the width runs there (a width that does not is listed with the probe's reason) and renders the
scene in Phong and Gouraud at it, specialised: median frame, compile time apart, and the
stages. The width the probe picks by default is marked with *.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from clshade.opencl import probe  # noqa: E402
from clshade.opencl.devices import all_devices  # noqa: E402
from clshade.errors import DeviceError  # noqa: E402
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import ShadingMode  # noqa: E402
from make_benchmark_scene import add_arguments, load as benchmark_scene  # noqa: E402



def main():
    p = argparse.ArgumentParser()
    add_arguments(p)
    p.add_argument("--device", help="only this device (P:D)")
    a = p.parse_args()
    w, h = (int(x) for x in a.resolution.split("x"))
    t = time.perf_counter()
    scene = benchmark_scene(a.scene, (w, h))
    print(f"scene {Path(a.scene).name}: {scene.num_triangles} triangles, {scene.num_lights} lights, "
          f"{w}x{h}, load {time.perf_counter() - t:.1f} s")
    print("| device | target | width | Phong ms | Gouraud ms | Phong shade ms | raster+setup ms | compile s |")
    print("|---|---|---|---|---|---|---|---|")
    for info, d in all_devices():
        if a.device and info.index != a.device:
            continue
        try:
            default = probe.lanes(d, info.index, False)
        except DeviceError:
            default = None
        tgt = probe.target(d).split("-gnu-", 1)[-1] or "-"
        name = f"{info.index} {d.platform.version.split(' Linux')[0].replace('OpenCL 3.0 ', '')}"
        for width in probe.LANE_CHOICES:
            r = probe.probe(d, info.index, False, width)
            mark = "*" if width == default else ""
            if not r.ok:
                print(f"| {name} | {tgt} | {width} | fails: {r.reason} | | | | |")
                continue
            renderer = Renderer(info.index, lanes=width)
            cells, compile_s = [], 0.0
            for mode in (ShadingMode.PHONG, ShadingMode.GOURAUD):
                f = renderer.render(scene.with_shading(mode), repeat=a.repeat)
                cells.append(f)
                compile_s += f.compile_s
            phong, gouraud = cells
            st = phong.stages
            geo = sum(st.get(k, 0.0) for k in ("transform", "clear", "setup", "raster"))
            print(f"| {name} | {tgt} | {width}{mark} | {phong.frame_median_s * 1e3:.0f} | "
                  f"{gouraud.frame_median_s * 1e3:.0f} | {st.get('shade', 0) * 1e3:.0f} | {geo * 1e3:.0f} | "
                  f"{compile_s:.1f} |", flush=True)


if __name__ == "__main__":
    main()
