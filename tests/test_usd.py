"""SPEC section 5, row by row, on small .usda files."""
import math
import textwrap

import numpy as np
import pytest

from clshade import usd
from clshade.errors import SceneError
from clshade.scene import FogDistance, FogEvaluation, FogMode, LightModel, LightType, Projection, ShadingMode

QUAD = """
def Mesh "Quad" {
    point3f[] points = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    int[] faceVertexCounts = [4]
    int[] faceVertexIndices = [0, 1, 2, 3]
    %s
}
"""


def load(tmp_path, body, header="", name="s.usda", **kw):
    p = tmp_path / name
    # one-line prims in the tests: "{ a  b }" stands for a and b on lines of their own
    body = textwrap.dedent(body).replace("{ ", "{\n").replace(" }", "\n}").replace("  ", "\n")
    p.write_text(f'#usda 1.0\n(\n{header}\n)\n' + body)
    return usd.load(str(p), **kw)


def quad(extra=""):
    return QUAD % extra


# --- render settings ----------------------------------------------------------------------------

def test_render_settings_defaults(tmp_path):
    s = load(tmp_path, quad())
    assert (s.settings.width, s.settings.height) == (640, 480)
    assert s.settings.global_ambient == (0.2, 0.2, 0.2)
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


# --- camera -------------------------------------------------------------------------------------

def test_camera_aperture_expands_to_image_aspect(tmp_path):
    body = """
    def Camera "Cam" {
        float focalLength = 50
        float horizontalAperture = 36
        float verticalAperture = 36
        float2 clippingRange = (0.5, 200)
        double3 xformOp:translate = (0, 0, 5)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    """ + quad()
    s = load(tmp_path, body, resolution=(200, 100))
    P = s.camera.projection_matrix
    assert P[1, 1] == pytest.approx(2 * 50 / 36)          # vertical kept
    assert P[0, 0] == pytest.approx(2 * 50 / 72)          # horizontal widened to 2:1
    assert (s.camera.near, s.camera.far) == pytest.approx((0.5, 200))
    s = load(tmp_path, body, resolution=(100, 200))
    assert s.camera.projection_matrix[0, 0] == pytest.approx(2 * 50 / 36)


def test_orthographic_camera(tmp_path):
    s = load(tmp_path, 'def Camera "C" { token projection = "orthographic" }' + quad())
    assert s.camera.projection == Projection.ORTHOGRAPHIC


def test_default_camera_frames_the_bounding_sphere(tmp_path):
    s = load(tmp_path, quad())
    cam = s.camera
    center = np.zeros(3)
    dist = np.linalg.norm(cam.eye - center)
    assert dist == pytest.approx(math.sqrt(2) / math.sin(math.radians(22.5)), rel=1e-6)
    assert cam.eye[1] > 0 and cam.eye[2] > 0                 # in front (+Z for Y up) and above
    assert np.allclose(cam.forward, (center - cam.eye) / dist)
    assert cam.near < dist - math.sqrt(2) and cam.far > dist + math.sqrt(2)


def test_default_camera_z_up(tmp_path):
    s = load(tmp_path, quad(), header='upAxis = "Z"')
    assert s.camera.eye[1] < 0 and s.camera.eye[2] > 0


# --- lights -------------------------------------------------------------------------------------

def light(body):
    return body + quad()


def test_distant_light_direction_and_solid_angle(tmp_path):
    s = load(tmp_path, light("""
    def DistantLight "Sun" {
        float inputs:intensity = 2
        float inputs:angle = 10
        color3f inputs:color = (1, 0.5, 0.25)
        float3 xformOp:rotateXYZ = (-90, 0, 0)
        uniform token[] xformOpOrder = ["xformOp:rotateXYZ"]
    }"""))
    assert s.light_type.tolist() == [LightType.DIRECTIONAL]
    assert np.allclose(s.light_direction[0], (0, -1, 0), atol=1e-6)    # -Z turned down
    area = 2 * math.pi * (1 - math.cos(math.radians(5)))
    assert np.allclose(s.light_diffuse[0], np.array([1, 0.5, 0.25]) * 2 * area)
    assert np.allclose(s.light_specular[0], s.light_diffuse[0]) and np.all(s.light_ambient[0] == 0)


def test_sphere_light_is_point_with_inverse_square(tmp_path):
    s = load(tmp_path, light("""
    def SphereLight "L" {
        float inputs:radius = 2
        float inputs:exposure = 1
        double3 xformOp:translate = (1, 2, 3)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }"""))
    assert s.light_type.tolist() == [LightType.POINT]
    assert np.allclose(s.light_position[0], (1, 2, 3))
    assert np.allclose(s.light_diffuse[0], 2 * math.pi * 4)           # 2^1 * pi r^2
    assert np.allclose(s.light_attenuation[0], (0, 0, 1))


