"""The Python enums mirror kernels/common.h."""
import re

from clshade import scene
from clshade.kernels import kernel_dir


def test_enums_match_kernel_defines():
    text = (kernel_dir() / "common.h").read_text()
    defines = {m[0]: int(m[1]) for m in re.findall(r"#define (\w+) (\d+)\s*$", text, re.M)}
    prefixes = {scene.LightType: "LIGHT_", scene.ShadingMode: "SHADING_", scene.LightModel: "LIGHT_MODEL_",
                scene.FogMode: "FOG_", scene.FogDistance: "FOG_", scene.FogEvaluation: "FOG_",
                scene.Projection: "PROJECTION_"}
    for kind, prefix in prefixes.items():
        for member in kind:
            name = prefix + member.name
            assert name in defines, f"{name} missing from common.h"
            assert defines[name] == int(member), name


def test_runtime_fields_match_kernel():
    from clshade.features import RT_FIELDS
    text = (kernel_dir() / "common.h").read_text()
    for i, field in enumerate(RT_FIELDS):
        assert f"#define RT_{field.upper()} s{i:x}" in text.replace("s10", "sa")


def test_scene_is_frozen():
    import dataclasses
    import pytest
    s = scene.make_scene([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)], camera=scene.make_camera((0, 0, 3), (0, 0, 0)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.positions = None
