"""MaterialX materials that usd-core cannot compose (it has no `.mtlx` file format plugin).

An asset such as the OpenChessSet references `Pieces_mat.mtlx</MaterialX/Materials>` under a
`Materials` scope and binds `</Piece/Materials/M_Name>`; with usd-core the reference fails and
the bound prim does not exist. Here the binding's target is traced back to that reference,
the `.mtlx` document is read with the MaterialX library (the `materialx` package: it handles
the format's versions, node graphs and file prefixes, which a parser of our own would not),
and its surface shader is mapped onto UsdPreviewSurface's inputs, then onto the lecture's
Material like any other preview surface (materials.py).

Shaders read: `standard_surface` (base, base_color, metalness, specular_roughness, emission,
emission_color; transmission, whose surface is taken to show transmission_color, as glass
looks against a dark ground), `UsdPreviewSurface`, `gltf_pbr` and `open_pbr_surface` (their base colour,
metalness, roughness and emission); an input fed by an `image` or `tiledimage` node is textured
(texture_slots.py: sampled at the mesh's `st`, decoded from sRGB where its colour space says
so; its mean where it is not sampled). Anything else is its default, as below.
"""

from __future__ import annotations

import os

import numpy as np
from pxr import Sdf

from ..scene import Material
from ..scene.materials import preview_surface
from .images import image_mean
from .sources import PrimvarSource, TextureSource
from .texture_slots import preview_slots
from .reader import Reader

# shader category -> {UsdPreviewSurface input: (MaterialX input, its default)}
SHADERS = {
    "standard_surface": {"diffuseColor": ("base_color", (0.8, 0.8, 0.8)), "diffuseWeight": ("base", 1.0),
                         "metallic": ("metalness", 0.0), "roughness": ("specular_roughness", 0.2),
                         "emissiveColor": ("emission_color", (1.0, 1.0, 1.0)), "emissiveWeight": ("emission", 0.0),
                         "transmission": ("transmission", 0.0), "transmissionColor": ("transmission_color", (1.0, 1.0, 1.0))},
    "UsdPreviewSurface": {"diffuseColor": ("diffuseColor", (0.18, 0.18, 0.18)), "metallic": ("metallic", 0.0),
                          "roughness": ("roughness", 0.5), "emissiveColor": ("emissiveColor", (0.0, 0.0, 0.0))},
    "gltf_pbr": {"diffuseColor": ("base_color", (1.0, 1.0, 1.0)), "metallic": ("metallic", 1.0),
                 "roughness": ("roughness", 1.0), "emissiveColor": ("emissive", (0.0, 0.0, 0.0))},
    "open_pbr_surface": {"diffuseColor": ("base_color", (0.8, 0.8, 0.8)), "diffuseWeight": ("base_weight", 1.0),
                         "metallic": ("base_metalness", 0.0), "roughness": ("specular_roughness", 0.3),
                         "emissiveColor": ("emission_color", (1.0, 1.0, 1.0)),
                         "emissiveWeight": ("emission_luminance", 0.0)},
}


def mx_surface(rd: Reader, prim, v: dict, tex: dict, name: str) -> tuple:
    """(Material, textured slots) of a MaterialX surface whose inputs, by their
    UsdPreviewSurface names (SHADERS), are ``v`` and whose textured ones are ``tex``: the one
    mapping of .mtlx documents and of MaterialX networks inside USD."""
    diffuse = np.asarray(v["diffuseColor"], np.float64) * float(v.get("diffuseWeight", 1.0))
    t = float(np.clip(v.get("transmission", 0.0), 0, 1))     # glass: seen as its transmission colour
    diffuse = diffuse * (1 - t) + np.asarray(v.get("transmissionColor", (1.0, 1.0, 1.0)), np.float64) * t
    emissive = np.asarray(v["emissiveColor"], np.float64) * float(v.get("emissiveWeight", 1.0))
    metallic = float(np.clip(v["metallic"], 0, 1))
    surface = preview_surface(diffuse, emissive, metallic=metallic, roughness=v["roughness"])
    weight = float(v.get("diffuseWeight", 1.0))
    slots = preview_slots(rd, prim, {k: s for k, s in tex.items() if k != "transmissionColor"},
                          {"diffuseColor": v["diffuseColor"], "metallic": metallic,
                           "emissiveWeight": float(v.get("emissiveWeight", 1.0))},
                          specular_workflow=False, overrides={}, diffuse_k=(weight * (1 - t),) * 3,
                          diffuse_c=tuple(np.asarray(v.get("transmissionColor", (1.0, 1.0, 1.0)), np.float64) * t))
    return Material(ambient=surface.diffuse, diffuse=surface.diffuse, specular=surface.specular,
                    emissive=surface.emissive, shininess=surface.shininess, name=name), slots


