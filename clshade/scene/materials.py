"""Storm's UsdPreviewSurface mapping onto the lecture's material, written once.

UsdPreviewSurface (and the MaterialX surfaces read through the same inputs) gives a diffuse
colour, a specular colour or a metallic factor, a roughness and an emissive colour. Storm's
preview surface (``previewSurface.glslfx``) lights them as the lecture's terms do:

| lecture | from the surface |
|---|---|
| m_diff, m_amb | diffuseColor, times (1 - metallic) in the metallic workflow ("d *= 1 - metallic") |
| m_spec | specularColor (specular workflow), else 0.04 (1 - metallic) + diffuseColor metallic |
| m_shi | 8 + 120 (1 - roughness) |
| m_emi | emissiveColor |

A textured input makes its slot affine in the texture's value v, ``slot = k v + c``
(``textured_slots``), so that this mapping folds into the binding and the kernels sample one
texture a slot. The USD loader (usd/materials.py, usd/mtlx.py, usd/texture_slots.py) and the
tests read the mapping from here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .textures import TextureSlot

DIELECTRIC_SPECULAR = 0.04          # a dielectric's specular colour in the metallic workflow
SHININESS_ROUGH = 8.0               # the shininess at roughness 1 ...
SHININESS_SMOOTH = 128.0            # ... and at roughness 0


def shininess(roughness: float) -> float:
    """Storm's mapping: 8 + 120 (1 - roughness), roughness clamped to [0, 1]."""
    r = float(np.clip(roughness, 0.0, 1.0))
    return SHININESS_ROUGH + (SHININESS_SMOOTH - SHININESS_ROUGH) * (1.0 - r)


@dataclass(frozen=True)
class Surface:
    """The lecture's colours of a preview surface (3-tuples) and its shininess."""
    diffuse: tuple
    specular: tuple
    emissive: tuple
    shininess: float
    diffuse_scale: float            # what multiplied diffuseColor: 1 - metallic, or 1


def preview_surface(diffuse, emissive=(0.0, 0.0, 0.0), *, metallic: float = 0.0, roughness: float = 0.5,
                    specular=(0.0, 0.0, 0.0), specular_workflow: bool = False) -> Surface:
    """The lecture's material of UsdPreviewSurface's constant inputs."""
    d = np.asarray(diffuse, np.float64)
    if specular_workflow:
        spec, kd = np.asarray(specular, np.float64), 1.0
    else:
        m = float(np.clip(metallic, 0.0, 1.0))
        spec, kd = DIELECTRIC_SPECULAR * (1 - m) + d * m, 1.0 - m
    return Surface(diffuse=_t3(d * kd), specular=_t3(spec), emissive=_t3(emissive),
                   shininess=shininess(roughness), diffuse_scale=kd)


@dataclass(frozen=True)
class Affine:
    """A slot as a function of one texture's value v: k v + c (3-vectors)."""
    input: str                      # the textured input that v is
    k: tuple
    c: tuple


def textured_slots(textured, const: dict, *, specular_workflow: bool,
                   diffuse_k=(1.0, 1.0, 1.0), diffuse_c=(0.0, 0.0, 0.0), emissive_k: float = 1.0) -> dict:
    """{TextureSlot: Affine} of a surface whose inputs ``textured`` (names) are textures and
    whose other inputs are ``const`` ({name: value}; a textured input's mean where it is
    textured). The diffuse colour is ``diffuse_k diffuseColor + diffuse_c`` (MaterialX's
    weights); the emission ``emissive_k emissiveColor``. Where diffuseColor and metallic are
    both textured, metallic takes its constant (the caller warns).

    | textured input | slot = k v + c |
    |---|---|
    | diffuseColor | diffuse: (1 - m) v; specular (metallic workflow): m v + 0.04 (1 - m) |
    | metallic | diffuse: D - D v; specular: (D - 0.04) v + 0.04 (D the diffuse colour) |
    | specularColor (specular workflow) | specular: v |
    | emissiveColor | emissive: v |
    | roughness | shininess: 128 - 120 v |
    | opacity | opacity: v |
    """
    dk, dc = np.asarray(diffuse_k, np.float64), np.asarray(diffuse_c, np.float64)
    D = np.asarray(const["diffuseColor"], np.float64) * dk + dc
    m = float(np.clip(const.get("metallic", 0.0), 0.0, 1.0))
    f0 = DIELECTRIC_SPECULAR
    out = {}
    if "diffuseColor" in textured:
        kd = 1.0 if specular_workflow else 1.0 - m
        out[TextureSlot.DIFFUSE] = Affine("diffuseColor", _t3(dk * kd), _t3(dc * kd))
        if not specular_workflow and m > 0:
            out[TextureSlot.SPECULAR] = Affine("diffuseColor", _t3(dk * m), _t3(f0 * (1 - m) + dc * m))
    elif "metallic" in textured and not specular_workflow:
        out[TextureSlot.DIFFUSE] = Affine("metallic", _t3(-D), _t3(D))
        out[TextureSlot.SPECULAR] = Affine("metallic", _t3(D - f0), _t3(f0))
    if specular_workflow and "specularColor" in textured:
        out[TextureSlot.SPECULAR] = Affine("specularColor", _t3(1), _t3(0))
    if "emissiveColor" in textured:
        out[TextureSlot.EMISSIVE] = Affine("emissiveColor", _t3(emissive_k), _t3(0))
    if "roughness" in textured:
        span = SHININESS_SMOOTH - SHININESS_ROUGH
        out[TextureSlot.SHININESS] = Affine("roughness", _t3(-span), _t3(SHININESS_SMOOTH))
    if "opacity" in textured:
        out[TextureSlot.OPACITY] = Affine("opacity", _t3(1), _t3(0))
    return out


def _t3(x) -> tuple:
    return tuple(float(v) for v in np.resize(np.asarray(x, np.float64), 3))
