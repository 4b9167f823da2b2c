"""What usdview shows (docs/spec.md §5): one-sided area lights, dome textures, MaterialX inside
USD, overlapping subsets, purposes computed per prim, the warnings for what is not drawn as
authored."""
import numpy as np
from PIL import Image

from clshade import usd
from clshade.opencl.renderer import Renderer

FLOOR = '''
def Mesh "Floor" {
    point3f[] points = [(-4, -4, 0), (4, -4, 0), (4, 4, 0), (-4, 4, 0)]
    normal3f[] normals = [(0, 0, 1), (0, 0, 1), (0, 0, 1), (0, 0, 1)] (interpolation = "vertex")
    int[] faceVertexCounts = [4]
    int[] faceVertexIndices = [0, 1, 2, 3]
    uniform token subdivisionScheme = "none"
}
def Camera "Cam" {
    double3 xformOp:translate = (0, 0, 10)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
'''


def write(tmp_path, body, header='upAxis = "Z"', name="s.usda"):
    """A layer of ``body``, whose one-line prims ('{ a  b }') are opened onto lines of their own."""
    p = tmp_path / name
    body = body.replace("{ ", "{\n").replace(" }", "\n}").replace(" {\n\n", " {\n")
    p.write_text(f"#usda 1.0\n(\n{header}\n)\n{body}")
    return str(p)


def test_a_rect_light_leaves_what_lies_behind_it_unlit(tmp_path):
    """A RectLight one unit above the floor, facing up (its -Z along +Z): the floor stays dark;
    turned to face down, it lights the floor."""
    up = write(tmp_path, FLOOR + 'def RectLight "L" {\n float inputs:intensity = 50\n double3 xformOp:translate = (0, 0, 1)\n'
               ' float xformOp:rotateX = 180\n uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateX"]\n}\n')
    down = write(tmp_path, FLOOR + 'def RectLight "L" {\n float inputs:intensity = 50\n double3 xformOp:translate = (0, 0, 1)\n'
                 ' uniform token[] xformOpOrder = ["xformOp:translate"]\n}\n', name="down.usda")
    r = Renderer()
    dark = r.render(usd.load(up, resolution=(64, 48))).image
    lit = r.render(usd.load(down, resolution=(64, 48))).image
    covered = dark[..., 3] == 255
    assert covered.mean() > 0.5 and dark[covered][:, :3].max() == 0
    assert lit[covered][:, :3].mean() > 50


def test_a_textured_dome_lights_by_normal(tmp_path):
    sky = np.zeros((16, 32, 3), np.uint8)
    sky[:8] = (255, 200, 100)
    Image.fromarray(sky).save(tmp_path / "sky.png")
    s = usd.load(write(tmp_path, FLOOR + 'def DomeLight "D" {\n asset inputs:texture:file = @./sky.png@\n}\n',
                       header='upAxis = "Y"'))
    assert len(s.domes) == 1 and s.num_lights == 0 and s.settings.global_ambient == (0, 0, 0)
    e = s.domes[0].coefficients[0]                                   # the mean, by channel
    assert e[0] > e[1] > e[2] > 0


INLINE_MTLX = '''
def Material "Base" {
    token outputs:mtlx:surface.connect = </Base/SS.outputs:surface>
    token outputs:surface.connect = </Base/Preview.outputs:surface>
    def Shader "SS" {
        uniform token info:id = "ND_standard_surface_surfaceshader"
        color3f inputs:base_color = (0.1, 0.2, 0.9)
        float inputs:base = 1
        float inputs:specular_roughness = 0.5
        token outputs:surface
    }
    def Shader "Preview" {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor = (0, 1, 0)
        token outputs:surface
    }
}
def Material "Red" (inherits = </Base>) {
    over "SS" {
        color3f inputs:base_color = (0.9, 0.1, 0.1)
    }
}
'''


def test_materialx_inside_usd_comes_first_with_its_inherits_and_overrides(tmp_path):
    body = INLINE_MTLX + '''
def Mesh "A" (prepend apiSchemas = ["MaterialBindingAPI"]) {
    rel material:binding = </Base>
    point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
}
def Mesh "B" (prepend apiSchemas = ["MaterialBindingAPI"]) {
    rel material:binding = </Red>
    point3f[] points = [(2, 0, 0), (3, 0, 0), (2, 1, 0)]
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
}
'''
    s = usd.load(write(tmp_path, body))
    a, b = (s.mat_diffuse[s.tri_material[k]] for k in (0, 1))
    assert np.allclose(a, (0.1, 0.2, 0.9)) and np.allclose(b, (0.9, 0.1, 0.1))      # not the preview's green
    assert s.mat_shininess[s.tri_material[0]] == 68


