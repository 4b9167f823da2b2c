"""The pyvista preview, off-screen: screenshot, glyphs, the clshade image from the plotter's
camera against `clshade render` of that view written as USD, keys, vertex colours."""
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from clshade.reference import shading as reference

from clshade import usd
from clshade.commands.cli import main
from clshade.commands.preview import KEYS, Preview, light_glyphs
from clshade.scene import LightModel, LightType, ShadingMode

ROOT = Path(__file__).resolve().parents[2]
DEMOS = sorted((ROOT / "scenes_usd").glob("*.usda"))


@pytest.fixture(scope="module")
def multi_light():
    return usd.load(str(ROOT / "scenes_usd" / "multi_light.usda"), resolution=(160, 120))


@pytest.fixture
def preview(multi_light, renderer):
    p = Preview(multi_light, renderer, off_screen=True, window_size=(320, 120))
    yield p
    p.plotter.close()


def test_screenshot_has_the_requested_size_and_is_not_empty(tmp_path):
    out = tmp_path / "shot.png"
    assert main(["preview", str(ROOT / "scenes_usd" / "spotlight.usda"), "--screenshot", str(out),
                 "--window-size", "300x140"]) == 0
    img = np.asarray(Image.open(out))
    assert img.shape[:2] == (140, 300)
    assert len(np.unique(img.reshape(-1, img.shape[-1]), axis=0)) > 50   # shaded, not one colour
    assert img[:, :150].std() > 5 and img[:, 150:].std() > 5             # both panes drawn


def test_one_glyph_per_light_where_the_light_is(preview, multi_light):
    assert len(preview.glyph_actors) == multi_light.num_lights == 5
    for (mesh, _), k in zip(light_glyphs(multi_light), range(multi_light.num_lights)):
        typ = LightType(int(multi_light.light_type[k]))
        if typ == LightType.POINT:
            assert np.allclose(mesh.center, multi_light.light_position[k], atol=1e-3)
        elif typ == LightType.SPOT:
            # the cone's apex (farthest point against the spot axis) is the light
            d = multi_light.light_direction[k]
            apex = mesh.points[np.argmin(mesh.points @ d)]
            assert np.allclose(apex, multi_light.light_position[k], atol=1e-3)


def test_clshade_image_equals_render_of_the_view_written_as_usd(preview, tmp_path):
    preview.plotter.renderers[0].camera.azimuth = 35      # turn the view away from the scene camera
    preview.plotter.renderers[0].camera.elevation = 20
    preview.refresh()
    shown = preview.last_image
    view_file = tmp_path / "view.usda"
    preview.save_camera(str(view_file))
    out = tmp_path / "view.png"
    assert main(["render", str(view_file), "-o", str(out), "-q"]) == 0
    rendered = np.asarray(Image.open(out))
    assert rendered.shape == shown.shape
    assert np.array_equal(rendered, shown)
    assert (shown[..., :3] > 0).any()


def test_image_follows_the_view_when_the_camera_stops(preview):
    before = preview.last_image.copy()
    preview.plotter.renderers[0].camera.azimuth = -30
    preview.plotter.iren.interactor.InvokeEvent("EndInteractionEvent")
    assert not np.array_equal(preview.last_image, before)


def test_headlight_follows_the_view(renderer, tmp_path):
    src = tmp_path / "nolights.usda"
    src.write_text('#usda 1.0\ndef Mesh "Q" {\n point3f[] points = [(-1,-1,0),(1,-1,0),(1,1,0),(-1,1,0)]\n'
                   ' int[] faceVertexCounts = [4]\n int[] faceVertexIndices = [0,1,2,3]\n}\n')
    scene = usd.load(str(src), resolution=(64, 48))
    p = Preview(scene, renderer, off_screen=True, window_size=(128, 48))
    p.plotter.renderers[0].camera.azimuth = 40
    p.refresh()
    moved = p.current_scene()
    assert np.allclose(moved.light_position[0], moved.camera.eye)
    p.save_camera(str(tmp_path / "v.usda"))
    assert main(["render", str(tmp_path / "v.usda"), "-o", str(tmp_path / "v.png"), "-q"]) == 0
    assert np.array_equal(np.asarray(Image.open(tmp_path / "v.png")), p.last_image)
    p.plotter.close()


