"""The records the host packs for the kernels (layouts in layout.py, mirroring cl/defs.h):
float64 values from the scene, saturated to the kernels' precision."""

from __future__ import annotations

import numpy as np

from ..scene import dome, fogtables
from .layout import FogRecord, FrameParams, LightBounds, LightRecord, MaterialRecord
from ..scene import LightModel, LightType, Projection, SceneBuffers
from ..scene.lights import exposure_scale, light_ranges
from ..scene.rows import row_lengths


def saturate(a: np.ndarray, real) -> np.ndarray:
    """float64 records in the kernels' precision, finite values beyond its range saturated to
    its largest (docs/spec.md §1: a finite input never becomes Inf)."""
    a = np.asarray(a)
    if a.dtype.kind == "f" and a.dtype.itemsize <= np.dtype(real).itemsize:
        return a.astype(real)                 # every value fits already
    big = float(np.finfo(real).max)
    return np.clip(a, -big, big).astype(real)


def normal_exponent(e: np.ndarray, real) -> np.ndarray:
    """Exponents (shininess, spot exponents) with a positive value under the smallest normal
    number raised to it: the colour stages flush denormals to zero (docs/NOTES.md), and an
    exponent is not a term that adds nothing when flushed, it turns 0^e = 0 into 0^0 = 1. Every
    power of a positive base is 1 at either exponent, as it is at the value given."""
    tiny = float(np.finfo(real).tiny)
    return np.where((e > 0) & (e < tiny), tiny, e)


def pack_materials(scene: SceneBuffers, real) -> np.ndarray:
    """Materials as MaterialRecord rows."""
    R = MaterialRecord
    m = np.zeros((len(scene.mat_diffuse), R.STRIDE), np.float64)
    m[:, R.AMBIENT:R.AMBIENT + 3] = scene.mat_ambient
    m[:, R.DIFFUSE:R.DIFFUSE + 3] = scene.mat_diffuse
    m[:, R.SPECULAR:R.SPECULAR + 3] = scene.mat_specular
    m[:, R.EMISSIVE:R.EMISSIVE + 3] = scene.mat_emissive
    m[:, R.SHININESS] = normal_exponent(scene.mat_shininess, real)
    m[:, R.VERTEX_COLOR] = scene.mat_vertex_color
    m[:, R.OPACITY] = scene.opacity()
    return saturate(m, real)


def pack_lights(scene: SceneBuffers, real) -> np.ndarray:
    """Lights as LightRecord rows, positions relative to the eye (float64 before the cast)."""
    R = LightRecord
    L = np.zeros((max(scene.num_lights, 1), R.STRIDE), np.float64)
    n = scene.num_lights
    if n:
        position, reach = _within_reach(scene.light_position - scene.camera.eye, scene.light_attenuation, real)
        opengl = scene.settings.light_model == LightModel.OPENGL         # where d scales the ambient term too
        L[:n, R.POSITION:R.POSITION + 3] = position
        L[:n, R.DIRECTION:R.DIRECTION + 3] = scene.light_direction
        L[:n, R.AMBIENT:R.AMBIENT + 3] = scene.light_ambient * (reach[:, None] if opengl else 1.0)
        L[:n, R.DIFFUSE:R.DIFFUSE + 3] = scene.light_diffuse * reach[:, None]
        L[:n, R.SPECULAR:R.SPECULAR + 3] = scene.light_specular * reach[:, None]
        L[:n, R.ATTENUATION:R.ATTENUATION + 3] = scene.light_attenuation
        half = np.radians(scene.light_spot_cutoff.astype(np.float64)) / 2
        L[:n, R.SPOT_TMAX] = 2 * np.sin(half) ** 2          # 1 - cos(cutoff), without cancellation
        L[:n, R.SPOT_EXPONENT] = normal_exponent(scene.light_spot_exponent, real)
        L[:n, R.RANGE2] = light_ranges(scene) ** 2
    return saturate(L, real)


def _within_reach(rel: np.ndarray, attenuation: np.ndarray, real) -> tuple:
    """(eye-relative positions, colour factors): a light farther from the eye than FAR (where
    |L - p|^2 would overflow the kernels' precision) moved in along its direction to FAR, its
    colours scaled by d(true distance) / d(FAR), d(r) = 1 / (s_c + s_l r + s_q r^2), so that what
    it adds to a scene near the eye is unchanged (0 where the true d underflows; 1 for a light
    without fall-off, which then acts as the directional light it nearly is)."""
    far = float(np.sqrt(np.finfo(real).max)) / 64
    with np.errstate(over="ignore", invalid="ignore"):
        distance = row_lengths(rel)
        moved = distance > far
        if not np.any(moved):
            return rel, np.ones(len(rel))
        out, reach = rel.copy(), np.ones(len(rel))
        out[moved] = rel[moved] / distance[moved, None] * far
        c, lin, q = (attenuation[moved, k].astype(np.float64) for k in range(3))
        near_sum = c + lin * far + q * far * far
        true_sum = c + lin * distance[moved] + q * distance[moved] ** 2       # may be inf: the light adds 0
        reach[moved] = np.where(np.isfinite(true_sum), near_sum / true_sum, 0.0)
    return out, reach


