"""What a scene will need, estimated before it is allocated (scene/limits.py, issue 33): a
PointInstancer, a mesh or textures beyond the budget are refused (the textures fall back) with
one line naming the prim and the figure; the budget follows the machine and CLSHADE_MEMORY_GB."""
import os
import resource

import numpy as np
import pytest
from pxr import Usd, UsdGeom, Vt

from clshade.commands.cli import main
from clshade.errors import SceneError
from clshade.scene import limits


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    return rc, [line for line in capsys.readouterr().err.splitlines() if line.strip()]


def instancer(path, n):
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.Camera.Define(stage, "/Cam").AddTranslateOp().Set((0, 0, 50))
    pi = UsdGeom.PointInstancer.Define(stage, "/PI")
    cube = UsdGeom.Cube.Define(stage, "/PI/Protos/C")
    pi.CreatePrototypesRel().SetTargets([cube.GetPath()])
    pi.CreatePositionsAttr().Set(Vt.Vec3fArray.FromNumpy(np.random.default_rng(0).uniform(-20, 20, (n, 3)).astype(np.float32)))
    pi.CreateProtoIndicesAttr().Set(Vt.IntArray.FromNumpy(np.zeros(n, np.int32)))
    stage.Save()
    return path


def grid(path, n):
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.Camera.Define(stage, "/Cam").AddTranslateOp().Set((0, 0, 5))
    m = UsdGeom.Mesh.Define(stage, "/M")
    x, y = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n))
    i = np.arange(n * n).reshape(n, n)
    quads = np.stack([i[:-1, :-1], i[:-1, 1:], i[1:, 1:], i[1:, :-1]], -1).reshape(-1, 4)
    m.CreatePointsAttr().Set(Vt.Vec3fArray.FromNumpy(np.c_[x.ravel(), y.ravel(), np.zeros(n * n)].astype(np.float32)))
    m.CreateFaceVertexCountsAttr().Set(Vt.IntArray.FromNumpy(np.full(len(quads), 4, np.int32)))
    m.CreateFaceVertexIndicesAttr().Set(Vt.IntArray.FromNumpy(quads.ravel().astype(np.int32)))
    stage.Save()
    return path


def test_the_budget_is_the_machines_or_the_variables(monkeypatch):
    monkeypatch.delenv("CLSHADE_MEMORY_GB", raising=False)
    machine = limits.budget_bytes()
    assert 0 < machine <= os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    monkeypatch.setenv("CLSHADE_MEMORY_GB", "0.5")
    assert limits.budget_bytes() == limits.GIB // 2
    with pytest.raises(SceneError, match="scene.usda:/P.protoIndices: 3e.10 instances need about"):
        limits.check_bytes(3e10, "scene.usda", "/P", "protoIndices", "3e+10 instances")
    monkeypatch.setenv("CLSHADE_MEMORY_GB", "lots")
    with pytest.raises(SceneError, match="CLSHADE_MEMORY_GB"):
        limits.budget_bytes()


@pytest.mark.parametrize("make, naming", [(lambda p: instancer(p, 20000), "/PI.protoIndices: 2e+04 instances"),
                                          (lambda p: grid(p, 300), "/M.faceVertexCounts: 8.94e+04 faces")])
def test_a_scene_past_the_budget_is_one_line_naming_the_prim(capsys, tmp_path, monkeypatch, make, naming):
    scene = make(tmp_path / "s.usdc")
    monkeypatch.setenv("CLSHADE_MEMORY_GB", "0.01")
    for argv in (("render", scene, "-o", tmp_path / "o.png", "-q"), ("info", scene)):
        rc, err = run(capsys, *argv)
        assert rc == 2 and len(err) == 1 and naming in err[0] and "GiB" in err[0], err
    assert not (tmp_path / "o.png").exists()
    monkeypatch.setenv("CLSHADE_MEMORY_GB", "4")
    rc, err = run(capsys, "render", scene, "-o", tmp_path / "o.png", "-q", "--resolution", "32x24")
    assert rc == 0 and err == []


def test_textures_past_the_budget_fall_back_with_one_warning(capsys, tmp_path, monkeypatch):
    from PIL import Image
    for k in range(3):
        Image.new("RGB", (1024, 1024), (40 * k, 90, 200)).save(tmp_path / f"t{k}.png")
    mats = "".join(f'''
def Material "M{k}"
{{
    token outputs:surface.connect = </M{k}/PS.outputs:surface>
    def Shader "PS"
    {{
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.connect = </M{k}/T.outputs:rgb>
        token outputs:surface
    }}
    def Shader "T"
    {{
        uniform token info:id = "UsdUVTexture"
        asset inputs:file = @t{k}.png@
        float3 outputs:rgb
    }}
}}
def Sphere "S{k}" (prepend apiSchemas = ["MaterialBindingAPI"])
{{
    rel material:binding = </M{k}>
    double3 xformOp:translate = ({k * 2 - 2}, 0, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}}
''' for k in range(3))
    (tmp_path / "s.usda").write_text('#usda 1.0\ndef Camera "Cam"\n{\n    double3 xformOp:translate = (0, 0, 8)\n'
                                     '    uniform token[] xformOpOrder = ["xformOp:translate"]\n}\n' + mats)
    monkeypatch.setenv("CLSHADE_MEMORY_GB", "0.04")             # room for two 1024² images (16 MB each)
    rc, err = run(capsys, "render", tmp_path / "s.usda", "-o", tmp_path / "o.png", "-q", "--resolution", "32x24")
    budget = [line for line in err if "memory budget" in line]
    assert rc == 0 and len(budget) == 1 and "t2.png" in budget[0], err


def test_out_of_memory_is_one_line(capsys, tmp_path, monkeypatch):
    """What still runs out (an estimate that was too low) ends with one line, exit status 2."""
    from clshade.usd import world
    def no_room(*a, **k):
        raise MemoryError("Unable to allocate 7.28 TiB for an array")
    monkeypatch.setattr(world, "_rows_times", no_room)
    rc, err = run(capsys, "render", instancer(tmp_path / "s.usdc", 10), "-o", tmp_path / "o.png", "-q")
    assert rc == 2 and len(err) == 1 and "out of memory" in err[0], err
