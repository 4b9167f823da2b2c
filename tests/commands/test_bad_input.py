"""Bad and hostile input (docs/spec.md §6): one line naming file, prim and attribute, exit status
2, no traceback, no file written or replaced; or rendered with one warning per kind. One test
per class of defect, and a hypothesis fuzz test over every attribute clshade reads."""
import os
import stat
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from PIL import Image

from clshade.commands.cli import main

QUAD = ('def Mesh "Quad" {\n point3f[] points = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]\n'
        ' int[] faceVertexCounts = [4]\n int[] faceVertexIndices = [0, 1, 2, 3]\n%s\n}\n')
CAMERA = 'def Camera "Cam" {\n double3 xformOp:translate = (0, 0, 5)\n uniform token[] xformOpOrder = ["xformOp:translate"]\n%s\n}\n'


def scene(tmp_path, body, name="s.usda"):
    p = tmp_path / name
    p.write_text("#usda 1.0\n" + body)
    return p


def run(capsys, *argv):
    """(exit status, the lines on standard error)."""
    rc = main([str(a) for a in argv])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return rc, err


def refused(capsys, tmp_path, body, *, attr, extra=("--resolution", "32x24")):
    out = tmp_path / "never.png"
    rc, err = run(capsys, "render", scene(tmp_path, body), "-o", out, "-q", *extra)
    assert rc == 2 and len(err) == 1, err
    assert attr in err[0] and "Traceback" not in err[0], err[0]
    assert not out.exists()
    return err[0]


# --- types and arity: every attribute is checked for its kind in one place ------------------------

@pytest.mark.parametrize("body, attr", [
    ('def Material "M" { string clshade:shininess = "abc" }\n'.replace("{ ", "{\n").replace(" }", "\n}"), "clshade:shininess"),
    ('def Material "M" {\n float2 clshade:diffuse = (1, 2)\n}\n', "clshade:diffuse"),
    ('def Material "M" {\n float4 clshade:ambient = (1, 2, 3, 4)\n}\n', "clshade:ambient"),
    ('def Material "M" {\n float clshade:emissive = 1\n}\n', "clshade:emissive"),
    ('def Material "M" {\n color3f[] clshade:specular = [(1, 2, 3)]\n}\n', "clshade:specular"),
    ('def SphereLight "L" {\n float2 clshade:attenuation = (1, 0)\n}\n', "clshade:attenuation"),
    ('def SphereLight "L" {\n string inputs:intensity = "bright"\n}\n', "inputs:intensity"),
    ('def RenderSettings "R" {\n string resolution = "big"\n}\n', "resolution"),
    ('def RenderSettings "R" {\n float clshade:fog:tableSize = 2.5\n}\n', "clshade:fog:tableSize"),
    ('def Sphere "S" {\n string radius = "one"\n}\n', "radius"),
])
def test_types_and_arity_are_refused_in_one_line(capsys, tmp_path, body, attr):
    material = body.startswith('def Material')
    binding = 'rel material:binding = </M>' if material else ""
    mesh = QUAD % binding
    if material:
        mesh = mesh.replace('def Mesh "Quad" {', 'def Mesh "Quad" (prepend apiSchemas = ["MaterialBindingAPI"]) {')
    refused(capsys, tmp_path, body + mesh, attr=attr)


def test_a_shader_input_of_the_wrong_kind_names_the_input(capsys, tmp_path):
    body = ('def Material "M" {\n token outputs:surface.connect = </M/S.outputs:surface>\n'
            ' def Shader "S" {\n  uniform token info:id = "UsdPreviewSurface"\n  string inputs:roughness = "very"\n'
            '  token outputs:surface\n }\n}\n')
    mesh = (QUAD % 'rel material:binding = </M>').replace('"Quad" {', '"Quad" (prepend apiSchemas = ["MaterialBindingAPI"]) {')
    assert "/M/S" in refused(capsys, tmp_path, body + mesh, attr="inputs:roughness")