def test_keys_change_what_clshade_renders(preview):
    phong = preview.last_image.copy()
    preview.next_shading()                                   # scene's own -> flat
    assert preview.state.shading == ShadingMode.FLAT
    flat = preview.last_image.copy()
    assert not np.array_equal(flat, phong)
    preview.toggle_light_model()
    assert preview.current_scene().settings.light_model == LightModel.OPENGL
    preview.toggle_glyphs()
    assert not any(a.GetVisibility() for a in preview.glyph_actors)
    preview.back_to_scene_camera()
    preview.overview()


def test_help_lists_every_key():
    from clshade.commands.preview import HELP
    for key, _ in KEYS:
        assert f"{key}  " in HELP
    assert {k for k, _ in KEYS} >= {"m", "l", "g", "h", "k", "x"}


def test_vertex_colours_are_clshades_lighting(renderer, multi_light):
    colors = renderer.light_colors(multi_light, "vertices")
    s = multi_light
    m = s.vertex_material
    p, n = s.positions, s.normals.astype(np.float64)
    v = s.camera.eye - p
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    ref = reference.lighting(p, n / np.linalg.norm(n, axis=1, keepdims=True), v, s.mat_ambient[m],
                             s.mat_diffuse[m], s.mat_specular[m], s.mat_emissive[m], s.mat_shininess[m], s,
                             s.settings.light_model)
    assert np.abs(colors - np.clip(ref, 0, 1)).max() < 1e-5


@pytest.mark.parametrize("path", DEMOS, ids=lambda p: p.stem)
def test_every_demo_previews(path, tmp_path):
    out = tmp_path / "p.png"
    assert main(["preview", str(path), "--overview", "--screenshot", str(out), "--window-size", "240x90",
                 "--camera-from-preview", str(tmp_path / "v.usda")]) == 0
    assert Image.open(out).size == (240, 90)
    assert main(["render", str(tmp_path / "v.usda"), "-o", str(tmp_path / "r.png"), "-q"]) == 0


def test_scene_without_lights_previews_its_geometry_not_the_headlight(tmp_path):
    """Most published assets have no lights: the headlight sits at the eye and has no glyph
    (one there filled the whole 3D pane with white)."""
    scene = tmp_path / "nolights.usda"
    scene.write_text('#usda 1.0\ndef Sphere "S" {\n double radius = 1\n}\n')
    out = tmp_path / "shot.png"
    assert main(["preview", str(scene), "--screenshot", str(out), "--window-size", "300x140"]) == 0
    left = np.asarray(Image.open(out))[:, :150, :3].astype(int)
    assert (left.min(axis=2) > 240).mean() < 0.5                      # not a white pane
    assert left.std() > 5
    from clshade import usd
    from clshade.commands.preview import light_glyphs
    assert light_glyphs(usd.load(str(scene))) == []


def test_off_screen_preview_prints_only_clshades_lines(tmp_path):
    """VTK's "bad X server connection" and other log lines stay off the terminal."""
    import subprocess
    import sys
    out = tmp_path / "shot.png"
    r = subprocess.run([sys.executable, "-m", "clshade", "preview", str(ROOT / "scenes_usd" / "spotlight.usda"),
                        "--screenshot", str(out), "--window-size", "200x100"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "" and out.exists()


def test_translucent_meshes_preview_with_their_opacity(renderer):
    scene = usd.load(str(ROOT / "scenes_usd" / "glass.usda"), resolution=(96, 54))
    pv = Preview(scene, renderer, off_screen=True, window_size=(192, 54))
    try:
        alpha = pv.mesh.point_data["clshade"][:, 3]
        glass = scene.translucent_materials()[scene.vertex_material]
        assert np.all(alpha[glass] < 255) and np.all(alpha[~glass] == 255)
    finally:
        pv.plotter.close()
