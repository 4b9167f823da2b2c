"""UsdPreviewSurface (and clshade: overrides) -> the lecture's Material, deduplicated.

Every input is resolved to what produces it (UsdShade's value-producing attributes): its own
value, the Material interface input it is connected to, a ``UsdPrimvarReader_*`` (a primvar of
the mesh), or a ``UsdUVTexture`` (read through USD's asset resolver, ``.usdz`` members
included). A textured input's constant is the texture's mean; texture_slots.py turns it into
the binding that the kernels sample per pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pxr import UsdShade

from ..scene import Material
from ..scene.materials import preview_surface
from .images import image_mean
from .mtlx import NODE_DEFS, SHADERS, MtlxMaterials, mx_surface
from .reader import Reader, kind_of
from .sources import Constant, OtherNode, PrimvarSource, TextureSource, resolve
from .texture_slots import preview_slots, start_chains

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
    (sources.py): its value, a texture's mean (the constant where it is not sampled), a primvar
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
            v = self._texture_mean(src)              # the constant where the texture is not sampled
        elif isinstance(src, OtherNode):
            self.rd.warn(f"inputs fed by {src.ident or 'an unknown'} shader nodes (the node's fallback used)",
                         self.material, src.node)
        if v is None and src.fallback is not None:
            v = np.asarray(src.fallback, np.float64)
        if v is None and isinstance(src, TextureSource):
            v = np.array([0.0, 0.0, 0.0, 1.0])        # UsdUVTexture's own fallback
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

    def textures(self) -> dict:
        """{input name: TextureSource} of the inputs read so far that a texture feeds."""
        return {k: v for k, v in self.sources.items() if isinstance(v, TextureSource)}

    def _texture_mean(self, src: TextureSource) -> np.ndarray | None:
        """The texture's mean value: scale * decoded texel + bias (docs/spec.md §7)."""
        c = image_mean(self.rd, self.material, src.resolved, src.asset, src.color_space) if (src.resolved or src.asset) else None
        if c is None:
            return None
        return c * np.asarray(src.scale) + np.asarray(src.bias)


def _surface_shader(material):
    """(the surface shader, its MaterialX category or None for UsdPreviewSurface), as usdview
    asks for it: the ``mtlx`` render context first, then the universal one; (None, None) where
    neither is a surface clshade reads."""
    source = material.ComputeSurfaceSource("mtlx")        # falls back to the universal context
    shader = source[0] if source and source[0] else None
    ident = shader.GetIdAttr().Get() if shader else None
    if ident in NODE_DEFS:
        return shader, NODE_DEFS[ident]
    if ident == "UsdPreviewSurface":
        return shader, None
    return None, None


@dataclass(frozen=True)
class MaterialRecord:
    material: Material | None           # None: no surface that clshade reads
    primvar: PrimvarColor | None        # where its diffuse colour comes from a primvar
    sources: dict                       # its inputs that are not constants {name: source}
    slots: dict                         # its textured slots {TextureSlot: SlotSpec}
    cut: bool = False                   # opacity below opacityThreshold everywhere: not drawn


