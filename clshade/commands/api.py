"""clshade from Python: the same options, scenes and images as the command line.

    import clshade
    image = clshade.render("scene.usda", resolution=(640, 480), shading="phong")   # (H, W, 4) uint8
    r = clshade.Renderer()                   # keeps the compiled programs for many renders
    frame = r.render("scene.usda", fog="exp2", time=12, camera="/Cam")
    frame.image, frame.color, frame.alpha, frame.depth, frame.normal, frame.prim_id
    frame.save("out.exr", aovs=("depth", "normal"))
    scene = clshade.load("scene.usda")        # SceneBuffers: flat numpy arrays

Every keyword is an option of ``clshade render`` (commands/options.py OPTIONS, by its Python
name: ``light_model="opengl"``, ``fog_table=32``, ``variants={"modelVariant": "Fancy"}``), parsed
by the same code, so the same option gives the same image. docs/api.md lists them.
"""

from __future__ import annotations

import io

import numpy as np

from ..scene import SceneBuffers
from .options import Options, apply_overrides, load_scene

LOADING = ("resolution", "camera", "time", "variants", "purposes", "camera_light", "image_width", "framing",
           "fallback_material", "session_layer", "mask", "render_settings")
_RENDERERS: dict = {}


def load(path, **options) -> SceneBuffers:
    """The USD scene at ``path`` as SceneBuffers, with the options applied."""
    return load_scene(str(path), Options.from_kwargs(**options))


class Frame:
    """One rendered image with what it was rendered from. ``image`` (H, W, 4) uint8 as the
    command line writes it; ``color`` the linear colours (H, W, 3) float32 before the display
    transform and quantisation; ``alpha`` (H, W) coverage; ``depth``, ``normal``, ``prim_id``
    the AOVs (``prim_paths[i]`` is prim i's path); ``timings`` what ``--timings`` writes."""

    def __init__(self, frame, scene: SceneBuffers, timings: dict):
        self._frame, self.scene, self.timings = frame, scene, timings

    image = property(lambda self: self._frame.image)
    color = property(lambda self: None if self._frame.color is None else self._frame.color[..., :3].astype(np.float32))
    alpha = property(lambda self: self._frame.image[..., 3].astype(np.float32) / 255)
    depth = property(lambda self: self._frame.depth)
    normal = property(lambda self: self._frame.normal)
    prim_id = property(lambda self: self._frame.prim_id)
    prim_paths = property(lambda self: self.scene.mesh_paths)
    shape = property(lambda self: self._frame.image.shape)

    def save(self, path: str, *, bits: int | None = None, aovs=()) -> list:
        """Write the image (and AOVs) as ``clshade render -o`` does; returns the files."""
        from .outputs import parse_aovs, write_frame
        return write_frame(str(path), self._frame, self.scene, bits=bits, aovs=parse_aovs(aovs))

    def _repr_png_(self) -> bytes:
        from PIL import Image
        out = io.BytesIO()
        Image.fromarray(self.image).save(out, format="PNG")
        return out.getvalue()

    def __repr__(self) -> str:
        h, w = self.image.shape[:2]
        return f"<clshade.Frame {w}x{h} of {self.scene.source}, frame {self.timings.get('frame_s', 0) * 1e3:.1f} ms>"


class Renderer:
    """An OpenCL device with its compiled programs, for many renders."""

    def __init__(self, device: str | None = None, lanes: int | None = None):
        from ..opencl.renderer import Renderer as DeviceRenderer
        self.device = DeviceRenderer(device, lanes=lanes)

    def render(self, scene, *, precision: str = "single", specialize: bool = True, repeat: int = 1,
               aovs: bool = True, **options) -> Frame:
        """Render a path or SceneBuffers with the options; ``aovs``: read the depth, normal and
        prim ids back too (one more small pass)."""
        import time
        t0 = time.perf_counter()
        scene = self.scene(scene, **options)
        load_s = time.perf_counter() - t0
        if precision not in ("single", "double"):
            raise ValueError(f"precision must be 'single' or 'double', got {precision!r}")
        frame = self.device.render(scene, precision=precision, specialize=bool(specialize), repeat=int(repeat),
                                   read_back=True, aovs=bool(aovs))
        from .outputs import timings_dict
        return Frame(frame, scene, timings_dict(scene, frame, self.device, load_s))

    def scene(self, scene, **options) -> SceneBuffers:
        """A path loaded with the options, or SceneBuffers with the options that override it."""
        if isinstance(scene, SceneBuffers):
            loading = sorted(k for k in options if k in LOADING and options[k] is not None)
            if loading:
                raise TypeError(f"{loading[0]} applies while a scene is loaded: pass its path, or clshade.load(path, "
                                f"{loading[0]}=...)")
            return apply_overrides(scene, Options.from_kwargs(**options))
        return load_scene(str(scene), Options.from_kwargs(**options))


def render(scene, *, device: str | None = None, **options) -> np.ndarray:
    """The (H, W, 4) uint8 image of a path or SceneBuffers, as ``clshade render`` writes it. The
    device's programs are kept for the next call."""
    renderer = _RENDERERS.get(device)
    if renderer is None:
        renderer = _RENDERERS[device] = Renderer(device)
    return renderer.render(scene, aovs=False, **options).image.copy()
