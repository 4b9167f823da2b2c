"""What a scene does not need is not compiled, uploaded or run; programs are cached."""

from clshade import device_scene
from clshade.features import defines, features_of, stage_options
from clshade.scene import FogMode, Light, LightType, Material, ShadingMode

from conftest import sphere_scene

DIR = Light(LightType.DIRECTIONAL, direction=(0, 0, -1), specular=(0, 0, 0))


def test_one_light_scene_leaves_terms_out():
    s = sphere_scene([DIR], Material(specular=(0, 0, 0)))
    fs = features_of(s)
    d = defines(fs)
    assert d["NUM_DIRECTIONAL"] == "1" and d["NUM_POINT"] == "0" and d["NUM_SPOT"] == "0"
    for flag in ("HAS_SPECULAR", "HAS_ATTENUATION", "HAS_LIGHT_AMBIENT", "HAS_EMISSION", "TWO_SIDED",
                 "VERTEX_COLOR"):
        assert d[flag] == "0", flag
    assert d["FOG_MODE"] == "0"
    generic = defines(features_of(s, specialize=False))
    assert generic["NUM_DIRECTIONAL"].startswith("rt.") and generic["HAS_SPECULAR"] == "1"


def test_stages_and_buffers_left_out(renderer):
    flat = sphere_scene([DIR], shading=ShadingMode.FLAT)
    f = renderer.render(flat)
    assert "light_faces" in f.stages and "light_vertices" not in f.stages and "fog_table" not in f.stages
    ds = device_scene.upload(renderer.context, renderer.queue, flat, features_of(flat), renderer.vector_width())
    assert "nrm" not in ds.buffers and "colors" not in ds.buffers and "tri_shading" not in ds.buffers
    foggy = sphere_scene([DIR]).with_fog(mode=FogMode.EXP, table_size=64)
    f = renderer.render(foggy)
    assert "fog_table" in f.stages and "light_vertices" not in f.stages and "light_faces" not in f.stages


def test_geometry_stages_do_not_depend_on_lighting():
    a = features_of(sphere_scene([DIR]))
    b = features_of(sphere_scene([DIR, Light(LightType.SPOT, spot_cutoff=20)]))
    assert stage_options(a, "raster") == stage_options(b, "raster")
    assert stage_options(a, "shade") != stage_options(b, "shade")


def test_second_render_compiles_nothing(renderer):
    s = sphere_scene([DIR, Light(LightType.POINT, position=(1, 1, 2), attenuation=(1, 0, 0.3))])
    renderer.render(s)
    again = renderer.render(s)
    assert again.compile_s == 0.0
