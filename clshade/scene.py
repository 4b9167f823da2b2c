"""SceneBuffers: the one boundary between USD and OpenCL.

Everything the renderer needs is a flat numpy array (or a plain scalar) in the frozen
dataclasses below; no ``pxr`` object ever crosses this boundary, so tests can build scenes
by hand (see ``make_scene``).

The integer enums mirror the ``#define`` values in ``kernels/defs.h``; ``tests/test_scene.py``
checks that they agree.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field

import numpy as np

from .textures import TextureFilter, Textures


class LightType(enum.IntEnum):
    DIRECTIONAL = 0
    POINT = 1
    SPOT = 2


class ShadingMode(enum.IntEnum):
    FLAT = 0
    GOURAUD = 1
    PHONG = 2


class LightModel(enum.IntEnum):
    LECTURE = 0
    OPENGL = 1


class FogMode(enum.IntEnum):
    NONE = 0
    LINEAR = 1
    EXP = 2
    EXP2 = 3


class FogDistance(enum.IntEnum):
    DEPTH = 0
    RADIAL = 1


class FogEvaluation(enum.IntEnum):
    PIXEL = 0
    VERTEX = 1


class Projection(enum.IntEnum):
    PERSPECTIVE = 0
    ORTHOGRAPHIC = 1


class CullStyle(enum.IntEnum):
    """Storm's cull styles (Python only: applied to the scene's triangles by ``with_cull_style``)."""
    BACK_UNLESS_DOUBLE_SIDED = 0
    NOTHING = 1
    BACK = 2
    FRONT = 3


def cull_style_from_name(name: str) -> CullStyle:
    """Storm's spelling: nothing | back | front | backUnlessDoubleSided."""
    by_name = {s.name.replace("_", "").lower(): s for s in CullStyle}
    key = name.replace("_", "").replace("-", "").lower()
    if key not in by_name:
        raise ValueError(f"{name!r} is not one of nothing, back, front, backUnlessDoubleSided")
    return by_name[key]


class Display(enum.IntEnum):
    """The display transform: none writes the equation's clamped value, srgb encodes it."""
    NONE = 0
    SRGB = 1


def enum_from_name(kind: type[enum.IntEnum], name: str) -> enum.IntEnum:
    """enum_from_name(FogMode, "exp2") -> FogMode.EXP2; ValueError on a bad name."""
    try:
        return kind[name.upper()]
    except KeyError:
        choices = ", ".join(m.name.lower() for m in kind)
        raise ValueError(f"{name!r} is not one of {choices}") from None


@dataclass(frozen=True)
class Camera:
    """A pinhole (or orthographic) camera in world space.

    ``rotation`` maps world directions to eye space (rows: right, up, backward; the camera looks
    along -Z of eye space, as in OpenGL). ``projection_matrix`` maps eye space to clip space
    (column-vector convention, OpenGL's clip volume -w <= x, y, z <= w).
    """

    eye: np.ndarray                      # (3,) float64, world position of the eye
    rotation: np.ndarray                 # (3, 3) float64, world -> eye rotation
    projection_matrix: np.ndarray        # (4, 4) float64, eye -> clip
    near: float
    far: float
    projection: Projection = Projection.PERSPECTIVE
    path: str = "<default camera>"

    @property
    def forward(self) -> np.ndarray:
        """World-space viewing direction (unit)."""
        return -self.rotation[2]

    def clip_matrix(self) -> np.ndarray:
        """(4, 4) float64: eye-relative world positions (column vectors) to clip space, the
        projection after the rotation. The kernels get it in float32 (transform.cl)."""
        rotate = np.eye(4)
        rotate[:3, :3] = self.rotation
        return self.projection_matrix @ rotate

    def world_to_clip(self, points: np.ndarray) -> np.ndarray:
        """(N, 4) clip-space positions of world points (N, 3), made eye-relative first."""
        rel = np.asarray(points, np.float64) - self.eye
        return np.c_[rel, np.ones(len(rel))] @ self.clip_matrix().T

    def max_visible_distance(self, radial: bool) -> float:
        """Largest eye distance inside the frustum: the far plane, or (radial) its farthest corner."""
        if not radial:
            return float(self.far)
        inv = np.linalg.inv(self.projection_matrix)
        corners = [inv @ np.array([x, y, 1.0, 1.0]) for x in (-1, 1) for y in (-1, 1)]
        return float(max(np.linalg.norm(c[:3] / c[3]) for c in corners))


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
    light_cull: bool = False     # skip a positional light where it adds under half a step (pack.py)


