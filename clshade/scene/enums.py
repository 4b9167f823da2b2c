"""The enums of a scene. Their values are the kernels' #defines (clshade/opencl/cl/defs.h);
tests/scene/test_enums.py checks that the two agree."""

from __future__ import annotations

import enum


class LightType(enum.IntEnum):
    DIRECTIONAL = 0
    POINT = 1
    SPOT = 2


class ShadingMode(enum.IntEnum):
    FLAT = 0
    GOURAUD = 1
    PHONG = 2


class LightModel(enum.IntEnum):
    LECTURE = 0
    OPENGL = 1


class FogMode(enum.IntEnum):
    NONE = 0
    LINEAR = 1
    EXP = 2
    EXP2 = 3


class FogDistance(enum.IntEnum):
    DEPTH = 0
    RADIAL = 1


class FogEvaluation(enum.IntEnum):
    PIXEL = 0
    VERTEX = 1


class Projection(enum.IntEnum):
    PERSPECTIVE = 0
    ORTHOGRAPHIC = 1


class Transparency(enum.IntEnum):
    """How translucent surfaces (opacity < 1, no threshold) are composited (docs/spec.md §8):
    exact sorts every layer per pixel (depth peeling); layers keeps the nearest N."""
    EXACT = 0
    LAYERS = 1


class CullStyle(enum.IntEnum):
    """Storm's cull styles (Python only: applied to the scene's triangles by ``with_cull_style``)."""
    BACK_UNLESS_DOUBLE_SIDED = 0
    NOTHING = 1
    BACK = 2
    FRONT = 3


def cull_style_from_name(name: str) -> CullStyle:
    """Storm's spelling: nothing | back | front | backUnlessDoubleSided."""
    by_name = {s.name.replace("_", "").lower(): s for s in CullStyle}
    key = name.replace("_", "").replace("-", "").lower()
    if key not in by_name:
        raise ValueError(f"{name!r} is not one of nothing, back, front, backUnlessDoubleSided")
    return by_name[key]


class Display(enum.IntEnum):
    """The display transform: none writes the equation's clamped value, srgb encodes it."""
    NONE = 0
    SRGB = 1


def enum_from_name(kind: type[enum.IntEnum], name: str) -> enum.IntEnum:
    """enum_from_name(FogMode, "exp2") -> FogMode.EXP2; ValueError on a bad name."""
    try:
        return kind[name.upper()]
    except KeyError:
        choices = ", ".join(m.name.lower() for m in kind)
        raise ValueError(f"{name!r} is not one of {choices}") from None