def test_normalize_and_treat_as_point(tmp_path):
    s = load(tmp_path, light("""
    def SphereLight "A" { bool inputs:normalize = 1  float inputs:radius = 3 }
    def SphereLight "B" { bool treatAsPoint = 1  float inputs:radius = 3 }
    def SphereLight "C" { float inputs:radius = 0 }"""))
    assert np.allclose(s.light_diffuse, 1.0)


@pytest.mark.parametrize("kind, area", [("DiskLight", math.pi * 0.25), ("RectLight", 2 * 3)])
def test_disk_and_rect_without_shaping_are_point_lights(tmp_path, kind, area):
    s = load(tmp_path, light(f'def {kind} "L" {{ float inputs:width = 2  float inputs:height = 3 }}'))
    assert s.light_type.tolist() == [LightType.POINT]
    assert np.allclose(s.light_diffuse[0], area)


@pytest.mark.parametrize("kind", ["SphereLight", "DiskLight", "RectLight"])
def test_shaping_api_makes_spot(tmp_path, kind):
    s = load(tmp_path, light(f"""
    def {kind} "L" (prepend apiSchemas = ["ShapingAPI"]) {{
        float inputs:shaping:cone:angle = 30
        float inputs:shaping:focus = 5
        bool inputs:normalize = 1
    }}"""))
    assert s.light_type.tolist() == [LightType.SPOT]
    assert s.light_spot_cutoff[0] == 30 and s.light_spot_exponent[0] == 5
    assert np.allclose(s.light_direction[0], (0, 0, -1))


def test_cone_180_is_not_a_spot(tmp_path):
    s = load(tmp_path, light('def SphereLight "L" (prepend apiSchemas = ["ShapingAPI"]) { float inputs:shaping:cone:angle = 180 }'))
    assert s.light_type.tolist() == [LightType.POINT]


def test_dome_light_adds_to_global_ambient(tmp_path):
    s = load(tmp_path, light('def DomeLight "D" { float inputs:intensity = 0.5  float inputs:exposure = 1  color3f inputs:color = (1, 0.5, 0) }'))
    assert s.settings.global_ambient == pytest.approx((1.2, 0.7, 0.2))
    assert s.num_lights == 1 and s.light_paths == ("<headlight>",)   # a dome alone: headlight too


def test_unsupported_light_skipped_with_warning(tmp_path):
    s = load(tmp_path, light('def CylinderLight "Tube" {}  def SphereLight "S" {}'))
    assert s.light_paths == ("/S",)
    assert any("/Tube" in w for w in s.warnings)


def test_pre_2021_names(tmp_path):
    s = load(tmp_path, light('def SphereLight "L" { float intensity = 3  color3f color = (1, 0, 0)  bool normalize = 1 }'))
    assert np.allclose(s.light_diffuse[0], (3, 0, 0))


def test_light_overrides(tmp_path):
    s = load(tmp_path, light("""
    def SphereLight "L" {
        color3f clshade:ambient = (0.1, 0.2, 0.3)
        color3f clshade:diffuse = (0.4, 0.5, 0.6)
        color3f clshade:specular = (0.7, 0.8, 0.9)
        float3 clshade:attenuation = (1, 0.5, 0.25)
        float clshade:spotCutoff = 40
        float clshade:spotExponent = 3
    }"""))
    assert s.light_type.tolist() == [LightType.SPOT]
    assert np.allclose(s.light_ambient[0], (0.1, 0.2, 0.3)) and np.allclose(s.light_diffuse[0], (0.4, 0.5, 0.6))
    assert np.allclose(s.light_specular[0], (0.7, 0.8, 0.9)) and np.allclose(s.light_attenuation[0], (1, 0.5, 0.25))
    assert s.light_spot_cutoff[0] == 40 and s.light_spot_exponent[0] == 3


def test_invisible_light_and_headlight(tmp_path):
    s = load(tmp_path, light('def SphereLight "L" { token visibility = "invisible" }'))
    assert s.light_paths == ("<headlight>",)
    assert np.allclose(s.light_position[0], s.camera.eye) and np.allclose(s.light_attenuation[0], (1, 0, 0))
    assert np.allclose(s.light_diffuse[0], 1) and np.allclose(s.light_ambient[0], 0)
    s = load(tmp_path, quad(), headlight=False)
    assert s.num_lights == 0


# --- materials ----------------------------------------------------------------------------------

