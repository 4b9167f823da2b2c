"""The cost of textures: the benchmark scene with a 2048^2 texture on every object, per filter,
against the untextured frame (prints figures; asserts nothing).

    python benchmarks/bench_textures.py [--resolution 1920x1080] [--repeat 5]

Every vertex gets st from a planar projection (x, z) / 2 (so each sphere shows a part of the
image, and the floor 40 repeats of it), and the scene's one material a textured diffuse colour:
a 2048 x 2048 8-bit RGB image with its mip chain (22 MB in RGBA8), uploaded once.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from make_benchmark_scene import from_command_line  # noqa: E402
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import ShadingMode  # noqa: E402
from clshade.scene.textures import TextureFilter  # noqa: E402
from clshade.scene.generate import single_texture  # noqa: E402


def image_2048() -> np.ndarray:
    y, x = np.mgrid[0:2048, 0:2048] / 2048.0
    rgb = np.stack([0.5 + 0.5 * np.sin(40 * x), 0.5 + 0.5 * np.sin(55 * y), 0.5 + 0.5 * np.sin(30 * (x + y))], -1)
    rgba = np.empty((2048, 2048, 4), np.uint8)
    rgba[..., :3] = (rgb * 255).astype(np.uint8)
    rgba[..., 3] = 255
    return rgba


def main():
    a, scene, (w, h) = from_command_line(__doc__)
    t = time.perf_counter()
    tex = single_texture(image_2048(), len(scene.mat_diffuse))
    build_s = time.perf_counter() - t
    uv = (scene.positions[:, [0, 2]] / 2.0).astype(np.float32)
    textured = dataclasses.replace(scene, uv=uv, textures=tex)
    r = Renderer()
    print(f"device {r.device_info}; {scene.num_triangles} triangles at {w}x{h}; texture 2048^2 with "
          f"{len(tex.levels)} levels, {tex.texels.nbytes / 2**20:.1f} MiB (RGBA8), its mip chain built in {build_s:.2f} s")
    print("| shading | textures | frame ms (best) | over untextured | shade stage ms | upload s |")
    print("|---|---|---|---|---|---|")
    for mode in (ShadingMode.PHONG, ShadingMode.GOURAUD):
        base = r.render(scene.with_shading(mode), repeat=a.repeat)
        print(f"| {mode.name.lower()} | none | {base.frame_s * 1e3:.1f} | 1.00x | {base.stages.get('shade', 0) * 1e3:.1f} "
              f"| {base.upload_s:.2f} |")
        for filt in TextureFilter:
            f = r.render(textured.with_shading(mode).with_settings(texture_filter=filt), repeat=a.repeat)
            print(f"| {mode.name.lower()} | {filt.name.lower()} | {f.frame_s * 1e3:.1f} | {f.frame_s / base.frame_s:.2f}x "
                  f"| {f.stages.get('shade', 0) * 1e3:.1f} | {f.upload_s:.2f} |")


if __name__ == "__main__":
    main()
