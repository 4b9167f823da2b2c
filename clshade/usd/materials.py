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

DEFAULT_MATERIAL = Material(name="default")       # OpenGL's
PREVIEW_DIFFUSE = (0.18, 0.18, 0.18)              # UsdPreviewSurface's fallback diffuseColor


@dataclass(frozen=True)
class PrimvarColor:
    """A material whose ambient and diffuse come from a primvar of each mesh it is bound to."""
    name: str                  # the primvar, e.g. "displayColor"
    fallback: tuple            # where the mesh lacks it
    scale: float               # (1 - metallic) of the metallic workflow


def read_texture_mean(rd: Reader, shader, file_input) -> np.ndarray | None:
    """Mean colour (RGBA in [0, 1], not yet decoded) of a UsdUVTexture's image; None (with a
    warning naming the file) where it cannot be read."""
    asset = file_input.Get(rd.time)
    path = getattr(asset, "resolvedPath", "") or ""
    name = getattr(asset, "path", "") or str(asset)
    return image_mean(rd, shader.GetPrim(), path, name)


class Inputs:
    """Reads a surface shader's inputs through whatever produces each one."""

    def __init__(self, rd: Reader, material_prim):
        self.rd, self.material = rd, material_prim

    def producer(self, shader, name):
        """The attribute that produces input ``name``: an input's value or a node's output."""
        inp = shader.GetInput(name)
        if not inp:
            return None
        producers = inp.GetValueProducingAttributes()
        return producers[0] if producers else None

    def value(self, shader, name, default):
        """A constant for the input: its value, a texture's mean, a primvar reader's fallback."""
        attr = self.producer(shader, name)
        if attr is None:
            return default
        if UsdShade.Output.IsOutput(attr):
            return self._node_value(UsdShade.Shader(attr.GetPrim()), attr, name, default)
        v = attr.Get(self.rd.time)
        if v is None:
            return default
        if kind_of(default) is not None:                   # a float, colour, int: checked, or refused
            v = self.rd.coerce(attr.GetPrim(), attr.GetName(), v, kind_of(default))
        self.rd.check_finite(attr.GetPrim(), attr.GetName(), v)
        return v

    def primvar_reader(self, shader, name):
        """(primvar name, fallback) where input ``name`` comes from a UsdPrimvarReader, else None."""
        attr = self.producer(shader, name)
        if attr is None or not UsdShade.Output.IsOutput(attr):
            return None
        node = UsdShade.Shader(attr.GetPrim())
        if not str(node.GetIdAttr().Get() or "").startswith("UsdPrimvarReader"):
            return None
        varname = self.value(node, "varname", None)
        return (str(varname) if varname else None), self._fallback(node)

    def _fallback(self, node):
        inp = node.GetInput("fallback")
        v = inp.Get(self.rd.time) if inp else None
        return None if v is None else np.atleast_1d(np.asarray(v, np.float64))

    def _node_value(self, node, output, name, default):
        rd, ident = self.rd, str(node.GetIdAttr().Get() or "")
        v = None
        if ident == "UsdUVTexture":
            v = self._texture(node)
            if v is not None:
                rd.warn(f"textured {name} inputs (their mean colour used: textures are not sampled yet)",
                        self.material)
        elif ident.startswith("UsdPrimvarReader"):
            v = None                                   # per mesh (diffuseColor), else the fallback
        else:
            rd.warn(f"inputs fed by {ident or 'an unknown'} shader nodes (the node's fallback used)", node.GetPrim())
        if v is None:
            v = self._fallback(node)
        if v is None:
            return default
        channel = {"r": 0, "g": 1, "b": 2, "a": 3}.get(UsdShade.Utils.GetBaseNameAndType(output.GetName())[0], 0)
        if isinstance(default, (int, float)):
            return float(v[min(channel, len(v) - 1)])
        rgb = v[:3] if len(v) >= 3 else np.repeat(v[:1], 3)
        return tuple(float(x) for x in rgb)

    def _texture(self, node) -> np.ndarray | None:
        """A UsdUVTexture's mean value: scale * decoded texel + bias (SPEC section 7)."""
        file_input = node.GetInput("file")
        if not file_input or file_input.Get(self.rd.time) is None:
            return None
        c = read_texture_mean(self.rd, node, file_input)
        if c is None:
            return None
        space = node.GetInput("sourceColorSpace")
        if not space or str(space.Get(self.rd.time) or "auto") != "raw":
            c = np.concatenate([srgb_to_linear(c[:3]), c[3:]])                 # alpha is not decoded
        for attr, op in (("scale", np.multiply), ("bias", np.add)):
            inp = node.GetInput(attr)
            if inp and inp.Get(self.rd.time) is not None:
                c = op(c, np.resize(np.asarray(inp.Get(self.rd.time), np.float64), 4))
        return c