def material_record(rd: Reader, material) -> MaterialRecord:
    """A bound material prim's record. UsdPreviewSurface as Storm reads it (docs/spec.md §5):
    with the metallic workflow the diffuse colour is scaled by (1 - metallic); clshade:
    overrides are exact; textured inputs become slots (texture_slots.py)."""
    prim = material.GetPrim()
    shader, category = _surface_shader(material)
    if category is not None:
        return _mtlx_record(rd, prim, shader, category)
    overrides = {k: rd.value(prim, f"clshade:{k}", kind="float" if k == "shininess" else "color") for k in
                 ("ambient", "diffuse", "specular", "emissive", "shininess")}
    if shader is None and all(v is None for v in overrides.values()):
        rd.warn("materials without a UsdPreviewSurface surface (MaterialX or another shader?): "
                "the default material used", prim)
        return MaterialRecord(None, None, {}, {})
    sources, slots, cut, alpha = {}, {}, False, 1.0
    diffuse, emissive, specular, shininess, from_primvar = PREVIEW_DIFFUSE, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 68.0, None
    if shader is not None:
        inputs = Inputs(rd, prim)
        diffuse = tuple(float(x) for x in inputs.value(shader, "diffuseColor", PREVIEW_DIFFUSE))
        emissive = tuple(float(x) for x in inputs.value(shader, "emissiveColor", (0.0, 0.0, 0.0)))
        roughness = float(inputs.value(shader, "roughness", 0.5))
        metallic = float(np.clip(inputs.value(shader, "metallic", 0.0), 0.0, 1.0))
        specular_workflow = int(inputs.value(shader, "useSpecularWorkflow", 0)) == 1
        authored_specular = tuple(float(x) for x in inputs.value(shader, "specularColor", (0.0, 0.0, 0.0)))
        surface = preview_surface(diffuse, emissive, metallic=metallic, roughness=roughness,
                                  specular=authored_specular, specular_workflow=specular_workflow)
        specular, shininess, kd = surface.specular, surface.shininess, surface.diffuse_scale
        reader = inputs.primvar_reader("diffuseColor")
        if reader is not None and reader[0] and overrides["diffuse"] is None:
            fallback = (0.0, 0.0, 0.0) if reader[1] is None else tuple(np.resize(reader[1], 3).astype(float))
            from_primvar = PrimvarColor(reader[0], fallback, kd)
        opacity = float(inputs.value(shader, "opacity", 1.0))
        threshold = float(inputs.value(shader, "opacityThreshold", 0.0))
        tex = inputs.textures()
        cut = threshold > 0 and opacity < threshold and "opacity" not in tex and "opacity" not in inputs.sources
        if threshold <= 0 and opacity < 1:
            alpha = float(np.clip(opacity, 0.0, 1.0))         # blended (docs/spec.md §8)
        if threshold <= 0 and "opacity" in inputs.sources and "opacity" not in tex:
            rd.warn("opacity from a primvar without an opacityThreshold: blended with the input's constant "
                    f"value ({opacity:g}) instead", prim)
        slots = preview_slots(rd, prim, tex, {"diffuseColor": diffuse, "metallic": metallic,
                                              "opacityThreshold": threshold},
                              specular_workflow=specular_workflow, overrides=overrides,
                              normal_map=isinstance(resolve(rd, shader, "normal"), TextureSource))
        diffuse = surface.diffuse
        sources = inputs.sources
    rec = [diffuse, diffuse, specular, emissive, shininess]
    for i, k in enumerate(("ambient", "diffuse", "specular", "emissive", "shininess")):
        if overrides[k] is not None:
            rec[i] = overrides[k]                  # read as a float or a colour of 3: checked already
    if rec[4] < 0:
        rd.error(prim, "clshade:shininess", f"must not be negative, got {rec[4]}")
    return MaterialRecord(Material(*rec, vertex_color=from_primvar is not None, name=str(prim.GetPath()),
                                   opacity=alpha),
                          from_primvar, sources, slots, cut)


def _mtlx_record(rd: Reader, prim, shader, category: str) -> MaterialRecord:
    """A MaterialX network inside USD (``outputs:mtlx:surface``): its inputs, through their
    connections, composed with every inherit and override, by the one mapping of mtlx.py."""
    inputs = Inputs(rd, prim)
    spec = SHADERS[category]
    v = {k: inputs.value(shader, mx_name, default) for k, (mx_name, default) in spec.items()}
    tex = {k: inputs.textures()[mx] for k, (mx, _) in spec.items() if mx in inputs.textures()}
    material, slots = mx_surface(rd, prim, v, tex, str(prim.GetPath()))
    for name, value in v.items():
        if not np.all(np.isfinite(np.asarray(value, np.float64))):
            rd.error(shader.GetPrim(), f"inputs:{spec[name][0]}", "is not finite")
    return MaterialRecord(material, None, inputs.sources, slots)


