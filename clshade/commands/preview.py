"""clshade preview: the scene in a pyvista window, coloured by clshade's own lighting.

    preview = Preview(scene, renderer, off_screen=True)
    preview.screenshot("preview.png")

pyvista is imported when a preview is made, not with this module (the CLI reads HELP).

Left: the meshes in 3D, coloured per vertex (per face for flat shading) by clshade's lighting
kernels, not by VTK's lights; a glyph per light and the scene camera's frustum. Right: clshade's
rendered image from the left view's camera, rendered again whenever the camera stops moving.
The left view's camera becomes a clshade Camera through a USD camera (``preview_usd.view_camera``), so
the image on the right is the one ``clshade render`` gives from the view written with
``--camera-from-preview``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING

import numpy as np

from ..usd import preview_layer as preview_usd
from ..output import save_image
from ..opencl.renderer import Renderer
from ..scene import HEADLIGHT, FogMode, LightModel, LightType, Projection, SceneBuffers, ShadingMode

KEYS = (
    ("m", "shading: the scene's own, flat, gouraud, phong"),
    ("l", "light model: lecture / opengl"),
    ("g", "fog on / off"),
    ("h", "light glyphs and camera frustum on / off"),
    ("c", "back to the scene camera"),
    ("o", "overview: the scene, its lights and the scene camera from above and behind"),
    ("k", "save a screenshot (clshade_preview_N.png)"),
    ("x", "write the view as a USD camera (--camera-from-preview, else clshade_view.usda)"),
    ("i", "this help on / off"),
    ("q", "quit"),
)
HELP = "\n".join(f"{k}  {text}" for k, text in KEYS)
if TYPE_CHECKING:
    import pyvista as pv

SHADINGS = (None, ShadingMode.FLAT, ShadingMode.GOURAUD, ShadingMode.PHONG)


def _rgb(colors: np.ndarray, opacity: np.ndarray | None = None) -> np.ndarray:
    """8-bit colours, with an alpha column where ``opacity`` (per row) is given."""
    out = (np.clip(colors, 0, 1) * 255 + 0.5).astype(np.uint8)
    if opacity is None:
        return out
    return np.concatenate([out, (np.clip(opacity, 0, 1) * 255 + 0.5).astype(np.uint8)[:, None]], axis=1)


def _glyph_color(c) -> tuple:
    """A light's diffuse hue at full brightness (dim lights stay visible; intensities may exceed 1)."""
    c = np.clip(np.asarray(c, np.float64), 0, None)
    top = float(c.max())
    return tuple(c / top) if top > 0 else (0.3, 0.3, 0.3)


def _bounds(scene: SceneBuffers):
    if scene.num_vertices:
        lo, hi = scene.positions.min(axis=0), scene.positions.max(axis=0)
    else:
        lo, hi = scene.camera.eye - 1, scene.camera.eye + 1
    return lo, hi


def _box_corners(scene: SceneBuffers) -> np.ndarray:
    """(8, 3): the corners of the scene's bounding box."""
    lo, hi = _bounds(scene)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _quiet_vtk():
    """VTK's own log lines ("bad X server connection" on every off-screen render) stay off the
    terminal: only clshade's lines reach it."""
    try:
        from vtkmodules.vtkCommonCore import vtkLogger, vtkObject
        vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
        vtkObject.GlobalWarningDisplayOff()
    except ImportError:                      # an older VTK without the logger: nothing to silence
        pass


def light_glyphs(scene: SceneBuffers) -> list:
    """One (mesh, colour) per light: point lights as spheres, spot lights as cones opening at
    their cutoff (drawn at most 80 degrees wide), directional lights as arrows along the light.
    The headlight has none: it sits at the eye (a glyph there would fill the view), and the
    camera's frustum shows where it is."""
    import pyvista as pv
    lo, hi = _bounds(scene)
    size = max(float(np.linalg.norm(hi - lo)), 1e-6)
    center = (lo + hi) / 2
    r = 0.02 * size
    glyphs = []
    for k in range(scene.num_lights):
        if scene.light_paths[k] == HEADLIGHT:
            continue
        typ = LightType(int(scene.light_type[k]))
        pos, d = scene.light_position[k], np.asarray(scene.light_direction[k], np.float64)
        color = _glyph_color(scene.light_diffuse[k])
        cutoff = float(scene.light_spot_cutoff[k])
        if typ == LightType.DIRECTIONAL:
            start = center - d * 0.6 * size
            mesh = pv.Arrow(start=start, direction=d, scale=0.3 * size)
        elif typ == LightType.SPOT and cutoff < 180:
            h = 3 * r
            angle = min(max(cutoff, 0.5), 80.0)
            # the cone's apex sits at the light and it opens along the spot axis
            mesh = pv.Cone(center=pos + d * h / 2, direction=-d, height=h,
                           radius=h * math.tan(math.radians(angle)), resolution=24)
        else:
            mesh = pv.Sphere(radius=r, center=pos)
        glyphs.append((mesh, color))
    return glyphs


