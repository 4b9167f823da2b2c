"""`clshade report`: the configuration matrix, the error measures, the Pareto front, the
tessellation sweep and the files a report writes."""
import json
from pathlib import Path

import numpy as np
import pytest

from clshade.commands import report

from clshade import usd
from clshade.commands.cli import main
from clshade.scene.generate import quad_scene
from clshade.scene import FogMode, ShadingMode

ROOT = Path(__file__).resolve().parents[2]
DEMOS = sorted((ROOT / "scenes_usd").glob("*.usda"))


def test_matrix_leaves_out_fog_rows_without_fog():
    scene = usd.load(str(ROOT / "scenes_usd" / "multi_light.usda"))
    assert scene.settings.fog.mode == FogMode.NONE
    configs = report.configurations(scene, fp64=True)
    assert all(c.fog == "exact" for c in configs)
    assert {c.shading for c in configs} == {ShadingMode.FLAT, ShadingMode.GOURAUD, ShadingMode.PHONG}
    assert {(c.precision, c.specialize) for c in configs} == {("single", True), ("double", True), ("single", False)}
    assert not any(c.precision == "double" for c in report.configurations(scene, fp64=False))


def test_matrix_with_fog_has_vertex_fog_and_tables():
    scene = usd.load(str(ROOT / "scenes_usd" / "fog_corridor.usda"))
    configs = report.configurations(scene, fp64=True)
    fogs = {(c.fog, c.table) for c in configs}
    assert ("vertex", 0) in fogs and ("exact", 0) in fogs
    assert {8, 32, 128} <= {n for f, n in fogs if f == "table"}
    assert len({n for f, n in fogs if f == "table"}) == 4            # plus the half-step tolerance's size


def test_as_authored_row_only_for_mixed_shading():
    mixed = usd.load(str(ROOT / "scenes_usd" / "three_shadings.usda"))
    assert any(c.shading is None for c in report.configurations(mixed, True))
    single = usd.load(str(ROOT / "scenes_usd" / "fog_corridor.usda"))
    assert not any(c.shading is None for c in report.configurations(single, True))


def test_image_error_in_8_bit_steps():
    exact = np.full((4, 5, 3), 0.5)
    covered = np.ones((4, 5), bool)
    covered[0, 0] = False
    image = np.full((4, 5, 4), 128, np.uint8)                          # 0.5 * 255 = 127.5
    e = report.image_error(image, exact, covered)
    assert e["max"] == pytest.approx(0.5) and e["over_one_step"] == 0
    image[1, 1, 0] = 131                                               # 3.5 steps off
    image[0, 0, :] = 0                                                 # not covered: not counted
    e = report.image_error(image, exact, covered)
    assert e["max"] == pytest.approx(3.5)
    assert e["over_one_step"] == pytest.approx(1 / 19)
    assert e["psnr"] == pytest.approx(20 * np.log10(255 / e["rms"]))


def test_pareto_front():
    rows = [{"config": n, "frame_median_ms": t, "error_rms": e}
            for n, t, e in (("a", 1, 5), ("b", 2, 6), ("c", 3, 1), ("d", 4, 1), ("e", 5, 0.1))]
    assert [r["config"] for r in report.pareto(rows)] == ["a", "c", "e"]


def test_mean_triangle_area():
    s = quad_scene([], size=(64, 48))                                  # a 2 x 2 quad, 3 units away, 45 degrees
    px_per_unit = 48 / (2 * 3 * np.tan(np.radians(22.5)))
    assert report.mean_triangle_area(s) == pytest.approx(2 * px_per_unit ** 2, rel=1e-6)


def test_report_end_to_end(tmp_path):
    out = tmp_path / "r"
    assert main(["report", str(ROOT / "scenes_usd" / "fog_corridor.usda"), "--resolution", "192x108", "--quick",
                 "-q", "-o", str(out)]) == 0
    for name in ("report.md", "report.json", "error_vs_time.png", "tessellation.png"):
        assert (out / name).stat().st_size > 0, name
    doc = json.loads((out / "report.json").read_text())
    rows = {r["config"]: r for r in doc["configurations"]}
    # 24, light culling on in two modes, and 1, 4, 8 and 16 samples at the edges
    assert len(rows) == len(doc["configurations"]) == 30
    assert sum("lights culled" in name for name in rows) == 2
    times = [r["frame_median_ms"] for r in doc["configurations"]]
    assert times == sorted(times)                                       # sorted by time
    # the exact configuration errs only by rounding to 8 bits
    assert rows["phong, double"]["error_max"] <= 0.5 + 1e-6
    assert rows["phong, single"]["error_max"] <= 0.5 + 0.01
    # approximations cost accuracy, in the expected order
    assert rows["gouraud, single"]["error_rms"] > rows["phong, single"]["error_rms"]
    assert rows["flat, single"]["error_rms"] > rows["phong, single"]["error_rms"]
    assert rows["phong, fog table 8, single"]["error_max"] > rows["phong, fog table 128, single"]["error_max"]
    assert any(r["pareto"] for r in doc["configurations"])
    heat = sorted(p.name for p in out.glob("heatmap_*.png"))
    assert len(heat) == 4                                               # one per shading mode, one of samples
    edges = [rows[f"phong, {n} sample{'s' * (n > 1)} (edges)"]["error_rms"] for n in (1, 4, 8, 16)]
    assert edges == sorted(edges, reverse=True) and edges[-1] < edges[0] / 2
    md = (out / "report.md").read_text()
    assert "| 1 |" in md and "Pareto" in md and "Tessellation sweep" in md
    sweep = doc["tessellation_sweep"]
    gouraud = [r for r in sweep if r["shading"] == "gouraud"]
    phong = [r for r in sweep if r["shading"] == "phong"]
    assert gouraud[0]["error_rms"] > 4 * gouraud[-1]["error_rms"]       # Gouraud closes in as triangles shrink
    assert all(r["error_max"] <= 0.5 + 0.01 for r in phong)
    areas = [r["pixels_per_triangle"] for r in gouraud]
    assert areas == sorted(areas, reverse=True)


def test_report_measures_the_translucent_layers(tmp_path):
    out = tmp_path / "g"
    assert main(["report", str(ROOT / "scenes_usd" / "glass.usda"), "--resolution", "96x54", "--quick", "--no-sweep",
                 "-q", "-o", str(out)]) == 0
    rows = {r["config"]: r for r in json.loads((out / "report.json").read_text())["configurations"]}
    exact, one = rows["phong, transparency exact (sorted layers)"], rows["phong, transparency layers=1"]
    assert exact["error_max"] <= 0.5 + 0.01                             # sorted: only the rounding to 8 bits
    assert one["error_rms"] > exact["error_rms"] and one["layers"] == 1 and exact["layers"] >= 2


@pytest.mark.parametrize("path", DEMOS, ids=lambda p: p.stem)
def test_report_runs_on_every_demo(path, tmp_path):
    assert main(["report", str(path), "--resolution", "96x64", "--quick", "--no-sweep", "-q", "-o", str(tmp_path)]) == 0
    assert (tmp_path / "report.md").exists()
