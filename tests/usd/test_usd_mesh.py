"""docs/spec.md §5: meshes, transforms and normals (clshade/usd/mesh.py)."""
import math

import numpy as np
import pytest

from usd_scenes import load, quad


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


def test_purposes_as_usdrecord_draws_them_and_invisible_skipped(tmp_path):
    """default and proxy are drawn; --purposes names the extra purposes instead of proxy."""
    for purpose, drawn, drawn_with_render in (("guide", 0, 0), ("render", 0, 2), ("proxy", 2, 0), ("default", 2, 2)):
        s = load(tmp_path, quad(f'uniform token purpose = "{purpose}"'))
        assert s.num_triangles == drawn, purpose
        s = load(tmp_path, quad(f'uniform token purpose = "{purpose}"'), purposes=("render",))
        assert s.num_triangles == drawn_with_render, purpose
    s = load(tmp_path, quad('token visibility = "invisible"'))
    assert s.num_triangles == 0


def test_purpose_and_visibility_inherit(tmp_path):
    """A prim without a purpose of its own takes its parent's; invisibility hides a subtree."""
    body = 'def Xform "G" { uniform token purpose = "render"\n' + quad() + '}'
    assert load(tmp_path, body).num_triangles == 0
    assert load(tmp_path, body, purposes=("render",)).num_triangles == 2
    body = 'def Xform "G" { token visibility = "invisible"\n' + quad() + '}'
    assert load(tmp_path, body).num_triangles == 0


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


@pytest.mark.parametrize("xform", ["float xformOp:rotateX = 90", "float xformOp:rotateZ = 30",
                                   "float3 xformOp:scale = (1, 4, 0.25)"])
def test_authored_normals_follow_the_transform(tmp_path, xform):
    """Authored normals are transformed by the inverse transpose: under any transform they stay
    perpendicular to the transformed surface (they were rotated backwards before)."""
    op = xform.split()[1]
    s = load(tmp_path, quad(f'normal3f[] normals = [(0, 0, 1), (0, 0, 1), (0, 0, 1), (0, 0, 1)]  '
                            f'{xform}  uniform token[] xformOpOrder = ["{op}"]'))
    p = s.positions[s.triangles[0]]
    geometric = np.cross(p[1] - p[0], p[2] - p[0])
    geometric /= np.linalg.norm(geometric)
    assert np.allclose(s.normals, geometric, atol=1e-6)


# --- implicit surfaces and instancers ------------------------------------------------------------

@pytest.mark.parametrize("prim, faces, extent", [
    ('def Cube "G" { double size = 3 }', 12, 1.5),
    ('def Sphere "G" { double radius = 2 }', 20 + 8 * 20, 2.0),
    ('def Cylinder "G" { double radius = 1  double height = 4  uniform token axis = "X" }', 20 + 20 + 0, 2.0),
    ('def Cone "G" { double radius = 1  double height = 2 }', 10 + 20, 1.0),
    ('def Capsule "G" { double radius = 0.5  double height = 1 }', 20 + 7 * 20, 1.0),
    ('def Plane "G" { double width = 4  double length = 2 }', 2, 2.0),
])
def test_implicit_surfaces_are_tessellated_as_storm(tmp_path, prim, faces, extent):
    """Cube, Sphere, Cylinder, Cone, Capsule and Plane become meshes (GeomUtil's counts), with
    outward normals and their own displayColor."""
    s = load(tmp_path, prim.replace(" }", "  color3f[] primvars:displayColor = [(1, 0, 0)] }"))
    assert s.num_triangles == faces
    assert np.isclose(np.abs(s.positions).max(), extent)
    assert np.allclose(s.mat_diffuse[s.tri_material], (1, 0, 0))
    p = s.positions[s.triangles]
    g = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    live = np.linalg.norm(g, axis=1) > 1e-9
    centroid = p.mean(axis=1)
    n = s.normals[s.triangles].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", g[live], n[live]) > 0)          # winding agrees with normals
    if "Plane" not in prim:
        assert np.all(np.einsum("ij,ij->i", g[live], centroid[live]) > 0)   # and faces outward
    assert not s.warnings


def test_cylinder_axis_turns_the_shape(tmp_path):
    s = load(tmp_path, 'def Cylinder "G" { double radius = 1  double height = 4  uniform token axis = "X" }')
    assert np.allclose(np.abs(s.positions).max(axis=0), (2, 1, math.sin(math.radians(72))), atol=1e-6)


POINT_INSTANCER = """
def PointInstancer "Forest" {
    rel prototypes = [</Forest/Protos/Tree>, </Forest/Protos/Rock>]
    int[] protoIndices = [0, 1, 0, 0]
    point3f[] positions = [(0, 0, 0), (10, 0, 0), (20, 0, 0), (30, 0, 0)]
    float3[] scales = [(1, 1, 1), (1, 1, 1), (2, 2, 2), (1, 1, 1)]
    quath[] orientations = [(1, 0, 0, 0), (1, 0, 0, 0), (1, 0, 0, 0), (0.7071068, 0, 0, 0.7071068)]
    int64[] invisibleIds = [3]
    double3 xformOp:translate = (0, 5, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]
    def Scope "Protos" {
        def Xform "Tree" { def Cube "Trunk" { double size = 1 } }
        def Xform "Rock" { def Sphere "S" { double radius = 0.5 } }
    }
}
"""


def test_point_instancer_expands_prototypes_where_placed(tmp_path):
    """Each instance is its prototype, placed by positions, scales and orientations under the
    instancer's transform; invisibleIds hide one; prototypes are not drawn where authored."""
    s = load(tmp_path, POINT_INSTANCER)
    cube, sphere = 12, 180
    assert s.num_triangles == 2 * cube + sphere                  # trees 0 and 2, the rock; 3 hidden
    xs = s.positions[:, 0]
    assert np.isclose(xs.min(), -0.5) and np.isclose(xs.max(), 21)    # tree 2 doubled at x = 20
    assert np.allclose([s.positions[:, 1].min(), s.positions[:, 1].max()], [4, 6])
    assert not np.any((xs > 25))                                      # the invisible instance


