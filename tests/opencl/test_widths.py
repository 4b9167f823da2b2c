"""Every vector width on every device: parity and rasterizer subsets at widths 16, 8, 4, 2 and 1
(each where the probe says the device runs it, else skipped with the probe's reason), and the
probe's and the build's fallbacks, simulated. test_golden.py renders the demos at every width
of every device."""

import time
from pathlib import Path

import numpy as np
import pyopencl as cl
import pytest

from clshade.opencl import caches, programs as kernels, probe, probe_children

from clshade.reference import shading as reference
from clshade.opencl.devices import all_devices, choose_device
from clshade.errors import DeviceError
from clshade.opencl.renderer import Renderer
from clshade.scene import Fog, FogEvaluation, FogMode, Light, LightType, Settings, ShadingMode

from conftest import quad_scene, sphere_scene
from test_raster import random_triangles, scene_of

DIR = Light(LightType.DIRECTIONAL, direction=(-0.4, -0.6, -1), diffuse=(0.9, 0.7, 0.5), specular=(1, 1, 1))
POINT = Light(LightType.POINT, position=(1.5, 1.5, 2), diffuse=(0.8, 0.9, 0.6), specular=(0.7, 0.7, 0.7),
              attenuation=(0.3, 0.2, 0.1))
SPOT = Light(LightType.SPOT, position=(0, 2.5, 1.5), direction=(0, -1, -0.5), diffuse=(1, 1, 1),
             specular=(1, 1, 1), spot_cutoff=25, spot_exponent=8, attenuation=(1, 0, 0.05))

_RENDERERS: dict = {}


def at_width(width: int, device: str | None = None, double: bool = False) -> Renderer:
    """A renderer forced to ``width``, or a skip naming the probe's reason."""
    info, d = choose_device(device)
    widths = probe.candidate_lanes(d, True) if double else probe.LANE_CHOICES
    r = probe.probe_lanes(d, info.index, double, widths)[width]     # the first asks for them all at once
    if not r.ok:
        pytest.skip(f"{info.platform} / {info.name}: {r.describe()}")
    key = (info.index, width)
    if key not in _RENDERERS:
        _RENDERERS[key] = Renderer(info.index, lanes=width)
    return _RENDERERS[key]


SCENES = {
    "light types, Phong": lambda: sphere_scene([DIR, POINT, SPOT]),
    "Gouraud, opengl model": lambda: sphere_scene([DIR, POINT, SPOT], shading=ShadingMode.GOURAUD,
                                                  settings=Settings(96, 72, light_model=1)),
    "flat": lambda: sphere_scene([DIR, SPOT], shading=ShadingMode.FLAT),
    "exp2 fog per pixel": lambda: sphere_scene([POINT], settings=Settings(96, 72, fog=Fog(FogMode.EXP2, density=0.3))),
    "linear fog per vertex, table": lambda: sphere_scene([DIR], shading=ShadingMode.GOURAUD, settings=Settings(
        96, 72, fog=Fog(FogMode.LINEAR, start=2.5, end=4.5, evaluation=FogEvaluation.VERTEX, table_size=64))),
    "large triangles (tiles)": lambda: quad_scene([POINT], size=(96, 72), eye_z=2.0),
}


@pytest.mark.parametrize("name", list(SCENES))
@pytest.mark.parametrize("width", probe.LANE_CHOICES)
def test_parity_at_every_width(width, name):
    renderer = at_width(width)
    scene = SCENES[name]()
    frame = renderer.render(scene, read_back=True)
    assert frame.stats["vector_width"] == width
    covered = frame.vis_tri >= 0
    assert covered.sum() > 500
    ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary, fog_table_n=frame.stats["fog_table_size"])
    err = np.abs(frame.color[..., :3][covered] - ref[covered]).max()
    assert err <= 1e-5, f"max error {err:g} at width {width}"


