"""Textured shader inputs -> the lecture's material slots, and the slots -> Textures.

A slot is affine in one texture's value v, ``slot = k * v + c``, so that the material's own
mapping (clshade/scene/materials.py: Storm's (1 - metallic) on the diffuse colour, the specular
colour of the metallic workflow, shininess from roughness) folds into the binding, and the
kernels sample one texture per slot. Where two textures would multiply (a textured diffuseColor
and metallic), metallic takes its mean, with a warning.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scene.materials import textured_slots
from ..scene.textures import Channel, TextureBuilder, TextureSlot, Textures, Wrap, no_textures
from .images import LevelBuilder, decodes, image_header, mip_levels, read_image
from .sources import TextureSource

WRAP = {"repeat": Wrap.REPEAT, "mirror": Wrap.MIRROR, "clamp": Wrap.CLAMP, "black": Wrap.BLACK,
        "useMetadata": Wrap.REPEAT}
CHANNEL = {"r": Channel.R, "g": Channel.G, "b": Channel.B, "a": Channel.A, "rgb": Channel.RGB}


@dataclass(frozen=True)
class SlotSpec:
    src: TextureSource
    k: tuple                 # 3
    c: tuple                 # 3
    threshold: float = 0.0


def preview_slots(rd, prim, tex: dict, const: dict, *, specular_workflow: bool, overrides: dict,
                  diffuse_k=(1.0, 1.0, 1.0), diffuse_c=(0.0, 0.0, 0.0), normal_map: bool = False) -> dict:
    """{TextureSlot: SlotSpec} of a surface whose textured inputs are ``tex`` ({input name:
    TextureSource}); ``const``: every input's constant (a texture's mean where textured);
    the diffuse colour is ``diffuse_k * diffuseColor + diffuse_c`` (MaterialX's weights);
    ``normal_map``: its normal is textured (warned of, not applied)."""
    if "diffuseColor" in tex and "metallic" in tex and not specular_workflow:
        rd.warn("materials with a textured diffuseColor and metallic (the metallic texture's mean used)", prim)
    threshold = float(const.get("opacityThreshold", 0.0))
    textured = set(tex)          # an opacity texture: a cut-out with a threshold, else blended
    affine = textured_slots(textured, const, specular_workflow=specular_workflow, diffuse_k=diffuse_k,
                            diffuse_c=diffuse_c, emissive_k=float(const.get("emissiveWeight", 1.0)))
    out = {slot: SlotSpec(tex[f.input], f.k, f.c, threshold if slot == TextureSlot.OPACITY else 0.0)
           for slot, f in affine.items()}
    if normal_map:
        rd.warn("normal maps (not applied: the mesh's normals used)", prim)
    overridden = {"diffuse": TextureSlot.DIFFUSE, "ambient": TextureSlot.DIFFUSE, "specular": TextureSlot.SPECULAR,
                  "emissive": TextureSlot.EMISSIVE, "shininess": TextureSlot.SHININESS}
    for name, slot in overridden.items():
        if overrides.get(name) is not None:
            out.pop(slot, None)                      # clshade: overrides are exact
    return out


def st_name(slots: dict) -> str | None:
    """The primvar that a material's textures read their coordinates from: the primvar
    reader's varname (``st`` where it names none), or None where no texture has its st
    connected (each is then sampled at its constant ``inputs:st``)."""
    for spec in slots.values():
        if spec.src.st is not None:
            return spec.src.st.name or "st"
    return None


def _transform(src: TextureSource):
    """The binding's st transform: UsdTransform2d's, or for an unconnected st the constant
    point (a transform whose linear part is zero)."""
    if src.st is not None:
        return src.transform
    return ((0.0, 0.0), 0.0, tuple(src.st_constant))


def slot_image(rd, prim, spec: SlotSpec):
    """(RGBA uint8, whether it is decoded from sRGB) of the slot's image, or None (read_image
    said why)."""
    img = read_image(rd, prim, spec.src.resolved, spec.src.asset)
    return None if img is None else (img[0], decodes(spec.src.color_space, img[1]))


def start_chains(rd, slots: dict, prim, levels: LevelBuilder) -> None:
    """Begin decoding the images of one material's textured ``slots`` and building their mip
    chains, in the background (their headers read here: the load's budget in its order)."""
    for spec in slots.values():
        head = image_header(rd, prim, spec.src.resolved, spec.src.asset)
        if head is not None:
            levels.start(spec.src.resolved, decodes(spec.src.color_space, head.eight_bit_rgb))


def build_textures(rd, slots_by_material: dict, n_materials: int, prims: dict,
                   levels: LevelBuilder | None = None) -> Textures | None:
    """Textures for ``{material index: {slot: SlotSpec}}``; each image read and uploaded once,
    whatever the number of bindings, its mip chain from ``levels`` where the load began it. A
    texture that cannot be read leaves that slot its constant (the fallback), with one warning."""
    if not slots_by_material:
        return None
    tb = TextureBuilder()
    mat_slots = no_textures(n_materials).mat_slots.copy()
    with LevelBuilder() if levels is None else levels as builder:
        for m, slots in slots_by_material.items():       # (those the load began are not begun again)
            start_chains(rd, slots, prims.get(m), builder)
        builder.finish()
    reads = [(m, slot, spec, slot_image(rd, prims.get(m), spec))
             for m, slots in slots_by_material.items() for slot, spec in slots.items()]
    for m, slot, spec, img in reads:
        src = spec.src
        if img is None:
            continue
        rgba, decode = img
        image = tb.image(src.resolved, rgba, decode, mip_levels(src.resolved, rgba, decode))
        ch = CHANNEL.get(src.channel, Channel.RGB)
        scale, bias = np.asarray(src.scale, np.float64), np.asarray(src.bias, np.float64)
        s, b = (scale[:3], bias[:3]) if ch == Channel.RGB else (scale[int(ch)], bias[int(ch)])
        k, c = np.asarray(spec.k), np.asarray(spec.c)
        mat_slots[m, slot] = tb.binding(
            image, channel=ch, wrap=(WRAP[src.wrap[0]], WRAP[src.wrap[1]]), scale=k * s, bias=k * b + c,
            decode=decode, transform=_transform(src), threshold=spec.threshold,
            name=f"{src.node} ({src.asset})")
    if not tb.rows:
        return None
    return tb.build(mat_slots)