# --- overflow: finite in USD, saturated in the kernels' precision, never Inf ------------------------

def test_huge_light_values_saturate_without_a_warning_from_numpy(capsys, tmp_path):
    body = 'def SphereLight "L" {\n float inputs:exposure = 1e6\n float inputs:radius = 1e30\n}\n' + QUAD % ""
    out = tmp_path / "o.png"
    rc, err = run(capsys, "render", scene(tmp_path, body), "-o", out, "-q", "--resolution", "32x24")
    assert rc == 0 and err == [] and out.exists()


# --- bad values: refused, naming what the user wrote ------------------------------------------------

def test_nan_camera_translation_at_a_time_sample(capsys, tmp_path):
    cam = CAMERA.replace("double3 xformOp:translate = (0, 0, 5)",
                         "double3 xformOp:translate.timeSamples = { 0: (0, 0, 5), 1: (nan, 0, 5) }") % ""
    refused(capsys, tmp_path, cam + QUAD % "", attr="/Cam", extra=("--time", "1", "--resolution", "32x24"))


def test_normals_indices_out_of_range(capsys, tmp_path):
    refused(capsys, tmp_path, QUAD % 'normal3f[] primvars:normals = [(0, 0, 1)] (interpolation = "faceVarying")\n'
                                     'int[] primvars:normals:indices = [0, 0, 0, 7]', attr="primvars:normals:indices")


def test_negative_cone_angle_names_the_usd_attribute(capsys, tmp_path):
    light = ('def SphereLight "L" (prepend apiSchemas = ["ShapingAPI"]) {\n float inputs:shaping:cone:angle = -10\n}\n')
    refused(capsys, tmp_path, light + QUAD % "", attr="inputs:shaping:cone:angle")


@pytest.mark.parametrize("opt", ["--fog-start", "--fog-end", "--fog-density", "--exposure"])
def test_nan_options_are_refused(capsys, tmp_path, opt):
    with pytest.raises(SystemExit) as e:
        main(["render", str(scene(tmp_path, QUAD % "")), "-o", str(tmp_path / "x.png"), "--fog", "linear", opt, "nan"])
    assert e.value.code == 2 and not (tmp_path / "x.png").exists()


# --- sizes: bounded up front ---------------------------------------------------------------------------

def test_huge_resolutions_and_fog_tables_are_refused(capsys, tmp_path):
    refused(capsys, tmp_path, 'def RenderSettings "R" {\n int2 resolution = (100000, 100000)\n}\n' + QUAD % "",
            attr="resolution", extra=())
    for opt, value in (("--resolution", "16384x16384"), ("--fog-table", "2000000000")):
        with pytest.raises(SystemExit) as e:
            main(["render", str(scene(tmp_path, QUAD % "")), "-o", str(tmp_path / "x.png"), opt, value])
        assert e.value.code == 2
        assert len([x for x in capsys.readouterr().err.splitlines() if x.strip()]) == 1   # one line, no usage
    refused(capsys, tmp_path, 'def RenderSettings "R" {\n int clshade:fog:tableSize = 2000000000\n}\n' + QUAD % "",
            attr="clshade:fog:tableSize")


# --- files that are not files ---------------------------------------------------------------------------

def test_a_scene_that_is_not_a_regular_file(capsys, tmp_path):
    fifo = tmp_path / "fifo.usda"
    os.mkfifo(fifo)
    for path in (tmp_path, fifo):
        rc, err = run(capsys, "render", path, "-o", tmp_path / "x.png")
        assert rc == 2 and len(err) == 1 and "not a regular file" in err[0]