@pytest.mark.parametrize("width", probe.LANE_CHOICES)
def test_double_precision_at_every_width(width):
    """Every width the target could take in double precision (wider ones are not tried: on an
    AVX2 target a 16-wide double build takes the compiler 45 s to crash)."""
    info, d = choose_device(None)
    if width not in probe.candidate_lanes(d, True):
        pytest.skip(f"width {width} is wider than doubles on {probe.target(d) or info.name}")
    renderer = at_width(width, double=True)
    scene = sphere_scene([DIR, POINT, SPOT], shading=ShadingMode.PHONG)
    frame = renderer.render(scene, precision="double", read_back=True)
    covered = frame.vis_tri >= 0
    ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)
    assert np.abs(frame.color[..., :3][covered] - ref[covered]).max() <= 1e-12


ROWS_SOURCE = """
#include "common.h"
kernel void rows(global const real *p, global const float4 *q, global const int *idx, global real *out3,
                 global float *out4)
{
    int first = get_global_id(0) * LANES;
    intv i = gather_int(idx, first + (intv)LANE_IOTA, 1, 0);
    vec3v a = gather3_rows(p, i, 8, 4);              /* the second row of 4 of records of 8 */
    floatv x, y, z, w;
    gather_float4(q, i, &x, &y, &z, &w);
    scatter3(out3, a, first, 1 << 20, 3, 0);
    union { floatv v; float s[LANES]; } X = {x}, Y = {y}, Z = {z}, W = {w};
    for (int k = 0; k < LANES; ++k) {
        global float *o = out4 + 4 * (first + k);
        o[0] = X.s[k]; o[1] = Y.s[k]; o[2] = Z.s[k]; o[3] = W.s[k];
    }
}
"""


