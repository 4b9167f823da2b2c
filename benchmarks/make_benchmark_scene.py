"""Writes the benchmark scene: about 2 million triangles, 8 lights (4 spot, 4 point with
attenuation), exp2 fog. Not committed: run `python benchmarks/make_benchmark_scene.py [OUT]`
(default benchmarks/out/benchmark.usdc). `--spheres N --rings R` scale it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from pxr import Gf, Sdf

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scenes_usd"))
from clshade.scene.generate import grid, uv_sphere  # noqa: E402
from make_demos import (camera, distant_light, instance, material, mesh, new_stage,  # noqa: E402,F401
                        prototype, sphere_light, spot_light)


DEFAULT = Path(__file__).resolve().parent / "out" / "benchmark.usdc"


def add_arguments(p, repeat: int = 5):
    """--scene, --resolution and --repeat, as the frame benchmarks take them."""
    p.add_argument("--scene", default=str(DEFAULT), help="the benchmark scene (built if missing)")
    p.add_argument("--resolution", default="1920x1080")
    p.add_argument("--repeat", type=int, default=repeat)


def from_command_line(doc: str = "", repeat: int = 5):
    """(arguments, the benchmark scene at their resolution, (width, height)) of a frame benchmark."""
    import argparse
    p = argparse.ArgumentParser(description=doc)
    add_arguments(p, repeat)
    a = p.parse_args()
    w, h = (int(x) for x in a.resolution.split("x"))
    return a, load(a.scene, (w, h)), (w, h)


def load(path=DEFAULT, resolution=(1920, 1080)):
    """The benchmark scene as SceneBuffers, built first if the file is missing."""
    from clshade import usd
    if not Path(path).exists():
        build(Path(path))
    return usd.load(str(path), resolution=tuple(resolution))


def build(out: Path, spheres: int = 64, rings: int = 128):
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists():
        out.unlink()
    stage, rs = new_stage(
        out, (1920, 1080),
        **{"fog:mode": (Sdf.ValueTypeNames.Token, "exp2"),
           "fog:density": (Sdf.ValueTypeNames.Float, 0.04),
           "fog:color": (Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.5, 0.5, 0.55)),
           "background": (Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.5, 0.5, 0.55))})
    side = int(np.ceil(np.sqrt(spheres)))
    extent = side * 1.2
    camera(stage, rs, (0, extent * 0.55, extent * 0.9), (0, 0, -extent * 0.1), focal=24,
           clipping=(0.1, extent * 4))
    mat = material(stage, "/Materials/Shiny", (0.7, 0.6, 0.5), specular=(0.6, 0.6, 0.6), shininess=64)
    ball = prototype(stage, "Ball", *uv_sphere(rings=rings, segments=rings))
    k = 0
    for i in range(side):
        for j in range(side):
            if k == spheres:
                break
            x, z = (i - (side - 1) / 2) * 1.2, (j - (side - 1) / 2) * 1.2
            instance(stage, f"/World/Ball_{k:04d}", ball, mat, translate=(x, 0.5, z), scale=0.5)
            k += 1
    fp, ft, fn = grid(size=(extent * 2, extent * 2), cells=(64, 64), axis="y")
    mesh(stage, "/World/Floor", fp, ft, fn, mat)
    rng = np.random.default_rng(1)
    for n in range(4):
        a = n * np.pi / 2 + 0.4
        sphere_light(stage, f"/Lights/Point{n}", (np.cos(a) * extent * 0.4, 2.0, np.sin(a) * extent * 0.4),
                     tuple(rng.uniform(0.4, 1.0, 3)), attenuation=(1, 0.05, 0.01))
        spot_light(stage, f"/Lights/Spot{n}", (np.cos(a + 0.8) * extent * 0.3, 4.0, np.sin(a + 0.8) * extent * 0.3),
                   (np.cos(a) * extent * 0.2, 0, np.sin(a) * extent * 0.2), tuple(rng.uniform(0.5, 1.0, 3)),
                   cone=30, focus=10, attenuation=(1, 0.02, 0.005))
    stage.GetRootLayer().Save()
    return out


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("out", nargs="?", default=str(Path(__file__).parent / "out" / "benchmark.usdc"))
    p.add_argument("--spheres", type=int, default=64)
    p.add_argument("--rings", type=int, default=128)
    a = p.parse_args()
    print(build(Path(a.out), a.spheres, a.rings))
