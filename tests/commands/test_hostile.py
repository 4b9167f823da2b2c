"""Bad and hostile input, round 2 (issue 33): recursion, values beyond float32, options and
environment, outputs with long names, reports of nothing. Each class as a user reaches it:
through the command line, on files written the way a user would write them. (Caches:
test_hostile_caches.py; signals: test_signals.py; resources: tests/scene/test_limits.py.)"""
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from clshade.commands.cli import main

ROOT = Path(__file__).resolve().parents[2]
BASE = '''#usda 1.0
(
    upAxis = "Y"
)
def Camera "Cam"
{
    double3 xformOp:translate = (0, 0, 5)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def SphereLight "L"
{
    float inputs:intensity = 10
    double3 xformOp:translate = (2, 2, 4)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Sphere "S"
{
}
'''


def scene(tmp_path, extra="", name="s.usda"):
    """BASE, with ``extra`` in a layer over it (an ``over`` of BASE's prims, or new prims)."""
    (tmp_path / "base.usda").write_text(BASE)
    p = tmp_path / name
    p.write_text('#usda 1.0\n(\n    subLayers = [@./base.usda@]\n)\n' + extra)
    return p


def run(capsys, *argv):
    """(exit status, the lines on standard error but the progress bars)."""
    rc = main([str(a) for a in argv])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip() and "%|" not in line]
    return rc, err


def refused(capsys, *argv, naming=()):
    rc, err = run(capsys, *argv)
    assert rc == 2 and len(err) == 1 and "Traceback" not in err[0], err
    for word in naming:
        assert word in err[0], err[0]
    return err[0]


# --- recursion and cycles ---------------------------------------------------------------------------

SELF_INSTANCER = '''
def PointInstancer "PI"
{
    point3f[] positions = [(0, 0, 0), (1, 0, 0)]
    int[] protoIndices = [0, 0]
    rel prototypes = [</PI/Protos/P>]
    def "Protos"
    {
        def Xform "P"
        {
            def PointInstancer "Inner"
            {
                point3f[] positions = [(0, 0, 0)]
                int[] protoIndices = [0]
                rel prototypes = [%s]
            }
            def Sphere "Ball"
            {
            }
        }
    }
}
'''


@pytest.mark.parametrize("target, cycle", [("</PI>", "/PI -> /PI/Protos/P/Inner -> /PI"),              # an ancestor
                                           ("</PI/Protos/P/Inner>", "/PI/Protos/P/Inner -> /PI/Protos/P/Inner")])  # itself
def test_an_instancer_whose_prototype_holds_it_is_one_line_naming_the_cycle(capsys, tmp_path, target, cycle):
    out = tmp_path / "o.png"
    refused(capsys, "render", scene(tmp_path, SELF_INSTANCER % target), "-o", out, "-q", naming=(cycle, "prototypes"))
    assert not out.exists()


def _texture_material(parameter):
    return '''
def Material "M"
{
    token outputs:surface.connect = </M/PS.outputs:surface>
    def Shader "PS"
    {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.connect = </M/T.outputs:rgb>
        token outputs:surface
    }
    def Shader "T"
    {
        uniform token info:id = "UsdUVTexture"
        asset inputs:file = @tex.png@
        %s
        float3 outputs:rgb
        float outputs:r
    }
}
over "S" (prepend apiSchemas = ["MaterialBindingAPI"])
{
    rel material:binding = </M>
}
''' % parameter


@pytest.mark.parametrize("parameter", ["float4 inputs:scale.connect = </M/T.outputs:rgb>",
                                       "token inputs:wrapS.connect = </M/T.outputs:r>",
                                       "float4 inputs:bias.connect = </M/T.outputs:rgb>"])
def test_a_texture_parameter_connected_to_itself_renders_with_one_warning(capsys, tmp_path, parameter):
    Image.new("RGB", (4, 4), (200, 10, 10)).save(tmp_path / "tex.png")
    out = tmp_path / "o.png"
    rc, err = run(capsys, "render", scene(tmp_path, _texture_material(parameter)), "-o", out, "-q", "--resolution", "32x24")
    assert rc == 0 and len(err) == 1 and "not evaluated" in err[0] and "/M/T" in err[0], err
    assert out.exists()


MTLX = '''<?xml version="1.0"?>
<materialx version="1.38">
  <standard_surface name="Plain" type="surfaceshader">
    <input name="base_color" type="color3" value="%s" />
  </standard_surface>
  <surfacematerial name="M_Plain" type="material"><input name="surfaceshader" type="surfaceshader" nodename="Plain" /></surfacematerial>
</materialx>
'''


