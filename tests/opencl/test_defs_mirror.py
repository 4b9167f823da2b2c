"""The Python enums, record layouts and runtime fields mirror clshade/opencl/cl/defs.h."""
import dataclasses
import re

import numpy as np
import pytest

from clshade.opencl import layout

from clshade import scene
from clshade.opencl.programs import kernel_dir


def kernel_defines() -> dict:
    text = (kernel_dir() / "defs.h").read_text()
    return {m[0]: int(m[1]) for m in re.findall(r"#define (\w+) (\d+)\b", text)}


def test_enums_match_kernel_defines():
    defines = kernel_defines()
    prefixes = {scene.LightType: "LIGHT_", scene.ShadingMode: "SHADING_", scene.LightModel: "LIGHT_MODEL_",
                scene.FogMode: "FOG_", scene.FogDistance: "FOG_", scene.FogEvaluation: "FOG_",
                scene.Projection: "PROJECTION_", scene.Display: "DISPLAY_"}
    for kind, prefix in prefixes.items():
        for member in kind:
            name = prefix + member.name
            assert name in defines, f"{name} missing from defs.h"
            assert defines[name] == int(member), name


def test_record_layouts_match_kernel_defines():
    defines = kernel_defines()
    for record, prefix in layout.PREFIXES.items():
        fields = layout.fields(record)
        for name, offset in fields.items():
            assert defines.get(prefix + name) == offset, f"{record.__name__}.{name} = {offset}, defs.h {prefix + name}"
        kernel_fields = {k[len(prefix):] for k in defines if k.startswith(prefix)}
        stride = fields["STRIDE"] if "STRIDE" in fields else fields["ROWS"]    # records, or rows of arrays
        assert all(0 <= v < stride for k, v in fields.items() if k not in ("STRIDE", "ROWS"))
        # every record define of the kernels has its mirror (enums share the FOG_/LIGHT_ prefixes)
        enum_names = {m.name for kind in (scene.FogMode, scene.FogDistance, scene.FogEvaluation, scene.LightType)
                      for m in kind} | {"MODEL_" + m.name for m in scene.LightModel}
        assert kernel_fields - set(fields) - enum_names == set(), record.__name__


def test_runtime_fields_match_kernel():
    from clshade.opencl.features import RT_FIELDS, RT_LIGHT_TYPES
    text = (kernel_dir() / "defs.h").read_text()
    assert len(scene.LightType) <= RT_LIGHT_TYPES and RT_LIGHT_TYPES + len(RT_FIELDS) <= 16
    for i, field in enumerate(RT_FIELDS):
        assert f"#define RT_{field.upper()} s{RT_LIGHT_TYPES + i:x}" in text


def test_every_light_type_is_in_the_kernels_list():
    """defs.h LIGHT_TYPES lists every LightType, in the enum's order (the order lights are stored)."""
    text = (kernel_dir() / "defs.h").read_text()
    positional = re.search(r"#define POSITIONAL_LIGHT_TYPES\(X\) (.*)", text).group(1)
    every = re.search(r"#define LIGHT_TYPES\(X\) (.*)", text).group(1).replace("POSITIONAL_LIGHT_TYPES(X)", positional)
    assert re.findall(r"X\(LIGHT_(\w+)\)", every) == [t.name for t in scene.LightType]


def test_scene_is_frozen():
    import dataclasses
    import pytest
    from clshade.scene.generate import make_scene
    s = make_scene([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)], camera=scene.make_camera((0, 0, 3), (0, 0, 0)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.positions = None


def test_lights_round_trip_through_with_lights():
    from clshade.scene.generate import sphere_scene
    sun = scene.Light(scene.LightType.DIRECTIONAL, direction=(0, 0, -2), path="/sun")
    spot = scene.Light(scene.LightType.SPOT, position=(1, 2, 3), spot_cutoff=30, path="/spot")
    s = sphere_scene([spot, sun])
    assert [x.path for x in s.lights()] == ["/sun", "/spot"]                 # sorted by type
    assert s.lights()[0].direction == (0.0, 0.0, -1.0)                      # made unit
    again = s.with_lights(s.lights())
    for name in ("light_type", "light_position", "light_direction", "light_spot_cutoff"):
        assert np.array_equal(getattr(s, name), getattr(again, name))


def test_cull_styles_as_storm():
    """nothing draws both sides, back culls back faces even when double-sided, front culls the
    front (the triangles turned over with their normals), backUnlessDoubleSided is the loader's."""
    from clshade.scene.generate import quad_scene
    from clshade.scene import CullStyle, cull_style_from_name
    s = quad_scene([scene.Light(scene.LightType.DIRECTIONAL)])
    assert cull_style_from_name("backUnlessDoubleSided") == CullStyle.BACK_UNLESS_DOUBLE_SIDED
    assert s.with_cull_style(CullStyle.BACK_UNLESS_DOUBLE_SIDED) is s
    assert np.all(s.with_cull_style(CullStyle.NOTHING).tri_double_sided == 1)
    ds = dataclasses.replace(s, tri_double_sided=np.ones(s.num_triangles, np.uint8))
    assert np.all(ds.with_cull_style(CullStyle.BACK).tri_double_sided == 0)
    f = s.with_cull_style(CullStyle.FRONT)
    assert np.all(f.tri_double_sided == 0) and np.array_equal(f.triangles, s.triangles[:, [0, 2, 1]])
    assert np.allclose(f.normals, -s.normals)
    with pytest.raises(ValueError):
        cull_style_from_name("sideways")


def test_cull_styles_render(renderer):
    """A quad facing the camera: front culling removes it, back culling keeps it; turned away,
    the reverse, and `nothing` draws it either way."""
    from clshade.scene.generate import quad_scene
    from clshade.scene import CullStyle
    s = quad_scene([scene.Light(scene.LightType.DIRECTIONAL)])
    away = dataclasses.replace(s, triangles=s.triangles[:, [0, 2, 1]].copy(), normals=(-s.normals).astype(np.float32))
    covered = lambda sc: (renderer.render(sc, read_back=True).vis_tri >= 0).mean()  # noqa: E731
    assert covered(s.with_cull_style(CullStyle.FRONT)) == 0 and covered(s.with_cull_style(CullStyle.BACK)) > 0.1
    assert covered(away.with_cull_style(CullStyle.BACK)) == 0 and covered(away.with_cull_style(CullStyle.FRONT)) > 0.1
    assert covered(away.with_cull_style(CullStyle.NOTHING)) > 0.1
