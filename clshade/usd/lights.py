"""UsdLux lights -> the lecture's Light (docs/spec.md §5); dome lights -> global ambient.

UsdLux intensities are physical; Storm's UsdPreviewSurface divides Lambert by pi, so a light's
colour is color * intensity * 2^exposure (* area unless normalized) / pi: a real asset lit by
its own lights gets the brightness Storm gives it. clshade: overrides stay exact."""

from __future__ import annotations

import math

import numpy as np
from pxr import Usd, UsdGeom, UsdLux

from ..scene.lights import exposure_scale
from ..scene import F32_MAX, Light, LightType
from ..scene.dome import DomeMap, shrink
from .images import environment
from .reader import Reader

LIGHT_TYPES = {"DistantLight", "SphereLight", "DiskLight", "RectLight", "DomeLight",
               "CylinderLight", "GeometryLight", "PortalLight", "PluginLight", "DomeLight_1"}
ONE_SIDED = ("RectLight", "DiskLight")
ONE_LIGHT = ("DistantLight", "SphereLight", "DiskLight", "RectLight")   # a light of the equation each
ONE_SIDED_CONE = 90.0          # Storm's shaping cone angle where none is authored: the half-space


def _light_area(rd, prim, typ) -> float:
    if typ == "SphereLight":
        if rd.value(prim, "treatAsPoint", False):
            return 1.0
        r = float(rd.value(prim, "inputs:radius", 0.5, names=("radius",)))
        area = math.pi * r * r
    elif typ == "DiskLight":
        r = float(rd.value(prim, "inputs:radius", 0.5, names=("radius",)))
        area = math.pi * r * r
    elif typ == "RectLight":
        area = float(rd.value(prim, "inputs:width", 1.0, names=("width",))) * float(
            rd.value(prim, "inputs:height", 1.0, names=("height",)))
    elif typ == "DistantLight":
        angle = math.radians(float(rd.value(prim, "inputs:angle", 0.53, names=("angle",))))
        area = 2 * math.pi * (1 - math.cos(angle / 2))
    else:
        area = 1.0
    return area if area > 0 else 1.0


def read_lights(rd: Reader, stage, global_ambient, cache=None) -> tuple[list, tuple, tuple]:
    """(the stage's visible lights as Lights, global ambient plus the untextured dome lights'
    radiance, the textured dome lights as DomeMaps). A dome lights a Lambert surface with its
    irradiance: uniform, E / pi = its radiance, which enters as global ambient does; textured,
    by the normal (clshade/scene/dome.py). ``cache`` (usd/cache.py RangeCache): a range's lights
    that do not vary, read once."""
    lights, dome, maps = [], np.zeros(3), []
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        typ = str(prim.GetPrimTypeInfo().GetSchemaTypeName())
        if typ not in LIGHT_TYPES and not prim.HasAPI(UsdLux.LightAPI):
            continue
        if typ in ONE_LIGHT:
            light = (cache.light(prim, lambda prim=prim, typ=typ: _one_light(rd, prim, typ)) if cache is not None
                     else _one_light(rd, prim, typ))
            if light is not None:
                lights.append(light)
            continue
        if UsdGeom.Imageable(prim) and UsdGeom.Imageable(prim).ComputeVisibility(rd.time) == UsdGeom.Tokens.invisible:
            continue
        radiance = _radiance(rd, prim)
        if typ == "DomeLight" or typ == "DomeLight_1":
            latlong = _dome_texture(rd, prim)
            if latlong is None:
                dome += radiance
            else:
                maps.append(DomeMap(shrink(latlong) * radiance, _dome_rotation(rd, stage, prim, typ),
                                    str(prim.GetPath())))
            continue
        rd.warn(f"lights of type {typ} are not supported (skipped)", prim)
    return lights, tuple(float(x) for x in np.asarray(global_ambient) + dome), tuple(maps)


def _one_light(rd: Reader, prim, typ: str):
    """A visible distant, sphere, disk or rect light as the lecture's Light (None: invisible)."""
    if UsdGeom.Imageable(prim) and UsdGeom.Imageable(prim).ComputeVisibility(rd.time) == UsdGeom.Tokens.invisible:
        return None
    return _lecture(rd, prim, typ, _radiance(rd, prim))


def _radiance(rd: Reader, prim) -> np.ndarray:
    """color * intensity * 2^exposure (times the blackbody colour where enabled)."""
    color = np.array(rd.color(prim, "inputs:color", (1.0, 1.0, 1.0), names=("color",)))
    intensity = float(rd.value(prim, "inputs:intensity", 1.0, names=("intensity",)))
    exposure = float(rd.value(prim, "inputs:exposure", 0.0, names=("exposure",)))
    if rd.value(prim, "inputs:enableColorTemperature", False, names=("enableColorTemperature",)):
        kelvin = float(rd.value(prim, "inputs:colorTemperature", 6500.0, names=("colorTemperature",)))
        color = color * np.array(UsdLux.BlackbodyTemperatureAsRgb(kelvin), np.float64)
    with np.errstate(over="ignore", invalid="ignore"):     # saturated below, never Inf
        return np.nan_to_num(color * intensity * exposure_scale(exposure), nan=0.0, posinf=F32_MAX)


