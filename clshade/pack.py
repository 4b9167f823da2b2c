"""The records the host packs for the kernels (layouts in layout.py, mirroring kernels/defs.h):
float64 values from the scene, saturated to the kernels' precision."""

from __future__ import annotations

import numpy as np

from . import fogtables
from .layout import FogRecord, FrameParams, LightRecord, MaterialRecord
from .scene import SceneBuffers


def saturate(a: np.ndarray, real) -> np.ndarray:
    """float64 records in the kernels' precision, finite values beyond its range saturated to
    its largest (SPEC: a finite input never becomes Inf)."""
    big = float(np.finfo(real).max)
    return np.clip(a, -big, big).astype(real)


def pack_materials(scene: SceneBuffers, real) -> np.ndarray:
    """Materials as MaterialRecord rows."""
    R = MaterialRecord
    m = np.zeros((len(scene.mat_diffuse), R.STRIDE), np.float64)
    m[:, R.AMBIENT:R.AMBIENT + 3] = scene.mat_ambient
    m[:, R.DIFFUSE:R.DIFFUSE + 3] = scene.mat_diffuse
    m[:, R.SPECULAR:R.SPECULAR + 3] = scene.mat_specular
    m[:, R.EMISSIVE:R.EMISSIVE + 3] = scene.mat_emissive
    m[:, R.SHININESS] = scene.mat_shininess
    m[:, R.VERTEX_COLOR] = scene.mat_vertex_color
    return saturate(m, real)


def pack_lights(scene: SceneBuffers, real) -> np.ndarray:
    """Lights as LightRecord rows, positions relative to the eye (float64 before the cast)."""
    R = LightRecord
    L = np.zeros((max(scene.num_lights, 1), R.STRIDE), np.float64)
    n = scene.num_lights
    if n:
        L[:n, R.POSITION:R.POSITION + 3] = scene.light_position - scene.camera.eye
        L[:n, R.DIRECTION:R.DIRECTION + 3] = scene.light_direction
        L[:n, R.AMBIENT:R.AMBIENT + 3] = scene.light_ambient
        L[:n, R.DIFFUSE:R.DIFFUSE + 3] = scene.light_diffuse
        L[:n, R.SPECULAR:R.SPECULAR + 3] = scene.light_specular
        L[:n, R.ATTENUATION:R.ATTENUATION + 3] = scene.light_attenuation
        half = np.radians(scene.light_spot_cutoff.astype(np.float64)) / 2
        L[:n, R.SPOT_TMAX] = 2 * np.sin(half) ** 2          # 1 - cos(cutoff), without cancellation
        L[:n, R.SPOT_EXPONENT] = scene.light_spot_exponent
    return saturate(L, real)


def pack_fog(scene: SceneBuffers, real) -> tuple[np.ndarray, int]:
    """(the FogRecord, table size; 0 = exact)."""
    R = FogRecord
    fog = scene.settings.fog
    z0, z1 = fogtables.table_range(scene.camera, fog)
    big = float(np.finfo(real).max)
    span = float(fog.end) - float(fog.start)
    p = np.zeros(R.STRIDE, np.float64)
    p[R.COLOR:R.COLOR + 3] = fog.color
    p[R.START], p[R.END], p[R.DENSITY] = fog.start, fog.end, fog.density
    p[R.TABLE_Z0], p[R.TABLE_Z1] = z0, z1
    p[R.LINEAR_SCALE] = 0.0 if span == 0 else float(np.clip(1.0 / span, -big, big))
    return saturate(p, real), fogtables.resolved_table_size(scene.camera, fog)


def exposure_scale(ev: float) -> float:
    """2^EV, saturated to float32's range (a finite exposure never gives Inf)."""
    return float(2.0 ** float(np.clip(ev, -149.0, 127.0)))


def pack_params(scene: SceneBuffers, real) -> np.ndarray:
    """The FrameParams record."""
    R = FrameParams
    p = np.zeros(R.STRIDE, np.float64)
    p[R.GLOBAL_AMBIENT:R.GLOBAL_AMBIENT + 3] = scene.settings.global_ambient
    p[R.FORWARD:R.FORWARD + 3] = scene.camera.forward
    p[R.BACKGROUND:R.BACKGROUND + 3] = scene.settings.background
    p[R.EXPOSURE] = exposure_scale(scene.settings.exposure)
    return saturate(p, real)
