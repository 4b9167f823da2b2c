"""UsdPreviewSurface (and clshade: overrides) -> the lecture's Material, deduplicated."""

from __future__ import annotations

import numpy as np
from pxr import UsdShade

from ..scene import Material
from .reader import Reader

DEFAULT_MATERIAL = Material(name="default")       # OpenGL's


def _texture_mean(rd, tex_shader):
    """Mean linear colour of a UsdUVTexture's image (textures are not sampled per pixel)."""
    asset = tex_shader.GetInput("file").Get(rd.time) if tex_shader.GetInput("file") else None
    path = getattr(asset, "resolvedPath", "") if asset is not None else ""
    if not path:
        return None
    try:
        from PIL import Image
        with Image.open(path) as im:
            im = im.convert("RGB")
            im.thumbnail((64, 64))
            c = np.asarray(im, np.float64).reshape(-1, 3).mean(axis=0) / 255.0
    except Exception:  # unreadable image: the fallback applies
        return None
    space = tex_shader.GetInput("sourceColorSpace")
    if not space or str(space.Get(rd.time) or "auto") != "raw":
        c = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)   # sRGB -> linear
    for name, op in (("scale", np.multiply), ("bias", np.add)):
        inp = tex_shader.GetInput(name)
        if inp and inp.Get(rd.time) is not None:
            c = op(c, np.asarray(inp.Get(rd.time), np.float64)[:3])
    return c


def _input_value(rd, shader, name, default):
    """An input's value, through whatever produces it (UsdShade's value-producing attributes:
    the input itself, or the Material interface input it is connected to). An input fed by a
    UsdUVTexture's output takes the texture's mean colour (its first channel for a float input),
    else the texture's fallback, else the default."""
    inp = shader.GetInput(name)
    if not inp:
        return default
    producers = inp.GetValueProducingAttributes()
    if not producers:
        return default
    attr = producers[0]
    if UsdShade.Output.IsOutput(attr):                  # a node's output: a texture (or not)
        src = UsdShade.Shader(attr.GetPrim())
        v = _texture_mean(rd, src)
        if v is None and src.GetInput("fallback") and src.GetInput("fallback").Get(rd.time) is not None:
            v = np.asarray(src.GetInput("fallback").Get(rd.time), np.float64)
        if v is None:
            return default
        channel = {"r": 0, "g": 1, "b": 2}.get(UsdShade.Utils.GetBaseNameAndType(attr.GetName())[0], 0)
        return float(v[min(channel, len(v) - 1)]) if isinstance(default, (int, float)) else tuple(v[:3])
    v = attr.Get(rd.time)
    if v is None:
        return default
    rd.check_finite(attr.GetPrim(), attr.GetName(), v)
    return v


def _material_record(rd: Reader, material) -> Material | None:
    """The Material of a bound material prim, or None where it has no surface clshade reads."""
    prim = material.GetPrim()
    shader = None
    source = material.ComputeSurfaceSource()
    if source and source[0]:
        shader = source[0]
        if shader.GetIdAttr().Get() != "UsdPreviewSurface":
            shader = None
    overrides = {k: rd.value(prim, f"clshade:{k}") for k in
                 ("ambient", "diffuse", "specular", "emissive", "shininess")}
    if shader is None and all(v is None for v in overrides.values()):
        rd.warn(prim, "no UsdPreviewSurface surface (MaterialX or another shader?): fallback material used")
        return None
    diffuse, emissive, specular, shininess = (0.18, 0.18, 0.18), (0.0, 0.0, 0.0), None, 68.0
    if shader is not None:
        if any(shader.GetInput(n) and shader.GetInput(n).HasConnectedSource() for n in ("diffuseColor", "emissiveColor")):
            rd.warn(prim, "textures are not sampled: their mean colour is used")
        diffuse = tuple(float(x) for x in _input_value(rd, shader, "diffuseColor", (0.18, 0.18, 0.18)))
        emissive = tuple(float(x) for x in _input_value(rd, shader, "emissiveColor", (0.0, 0.0, 0.0)))
        roughness = float(_input_value(rd, shader, "roughness", 0.5))
        metallic = float(_input_value(rd, shader, "metallic", 0.0))
        if int(_input_value(rd, shader, "useSpecularWorkflow", 0)) == 1:
            specular = tuple(float(x) for x in _input_value(rd, shader, "specularColor", (0.0, 0.0, 0.0)))
        else:
            specular = tuple(0.04 * (1 - metallic) + c * metallic for c in diffuse)
        shininess = (1 - roughness) * 120 + 8                 # Storm's mapping
    rec = [diffuse, diffuse, specular or (0.0, 0.0, 0.0), emissive, shininess]
    for i, k in enumerate(("ambient", "diffuse", "specular", "emissive", "shininess")):
        if overrides[k] is not None:
            rec[i] = float(overrides[k]) if k == "shininess" else tuple(float(x) for x in overrides[k])
    if rec[4] < 0:
        rd.error(prim, "clshade:shininess", f"must not be negative, got {rec[4]}")
    return Material(*rec, name=str(prim.GetPath()))


class Materials:
    """Deduplicated Materials; index 0.. in order of first use."""

    def __init__(self, rd):
        self.rd, self.materials, self.index = rd, [], {}
        self.by_path: dict = {}

    def add(self, material: Material) -> int:
        key = material.values()
        if key not in self.index:
            self.index[key] = len(self.materials)
            self.materials.append(material)
        return self.index[key]

    def bound(self, prim) -> int | None:
        """Material index bound to prim (preview purpose, then all-purpose), or None."""
        mat, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial(UsdShade.Tokens.preview)
        if not mat:
            return None
        path = str(mat.GetPath())
        if path not in self.by_path:
            rec = _material_record(self.rd, mat)
            self.by_path[path] = None if rec is None else self.add(rec)
        return self.by_path[path]
