"""Fog: parity with the reference, analytic values, tables and their error bound, edge cases."""
import itertools

import numpy as np
import pytest

from clshade.scene import fogtables
from clshade.reference import shading as reference
from clshade.scene.generate import make_scene
from clshade.scene import (Fog, FogDistance, FogEvaluation, FogMode, Light, LightType, Material,
                           Settings, make_camera)
from clshade.scene import generate

LIGHT = [Light(LightType.DIRECTIONAL, direction=(-0.3, -1, -0.5))]


def floor_scene(fog: Fog, size=(96, 64)):
    """A floor receding from a wide camera: distances from 0.5 to 30, depth differs from radial."""
    pos, tris, nrm = generate.grid(size=(40, 40), cells=(12, 12), center=(0, -1, -15), axis="y")
    cam = make_camera((0, 0, 0), (0, -0.3, -1), fovy=70, aspect=size[0] / size[1], near=0.1, far=40)
    return make_scene(pos, tris, nrm, camera=cam, lights=LIGHT, materials=[Material(diffuse=(0.9, 0.6, 0.3))],
                      settings=Settings(width=size[0], height=size[1], fog=fog))


MODES = [Fog(mode=FogMode.LINEAR, start=2, end=25, color=(0.2, 0.4, 0.9)),
         Fog(mode=FogMode.EXP, density=0.1, color=(0.2, 0.4, 0.9)),
         Fog(mode=FogMode.EXP2, density=0.08, color=(0.2, 0.4, 0.9))]


@pytest.mark.parametrize("base, distance, evaluation, precision",
                         itertools.product(MODES, list(FogDistance), list(FogEvaluation), ["single", "double"]))
