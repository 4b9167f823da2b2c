"""The whole CLI: analytic scenes, timings, bad input, demo scenes and the published assets."""
import json
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from clshade.commands.cli import main

ROOT = Path(__file__).resolve().parents[2]
REAL = ROOT.parent / "shared" / "real_scenes"

HEADER = '#usda 1.0\n(\n    renderSettingsPrimPath = "/R"\n)\n'
SETTINGS = """
def RenderSettings "R" {
    int2 resolution = (64, 48)
    color3f clshade:globalAmbient = (0, 0, 0)
    rel camera = </Cam>
    %s
}
def Camera "Cam" {
    float focalLength = 50
    float horizontalAperture = 36
    float verticalAperture = 27
    float2 clippingRange = (0.1, 100)
    double3 xformOp:translate = (0, 0, %s)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Material "M" {
    color3f clshade:ambient = (0, 0, 0)
    color3f clshade:diffuse = (0.5, 0.25, 1)
    color3f clshade:specular = (0, 0, 0)
}
def Mesh "Quad" (prepend apiSchemas = ["MaterialBindingAPI"]) {
    point3f[] points = [(-10, -10, 0), (10, -10, 0), (10, 10, 0), (-10, 10, 0)]
    int[] faceVertexCounts = [4]
    int[] faceVertexIndices = [0, 1, 2, 3]
    normal3f[] normals = [(0, 0, 1)] (interpolation = "constant")
    rel material:binding = </M>
}
"""


def write(tmp_path, lights, settings="", eye_z=5.0, name="scene.usda"):
    p = tmp_path / name
    p.write_text(HEADER + textwrap.dedent(SETTINGS % (settings, eye_z)) + textwrap.dedent(lights))
    return p


def render(tmp_path, scene, *args):
    out = tmp_path / "out.png"
    rc = main(["render", str(scene), "-o", str(out), "-q", *args])
    assert rc == 0
    return np.asarray(Image.open(out))


def test_quad_facing_directional_light_has_one_colour(tmp_path):
    scene = write(tmp_path, """
    def DistantLight "Sun" {
        color3f clshade:diffuse = (1, 1, 1)
        color3f clshade:specular = (0, 0, 0)
    }""")
    img = render(tmp_path, scene)
    expected = np.round(np.array([0.5, 0.25, 1.0]) * 255)
    assert np.all(img[..., :3] == expected)               # n . l = 1 everywhere


def test_point_light_at_known_distance(tmp_path):
    """Light 2 units in front of the quad's centre, attenuation 1/(1 + r^2)."""
    scene = write(tmp_path, """
    def SphereLight "L" {
        double3 xformOp:translate = (0, 0, 2)
        uniform token[] xformOpOrder = ["xformOp:translate"]
        color3f clshade:diffuse = (1, 1, 1)
        color3f clshade:specular = (0, 0, 0)
        float3 clshade:attenuation = (1, 0, 1)
    }""")
    img = render(tmp_path, scene, "--resolution", "65x49")
    centre = img[24, 32, :3]                               # a pixel centre on the axis
    # at the centre n . l = 1 and r = 2: d = 1/5
    assert np.array_equal(centre, np.round(np.array([0.5, 0.25, 1.0]) / 5 * 255))


def test_timings_json(tmp_path):
    scene = write(tmp_path, 'def DistantLight "Sun" {}')
    t = tmp_path / "t.json"
    render(tmp_path, scene, "--repeat", "3", "--timings", str(t))
    info = json.loads(t.read_text())
    for key in ("frame_s", "frame_median_s", "compile_s", "load_s", "stages", "triangles", "pixels",
                "lights", "features"):
        assert key in info
    assert info["triangles"] == 2 and info["pixels"] == 64 * 48 and info["lights"] == 1
    assert len(info["frame_times_s"]) == 3 and info["frame_s"] <= info["frame_median_s"]
    assert "specular" in info["features"]["left_out"]


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "clshade", *args], capture_output=True, text=True, cwd=ROOT)


