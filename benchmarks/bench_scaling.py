"""Frame time against pixels, triangles and lights, with the stage breakdown (prints a table
and writes benchmarks/out/scaling.png; asserts nothing).

    python benchmarks/bench_scaling.py [--repeat 3] [--quick]

The base is the benchmark scene (64 spheres on a floor, 4 spot and 4 point lights with
attenuation, exp2 fog, Phong), built in memory so that the sweeps need no USD files:
pixels 640x480 to 3840x2160 at 2 M triangles and 8 lights; triangles 10 thousand to 4 million
(the spheres' tessellation) at 1920x1080; lights 1 to 32 (the eight cycled, moved around the
scene) at 1920x1080 with 2 M triangles.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from clshade.scene.generate import grid, uv_sphere  # noqa: E402
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import ShadingMode  # noqa: E402

HERE = Path(__file__).resolve().parent
RESOLUTIONS = ((640, 480), (1280, 720), (1920, 1080), (2560, 1440), (3840, 2160))
RINGS = (8, 12, 24, 48, 96, 128, 180)
LIGHTS = (1, 2, 4, 8, 16, 32)


def base_scene():
    from make_benchmark_scene import load
    return load().with_shading(ShadingMode.PHONG)


def with_rings(scene, rings: int, spheres: int = 64):
    """The benchmark layout (make_benchmark_scene.py) with each sphere tessellated rings x rings."""
    pos, tri, nrm = uv_sphere(rings=rings, segments=rings)
    side = int(np.ceil(np.sqrt(spheres)))
    extent = side * 1.2
    centres = [((i - (side - 1) / 2) * 1.2, 0.5, (j - (side - 1) / 2) * 1.2) for i in range(side) for j in range(side)]
    fp, ft, fn = grid(size=(extent * 2, extent * 2), cells=(64, 64), axis="y")
    parts = [(np.asarray(c) + 0.5 * pos, tri, nrm) for c in centres[:spheres]] + [(fp, ft, fn)]
    T, base = [], 0
    for p, t, _ in parts:
        T.append(t + base)
        base += len(p)
    positions = np.concatenate([p for p, _, _ in parts])
    triangles = np.concatenate(T).astype(np.int32)
    nt = len(triangles)
    return dataclasses.replace(
        scene, positions=positions, normals=np.concatenate([n for _, _, n in parts]).astype(np.float32),
        colors=np.zeros((0, 3), np.float32), vertex_material=np.zeros(len(positions), np.int32),
        triangles=triangles, tri_material=np.zeros(nt, np.int32),
        tri_shading=np.full(nt, ShadingMode.PHONG, np.uint8), tri_double_sided=np.zeros(nt, np.uint8))


def with_lights(scene, n: int):
    """n lights: the scene's eight cycled, each copy turned about the vertical axis."""
    base = scene.lights()
    per_turn = -(-n // len(base))

    def turned(light, k):
        a = 2 * np.pi * (k // len(base)) / max(1, per_turn)
        c, s = np.cos(a), np.sin(a)
        rotate = lambda v: (c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2])  # noqa: E731
        return dataclasses.replace(light, position=rotate(light.position), direction=rotate(light.direction),
                                   path=f"light{k}")
    return scene.with_lights([turned(base[k % len(base)], k) for k in range(n)])


def measure(renderer, scene, repeat):
    f = renderer.render(scene, repeat=repeat)
    return f.frame_median_s, f.stages


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="fewer points per sweep")
    a = p.parse_args()
    r = Renderer()
    print(f"device {r.device_info}")
    scene = base_scene()
    sweeps = {"pixels": [], "triangles": [], "lights": []}
    for w, h in (RESOLUTIONS[::2] if a.quick else RESOLUTIONS):
        camera = dataclasses.replace(scene.camera, projection_matrix=_aspect(scene.camera.projection_matrix, w / h))
        t, st = measure(r, scene.with_camera(camera, w, h), a.repeat)
        sweeps["pixels"].append((w * h, f"{w}x{h}", t, st))
    for rings in (RINGS[::2] if a.quick else RINGS):
        s = with_rings(scene, rings)
        t, st = measure(r, s, a.repeat)
        sweeps["triangles"].append((s.num_triangles, f"{s.num_triangles}", t, st))
    for n in (LIGHTS[::2] if a.quick else LIGHTS):
        t, st = measure(r, with_lights(scene, n), a.repeat)
        sweeps["lights"].append((n, f"{n}", t, st))

    stages = sorted({k for rows in sweeps.values() for *_, st in rows for k in st})
    for name, rows in sweeps.items():
        print(f"\n{name:>10s} | frame ms | " + " | ".join(stages))
        for x, label, t, st in rows:
            print(f"{label:>10s} | {t * 1e3:8.1f} | " + " | ".join(f"{st.get(k, 0) * 1e3:.1f}" for k in stages))
    plot(sweeps, stages, HERE / "out" / "scaling.png")
    print(f"\nwrote {HERE / 'out' / 'scaling.png'}")


def _aspect(P, aspect):
    """The projection with its x scale set for a new aspect ratio (vertical field kept)."""
    P = P.copy()
    P[0, 0] = P[1, 1] / aspect
    return P


def plot(sweeps, stages, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), dpi=110)
    for ax, (name, rows) in zip(axes, sweeps.items()):
        x = np.arange(len(rows))
        bottom = np.zeros(len(rows))
        for k in stages:
            v = np.array([st.get(k, 0) * 1e3 for *_, st in rows])
            if v.any():
                ax.bar(x, v, bottom=bottom, label=k)
                bottom += v
        ax.plot(x, [t * 1e3 for _, _, t, _ in rows], "k.-", label="frame (median)")
        ax.set_xticks(x, [label for _, label, _, _ in rows], rotation=30, fontsize=7)
        ax.set_title(f"frame time against {name}")
        ax.set_ylabel("ms")
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("clshade scaling on the benchmark scene (Phong, exp2 fog; stage times of the best frame)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    main()