@pytest.mark.parametrize("value", ["nan, 0.25, 1", "abc", "1, inf, 0"])
def test_a_materialx_value_that_is_not_a_finite_colour_names_the_document_and_input(capsys, tmp_path, value):
    pytest.importorskip("MaterialX")
    (tmp_path / "m.mtlx").write_text(MTLX % value)
    body = ('def Scope "Materials" (prepend references = @./m.mtlx@</MaterialX/Materials>)\n{\n}\n'
            'over "S" (prepend apiSchemas = ["MaterialBindingAPI"])\n{\n    rel material:binding = </Materials/M_Plain>\n}\n')
    refused(capsys, "render", scene(tmp_path, body), "-o", tmp_path / "o.png", "-q", naming=("m.mtlx:Plain.base_color",))
    (tmp_path / "m.mtlx").write_text(MTLX % "0.5, 0.25, 1")      # and a good one: no warning about the reference
    rc, err = run(capsys, "render", scene(tmp_path, body), "-o", tmp_path / "o.png", "-q", "--resolution", "16x12")
    assert rc == 0 and err == [], err


# --- values beyond float32, and options -------------------------------------------------------------

@pytest.mark.parametrize("over", [
    'over "S"\n{\n    double3 xformOp:scale = (1e40, 1e40, 1e40)\n    uniform token[] xformOpOrder = ["xformOp:scale"]\n}\n',
    'over "S"\n{\n    matrix4d xformOp:transform = ((1e300, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))\n'
    '    uniform token[] xformOpOrder = ["xformOp:transform"]\n}\n',
    'over "S"\n{\n    double radius = 1e39\n}\n',
    'over "L"\n{\n    double3 xformOp:translate = (1e39, 0, 0)\n}\n'])
def test_transforms_beyond_float32_render_without_a_word_from_numpy(capsys, tmp_path, over):
    out = tmp_path / "o.png"
    with warnings.catch_warnings():
        warnings.simplefilter("error")                     # numpy's overflow warnings fail the test
        rc, err = run(capsys, "render", scene(tmp_path, over), "-o", out, "-q", "--resolution", "32x24")
    assert rc == 0 and err == [], err
    rgba = np.asarray(Image.open(out))
    assert rgba[..., :3].max() < 255                        # not white: the far light adds nothing


def test_an_aperture_offset_of_a_million_frames_is_refused(capsys, tmp_path):
    body = 'over "Cam"\n{\n    float horizontalApertureOffset = 1e30\n}\n'
    refused(capsys, "render", scene(tmp_path, body), "-o", tmp_path / "o.png", "-q", naming=("/Cam.horizontalApertureOffset",))


def test_usd_syntax_errors_name_the_line_not_the_parser(capsys, tmp_path):
    bad = scene(tmp_path, 'over "S" { double radius = 2 }\n')          # "}" must end its line
    line = refused(capsys, "render", bad, "-o", tmp_path / "o.png", naming=("s.usda:5:",))
    assert "pxrInternal" not in line and "textParserHelpers" not in line


def test_a_scheduler_address_that_is_not_one(capsys, tmp_path):
    refused(capsys, "render", scene(tmp_path), "-o", tmp_path / "f_#.png", "--frames", "1:2", "--scheduler", "0",
            naming=("--scheduler", "tcp://HOST:8786"))


def test_option_values_that_start_with_a_dash(capsys, tmp_path):
    s = scene(tmp_path)
    refused(capsys, "render", s, "--device", "-1:-1", "-o", tmp_path / "o.png", naming=("--device", "-1:-1"))
    rc, err = run(capsys, "render", s, "--exposure", "-1e30", "-o", tmp_path / "o.png", "-q", "--resolution", "16x12")
    assert rc == 0 and err == []
    assert np.asarray(Image.open(tmp_path / "o.png"))[..., :3].max() == 0       # 2^-1e30: black


def test_exposure_scales_the_lit_surfaces_never_the_background(capsys, tmp_path):
    backgrounds = []
    for ev in ("0", "128", "1e30", "-1e30"):
        out = tmp_path / f"e{len(backgrounds)}.png"
        rc, err = run(capsys, "render", ROOT / "scenes_usd" / "fog_corridor.usda", "-o", out, "-q",
                      "--resolution", "64x48", "--exposure", ev)
        assert rc == 0 and err == [], err
        rgba = np.asarray(Image.open(out))
        backgrounds.append(rgba[rgba[..., 3] == 0][:, :3])
    assert len(backgrounds[0]) > 0
    for b in backgrounds[1:]:
        assert np.array_equal(b, backgrounds[0])