@pytest.mark.parametrize("light, attr", [
    ('def SphereLight "L" { color3f inputs:color = (nan, 1, 1) }', "/L.inputs:color"),
    ('def SphereLight "L" { float3 clshade:attenuation = (0, 0, 0) }', "/L.clshade:attenuation"),
])
def test_bad_light_gives_exit_2_and_one_line(tmp_path, light, attr):
    scene = write(tmp_path, light.replace("{ ", "{\n").replace(" }", "\n}"))
    out = tmp_path / "never.png"
    r = run_cli("render", str(scene), "-o", str(out))
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert str(scene) in r.stderr and attr in r.stderr
    assert not out.exists() and not list(tmp_path.glob(".never*"))


@pytest.mark.parametrize("edit, attr", [
    (("[0, 1, 2, 3]", "[0, 1, 2, 9]"), "/Quad.faceVertexIndices"),
    (("int[] faceVertexCounts = [4]", "int[] faceVertexCounts = [3]"), "/Quad.faceVertexCounts"),
    (("def Mesh", "def Mesh {{{"), ""),
])
def test_bad_mesh_or_file_gives_exit_2(tmp_path, edit, attr):
    scene = write(tmp_path, "")
    scene.write_text(scene.read_text().replace(*edit))
    out = tmp_path / "never.png"
    r = run_cli("render", str(scene), "-o", str(out))
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and str(scene) in r.stderr and attr in r.stderr
    assert not out.exists()


def test_info_and_devices(tmp_path):
    scene = write(tmp_path, 'def DistantLight "Sun" {}', settings='token clshade:fog:mode = "exp"\n int clshade:fog:tableSize = 32')
    r = run_cli("info", str(scene))
    assert r.returncode == 0, r.stderr
    for word in ("triangles  2", "1 directional", "/Cam", "fog        exp", "table of 32", "left out", "exponents  shininess"):
        assert word in r.stdout
    r = run_cli("devices")
    assert r.returncode == 0 and "*" in r.stdout


def test_demo_scenes_render(tmp_path):
    for name in ("three_shadings", "spotlight", "multi_light", "fog_corridor"):
        img = render(tmp_path, ROOT / "scenes_usd" / f"{name}.usda", "--resolution", "160x90")
        assert img.shape == (90, 160, 4)
        assert len(np.unique(img.reshape(-1, 4), axis=0)) > 50, name


def test_spotlight_demo_gouraud_misses_the_spot(renderer):
    from clshade import usd
    scene = usd.load(str(ROOT / "scenes_usd" / "spotlight.usda"), resolution=(400, 200))
    img = renderer.render(scene).image[..., :3].astype(float)
    left, right = img[:, :200].max(), img[:, 200:].max()
    assert right > 200 and left < right - 40          # Phong shows a bright spot, Gouraud a smear


REAL_SCENES = ["Teapot/Teapot.usd", "Teapot/DrawModes.usd",
               "Vehicles/USD_Mini_Car_Kit/assets/vehicles/sedan/asset/sedanFullAsset.usda",
               "OpenChessSet/chess_set.usda"]


@pytest.mark.parametrize("name", REAL_SCENES)
def test_real_assets_framed_and_lit(tmp_path, name, capsys):
    """As usdview shows them (sRGB display), framed, shaded, and with a handful of warnings."""
    path = REAL / name
    if not path.exists():
        pytest.skip("../shared/real_scenes is not beside the checkout")
    img = render(tmp_path, path, "--resolution", "160x120", "--display", "srgb")[..., :3].astype(int)
    warnings = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(warnings) <= 5, warnings
    lit = img.max(axis=2) > 20
    assert 0.05 < lit.mean() < 0.95                       # framed: something, and not everything
    assert not lit[0].all() and not lit[-1].all()
    assert img[lit].std() > 5                             # lit with shading, not one flat colour