def test_a_texture_that_is_a_fifo_falls_back_without_hanging(capsys, tmp_path):
    os.mkfifo(tmp_path / "tex.png")
    body = ('def Material "M" {\n token outputs:surface.connect = </M/S.outputs:surface>\n'
            ' def Shader "S" {\n  uniform token info:id = "UsdPreviewSurface"\n'
            '  color3f inputs:diffuseColor.connect = </M/T.outputs:rgb>\n  token outputs:surface\n }\n'
            ' def Shader "T" {\n  uniform token info:id = "UsdUVTexture"\n  asset inputs:file = @./tex.png@\n'
            '  float3 outputs:rgb\n }\n}\n')
    mesh = (QUAD % 'rel material:binding = </M>').replace('"Quad" {', '"Quad" (prepend apiSchemas = ["MaterialBindingAPI"]) {')
    rc, err = run(capsys, "render", scene(tmp_path, body + mesh), "-o", tmp_path / "o.png", "-q", "--resolution", "32x24")
    assert rc == 0 and len(err) == 1 and "tex.png" in err[0]


# --- output paths: checked before rendering; devices written through, links' targets replaced ----------

def test_output_formats(capsys, tmp_path):
    s = scene(tmp_path, QUAD % "")
    rc, _ = run(capsys, "render", s, "-o", tmp_path / "o.jpg", "-q", "--resolution", "32x24")
    assert rc == 0 and Image.open(tmp_path / "o.jpg").mode == "RGB"             # JPEG without alpha
    for name in ("o.gif", "o.webp", "noext"):             # .exr is written (tests/commands/test_outputs.py)
        rc, err = run(capsys, "render", s, "-o", tmp_path / name, "-q")
        assert rc == 2 and len(err) == 1 and not (tmp_path / name).exists(), name
    rc, err = run(capsys, "render", s, "-o", tmp_path, "-q")                      # a folder
    assert rc == 2 and len(err) == 1
    rc, err = run(capsys, "render", s, "-o", tmp_path / "o.png", "--timings", tmp_path, "-q")
    assert rc == 2 and not (tmp_path / "o.png").exists()                         # refused before rendering


def test_symlink_target_written_and_device_written_through(capsys, tmp_path):
    s = scene(tmp_path, QUAD % "")
    target = tmp_path / "real.png"
    target.write_bytes(b"old")
    link = tmp_path / "link.png"
    link.symlink_to(target)
    rc, _ = run(capsys, "render", s, "-o", link, "-q", "--resolution", "32x24")
    assert rc == 0 and link.is_symlink() and Image.open(target).size == (32, 24)
    rc, _ = run(capsys, "render", s, "-o", "/dev/null", "-q", "--resolution", "32x24")
    assert rc == 0 and stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]        # no temporary file left


# --- report and check touch only their own files --------------------------------------------------------

def test_report_keeps_the_users_files(capsys, tmp_path, monkeypatch):
    from clshade.commands import report
    every = report.configurations      # which files a report writes does not depend on its rows
    monkeypatch.setattr(report, "configurations", lambda scene, fp64: every(scene, fp64)[:2])
    mine = tmp_path / "heatmap_mine.png"
    Image.new("RGB", (2, 2)).save(mine)
    rc, _ = run(capsys, "report", scene(tmp_path, QUAD % ""), "-o", tmp_path, "--quick", "--no-sweep", "-q",
                "--resolution", "32x24")
    assert rc == 0 and mine.exists() and (tmp_path / "report.md").exists()


# --- preview without a display -------------------------------------------------------------------------

