"""Animations: the carousel demo (48 frames: an orbiting camera, two moving lights, a bouncing
ball) at 640x360 and 1920x1080, frames per second four ways (prints figures; asserts nothing).

    python benchmarks/bench_frames.py [--frames 0:47] [--resolutions 640x360,1920x1080]
                                      [--before /path/to/an/older/checkout]

- **frame by frame**: each frame's load (the stage opened again), render and write (Pillow's
  default compression, 6) one after the other, as a loop over ``usd.load`` and
  ``Renderer.render`` would.
- **parts in sequence**: the same with this release's parts (the stage opened once per range,
  no warm-up frame, PNG compression 1), one after the other: the per-frame breakdown.
- **pipelined**: ``clshade render --frames`` (the loader and writer threads overlapping the
  render).
- **Dask W x C**: a LocalCluster of W workers of C PoCL threads each, for every split with
  W x C = the cores; the cluster's start is printed apart.
- **before** (with ``--before``): ``python -m clshade render --frames`` in another checkout.

Target (issue 31): the pipelined wall time per frame within 1.3x of the slowest of load, render
and write (each measured alone, in the parts-in-sequence run). The render alone keeps every
core busy, so no schedule is faster than the process's CPU time a frame over the cores: the
last line compares with that floor too. Per-frame figures leave out the first frame (a new
Renderer, the programs from the cache, the warm-up frame: printed apart),
except Dask's, which include each worker's first frame.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from clshade import usd  # noqa: E402
from clshade.commands import animate, dask_frames  # noqa: E402
from clshade.commands.options import Options  # noqa: E402
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.output import save_image  # noqa: E402
from clshade.usd.cache import RangeCache  # noqa: E402

SCENE = str(ROOT / "scenes_usd" / "carousel.usda")


def frame_by_frame(times, size, folder):
    """Per frame: (load, render, write) seconds, the old way."""
    r, parts = Renderer(), []
    for t in times:
        t0 = time.perf_counter()
        scene = usd.load(SCENE, time=t, resolution=size)
        t1 = time.perf_counter()
        frame = r.render(scene)
        t2 = time.perf_counter()
        save_image(os.path.join(folder, f"a.{int(t):04d}.png"), frame.image, png_compression=6)
        parts.append((t1 - t0, t2 - t1, time.perf_counter() - t2))
    return parts


def in_sequence(times, size, folder):
    """Per frame: (load, render, write) seconds with this release's parts, one after the other."""
    r, cache, parts = Renderer(), RangeCache(), []
    for t in times:
        t0 = time.perf_counter()
        scene = usd.load(SCENE, time=t, resolution=size, cache=cache)
        t1 = time.perf_counter()
        frame = r.render(scene)
        t2 = time.perf_counter()
        save_image(os.path.join(folder, f"b.{int(t):04d}.png"), frame.image)
        parts.append((t1 - t0, t2 - t1, time.perf_counter() - t2))
    return parts


def job(spec, size, folder, name):
    return animate.Job(scene=SCENE, options=Options.from_kwargs(resolution=size), frames=spec,
                       output=os.path.join(folder, name + ".####.png"), quiet=True)


