"""What a scene does not need is not compiled, uploaded or run; programs are cached."""

from clshade.opencl import stages
from clshade.opencl.upload import upload
from clshade.opencl.features import defines, features_of, stage_options
from clshade.scene import FogMode, Light, LightType, Material, ShadingMode

from clshade.scene.generate import make_camera, make_scene

from conftest import sphere_scene

DIR = Light(LightType.DIRECTIONAL, direction=(0, 0, -1), specular=(0, 0, 0))


def test_one_light_scene_leaves_terms_out():
    s = sphere_scene([DIR], Material(specular=(0, 0, 0)))
    fs = features_of(s)
    d = defines(fs)
    assert d["NUM_LIGHTS_0"] == "1" and d["NUM_LIGHTS_1"] == "0" and d["NUM_LIGHTS_2"] == "0"
    for flag in ("HAS_SPECULAR", "HAS_ATTENUATION", "HAS_LIGHT_AMBIENT", "HAS_EMISSION", "TWO_SIDED",
                 "VERTEX_COLOR"):
        assert d[flag] == "0", flag
    assert d["FOG_MODE"] == "0"
    generic = defines(features_of(s, specialize=False))
    assert generic["NUM_LIGHTS_0"].startswith("rt.") and generic["HAS_SPECULAR"] == "1"


def test_stages_and_buffers_left_out(renderer):
    flat = sphere_scene([DIR], shading=ShadingMode.FLAT)
    f = renderer.render(flat)
    assert "light_faces" in f.stages and "light_vertices" not in f.stages and "fog_table" not in f.stages
    ds = upload(renderer.context, flat, features_of(flat), renderer.lanes(), stages.small_area(renderer.device))
    dummy = ds.args["dummy"]
    assert ds.buffer("nrm") is dummy and ds.buffer("colors") is dummy and ds.buffer("tri_shading") is dummy
    assert ds.buffer("pos") is not dummy
    foggy = sphere_scene([DIR]).with_fog(mode=FogMode.EXP, table_size=64)
    f = renderer.render(foggy)
    assert "fog_table" in f.stages and "light_vertices" not in f.stages and "light_faces" not in f.stages


def test_geometry_stages_do_not_depend_on_lighting():
    a = features_of(sphere_scene([DIR]))
    b = features_of(sphere_scene([DIR, Light(LightType.SPOT, spot_cutoff=20)]))
    assert stage_options(a, "raster") == stage_options(b, "raster")
    assert stage_options(a, "shade") != stage_options(b, "shade")


def test_geometry_stages_do_not_depend_on_the_shading_modes():
    """A scene that changes only its shading rebuilds only the lighting and shading program: setup
    picks the used-marks it writes by an argument (a rebuilt setup cost 1-1.5 s on PoCL)."""
    modes = [features_of(sphere_scene([DIR], shading=m)) for m in ShadingMode]
    for stage in ("transform", "setup", "raster", "clear", "bin"):
        assert len({stage_options(fs, stage) for fs in modes}) == 1, stage
    assert len({stage_options(fs, "shade") for fs in modes}) == len(modes)


def test_second_render_compiles_nothing(renderer):
    s = sphere_scene([DIR, Light(LightType.POINT, position=(1, 1, 2), attenuation=(1, 0, 0.3))])
    renderer.render(s)
    again = renderer.render(s)
    assert again.compile_s == 0.0


def test_shared_integer_exponents_become_constants():
    """Every material's shininess and every spot light's exponent, where they share one integer
    in [1, 128], is a define (its repeated squaring folds); otherwise 0, read at run time."""
    spot = lambda e: Light(LightType.SPOT, spot_cutoff=20, spot_exponent=e)  # noqa: E731
    fs = features_of(sphere_scene([DIR, spot(10), spot(10)], Material(shininess=64)))
    assert (fs.shininess_int, fs.spot_exponent_int) == (64, 10)
    assert defines(fs)["SHININESS_INT"] == "64" and defines(fs)["SPOT_EXPONENT_INT"] == "10"
    assert features_of(sphere_scene([spot(10), spot(12)])).spot_exponent_int == 0
    for shininess in (12.5, 0.0, 129.0):
        assert features_of(sphere_scene([DIR], Material(shininess=shininess))).shininess_int == 0
    quad = dict(positions=[(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], triangles=[(0, 1, 2), (0, 2, 3)],
                camera=make_camera((0, 0, 3), (0, 0, 0)), lights=[DIR])
    shiny = [Material(shininess=64), Material(shininess=32)]
    assert features_of(make_scene(**quad, materials=shiny, tri_material=[0, 0])).shininess_int == 64
    two = features_of(make_scene(**quad, materials=shiny, tri_material=[0, 1]))
    assert two.shininess_int == 0 and two.shininess_set == (32, 64)     # both compiled, as cases
    assert (defines(two)["SHININESS_SET_0"], defines(two)["SHININESS_SET_1"]) == ("32", "64")
    many = [Material(shininess=e) for e in (2, 4, 8, 16, 32)]
    assert features_of(make_scene(**quad, materials=many, tri_material=[0, 4])).shininess_set == (2, 32)
    assert features_of(make_scene(**quad, materials=[Material(shininess=e) for e in (2, 4.5)],
                                  tri_material=[0, 1])).shininess_set == ()
    generic = features_of(sphere_scene([spot(10)], Material(shininess=64)), specialize=False)
    assert generic.shininess_int == generic.spot_exponent_int == 0
    assert "SHININESS_INT" not in defines(generic)


def test_colour_stages_flush_denormals_and_coverage_stages_do_not():
    """Denormal floats (under 1.2e-38) add nothing to a colour and cost a microcode assist on
    x86, so the colour stages flush them; the coverage stages keep IEEE arithmetic, which
    clshade/reference/raster.py repeats bit for bit."""
    fs = features_of(sphere_scene([DIR]))
    for stage in ("light", "shade", "fog", "light_tiles"):
        assert "-cl-denorms-are-zero" in stage_options(fs, stage), stage
    for stage in ("transform", "setup", "raster", "bin", "cutout", "clusters", "clear"):
        assert "-cl-denorms-are-zero" not in stage_options(fs, stage), stage