def test_preview_without_a_display_says_use_screenshot(capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    rc, err = run(capsys, "preview", scene(tmp_path, QUAD % ""))
    assert rc == 1 and len(err) == 1 and "--screenshot" in err[0]


# --- fuzz: random types, arities, NaN, Inf, huge and negative values on every attribute read -----------

ATTRS = {  # prim -> attributes clshade reads from it
    "settings": ["resolution", "clshade:globalAmbient", "clshade:background", "clshade:fog:start", "clshade:fog:end",
                 "clshade:fog:density", "clshade:fog:tableSize", "clshade:exposure", "clshade:fog:color"],
    "light": ["inputs:intensity", "inputs:exposure", "inputs:color", "inputs:radius", "inputs:shaping:cone:angle",
              "inputs:shaping:focus", "clshade:attenuation", "clshade:diffuse", "clshade:spotCutoff",
              "inputs:colorTemperature"],
    "material": ["clshade:shininess", "clshade:diffuse", "clshade:ambient", "clshade:emissive"],
    "camera": ["focalLength", "horizontalAperture", "clippingRange", "exposure"],
    "sphere": ["radius"],
}
NUMBERS = st.sampled_from(["0", "-1", "1e30", "-1e30", "1e-30", "nan", "inf", "-inf", "3", "0.5", "1e6"])
VALUES = st.one_of(
    st.tuples(st.just("float"), NUMBERS),
    st.tuples(st.just("int"), st.sampled_from(["0", "-5", "1", "2000000000", "100000"])),
    st.tuples(st.just("float2"), st.tuples(NUMBERS, NUMBERS).map(lambda t: f"({t[0]}, {t[1]})")),
    st.tuples(st.just("float3"), st.tuples(NUMBERS, NUMBERS, NUMBERS).map(lambda t: f"({t[0]}, {t[1]}, {t[2]})")),
    st.tuples(st.just("color4f"), st.just("(1, 1, 1, 1)")),
    st.tuples(st.just("string"), st.sampled_from(['"abc"', '""'])),
    st.tuples(st.just("float[]"), st.just("[1, 2]")),
)


def _fuzz_scene(prim_kind, attr, typ, value):
    line = f' {typ} {attr} = {value}'
    settings_body = line if prim_kind == "settings" else ""
    light_body = line if prim_kind == "light" else ""
    mat_body = line if prim_kind == "material" else ""
    cam_body = line if prim_kind == "camera" else ""
    sph_body = line if prim_kind == "sphere" else ""
    return (f'def RenderSettings "R" {{\n int2 resolution = (24, 16)\n{settings_body}\n}}\n'
            f'def SphereLight "L" (prepend apiSchemas = ["ShapingAPI"]) {{\n{light_body}\n}}\n'
            f'def Material "M" {{\n{mat_body}\n}}\n' + CAMERA % cam_body
            + f'def Sphere "S" (prepend apiSchemas = ["MaterialBindingAPI"]) {{\n rel material:binding = </M>\n{sph_body}\n}}\n')


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(prim_attr=st.sampled_from([(k, a) for k, attrs in ATTRS.items() for a in attrs]), value=VALUES)
def test_fuzz_every_attribute(capsys, tmp_path, prim_attr, value):
    """Exit status 0 or 2, at most one line on standard error per kind, no traceback, and no
    file left where the render was refused."""
    prim_kind, attr = prim_attr
    typ, text = value
    path = scene(tmp_path, _fuzz_scene(prim_kind, attr, typ, text), name="fuzz.usda")
    out = tmp_path / "fuzz.png"
    if out.exists():
        out.unlink()
    rc = main(["render", str(path), "-o", str(out), "-q"])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert rc in (0, 2), (prim_kind, attr, typ, text, err)
    assert not any("Traceback" in line or "Error" in line.split(":")[0] for line in err), err
    assert len(err) == len(set(err)) and len(err) <= 3, err
    assert (rc == 0) == out.exists()
    assert not [p for p in Path(tmp_path).iterdir() if p.name.startswith(".fuzz")]
    if rc == 0:
        assert np.asarray(Image.open(out)).shape[:2] == (16, 24)


def test_values_beyond_float32_saturate_everywhere(capsys, tmp_path):
    """A dome light of intensity 3e38 at exposure 1000 (global ambient far beyond float32) and a
    light of intensity 3e38 render white, with no warning from numpy and no Inf."""
    body = ('def SphereLight "L" {\n float inputs:intensity = 3e38\n double inputs:exposure = 1e6\n}\n'
            'def DomeLight "D" {\n float inputs:intensity = 3e38\n float inputs:exposure = 1000\n}\n' + QUAD % "")
    out = tmp_path / "o.png"
    rc, err = run(capsys, "render", scene(tmp_path, body), "-o", out, "-q", "--resolution", "32x24")
    assert rc == 0 and err == []
    from clshade import usd
    s = usd.load(str(tmp_path / "s.usda"))
    assert np.all(np.isfinite(s.light_diffuse)) and np.all(np.isfinite(s.settings.global_ambient))


# --- outputs that name inputs or one another (issue 33) ---------------------------------------------

def test_an_output_that_names_an_input_or_another_output_is_refused_before_anything_is_written(capsys, tmp_path):
    import shutil
    root = Path(__file__).resolve().parents[2] / "scenes_usd"
    shutil.copy(root / "textured.usda", tmp_path / "t.usda")
    shutil.copytree(root / "textures", tmp_path / "textures")
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    cases = [("-o", "a.png", "--timings", "t.usda"),                       # the timings over the scene
             ("-o", "a.png", "--timings", "a.png"),                        # two outputs on one file
             ("-o", "textures/checker.png"),                              # a texture the scene reads
             ("-o", "b.png", "--aov", "depth", "--timings", "b.depth.exr")]
    for extra in cases:
        rc, err = run(capsys, "render", tmp_path / "t.usda", "-q", "--resolution", "16x12",
                      *[str(tmp_path / x) if x.endswith((".png", ".usda", ".exr")) else x for x in extra])
        assert rc == 2 and len(err) == 1, (extra, err)
    for argv in (("preview", "t.usda", "--screenshot", "v.png", "--camera-from-preview", "t.usda"),
                 ("preview", "t.usda", "--screenshot", "v.png", "--camera-from-preview", "v.png"),
                 ("check", "-k", "nothing", "-o", "c.json", "--json", "c.json")):
        rc, err = run(capsys, *[str(tmp_path / x) if x.endswith((".png", ".usda", ".json")) else x for x in argv])
        assert rc == 2 and len(err) == 1, (argv, err)
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before   # nothing written


@pytest.mark.parametrize("name,value", [("CLSHADE_VECTOR_WIDTH", "²"), ("CLSHADE_SMALL_AREA", "x"),
                                        ("CLSHADE_PNG_THREADS", "nan"), ("CLSHADE_PNG_THREADS", "1e9")])
def test_an_environment_variable_that_is_not_a_number_is_one_line(capsys, tmp_path, monkeypatch, name, value):
    monkeypatch.setenv(name, value)
    rc, err = run(capsys, "render", scene(tmp_path, QUAD % ""), "-o", tmp_path / "e.png", "-q", "--resolution", "8x6")
    assert rc in (1, 2) and len(err) == 1 and name in err[0], err
    assert not (tmp_path / "e.png").exists()


def test_the_probe_timeout_is_checked_where_it_is_read(monkeypatch):
    from clshade.errors import SceneError
    from clshade.opencl import probe
    for bad in ("abc", "nan", "inf", "0"):
        monkeypatch.setenv("CLSHADE_PROBE_TIMEOUT", bad)
        with pytest.raises(SceneError, match="CLSHADE_PROBE_TIMEOUT"):
            probe.timeout_s()
    monkeypatch.setenv("CLSHADE_PROBE_TIMEOUT", "30")
    assert probe.timeout_s() == 30


def test_a_resolution_that_is_not_whole_and_a_tiny_fog_tolerance(capsys, tmp_path):
    refused(capsys, tmp_path, 'def RenderSettings "R" {\n float2 resolution = (64.7, nan)\n}\n' + QUAD % "",
            attr="resolution", extra=())
    out = tmp_path / "tiny.png"                   # no table meets 1e-310: the fog is evaluated exactly
    rc, err = run(capsys, "render", scene(tmp_path, QUAD % ""), "-o", out, "-q", "--resolution", "8x6",
                  "--fog", "exp", "--fog-tolerance", "1e-310")
    assert rc == 0 and not err and out.exists()
