"""The command line's options that shape the scene: their types (each refuses a bad value in
one line), the options shared by render, info, report and preview, and the scene they give."""

from __future__ import annotations

import argparse
import dataclasses
import math

from ..scene import fogtables
from ..scene.textures import TextureFilter, mean_slot_warnings
from ..scene import (CullStyle, Display, FogDistance, FogEvaluation, FogMode, LightModel, SceneBuffers,
                    ShadingMode, check_resolution, cull_style_from_name, enum_from_name)


def _resolution(text: str):
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH, e.g. 1280x720, got {text!r}") from None
    try:
        check_resolution(w, h)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return w, h


def _enum(kind):
    def parse(text):
        try:
            return enum_from_name(kind, text)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    parse.__name__ = kind.__name__
    return parse


def _non_negative(text):
    v = _finite(text)
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return v


def _parse(text, convert, what):
    try:
        return convert(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def _table_size(text):
    n = _parse(text, int, "an integer")
    if n == 1 or n < 0 or n > fogtables.MAX_TABLE:
        raise argparse.ArgumentTypeError(f"0 (exact) or from 2 to {fogtables.MAX_TABLE}, got {n}")
    return n


def _finite(text):
    v = _parse(text, float, "a number")
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return v


def _time(text):
    return "default" if text == "default" else _finite(text)


def _variant(text):
    name, sep, value = text.partition("=")
    if not sep or not name or not value:
        raise argparse.ArgumentTypeError(f"{text!r} is not SET=NAME")
    return name, value


def _purposes(text):
    names = tuple(p.strip() for p in text.split(",") if p.strip())
    bad = [p for p in names if p not in ("render", "proxy", "guide", "default")]
    if bad:
        raise argparse.ArgumentTypeError(f"{bad[0]!r} is not a purpose (render, proxy, guide)")
    return names


def _cull_style(text):
    try:
        return cull_style_from_name(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def add_device_option(p: argparse.ArgumentParser):
    p.add_argument("--device", help="OpenCL device: P:D index or name substring (see 'clshade devices'); "
                                    "default $CLSHADE_DEVICE, else PoCL")


def add_scene_options(p: argparse.ArgumentParser):
    """Options that change the scene as loaded (shared by render, info, report, preview)."""
    p.add_argument("scene", help="USD scene (.usda, .usdc, .usdz)")
    p.add_argument("--resolution", type=_resolution, help="image size WxH (default: the scene's, else 640x480)")
    p.add_argument("--camera", help="camera prim path (default: the render settings', else the first)")
    p.add_argument("--time", type=_time, help="time code, or 'default' for USD's default time "
                                              "(default: the stage's start time code, else default time)")
    p.add_argument("--shading", type=_enum(ShadingMode), help="flat | gouraud | phong, for every mesh")
    p.add_argument("--light-model", type=_enum(LightModel), help="lecture | opengl")
    p.add_argument("--no-headlight", action="store_true", help="no headlight for a scene without lights")
    p.add_argument("--fog", type=_enum(FogMode), help="none | linear | exp | exp2")
    p.add_argument("--fog-distance", type=_enum(FogDistance), help="depth | radial")
    p.add_argument("--fog-evaluation", type=_enum(FogEvaluation), help="pixel | vertex")
    p.add_argument("--fog-table", type=_table_size, help="fog table size N (0 = exact)")
    p.add_argument("--fog-tolerance", type=_non_negative,
                   help="pick the smallest fog table whose interpolation error is within this")
    p.add_argument("--fog-density", type=_non_negative, help="fog density")
    p.add_argument("--fog-start", type=_finite, help="linear fog start")
    p.add_argument("--fog-end", type=_finite, help="linear fog end")
    p.add_argument("--exposure", type=_finite, help="exposure in EV: i_tot times 2^EV before the clamp "
                                                    "(default: the scene's, else the camera's, else 0)")
    p.add_argument("--display", type=_enum(Display), help="display transform: none (the equation's value) | srgb")
    p.add_argument("--light-cull", action=argparse.BooleanOptionalAction, default=None,
                   help="skip a point or spot light wherever it adds under half an 8-bit step "
                        "(its attenuation bounds it; also clshade:lightCull)")
    p.add_argument("--texture-filter", type=_enum(TextureFilter),
                   help="nearest | bilinear | trilinear (default: trilinear, with mipmaps)")
    p.add_argument("--variant", type=_variant, action="append", default=[], metavar="SET=NAME",
                   help="select variant NAME of variant set SET wherever it appears (repeatable)")
    p.add_argument("--purposes", type=_purposes, default=("proxy",),
                   help="purposes drawn besides default, comma-separated (default: proxy, as usdrecord)")
    p.add_argument("--cull-style", type=_cull_style, default=CullStyle.BACK_UNLESS_DOUBLE_SIDED,
                   help="nothing | back | front | backUnlessDoubleSided (default, as Storm)")


def load_scene(args) -> SceneBuffers:
    from .. import usd
    scene = usd.load(args.scene, time=args.time, camera_path=args.camera, resolution=args.resolution,
                     headlight=not args.no_headlight, purposes=args.purposes, variants=args.variant)
    return apply_overrides(scene, args)


def apply_overrides(scene: SceneBuffers, args) -> SceneBuffers:
    if getattr(args, "shading", None) is not None:
        scene = scene.with_shading(args.shading)
    if getattr(args, "light_model", None) is not None:
        scene = scene.with_settings(light_model=args.light_model)
    fog = {}
    for opt, field in (("fog", "mode"), ("fog_distance", "distance"), ("fog_evaluation", "evaluation"),
                       ("fog_table", "table_size"), ("fog_tolerance", "tolerance"),
                       ("fog_density", "density"), ("fog_start", "start"), ("fog_end", "end")):
        v = getattr(args, opt, None)
        if v is not None:
            fog[field] = v
    if fog:
        scene = scene.with_fog(**fog)
    f = scene.settings.fog
    params_given = any(k in fog for k in ("density", "start", "end"))
    if "mode" in fog and f.mode != FogMode.NONE and not params_given and not f.authored:
        # fog switched on from the command line with no parameters anywhere: fitted to the scene
        scene = scene.with_settings(fog=fogtables.fitted_fog(f, scene.camera, scene.positions))
    for opt in ("exposure", "display", "texture_filter", "light_cull"):
        if getattr(args, opt, None) is not None:
            scene = scene.with_settings(**{opt: getattr(args, opt)})
    if getattr(args, "cull_style", None) is not None:
        scene = scene.with_cull_style(args.cull_style)
    extra = mean_slot_warnings(scene)
    return dataclasses.replace(scene, warnings=scene.warnings + extra) if extra else scene
