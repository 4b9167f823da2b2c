"""docs/spec.md §5: render settings, time codes and bad input (clshade/usd/reader.py)."""
import numpy as np
import pytest

from clshade import usd
from clshade.errors import SceneError
from clshade.scene import FogDistance, FogEvaluation, FogMode, LightModel, ShadingMode

from usd_scenes import load, quad, QUAD, light


# --- render settings ----------------------------------------------------------------------------

def test_render_settings_defaults(tmp_path):
    s = load(tmp_path, quad())
    assert (s.settings.width, s.settings.height) == (640, 480)
    assert s.settings.global_ambient == (0.0, 0.0, 0.0)          # Storm's preview surface has no ambient
    assert s.settings.light_model == LightModel.LECTURE and s.settings.shading == ShadingMode.PHONG
    assert s.settings.fog.mode == FogMode.NONE and s.settings.fog.distance == FogDistance.RADIAL
    assert s.settings.background == (0, 0, 0)


SETTINGS = """
def RenderSettings "A" { int2 resolution = (10, 10) }
def RenderSettings "B" {
    int2 resolution = (320, 200)
    rel camera = </Cam>
    color3f clshade:globalAmbient = (0.1, 0.2, 0.3)
    token clshade:lightModel = "opengl"
    token clshade:shading = "gouraud"
    token clshade:fog:mode = "exp2"
    color3f clshade:fog:color = (0.9, 0.8, 0.7)
    float clshade:fog:start = 2
    float clshade:fog:end = 9
    float clshade:fog:density = 0.25
    token clshade:fog:distance = "depth"
    token clshade:fog:evaluation = "vertex"
    int clshade:fog:tableSize = 64
    color3f clshade:background = (0.5, 0.5, 1)
}
def Camera "Other" { double3 xformOp:translate = (0, 0, 50)  uniform token[] xformOpOrder = ["xformOp:translate"] }
def Camera "Cam" { double3 xformOp:translate = (0, 0, 5)  uniform token[] xformOpOrder = ["xformOp:translate"] }
"""


def test_render_settings_prim_path_and_every_attribute(tmp_path):
    s = load(tmp_path, SETTINGS + quad(), header='renderSettingsPrimPath = "/B"')
    st = s.settings
    assert (st.width, st.height) == (320, 200)
    assert st.global_ambient == pytest.approx((0.1, 0.2, 0.3))
    assert st.light_model == LightModel.OPENGL and st.shading == ShadingMode.GOURAUD
    assert np.all(s.tri_shading == ShadingMode.GOURAUD)
    f = st.fog
    assert (f.mode, f.distance, f.evaluation, f.table_size) == (FogMode.EXP2, FogDistance.DEPTH, FogEvaluation.VERTEX, 64)
    assert f.color == pytest.approx((0.9, 0.8, 0.7)) and (f.start, f.end, f.density) == (2, 9, 0.25)
    assert st.background == (0.5, 0.5, 1)
    assert s.camera.path == "/Cam" and s.camera.eye[2] == pytest.approx(5)


def test_first_render_settings_prim_without_metadata(tmp_path):
    s = load(tmp_path, SETTINGS + quad())
    assert (s.settings.width, s.settings.height) == (10, 10)
    assert s.camera.path == "/Other"          # A has no camera: the first Camera prim


def test_resolution_override_and_mesh_shading_override(tmp_path):
    s = load(tmp_path, quad('token clshade:shading = "flat"'), resolution=(100, 50))
    assert (s.settings.width, s.settings.height) == (100, 50)
    assert np.all(s.tri_shading == ShadingMode.FLAT)


# --- bad input (docs/spec.md §6) ------------------------------------------------------------------

@pytest.mark.parametrize("body, prim, attr", [
    (light('def SphereLight "L" { color3f inputs:color = (nan, 0, 0) }'), "/L", "inputs:color"),
    (light('def SphereLight "L" { float3 clshade:attenuation = (0, 0, 0) }'), "/L", "clshade:attenuation"),
    (light('def SphereLight "L" { float3 clshade:attenuation = (1, -1, 0) }'), "/L", "clshade:attenuation"),
    (QUAD.replace("[0, 1, 2, 3]", "[0, 1, 2, 7]") % "", "/Quad", "faceVertexIndices"),
    (QUAD.replace("[4]", "[5]") % "", "/Quad", "faceVertexCounts"),
    ('def RenderSettings "R" { float clshade:fog:density = -1 }' + quad(), "/R", "clshade:fog:density"),
])
def test_bad_input_names_file_prim_attribute(tmp_path, body, prim, attr):
    with pytest.raises(SceneError) as e:
        load(tmp_path, body)
    assert e.value.prim == prim and e.value.attribute == attr
    assert str(tmp_path) in str(e.value)


def test_unparsable_file(tmp_path):
    p = tmp_path / "bad.usda"
    p.write_text("#usda 1.0\ndef Mesh {{{")
    with pytest.raises(SceneError) as e:
        usd.load(str(p))
    assert "bad.usda" in str(e.value)


def test_exposure_and_display_from_the_scene(tmp_path):
    """clshade:exposure on the render settings, else the camera's exposure, else 0;
    clshade:display none | srgb."""
    from clshade.scene import Display
    cam = 'def Camera "Cam" { float exposure = 1.5 }\n'
    assert load(tmp_path, cam + quad()).settings.exposure == 1.5
    rs = 'def RenderSettings "R" { float clshade:exposure = -2  token clshade:display = "srgb" }\n'
    s = load(tmp_path, rs + cam + quad())
    assert s.settings.exposure == -2 and s.settings.display == Display.SRGB
    assert load(tmp_path, quad()).settings.exposure == 0
    with pytest.raises(SceneError) as e:
        load(tmp_path, 'def RenderSettings "R" { token clshade:display = "gamma" }\n' + quad())
    assert e.value.attribute == "clshade:display"
