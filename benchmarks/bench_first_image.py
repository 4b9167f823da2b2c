"""Time to the first image (issue 32): the README's first render, `clshade render
scenes_usd/three_shadings.usda -o three_shadings.png`, on a fresh machine and again warm; then
each of NEW_SCENES, whose feature sets are new to the caches (the probe answered, their
programs never built): what a user waits for on a scene unlike those rendered before; and the
demo again at 1920x1080 ("demo 1080p"): a feature set met before, at a size not rendered yet.

    python benchmarks/bench_first_image.py [--runs 2]

"Fresh" is a new process with CLSHADE_CACHE_DIR, POCL_CACHE_DIR and HOME set to empty
temporary folders: no probe answer, no PoCL build. The wall time of the command is split into
the probe (the children's seconds, from the probe's record), compile, load, frame and write (the
render's --timings; compile includes the code PoCL generates at each kernel's first launch),
and the rest (Python's imports, the device's start, the upload). Prints a table; asserts
nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes_usd" / "three_shadings.usda"
NEW_SCENES = ("fog_corridor.usda", "spotlight.usda", "textured.usda")


def one(env: dict, folder: Path, name: str, scene: Path = SCENE, *options: str) -> dict:
    out, timings = folder / f"{name}.png", folder / f"{name}.json"
    t = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "clshade", "render", str(scene), "-o", str(out), "--timings",
                           str(timings), "-q", *options], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if done.returncode:
        raise SystemExit(f"the render failed: {done.stderr.strip()}")
    rec = json.loads(timings.read_text())
    probe_s = 0.0
    for record in (Path(env["CLSHADE_CACHE_DIR"]) / "probe").glob("*.json"):
        for widths in json.loads(record.read_text())["results"].values():
            probe_s = max([probe_s] + [w["seconds"] for w in widths.values()])   # the children ran side by side
    if name != "cold":
        probe_s = 0.0                                      # answered from the record
    parts = {"probe": probe_s, "compile": rec["compile_s"], "load": rec["load_s"], "frame": rec["frame_s"],
             "write": rec.get("write_s", 0.0)}
    parts["rest"] = wall - sum(parts.values())
    return {"wall": wall, **parts}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=2, help="fresh machines to measure")
    args = ap.parse_args()
    print("| run | wall s | probe | compile | load | frame | write | rest (imports, device, upload) |")
    print("|---|---|---|---|---|---|---|---|")
    for k in range(args.runs):
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            for sub in ("clshade", "pocl", "home"):
                (tmp / sub).mkdir()
            env = dict(os.environ, CLSHADE_CACHE_DIR=str(tmp / "clshade"), POCL_CACHE_DIR=str(tmp / "pocl"),
                       HOME=str(tmp / "home"), PYTHONPATH=str(ROOT))
            env.pop("XDG_CACHE_HOME", None)
            runs = [("cold", SCENE), ("warm", SCENE)] + [(n, ROOT / "scenes_usd" / n) for n in NEW_SCENES]
            runs.append(("demo 1080p", SCENE, "--resolution", "1920x1080"))
            for name, scene, *options in runs:
                r = one(env, tmp, name.split(".")[0].replace(" ", "_"), scene, *options)
                print(f"| {name} {k + 1} | {r['wall']:.2f} | {r['probe']:.2f} | {r['compile']:.2f} | {r['load']:.3f} "
                      f"| {r['frame'] * 1e3:.1f} ms | {r['write']:.3f} | {r['rest']:.2f} |")


if __name__ == "__main__":
    main()