@pytest.mark.parametrize("double", [False, True])
@pytest.mark.parametrize("width", probe.LANE_CHOICES)
def test_rows_of_four_reach_the_right_lanes(width, double):
    """gather3_rows and gather_float4 (a vector load a lane, then a transpose: lanes.h) give
    each lane its own row's components, at every width in both precisions."""
    info, d = choose_device(None)
    if double and width not in probe.candidate_lanes(d, True):
        pytest.skip(f"width {width} is wider than doubles on {probe.target(d) or info.name}")
    r = at_width(width, double=double)
    real = np.float64 if double else np.float32
    rng = np.random.default_rng(width)
    records = rng.standard_normal((50, 8)).astype(real)
    corners = rng.standard_normal((50, 4)).astype(np.float32)
    idx = rng.integers(0, 50, 64).astype(np.int32)
    opts = [f"-I{kernels.kernel_dir()}", f"-DLANES={width}", *kernels.device_options(r.device)]
    prog = cl.Program(r.context, ROWS_SOURCE).build(options=opts + (["-DCLS_DOUBLE=1"] if double else []))
    mf = cl.mem_flags
    bufs = [cl.Buffer(r.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a) for a in (records, corners, idx)]
    out3, out4 = np.zeros((64, 3), real), np.zeros((64, 4), np.float32)
    o3, o4 = cl.Buffer(r.context, mf.WRITE_ONLY, out3.nbytes), cl.Buffer(r.context, mf.WRITE_ONLY, out4.nbytes)
    prog.rows(r.queue, (64 // width,), (max(1, 8 // width),), *bufs, o3, o4)
    cl.enqueue_copy(r.queue, out3, o3)
    cl.enqueue_copy(r.queue, out4, o4)
    assert np.array_equal(out3, records[idx, 4:7])
    assert np.array_equal(out4, corners[idx])


@pytest.mark.parametrize("width", probe.LANE_CHOICES)
def test_rasterizer_is_the_same_at_every_width(width, renderer):
    """Coverage and depth order do not depend on the width; barycentrics agree to rounding."""
    other = at_width(width)
    for seed in (0, 1):
        pos, tris = random_triangles(seed)
        s = scene_of(pos, tris, double_sided=True, size=(96, 72))
        a = renderer.render(s, read_back=True)
        b = other.render(s, read_back=True)
        assert np.array_equal(a.vis_tri, b.vis_tri)
        assert np.abs(a.vis_bary - b.vis_bary).max() <= 1e-6
        r_tri, _ = reference.rasterize(s)
        assert np.array_equal(b.vis_tri, r_tri)


# ------------------------------------------------------------------------------------------------
# Fallbacks, simulated
# ------------------------------------------------------------------------------------------------

@pytest.fixture
def fresh_probe(tmp_path, monkeypatch):
    """An empty probe cache, and a child that only widths <= 4 pass."""
    monkeypatch.setenv("CLSHADE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("CLSHADE_VECTOR_WIDTH", raising=False)
    monkeypatch.setattr(probe, "_MEMO", {})
    calls = []

    def child(index, ident, double, width):
        calls.append(width)
        ok = width <= 4
        return probe.ProbeResult(width, double, ok, "" if ok else "the compiler crashed (signal 11)", 0.0)
    monkeypatch.setattr(probe, "run_child", child)
    info, device = all_devices()[0]
    return info, device, calls


def test_probe_failure_falls_back_to_a_narrower_width(fresh_probe, monkeypatch):
    info, device, calls = fresh_probe
    monkeypatch.setattr(probe, "candidate_lanes", lambda d, double: (16, 8, 4, 2, 1))
    assert probe.lanes(device, info.index, False) == 4
    assert calls == [16, 8, 4]
    # the answers are on disk: a new process (an empty memo) asks no child
    monkeypatch.setattr(probe, "_MEMO", {})
    assert probe.lanes(device, info.index, False) == 4
    assert calls == [16, 8, 4]
    assert list((Path(probe.cache_dir()) / "probe").glob("*.json"))


def test_widths_probed_side_by_side_are_each_probed_once_and_all_kept(fresh_probe, monkeypatch):
    info, device, calls = fresh_probe
    slow_child = probe.run_child

    def child(*args):
        time.sleep(0.05)          # the children overlap: their answers reach the record together
        return slow_child(*args)
    monkeypatch.setattr(probe, "run_child", child)
    results = probe.probe_lanes(device, info.index, False)
    assert sorted(calls) == sorted(probe.LANE_CHOICES)
    assert [w for w, r in results.items() if r.ok] == [4, 2, 1]
    # every answer reached the disk, although the children finished at the same time
    monkeypatch.setattr(probe, "_MEMO", {})
    monkeypatch.setattr(probe, "run_child", lambda *a: pytest.fail("asked a child again"))
    assert {w: r.ok for w, r in probe.probe_lanes(device, info.index, False).items()} == \
        {16: False, 8: False, 4: True, 2: True, 1: True}


def test_a_passing_childs_builds_join_the_users_pocl_cache(tmp_path, monkeypatch):
    child, mine = tmp_path / "child", tmp_path / "mine"
    for name, text in (("AB/PROGRAM1", "new"), ("AB/PROGRAM2", "child's"), ("CD/PROGRAM3", "new")):
        (child / name / "shade").mkdir(parents=True)
        (child / name / "program.bc").write_text(text)
    (mine / "AB" / "PROGRAM2").mkdir(parents=True)
    (mine / "AB" / "PROGRAM2" / "program.bc").write_text("mine")
    assert caches.keep_builds(child, mine) == 2
    assert (mine / "AB" / "PROGRAM1" / "program.bc").read_text() == "new"
    assert (mine / "CD" / "PROGRAM3" / "shade").is_dir()
    assert (mine / "AB" / "PROGRAM2" / "program.bc").read_text() == "mine"     # never overwritten
    assert sorted(p.name for p in (mine / "AB").iterdir()) == ["PROGRAM1", "PROGRAM2"]   # nothing left beside


@pytest.mark.parametrize("check_ok", [True, False])
def test_the_asking_renders_builds_are_kept_only_where_the_check_passes(check_ok, monkeypatch):
    """probe.Prebuild: the render that asked is built in one more child beside the check; its
    builds join the user's PoCL cache only where the check passes, and it never decides it."""
    ran, kept = [], []

    def part(index, ident, double, lanes, kind, what, keep=lambda r: r.ok):
        ran.append(kind)
        r = probe.ProbeResult(lanes, double, kind == "build" or check_ok, "" if check_ok else "wrong", 0.1)
        if keep(r):
            kept.append(kind)
        return r
    monkeypatch.setattr(probe_children, "_run_part", part)
    monkeypatch.setattr(probe_children.os, "cpu_count", lambda: 2)
    r = probe_children.run_child("0:0", {}, False, 16, build="/the/render.pickle")
    assert r.ok == check_ok and r.reason == ("" if check_ok else "wrong")
    assert sorted(ran) == ["build", "specialized", "specialized"]
    assert sorted(kept) == (["build", "specialized", "specialized"] if check_ok else [])


def test_a_prebuild_writes_small_scenes_only(monkeypatch):
    import pickle
    from clshade.scene import generate
    scene = generate.halfplane_scene(20.0, size=(8, 8))
    pb = probe.Prebuild(scene, "single", True)
    with open(pb.file(), "rb") as f:
        assert pickle.load(f)["precision"] == "single"
    monkeypatch.setattr(probe.Prebuild, "MAX_BYTES", 10)
    assert probe.Prebuild(scene, "single", True).file() is None       # compiled after the check instead


def test_a_forced_width_that_fails_is_refused_with_the_reason(fresh_probe, monkeypatch):
    info, device, _ = fresh_probe
    monkeypatch.setenv("CLSHADE_VECTOR_WIDTH", "16")
    with pytest.raises(DeviceError, match=r"CLSHADE_VECTOR_WIDTH=16 does not run .*signal 11.*width 4 does"):
        probe.lanes(device, info.index, False)
    monkeypatch.setenv("CLSHADE_VECTOR_WIDTH", "2")
    assert probe.lanes(device, info.index, False) == 2
    monkeypatch.setenv("CLSHADE_VECTOR_WIDTH", "3")
    with pytest.raises(DeviceError, match="must be one of"):
        probe.lanes(device, info.index, False)


def test_a_crashing_child_is_a_failed_width_not_a_crash(tmp_path, monkeypatch):
    """The real child, made to die by a signal as a compiler crash would."""
    import subprocess
    import sys
    popen = subprocess.Popen

    def crashing(cmd, **kw):
        return popen([sys.executable, "-c", "import os, signal; os.kill(os.getpid(), signal.SIGSEGV)"], **kw)
    monkeypatch.setattr(subprocess, "Popen", crashing)
    r = probe.run_child("0:0", {}, False, 16)
    assert not r.ok and "signal 11" in r.reason


def test_the_widths_tried_follow_the_target():
    class Fake:
        type = cl.device_type.CPU
        name = "cpu"

        def __init__(self, version):
            self.version = version
    znver3 = Fake("OpenCL 3.0 PoCL HSTR: pthread-x86_64-unknown-linux-gnu-znver3")
    avx512 = Fake("OpenCL 3.0 PoCL HSTR: pthread-x86_64-pc-linux-gnu-skylake-avx512")
    unknown = Fake("OpenCL 3.0 PoCL HSTR: pthread-x86_64-unknown-linux-gnu-futurecpu")
    assert probe.candidate_lanes(znver3, False) == (8, 4, 2, 1)
    assert probe.candidate_lanes(znver3, True) == (4, 2, 1)
    assert probe.candidate_lanes(avx512, False) == (16, 8, 4, 2, 1)
    assert probe.candidate_lanes(avx512, True) == (8, 4, 2, 1)
    assert probe.candidate_lanes(unknown, False) == probe.LANE_CHOICES


def test_kernel_creation_failure_rebuilds_once_without_the_caches(renderer, monkeypatch):
    real = kernels.Programs._build
    builds = []

    def build(self, text, options, cache=True):
        builds.append((options, cache))
        if len(builds) == 1:
            raise cl.LogicError("clCreateKernel failed: INVALID_KERNEL_NAME")
        return real(self, text, options, cache)
    monkeypatch.setattr(kernels.Programs, "_build", build)
    monkeypatch.setattr(kernels.Programs, "_built", {})
    k = kernels.Programs(renderer.context, renderer.device)
    k.program("transform", ("-DLANES=1",))
    assert len(builds) == 2 and k.rebuilds == 1
    assert builds[0][1] is True and builds[1][1] is False            # pyopencl's cache off
    assert any(o.startswith("-DCLS_REBUILD=") for o in builds[1][0])  # a new PoCL cache key


def test_a_build_that_keeps_failing_is_one_line_naming_device_and_stage(renderer, monkeypatch):
    def build(self, text, options, cache=True):
        raise cl.LogicError("clCreateKernel failed: INVALID_KERNEL_NAME")
    monkeypatch.setattr(kernels.Programs, "_build", build)
    monkeypatch.setattr(kernels.Programs, "_built", {})
    k = kernels.Programs(renderer.context, renderer.device)
    with pytest.raises(DeviceError) as e:
        k.program("shade", ("-DLANES=1",))
    text = str(e.value)
    assert "'shade' stage" in text and renderer.device.name.strip() in text and "--device" in text
    assert "\n" not in text


def simulated_probe(tmp_path, monkeypatch, failing: str) -> list:
    """An empty probe record and a simulated child whose ``failing`` check ("generic" or
    "coverage") fails above width 8; returns the list of its calls, (width, that check)."""
    monkeypatch.setenv("CLSHADE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("CLSHADE_VECTOR_WIDTH", raising=False)
    monkeypatch.setattr(probe, "_MEMO", {})
    monkeypatch.setattr(probe, "candidate_lanes", lambda d, double: (16, 8, 4, 2, 1))
    calls = []

    def child(index, ident, double, width, generic=False, coverage=False):
        asked = {"generic": generic, "coverage": coverage}[failing]
        calls.append((width, asked))
        ok = width <= 8 or not asked
        return probe.ProbeResult(width, double, ok, "" if ok else "the compiler crashed (signal 11)", 0.0)
    monkeypatch.setattr(probe, "run_child", child)
    return calls


def test_the_generic_builds_are_checked_apart_and_only_when_asked_for(tmp_path, monkeypatch):
    """A first render waits for the specialised check only; the generic builds (--no-specialize,
    the report) get their own answer, here failing at 16, so that generic renders use 8 while
    specialised ones keep 16."""
    calls = simulated_probe(tmp_path, monkeypatch, failing="generic")
    info, device = all_devices()[0]
    assert probe.lanes(device, info.index, False) == 16 and calls == [(16, False)]
    assert probe.lanes(device, info.index, False, generic=True) == 8
    assert calls == [(16, False), (16, True), (8, True)]
    monkeypatch.setattr(probe, "_MEMO", {})                # a new process: both answers on disk
    assert (probe.lanes(device, info.index, False), probe.lanes(device, info.index, False, generic=True)) == (16, 8)
    assert len(calls) == 3


def test_the_coverage_builds_are_checked_apart_and_only_when_asked_for(tmp_path, monkeypatch):
    """Several samples and blending (docs/spec.md §8) get their own answer, asked for only by a
    render that uses them: here failing at 16, so that such renders use 8, the others 16."""
    calls = simulated_probe(tmp_path, monkeypatch, failing="coverage")
    info, device = all_devices()[0]
    assert probe.lanes(device, info.index, False) == 16 and calls == [(16, False)]
    assert probe.lanes(device, info.index, False, coverage=True) == 8
    assert calls == [(16, False), (16, True), (8, False), (8, True)]
    monkeypatch.setattr(probe, "_MEMO", {})                # a new process: the answers on disk
    assert (probe.lanes(device, info.index, False), probe.lanes(device, info.index, False, coverage=True)) == (16, 8)
    assert len(calls) == 4


def test_the_coverage_check_passes_at_the_probes_width(renderer):
    """The child's check of the coverage builds, in this process, at the width in use."""
    from clshade.commands.probe_child import check_coverage
    assert check_coverage(renderer.device_info.index, False, renderer.lanes()) == (True, "")


def test_the_specialised_check_runs_as_two_children_on_two_cores(monkeypatch):
    parts = []
    monkeypatch.setattr(probe_children, "_run_part", lambda index, ident, double, lanes, kind, scenes:
                        parts.append((kind, scenes)) or probe.ProbeResult(lanes, double, scenes != "1,2", "x", 1.0))
    monkeypatch.setattr("os.cpu_count", lambda: 2)
    r = probe_children.run_child("0:0", {}, False, 16)
    assert sorted(parts) == [("specialized", "0"), ("specialized", "1,2")] and not r.ok   # one part failing fails the width
    parts.clear()
    assert probe_children.run_child("0:0", {}, False, 16, generic=True).ok and parts == [("generic", "0,1,2")]
    parts.clear()
    monkeypatch.setattr("os.cpu_count", lambda: 1)
    probe_children.run_child("0:0", {}, False, 16)
    assert parts == [("specialized", "0,1,2")]
