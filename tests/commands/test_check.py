"""`clshade check`: every stiff case passes docs/spec.md §1's precision clause with finite pixels,
and the naive formulation fails where it should (so the check can tell the two apart)."""
import json

import numpy as np

import pytest

from clshade.commands import check
from clshade.commands.cli import main

CASES = check.cases()


def test_the_issue_s_cases_are_all_there():
    names = " | ".join(c.name for c in CASES)
    for s in ("shininess 0", "shininess 1 ", "shininess 128", "shininess 10000", "shininess 1e+06"):
        assert s.strip() in names
    for e in ("spot exponent 0", "spot exponent 1000", "spot exponent 1e+06"):
        assert e in names
    for c in (0, 0.001, 45, 89.999, 90, 179.9, 180):
        assert f"spot cutoff {c:g} deg" in names
    for s in ("light on the surface", "1e-6 above", "1e7 away", "(1e-30, 0, 0)", "(0, 0, 1e+30)",
              "front inside one pixel", "start = end", "at 1e+06", "at 1e+08", "near 1e-4, far 1e7",
              "slivers", "zero normals", "non-unit normals", "grazing", "intensity 1e30"):
        assert s in names, s


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_case_passes(renderer, case):
    row = check.run_case(renderer, case)
    assert row["pixels"] > 0, "the case must cover pixels to test anything"
    assert row["nonfinite"] == 0
    assert row["pass"], row


@pytest.mark.parametrize("name", ["shininess 1e+06", "spot exponent 1e+06", "at 1e+08", "zero normals",
                                  "attenuation (0, 0, 0)", "light on the surface"])
def test_naive_formulation_fails_where_the_stable_one_is_needed(renderer, name):
    row = check.run_case(renderer, next(c for c in CASES if name in c.name))
    assert row["pass"] and not row["naive_pass"]


def test_sensitivity_is_zero_where_the_image_is_flat(renderer):
    case = next(c for c in CASES if c.name.startswith("attenuation (1e-30"))   # saturated: constant
    frame = renderer.render(case.scene, read_back=True)
    from clshade.reference import shading as reference
    exact = reference.shade_visibility(case.scene, frame.vis_tri, frame.vis_bary)
    assert check.sensitivity(case.scene, frame.vis_tri, frame.vis_bary, exact).max() == 0


def test_two_lights_on_the_surface_at_once_are_ill_conditioned(renderer):
    """Found by the property tests: a directional and a point light, each just on the lit side
    of a quad (n . l = 1e-141 and 1e-44), each saturate its specular term alone; float32 puts
    both on the surface (n . l = 0, unlit in the opengl model). Moving one light at a time the
    exact value stays 1; moving them together it drops to 0, so the pixels are ill-conditioned."""
    from clshade.reference import shading as reference
    from clshade.scene.generate import quad_scene
    from clshade.scene import Light, LightModel, LightType, Material, Settings, ShadingMode
    zero = (0.0, 0.0, 0.0)
    m = Material(ambient=zero, diffuse=zero, specular=(0, 0, 1), emissive=zero, shininess=0.0)
    lights = [Light(LightType.DIRECTIONAL, direction=(0, 1, -1.7e-141), diffuse=zero, specular=(0, 0, 1),
                    ambient=zero, attenuation=zero),
              Light(LightType.POINT, position=(0, 0, 1.2e-44), diffuse=zero, specular=(0, 0, 1), ambient=zero,
                    attenuation=zero)]
    scene = quad_scene(lights, m, size=(48, 36), shading=ShadingMode.PHONG,
                       settings=Settings(48, 36, global_ambient=zero, light_model=LightModel.OPENGL))
    frame = renderer.render(scene, read_back=True, specialize=False)
    exact = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    assert exact[..., 2][covered].min() == 1 and np.mean(frame.color[..., 2][covered] == 0) > 0.5
    assert check.sensitivity(scene, frame.vis_tri, frame.vis_bary, exact)[covered].min() == 1
    assert check.run_case(renderer, check.Case("two on the surface", "property", scene), specialize=False)["pass"]


def test_cli_check_writes_its_table(tmp_path, capsys):
    assert main(["check", "-k", "shininess", "-q", "-o", str(tmp_path / "c.md"), "--json", str(tmp_path / "c.json")]) == 0
    rows = json.loads((tmp_path / "c.json").read_text())
    assert len(rows) == 5 and all(r["pass"] for r in rows)
    assert "| shininess 128 |" in (tmp_path / "c.md").read_text()
    assert "5 of 5 cases pass" in capsys.readouterr().out


def test_cli_check_without_a_matching_case_is_refused(tmp_path, capsys):
    table = tmp_path / "c.md"
    table.write_text("the user's table")
    assert main(["check", "-k", "nomatch", "-q", "-o", str(table)]) == 2
    assert table.read_text() == "the user's table"
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nomatch" in err[0]