def test_a_thread_count_that_pocl_cannot_start_is_one_line(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("POCL_MAX_PTHREAD_COUNT", "100000")
    refused(capsys, "render", scene(tmp_path), "-o", tmp_path / "o.png", naming=("POCL_MAX_PTHREAD_COUNT",))


def test_a_path_the_terminal_cannot_print(tmp_path):
    s = scene(tmp_path, name="szène.usda")
    env = dict(os.environ, PYTHONIOENCODING="ascii", PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-m", "clshade", "render", str(s), "-o", str(tmp_path / "ö.png"),
                           "--resolution", "16x12"], env=env, capture_output=True, text=True)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert "\\xf6.png" in done.stdout and (tmp_path / "ö.png").exists()


# --- outputs ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("length", [250, 255])
def test_an_output_name_of_the_longest_legal_length(capsys, tmp_path, length):
    out = tmp_path / ("a" * (length - 4) + ".png")
    rc, err = run(capsys, "render", scene(tmp_path), "-o", out, "-q", "--resolution", "16x12")
    assert rc == 0 and err == [] and out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, "base.usda", "s.usda"])   # no temporary left


def test_report_refuses_what_it_cannot_write_or_measure_before_it_measures(capsys, tmp_path):
    s = scene(tmp_path)
    (tmp_path / "file").write_text("x")
    refused(capsys, "report", s, "-o", tmp_path / "file", "--quick", naming=("not a folder",))
    refused(capsys, "report", s, "-o", "", "--quick", naming=("-o",))
    (tmp_path / "empty.usda").write_text('#usda 1.0\ndef Camera "Cam"\n{\n}\n')
    refused(capsys, "report", tmp_path / "empty.usda", "-o", tmp_path / "r", "--quick", naming=("no triangles",))
    assert not (tmp_path / "r").exists() and (tmp_path / "file").read_text() == "x"


def test_a_scene_without_triangles_reads_back_and_writes_its_aovs(capsys, tmp_path):
    (tmp_path / "empty.usda").write_text('#usda 1.0\ndef Camera "Cam"\n{\n}\n')
    out = tmp_path / "e.png"
    rc, err = run(capsys, "render", tmp_path / "empty.usda", "-o", out, "-q", "--resolution", "16x12",
                  "--aov", "depth,normal,primId")
    assert rc == 0 and err == []
    assert np.asarray(Image.open(out))[..., 3].max() == 0


# --- what USD cannot be asked --------------------------------------------------------------------

CLIPS = '''#usda 1.0
def Xform "Model" (
    clips = {
        dictionary default = {
            string templateAssetPath = "clip.#.usda"
            double templateStartTime = 0
            double templateEndTime = %s
            double templateStride = %s
            string primPath = "/Model"
        }
    }
)
{
}
def Sphere "S"
{
}
'''


@pytest.mark.parametrize("end, stride", [("1000000000", "1"), ("1", "1e-9"), ("10", "0")])
def test_a_value_clip_template_of_a_billion_times_is_refused_before_usd_expands_it(capsys, tmp_path, end, stride):
    (tmp_path / "clip.usda").write_text(CLIPS % (end, stride))
    refused(capsys, "render", tmp_path / "clip.usda", "-o", tmp_path / "o.png", naming=("/Model.clips", "clip times"))


def test_the_text_layers_a_scene_names_are_checked_too(capsys, tmp_path):
    (tmp_path / "clip.usda").write_text(CLIPS % ("1000000000", "1"))
    (tmp_path / "root.usda").write_text('#usda 1.0\n(\n    subLayers = [@./clip.usda@]\n)\n')
    refused(capsys, "render", tmp_path / "root.usda", "-o", tmp_path / "o.png", naming=("clip.usda:/Model.clips",))