def pack_light_bounds(lights: np.ndarray, counts: tuple, lanes: int, real) -> np.ndarray:
    """The positional lights' culling bounds (LightBounds rows) from the packed LightRecord rows
    ``lights``, each row padded to a multiple of ``lanes``: the light tiles test LANES lights
    at once (light_tiles.cl)."""
    R, B = LightRecord, LightBounds
    n = len(lights)
    width = -(-n // lanes) * lanes
    out = np.zeros((B.ROWS, width), lights.dtype)
    out[B.RANGE2] = -1.0                                  # never kept, unless a positional light
    out[B.SPOT_TMAX] = 1.0                                # no cone, unless a spot light
    out[B.X:B.Z + 1, :n] = lights[:, R.POSITION:R.POSITION + 3].T
    first = np.cumsum((0,) + tuple(counts))           # each type's first light (they are stored by type)
    positional = slice(first[LightType.POINT], n)       # every type after the directional lights
    out[B.RANGE2, positional] = lights[positional, R.RANGE2]
    spots = slice(first[LightType.SPOT], first[LightType.SPOT + 1])
    out[B.SPOT_TMAX, spots] = lights[spots, R.SPOT_TMAX]
    out[B.DIR_X:B.DIR_Z + 1, spots] = lights[spots, R.DIRECTION:R.DIRECTION + 3].T
    return np.ascontiguousarray(out, real)


def pack_fog(scene: SceneBuffers, real) -> np.ndarray:
    """The FogRecord."""
    R = FogRecord
    fog = scene.settings.fog
    z0, z1 = fogtables.table_range(scene.camera, fog)
    big = float(np.finfo(real).max)
    span = float(fog.end) - float(fog.start)
    p = np.zeros(R.STRIDE, np.float64)
    p[R.COLOR:R.COLOR + 3] = fog.color
    p[R.START], p[R.END], p[R.DENSITY] = fog.start, fog.end, fog.density
    p[R.TABLE_Z0], p[R.TABLE_Z1] = z0, z1
    p[R.LINEAR_SCALE] = 0.0 if span == 0 else float(np.clip(1.0 / span, -big, big))
    return saturate(p, real)


def pixel_rays(camera, width: int, height: int) -> tuple:
    """The rays through the pixel centres, eye-relative, as affine functions of the pixel's
    offset (u, v) = (x - (W - 1) / 2, y - (H - 1) / 2) from the image centre:
    (O, O_du, O_dv, D, D_du, D_dv), float64 3-vectors, origin O + u O_du + v O_dv and
    direction D + u D_du + v D_dv. The shading stage intersects them with the visible triangle
    for its barycentrics (cl/raster.h). Offsets from the centre keep the rays symmetric
    and the centre ray exact.

    The pixel centre is x_ndc = (x + 0.5) 2 / W - 1 = 2 u / W, y_ndc = 1 - (y + 0.5) 2 / H =
    -2 v / H. Unprojected from the near plane by the inverse clip matrix, it gives the
    homogeneous point inv (x_ndc, y_ndc, -1, 1), affine in (u, v). In perspective every ray
    leaves the eye (the origin), and the point's first three coordinates are its direction up to
    a scale (the barycentrics do not depend on it); in orthographic projection the point is the
    origin (w = 1) and every ray has the direction of increasing z_ndc."""
    inv = np.linalg.inv(camera.clip_matrix())
    su, sv = 2.0 / width, -2.0 / height                  # d x_ndc / du, d y_ndc / dv
    centre = inv @ np.array([0.0, 0.0, -1.0, 1.0])
    zero = np.zeros(3)
    if camera.projection == Projection.PERSPECTIVE:
        return zero, zero, zero, centre[:3], inv[:3, 0] * su, inv[:3, 1] * sv
    w = centre[3]
    return centre[:3] / w, inv[:3, 0] * su / w, inv[:3, 1] * sv / w, inv[:3, 2], zero, zero


def pack_params(scene: SceneBuffers, real) -> np.ndarray:
    """The FrameParams record."""
    R = FrameParams
    p = np.zeros(R.STRIDE, np.float64)
    p[R.GLOBAL_AMBIENT:R.GLOBAL_AMBIENT + 3] = scene.settings.global_ambient
    p[R.FORWARD:R.FORWARD + 3] = scene.camera.forward
    p[R.BACKGROUND:R.BACKGROUND + 3] = scene.settings.background
    p[R.EXPOSURE] = exposure_scale(scene.settings.exposure)
    rays = pixel_rays(scene.camera, scene.settings.width, scene.settings.height)
    for field, value in zip((R.RAY_ORIGIN, R.RAY_ORIGIN_DU, R.RAY_ORIGIN_DV, R.RAY_DIRECTION,
                             R.RAY_DIRECTION_DU, R.RAY_DIRECTION_DV), rays):
        p[field:field + 3] = value
    p[R.DOME:R.DOME + 27] = dome.coefficients(scene.domes).ravel()
    return saturate(p, real)