def test_fog_plot_and_fog_options(tmp_path):
    scene = ROOT / "scenes_usd" / "fog_corridor.usda"
    out = tmp_path / "curves.png"
    assert main(["fog-plot", str(scene), "-o", str(out)]) == 0
    assert Image.open(out).size[0] > 400
    plain = render(tmp_path, scene, "--resolution", "96x54", "--fog", "none")
    foggy = render(tmp_path, scene, "--resolution", "96x54", "--fog", "linear", "--fog-start", "0",
                   "--fog-end", "5", "--fog-tolerance", "0.002")
    assert np.abs(plain.astype(int) - foggy.astype(int)).max() > 50


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_ends_with_one_line_and_leaves_the_old_output(tmp_path, sig, status):
    out = tmp_path / "out.png"
    out.write_bytes(b"the old image")
    proc = subprocess.Popen([sys.executable, "-m", "clshade", "render", str(ROOT / "scenes_usd" / "fog_corridor.usda"),
                             "-o", str(out), "--resolution", "1920x1080", "--repeat", "3000", "--timings",
                             str(tmp_path / "t.json")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(6)                       # past start-up, inside the render
    if proc.poll() is not None:
        pytest.skip("the render ended before the signal")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err[-500:]
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert out.read_bytes() == b"the old image"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


def test_frames_render_a_time_range_compiling_once(tmp_path):
    """--frames A:B with -o out_###.png: one image per time code, the frame number zero-padded;
    --timings is a list; the kernels compile for the first frame only; a reversed range renders
    backwards (usdrecord's FrameSpec)."""
    scene = tmp_path / "anim.usda"
    scene.write_text('#usda 1.0\n(\n startTimeCode = 1\n endTimeCode = 3\n)\n'
                     'def Sphere "S" {\n double radius.timeSamples = { 1: 0.5, 3: 1.5 }\n}\n'
                     'def Camera "C" {\n double3 xformOp:translate = (0, 0, 8)\n uniform token[] xformOpOrder = ["xformOp:translate"]\n}\n')
    timings = tmp_path / "t.json"
    rc = main(["render", str(scene), "-o", str(tmp_path / "f_###.png"), "--frames", "1:3", "--resolution", "64x48",
               "-q", "--timings", str(timings)])
    assert rc == 0
    records = json.loads(timings.read_text())
    assert [r["time"] for r in records] == [1, 2, 3] and all(r["compile_s"] == 0 for r in records[1:])
    sizes = [(np.asarray(Image.open(tmp_path / f"f_00{k}.png"))[..., :3].max(axis=2) > 0).mean() for k in (1, 2, 3)]
    assert sizes[0] < sizes[1] < sizes[2]                           # the sphere grows
    assert main(["render", str(scene), "-o", str(tmp_path / "nohash.png"), "--frames", "1:3"]) == 2
    assert main(["render", str(scene), "-o", str(tmp_path / "r_#.png"), "--frames", "3:1", "-q", "--timings",
                 str(timings)]) == 0
    assert [r["time"] for r in json.loads(timings.read_text())] == [3, 2, 1]
    assert main(["render", str(scene), "-o", str(tmp_path / "x.png"), "--frames", "1:2:0.5"]) == 2   # no placeholder


def test_frame_names():
    """usdrecord's placeholder rule: the placeholder's width, zero-padded, its decimals after a dot."""
    from clshade.commands.frames import check_names, frame_path
    from clshade.usd.frames import frame_spec
    assert frame_spec("0:2:0.5") == ([0, 0.5, 1, 1.5, 2], 1) and frame_spec("101:110x2")[0] == [101, 103, 105, 107, 109]
    assert frame_spec("3") == ([3.0], 0) and frame_spec("1:2,5:6")[0] == [1, 2, 5, 6]
    assert frame_path("a_####.png", 7) == "a_0007.png" and frame_path("f.###.###.png", 1.5) == "f.001.500.png"
    with pytest.raises(ValueError, match="decimals"):
        check_names("f.###.png", *frame_spec("1:2x0.5"))
    with pytest.raises(ValueError, match="both be written"):
        check_names("f.###.png", *frame_spec("0:1e-7x1e-8"))
    with pytest.raises(ValueError, match="placeholder"):
        check_names("f.##.##.##.png", [1.0], 0)


def test_exposure_display_cull_and_purpose_options(tmp_path):
    """The options reach the scene: --exposure, --display, --cull-style, --purposes."""
    import argparse
    from clshade.commands.options import add_scene_options, load_scene
    from clshade.scene import CullStyle, Display
    p = argparse.ArgumentParser()
    add_scene_options(p)
    path = write(tmp_path, 'def Mesh "RenderOnly" {\n uniform token purpose = "render"\n'
                 ' point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n int[] faceVertexCounts = [3]\n'
                 ' int[] faceVertexIndices = [0, 1, 2]\n}')
    from clshade.commands.options import Options

    def load(*argv):
        args = p.parse_args([str(path), *argv])
        return load_scene(args.scene, Options.from_args(args))
    s = load("--exposure", "1.5", "--display", "srgb", "--cull-style", "nothing")
    assert s.settings.exposure == 1.5 and s.settings.display == Display.SRGB and np.all(s.tri_double_sided == 1)
    base = load()
    assert load("--purposes", "render").num_triangles == base.num_triangles + 1
    with pytest.raises(SystemExit):
        p.parse_args([str(path), "--cull-style", "sideways"])
    with pytest.raises(SystemExit):
        p.parse_args([str(path), "--exposure", "inf"])
    assert CullStyle.NOTHING


def test_real_textures_are_sampled(tmp_path, renderer):
    """The Fancy teapot's flowers and the chess board's squares are their textures, not means:
    the textured image differs from the one whose textures are replaced by their mean."""
    import dataclasses
    from clshade import usd
    cases = [(REAL / "Teapot/Teapot.usd", {"variants": [("modelVariant", "Fancy")]}),
             (REAL / "OpenChessSet/assets/Chessboard/Chessboard.usd", {})]
    for path, kw in cases:
        if not path.exists():
            pytest.skip("../shared/real_scenes is not beside the checkout")
        scene = usd.load(str(path), resolution=(160, 120), **kw).with_settings(exposure=1.65)   # as bright as before
        assert scene.textures is not None and scene.textures.num_bindings >= 1 and len(scene.uv)
        textured = renderer.render(scene).image[..., :3].astype(int)
        mean = renderer.render(dataclasses.replace(scene, textures=None)).image[..., :3].astype(int)
        lit = textured.max(axis=2) > 20
        assert np.abs(textured - mean)[lit].mean() > 3, path.name


def test_info_timings_prints_the_loaders_own_costs(capsys):
    from pathlib import Path
    scene = Path(__file__).resolve().parents[2] / "scenes_usd" / "textured.usda"
    assert main(["info", str(scene), "--timings"]) == 0
    line = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("loading"))
    for part in ("open the stage", "read meshes and materials", "place in world space", "camera and lights", "textures"):
        assert part in line, line


def test_samples_and_transparency_options(tmp_path):
    scene = write(tmp_path, 'def DistantLight "Sun" {\n color3f clshade:diffuse = (1, 1, 1)\n}', eye_z=60.0)
    one = render(tmp_path, scene)
    four = render(tmp_path, scene, "--samples", "4")
    assert set(np.unique(one[..., 3])) <= {0, 255}
    assert len(set(np.unique(four[..., 3])) - {0, 255}) > 0          # fractional coverage at the edges
    assert np.array_equal(render(tmp_path, scene, "--transparency", "layers=2"), one)   # nothing translucent
    for flag, value in (("--samples", "3"), ("--transparency", "layers=0"), ("--transparency", "sorted")):
        r = run_cli("render", str(scene), "-o", str(tmp_path / "never.png"), flag, value)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and flag in r.stderr
    settings = write(tmp_path, 'def DistantLight "Sun" {\n color3f clshade:diffuse = (1, 1, 1)\n}',
                     settings="int clshade:samples = 5", name="bad.usda")
    r = run_cli("render", str(settings), "-o", str(tmp_path / "never.png"))
    assert r.returncode == 2 and "clshade:samples" in r.stderr and "Traceback" not in r.stderr


def test_record_multisamples_as_storm():
    from clshade.commands.cli import build_parser
    from clshade.commands.record import options_of
    args = build_parser().parse_args(["record", "in.usda", "out.png"])
    assert options_of(args).samples == 4
    args = build_parser().parse_args(["record", "in.usda", "out.png", "--samples", "1"])
    assert options_of(args).samples == 1
