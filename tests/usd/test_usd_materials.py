"""docs/spec.md §5: materials and display colours (clshade/usd/materials.py)."""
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
    # Storm's d *= 1 - metallic (metallic 0.5)
    assert np.allclose(s.mat_diffuse[m], (0.25, 0.125, 0.0625)) and np.allclose(s.mat_ambient[m], s.mat_diffuse[m])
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


PRIMVAR_MATERIAL = """
def Material "M" {
    token outputs:surface.connect = </M/S.outputs:surface>
    def Shader "S" {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.connect = </M/Reader.outputs:result>
        float inputs:metallic = %s
        token outputs:surface
    }
    def Shader "Reader" {
        uniform token info:id = "UsdPrimvarReader_float3"
        string inputs:varname = "%s"
        float3 inputs:fallback = (0.5, 0.5, 0.5)
        float3 outputs:result
    }
}
"""


def test_diffuse_from_a_primvar_reader_is_per_vertex(tmp_path):
    """diffuseColor fed by UsdPrimvarReader_float3 reads that primvar of each mesh (per vertex),
    scaled by (1 - metallic); a mesh without it gets the reader's fallback."""
    colours = 'color3f[] primvars:displayColor = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)] (interpolation = "vertex")'
    text = fix_binding(PRIMVAR_MATERIAL % (0.5, "displayColor") + quad(
        colours + '\nrel material:binding = </M>\nprepend apiSchemas = ["MaterialBindingAPI"]'))
    s = load(tmp_path, text)
    assert s.mat_vertex_color[s.tri_material[0]] == 1
    got = {tuple(np.round(c, 4)) for c in s.colors}
    assert got == {(0.5, 0, 0), (0, 0.5, 0), (0, 0, 0.5), (0.5, 0.5, 0.5)}
    assert not s.warnings
    s = load(tmp_path, fix_binding(PRIMVAR_MATERIAL % (0, "nothere") + quad(
        'rel material:binding = </M>\nprepend apiSchemas = ["MaterialBindingAPI"]')))
    assert np.allclose(s.colors, 0.5)


def _texture_material(path):
    return f"""
def Material "M" {{
    token outputs:surface.connect = </M/S.outputs:surface>
    def Shader "S" {{
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.connect = </M/Tex.outputs:rgb>
        token outputs:surface
    }}
    def Shader "Tex" {{
        uniform token info:id = "UsdUVTexture"
        asset inputs:file = @{path}@
        token inputs:sourceColorSpace = "raw"
        float3 outputs:rgb
    }}
}}
"""


def test_texture_read_from_inside_a_usdz_package(tmp_path):
    """A .usdz's textures come through USD's asset resolver, not the file system."""
    from PIL import Image
    from pxr import UsdUtils
    Image.new("RGB", (4, 4), (255, 0, 0)).save(tmp_path / "red.png")
    (tmp_path / "pkg.usda").write_text("#usda 1.0\n" + fix_binding(_texture_material("./red.png") + quad(
        'rel material:binding = </M>\nprepend apiSchemas = ["MaterialBindingAPI"]')))
    assert UsdUtils.CreateNewUsdzPackage(str(tmp_path / "pkg.usda"), str(tmp_path / "pkg.usdz"))
    (tmp_path / "red.png").unlink()                             # only the package holds it now
    from clshade import usd
    s = usd.load(str(tmp_path / "pkg.usdz"))
    assert np.allclose(s.mat_diffuse[s.tri_material[0]], (1, 0, 0), atol=1e-6)     # its mean
    assert s.textures.num_bindings == 1 and tuple(s.textures.texels[0]) == (255, 0, 0, 255)  # and its texels
    assert s.warnings == ()                       # its st is not connected: the constant (0, 0)


def test_unreadable_texture_falls_back_with_one_warning(tmp_path):
    (tmp_path / "fifo").mkdir()
    text = fix_binding(_texture_material("./fifo") + quad('rel material:binding = </M>\nprepend apiSchemas = ["MaterialBindingAPI"]'))
    s = load(tmp_path, text)
    assert np.allclose(s.mat_diffuse[0], 0.0)                     # UsdUVTexture's own fallback, (0, 0, 0, 1)
    assert len(s.warnings) == 1 and "regular files" in s.warnings[0]


def test_warnings_once_per_kind(tmp_path):
    """35 materials of one unsupported kind give one line with the count and the first prim."""
    mats = "".join(f'def Material "M{i}" {{ token outputs:surface.connect = </M{i}/S.outputs:surface>\n'
                   f'def Shader "S" {{ uniform token info:id = "ND_toon_surfaceshader"\n token outputs:surface }} }}\n'
                   for i in range(35))
    meshes = "".join(quad('rel material:binding = </M%d>' % i).replace('"Quad"', f'"Q{i}" (prepend apiSchemas = ["MaterialBindingAPI"])')
                     for i in range(35))
    s = load(tmp_path, mats + meshes)
    assert len(s.warnings) == 1
    assert "35, first /M0" in s.warnings[0]


MTLX = """<?xml version="1.0"?>
<materialx version="1.38">
  <nodegraph name="NG">
    <image name="tex" type="color3"><input name="file" type="filename" value="grey.png" colorspace="srgb_texture" /></image>
    <output name="base_color_output" type="color3" nodename="tex" />
  </nodegraph>
  <standard_surface name="Plain" type="surfaceshader">
    <input name="base_color" type="color3" value="0.5, 0.25, 1" />
    <input name="metalness" type="float" value="0.5" />
    <input name="specular_roughness" type="float" value="0.25" />
  </standard_surface>
  <surfacematerial name="M_Plain" type="material"><input name="surfaceshader" type="surfaceshader" nodename="Plain" /></surfacematerial>
  <standard_surface name="Textured" type="surfaceshader">
    <input name="base_color" type="color3" nodegraph="NG" output="base_color_output" />
  </standard_surface>
  <surfacematerial name="M_Textured" type="material"><input name="surfaceshader" type="surfaceshader" nodename="Textured" /></surfacematerial>
</materialx>
"""


