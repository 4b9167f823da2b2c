"""A light and a material as the lecture defines them, and their packing into SceneBuffers'
flat arrays. The USD loader and the tests make them alike."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .enums import LightType

F32_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True)
class Light:
    """One light as the lecture defines it; made by the USD loader and by tests alike, packed
    into SceneBuffers by ``light_arrays``."""
    type: LightType
    position: tuple = (0.0, 0.0, 0.0)
    direction: tuple = (0.0, 0.0, -1.0)
    ambient: tuple = (0.0, 0.0, 0.0)
    diffuse: tuple = (1.0, 1.0, 1.0)
    specular: tuple = (1.0, 1.0, 1.0)
    attenuation: tuple = (1.0, 0.0, 0.0)
    spot_cutoff: float = 180.0
    spot_exponent: float = 0.0
    path: str = ""                # where it came from (a prim path), for messages and `info`


@dataclass(frozen=True)
class Material:
    """One material as the lecture defines it; defaults are OpenGL's. Made by the USD loader
    and by tests alike, packed into SceneBuffers by ``material_arrays``."""
    ambient: tuple = (0.2, 0.2, 0.2)
    diffuse: tuple = (0.8, 0.8, 0.8)
    specular: tuple = (0.0, 0.0, 0.0)
    emissive: tuple = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    vertex_color: bool = False    # ambient and diffuse come from the vertex colours
    name: str = ""                # where it came from (a material path), for `info`
    opacity: float = 1.0          # below 1: blended over what lies behind (docs/spec.md §8)

    def values(self) -> tuple:
        """What makes two materials the same (the name aside)."""
        return (tuple(self.ambient), tuple(self.diffuse), tuple(self.specular), tuple(self.emissive),
                float(self.shininess), bool(self.vertex_color), float(self.opacity))


def _f32(values) -> np.ndarray:
    """float32, saturated: a finite value beyond float32's range becomes its largest, not Inf."""
    return np.clip(np.asarray(values, np.float64), -F32_MAX, F32_MAX).astype(np.float32)


def material_arrays(materials) -> dict:
    """The SceneBuffers fields mat_* of a list of Materials."""
    m = list(materials)
    rgb = lambda attr: _f32([getattr(x, attr) for x in m]).reshape(-1, 3)  # noqa: E731
    return dict(mat_ambient=rgb("ambient"), mat_diffuse=rgb("diffuse"), mat_specular=rgb("specular"),
                mat_emissive=rgb("emissive"), mat_shininess=_f32([x.shininess for x in m]),
                mat_vertex_color=np.array([x.vertex_color for x in m], np.uint8),
                mat_opacity=np.clip(_f32([x.opacity for x in m]), 0, 1).astype(np.float32))


def light_arrays(lights) -> dict:
    """The SceneBuffers fields light_* of a list of Lights, in the order given (SceneBuffers
    wants directional, then point, then spot), directions made unit."""
    L = list(lights)

    def col(attr, dtype, cols=3):
        if not L:
            return np.zeros((0, cols) if cols else (0,), dtype)
        values = [getattr(x, attr) for x in L]
        return _f32(values) if dtype == np.float32 else np.array(values, dtype)
    direction = col("direction", np.float64)
    if L:
        norm = np.linalg.norm(direction, axis=1, keepdims=True)
        direction = np.where(norm > 0, direction / np.where(norm > 0, norm, 1), (0.0, 0.0, -1.0))
    return dict(light_type=np.array([int(x.type) for x in L], np.uint8), light_position=col("position", np.float64),
                light_direction=direction, light_ambient=col("ambient", np.float32),
                light_diffuse=col("diffuse", np.float32), light_specular=col("specular", np.float32),
                light_attenuation=col("attenuation", np.float32),
                light_spot_cutoff=col("spot_cutoff", np.float32, None),
                light_spot_exponent=col("spot_exponent", np.float32, None))