MATERIAL = """
def Material "M" {
    token outputs:surface.connect = </M/S.outputs:surface>
    %s
    def Shader "S" {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor = (0.5, 0.25, 0.125)
        color3f inputs:emissiveColor = (0.1, 0, 0)
        float inputs:roughness = 0.25
        float inputs:metallic = 0.5
        %s
        token outputs:surface
    }
}
"""


def bound(extra_mat="", extra_shader=""):
    return (MATERIAL % (extra_mat, extra_shader)) + quad('rel material:binding = </M>\nprepend apiSchemas = ["MaterialBindingAPI"]')


def fix_binding(text):
    # apiSchemas is prim metadata: move it to the header of the mesh
    return text.replace('def Mesh "Quad" {', 'def Mesh "Quad" (prepend apiSchemas = ["MaterialBindingAPI"]) {').replace(
        'prepend apiSchemas = ["MaterialBindingAPI"]\n', "")


def test_preview_surface_metallic_workflow(tmp_path):
    s = load(tmp_path, fix_binding(bound()))
    m = s.tri_material[0]
    assert np.allclose(s.mat_diffuse[m], (0.5, 0.25, 0.125)) and np.allclose(s.mat_ambient[m], s.mat_diffuse[m])
    assert np.allclose(s.mat_specular[m], 0.04 * 0.5 + np.array([0.5, 0.25, 0.125]) * 0.5)
    assert s.mat_shininess[m] == pytest.approx(0.75 * 120 + 8)
    assert np.allclose(s.mat_emissive[m], (0.1, 0, 0))


def test_preview_surface_specular_workflow_and_overrides(tmp_path):
    s = load(tmp_path, fix_binding(bound(
        'color3f clshade:ambient = (0.9, 0.9, 0.9)\n float clshade:shininess = 7\n color3f clshade:emissive = (0, 0, 0.5)',
        'int inputs:useSpecularWorkflow = 1\n color3f inputs:specularColor = (0.3, 0.2, 0.1)')))
    m = s.tri_material[0]
    assert np.allclose(s.mat_specular[m], (0.3, 0.2, 0.1)) and np.allclose(s.mat_ambient[m], 0.9)
    assert s.mat_shininess[m] == 7 and np.allclose(s.mat_emissive[m], (0, 0, 0.5))


def test_display_color_and_default_material(tmp_path):
    s = load(tmp_path, quad("color3f[] primvars:displayColor = [(0.1, 0.2, 0.3)]"))
    m = s.tri_material[0]
    assert np.allclose(s.mat_diffuse[m], (0.1, 0.2, 0.3)) and np.allclose(s.mat_ambient[m], (0.1, 0.2, 0.3))
    assert np.allclose(s.mat_specular[m], 0) and s.mat_shininess[m] == 0
    s = load(tmp_path, quad('color3f[] primvars:displayColor = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)] (interpolation = "vertex")'))
    assert s.mat_vertex_color[s.tri_material[0]] == 1 and len(s.colors) == s.num_vertices
    s = load(tmp_path, quad())
    m = s.tri_material[0]
    assert np.allclose(s.mat_ambient[m], 0.2) and np.allclose(s.mat_diffuse[m], 0.8) and s.mat_shininess[m] == 0


def test_geom_subset_per_face_materials(tmp_path):
    body = """
    def Material "Red" { color3f clshade:diffuse = (1, 0, 0) }
    def Material "Blue" { color3f clshade:diffuse = (0, 0, 1) }
    def Mesh "Two" (prepend apiSchemas = ["MaterialBindingAPI"]) {
        point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0), (2, 1, 0)]
        int[] faceVertexCounts = [4, 4]
        int[] faceVertexIndices = [0, 1, 2, 3, 1, 4, 5, 2]
        rel material:binding = </Red>
        def GeomSubset "Right" (prepend apiSchemas = ["MaterialBindingAPI"]) {
            uniform token elementType = "face"
            uniform token familyName = "materialBind"
            int[] indices = [1]
            rel material:binding = </Blue>
        }
    }
    """
    s = load(tmp_path, body)
    colors = s.mat_diffuse[s.tri_material]
    assert np.allclose(colors[:2], (1, 0, 0)) and np.allclose(colors[2:], (0, 0, 1))
    # the shared edge's vertices are split by material
    assert s.num_vertices == 8


# --- meshes -------------------------------------------------------------------------------------