def camera_frustum(scene: SceneBuffers) -> "pv.PolyData":
    """The scene camera's frustum as lines; the far plane is drawn no farther than the scene."""
    import pyvista as pv
    cam = scene.camera
    reach = float(np.max((_box_corners(scene) - cam.eye) @ cam.forward))
    far = min(cam.far, max(reach, cam.near * 2))
    inv = np.linalg.inv(cam.projection_matrix)
    pts = []
    for depth in (cam.near, far):
        for x, y in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            ray = inv @ np.array([x, y, -1.0, 1.0])
            ray = ray[:3] / ray[3]                    # on the near plane, eye space
            if cam.projection == Projection.PERSPECTIVE:
                ray = ray * (depth / -ray[2])
            else:
                ray = np.array([ray[0], ray[1], -depth])
            pts.append(cam.eye + cam.rotation.T @ ray)
    pts.append(cam.eye)
    lines = []
    for ring in (0, 4):
        for i in range(4):
            lines += [2, ring + i, ring + (i + 1) % 4]
    for i in range(4):
        lines += [2, i, 4 + i, 2, 8, i]
    return pv.PolyData(np.array(pts), lines=np.array(lines))


def scene_mesh(scene: SceneBuffers) -> "pv.PolyData":
    import pyvista as pv
    faces = np.hstack([np.full((scene.num_triangles, 1), 3, np.int64), scene.triangles]).ravel()
    return pv.PolyData(np.asarray(scene.positions, np.float64), faces=faces)


@dataclasses.dataclass
class State:
    shading: ShadingMode | None = None      # None = as the scene says, per mesh
    light_model: LightModel | None = None   # None = the scene's
    fog: bool = True
    glyphs: bool = True
    help: bool = True


