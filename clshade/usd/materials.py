"""UsdPreviewSurface (and clshade: overrides) -> the lecture's Material, deduplicated.

Every input is resolved to what produces it (UsdShade's value-producing attributes): its own
value, the Material interface input it is connected to, a ``UsdPrimvarReader_*`` (a primvar of
the mesh), or a ``UsdUVTexture`` (read through USD's asset resolver, ``.usdz`` members
included; until textures are sampled per pixel, by its mean colour).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pxr import UsdShade

from ..scene import Material
from .images import image_mean, srgb_to_linear
from .mtlx import MtlxMaterials
from .reader import Reader, kind_of
from .sources import Constant, OtherNode, PrimvarSource, TextureSource, resolve

DEFAULT_MATERIAL = Material(name="default")       # OpenGL's
PREVIEW_DIFFUSE = (0.18, 0.18, 0.18)              # UsdPreviewSurface's fallback diffuseColor


@dataclass(frozen=True)
class PrimvarColor:
    """A material whose ambient and diffuse come from a primvar of each mesh it is bound to."""
    name: str                  # the primvar, e.g. "displayColor"
    fallback: tuple            # where the mesh lacks it
    scale: float               # (1 - metallic) of the metallic workflow


class Inputs:
    """Reads a surface shader's inputs as constants, through whatever produces each one
    (sources.py): its value, a texture's mean (until textures are sampled per pixel), a primvar
    reader's or another node's fallback. ``sources`` keeps every input not authored as a
    constant, as plain records, for the texture stage."""

    def __init__(self, rd: Reader, material_prim):
        self.rd, self.material = rd, material_prim
        self.sources: dict = {}

    def value(self, shader, name, default):
        src = resolve(self.rd, shader, name, kind_of(default))
        if src is None:
            return default
        if isinstance(src, Constant):
            return src.value
        self.sources[name] = src
        v = None
        if isinstance(src, TextureSource):
            v = self._texture_mean(src)
            if v is not None:
                self.rd.warn(f"textured {name} inputs (their mean colour used: textures are not sampled yet)",
                             self.material)
        elif isinstance(src, OtherNode):
            self.rd.warn(f"inputs fed by {src.ident or 'an unknown'} shader nodes (the node's fallback used)",
                         self.material, src.node)
        if v is None and src.fallback is not None:
            v = np.asarray(src.fallback, np.float64)
        if v is None and isinstance(src, PrimvarSource):
            v = np.zeros(4)                   # UsdPrimvarReader_*'s own fallback is zero (as Storm)
        if v is None:
            return default
        channel = {"r": 0, "g": 1, "b": 2, "a": 3}.get(getattr(src, "channel", "r"), 0)
        if isinstance(default, (int, float)):
            return float(v[min(channel, len(v) - 1)])
        rgb = v[:3] if len(v) >= 3 else np.repeat(v[:1], 3)
        return tuple(float(x) for x in rgb)

    def primvar_reader(self, name):
        """(primvar name, fallback) where input ``name``, already read by ``value``, comes from a
        UsdPrimvarReader, else None."""
        src = self.sources.get(name)
        if not isinstance(src, PrimvarSource):
            return None
        return src.name, None if src.fallback is None else np.asarray(src.fallback, np.float64)

    def _texture_mean(self, src: TextureSource) -> np.ndarray | None:
        """The texture's mean value: scale * decoded texel + bias (SPEC section 7)."""
        c = image_mean(self.rd, self.material, src.resolved, src.asset) if (src.resolved or src.asset) else None
        if c is None:
            return None
        if src.color_space == "sRGB" or (src.color_space == "auto" and _eight_bit_rgb(src.resolved)):
            c = np.concatenate([srgb_to_linear(c[:3]), c[3:]])                 # alpha is not decoded
        return c * np.asarray(src.scale) + np.asarray(src.bias)


def _eight_bit_rgb(path: str) -> bool:
    """SPEC section 7: `auto` decodes 8-bit RGB(A) images and leaves other images raw (a
    package member, `pkg.usdz[tex.exr]`, by the member's name)."""
    name = path[:-1] if path.endswith("]") else path
    return not name.lower().endswith((".exr", ".hdr", ".tif", ".tiff"))


def _surface_shader(material):
    source = material.ComputeSurfaceSource()
    if source and source[0] and source[0].GetIdAttr().Get() == "UsdPreviewSurface":
        return source[0]
    return None