# MaterialX node definitions of the shaders above, as USD names them (info:id)
NODE_DEFS = {f"ND_{category}_surfaceshader": category for category in SHADERS}


def mtlx_source(stage, target: Sdf.Path):
    """(the .mtlx file, the material's name) that a failed reference above ``target`` meant to
    bring in, or None."""
    path = target.GetParentPath()
    while path != Sdf.Path.absoluteRootPath and not path.isEmpty:
        prim = stage.GetPrimAtPath(path)
        for spec in (prim.GetPrimStack() if prim else []):
            refs = spec.referenceList
            for ref in list(refs.explicitItems) + list(refs.prependedItems) + list(refs.appendedItems):
                if ref.assetPath.lower().endswith(".mtlx"):
                    return Sdf.ComputeAssetPathRelativeToLayer(spec.layer, ref.assetPath), target.name
        path = path.GetParentPath()
    return None


class MtlxMaterials:
    """MaterialX documents read once each; materials mapped to the lecture's Material."""

    def __init__(self, rd: Reader):
        self.rd, self.docs = rd, {}
        try:
            import MaterialX
            self.mx = MaterialX
        except ImportError:           # the library is a dependency; without it: the fallback
            self.mx = None

    def material(self, stage, target: Sdf.Path, binding_prim) -> tuple:
        """(the Material or None, its textured slots)"""
        src = mtlx_source(stage, target)
        if src is None or self.mx is None:
            return None, {}
        file, name = src
        doc = self._document(file, binding_prim)
        node = doc.getNode(name) if doc is not None else None
        shaders = self.mx.getShaderNodes(node) if node is not None else []
        if not shaders:
            self.rd.warn("MaterialX materials not found in their documents (the default material used)",
                         binding_prim, f"{name} in {os.path.basename(file)}")
            return None, {}
        shader = shaders[0]
        spec = SHADERS.get(shader.getCategory())
        if spec is None:
            self.rd.warn(f"MaterialX shaders of kind {shader.getCategory()} (the default material used)", binding_prim)
            return None, {}
        self.textures = {}
        v = {k: self._input(shader, mx_name, default, file, binding_prim) for k, (mx_name, default) in spec.items()}
        tex = {k: self.textures[mx] for k, (mx, _) in spec.items() if mx in self.textures}
        return mx_surface(self.rd, binding_prim, v, tex, f"{target} ({os.path.basename(file)})")

    def _document(self, file: str, prim):
        if file not in self.docs:
            doc = None
            try:
                if not os.path.isfile(file):
                    raise OSError("no such file")
                doc = self.mx.createDocument()
                self.mx.readFromXmlFile(doc, file)
            except Exception as e:  # noqa: BLE001  an unreadable document falls back, with a warning
                self.rd.warn("MaterialX documents that cannot be read (the default material used)", prim,
                             f"{file}: {str(e)[:80]}")
                doc = None
            self.docs[file] = doc
        return self.docs[file]

    def _input(self, shader, name, default, file, prim):
        """An input's value: its own, else an image node's mean, else the default."""
        inp = shader.getInput(name)
        if inp is None:
            return default
        node = inp.getConnectedNode()
        if node is None and inp.getConnectedOutput() is not None:
            node = inp.getConnectedOutput().getConnectedNode()
        if node is not None and node.getCategory() in ("image", "tiledimage") and node.getInput("file"):
            f = node.getInput("file")
            path = os.path.join(os.path.dirname(file), f.getResolvedValueString())
            space = "sRGB" if "srgb" in (f.getActiveColorSpace() or "").lower() else "raw"
            c = image_mean(self.rd, prim, path, os.path.basename(path), space)
            if c is None:
                return default
            self.textures[name] = TextureSource(
                node=f"{os.path.basename(file)}:{node.getName()}", asset=path, resolved=path,
                channel="rgb" if isinstance(default, tuple) else "r", wrap=("repeat", "repeat"),
                scale=(1.0,) * 4, bias=(0.0,) * 4, color_space=space, fallback=None, st=PrimvarSource("st", None, node.getName()), transform=None)
            return c[:3] if isinstance(default, tuple) else float(c[0])
        value = inp.getValue() if node is None else None
        where = f"{os.path.basename(file)}:{shader.getName()}.{name}"
        if value is None and node is None and inp.getValueString().strip():
            # MaterialX gives None for a value it cannot parse as the input's type (NaN too)
            self.rd.error(prim, where, f"{inp.getValueString()[:40]!r} is not a finite {inp.getType()}")
        if value is None:
            return default
        try:
            a = np.atleast_1d(np.asarray(list(value) if hasattr(value, "__len__") else value, np.float64))
        except (TypeError, ValueError):
            self.rd.error(prim, where, f"must be a number or colour, got {type(value).__name__} {str(value)[:40]!r}")
        self.rd.check_finite(prim, where, a)
        return tuple(a[:3]) if isinstance(default, tuple) else float(a[0])
