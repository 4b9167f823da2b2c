"""SPEC section 5: materials and display colours (clshade/usd/materials.py)."""
import numpy as np
import pytest

from usd_scenes import load, quad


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


def test_input_connected_to_the_material_interface(tmp_path):
    """inputs:diffuseColor.connect = </M.inputs:baseColor>, as most exporters write it."""
    text = fix_binding("""
def Material "M" {
    color3f inputs:baseColor = (0.1, 0.2, 0.3)
    token outputs:surface.connect = </M/S.outputs:surface>
    def Shader "S" {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.connect = </M.inputs:baseColor>
        token outputs:surface
    }
}
""" + quad('rel material:binding = </M>\nprepend apiSchemas = ["MaterialBindingAPI"]'))
    s = load(tmp_path, text)
    assert np.allclose(s.mat_diffuse[0], (0.1, 0.2, 0.3))