def test_prims_nested_deeper_than_usds_parser_can_go_are_refused(capsys, tmp_path):
    n = 100_000                                          # USD's parser: SIGSEGV
    (tmp_path / "deep.usda").write_text("#usda 1.0\n" + 'def "P"\n{\n' * n + "}\n" * n)
    refused(capsys, "render", tmp_path / "deep.usda", "-o", tmp_path / "o.png", naming=("nested more than",))
    (tmp_path / "ok.usda").write_text("#usda 1.0\n" + 'def "P"\n{\n' * 1000 + "}\n" * 1000)
    rc, err = run(capsys, "render", tmp_path / "ok.usda", "-o", tmp_path / "o.png", "-q", "--resolution", "16x12")
    assert rc == 0 and err == []


@pytest.mark.parametrize("megabytes", [600, 1500])
def test_an_address_space_too_small_for_the_libraries_is_one_line(tmp_path, megabytes):
    import resource
    limit = megabytes << 20
    done = subprocess.run([sys.executable, "-c", "from clshade.__main__ import run; run()", "render",
                           str(scene(tmp_path)), "-o", str(tmp_path / "o.png")],
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), capture_output=True, text=True,
                          preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS, (limit, limit)))
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "ulimit -v" in lines[0], done.stderr


# --- the command line's options and the environment, fuzzed ----------------------------------------

from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

HOSTILE = ["0", "-1", "1e30", "-1e30", "1e-310", "nan", "inf", "-inf", "abc", "", " ", "16x12", "0x0", "-1:-1",
           "²", "/Cam\n", "1:2", "phong", "exp2", "a" * 300, "../x", "\x00", "9" * 40, "1,2,3", "/", "-"]
# options whose every value is cheap to try (not the outputs, frames, shards, or repeats that a
# user may legitimately make long, nor a scheduler's address, which takes 20 s to give up on)
SKIPPED = {"-o", "--output", "--timings", "--frames", "--shard", "--repeat", "--aov", "-h", "--help", "--version",
           "--scheduler"}
ENVIRONMENT = ["CLSHADE_VECTOR_WIDTH", "CLSHADE_SMALL_AREA", "CLSHADE_PNG_THREADS", "CLSHADE_PROBE_TIMEOUT",
               "CLSHADE_MEMORY_GB", "CLSHADE_DEVICE", "CLSHADE_CLUSTER_CULL", "CLSHADE_LIGHT_TILES",
               "CLSHADE_VERBOSE", "POCL_MAX_PTHREAD_COUNT", "CLSHADE_QUIET"]


def _render_options():
    from clshade.commands.cli import build_parser
    import argparse
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices["render"]
    return sorted(o for a in sub._actions for o in a.option_strings if o.startswith("--") and o not in SKIPPED
                  and a.nargs is None and not isinstance(a, (argparse._StoreConstAction, argparse._HelpAction)))


@settings(max_examples=int(os.environ.get('FUZZ_EXAMPLES', 40)), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(options=st.lists(st.tuples(st.sampled_from(_render_options()), st.sampled_from(HOSTILE)), max_size=3),
       environment=st.lists(st.tuples(st.sampled_from(ENVIRONMENT), st.sampled_from(HOSTILE)), max_size=2))
def test_fuzz_the_options_and_the_environment(capsys, tmp_path, monkeypatch, options, environment):
    """Any value of any option (and of the variables clshade reads) gives exit status 0, 1 or 2
    with at most a line or two, never a traceback; a refused render writes nothing."""
    monkeypatch.chdir(tmp_path)
    for name, value in environment:
        if "\x00" not in value:
            monkeypatch.setenv(name, value)
    out = tmp_path / "fuzz.png"
    if out.exists():
        out.unlink()
    argv = ["render", str(scene(tmp_path)), "-o", str(out), "-q"]
    for name, value in options:
        argv += [name, value]
    argv += ["--resolution", "16x12", "--no-specialize"]      # small, and one build for every option
    try:
        rc = main(argv)
    except SystemExit as e:                                   # argparse: its one line, status 2
        rc = e.code
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip() and "warning" not in line]
    assert rc in (0, 1, 2), (argv, environment, err)
    assert len(err) <= (0 if rc == 0 else 2) and not any("Traceback" in line for line in err), (argv, environment, err)
    assert (rc == 0) == out.exists(), (argv, environment, err)


def test_repeated_aov_options_add_up(capsys, tmp_path):
    out = tmp_path / "a.png"
    rc, err = run(capsys, "render", scene(tmp_path), "-o", out, "-q", "--resolution", "16x12",
                  "--aov", "depth", "--aov", "normal,primId")
    assert rc == 0 and err == []
    assert {p.name for p in tmp_path.glob("a.*.exr")} == {"a.depth.exr", "a.normal.exr", "a.primId.exr"}