def cpu_seconds():
    """This process's CPU time, every thread's (PoCL's included), user and system."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def pipelined(spec, size, folder):
    """(wall seconds, records, CPU seconds) of the pipelined loop."""
    j = job(spec, size, folder, "c")
    frames = animate.frame_list(j)
    loop = animate.Loop(j, len(frames))
    t0, c0 = time.perf_counter(), cpu_seconds()
    try:
        loop.run(frames)
    finally:
        loop.close()
    return time.perf_counter() - t0, loop.timings.records, cpu_seconds() - c0


def on_dask(spec, size, folder, split):
    """(cluster start seconds, range wall seconds) on a LocalCluster of ``split``."""
    t0 = time.perf_counter()
    client, cluster = dask_frames.client_for("local", split)
    try:
        client.register_plugin(dask_frames.RendererPlugin())
        started = time.perf_counter() - t0
        t1 = time.perf_counter()
        dask_frames.dask_records(job(spec, size, folder, f"d{split[0]}"), client)
        return started, time.perf_counter() - t1
    finally:
        client.close()
        cluster.close()


def before(checkout, spec, size, folder):
    env = {**os.environ, "PYTHONPATH": checkout}
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "clshade", "render", SCENE, "--frames", spec, "--resolution",
                    f"{size[0]}x{size[1]}", "-o", os.path.join(folder, "e.####.png")],
                   env=env, cwd=checkout, check=True, capture_output=True)
    return time.perf_counter() - t0


def splits(cores):
    return [(w, cores // w) for w in range(1, cores + 1) if cores % w == 0]


def mean(xs):
    return sum(xs) / len(xs)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--frames", default="0:47")
    p.add_argument("--resolutions", default="640x360,1920x1080")
    p.add_argument("--before", help="an older checkout, timed through its command line")
    a = p.parse_args()
    from clshade.usd.frames import frame_spec
    times, _ = frame_spec(a.frames)
    n, cores = len(times), os.cpu_count() or 1
    print(f"device {Renderer().device_info}; carousel, {n} frames, {cores} cores")
    for res in a.resolutions.split(","):
        size = tuple(int(x) for x in res.split("x"))
        folder = tempfile.mkdtemp(prefix="bench_frames_")
        try:
            print(f"\n{res}\n| way | frames/s | ms per frame | load ms | render ms | write ms |\n|---|---|---|---|---|---|")
            for label, fn in (("frame by frame", frame_by_frame), ("parts in sequence", in_sequence)):
                parts = fn(times, size, folder)[1:]        # the first frame builds the programs
                load, render, write = (mean([x[i] for x in parts]) for i in range(3))
                total = load + render + write
                print(f"| {label} | {1 / total:.1f} | {total * 1e3:.1f} | {load * 1e3:.1f} | {render * 1e3:.1f} "
                      f"| {write * 1e3:.1f} |")
                if label == "parts in sequence":
                    slowest = max(load, render, write)
            _, _, cpu_first = pipelined(f"{times[0]:g}", size, folder)   # the Renderer and one frame
            wall, records, cpu = pipelined(a.frames, size, folder)
            first = records[0]["elapsed_s"]
            per = (records[-1]["elapsed_s"] - first) / (n - 1)  # from the first frame's end to the last's
            cpu = (cpu - cpu_first) / (n - 1)                    # CPU seconds a frame after the first
            floor = cpu / cores                                  # the cores kept busy: no schedule beats it
            part = {k: mean([r[k] for r in records[1:]]) * 1e3 for k in ("load_s", "render_s", "write_s")}
            print(f"| pipelined (first frame {first:.2f} s apart) | {1 / per:.1f} | {per * 1e3:.1f} | {part['load_s']:.1f} | {part['render_s']:.1f} "
                  f"| {part['write_s']:.1f} |")
            for split in splits(cores):
                started, wall = on_dask(a.frames, size, folder, split)
                print(f"| Dask {split[0]} x {split[1]} (start {started:.1f} s apart; first frames in) | {n / wall:.1f} "
                      f"| {wall / n * 1e3:.1f} | | | |")
            if a.before:
                wall = before(a.before, a.frames, size, folder)
                print(f"| before (its command line, process start included) | {n / wall:.1f} | {wall / n * 1e3:.1f} "
                      f"| | | |")
            ratio = per / slowest
            print(f"  pipelined / slowest part = {per * 1e3:.1f} / {slowest * 1e3:.1f} ms = {ratio:.2f}x "
                  f"(target <= 1.3x: {'met' if ratio <= 1.3 else f'missed by {ratio / 1.3:.2f}x'})")
            print(f"  CPU per frame {cpu * 1e3:.1f} core-ms on {cores} cores: floor {floor * 1e3:.1f} ms a frame; "
                  f"pipelined / max(slowest part, floor) = {per / max(slowest, floor):.2f}x")
        finally:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
