"""The records the host packs for the kernels (layouts in layout.py, mirroring kernels/defs.h):
float64 values from the scene, saturated to the kernels' precision."""

from __future__ import annotations

import numpy as np

from . import fogtables
from .layout import FogRecord, FrameParams, LightBounds, LightRecord, MaterialRecord
from .scene import LightModel, LightType, Projection, SceneBuffers
from .textures import BindingRecord, TextureSlot


def saturate(a: np.ndarray, real) -> np.ndarray:
    """float64 records in the kernels' precision, finite values beyond its range saturated to
    its largest (SPEC: a finite input never becomes Inf)."""
    big = float(np.finfo(real).max)
    return np.clip(a, -big, big).astype(real)


def pack_materials(scene: SceneBuffers, real) -> np.ndarray:
    """Materials as MaterialRecord rows."""
    R = MaterialRecord
    m = np.zeros((len(scene.mat_diffuse), R.STRIDE), np.float64)
    m[:, R.AMBIENT:R.AMBIENT + 3] = scene.mat_ambient
    m[:, R.DIFFUSE:R.DIFFUSE + 3] = scene.mat_diffuse
    m[:, R.SPECULAR:R.SPECULAR + 3] = scene.mat_specular
    m[:, R.EMISSIVE:R.EMISSIVE + 3] = scene.mat_emissive
    m[:, R.SHININESS] = scene.mat_shininess
    m[:, R.VERTEX_COLOR] = scene.mat_vertex_color
    return saturate(m, real)


def pack_lights(scene: SceneBuffers, real) -> np.ndarray:
    """Lights as LightRecord rows, positions relative to the eye (float64 before the cast)."""
    R = LightRecord
    L = np.zeros((max(scene.num_lights, 1), R.STRIDE), np.float64)
    n = scene.num_lights
    if n:
        L[:n, R.POSITION:R.POSITION + 3] = scene.light_position - scene.camera.eye
        L[:n, R.DIRECTION:R.DIRECTION + 3] = scene.light_direction
        L[:n, R.AMBIENT:R.AMBIENT + 3] = scene.light_ambient
        L[:n, R.DIFFUSE:R.DIFFUSE + 3] = scene.light_diffuse
        L[:n, R.SPECULAR:R.SPECULAR + 3] = scene.light_specular
        L[:n, R.ATTENUATION:R.ATTENUATION + 3] = scene.light_attenuation
        half = np.radians(scene.light_spot_cutoff.astype(np.float64)) / 2
        L[:n, R.SPOT_TMAX] = 2 * np.sin(half) ** 2          # 1 - cos(cutoff), without cancellation
        L[:n, R.SPOT_EXPONENT] = scene.light_spot_exponent
        L[:n, R.RANGE2] = light_ranges(scene) ** 2
    return saturate(L, real)


def pack_light_bounds(lights: np.ndarray, counts: dict, lanes: int, real) -> np.ndarray:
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
    positional = slice(counts["directional"], counts["directional"] + counts["point"] + counts["spot"])
    out[B.RANGE2, positional] = lights[positional, R.RANGE2]
    spots = slice(counts["directional"] + counts["point"], n)
    out[B.SPOT_TMAX, spots] = lights[spots, R.SPOT_TMAX]
    out[B.DIR_X:B.DIR_Z + 1, spots] = lights[spots, R.DIRECTION:R.DIRECTION + 3].T
    return np.ascontiguousarray(out, real)


CULL_STEP = 0.5 / 255          # what a culled light may add at most: half an 8-bit step


def _material_bound(scene: SceneBuffers, used: np.ndarray, rgb: np.ndarray, slot) -> float:
    """The largest value of a material colour among the ``used`` materials (its constant, or
    its texture's k v + c)."""
    top = float(rgb[used].max(initial=0.0))
    tex = scene.textures
    if tex is not None and tex.num_bindings and len(used):
        b = tex.mat_slots[used, slot]
        for row in tex.bindings[b[b >= 0]]:
            k, c = row[BindingRecord.SCALE:BindingRecord.SCALE + 3], row[BindingRecord.BIAS:BindingRecord.BIAS + 3]
            top = max(top, float((np.maximum(k, 0) + c).max()))
    return top