def _surface_shader(material):
    source = material.ComputeSurfaceSource()
    if source and source[0] and source[0].GetIdAttr().Get() == "UsdPreviewSurface":
        return source[0]
    return None


def material_record(rd: Reader, material) -> tuple:
    """(the Material of a bound material prim or None where it has no surface clshade reads,
    its PrimvarColor or None). UsdPreviewSurface as Storm reads it (SPEC section 5): with the
    metallic workflow the diffuse colour is scaled by (1 - metallic); clshade: overrides are
    exact."""
    prim = material.GetPrim()
    shader = _surface_shader(material)
    overrides = {k: rd.value(prim, f"clshade:{k}", kind="float" if k == "shininess" else "color") for k in
                 ("ambient", "diffuse", "specular", "emissive", "shininess")}
    if shader is None and all(v is None for v in overrides.values()):
        rd.warn("materials without a UsdPreviewSurface surface (MaterialX or another shader?): "
                "the default material used", prim)
        return None, None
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
        reader = inputs.primvar_reader(shader, "diffuseColor")
        if reader is not None and reader[0] and overrides["diffuse"] is None:
            fallback = diffuse if reader[1] is None else tuple(np.resize(reader[1], 3).astype(float))
            from_primvar = PrimvarColor(reader[0], fallback, kd)
        diffuse = tuple(c * kd for c in diffuse)
    rec = [diffuse, diffuse, specular, emissive, shininess]
    for i, k in enumerate(("ambient", "diffuse", "specular", "emissive", "shininess")):
        if overrides[k] is not None:
            rec[i] = float(overrides[k]) if k == "shininess" else _rgb(rd, prim, f"clshade:{k}", overrides[k])
    if rec[4] < 0:
        rd.error(prim, "clshade:shininess", f"must not be negative, got {rec[4]}")
    return Material(*rec, vertex_color=from_primvar is not None, name=str(prim.GetPath())), from_primvar


def _rgb(rd, prim, name, v) -> tuple:
    a = np.atleast_1d(np.asarray(v, np.float64))
    if a.shape != (3,):
        rd.error(prim, name, f"must be a colour of 3 components, got {len(a)}")
    return tuple(float(x) for x in a)


class Materials:
    """Deduplicated Materials; index 0.. in order of first use. ``primvar[i]`` says where a
    material whose colours come from a primvar finds them."""

    def __init__(self, rd):
        self.rd, self.materials, self.index = rd, [], {}
        self.by_path: dict = {}
        self.primvar: dict = {}
        self.mtlx = None

    def add(self, material: Material, primvar: PrimvarColor | None = None) -> int:
        key = (material.values(), primvar)
        if key not in self.index:
            self.index[key] = len(self.materials)
            self.materials.append(material)
            if primvar is not None:
                self.primvar[self.index[key]] = primvar
        return self.index[key]

    def bound(self, prim) -> int | None:
        """Material index bound to prim (preview purpose, then all-purpose), or None."""
        mat, rel = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial(UsdShade.Tokens.preview)
        if not mat:
            return self._unresolved(prim, rel)
        path = str(mat.GetPath())
        if path not in self.by_path:
            rec, primvar = material_record(self.rd, mat)
            self.by_path[path] = None if rec is None else self.add(rec, primvar)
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
