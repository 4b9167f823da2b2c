"""What produces a shader input: a constant, a primvar of the mesh, a texture, or another node.

    src = resolve(rd, shader, "diffuseColor")

follows UsdShade's value-producing attributes (the input itself, a connection to the Material's
interface, a node's output) and describes the producer as plain data: no ``pxr`` object is kept,
so the texture stage (docs/spec.md §7) can be built on these records alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pxr import UsdShade

from .reader import Reader

WRAPS = ("repeat", "mirror", "clamp", "black", "useMetadata")
COLOR_SPACES = ("auto", "sRGB", "raw")


@dataclass(frozen=True)
class Constant:
    value: object                   # as authored (the caller checks its kind)
    attr: str                       # where it was authored: prim path and attribute


@dataclass(frozen=True)
class PrimvarSource:
    """A UsdPrimvarReader_*: the mesh's primvar ``name``, else ``fallback``."""
    name: str | None
    fallback: tuple | None
    node: str


@dataclass(frozen=True)
class TextureSource:
    """A UsdUVTexture, sampled at the ``st`` primvar through an optional UsdTransform2d."""
    node: str
    asset: str                      # the path as authored
    resolved: str                   # as USD's asset resolver finds it ('' where it does not)
    channel: str                    # the output connected: r, g, b, a or rgb
    wrap: tuple                     # (wrapS, wrapT)
    scale: tuple                    # 4 floats
    bias: tuple                     # 4 floats
    color_space: str                # auto | sRGB | raw
    fallback: tuple | None          # 4 floats, where the image cannot be read
    st: PrimvarSource | None        # where the coordinates come from (None: st_constant)
    transform: tuple | None         # UsdTransform2d: (scale (2), rotation in degrees, translation (2))
    st_constant: tuple = (0.0, 0.0)  # inputs:st where nothing is connected (UsdUVTexture: (0, 0))


@dataclass(frozen=True)
class OtherNode:
    """A node clshade does not evaluate: its fallback stands in."""
    node: str
    ident: str
    fallback: tuple | None


def _producer(shader, name):
    inp = shader.GetInput(name)
    if not inp:
        return None
    producers = inp.GetValueProducingAttributes()
    return producers[0] if producers else None


def _node_input(rd: Reader, node, name, default, kind):
    """A node's own parameter (a texture's scale or wrap, a reader's varname), through its
    producer (interface connections included), checked. A parameter connected to another
    node's output is not evaluated (nor by Storm, which reads these as values): its default is
    used, with a warning, and a node connected to itself cannot loop."""
    attr = _producer(node, name)
    if attr is not None and UsdShade.Output.IsOutput(attr):
        rd.warn("shader parameters connected to a node's output (not evaluated; the default used)",
                node.GetPrim(), f"inputs:{name}")
        return default
    src = resolve(rd, node, name, kind)
    return src.value if isinstance(src, Constant) else default


def _fallback(rd: Reader, node):
    inp = node.GetInput("fallback")
    v = inp.Get(rd.time) if inp else None
    if v is None:
        return None
    a = np.atleast_1d(np.asarray(v, np.float64))
    rd.check_finite(node.GetPrim(), "inputs:fallback", a)
    return tuple(float(x) for x in a)


def resolve(rd: Reader, shader, name, kind: str | None = None):
    """The producer of input ``name`` of ``shader``, or None where nothing produces it; a
    constant is checked for ``kind`` (float, int, color, ...) and finiteness, or refused."""
    attr = _producer(shader, name)
    if attr is None:
        return None
    if not UsdShade.Output.IsOutput(attr):
        v = attr.Get(rd.time)
        if v is None:
            return None
        if kind is not None:
            v = rd.coerce(attr.GetPrim(), attr.GetName(), v, kind)
        rd.check_finite(attr.GetPrim(), attr.GetName(), v)
        return Constant(v, f"{attr.GetPrim().GetPath()}.{attr.GetName()}")
    node = UsdShade.Shader(attr.GetPrim())
    ident = str(node.GetIdAttr().Get() or "")
    output = UsdShade.Utils.GetBaseNameAndType(attr.GetName())[0]
    if ident.startswith("UsdPrimvarReader"):
        return _primvar(rd, node)
    if ident == "UsdUVTexture":
        return _texture(rd, node, output)
    return OtherNode(str(node.GetPath()), ident, _fallback(rd, node))


def _primvar(rd: Reader, node) -> PrimvarSource:
    varname = _node_input(rd, node, "varname", None, "token")
    return PrimvarSource(str(varname) if varname else None, _fallback(rd, node), str(node.GetPath()))


def _token(rd, node, name, default, allowed):
    v = _node_input(rd, node, name, default, "token")
    if v not in allowed:
        rd.error(node.GetPrim(), f"inputs:{name}", f"must be one of {', '.join(allowed)}, got {v!r}")
    return v


def _texture(rd: Reader, node, output: str) -> TextureSource:
    file_attr = _producer(node, "file")               # the Material's interface input, where connected
    asset = file_attr.Get(rd.time) if file_attr is not None and not UsdShade.Output.IsOutput(file_attr) else None
    resolved = getattr(asset, "resolvedPath", "") or ""
    authored = getattr(asset, "path", "") or ("" if asset is None else str(asset))
    four = lambda name, default: tuple(float(x) for x in np.resize(  # noqa: E731
        np.asarray(_node_input(rd, node, name, default, "float4"), np.float64), 4))
    st = None
    transform = None
    st_constant = (0.0, 0.0)
    st_attr = _producer(node, "st")
    if st_attr is not None and not UsdShade.Output.IsOutput(st_attr):
        st_constant = tuple(float(x) for x in _node_input(rd, node, "st", (0.0, 0.0), "float2"))
    if st_attr is not None and UsdShade.Output.IsOutput(st_attr):
        st_node = UsdShade.Shader(st_attr.GetPrim())
        if str(st_node.GetIdAttr().Get() or "") == "UsdTransform2d":
            transform = (tuple(_node_input(rd, st_node, "scale", (1.0, 1.0), "float2")),
                         float(_node_input(rd, st_node, "rotation", 0.0, "float")),
                         tuple(_node_input(rd, st_node, "translation", (0.0, 0.0), "float2")))
            inner = _producer(st_node, "in")
            st_node = UsdShade.Shader(inner.GetPrim()) if inner is not None and UsdShade.Output.IsOutput(inner) else None
        if st_node is not None and str(st_node.GetIdAttr().Get() or "").startswith("UsdPrimvarReader"):
            st = _primvar(rd, st_node)
    return TextureSource(
        node=str(node.GetPath()), asset=authored, resolved=resolved, channel=output,
        wrap=(_token(rd, node, "wrapS", "useMetadata", WRAPS), _token(rd, node, "wrapT", "useMetadata", WRAPS)),
        scale=four("scale", (1.0, 1.0, 1.0, 1.0)), bias=four("bias", (0.0, 0.0, 0.0, 0.0)),
        color_space=_token(rd, node, "sourceColorSpace", "auto", COLOR_SPACES),
        fallback=_fallback(rd, node), st=st, transform=transform, st_constant=st_constant)