def test_overlapping_subsets_the_first_wins(tmp_path):
    body = '''
def Material "Cyan" { token outputs:surface.connect = </Cyan/S.outputs:surface>
  def Shader "S" { uniform token info:id = "UsdPreviewSurface"
    color3f inputs:diffuseColor = (0, 1, 1)
    token outputs:surface } }
def Material "Magenta" { token outputs:surface.connect = </Magenta/S.outputs:surface>
  def Shader "S" { uniform token info:id = "UsdPreviewSurface"
    color3f inputs:diffuseColor = (1, 0, 1)
    token outputs:surface } }
def Mesh "M" {
    point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
    def GeomSubset "First" (prepend apiSchemas = ["MaterialBindingAPI"]) {
        uniform token elementType = "face"
        uniform token familyName = "materialBind"
        int[] indices = [0]
        rel material:binding = </Cyan>
    }
    def GeomSubset "Second" (prepend apiSchemas = ["MaterialBindingAPI"]) {
        uniform token elementType = "face"
        uniform token familyName = "materialBind"
        int[] indices = [0]
        rel material:binding = </Magenta>
    }
}
'''
    s = usd.load(write(tmp_path, body))
    assert np.allclose(s.mat_diffuse[s.tri_material[0]], (0, 1, 1))


def test_a_prims_own_purpose_wins_over_its_parents(tmp_path):
    """UsdGeom's ComputePurpose: an authored purpose first; a default child under a render
    parent is drawn."""
    tri = ('point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n int[] faceVertexCounts = [3]\n'
           ' int[] faceVertexIndices = [0, 1, 2]')
    body = f'''
def Xform "R" {{
    uniform token purpose = "render"
    def Mesh "Inherits" {{ {tri} }}
    def Mesh "Own" {{
        uniform token purpose = "default"
        {tri}
    }}
}}
'''
    s = usd.load(write(tmp_path, body), camera_light="off")
    assert s.mesh_paths == ("/R/Own",)
    s = usd.load(write(tmp_path, body), purposes=("render",), camera_light="off")
    assert sorted(s.mesh_paths) == ["/R/Inherits", "/R/Own"]


def test_translucent_materials_are_blended_with_their_opacity(tmp_path):
    body = '''
def Material "Glass" { token outputs:surface.connect = </Glass/S.outputs:surface>
  def Shader "S" { uniform token info:id = "UsdPreviewSurface"
    float inputs:opacity = 0.3
    token outputs:surface } }
def Mesh "M" (prepend apiSchemas = ["MaterialBindingAPI"]) {
    rel material:binding = </Glass>
    point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
}
'''
    s = usd.load(write(tmp_path, body))
    assert np.allclose(s.opacity()[s.tri_material], 0.3) and s.translucent_triangles().all()
    assert not any("opacity" in w for w in s.warnings)
    threshold = body.replace("float inputs:opacity = 0.3", "float inputs:opacity = 0.3\n    float inputs:opacityThreshold = 0.1")
    s = usd.load(write(tmp_path, threshold))                  # a cut-out material is not blended
    assert not s.translucent_triangles().any()


def test_a_file_changed_on_disk_is_read_again_while_a_stage_still_holds_it(tmp_path):
    """A notebook edits a scene and renders it again while something (an old stage, a traceback)
    still holds the layer: the second load sees the new file, not USD's open copy."""
    from clshade.usd.reader import open_stage
    path = tmp_path / "edited.usda"
    mesh = ('def Mesh "Quad" {\n point3f[] points = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]\n'
            ' int[] faceVertexCounts = [4]\n int[] faceVertexIndices = [0, 1, 2, 3]\n}\n')
    path.write_text('#usda 1.0\ndef RenderSettings "R" {\n int2 resolution = (40, 30)\n}\n' + mesh)
    held, _ = open_stage(str(path))
    path.write_text('#usda 1.0\ndef RenderSettings "R" {\n int2 resolution = (48, 20)\n}\n' + mesh)
    scene = usd.load(str(path))
    assert (scene.settings.width, scene.settings.height) == (48, 20) and held
