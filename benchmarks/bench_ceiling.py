"""The FP32 ceiling of this machine's cores under PoCL, and the shading stage against it
(prints figures; asserts nothing).

    python benchmarks/bench_ceiling.py

The ceiling kernel is what PoCL vectorises best: float16 arithmetic per work-item, eight
independent multiply-add chains (written a * b + c: fma() is slow in the pip build), 2 FLOP
per lane and step. The shading stage's throughput is counted in pixel-lights per second on the
benchmark scene (Phong, 8 lights, 1920x1080), and turned into FLOP/s with the operation count
of one light's term (see FLOP_PER_PIXEL_LIGHT).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pyopencl as cl

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import ShadingMode  # noqa: E402

HERE = Path(__file__).resolve().parent
STEPS = 256
CEILING = """
kernel void ceiling(global float16 *out, const float16 a, const float16 b)
{
    float16 x0 = a, x1 = a + 1, x2 = a + 2, x3 = a + 3, x4 = a + 4, x5 = a + 5, x6 = a + 6, x7 = a + 7;
    for (int i = 0; i < %d; ++i) {
        x0 = x0 * b + a; x1 = x1 * b + a; x2 = x2 * b + a; x3 = x3 * b + a;
        x4 = x4 * b + a; x5 = x5 * b + a; x6 = x6 * b + a; x7 = x7 * b + a;
    }
    out[get_global_id(0)] = x0 + x1 + x2 + x3 + x4 + x5 + x6 + x7;
}
""" % STEPS

# One point or spot light's term per pixel, counted from common.h's one_light (adds,
# multiplies, compares and selects as 1; sqrt and division as 1; exp and log1p as 20 each,
# about what a vectorised polynomial costs): to_light 3, length 6, l 4, spot 12 + pow 41,
# attenuation 6, n.l and diffuse 8, l + v and its length 9, h 4, n - h and t 7, pow 41,
# specular 6, sum and clamp 10.
FLOP_PER_PIXEL_LIGHT = 157


def ceiling(renderer: Renderer) -> float:
    ctx, q = renderer.context, renderer.queue
    prg = cl.Program(ctx, CEILING).build()
    n = 1 << 16
    out = cl.Buffer(ctx, cl.mem_flags.WRITE_ONLY, 64 * n)
    a = np.full(16, 0.5, np.float32).view(cl.cltypes.float16)[0]
    b = np.full(16, 0.999, np.float32).view(cl.cltypes.float16)[0]
    k = prg.ceiling
    k(q, (n,), (64,), out, a, b).wait()
    best = 0.0
    for _ in range(5):
        t = time.perf_counter()
        k(q, (n,), (64,), out, a, b).wait()
        dt = time.perf_counter() - t
        best = max(best, n * 16 * 8 * STEPS * 2 / dt)
    return best


def main():
    r = Renderer()
    print(f"device {r.device_info}")
    peak = ceiling(r)
    print(f"FP32 ceiling (float16 multiply-add chains): {peak / 1e9:.0f} GFLOP/s")
    from make_benchmark_scene import load
    scene = load().with_shading(ShadingMode.PHONG)
    f = r.render(scene, repeat=5, read_back=True)
    covered = int((f.vis_tri >= 0).sum())
    shade_s = f.stages["shade"]                     # of the best of 5 frames
    rate = covered * scene.num_lights / shade_s
    flops = rate * FLOP_PER_PIXEL_LIGHT
    print(f"shade stage: {covered} covered pixels x {scene.num_lights} lights in {shade_s * 1e3:.1f} ms = "
          f"{rate / 1e6:.0f} M pixel-lights/s = {flops / 1e9:.1f} GFLOP/s at {FLOP_PER_PIXEL_LIGHT} FLOP each, "
          f"{100 * flops / peak:.1f}% of the ceiling (target: 33%)")
    if flops < peak / 3:
        print(f"target not met: {peak / 3 / flops:.1f}x short")


if __name__ == "__main__":
    main()