def test_parity(renderer, base, distance, evaluation, precision):
    if precision == "double" and not renderer.fp64:
        pytest.skip("no fp64")
    fog = Fog(**{**base.__dict__, "distance": distance, "evaluation": evaluation})
    s = floor_scene(fog)
    frame = renderer.render(s, precision=precision, read_back=True)
    ref = reference.shade_visibility(s, frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    assert covered.mean() > 0.3
    err = np.abs(frame.color[..., :3][covered] - ref[covered]).max()
    assert err <= (1e-5 if precision == "single" else 1e-11), err


def test_depth_and_radial_differ_at_the_edges(renderer):
    a = renderer.render(floor_scene(Fog(mode=FogMode.EXP, density=0.1, distance=FogDistance.DEPTH))).image
    b = renderer.render(floor_scene(Fog(mode=FogMode.EXP, density=0.1, distance=FogDistance.RADIAL))).image
    diff = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
    h, w = diff.shape
    assert diff[:, w // 2].max() <= 2 and diff[:, :5].max() > 5       # centre alike, edges not


@pytest.mark.parametrize("mode, f", [
    (Fog(mode=FogMode.LINEAR, start=1, end=9), (9 - 5) / 8),
    (Fog(mode=FogMode.EXP, density=0.2), np.exp(-1.0)),
    (Fog(mode=FogMode.EXP2, density=0.2), np.exp(-1.0)),
])
def test_quad_at_known_distance(renderer, mode, f):
    """A wall 5 units away, black, white fog, depth distance: the image is 1 - f exactly."""
    fog = Fog(**{**mode.__dict__, "color": (1, 1, 1), "distance": FogDistance.DEPTH})
    cam = make_camera((0, 0, 5), (0, 0, 0), fovy=30, aspect=1, near=0.1, far=50)
    pos = [(-9, -9, 0), (9, -9, 0), (9, 9, 0), (-9, 9, 0)]
    s = make_scene(pos, [(0, 1, 2), (0, 2, 3)], normals=[(0, 0, 1)] * 4, camera=cam, lights=[],
                   materials=[Material(ambient=(0, 0, 0), diffuse=(0, 0, 0))],
                   settings=Settings(width=32, height=32, fog=fog))
    frame = renderer.render(s, read_back=True)
    assert np.allclose(frame.color[..., :3], 1 - f, atol=1e-6)


# --- tables ---------------------------------------------------------------------------------------

STIFF = Fog(mode=FogMode.EXP2, density=200.0)     # f falls from 1 to 0 within ~0.01 units


def measured_table_error(fog, z0, z1, n):
    z = np.linspace(z0, z1, 200_001)
    return np.abs(reference.fog_table_lookup(fog, z0, z1, n, z) - reference.fog_factor(fog, z)).max()


@pytest.mark.parametrize("fog", [MODES[1], MODES[2]])
def test_table_error_falls_as_h_squared(fog):
    z0, z1 = 0.1, 40.0
    sizes = [16, 32, 64, 128, 256]
    errors = [measured_table_error(fog, z0, z1, n) for n in sizes]
    for n, e in zip(sizes, errors):
        assert e <= fogtables.error_bound(fog, z0, z1, n)              # the bound holds
        assert e >= fogtables.error_bound(fog, z0, z1, n) / 8          # and is not loose by much
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 1.8), rates                              # halving h quarters the error


def test_linear_table_error_falls_as_h():
    fog = MODES[0]
    sizes = (17, 33, 65, 129, 257)
    errors = [measured_table_error(fog, 0.1, 40.0, n) for n in sizes]
    assert all(e <= fogtables.error_bound(fog, 0.1, 40.0, n) for e, n in zip(errors, sizes))
    # where a kink falls inside its cell varies with N, so the rate shows over the whole range
    assert errors[-1] < errors[0] / 8


@pytest.mark.parametrize("fog", MODES + [STIFF, Fog(mode=FogMode.LINEAR, start=3, end=3)])
@pytest.mark.parametrize("tolerance", [1e-2, 1 / 512, 1e-4])
def test_tolerance_is_met(fog, tolerance):
    z0, z1 = 0.001, 40.0
    n = fogtables.table_size(fog, z0, z1, tolerance)
    if n == 0:                                            # no table meets it: exact evaluation
        assert fog.mode == FogMode.LINEAR and fog.start == fog.end
        return
    assert measured_table_error(fog, z0, z1, n) <= tolerance
    if n > 2:
        assert fogtables.error_bound(fog, z0, z1, n - 1) > tolerance     # the smallest such table


def test_tolerance_through_the_renderer(renderer):
    s = floor_scene(Fog(mode=FogMode.EXP2, density=0.08, tolerance=1e-3))
    frame = renderer.render(s, read_back=True)
    n = frame.stats["fog_table_size"]
    assert n >= 2
    exact = reference.shade_visibility(s, frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    assert np.abs(frame.color[..., :3][covered] - exact[covered]).max() <= 1e-3 + 1e-5
    table = reference.shade_visibility(s, frame.vis_tri, frame.vis_bary, fog_table_n=n)
    assert np.abs(frame.color[..., :3][covered] - table[covered]).max() <= 1e-5


# --- edge cases -----------------------------------------------------------------------------------

@pytest.mark.parametrize("fog", [
    Fog(mode=FogMode.LINEAR, start=5, end=5),            # a step
    Fog(mode=FogMode.LINEAR, start=20, end=3),           # end before start
    Fog(mode=FogMode.LINEAR, start=-10, end=10),         # start behind the camera
    Fog(mode=FogMode.EXP, density=0.0),
    Fog(mode=FogMode.EXP2, density=0.0),
    Fog(mode=FogMode.EXP2, density=1e30),
    Fog(mode=FogMode.EXP, density=1e30),
    Fog(mode=FogMode.EXP2, density=200.0, table_size=1024),
])
def test_edge_cases_finite(renderer, fog):
    for evaluation in FogEvaluation:
        s = floor_scene(Fog(**{**fog.__dict__, "evaluation": evaluation}))
        frame = renderer.render(s, read_back=True)
        assert np.all(np.isfinite(frame.color))
        assert frame.color.min() >= 0 and frame.color.max() <= 1
        ref = reference.shade_visibility(s, frame.vis_tri, frame.vis_bary,
                                         fog_table_n=frame.stats["fog_table_size"])
        covered = frame.vis_tri >= 0
        err = np.abs(frame.color[..., :3][covered] - ref[covered])
        assert np.mean(err > 1e-4) < 0.002          # a step may round either way right at its edge


def test_step_fog_is_a_step():
    z = np.array([4.999, 5.0, 5.001])
    assert reference.fog_factor(Fog(mode=FogMode.LINEAR, start=5, end=5), z).tolist() == [1, 1, 0]


@pytest.mark.parametrize("mode", [FogMode.LINEAR, FogMode.EXP, FogMode.EXP2])
def test_fog_fitted_to_the_scene(mode):
    """docs/spec.md §5: fog switched on without parameters is fitted to the depths the camera
    sees, [z_near, z_far]: linear start/end there, exp 2/z_far, exp2 sqrt(2)/z_far (f = e^-2)."""
    s = floor_scene(Fog())
    fog = fogtables.fitted_fog(Fog(mode=mode, distance=FogDistance.DEPTH), s.camera, s.positions)
    rel = s.positions - s.camera.eye
    clip = s.camera.world_to_clip(s.positions)
    inside = np.all(np.abs(clip[:, :3]) <= clip[:, 3:4], axis=1)
    z = (rel @ s.camera.forward)[inside]
    assert fog.fitted
    if mode == FogMode.LINEAR:
        assert (fog.start, fog.end) == pytest.approx((z.min(), z.max()))
    else:
        f_far = reference.fog_factor(fog, np.array([z.max()]))[0]
        assert f_far == pytest.approx(np.exp(-2))


def test_fitted_fog_from_the_command_line(tmp_path):
    """`--fog exp2` on a scene 300 units deep fogs it by distance, not everything; an explicit
    density is kept; `clshade info` says what was chosen."""
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    deep = tmp_path / "deep.usda"
    deep.write_text('#usda 1.0\ndef Mesh "Floor" {\n point3f[] points = [(-50, -2, -10), (50, -2, -10), (50, -2, -300), (-50, -2, -300)]\n'
                    ' int[] faceVertexCounts = [4]\n int[] faceVertexIndices = [0, 1, 2, 3]\n}\n'
                    'def Camera "Cam" {\n float2 clippingRange = (1, 1000)\n}\n')
    from clshade.commands.options import add_scene_options, load_scene
    import argparse
    p = argparse.ArgumentParser()
    add_scene_options(p)
    from clshade.commands.options import Options
    scene = load_scene(str(deep), Options.from_args(p.parse_args([str(deep), "--fog", "exp2"])))
    assert scene.settings.fog.fitted and scene.settings.fog.density == pytest.approx(np.sqrt(2) / 300, rel=0.05)
    kept = load_scene(str(deep), Options.from_args(p.parse_args([str(deep), "--fog", "exp2", "--fog-density", "0.5"])))
    assert not kept.settings.fog.fitted and kept.settings.fog.density == 0.5
    r = subprocess.run([sys.executable, "-m", "clshade", "info", str(deep), "--fog", "exp2"], capture_output=True,
                       text=True, cwd=root)
    assert r.returncode == 0 and "fitted to the scene's depths" in r.stdout
