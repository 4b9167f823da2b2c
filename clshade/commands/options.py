"""The options that shape an image, once for the command line and the Python API.

``Options`` is one frozen object; ``OPTIONS`` lists each field with its command-line flag, its
parser (text, or a value of the right type, -> the value; ValueError in one line otherwise) and
its help. ``add_scene_options`` builds argparse's arguments from the table,
``Options.from_args`` reads them back, and ``Options.from_kwargs`` takes the API's keywords
through the same parsers, so that an option means the same on both sides: the same scene, the
same image (tests/commands/test_api.py checks every option).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..scene import (CullStyle, Display, FogDistance, FogEvaluation, FogMode, LightModel, Material, SceneBuffers,
                     ShadingMode, check_resolution, cull_style_from_name, enum_from_name, fogtables)
from ..scene.buffers import MAX_LAYERS
from ..scene.enums import Transparency
from ..scene.samples import check_samples
from ..scene.textures import TextureFilter, mean_slot_warnings


def _resolution(value):
    if isinstance(value, str):
        try:
            value = tuple(int(x) for x in value.lower().split("x"))
        except ValueError:
            raise ValueError(f"expected WxH, e.g. 1280x720, got {value!r}") from None
    try:
        w, h = (int(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"expected (width, height), got {value!r}") from None
    if (w, h) != tuple(value):
        raise ValueError(f"expected whole numbers, got {value!r}")
    check_resolution(w, h)
    return w, h


def _enum(kind):
    def parse(value):
        if isinstance(value, kind):
            return value
        if not isinstance(value, str):
            raise ValueError(f"expected one of {', '.join(m.name.lower() for m in kind)}, got {value!r}")
        return enum_from_name(kind, value)
    parse.__name__ = kind.__name__
    return parse


def _number(value, what="a number"):
    if isinstance(value, bool):
        raise ValueError(f"expected {what}, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"expected {what}, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"must be finite, got {value!r}")
    return v


def _non_negative(value):
    v = _number(value)
    if not v >= 0:
        raise ValueError(f"must be >= 0, got {value}")
    return v


def _table_size(value):
    try:
        n = int(value) if not isinstance(value, float) or value.is_integer() else None
    except (TypeError, ValueError):
        n = None
    if n is None or isinstance(value, bool):
        raise ValueError(f"expected an integer, got {value!r}")
    if n == 1 or n < 0 or n > fogtables.MAX_TABLE:
        raise ValueError(f"0 (exact) or from 2 to {fogtables.MAX_TABLE}, got {n}")
    return n


def _time(value):
    return "default" if value == "default" else _number(value, "a time code or 'default'")


def _variants(value):
    items = [value] if isinstance(value, str) else list(value.items()) if isinstance(value, dict) else list(value)
    out = []
    for item in items:
        if isinstance(item, str):
            name, sep, choice = item.partition("=")
            if not sep or not name or not choice:
                raise ValueError(f"{item!r} is not SET=NAME")
            item = (name, choice)
        out.append((str(item[0]), str(item[1])))
    return tuple(out)


def _purposes(value):
    """Comma- or space-separated (usdrecord's), or a sequence; ``default`` is always drawn."""
    names = value.replace(",", " ").split() if isinstance(value, str) else [str(p) for p in value]
    bad = [p for p in names if p not in ("render", "proxy", "guide", "default")]
    if bad:
        raise ValueError(f"{bad[0]!r} is not a purpose (render, proxy, guide)")
    return tuple(p for p in names if p != "default")


def _cull_style(value):
    return value if isinstance(value, CullStyle) else cull_style_from_name(str(value))


def _bool(value):
    if isinstance(value, bool):
        return value
    raise ValueError(f"expected True or False, got {value!r}")


def _samples(value):
    if isinstance(value, bool) or not isinstance(value, (int, str, np.integer)):
        raise ValueError(f"expected a sample count, got {value!r}")
    try:
        n = int(value)
    except ValueError:
        raise ValueError(f"expected a sample count, got {value!r}") from None
    return check_samples(n)


def _transparency(value):
    """exact | layers=N (1 <= N <= MAX_LAYERS): (Transparency, layers)."""
    text = str(value).strip().lower()
    if text == "exact":
        return Transparency.EXACT, 0
    name, sep, count = text.partition("=")
    if name == "layers" and sep and count.isdigit() and 1 <= int(count) <= MAX_LAYERS:
        return Transparency.LAYERS, int(count)
    raise ValueError(f"{value!r} is not 'exact' or 'layers=N' with N from 1 to {MAX_LAYERS}")


def _camera(value):
    text = str(value)
    if not text or text != text.strip() or any(c in text for c in "\n\r\t\0"):
        raise ValueError(f"{value!r} is not a prim path or name")
    return text


def _choice(*names):
    def parse(value):
        if value not in names:
            raise ValueError(f"{value!r} is not one of {', '.join(names)}")
        return value
    parse.__name__ = "choice"
    return parse


@dataclass(frozen=True)
class Option:
    name: str             # the Options field, the API's keyword
    flag: str             # the command line's
    parse: object         # value -> value
    help: str
    kind: str = "value"   # value | append | optional-bool


OPTIONS = (
    Option("resolution", "--resolution", _resolution, "image size WxH (default: the scene's, else 640x480)"),
    Option("camera", "--camera", _camera, "camera prim path or name (default: the render settings', else the first)"),
    Option("time", "--time", _time, "time code, or 'default' for USD's default time (default: the stage's start "
                                    "time code, else default time)"),
    Option("shading", "--shading", _enum(ShadingMode), "flat | gouraud | phong, for every mesh"),
    Option("light_model", "--light-model", _enum(LightModel), "lecture | opengl"),
    Option("fog", "--fog", _enum(FogMode), "none | linear | exp | exp2 (parameters fitted to the scene's depths "
                                           "where neither the scene nor the options give them)"),
    Option("fog_distance", "--fog-distance", _enum(FogDistance), "depth | radial"),
    Option("fog_evaluation", "--fog-evaluation", _enum(FogEvaluation), "pixel | vertex"),
    Option("fog_table", "--fog-table", _table_size, "fog table size N (0 = exact)"),
    Option("fog_tolerance", "--fog-tolerance", _non_negative,
           "pick the smallest fog table whose interpolation error is within this"),
    Option("fog_density", "--fog-density", _non_negative, "fog density"),
    Option("fog_start", "--fog-start", _number, "linear fog start"),
    Option("fog_end", "--fog-end", _number, "linear fog end"),
    Option("exposure", "--exposure", _number, "exposure in EV: i_tot times 2^EV before the clamp "
                                              "(default: the scene's, else the camera's, else 0)"),
    Option("display", "--display", _enum(Display), "display transform: none (the equation's value) | srgb"),
    Option("light_cull", "--light-cull", _bool, "skip a point or spot light wherever it adds under half an 8-bit "
                                                "step (also clshade:lightCull)", "optional-bool"),
    Option("texture_filter", "--texture-filter", _enum(TextureFilter),
           "nearest | bilinear | trilinear (default: trilinear, with mipmaps)"),
    Option("samples", "--samples", _samples, "coverage samples per pixel, anti-aliasing: 1 | 4 | 8 | 16 "
                                             "(default 1; clshade record: 4, as Storm)"),
    Option("transparency", "--transparency", _transparency,
           "translucent surfaces: exact (every layer, sorted per pixel; the default) | layers=N (the nearest N)"),
    Option("variants", "--variant", _variants, "select variant NAME of variant set SET wherever it appears "
                                               "(repeatable)", "append"),
    Option("purposes", "--purposes", _purposes, "purposes drawn besides default, comma- or space-separated "
                                                "(default: proxy, as usdrecord)"),
    Option("cull_style", "--cull-style", _cull_style, "nothing | back | front | backUnlessDoubleSided "
                                                      "(default, as Storm)"),
)
CAMERA_LIGHT = ("auto", "on", "off")


@dataclass(frozen=True)
class Options:
    """What shapes the scene and its image. None: the scene's own value."""
    resolution: tuple | None = None
    camera: str | None = None
    time: object = None
    shading: ShadingMode | None = None
    light_model: LightModel | None = None
    fog: FogMode | None = None
    fog_distance: FogDistance | None = None
    fog_evaluation: FogEvaluation | None = None
    fog_table: int | None = None
    fog_tolerance: float | None = None
    fog_density: float | None = None
    fog_start: float | None = None
    fog_end: float | None = None
    exposure: float | None = None
    display: Display | None = None
    light_cull: bool | None = None
    texture_filter: TextureFilter | None = None
    samples: int | None = None
    transparency: tuple | None = None      # (Transparency, layers)
    variants: tuple = ()
    purposes: tuple = ("proxy",)
    cull_style: CullStyle = CullStyle.BACK_UNLESS_DOUBLE_SIDED
    # how the stage is opened and lit (clshade render's defaults; clshade record sets usdrecord's)
    camera_light: str = "auto"         # auto: only a stage without lights | on | off
    image_width: int | None = None     # the height from the camera's aspect (usdrecord's -w)
    framing: str = "usdview"           # a stage without a camera: usdview's or usdrecord's framing
    fallback_material: Material | None = None
    session_layer: str | None = None
    mask: tuple = ()
    render_settings: str | None = None

    @classmethod
    def from_kwargs(cls, **kw) -> "Options":
        """The API's keywords: each parsed as its command-line flag is (a string, or a value of
        the option's type); TypeError for an unknown keyword, ValueError for a bad value."""
        by_name = {o.name: o for o in OPTIONS}
        fields = {f.name for f in dataclasses.fields(cls)}
        values = {}
        for key, value in kw.items():
            if key not in fields:
                raise TypeError(f"unknown option {key!r}; the options: {', '.join(sorted(fields))}")
            if value is None:
                continue
            if key in by_name:
                try:
                    value = by_name[key].parse(value)
                except ValueError as e:
                    raise ValueError(f"{key}: {e}") from None
            elif key == "camera_light":
                value = _choice(*CAMERA_LIGHT)(value)
            values[key] = value
        return cls(**values)

    @classmethod
    def from_args(cls, args: argparse.Namespace, **extra) -> "Options":
        values = {o.name: getattr(args, o.name) for o in OPTIONS if getattr(args, o.name, None) is not None}
        if "variants" in values:                                   # one tuple of pairs a --variant
            values["variants"] = tuple(pair for given in values["variants"] for pair in given)
        if getattr(args, "no_headlight", False):
            values["camera_light"] = "off"
        return cls(**values, **extra)

    def load_kwargs(self) -> dict:
        """The keywords of clshade.usd.load."""
        return dict(time=self.time, camera=self.camera, resolution=self.resolution, image_width=self.image_width,
                    camera_light=self.camera_light, purposes=self.purposes, variants=self.variants,
                    session_layer=self.session_layer, mask=self.mask, render_settings=self.render_settings,
                    framing=self.framing, fallback_material=self.fallback_material)


def add_device_option(p: argparse.ArgumentParser):
    p.add_argument("--device", help="OpenCL device: P:D index or name substring (see 'clshade devices'); "
                                    "default $CLSHADE_DEVICE, else PoCL")


def _argparse_type(option: Option):
    def parse(text):
        try:
            return option.parse(text)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    parse.__name__ = option.name
    return parse


def add_scene_options(p: argparse.ArgumentParser, skip=()):
    """The options that change the scene as loaded (render, info, report, preview, record)."""
    p.add_argument("scene", help="USD scene (.usda, .usdc, .usdz)")
    for o in OPTIONS:
        if o.name in skip:
            continue
        if o.kind == "optional-bool":
            p.add_argument(o.flag, dest=o.name, action=argparse.BooleanOptionalAction, default=None, help=o.help)
        elif o.kind == "append":
            p.add_argument(o.flag, dest=o.name, type=_argparse_type(o), action="append", default=None, help=o.help,
                           metavar="SET=NAME")
        else:
            p.add_argument(o.flag, dest=o.name, type=_argparse_type(o), default=None, help=o.help)
    p.add_argument("--no-headlight", action="store_true", help="no camera light for a scene without lights")


def load_scene(path: str, options: Options) -> SceneBuffers:
    from .. import usd
    return apply_overrides(usd.load(str(path), **options.load_kwargs()), options)


def apply_overrides(scene: SceneBuffers, o: Options) -> SceneBuffers:
    """The scene with the options that override its own values."""
    if o.shading is not None:
        scene = scene.with_shading(o.shading)
    if o.light_model is not None:
        scene = scene.with_settings(light_model=o.light_model)
    fog = {field: getattr(o, opt) for opt, field in (
        ("fog", "mode"), ("fog_distance", "distance"), ("fog_evaluation", "evaluation"), ("fog_table", "table_size"),
        ("fog_tolerance", "tolerance"), ("fog_density", "density"), ("fog_start", "start"), ("fog_end", "end"))
        if getattr(o, opt) is not None}
    if fog:
        scene = scene.with_fog(**fog)
    f = scene.settings.fog
    params_given = any(k in fog for k in ("density", "start", "end"))
    if "mode" in fog and f.mode != FogMode.NONE and not params_given and not f.authored:
        # fog switched on with no parameters anywhere: fitted to the scene (docs/spec.md §5)
        scene = scene.with_settings(fog=fogtables.fitted_fog(f, scene.camera, scene.positions))
    for name in ("exposure", "display", "texture_filter", "light_cull", "samples"):
        if getattr(o, name) is not None:
            scene = scene.with_settings(**{name: getattr(o, name)})
    if o.transparency is not None:
        scene = scene.with_settings(transparency=o.transparency[0], transparency_layers=o.transparency[1])
    scene = scene.with_cull_style(o.cull_style)
    extra = mean_slot_warnings(scene)
    return dataclasses.replace(scene, warnings=scene.warnings + extra) if extra else scene
