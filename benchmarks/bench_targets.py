"""Issue 15's targets, each against its figure, measured in one run (prints figures; asserts
nothing).

    python benchmarks/bench_targets.py [--repeat 5] [--rounds 2] [--no-llvmpipe]

- the benchmark scene (2.09 M triangles, 8 lights, exp2 fog) at 1920x1080: Phong <= 60 ms,
  Gouraud <= 50 ms, on the width the probe picks and at width 8 (within 1.5x of the widest);
  and issue 32's goals at width 8: Phong <= 35 ms, Gouraud <= 30 ms;
- 640x480 (47 k triangles): at least 2x Mesa's llvmpipe in both modes, measured beside it
  (bench_llvmpipe.py; needs `pip install PyOpenGL` and Mesa's EGL);
- 256 lights (the city street, culled) in at most 2x its 8-light frame (bench_lights.py);
- specialisation at least 1.5x on the one-light scene;
- 4K under 2x the 1080p frame per pixel.

Each line says met, or by how much it is missed, with the stage breakdown of the frame. Every
figure is the best frame of --rounds renders of --repeat frames, the frames of a ratio taking
turns (this machine's speed wanders by 5-50 % within a minute).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))
from clshade.opencl import probe
from clshade import usd  # noqa: E402
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import ShadingMode  # noqa: E402
from make_benchmark_scene import DEFAULT, build, load as benchmark_scene  # noqa: E402

ROWS = []


def verdict(name: str, figure: float, target: float, unit: str, lower_is_better: bool = True, note: str = ""):
    met = figure <= target if lower_is_better else figure >= target
    by = figure / target if lower_is_better else target / figure
    ROWS.append((name, f"{target:g} {unit}", f"{figure:.2f} {unit}", "met" if met else f"missed by {by:.2f}x", note))


def stages(frame) -> str:
    return ", ".join(f"{k} {v * 1e3:.0f}" for k, v in frame.stages.items())


ROUNDS = 2


def best_frames(jobs: dict) -> dict:
    """name -> the best frame of ROUNDS renders each, the jobs (name -> zero-argument render)
    taking turns, so that a slow spell of the machine falls on every job of a ratio alike."""
    best = {}
    for _ in range(ROUNDS):
        for name, job in jobs.items():
            f = job()
            if name not in best or f.frame_s < best[name].frame_s:
                best[name] = f
    return best


def frame_targets(repeat: int):
    scene = benchmark_scene(DEFAULT, (1920, 1080))
    widest = Renderer()
    w = widest.lanes()
    renderers = {f"width {w} (the probe's)": widest}
    if w != 8 and probe.probe(widest.device, widest.device_info.index, False, 8).ok:
        renderers["width 8"] = Renderer(lanes=8)
    targets = {ShadingMode.PHONG: 60.0, ShadingMode.GOURAUD: 50.0}
    at_8 = {ShadingMode.PHONG: 35.0, ShadingMode.GOURAUD: 30.0}      # issue 32: at width 8, most CPUs' width
    best = best_frames({(label, mode): (lambda r=r, mode=mode: r.render(scene.with_shading(mode), repeat=repeat))
                        for label, r in renderers.items() for mode in targets})
    for (label, mode), f in best.items():
        verdict(f"1080p {mode.name.lower()}, {label}", f.frame_s * 1e3, targets[mode], "ms", note=stages(f))
    for (label, mode), f in best.items():
        if label == "width 8" or w == 8:           # the width-8 renderer, or the probe's when it is 8
            verdict(f"1080p {mode.name.lower()} at width 8 (issue 32)", f.frame_s * 1e3, at_8[mode], "ms",
                    note=stages(f))
    scene4k = benchmark_scene(DEFAULT, (3840, 2160)).with_shading(ShadingMode.PHONG)
    best = best_frames({"1080p": lambda: widest.render(scene.with_shading(ShadingMode.PHONG), repeat=repeat),
                        "4k": lambda: widest.render(scene4k, repeat=max(2, repeat // 2))})
    verdict("4K / 1080p frame, per pixel", best["4k"].frame_s / best["1080p"].frame_s / 4, 2.0, "x",
            note=stages(best["4k"]))
    return widest


def specialisation(r: Renderer, repeat: int):
    from bench_specialize import one_light
    scene = one_light(benchmark_scene(DEFAULT, (1920, 1080)))
    for mode in (ShadingMode.PHONG, ShadingMode.GOURAUD, ShadingMode.FLAT):
        s = scene.with_shading(mode)
        best = best_frames({"spec": lambda: r.render(s, repeat=repeat),
                            "gen": lambda: r.render(s, repeat=repeat, specialize=False)})
        spec, gen = best["spec"], best["gen"]
        verdict(f"specialisation, one light, {mode.name.lower()}", gen.frame_s / spec.frame_s, 1.5, "x",
                lower_is_better=False, note=f"{spec.frame_s * 1e3:.0f} against {gen.frame_s * 1e3:.0f} ms")


def many_lights(r: Renderer, repeat: int):
    street = usd.load(str(HERE.parent / "scenes_usd" / "city_street.usda"), resolution=(1920, 1080))
    eight = street.with_lights(street.lights()[::32])
    for mode in (ShadingMode.PHONG, ShadingMode.GOURAUD):
        best = best_frames({8: lambda: r.render(eight.with_shading(mode).with_settings(light_cull=False), repeat=repeat),
                            256: lambda: r.render(street.with_shading(mode).with_settings(light_cull=True), repeat=repeat)})
        f8, f256 = best[8], best[256]
        verdict(f"256 lights culled / 8 lights, {mode.name.lower()}", f256.frame_s / f8.frame_s, 2.0, "x",
                note=f"{f256.frame_s * 1e3:.0f} against {f8.frame_s * 1e3:.0f} ms")


def against_llvmpipe(repeat: int):
    try:
        from bench_llvmpipe import run
        small = HERE / "out" / "benchmark_small.usdc"
        if not small.exists():
            build(small, spheres=64, rings=18)
        results = run(small, (640, 480), repeat, {ShadingMode.PHONG: 2.0, ShadingMode.GOURAUD: 2.0})
    except Exception as e:  # noqa: BLE001  llvmpipe or PyOpenGL missing: say so, go on
        ROWS.append(("640x480 against llvmpipe", "2x", "not measured", f"({type(e).__name__}: {str(e)[:80]})", ""))
        return
    for mode, (gl_s, cl_s) in results.items():
        verdict(f"640x480 {mode.name.lower()} against llvmpipe", gl_s / cl_s, 2.0, "x", lower_is_better=False,
                note=f"llvmpipe {gl_s * 1e3:.1f} ms, clshade {cl_s * 1e3:.1f} ms")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--rounds", type=int, default=ROUNDS, help="renders of each frame, taking turns (best kept)")
    p.add_argument("--no-llvmpipe", action="store_true")
    a = p.parse_args()
    globals()["ROUNDS"] = max(1, a.rounds)
    if not DEFAULT.exists():
        build(DEFAULT)
    r = frame_targets(a.repeat)
    specialisation(r, a.repeat)
    many_lights(r, max(3, a.repeat // 2))
    if not a.no_llvmpipe:
        against_llvmpipe(a.repeat)
    print(f"\ndevice {r.device_info}\n")
    print("| target | goal | figure | verdict | breakdown (ms) |")
    print("|---|---|---|---|---|")
    for row in ROWS:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