def test_native_instances_share_one_flattening(tmp_path):
    body = 'def Xform "Proto" (instanceable = true) { def Sphere "S" { double radius = 1 } }\n' + "".join(
        f'def Xform "I{i}" (prepend references = </Proto>) {{ double3 xformOp:translate = ({3 * i}, 0, 0)  '
        f'uniform token[] xformOpOrder = ["xformOp:translate"] }}\n' for i in range(5))
    s = load(tmp_path, body)
    assert s.num_triangles == 6 * 180 and np.isclose(s.positions[:, 0].max(), 13)


def test_prototypes_outside_the_instancer_are_drawn_where_authored_too(tmp_path):
    """As Storm: a prototype beneath the instancer is drawn only as instances; one elsewhere
    is drawn where it is authored too; one under an `over` only as instances."""
    body = """
    def PointInstancer "PI" {
        rel prototypes = [</Elsewhere>, </Hidden/Proto>]
        int[] protoIndices = [0, 1]
        point3f[] positions = [(10, 0, 0), (20, 0, 0)]
    }
    def Xform "Elsewhere" { def Cube "C" { double size = 1 } }
    over "Hidden" { def Xform "Proto" { def Cube "C" { double size = 1 } } }
    """
    s = load(tmp_path, body)
    assert s.num_triangles == 3 * 12
    xs = sorted({round(float(x)) for x in s.positions[:, 0].reshape(-1, 8).mean(axis=1)})
    assert xs == [0, 10, 20]


def test_point_instancer_arrays_of_other_lengths(tmp_path):
    """positions longer than protoIndices: the first ones are used, with one warning (as Storm);
    fewer positions than instances: not drawn, with a warning."""
    body = POINT_INSTANCER.replace("quath[] orientations = [(1, 0, 0, 0), (1, 0, 0, 0), (1, 0, 0, 0), (0.7071068, 0, 0, 0.7071068)]",
                                   "quath[] orientations = []").replace(
        "point3f[] positions = [(0, 0, 0), (10, 0, 0), (20, 0, 0), (30, 0, 0)]",
        "point3f[] positions = [(0, 0, 0), (10, 0, 0), (20, 0, 0), (30, 0, 0), (40, 0, 0)]")
    s = load(tmp_path, body)
    assert s.num_triangles == 2 * 12 + 180 and "differ in length" in s.warnings[0] and len(s.warnings) <= 2
    s = load(tmp_path, body.replace("(30, 0, 0), (40, 0, 0)]", "]").replace("(20, 0, 0), ]", "]"))
    assert s.num_triangles == 0 and "fewer positions" in s.warnings[0]


def test_fallback_prim_types_draw_as_their_fallback(tmp_path):
    """A prim of a type this USD does not know, with fallbackPrimTypes naming a known one."""
    s = load(tmp_path, 'def MyFancySphere "S" { double radius = 2 }',
             header='fallbackPrimTypes = {\n token[] MyFancySphere = ["Sphere"]\n}')
    assert s.num_triangles == 180 and np.isclose(np.abs(s.positions).max(), 2)


def test_primvar_with_too_few_values_is_ignored_with_one_warning(tmp_path):
    """As Storm: a displayColor or normals whose count does not fit its interpolation is left
    out (default material, computed normals), with one line per kind."""
    s = load(tmp_path, quad('color3f[] primvars:displayColor = [(1, 0, 0), (0, 1, 0)] (interpolation = "vertex")\n'
                            'normal3f[] normals = [(0, 0, 1)] (interpolation = "vertex")'))
    assert s.num_triangles == 2 and np.allclose(s.mat_diffuse[s.tri_material], 0.8)
    assert np.allclose(s.normals, (0, 0, 1))
    assert len(s.warnings) == 1 and "2, first /Quad" in s.warnings[0]


def test_usd_warnings_become_one_line(tmp_path, capfd):
    """USD's own diagnostics while reading never reach the terminal: one line in the warnings."""
    s = load(tmp_path, POINT_INSTANCER.replace("float3[] scales = [(1, 1, 1), (1, 1, 1), (2, 2, 2), (1, 1, 1)]",
                                               "float3[] scales = [(1, 1, 1)]"))
    assert capfd.readouterr().err == ""
    assert sum("USD warnings" in w for w in s.warnings) <= 1


def test_authored_normals_on_a_subdivision_surface_are_ignored(tmp_path):
    """USD (and Storm): a subdivided surface defines its own normals; authored ones are ignored,
    with one warning (testUsdImagingGLNormals' Cube_CatmullConstantNormals)."""
    body = quad('normal3f[] normals = [(1, 0, 0)] (interpolation = "constant")')
    assert np.allclose(load(tmp_path, body).normals, (1, 0, 0))                     # scheme none: kept
    s = load(tmp_path, body.replace('uniform token subdivisionScheme = "none"', ""))
    assert np.allclose(s.normals, (0, 0, 1)) and len(s.warnings) == 1 and "subdivision" in s.warnings[0]


def test_purpose_passes_through_a_prim_that_is_not_imageable(tmp_path):
    """A typeless prim between a render-purpose Xform and a mesh keeps the mesh render."""
    body = 'def Xform "G" { uniform token purpose = "render"\ndef "Plain" {\n' + quad() + '}\n}'
    assert load(tmp_path, body).num_triangles == 0
    assert load(tmp_path, body, purposes=("render",)).num_triangles == 2