class Preview:
    """The plotter, its two panes and the clshade state behind them."""

    def __init__(self, scene: SceneBuffers, renderer: Renderer | None = None, *, off_screen=False,
                 window_size=None, camera_out: str | None = None, overview: bool = False):
        import pyvista as pv
        if off_screen:
            _quiet_vtk()
        self.scene = scene
        self.renderer = renderer or Renderer()
        self.state = State()
        self.camera_out = camera_out
        self.shots = 0
        s = scene.settings
        if window_size is None:
            h = 540
            window_size = (2 * max(64, round(h * s.width / s.height)), h)
        self.plotter = pv.Plotter(shape=(1, 2), window_size=list(window_size), off_screen=off_screen,
                                  border=False, title=f"clshade preview: {scene.source}")
        self.box = _box_corners(scene)

        p = self.plotter
        p.subplot(0, 0)
        p.set_background("#202020")
        self.mesh = scene_mesh(scene) if scene.num_triangles else None
        self.mesh_actor = None
        self.glyph_actors = [p.add_mesh(m, color=c, lighting=False, name=f"light{k}")
                             for k, (m, c) in enumerate(light_glyphs(scene))]
        self.frustum_actor = p.add_mesh(camera_frustum(scene), color="white", line_width=1.5,
                                        lighting=False, name="frustum")
        self.help_actor = p.add_text(HELP, position="upper_left", font_size=8, color="white", name="help")
        self.set_overview_camera() if overview else self.set_scene_camera()

        p.subplot(0, 1)
        p.set_background("black")
        p.renderer.SetInteractive(False)
        self.image = None
        self.status_actor = None

        for key, fn in (("m", self.next_shading), ("l", self.toggle_light_model), ("g", self.toggle_fog),
                        ("h", self.toggle_glyphs), ("c", self.back_to_scene_camera), ("o", self.overview), ("k", self.save_shot),
                        ("x", self.save_camera), ("i", self.toggle_help)):
            p.add_key_event(key, fn)
        # re-render when the camera stops moving (the end of a drag, a zoom, a fly-to)
        p.iren.add_observer("EndInteractionEvent", lambda *_: self.refresh())
        self.refresh()

    # --- cameras ------------------------------------------------------------------------------
    def set_scene_camera(self):
        """Put the 3D view where the scene camera is."""
        cam = self.scene.camera
        pc = self.plotter.renderers[0].camera
        center = self.box.mean(axis=0)
        depth = max(float((center - cam.eye) @ cam.forward), cam.near * 10)
        pc.position = tuple(cam.eye)
        pc.focal_point = tuple(cam.eye + cam.forward * depth)
        pc.up = tuple(cam.rotation[1])
        P = cam.projection_matrix
        if cam.projection == Projection.ORTHOGRAPHIC:
            pc.enable_parallel_projection()
            pc.parallel_scale = 1.0 / P[1, 1]
        else:
            pc.disable_parallel_projection()
            pc.view_angle = math.degrees(2 * math.atan(1.0 / P[1, 1]))

    def set_overview_camera(self):
        """Frame the scene, its positional lights and the scene camera, from above and behind
        the scene camera, so that the glyphs and the frustum are in sight."""
        cam = self.scene.camera
        positional = self.scene.light_type != LightType.DIRECTIONAL
        pts = np.vstack([self.box, self.scene.light_position[positional], cam.eye[None]])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        center = (lo + hi) / 2
        radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
        up = cam.rotation[1]
        direction = -cam.forward + 0.8 * up + 0.5 * cam.rotation[0]
        direction /= np.linalg.norm(direction)
        pc = self.plotter.renderers[0].camera
        pc.disable_parallel_projection()
        pc.view_angle = 40.0
        pc.position = tuple(center + direction * radius / math.sin(math.radians(20)))
        pc.focal_point = tuple(center)
        pc.up = tuple(up)

    def view(self) -> preview_usd.View:
        """The 3D view's camera, with a clipping range that holds the whole scene."""
        p = self.plotter
        pc = p.renderers[0].camera
        w, h = self.image_size()
        eye = np.array(pc.position, np.float64)
        forward = np.array(pc.focal_point, np.float64) - eye
        forward /= np.linalg.norm(forward)
        up = np.array(pc.up, np.float64)
        right = np.cross(forward, up)
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        rotation = np.stack([right, up, -forward])
        depths = (self.box - eye) @ forward
        far = max(float(depths.max()) * 1.05, 1e-6)
        near = max(float(depths.min()) * 0.95, far * 1e-5)
        ortho = bool(pc.parallel_projection)
        return preview_usd.View(eye=tuple(eye), rotation=tuple(map(tuple, rotation)), fovy=float(pc.view_angle),
                        near=near, far=far, width=w, height=h,
                        half_height=float(pc.parallel_scale) if ortho else 0.0)

    def image_size(self) -> tuple:
        """The right pane's size in pixels (the same as the left's)."""
        ww, wh = self.plotter.window_size
        return max(1, ww // 2), max(1, wh)

    # --- what clshade renders -----------------------------------------------------------------
    def current_scene(self, view: preview_usd.View | None = None) -> SceneBuffers:
        """The scene from the 3D view's camera, with the keys' shading, light model and fog."""
        view = view or self.view()
        scene = self.scene.with_camera(preview_usd.view_camera(view), view.width, view.height)
        st = self.state
        if st.shading is not None:
            scene = scene.with_shading(st.shading)
        if st.light_model is not None:
            scene = scene.with_settings(light_model=st.light_model)
        if not st.fog:
            scene = scene.with_fog(mode=FogMode.NONE)
        return scene

    def refresh(self):
        """Recolour the meshes and render clshade's image from the current view."""
        view = self.view()
        scene = self.current_scene(view)
        p = self.plotter
        if self.mesh is not None:
            flat_only = self.state.shading == ShadingMode.FLAT
            colors = self.renderer.light_colors(scene, "faces" if flat_only else "vertices")
            # translucent materials shown with their opacity (VTK blends them after the opaque ones)
            mat = scene.tri_material if flat_only else scene.vertex_material
            alpha = scene.opacity()[mat] if scene.translucent_materials().any() else None
            p.subplot(0, 0)
            self.mesh.clear_data()
            if flat_only:
                self.mesh.cell_data["clshade"] = _rgb(colors, alpha)
            else:
                self.mesh.point_data["clshade"] = _rgb(colors, alpha)
            self.mesh_actor = p.add_mesh(self.mesh, scalars="clshade", rgb=True,     # (RGBA where translucent)
                                         lighting=False, name="scene", reset_camera=False,
                                         preference="cell" if flat_only else "point")
        t = time.perf_counter()
        frame = self.renderer.render(scene)
        self.last_image = frame.image
        self._show_image(frame.image)
        st, s = self.state, scene.settings
        shading = st.shading.name.lower() if st.shading is not None else "scene shading"
        fog = s.fog.mode.name.lower() if s.fog.mode != FogMode.NONE else "no fog"
        p.subplot(0, 1)
        self.status_actor = p.add_text(
            f"clshade: {shading}, {s.light_model.name.lower()}, {fog}; frame {frame.frame_s * 1e3:.0f} ms "
            f"(+{time.perf_counter() - t - frame.frame_s:.2f} s)", position="lower_left", font_size=8,
            color="white", name="status")
        p.render()

    def _show_image(self, image: np.ndarray):
        import pyvista as pv
        h, w = image.shape[:2]
        p = self.plotter
        p.subplot(0, 1)
        rgb = np.ascontiguousarray(image[::-1, :, :3]).reshape(-1, 3)   # VTK's rows run bottom up
        if self.image is None or self.image.dimensions[:2] != (w, h):
            self.image = pv.ImageData(dimensions=(w, h, 1))
            self.image.point_data["rgb"] = rgb
            p.add_mesh(self.image, scalars="rgb", rgb=True, lighting=False, name="clshade_image",
                       show_scalar_bar=False)
            p.view_xy()
            p.enable_parallel_projection()
            pc = p.renderer.camera
            pc.focal_point = ((w - 1) / 2, (h - 1) / 2, 0)
            pc.position = ((w - 1) / 2, (h - 1) / 2, 10 * max(w, h))
            pc.up = (0, 1, 0)
            pc.parallel_scale = h / 2
        else:
            self.image.point_data["rgb"][:] = rgb
            self.image.Modified()

    # --- keys ---------------------------------------------------------------------------------
    def next_shading(self):
        i = SHADINGS.index(self.state.shading)
        self.state.shading = SHADINGS[(i + 1) % len(SHADINGS)]
        self.refresh()

    def toggle_light_model(self):
        current = self.state.light_model or self.scene.settings.light_model
        self.state.light_model = LightModel.OPENGL if current == LightModel.LECTURE else LightModel.LECTURE
        self.refresh()

    def toggle_fog(self):
        self.state.fog = not self.state.fog
        self.refresh()

    def toggle_glyphs(self):
        self.state.glyphs = not self.state.glyphs
        for actor in (*self.glyph_actors, self.frustum_actor):
            actor.SetVisibility(self.state.glyphs)
        self.plotter.render()

    def toggle_help(self):
        self.state.help = not self.state.help
        self.help_actor.SetVisibility(self.state.help)
        self.plotter.render()

    def back_to_scene_camera(self):
        self.set_scene_camera()
        self.refresh()

    def overview(self):
        self.set_overview_camera()
        self.refresh()

    def save_shot(self, path: str | None = None) -> str:
        if path is None:
            self.shots += 1
            path = f"clshade_preview_{self.shots}.png"
        self.screenshot(path)
        print(f"clshade preview: wrote {path}")
        return path

    def save_camera(self, path: str | None = None) -> str:
        path = path or self.camera_out or "clshade_view.usda"
        preview_usd.write_view(path, self.scene.source, self.view())
        print(f"clshade preview: wrote {path}: clshade render {path} -o view.png")
        return path

    # --- output -------------------------------------------------------------------------------
    def screenshot(self, path: str):
        self.plotter.render()
        save_image(path, self.plotter.screenshot(None, return_img=True))

    def show(self):
        """Open the window; with ``camera_out`` the last view is written as the window closes."""
        before_close = (lambda _plotter: self.save_camera()) if self.camera_out else None
        self.plotter.show(before_close_callback=before_close)