class Materials:
    """Deduplicated Materials; index 0.. in order of first use. ``primvar[i]`` says where a
    material whose colours come from a primvar finds them."""

    def __init__(self, rd, fallback: Material | None = None, cache=None, levels=None):
        self.rd, self.materials, self.index, self.keys = rd, [], {}, []
        self.levels = levels             # an images.LevelBuilder: textured materials start their mip chains
        self.cache = cache               # a range's usd/cache.py RangeCache, or None
        self.varying: set = set()        # material indices whose network may vary over time
        self.trails: list = []           # open trails(): the indices handed out, in order
        self.fallback = fallback or DEFAULT_MATERIAL   # a gprim with neither material nor displayColor
        self.by_path: dict = {}
        self.primvar: dict = {}
        self.sources: dict = {}          # material index -> {input: source}, where not constant
        self.slots: dict = {}            # material index -> {TextureSlot: SlotSpec}, where textured
        self.prims: dict = {}            # material index -> its prim (for messages)
        self.cut: set = set()            # material indices that are not drawn (opacity cutout)
        self.missing_st: dict = {}       # material index -> (a mesh that lacks its st primvar, name)
        self.mtlx = None

    def display_color(self, c: tuple, vertex_color: bool = False) -> Material:
        """The material of a gprim coloured by its displayColor ``c`` (or per vertex): the colour
        as ambient and diffuse, the fallback's specular colour and shininess (usdrecord's)."""
        f = self.fallback
        return Material(ambient=c, diffuse=c, specular=f.specular, shininess=f.shininess, vertex_color=vertex_color,
                        name="displayColor (per vertex)" if vertex_color else f"displayColor{c}")

    def add(self, material: Material, primvar: PrimvarColor | None = None, sources: dict | None = None,
            slots: dict | None = None, prim=None, cut: bool = False) -> int:
        sources, slots = sources or {}, slots or {}
        key = (material.values(), primvar, tuple(sorted(sources.items())), tuple(sorted(slots.items())), cut)
        if key not in self.index:
            i = self.index[key] = len(self.materials)
            self.materials.append(material)
            self.keys.append((material, primvar, sources, slots, prim, cut))
            if primvar is not None:
                self.primvar[i] = primvar
            if sources:
                self.sources[i] = dict(sources)
            if slots:
                self.slots[i] = dict(slots)
                if self.levels is not None and not cut:
                    start_chains(self.rd, slots, prim, self.levels)
            if cut:
                self.cut.add(i)
            self.prims[i] = prim
        return self._handed(self.index[key])

    def _handed(self, i):
        if i is not None:
            for trail in self.trails:
                trail.append(i)
        return i

    def again(self, key: tuple) -> int:
        """A material of another frame's Materials (its ``keys[i]``) as an index of this one: the
        index a fresh read would give it, where the reads before it were the same."""
        return self.add(*key)

    def bound(self, prim) -> int | None:
        """Material index bound to prim (preview purpose, then all-purpose), or None."""
        mat, rel = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial(UsdShade.Tokens.preview)
        if not mat:
            return self._unresolved(prim, rel)
        path = str(mat.GetPath())
        if path not in self.by_path:
            r, static = self._record(mat)
            self.by_path[path] = None if r.material is None else self.add(r.material, r.primvar, r.sources, r.slots,
                                                                           mat.GetPrim(), r.cut)
            if not static and self.by_path[path] is not None:
                self.varying.add(self.by_path[path])
        return self._handed(self.by_path[path])

    def _record(self, mat) -> tuple:
        """(the material's MaterialRecord, whether its network is static): read once a range
        where it is static (usd/cache.py)."""
        from .cache import remembered
        if self.cache is None or not self.cache.network_static(mat.GetPrim()):
            return material_record(self.rd, mat), False
        return remembered(self.rd, self.cache.materials, mat.GetPath(), lambda: material_record(self.rd, mat)), True

    def _unresolved(self, prim, rel) -> int | None:
        """A binding whose target does not exist: a MaterialX material (mtlx.py), else none."""
        targets = rel.GetTargets() if rel else []
        if not targets:
            return None
        path = str(targets[0])
        if path not in self.by_path:
            if self.mtlx is None:
                self.mtlx = MtlxMaterials(self.rd)
            rec, slots = self.mtlx.material(prim.GetStage(), targets[0], prim)
            if rec is None and not prim.GetStage().GetPrimAtPath(targets[0]):
                self.rd.warn("bindings to materials that do not exist (the default material used)", prim, path)
            self.by_path[path] = None if rec is None else self.add(rec, slots=slots, prim=prim)
        return self._handed(self.by_path[path])