def test_fan_triangulation_holes_and_winding(tmp_path):
    body = """
    def Mesh "Poly" {
        point3f[] points = [(0, 0, 0), (1, 0, 0), (2, 1, 0), (1, 2, 0), (0, 1, 0), (5, 5, 0), (6, 5, 0), (5, 6, 0)]
        int[] faceVertexCounts = [5, 3]
        int[] faceVertexIndices = [0, 1, 2, 3, 4, 5, 6, 7]
        int[] holeIndices = [1]
    }
    """
    s = load(tmp_path, body)
    assert s.num_triangles == 3
    p = s.positions[s.triangles]
    g = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(g[:, 2] > 0)                                          # counter-clockwise kept
    s = load(tmp_path, body.replace('def Mesh "Poly" {', 'def Mesh "Poly" {\n uniform token orientation = "leftHanded"'))
    p = s.positions[s.triangles]
    assert np.all(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] < 0)   # flipped


def test_negative_determinant_flips_winding(tmp_path):
    """A mirror turns the winding over; flipping it back keeps the front towards +Z."""
    s = load(tmp_path, quad('float3 xformOp:scale = (-1, 1, 1)\n uniform token[] xformOpOrder = ["xformOp:scale"]'))
    p = s.positions[s.triangles]
    assert np.all(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] > 0)
    assert np.isclose(s.positions[:, 0].min(), -1)


def test_world_transform_and_instance_proxies(tmp_path):
    body = """
    def Xform "Proto" (instanceable = true) {
        def Mesh "M" {
            point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
            int[] faceVertexCounts = [3]
            int[] faceVertexIndices = [0, 1, 2]
        }
    }
    def Xform "A" (prepend references = </Proto>) {
        double3 xformOp:translate = (10, 0, 0)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    """
    s = load(tmp_path, body)
    assert s.num_triangles == 2                      # the prototype and the instance proxy
    assert np.isclose(s.positions[:, 0].max(), 11)


def test_purpose_guide_and_invisible_skipped(tmp_path):
    s = load(tmp_path, quad('uniform token purpose = "guide"'))
    assert s.num_triangles == 0
    s = load(tmp_path, quad('token visibility = "invisible"'))
    assert s.num_triangles == 0
    s = load(tmp_path, quad('uniform token purpose = "render"'))
    assert s.num_triangles == 2


@pytest.mark.parametrize("interp, values", [
    ("constant", "[(0, 0, 2)]"),
    ("uniform", "[(0, 0, 2)]"),
    ("vertex", "[(0, 0, 2), (0, 0, 2), (0, 0, 2), (0, 0, 2)]"),
    ("faceVarying", "[(0, 0, 2), (0, 0, 2), (0, 0, 2), (0, 0, 2)]"),
])
def test_normals_every_interpolation(tmp_path, interp, values):
    for attr in ("normal3f[] normals", "normal3f[] primvars:normals"):
        s = load(tmp_path, quad(f'{attr} = {values} (interpolation = "{interp}")'))
        assert np.allclose(s.normals, (0, 0, 1))


def test_primvars_normals_win_over_normals(tmp_path):
    s = load(tmp_path, quad('normal3f[] normals = [(1, 0, 0)] (interpolation = "constant")\n'
                            'normal3f[] primvars:normals = [(0, 1, 0)] (interpolation = "constant")'))
    assert np.allclose(s.normals, (0, 1, 0))


def test_computed_normals_smooth_or_faceted(tmp_path):
    tent = """
    def Mesh "Tent" {
        point3f[] points = [(-1, 0, 0), (0, 1, 0), (0, 1, -1), (-1, 0, -1), (1, 0, 0), (1, 0, -1)]
        int[] faceVertexCounts = [4, 4]
        int[] faceVertexIndices = [0, 1, 2, 3, 1, 4, 5, 2]
        %s
    }
    """
    smooth = load(tmp_path, tent % "")
    assert smooth.num_vertices == 6
    ridge = np.isclose(smooth.positions[:, 1], 1)
    assert np.allclose(smooth.normals[ridge], (0, 1, 0), atol=1e-6)
    faceted = load(tmp_path, tent % 'uniform token subdivisionScheme = "none"')
    assert faceted.num_vertices == 8
    assert np.allclose(np.abs(faceted.normals[:, 0]), math.sqrt(0.5), atol=1e-6)


def test_double_sided(tmp_path):
    assert load(tmp_path, quad("uniform bool doubleSided = 1")).tri_double_sided.all()
    assert not load(tmp_path, quad()).tri_double_sided.any()


def test_time_code(tmp_path):
    body = quad('double3 xformOp:translate.timeSamples = {1: (0, 0, 0), 2: (5, 0, 0)}\n uniform token[] xformOpOrder = ["xformOp:translate"]')
    assert load(tmp_path, body, time=2).positions[:, 0].max() == pytest.approx(6)
    assert load(tmp_path, body, time=1).positions[:, 0].max() == pytest.approx(1)


# --- bad input (SPEC section 6) ------------------------------------------------------------------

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