F32_MAX = float(np.finfo(np.float32).max)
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
    # --- textures (SPEC section 7) ------------------------------------------------------------
    uv: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.float32))  # (V, 2) float32 st, or (0, 2)
    textures: Textures | None = None   # images, mip chains and bindings; None: no textures
    # --- names, for messages and `clshade info` -------------------------------------------------
    source: str = "<memory>"
    mesh_paths: tuple = ()
    light_paths: tuple = ()
    material_names: tuple = ()
    material_inputs: tuple = ()  # per material {input: texture/primvar/node record} (usd/sources.py)
    warnings: tuple = ()         # what the loader skipped or approximated, one line each

    @property
    def num_vertices(self) -> int:
        return len(self.positions)

    @property
    def num_triangles(self) -> int:
        return len(self.triangles)

    @property
    def num_lights(self) -> int:
        return len(self.light_type)

    def light_counts(self) -> dict:
        return {t.name.lower(): int(np.sum(self.light_type == t)) for t in LightType}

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
        sits at the eye (SPEC section 5), moves with the camera."""
        scene = dataclasses.replace(self, camera=camera)
        if width is not None:
            scene = scene.with_settings(width=int(width), height=int(height))
        if HEADLIGHT in self.light_paths:
            k = self.light_paths.index(HEADLIGHT)
            pos, direction = self.light_position.copy(), self.light_direction.copy()
            pos[k], direction[k] = camera.eye, camera.forward
            scene = dataclasses.replace(scene, light_position=pos, light_direction=direction)
        return scene


# ------------------------------------------------------------------------------------------------
# Building scenes by hand (tests, generators)
# ------------------------------------------------------------------------------------------------

def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """World -> eye rotation for a camera at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    if np.linalg.norm(right) < 1e-12:  # looking along up: pick another up
        right = np.cross(np.array([0.0, 0.0, 1.0]) if abs(back[2]) < 0.9 else np.array([1.0, 0, 0]), back)
    right /= np.linalg.norm(right)
    true_up = np.cross(back, right)
    return np.stack([right, true_up, back])


def perspective_matrix(fovy_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL's gluPerspective."""
    f = 1.0 / np.tan(np.radians(fovy_deg) / 2.0)
    return np.array([
        [f / aspect, 0, 0, 0],
        [0, f, 0, 0],
        [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
        [0, 0, -1, 0],
    ], dtype=np.float64)


def make_camera(eye, target, up=(0, 1, 0), fovy=45.0, aspect=4 / 3, near=0.1, far=100.0) -> Camera:
    return Camera(eye=np.asarray(eye, dtype=np.float64), rotation=look_at(eye, target, up),
                  projection_matrix=perspective_matrix(fovy, aspect, near, far), near=near, far=far)


@dataclass(frozen=True)
class Light:
    """One light as the lecture defines it; made by the USD loader and by tests alike, packed
    into SceneBuffers by ``light_arrays``."""
    type: LightType
    position: tuple = (0.0, 0.0, 0.0)
    direction: tuple = (0.0, 0.0, -1.0)
    ambient: tuple = (0.0, 0.0, 0.0)
    diffuse: tuple = (1.0, 1.0, 1.0)
    specular: tuple = (1.0, 1.0, 1.0)
    attenuation: tuple = (1.0, 0.0, 0.0)
    spot_cutoff: float = 180.0
    spot_exponent: float = 0.0
    path: str = ""                # where it came from (a prim path), for messages and `info`


@dataclass(frozen=True)
class Material:
    """One material as the lecture defines it; defaults are OpenGL's. Made by the USD loader
    and by tests alike, packed into SceneBuffers by ``material_arrays``."""
    ambient: tuple = (0.2, 0.2, 0.2)
    diffuse: tuple = (0.8, 0.8, 0.8)
    specular: tuple = (0.0, 0.0, 0.0)
    emissive: tuple = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    vertex_color: bool = False    # ambient and diffuse come from the vertex colours
    name: str = ""                # where it came from (a material path), for `info`

    def values(self) -> tuple:
        """What makes two materials the same (the name aside)."""
        return (tuple(self.ambient), tuple(self.diffuse), tuple(self.specular), tuple(self.emissive),
                float(self.shininess), bool(self.vertex_color))


def _f32(values) -> np.ndarray:
    """float32, saturated: a finite value beyond float32's range becomes its largest, not Inf."""
    return np.clip(np.asarray(values, np.float64), -F32_MAX, F32_MAX).astype(np.float32)


def material_arrays(materials) -> dict:
    """The SceneBuffers fields mat_* of a list of Materials."""
    m = list(materials)
    rgb = lambda attr: _f32([getattr(x, attr) for x in m]).reshape(-1, 3)  # noqa: E731
    return dict(mat_ambient=rgb("ambient"), mat_diffuse=rgb("diffuse"), mat_specular=rgb("specular"),
                mat_emissive=rgb("emissive"), mat_shininess=_f32([x.shininess for x in m]),
                mat_vertex_color=np.array([x.vertex_color for x in m], np.uint8))


def light_arrays(lights) -> dict:
    """The SceneBuffers fields light_* of a list of Lights, in the order given (SceneBuffers
    wants directional, then point, then spot), directions made unit."""
    L = list(lights)

    def col(attr, dtype, cols=3):
        if not L:
            return np.zeros((0, cols) if cols else (0,), dtype)
        values = [getattr(x, attr) for x in L]
        return _f32(values) if dtype == np.float32 else np.array(values, dtype)
    direction = col("direction", np.float64)
    if L:
        norm = np.linalg.norm(direction, axis=1, keepdims=True)
        direction = np.where(norm > 0, direction / np.where(norm > 0, norm, 1), (0.0, 0.0, -1.0))
    return dict(light_type=np.array([int(x.type) for x in L], np.uint8), light_position=col("position", np.float64),
                light_direction=direction, light_ambient=col("ambient", np.float32),
                light_diffuse=col("diffuse", np.float32), light_specular=col("specular", np.float32),
                light_attenuation=col("attenuation", np.float32),
                light_spot_cutoff=col("spot_cutoff", np.float32, None),
                light_spot_exponent=col("spot_exponent", np.float32, None))