def test_materialx_materials_that_usd_core_cannot_compose(tmp_path):
    """A Materials scope referencing a .mtlx (as the OpenChessSet does): the binding's target is
    traced to the document, read with the MaterialX library, and mapped as Storm's preview
    surface (base_color * base, (1 - metalness), roughness), an image as a texture (its mean the constant)."""
    from PIL import Image
    (tmp_path / "m.mtlx").write_text(MTLX)
    Image.new("RGB", (4, 4), (188, 188, 188)).save(tmp_path / "grey.png")          # sRGB 188 = linear 0.5
    body = """
    def Scope "Materials" (prepend references = @./m.mtlx@</MaterialX/Materials>) { }
    """ + quad('rel material:binding = </Materials/M_Plain>').replace(
        '"Quad"', '"Quad" (prepend apiSchemas = ["MaterialBindingAPI"])') + quad(
        'rel material:binding = </Materials/M_Textured>').replace('"Quad"', '"Quad2" (prepend apiSchemas = ["MaterialBindingAPI"])')
    s = load(tmp_path, body)
    plain, textured = s.mat_diffuse[s.tri_material[0]], s.mat_diffuse[s.tri_material[-1]]
    assert np.allclose(plain, np.array([0.5, 0.25, 1]) * 0.5)
    assert s.mat_shininess[s.tri_material[0]] == pytest.approx(0.75 * 120 + 8)
    assert np.allclose(textured, 0.5, atol=0.01)
    assert not any("composition" in w for w in s.warnings)
    from clshade.scene.textures import TextureSlot
    assert s.textures.mat_slots[s.tri_material[-1], TextureSlot.DIFFUSE] >= 0     # the image is sampled
    assert s.textures.mat_slots[s.tri_material[0]].max() < 0


def test_every_input_resolves_to_a_constant_primvar_or_texture_record(tmp_path):
    """The loader is ready for textures: a textured input is a TextureSource (file, channel,
    wraps, scale/bias, colour space, the st primvar reader, the UsdTransform2d), kept per
    material in SceneBuffers.material_inputs, with no pxr object in it."""
    from PIL import Image
    from clshade.usd.sources import PrimvarSource, TextureSource
    Image.new("RGB", (4, 4), (255, 255, 255)).save(tmp_path / "white.png")
    text = fix_binding("""
def Material "M" {
    string inputs:stName = "st"
    token outputs:surface.connect = </M/S.outputs:surface>
    def Shader "S" {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.connect = </M/Tex.outputs:rgb>
        float inputs:roughness.connect = </M/Tex.outputs:g>
        token outputs:surface
    }
    def Shader "Reader" {
        uniform token info:id = "UsdPrimvarReader_float2"
        string inputs:varname.connect = </M.inputs:stName>
        float2 outputs:result
    }
    def Shader "Xf" {
        uniform token info:id = "UsdTransform2d"
        float2 inputs:in.connect = </M/Reader.outputs:result>
        float2 inputs:scale = (2, 2)
        float inputs:rotation = 30
        float2 inputs:translation = (0.5, 0)
        float2 outputs:result
    }
    def Shader "Tex" {
        uniform token info:id = "UsdUVTexture"
        asset inputs:file = @./white.png@
        float2 inputs:st.connect = </M/Xf.outputs:result>
        token inputs:wrapS = "mirror"
        token inputs:wrapT = "clamp"
        float4 inputs:scale = (0.5, 0.5, 0.5, 1)
        token inputs:sourceColorSpace = "raw"
        float3 outputs:rgb
        float outputs:g
    }
}
""" + quad('rel material:binding = </M>\nprepend apiSchemas = ["MaterialBindingAPI"]'))
    s = load(tmp_path, text)
    m = s.tri_material[0]
    tex = s.material_inputs[m]["diffuseColor"]
    assert isinstance(tex, TextureSource) and tex.channel == "rgb" and tex.wrap == ("mirror", "clamp")
    assert tex.scale == (0.5, 0.5, 0.5, 1.0) and tex.color_space == "raw" and tex.resolved.endswith("white.png")
    assert tex.st == PrimvarSource("st", None, "/M/Reader") and tex.transform == ((2.0, 2.0), 30.0, (0.5, 0.0))
    assert s.material_inputs[m]["roughness"].channel == "g"
    assert np.allclose(s.mat_diffuse[m], 0.5)                     # the mean, scaled, until sampled
    from clshade.errors import SceneError
    with pytest.raises(SceneError) as e:
        load(tmp_path, text.replace('"mirror"', '"sideways"'))
    assert e.value.prim == "/M/Tex" and e.value.attribute == "inputs:wrapS"


def test_primvar_reader_without_fallback_gives_black(tmp_path):
    """A UsdPrimvarReader whose primvar the mesh lacks and that authors no fallback gives the
    node's own fallback, zero (Storm's testPreviewSurfaceFallbackPrimvar: a black quad)."""
    text = fix_binding((PRIMVAR_MATERIAL % (0, "misspelt")).replace("float3 inputs:fallback = (0.5, 0.5, 0.5)", "")
                       + quad('rel material:binding = </M>\nprepend apiSchemas = ["MaterialBindingAPI"]'))
    s = load(tmp_path, text)
    assert np.allclose(s.colors, 0)
