"""SceneBuffers: the one boundary between USD and OpenCL.

Everything the renderer needs is a flat numpy array (or a plain scalar) in the frozen
dataclasses below; no ``pxr`` object ever crosses this boundary, so tests can build scenes
by hand (see ``make_scene``).

The enums are in enums.py, the camera in camera.py, lights and materials in model.py.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .camera import Camera
from .enums import (CullStyle, Display, FogDistance, FogEvaluation, FogMode, LightModel, LightType, ShadingMode,
                    Transparency)
from .model import Light, light_arrays
from .textures import TextureFilter, Textures


@dataclass(frozen=True)
class Fog:
    mode: FogMode = FogMode.NONE
    color: tuple = (0.5, 0.5, 0.5)
    start: float = 0.0
    end: float = 1.0
    density: float = 1.0
    distance: FogDistance = FogDistance.RADIAL
    evaluation: FogEvaluation = FogEvaluation.PIXEL
    table_size: int = 0          # 0 = exact evaluation; N >= 2 = table of N samples
    tolerance: float = 0.0       # > 0: pick the smallest table meeting it (see fogtables.py)
    fitted: bool = False         # parameters fitted to the scene's depths (fogtables.fitted_fog)
    authored: bool = False       # the scene authors fog parameters of its own


@dataclass(frozen=True)
class Settings:
    width: int = 640
    height: int = 480
    global_ambient: tuple = (0.2, 0.2, 0.2)
    light_model: LightModel = LightModel.LECTURE
    shading: ShadingMode = ShadingMode.PHONG
    background: tuple = (0.0, 0.0, 0.0)
    fog: Fog = field(default_factory=Fog)
    exposure: float = 0.0        # EV: i_tot is multiplied by 2^EV before the clamp
    display: Display = Display.NONE
    texture_filter: TextureFilter = TextureFilter.TRILINEAR
    light_cull: bool = False     # skip a positional light where it adds under half a step (lights.py)
    samples: int = 1             # coverage samples per pixel (samples.py: 1, 4, 8, 16)
    transparency: Transparency = Transparency.EXACT
    transparency_layers: int = 0  # with Transparency.LAYERS: the nearest this many translucent layers


MAX_LAYERS = 64                    # translucent layers composited per pixel at most; farther ones left out
MAX_SIDE = 16384                   # the largest image side, and
MAX_PIXELS = 8192 * 8192           # the most pixels (about 40 bytes each on the device)


def check_resolution(width: int, height: int) -> None:
    """ValueError unless 1 <= width, height <= MAX_SIDE and width * height <= MAX_PIXELS."""
    if width <= 0 or height <= 0:
        raise ValueError(f"must be positive, got {width}x{height}")
    if width > MAX_SIDE or height > MAX_SIDE or width * height > MAX_PIXELS:
        raise ValueError(f"{width}x{height} is larger than clshade renders (at most {MAX_SIDE} a side "
                         f"and {MAX_PIXELS:,} pixels, about {MAX_PIXELS * 40 >> 30} GB of frame buffers)")


HEADLIGHT = "<headlight>"          # light_paths entry of the headlight a scene without lights gets


@dataclass(frozen=True)
class SceneBuffers:
    """A flattened scene: indexed triangles, materials, lights, camera and settings.

    Vertices are split wherever a normal, colour or material differs, so every per-vertex
    quantity below is single-valued.
    """

    # --- geometry (V vertices, T triangles) -------------------------------------------------
    positions: np.ndarray        # (V, 3) float64, world space
    normals: np.ndarray          # (V, 3) float32, world space, not necessarily unit (zero allowed)
    colors: np.ndarray           # (V, 3) float32 per-vertex displayColor, or (0, 3) when unused
    vertex_material: np.ndarray  # (V,) int32, material of the vertex (for Gouraud lighting)
    triangles: np.ndarray        # (T, 3) int32, counter-clockwise = front
    tri_material: np.ndarray     # (T,) int32
    tri_shading: np.ndarray      # (T,) uint8, ShadingMode
    tri_double_sided: np.ndarray  # (T,) uint8, 1 = drawn from both sides
    # --- materials (M) ------------------------------------------------------------------------
    mat_ambient: np.ndarray      # (M, 3) float32
    mat_diffuse: np.ndarray      # (M, 3) float32
    mat_specular: np.ndarray     # (M, 3) float32
    mat_emissive: np.ndarray     # (M, 3) float32
    mat_shininess: np.ndarray    # (M,) float32
    mat_vertex_color: np.ndarray  # (M,) uint8, 1 = ambient and diffuse come from ``colors``
    # --- lights (L), ordered directional, point, spot -----------------------------------------
    light_type: np.ndarray       # (L,) uint8, LightType
    light_position: np.ndarray   # (L, 3) float64, world
    light_direction: np.ndarray  # (L, 3) float64, world, unit: where the light shines
    light_ambient: np.ndarray    # (L, 3) float32
    light_diffuse: np.ndarray    # (L, 3) float32
    light_specular: np.ndarray   # (L, 3) float32
    light_attenuation: np.ndarray  # (L, 3) float32: constant, linear, quadratic
    light_spot_cutoff: np.ndarray  # (L,) float32, degrees
    light_spot_exponent: np.ndarray  # (L,) float32
    # --- view and settings --------------------------------------------------------------------
    camera: Camera
    settings: Settings = field(default_factory=Settings)
    # --- textures (docs/spec.md §7) ------------------------------------------------------------
    uv: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.float32))  # (V, 2) float32 st, or (0, 2)
    textures: Textures | None = None   # images, mip chains and bindings; None: no textures
    # --- transparency (docs/spec.md §8) ----------------------------------------------------------
    mat_opacity: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))  # (M,) float32 alpha, or (0,): all 1
    # --- names, for messages and `clshade info` -------------------------------------------------
    source: str = "<memory>"
    mesh_paths: tuple = ()
    light_paths: tuple = ()
    material_names: tuple = ()
    material_inputs: tuple = ()  # per material {input: texture/primvar/node record} (usd/sources.py)
    warnings: tuple = ()         # what the loader skipped or approximated, one line each
    tri_prim: np.ndarray | None = None   # (T,) int32: each triangle's prim, an index into mesh_paths
    domes: tuple = ()            # textured dome lights (dome.DomeMap): diffuse light by normal
    inputs: tuple = ()           # real paths of the files it was read from: layers and images
    load_seconds: tuple = ()     # (part, seconds) of the loader's own costs (clshade info --timings)

    @property
    def num_vertices(self) -> int:
        return len(self.positions)

    @property
    def num_triangles(self) -> int:
        return len(self.triangles)

    @property
    def num_lights(self) -> int:
        return len(self.light_type)

    def prim_of_triangles(self) -> np.ndarray:
        """(T,) int32: each triangle's prim (an index into ``mesh_paths``; 0 where none is known)."""
        if self.tri_prim is not None and len(self.tri_prim) == self.num_triangles:
            return np.ascontiguousarray(self.tri_prim, np.int32)
        return np.zeros(self.num_triangles, np.int32)

    def opacity(self) -> np.ndarray:
        """(M,) float32: each material's opacity (1 where the scene gives none)."""
        if len(self.mat_opacity) == len(self.mat_diffuse):
            return self.mat_opacity
        return np.ones(len(self.mat_diffuse), np.float32)

    def translucent_materials(self) -> np.ndarray:
        """(M,) bool: the materials drawn blended: an opacity below 1, or one a texture feeds
        without an opacityThreshold."""
        out = self.opacity() < 1
        if self.textures is not None and len(self.uv):
            blended = self.textures.blended_materials()
            if len(blended) == len(out):
                out |= blended
        return out

    def translucent_triangles(self) -> np.ndarray:
        """(T,) bool: the triangles drawn blended (translucent_materials)."""
        if self.num_triangles == 0:
            return np.zeros(0, bool)
        return self.translucent_materials()[self.tri_material]

    def light_counts(self) -> tuple:
        """The number of lights of each LightType, indexed by it (the lights are stored so)."""
        return tuple(int(np.sum(self.light_type == t)) for t in LightType)

    def light_counts_by_name(self) -> dict:
        return {t.name.lower(): n for t, n in zip(LightType, self.light_counts())}

    def with_settings(self, **changes) -> "SceneBuffers":
        return dataclasses.replace(self, settings=dataclasses.replace(self.settings, **changes))

    def with_fog(self, **changes) -> "SceneBuffers":
        return self.with_settings(fog=dataclasses.replace(self.settings.fog, **changes))

    def with_shading(self, mode: ShadingMode) -> "SceneBuffers":
        """Every mesh in one shading mode (and the settings' default with it)."""
        scene = dataclasses.replace(self, tri_shading=np.full(self.num_triangles, int(mode), np.uint8))
        return scene.with_settings(shading=ShadingMode(mode))

    def with_cull_style(self, style: CullStyle) -> "SceneBuffers":
        """Faces culled as Storm's cull style says: ``nothing`` draws every face (a back face lit
        like a double-sided one), ``back`` culls back faces even of double-sided meshes, ``front``
        turns each triangle over with its normals, so that the back-face cull removes the front."""
        if CullStyle(style) == CullStyle.BACK_UNLESS_DOUBLE_SIDED:
            return self
        if style == CullStyle.NOTHING:
            return dataclasses.replace(self, tri_double_sided=np.ones(self.num_triangles, np.uint8))
        single = np.zeros(self.num_triangles, np.uint8)
        if style == CullStyle.BACK:
            return dataclasses.replace(self, tri_double_sided=single)
        return dataclasses.replace(self, tri_double_sided=single, triangles=self.triangles[:, [0, 2, 1]].copy(),
                                   normals=(-self.normals).astype(np.float32))

    def lights(self) -> list:
        """The scene's lights as Light objects (the inverse of ``with_lights``)."""
        return [Light(LightType(int(self.light_type[k])), position=tuple(self.light_position[k]),
                      direction=tuple(self.light_direction[k]), ambient=tuple(self.light_ambient[k]),
                      diffuse=tuple(self.light_diffuse[k]), specular=tuple(self.light_specular[k]),
                      attenuation=tuple(self.light_attenuation[k]), spot_cutoff=float(self.light_spot_cutoff[k]),
                      spot_exponent=float(self.light_spot_exponent[k]), path=self.light_paths[k])
                for k in range(self.num_lights)]

    def with_lights(self, lights) -> "SceneBuffers":
        """The scene lit by ``lights`` instead (sorted by type, packed by ``light_arrays``)."""
        lights = sorted(lights, key=lambda light: int(light.type))
        return dataclasses.replace(self, **light_arrays(lights),
                                   light_paths=tuple(x.path or f"/light{i}" for i, x in enumerate(lights)))

    def with_camera(self, camera: Camera, width: int | None = None, height: int | None = None) -> "SceneBuffers":
        """The scene seen from ``camera`` (at another image size if given). The headlight, which
        sits at the eye (docs/spec.md §5), moves with the camera."""
        scene = dataclasses.replace(self, camera=camera)
        if width is not None:
            scene = scene.with_settings(width=int(width), height=int(height))
        if HEADLIGHT in self.light_paths:
            k = self.light_paths.index(HEADLIGHT)
            pos, direction = self.light_position.copy(), self.light_direction.copy()
            pos[k], direction[k] = camera.eye, camera.forward
            scene = dataclasses.replace(scene, light_position=pos, light_direction=direction)
        return scene
