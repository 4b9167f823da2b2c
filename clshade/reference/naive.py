"""The naive formulation, for `clshade check` to show what the stable one buys.

The lighting equation exactly as a textbook writes it, in float32 NumPy: positions in world
space, ``pow(dot(n, h), s)``, ``x / |x|`` without a guard, ``1 / (c + l r + q r²)`` as it
stands, the spot factor ``pow(-l · s_dir, s_exp)`` and fog as written, no clamp before the
end. Phong and flat shading (the modes the check's cases use). NaN and Inf are left where they
arise, so the check can count them.
"""

from __future__ import annotations

import numpy as np

from ..scene import FogDistance, FogMode, LightType, SceneBuffers, ShadingMode

F = np.float32


def _normalize(x):
    return x / np.sqrt(np.sum(x * x, axis=-1, keepdims=True))


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def lighting(p, n, v, m_amb, m_diff, m_spec, m_emi, m_shi, scene: SceneBuffers):
    i_tot = F(scene.settings.global_ambient) * m_amb + m_emi
    for k in range(scene.num_lights):
        kind = LightType(int(scene.light_type[k]))
        s_pos = scene.light_position[k].astype(F)
        s_dir = scene.light_direction[k].astype(F)
        c, lin, q = scene.light_attenuation[k].astype(F)
        if kind == LightType.DIRECTIONAL:
            l, d = np.broadcast_to(-s_dir, p.shape), F(1)
        else:
            r = np.sqrt(_dot(s_pos - p, s_pos - p))
            l = _normalize(s_pos - p)
            d = (F(1) / (c + lin * r + q * r * r))[:, None]
        c_spot = F(1)
        if kind == LightType.SPOT:
            cos_angle = _dot(-l, s_dir)
            inside = cos_angle >= np.cos(np.radians(F(scene.light_spot_cutoff[k])))
            c_spot = np.where(inside, np.power(np.maximum(cos_angle, F(0)), F(scene.light_spot_exponent[k])),
                              F(0))[:, None]
        h = _normalize(l + v)
        diffuse = np.maximum(_dot(n, l), F(0))[:, None] * m_diff * scene.light_diffuse[k]
        specular = np.power(np.maximum(_dot(n, h), F(0)), m_shi)[:, None] * m_spec * scene.light_specular[k]
        ambient = m_amb * scene.light_ambient[k]
        i_tot = i_tot + c_spot * (ambient + d * (diffuse + specular))
    return i_tot


def shade_visibility(scene: SceneBuffers, vis_tri: np.ndarray, vis_bary: np.ndarray) -> np.ndarray:
    """The naive float32 image (H, W, 3), unclamped until the very end (NaN stays NaN)."""
    h, w = vis_tri.shape
    image = np.tile(np.asarray(scene.settings.background, F), (h * w, 1))
    tri = vis_tri.ravel()
    covered = np.nonzero(tri >= 0)[0]
    if len(covered) == 0:
        return image.reshape(h, w, 3)
    with np.errstate(all="ignore"):
        t = tri[covered]
        b = vis_bary.reshape(-1, 2)[covered].astype(F)
        bary = np.stack([F(1) - b[:, 0] - b[:, 1], b[:, 0], b[:, 1]], axis=1)
        corners = scene.triangles[t]
        P = scene.positions.astype(F)                                     # world space, float32
        eye = scene.camera.eye.astype(F)
        mat = scene.tri_material[t]
        flat = scene.tri_shading[t] == ShadingMode.FLAT
        p = np.einsum("nk,nkc->nc", bary, P[corners])
        n = _normalize(np.einsum("nk,nkc->nc", bary, scene.normals[corners]))
        if np.any(flat):
            c = P[corners[flat]]
            p[flat] = c.mean(axis=1)
            n[flat] = _normalize(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]))
        v = _normalize(eye - p)
        color = lighting(p, n, v, scene.mat_ambient[mat], scene.mat_diffuse[mat], scene.mat_specular[mat],
                         scene.mat_emissive[mat], scene.mat_shininess[mat], scene)
        fog = scene.settings.fog
        if fog.mode != FogMode.NONE:
            rel = p - eye
            z = (np.abs(rel @ scene.camera.forward.astype(F)) if fog.distance == FogDistance.DEPTH
                 else np.sqrt(_dot(rel, rel)))
            if fog.mode == FogMode.LINEAR:
                f = (F(fog.end) - z) / (F(fog.end) - F(fog.start))
            elif fog.mode == FogMode.EXP:
                f = np.exp(-F(fog.density) * z)
            else:
                f = np.exp(-(F(fog.density) * z) ** 2)
            f = np.clip(f, 0, 1)[:, None]
            color = f * color + (1 - f) * np.asarray(fog.color, F)
        image[covered] = color
    return image.reshape(h, w, 3)
