"""USD loading against scene size: many small meshes, native instances and a PointInstancer
(prints a table; asserts nothing).

    python benchmarks/bench_loader.py [--sizes 1000,10000,100000] [--published]

``--published`` loads the OpenChessSet (../shared/real_scenes: 21 meshes, 1.4 M triangles, 30
2048² textures through MaterialX) in a new process each time, cold (an empty clshade cache
folder: every mip chain built) and warm (the same folder again: the chains read back).

Each scene is written to benchmarks/out/ (not committed) and loaded with clshade.usd.load in
this process; the figure is the wall time of the load (open, traverse, flatten, world space),
per scene and per prim. The issue's figure before the batched loader: 0.54 ms per
one-triangle mesh (10^5 in 54 s).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from pxr import Sdf, Vt  # noqa: E402

from clshade import usd  # noqa: E402

OUT = Path(__file__).resolve().parent / "out"


def one_triangle_meshes(n: int) -> Path:
    path = OUT / f"loader_meshes_{n}.usdc"
    if path.exists():
        return path
    layer = Sdf.Layer.CreateNew(str(path))
    with Sdf.ChangeBlock():
        for i in range(n):
            p = Sdf.CreatePrimInLayer(layer, f"/M{i}")
            p.specifier, p.typeName = Sdf.SpecifierDef, "Mesh"
            for name, kind, value in (("points", Sdf.ValueTypeNames.Point3fArray,
                                       Vt.Vec3fArray([(i, 0, 0), (i + 1, 0, 0), (i, 1, 0)])),
                                      ("faceVertexCounts", Sdf.ValueTypeNames.IntArray, Vt.IntArray([3])),
                                      ("faceVertexIndices", Sdf.ValueTypeNames.IntArray, Vt.IntArray([0, 1, 2]))):
                Sdf.AttributeSpec(p, name, kind).default = value
    layer.Save()
    return path


def instancer(n: int) -> Path:
    path = OUT / f"loader_instancer_{n}.usda"
    if not path.exists():
        positions = ", ".join(f"({i % 1000}, {i // 1000}, 0)" for i in range(n))
        path.write_text(f'#usda 1.0\ndef PointInstancer "PI" {{\n rel prototypes = </PI/Protos/Cube>\n'
                        f' int[] protoIndices = [{", ".join("0" * n)}]\n point3f[] positions = [{positions}]\n'
                        f' def Scope "Protos" {{\n  def Cube "Cube" {{\n   double size = 0.5\n  }}\n }}\n}}\n')
    return path


def measure(path: Path, n: int, what: str):
    t = time.perf_counter()
    scene = usd.load(str(path))
    s = time.perf_counter() - t
    print(f"| {what} | {n:,} | {scene.num_triangles:,} | {s:.2f} | {1e3 * s / n:.3f} |")


CHESS = Path(__file__).resolve().parents[2] / "shared" / "real_scenes" / "OpenChessSet" / "chess_set.usda"


def published():
    """The OpenChessSet's load, cold then warm, each in a new process (no image in memory)."""
    import os
    import subprocess
    import tempfile
    if not CHESS.exists():
        print(f"(no {CHESS}: skipped)")
        return
    code = ("import time; t = time.perf_counter(); from clshade import usd; s = usd.load(%r); "
            "print(f'{time.perf_counter() - t:.2f} {s.num_triangles} {s.textures.num_bindings}')" % str(CHESS))
    print("| OpenChessSet | load s (import included) | triangles | texture bindings |\n|---|---|---|---|")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, CLSHADE_CACHE_DIR=cache, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
        for what in ("cold", "warm", "warm"):
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout.split()
            print(f"| {what} | {out[0]} | {int(out[1]):,} | {out[2]} |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="1000,10000,100000")
    ap.add_argument("--published", action="store_true", help="only the OpenChessSet, cold and warm")
    args = ap.parse_args()
    if args.published:
        return published()
    OUT.mkdir(exist_ok=True)
    sizes = [int(x) for x in args.sizes.split(",")]
    print("| scene | prims | triangles | load s | ms per prim |\n|---|---|---|---|---|")
    for n in sizes:
        measure(one_triangle_meshes(n), n, "one-triangle meshes")
    for n in sizes:
        measure(instancer(n), n, "PointInstancer of cubes")


if __name__ == "__main__":
    main()