def _lecture(rd: Reader, prim, typ: str, radiance: np.ndarray) -> Light:
    if not rd.value(prim, "inputs:normalize", False, names=("normalize",)):
        with np.errstate(over="ignore"):
            radiance = radiance * _light_area(rd, prim, typ)
    radiance = np.minimum(np.nan_to_num(radiance, posinf=F32_MAX) / math.pi, F32_MAX)  # Storm's Lambert: 1/pi
    return lecture_light(rd, prim, typ, radiance)


def _dome_texture(rd: Reader, prim):
    """The dome's lat-long texture as linear RGB, or None (no texture, or one that cannot be read)."""
    attr = prim.GetAttribute("inputs:texture:file") or prim.GetAttribute("texture:file")
    asset = attr.Get(rd.time) if attr else None
    if asset is None or not asset.path:
        return None
    fmt = rd.value(prim, "inputs:texture:format", "automatic", names=("texture:format",), kind="token")
    if str(fmt) not in ("automatic", "latlong"):
        rd.warn("dome textures that are not lat-long (their colour used)", prim, str(fmt))
        return None
    return environment(rd, prim, asset.resolvedPath or "", asset.path)


def _dome_rotation(rd: Reader, stage, prim, typ: str) -> np.ndarray:
    """(3, 3) dome-local directions to world: the dome's own rotation (its scale taken out), and
    for DomeLight_1 with poleAxis "Z" or "scene" on a Z-up stage, +Y turned to +Z first."""
    M = np.asarray(rd.local_to_world(prim), np.float64)[:3, :3]
    M = M / np.maximum(np.linalg.norm(M, axis=1, keepdims=True), 1e-300)
    if typ == "DomeLight_1":
        pole = str(rd.value(prim, "poleAxis", "scene", kind="token"))
        if pole == "Z" or (pole == "scene" and UsdGeom.GetStageUpAxis(stage) == "Z"):
            M = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]) @ M
    return M


def lecture_light(rd: Reader, prim, typ: str, radiance: np.ndarray) -> Light:
    """One UsdLux light as the lecture's Light: position and direction from its transform,
    spot from ShapingAPI's cone, colours from its radiance; clshade: attributes override."""
    M = rd.local_to_world(prim)
    direction = np.array([0.0, 0.0, -1.0]) @ M[:3, :3]
    norm = np.linalg.norm(direction)
    direction = direction / norm if norm > 0 else np.array([0.0, 0.0, -1.0])
    kind = LightType.DIRECTIONAL if typ == "DistantLight" else LightType.POINT
    cutoff, exponent = 180.0, 0.0
    cone = rd.value(prim, "inputs:shaping:cone:angle", None, names=("shaping:cone:angle",), kind="float")
    focus = float(rd.value(prim, "inputs:shaping:focus", 0.0, names=("shaping:focus",)))
    if typ in ONE_SIDED:
        # UsdLux: rect and disk lights emit from one side, along -Z. Storm (hdSt/light.cpp)
        # draws them as spot lights along -Z, cone = the shaping cone angle (90: the half-space)
        kind, cutoff, exponent = LightType.SPOT, ONE_SIDED_CONE if cone is None else float(cone), max(focus, 0.0)
    elif kind == LightType.POINT and cone is not None and float(cone) < 180:
        kind, cutoff, exponent = LightType.SPOT, float(cone), focus
    if prim.GetAttribute("clshade:spotCutoff").HasAuthoredValue() and kind == LightType.POINT:
        kind = LightType.SPOT
    light = Light(
        type=kind, position=tuple(M[3, :3]), direction=tuple(direction),
        ambient=rd.color(prim, "clshade:ambient", (0.0, 0.0, 0.0)),
        diffuse=rd.color(prim, "clshade:diffuse", tuple(radiance)),
        specular=rd.color(prim, "clshade:specular", tuple(radiance)),
        attenuation=rd.color(prim, "clshade:attenuation",
                             (1.0, 0.0, 0.0) if kind == LightType.DIRECTIONAL else (0.0, 0.0, 1.0)),
        spot_cutoff=float(rd.value(prim, "clshade:spotCutoff", cutoff)),
        spot_exponent=float(rd.value(prim, "clshade:spotExponent", exponent)),
        path=str(prim.GetPath()))
    for name, v in (("clshade:diffuse", light.diffuse), ("clshade:specular", light.specular)):
        if not np.all(np.isfinite(v)):
            rd.error(prim, name if prim.GetAttribute(name).HasAuthoredValue() else "inputs:intensity",
                     "gives a colour that is not finite")
    a = np.asarray(light.attenuation)
    if np.any(a < 0):
        rd.error(prim, "clshade:attenuation", f"coefficients must not be negative, got {tuple(float(x) for x in a)}")
    if light.type != LightType.DIRECTIONAL and not np.any(a > 0):
        rd.error(prim, "clshade:attenuation", "all three coefficients are zero")
    def source(override, usd_names):
        """The attribute the user wrote: the clshade: override, else the UsdLux input."""
        if prim.GetAttribute(override).HasAuthoredValue():
            return override
        return next((n for n in usd_names if prim.GetAttribute(n).HasAuthoredValue()), override)
    if light.spot_exponent < 0:
        rd.error(prim, source("clshade:spotExponent", ("inputs:shaping:focus", "shaping:focus")),
                 f"must not be negative, got {light.spot_exponent}")
    if not 0 <= light.spot_cutoff <= 180:
        rd.error(prim, source("clshade:spotCutoff", ("inputs:shaping:cone:angle", "shaping:cone:angle")),
                 f"must lie in [0, 180] degrees, got {light.spot_cutoff}")
    return light
