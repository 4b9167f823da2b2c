"""`clshade record` takes usdrecord's command lines (docs/record.md): every example of the table
runs, and the rules that usdrecord's source sets hold (the height from the camera's aspect, the
placeholder rule, the camera light, alpha 0 on the background)."""
import re
import shlex
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from clshade.commands.cli import main

ROOT = Path(__file__).resolve().parents[2]
STAGE = '''#usda 1.0
(
    startTimeCode = 1
    endTimeCode = 3
)
def Xform "World" {
    def Sphere "Ball" {
        double radius.timeSamples = { 1: 0.5, 3: 1.0 }
        color3f[] primvars:displayColor = [(0.8, 0.3, 0.2)]
    }
    def Mesh "RenderOnly" {
        uniform token purpose = "render"
        point3f[] points = [(2, 0, 0), (3, 0, 0), (2, 1, 0)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
    }
    def Camera "Wide" {
        float horizontalAperture = 23.9
        float verticalAperture = 10
        double3 xformOp:translate = (0, 0, 8)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    def DistantLight "Sun" {
        float inputs:intensity = 1
    }
}
def Scope "Render" {
    def RenderSettings "Settings" {
        rel camera = </World/Wide>
        int2 resolution = (200, 100)
    }
    def RenderPass "Pass" {
        rel renderSource = </Render/Settings>
    }
}
'''
SESSION = '''#usda 1.0
over "World" {
    over "Ball" {
        color3f[] primvars:displayColor = [(0.1, 0.9, 0.1)]
    }
}
'''


@pytest.fixture
def stage(tmp_path):
    (tmp_path / "s.usda").write_text(STAGE)
    (tmp_path / "session.usda").write_text(SESSION)
    (tmp_path / "out").mkdir()
    return tmp_path


def table_examples() -> list:
    text = (ROOT / "docs" / "record.md").read_text()
    return re.findall(r"`(clshade record [^`]+)`", text)


def record(stage, *argv) -> int:
    return main(["record", *argv, "-q"])


def test_the_table_has_an_example_for_every_flag():
    flags = {"-w", "-cam", "-f", "--frames", "-d", "--colorCorrectionMode", "--complexity", "--purposes",
             "--disableCameraLight", "-rs", "-rp", "--sessionLayer", "--mask", "--renderer", "--disableGpu",
             "--enableDomeLightVisibility", "--memstats"}
    used = {w for ex in table_examples() for w in shlex.split(ex) if w.startswith("-")}
    assert flags <= used, flags - used


@pytest.mark.parametrize("example", table_examples())
def test_every_example_of_the_table_runs(stage, example):
    words = [w.replace("SCENE", str(stage / "s.usda")).replace("OUT", str(stage / "out"))
             .replace("SESSION", str(stage / "session.usda")) for w in shlex.split(example)]
    assert main([*words[1:], "-q"]) == 0, example
    assert list((stage / "out").iterdir()), example


def test_the_height_follows_the_cameras_aspect(stage):
    assert record(stage, str(stage / "s.usda"), str(stage / "a.png"), "-w", "960", "--camera", "Wide") == 0
    assert Image.open(stage / "a.png").size == (960, 401)                  # 960 / 2.39, as usdrecord
    assert record(stage, str(stage / "s.usda"), str(stage / "b.png"), "--camera", "/World/Wide", "-w", "100") == 0
    assert Image.open(stage / "b.png").size == (100, 41)


def test_the_placeholder_rule_and_its_refusals(stage):
    scene = str(stage / "s.usda")
    assert record(stage, scene, str(stage / "f.###.###.png"), "--frames", "1:2x0.5") == 0
    assert sorted(p.name for p in stage.glob("f.*.png")) == ["f.001.000.png", "f.001.500.png", "f.002.000.png"]
    assert record(stage, scene, str(stage / "r_##.png"), "--frames", "3:1") == 0
    assert sorted(p.name for p in stage.glob("r_*.png")) == ["r_01.png", "r_02.png", "r_03.png"]
    assert record(stage, scene, str(stage / "single_####.png")) == 2          # no range: no placeholder
    assert record(stage, scene, str(stage / "x.png"), "--frames", "1:3") == 2   # a range needs one
    assert record(stage, scene, str(stage / "y.#.png"), "--frames", "1:2x0.5") == 2   # too few decimals
    assert not list(stage.glob("single_*")) and not list(stage.glob("y.*"))


def test_usdrecords_lighting_and_alpha(stage, tmp_path):
    scene = str(stage / "s.usda")
    assert record(stage, scene, str(stage / "on.png"), "--camera", "Wide", "-w", "120") == 0
    assert record(stage, scene, str(stage / "off.png"), "--camera", "Wide", "-w", "120", "--disableCameraLight") == 0
    on, off = (np.asarray(Image.open(stage / f"{n}.png")).astype(int) for n in ("on", "off"))
    alpha = on[..., 3]
    assert (alpha == 0).any() and (alpha == 255).any()                              # alpha: coverage,
    assert ((alpha > 0) & (alpha < 255)).any()                                      # Storm's 4 samples at edges
    covered = on[..., 3] == 255
    assert on[covered][:, :3].mean() > off[covered][:, :3].mean() + 5              # the camera light, lights or not
    assert main(["render", scene, str(stage / "render.png"), "--camera", "/World/Wide", "--resolution", "120x50",
                 "--display", "srgb", "-q"]) == 0                                  # render: the scene's lights only
    rendered = np.asarray(Image.open(stage / "render.png")).astype(int)
    assert np.abs(rendered[covered][:, :3] - off[covered][:, :3]).max() <= 1


def test_a_session_layer_and_a_mask(stage):
    scene = str(stage / "s.usda")
    assert record(stage, scene, str(stage / "s.png"), "-cam", "Wide", "-w", "80", "--sessionLayer",
                  str(stage / "session.usda")) == 0
    image = np.asarray(Image.open(stage / "s.png")).astype(int)
    ball = image[image[..., 3] == 255][:, :3]
    assert ball[:, 1].mean() > ball[:, 0].mean()                                   # green from the session layer
    assert record(stage, scene, str(stage / "m.png"), "-cam", "Wide", "-w", "80", "--mask", "/World/Wide") == 0
    assert (np.asarray(Image.open(stage / "m.png"))[..., 3] == 0).all()            # nothing but the camera


def test_a_stage_without_a_camera_is_framed_as_usdrecord_frames_it(tmp_path):
    (tmp_path / "nocam.usda").write_text('#usda 1.0\ndef Cube "C" {\n double size = 2\n}\n')
    assert main(["record", str(tmp_path / "nocam.usda"), str(tmp_path / "c.png"), "-q"]) == 0
    image = np.asarray(Image.open(tmp_path / "c.png"))
    assert image.shape == (700, 960, 4)                                            # 960 / (20.955 / 15.2908)
    rows = np.nonzero((image[..., 3] > 0).any(axis=1))[0]
    assert 0.5 < (rows[-1] - rows[0]) / 700 < 1                                    # the cube fills the width's frame