def material_record(rd: Reader, material) -> tuple:
    """(the Material of a bound material prim or None where it has no surface clshade reads,
    its PrimvarColor or None, its inputs that are not constants {name: source}). UsdPreviewSurface as Storm reads it (SPEC section 5): with the
    metallic workflow the diffuse colour is scaled by (1 - metallic); clshade: overrides are
    exact."""
    prim = material.GetPrim()
    shader = _surface_shader(material)
    overrides = {k: rd.value(prim, f"clshade:{k}", kind="float" if k == "shininess" else "color") for k in
                 ("ambient", "diffuse", "specular", "emissive", "shininess")}
    if shader is None and all(v is None for v in overrides.values()):
        rd.warn("materials without a UsdPreviewSurface surface (MaterialX or another shader?): "
                "the default material used", prim)
        return None, None, {}
    sources = {}
    diffuse, emissive, specular, shininess, from_primvar = PREVIEW_DIFFUSE, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 68.0, None
    if shader is not None:
        inputs = Inputs(rd, prim)
        diffuse = tuple(float(x) for x in inputs.value(shader, "diffuseColor", PREVIEW_DIFFUSE))
        emissive = tuple(float(x) for x in inputs.value(shader, "emissiveColor", (0.0, 0.0, 0.0)))
        roughness = float(inputs.value(shader, "roughness", 0.5))
        metallic = float(np.clip(inputs.value(shader, "metallic", 0.0), 0.0, 1.0))
        if int(inputs.value(shader, "useSpecularWorkflow", 0)) == 1:
            specular = tuple(float(x) for x in inputs.value(shader, "specularColor", (0.0, 0.0, 0.0)))
            kd = 1.0
        else:
            specular = tuple(0.04 * (1 - metallic) + c * metallic for c in diffuse)
            kd = 1.0 - metallic                                  # Storm: d *= 1 - metallic
        shininess = (1 - float(np.clip(roughness, 0.0, 1.0))) * 120 + 8      # Storm's mapping
        reader = inputs.primvar_reader("diffuseColor")
        if reader is not None and reader[0] and overrides["diffuse"] is None:
            fallback = (0.0, 0.0, 0.0) if reader[1] is None else tuple(np.resize(reader[1], 3).astype(float))
            from_primvar = PrimvarColor(reader[0], fallback, kd)
        diffuse = tuple(c * kd for c in diffuse)
        sources = inputs.sources
    rec = [diffuse, diffuse, specular, emissive, shininess]
    for i, k in enumerate(("ambient", "diffuse", "specular", "emissive", "shininess")):
        if overrides[k] is not None:
            rec[i] = overrides[k]                  # read as a float or a colour of 3: checked already
    if rec[4] < 0:
        rd.error(prim, "clshade:shininess", f"must not be negative, got {rec[4]}")
    return Material(*rec, vertex_color=from_primvar is not None, name=str(prim.GetPath())), from_primvar, sources


class Materials:
    """Deduplicated Materials; index 0.. in order of first use. ``primvar[i]`` says where a
    material whose colours come from a primvar finds them."""

    def __init__(self, rd):
        self.rd, self.materials, self.index = rd, [], {}
        self.by_path: dict = {}
        self.primvar: dict = {}
        self.sources: dict = {}          # material index -> {input: source}, where not constant
        self.mtlx = None

    def add(self, material: Material, primvar: PrimvarColor | None = None, sources: dict | None = None) -> int:
        sources = sources or {}
        key = (material.values(), primvar, tuple(sorted(sources.items())))
        if key not in self.index:
            self.index[key] = len(self.materials)
            self.materials.append(material)
            if primvar is not None:
                self.primvar[self.index[key]] = primvar
            if sources:
                self.sources[self.index[key]] = dict(sources)
        return self.index[key]

    def bound(self, prim) -> int | None:
        """Material index bound to prim (preview purpose, then all-purpose), or None."""
        mat, rel = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial(UsdShade.Tokens.preview)
        if not mat:
            return self._unresolved(prim, rel)
        path = str(mat.GetPath())
        if path not in self.by_path:
            rec, primvar, sources = material_record(self.rd, mat)
            self.by_path[path] = None if rec is None else self.add(rec, primvar, sources)
        return self.by_path[path]

    def _unresolved(self, prim, rel) -> int | None:
        """A binding whose target does not exist: a MaterialX material (mtlx.py), else none."""
        targets = rel.GetTargets() if rel else []
        if not targets:
            return None
        path = str(targets[0])
        if path not in self.by_path:
            if self.mtlx is None:
                self.mtlx = MtlxMaterials(self.rd)
            rec = self.mtlx.material(prim.GetStage(), targets[0], prim)
            if rec is None and not prim.GetStage().GetPrimAtPath(targets[0]):
                self.rd.warn("bindings to materials that do not exist (the default material used)", prim, path)
            self.by_path[path] = None if rec is None else self.add(rec)
        return self.by_path[path]
