"""The float64 NumPy reference: docs/spec.md §1-4, written to be read.

It shares nothing with the kernels but SceneBuffers. Parity tests compare the two.

- ``lighting(...)``: the lighting equation for arrays of shading points.
- ``fog_factor(fog, z)``: exact fog.
- ``shade_visibility(scene, vis_tri, vis_bary)``: the image for a given visibility buffer,
  in any shading mode, with fog.
- ``rasterize(scene)``: the reference rasterizer (raster.py), which snaps and clips
  as the kernels do, so that coverage is compared pixel for pixel.
- ``render(scene)``: both.
"""

from __future__ import annotations

import numpy as np

from ..scene import dome
from ..scene.fogtables import table_range
from ..scene.lights import light_ranges, material_ranges
from ..scene.rows import row_lengths
from .raster import rasterize
from .texture import slot_values
from ..scene.textures import TextureSlot, srgb_encode
from ..scene import (Display, FogDistance, FogEvaluation, FogMode, LightModel, LightType, Projection,
                    SceneBuffers, ShadingMode)

BIG = np.finfo(np.float64).max
A_CAP = 1e30                 # the factor A of textured Gouraud and flat shading saturates here


def _unit(x: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Rows of x normalised; rows of zero (or non-finite) length take the fallback."""
    length = row_lengths(x, keepdims=True)
    ok = (length > 0) & np.isfinite(length)
    return np.where(ok, x / np.where(ok, length, 1.0), fallback)


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _power(base, exponent):
    """base⁺ ^ exponent with 0^0 := 1 (numpy's 0.0 ** 0 is already 1)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return np.where(exponent == 0, 1.0, np.power(np.maximum(base, 0.0), exponent))


# ------------------------------------------------------------------------------------------------
# The lighting equation
# ------------------------------------------------------------------------------------------------

def lighting(p, n, v, m_amb, m_diff, m_spec, m_emi, m_shi, scene: SceneBuffers,
             model: LightModel | None = None, clamp: bool = True, mat_index=None) -> np.ndarray:
    """i_tot at points p (world space) with unit normals n and unit view vectors v, clamped
    (``clamp=False``: the factor A of docs/spec.md §7, each light's share capped at A_CAP).

    All arguments are arrays over the same points: p, n, v, m_* of shape (N, 3); m_shi (N,);
    mat_index (N,): the points' materials, whose ranges light culling uses (None: the scene's).
    """
    cap = 2.0 if clamp else A_CAP
    if model is None:
        model = scene.settings.light_model
    a_glob = np.asarray(scene.settings.global_ambient, np.float64)
    exposure = 2.0 ** float(np.clip(scene.settings.exposure, -149.0, 127.0))   # 2^EV, before the clamp
    i_tot = (a_glob * m_amb + m_emi) * exposure             # global ambient, emission
    if scene.domes:                                          # textured domes: E(n) / pi, by normal
        i_tot = i_tot + np.minimum(dome.irradiance(scene.domes, n) * m_amb, A_CAP) * exposure
    ranges = None                                  # (N, L): each point's ranges, by its material
    if scene.settings.light_cull:
        ranges = (material_ranges(scene)[mat_index] if mat_index is not None
                  else np.broadcast_to(light_ranges(scene), (len(p), scene.num_lights)))
    for k in range(scene.num_lights):
        kind = LightType(int(scene.light_type[k]))
        s_pos = scene.light_position[k]
        s_dir = scene.light_direction[k]
        s_amb, s_diff, s_spec = (np.asarray(c, np.float64) for c in (
            scene.light_ambient[k], scene.light_diffuse[k], scene.light_specular[k]))
        s_c, s_l, s_q = (float(c) for c in scene.light_attenuation[k])

        # l: from p to the light; a light on the surface (r = 0) takes l = n
        if kind == LightType.DIRECTIONAL:
            l = np.broadcast_to(-s_dir, p.shape)
            r = np.zeros(len(p))
        else:
            to_light = s_pos - p
            r = row_lengths(to_light)
            l = _unit(to_light, n)

        # distance attenuation (positional lights); a zero denominator saturates
        if kind == LightType.DIRECTIONAL:
            d = np.ones(len(p))
        else:
            with np.errstate(over="ignore"):           # r^2 beyond float64: d = 0 (0 r^2 is no term)
                denom = np.full(len(p), s_c) + (s_l * r if s_l else 0.0) + (s_q * r * r if s_q else 0.0)
            with np.errstate(divide="ignore", over="ignore"):
                d = np.where(denom > 0, 1.0 / np.where(denom > 0, denom, 1.0), BIG)
            d = np.where(np.isfinite(d), d, BIG)

        # spot light: ((-l . s_dir)⁺)^s_exp inside the cone, else 0
        if kind == LightType.SPOT:
            cos_angle = _dot(-l, s_dir)
            cutoff = np.radians(float(scene.light_spot_cutoff[k]))
            inside = cos_angle >= np.cos(cutoff)
            c_spot = np.where(inside, _power(cos_angle, float(scene.light_spot_exponent[k])), 0.0)
        else:
            c_spot = np.ones(len(p))
        if ranges is not None:                      # light culling: left out beyond its range
            c_spot = np.where(r * r < ranges[:, k] ** 2, c_spot, 0.0)

        n_dot_l = _dot(n, l)
        diffuse = np.maximum(n_dot_l, 0.0)[:, None] * m_diff * s_diff          # Lambert

        l_plus_v = l + v
        h = _unit(l_plus_v, np.zeros(3))                                          # l + v = 0: h = 0
        has_h = np.linalg.norm(l_plus_v, axis=-1) > 0
        spec_factor = np.where(has_h, _power(_dot(n, h), m_shi), 0.0)             # Blinn
        if model == LightModel.OPENGL:
            spec_factor = np.where(n_dot_l > 0, spec_factor, 0.0)
        specular = spec_factor[:, None] * m_spec * s_spec

        ambient = m_amb * s_amb
        with np.errstate(over="ignore", invalid="ignore"):
            if model == LightModel.LECTURE:
                term = ambient + np.minimum(d[:, None] * (diffuse + specular), A_CAP)
            else:
                term = np.minimum(d[:, None] * (ambient + diffuse + specular), A_CAP)
        # the light's share after its spot factor and the exposure; every share is >= 0 and the
        # sum is clamped to [0, 1], so capping it at 2 changes nothing (and keeps Inf out)
        i_tot = i_tot + np.minimum(term * (c_spot * exposure)[:, None], cap)
    if not clamp:
        return np.minimum(i_tot, A_CAP)
    return np.clip(i_tot, 0.0, 1.0)


# ------------------------------------------------------------------------------------------------
# Fog
# ------------------------------------------------------------------------------------------------

def fog_factor(fog, z) -> np.ndarray:
    """f(z), clamped to [0, 1]."""
    z = np.asarray(z, np.float64)
    with np.errstate(over="ignore", invalid="ignore"):
        if fog.mode == FogMode.LINEAR:
            if fog.end == fog.start:
                f = np.where(z <= fog.start, 1.0, 0.0)            # a step
            else:
                f = (fog.end - z) / (fog.end - fog.start)
        elif fog.mode == FogMode.EXP:
            f = np.exp(-fog.density * z)
        elif fog.mode == FogMode.EXP2:
            f = np.exp(-(fog.density * z) ** 2)
        else:
            f = np.ones_like(z)
    return np.clip(f, 0.0, 1.0)


def fog_table_lookup(fog, z0: float, z1: float, n: int, z) -> np.ndarray:
    """f from a table of n samples evenly spaced over [z0, z1], linearly interpolated."""
    table = fog_factor(fog, np.linspace(z0, z1, n))
    s = np.clip((np.asarray(z, np.float64) - z0) / (z1 - z0) * (n - 1), 0, n - 1)
    i = np.minimum(s.astype(np.int64), n - 2)
    w = s - i
    return table[i] + w * (table[i + 1] - table[i])


def fog_distance(scene: SceneBuffers, p_world: np.ndarray) -> np.ndarray:
    rel = p_world - scene.camera.eye
    if scene.settings.fog.distance == FogDistance.DEPTH:
        return np.abs(rel @ scene.camera.forward)
    return np.linalg.norm(rel, axis=-1)


def _fog_at(scene, z, table_n=0, z_range=None):
    fog = scene.settings.fog
    if table_n >= 2:
        return fog_table_lookup(fog, z_range[0], z_range[1], table_n, z)
    return fog_factor(fog, z)


# ------------------------------------------------------------------------------------------------
# Shading a visibility buffer
# ------------------------------------------------------------------------------------------------

def _materials(scene, mat_index, vertex_color):
    """(amb, diff, spec, emi, shi) arrays for material indices; vertex colours where flagged."""
    amb = scene.mat_ambient[mat_index].astype(np.float64)
    diff = scene.mat_diffuse[mat_index].astype(np.float64)
    if vertex_color is not None:
        use = scene.mat_vertex_color[mat_index].astype(bool)[:, None]
        amb = np.where(use, vertex_color, amb)
        diff = np.where(use, vertex_color, diff)
    return (amb, diff, scene.mat_specular[mat_index].astype(np.float64),
            scene.mat_emissive[mat_index].astype(np.float64),
            scene.mat_shininess[mat_index].astype(np.float64))


def _view(scene, p):
    return _unit(scene.camera.eye - p, -scene.camera.forward)


def _facing(scene, tri_idx):
    """+1 for triangles facing the eye, -1 for those seen from behind."""
    P = scene.positions
    t = scene.triangles[tri_idx]
    g = np.cross(P[t[:, 1]] - P[t[:, 0]], P[t[:, 2]] - P[t[:, 0]])
    if scene.camera.projection == Projection.PERSPECTIVE:
        s = _dot(g, scene.camera.eye - P[t[:, 0]])
    else:
        s = g @ -scene.camera.forward
    return np.where(s < 0, -1.0, 1.0), g


def _vertex_colors(scene, idx):
    return scene.colors[idx].astype(np.float64) if len(scene.colors) else None


def _textured(mats, tex: dict, sel):
    """Materials (amb, diff, spec, emi, shi) of the pixels ``sel`` with their textured slots."""
    amb, diff, spec, emi, shi = (m.copy() for m in mats)
    for slot, (values, has) in tex.items():
        v, h = values[sel], has[sel]
        if slot == TextureSlot.DIFFUSE:
            amb[h], diff[h] = v[h], v[h]
        elif slot == TextureSlot.EMISSIVE:
            emi[h] = v[h]
        elif slot == TextureSlot.SPECULAR:
            spec[h] = v[h]
        elif slot == TextureSlot.SHININESS:
            shi[h] = np.maximum(v[h, 0], 0.0)
    return amb, diff, spec, emi, shi


def _separate(p, n, v, mats, t_has, scene, mat_index):
    """docs/spec.md §7 for Gouraud and flat: (E + S clamped, A) where the diffuse colour is
    textured (t_has), (the colour, 0) elsewhere."""
    amb, diff, spec, emi, shi = mats
    zero, one = np.zeros_like(amb), np.ones_like(amb)
    h = t_has[:, None]
    es = lighting(p, n, v, np.where(h, 0, amb), np.where(h, 0, diff), spec, emi, shi, scene, mat_index=mat_index)
    if not t_has.any():
        return es, zero                                # no texture here: A is not needed
    a = lighting(p, n, v, one, one, zero, zero, shi, scene, clamp=False, mat_index=mat_index)
    return es, np.where(h, a, 0.0)


def shade_visibility(scene: SceneBuffers, vis_tri: np.ndarray, vis_bary: np.ndarray,
                     shading: ShadingMode | None = None, fog_table_n: int = 0,
                     texture_filter=None) -> np.ndarray:
    """The float64 image (H, W, 3) for a visibility buffer (tri id, b1, b2 per pixel).

    ``shading`` forces one mode for every triangle (the report's exact image is Phong);
    ``fog_table_n`` >= 2 models table fog instead of exact fog; ``texture_filter``: a
    TextureFilter, or texture.FOOTPRINT for the exact footprint mean (None: the
    scene's filter).
    """
    h, w = vis_tri.shape
    image = np.empty((h * w, 3))
    image[:] = scene.settings.background
    tri = vis_tri.ravel()
    covered = np.nonzero(tri >= 0)[0]
    if len(covered) == 0:
        return image.reshape(h, w, 3)
    image[covered] = shade_fragments(scene, tri[covered], vis_bary.reshape(-1, 2)[covered], covered % w,
                                     covered // w, shading, fog_table_n, texture_filter)
    return image.reshape(h, w, 3)


def shade_fragments(scene: SceneBuffers, t: np.ndarray, b: np.ndarray, px: np.ndarray, py: np.ndarray,
                    shading: ShadingMode | None = None, fog_table_n: int = 0, texture_filter=None) -> np.ndarray:
    """(N, 3) float64 colours of triangles ``t`` at barycentrics ``b`` (N, 2: b1, b2) seen
    through pixels (px, py), as shade_visibility computes them (its other arguments)."""
    b = np.asarray(b, np.float64)
    bary = np.stack([1 - b[:, 0] - b[:, 1], b[:, 0], b[:, 1]], axis=1)      # (N, 3)
    corners = scene.triangles[t]                                            # (N, 3)
    P = scene.positions
    p = np.einsum("nk,nkc->nc", bary, P[corners])                         # interpolated position
    side, g = _facing(scene, t)
    modes = (np.full(len(t), int(shading)) if shading is not None else scene.tri_shading[t].astype(int))
    color = np.zeros((len(t), 3))
    tex = slot_values(scene, t, px, py,
                      scene.settings.texture_filter if texture_filter is None else texture_filter)
    t_diff, t_has = tex.get(TextureSlot.DIFFUSE, (np.ones((len(t), 3)), np.zeros(len(t), bool)))

    sel = modes == ShadingMode.PHONG
    if np.any(sel):
        v = _view(scene, p[sel])
        n_interp = np.einsum("nk,nkc->nc", bary[sel], scene.normals[corners[sel]].astype(np.float64))
        n = _unit(side[sel, None] * n_interp, v)
        vc = None
        if len(scene.colors):
            vc = np.einsum("nk,nkc->nc", bary[sel], scene.colors[corners[sel]].astype(np.float64))
        mat = scene.tri_material[t[sel]]
        color[sel] = lighting(p[sel], n, v, *_textured(_materials(scene, mat, vc), tex, sel), scene, mat_index=mat)

    sel = modes == ShadingMode.GOURAUD
    if np.any(sel):
        c_sum = np.zeros((int(sel.sum()), 3))
        for k in range(3):
            idx = corners[sel, k]
            pv = P[idx]
            v = _view(scene, pv)
            n = _unit(side[sel, None] * scene.normals[idx].astype(np.float64), v)
            mat = scene.vertex_material[idx]
            mats = _materials(scene, mat, _vertex_colors(scene, idx))
            es, a = _separate(pv, n, v, mats, t_has[sel], scene, mat)             # clamped, then interpolated
            c_sum += bary[sel, k:k + 1] * (es + t_diff[sel] * a)
        color[sel] = np.clip(c_sum, 0.0, 1.0)                               # E + S + t A (docs/spec.md §7)

    sel = modes == ShadingMode.FLAT
    if np.any(sel):
        centroid = P[corners[sel]].mean(axis=1)
        v = _view(scene, centroid)
        n = _unit(side[sel, None] * g[sel], v)
        vc = None
        if len(scene.colors):
            vc = scene.colors[corners[sel]].astype(np.float64).mean(axis=1)
        mat = scene.tri_material[t[sel]]
        es, a = _separate(centroid, n, v, _materials(scene, mat, vc), t_has[sel], scene, mat)
        color[sel] = np.clip(es + t_diff[sel] * a, 0.0, 1.0)

    fog = scene.settings.fog
    if fog.mode != FogMode.NONE:
        z_range = table_range(scene.camera, fog)
        if fog.evaluation == FogEvaluation.VERTEX:
            f_v = np.stack([_fog_at(scene, fog_distance(scene, P[corners[:, k]]), fog_table_n, z_range)
                            for k in range(3)], axis=1)
            f = np.sum(bary * f_v, axis=1)
        else:
            f = _fog_at(scene, fog_distance(scene, p), fog_table_n, z_range)
        f = np.clip(f, 0.0, 1.0)[:, None]
        color = f * color + (1 - f) * np.asarray(fog.color, np.float64)     # c_p = f c_s + (1 - f) c_f
    return color


def display(scene: SceneBuffers, color: np.ndarray) -> np.ndarray:
    """The display transform (docs/spec.md §5): none, or sRGB's transfer function."""
    if scene.settings.display == Display.SRGB:
        return srgb_encode(color)
    return color


def render(scene: SceneBuffers) -> np.ndarray:
    """Reference image (H, W, 3) in float64, linear (``display`` encodes it for the screen)."""
    vis_tri, vis_bary = rasterize(scene)
    return shade_visibility(scene, vis_tri, vis_bary)