def light_ranges(scene: SceneBuffers, step: float = CULL_STEP) -> np.ndarray:
    """(L,) float64: the distance beyond which each light adds less than ``step`` to any
    channel of any of the scene's materials (inf: everywhere it may add more; directional
    lights are never culled). The light tiles list a light by it (light_tiles.cl).

    Beyond r, d(r) = 1 / (s_c + s_l r + s_q r^2) and a light adds at most
    2^EV d(r) (s_diff m_diff + s_spec m_spec) (and s_amb m_amb in the opengl model, where d
    scales the ambient term too), with the maxima over the scene's materials. The range is
    where that falls to ``step``: the positive root of s_q r^2 + s_l r + s_c = bound / step.
    In the lecture model a light with ambient adds s_amb m_amb at every distance: never culled."""
    if not scene.num_lights or not scene.settings.light_cull:
        return np.full(scene.num_lights, np.inf)
    vc = float(scene.colors.max(initial=0.0)) if len(scene.colors) else 0.0
    used = np.unique(scene.tri_material) if scene.num_triangles else np.zeros(0, np.int64)
    m_diff = max(_material_bound(scene, used, scene.mat_diffuse, TextureSlot.DIFFUSE), vc)
    m_spec = _material_bound(scene, used, scene.mat_specular, TextureSlot.SPECULAR)
    m_amb = max(_material_bound(scene, used, scene.mat_ambient, TextureSlot.DIFFUSE), vc)
    return _ranges(scene, m_diff, m_spec, m_amb, step)[0]


def material_ranges(scene: SceneBuffers, step: float = CULL_STEP) -> np.ndarray:
    """(M, L) float64: light_ranges for each material on its own (its colours, textures and,
    where it takes them, the vertex colours): the distance beyond which light k adds less than
    ``step`` to a point of material m. The kernels and the reference cull a light at a point by
    its material's range, which is at most the scene's."""
    n_mat = len(scene.mat_diffuse)
    if not scene.num_lights or not scene.settings.light_cull:
        return np.full((n_mat, scene.num_lights), np.inf)
    vc = float(scene.colors.max(initial=0.0)) if len(scene.colors) else 0.0
    bounds = np.zeros((3, n_mat))                # diffuse, specular, ambient
    for m in range(n_mat):
        own, takes_vc = np.array([m]), vc if scene.mat_vertex_color[m] else 0.0
        bounds[:, m] = (max(_material_bound(scene, own, scene.mat_diffuse, TextureSlot.DIFFUSE), takes_vc),
                        _material_bound(scene, own, scene.mat_specular, TextureSlot.SPECULAR),
                        max(_material_bound(scene, own, scene.mat_ambient, TextureSlot.DIFFUSE), takes_vc))
    return _ranges(scene, *bounds, step)


def _ranges(scene: SceneBuffers, m_diff, m_spec, m_amb, step: float) -> np.ndarray:
    """(M, L): each light's range for materials whose colours are at most m_diff, m_spec and
    m_amb ((M,) each)."""
    m_diff, m_spec, m_amb = (np.atleast_1d(np.asarray(x, np.float64)) for x in (m_diff, m_spec, m_amb))
    out = np.full((len(m_diff), scene.num_lights), np.inf)
    exposure = exposure_scale(scene.settings.exposure)
    opengl = scene.settings.light_model == LightModel.OPENGL
    for k in range(scene.num_lights):
        if scene.light_type[k] == LightType.DIRECTIONAL:
            continue
        amb = float(np.max(scene.light_ambient[k])) * m_amb
        bound = exposure * (float(np.max(scene.light_diffuse[k])) * m_diff
                            + float(np.max(scene.light_specular[k])) * m_spec + (amb if opengl else 0.0))
        s_c, s_l, s_q = (float(x) for x in scene.light_attenuation[k])
        need = bound / step                      # the denominator at which it adds `step`
        if s_q > 0:
            r = (-s_l + np.sqrt(s_l * s_l + 4 * s_q * np.maximum(need - s_c, 0.0))) / (2 * s_q)
        elif s_l > 0:
            r = (need - s_c) / s_l
        else:
            r = np.full(len(need), np.inf)
        r = np.where(s_c >= need, 0.0, r)        # nowhere as much as half a step
        out[:, k] = r if opengl else np.where(amb > 0, np.inf, r)
    return out


def pack_fog(scene: SceneBuffers, real) -> tuple[np.ndarray, int]:
    """(the FogRecord, table size; 0 = exact)."""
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
    return saturate(p, real), fogtables.resolved_table_size(scene.camera, fog)


def exposure_scale(ev: float) -> float:
    """2^EV, saturated to float32's range (a finite exposure never gives Inf)."""
    return float(2.0 ** float(np.clip(ev, -149.0, 127.0)))


def pixel_rays(camera, width: int, height: int) -> tuple:
    """The rays through the pixel centres, eye-relative, as affine functions of the pixel's
    offset (u, v) = (x - (W - 1) / 2, y - (H - 1) / 2) from the image centre:
    (O, O_du, O_dv, D, D_du, D_dv), float64 3-vectors, origin O + u O_du + v O_dv and
    direction D + u D_du + v D_dv. The shading stage intersects them with the visible triangle
    for its barycentrics (kernels/raster.h). Offsets from the centre keep the rays symmetric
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
    return saturate(p, real)
