"""The lights' reach and the exposure: facts of the model that the kernels, the reference and
the report share (light culling, docs/scene.md)."""

from __future__ import annotations

import numpy as np

from .buffers import SceneBuffers
from .enums import LightModel, LightType
from .textures import BindingRecord, TextureSlot

CULL_STEP = 0.5 / 255          # what a culled light may add at most: half an 8-bit step


def _colour_bounds(scene: SceneBuffers, materials: np.ndarray, vertex_colors: float) -> tuple:
    """(m_diff, m_spec, m_amb): the largest value of each colour among ``materials`` (its
    constant, or its texture's k v + c), the diffuse and ambient ones at least
    ``vertex_colors`` (the largest vertex colour, where the materials take them; else 0)."""
    tex = scene.textures

    def top(rgb: np.ndarray, slot) -> float:
        out = float(rgb[materials].max(initial=0.0))
        if tex is not None and tex.num_bindings and len(materials):
            b = tex.mat_slots[materials, slot]
            for row in tex.bindings[b[b >= 0]]:
                k, c = row[BindingRecord.SCALE:BindingRecord.SCALE + 3], row[BindingRecord.BIAS:BindingRecord.BIAS + 3]
                out = max(out, float((np.maximum(k, 0) + c).max()))
        return out
    return (max(top(scene.mat_diffuse, TextureSlot.DIFFUSE), vertex_colors),
            top(scene.mat_specular, TextureSlot.SPECULAR),
            max(top(scene.mat_ambient, TextureSlot.DIFFUSE), vertex_colors))


def _largest_vertex_color(scene: SceneBuffers) -> float:
    return float(scene.colors.max(initial=0.0)) if len(scene.colors) else 0.0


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
    used = np.unique(scene.tri_material) if scene.num_triangles else np.zeros(0, np.int64)
    return _ranges(scene, *_colour_bounds(scene, used, _largest_vertex_color(scene)), step)[0]


def material_ranges(scene: SceneBuffers, step: float = CULL_STEP) -> np.ndarray:
    """(M, L) float64: light_ranges for each material on its own (its colours, textures and,
    where it takes them, the vertex colours): the distance beyond which light k adds less than
    ``step`` to a point of material m. The kernels and the reference cull a light at a point by
    its material's range, which is at most the scene's."""
    n_mat = len(scene.mat_diffuse)
    if not scene.num_lights or not scene.settings.light_cull:
        return np.full((n_mat, scene.num_lights), np.inf)
    vc = _largest_vertex_color(scene)
    bounds = np.array([_colour_bounds(scene, np.array([m]), vc if scene.mat_vertex_color[m] else 0.0)
                       for m in range(n_mat)]).reshape(n_mat, 3).T      # diffuse, specular, ambient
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


def exposure_scale(ev: float) -> float:
    """2^EV, saturated to float32's range (a finite exposure never gives Inf)."""
    return float(2.0 ** float(np.clip(ev, -149.0, 127.0)))
