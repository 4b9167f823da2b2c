"""Reading a USD stage: opening it with USD's diagnostics held back, the time code, the render
settings prim, and attributes checked as they are read (finite, of the expected kind)."""

from __future__ import annotations

import contextlib
import dataclasses
import signal
import threading

from pathlib import Path

import numpy as np
from pxr import Sdf, Tf, Usd, UsdGeom, UsdRender, UsdUtils

from ..errors import SceneError
from .precheck import check_layer
from ..scene.samples import check_samples
from ..scene.fogtables import MAX_TABLE
from ..scene import check_resolution
from ..scene import Display, Fog, FogDistance, FogEvaluation, FogMode, LightModel, Settings, ShadingMode, enum_from_name


KIND_WORDS = {"float": "a number", "int": "an integer", "bool": "a boolean", "color": "a colour of 3 numbers",
              "int2": "two integers", "float2": "two numbers", "float4": "four numbers", "token": "a token"}


def kind_of(default) -> str | None:
    """The kind an attribute read with this default must have."""
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "int"
    if isinstance(default, float):
        return "float"
    if isinstance(default, str):
        return "token"
    if isinstance(default, tuple) and len(default) == 3:
        return "color"
    return None


class Reader:
    """Reads attributes and checks them: finite, of the expected shape."""

    def __init__(self, file: str, time):
        self.file, self.time = file, time
        self.kinds: dict = {}                        # warning kind -> [count, first prim, detail]
        self.xforms = UsdGeom.XformCache(time)       # local-to-world matrices, shared by prims
        self.recordings: list = []                   # usd/cache.py record(): the warnings it keeps

    def local_to_world(self, prim) -> np.ndarray:
        """(4, 4) float64 local-to-world matrix (row vectors: p' = p M); refused if not finite."""
        M = np.array(self.xforms.GetLocalToWorldTransform(prim), dtype=np.float64)
        if not np.all(np.isfinite(M)):
            self.error(prim, "xformOpOrder", "its transform (or an ancestor's) is not finite at this time")
        return M

    def error(self, prim, attr, message):
        raise SceneError(self.file, str(prim.GetPath()) if prim else "", attr, message)

    def warn(self, kind: str, prim, detail: str = ""):
        """Note an approximation: one line per ``kind`` in the end, with a count and the first
        prim (docs/spec.md §6: a scene of real assets prints a handful of lines)."""
        entry = self.kinds.setdefault(kind, [0, str(prim.GetPath()) if prim else "", detail])
        entry[0] += 1
        for said in self.recordings:
            said.append((kind, prim, detail))

    def summary(self, line: str):
        """A warning line of its own (a summary of USD's diagnostics), printed as it is."""
        self.kinds[line] = [0, "", ""]

    @property
    def warnings(self) -> list:
        lines = []
        for kind, (n, first, detail) in self.kinds.items():
            if n == 0:                       # a summary line of its own
                lines.append(kind)
                continue
            where = f"{n}, first {first}" if n > 1 else first
            lines.append(f"{kind}: {where}" + (f" ({detail})" if detail else ""))
        return lines

    def value(self, prim, name, default=None, *, names=(), kind: str | None = None):
        """The attribute's value (first authored of name, *names), else its fallback, else
        default; checked for its kind (given, else the default's: a float, int, bool, colour or
        token) and finiteness in one place, so that a string where a float belongs, or two
        numbers where a colour does, is refused in one line naming the attribute."""
        attrs = [prim.GetAttribute(n) for n in (name, *names)]
        attr = next((a for a in attrs if a and a.HasAuthoredValue()), None)
        if attr is None:
            attr = next((a for a in attrs if a), None)
        if attr is None:
            return default
        v = attr.Get(self.time)
        if v is None:
            return default
        kind = kind or kind_of(default)
        if kind is not None:
            v = self.coerce(prim, attr.GetName(), v, kind)
        self.check_finite(prim, attr.GetName(), v)
        return v

    def coerce(self, prim, name, v, kind: str):
        """v as ``kind`` (float, int, bool, color, int2, token), or refused."""
        def bad(what):
            shown = repr(v) if len(repr(v)) < 60 else repr(v)[:57] + "..."
            self.error(prim, name, f"must be {what}, got {type(v).__name__} {shown}")
        if kind == "token":
            return v if isinstance(v, str) else bad("a token")
        if isinstance(v, str):
            return bad(KIND_WORDS[kind])
        a = np.asarray(v)
        if kind in ("float", "int", "bool"):
            if a.shape != () or a.dtype.kind not in "biuf":
                return bad(KIND_WORDS[kind])
            x = a.item()
            if kind == "float":
                return float(x)
            if kind == "bool":
                return bool(x)
            return int(x) if float(x).is_integer() else bad(KIND_WORDS[kind])
        size = {"color": 3, "int2": 2, "float2": 2, "float4": 4}[kind]
        if a.shape != (size,) or a.dtype.kind not in "biuf":
            return bad(KIND_WORDS[kind])
        if kind == "int2":          # (64.7, nan) authored as float2: whole numbers only
            return tuple(int(x) for x in a) if all(float(x).is_integer() for x in a) else bad(KIND_WORDS[kind])
        return tuple(float(x) for x in a)

    def check_finite(self, prim, name, v):
        try:
            a = np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError):
            return
        if a.size and not np.all(np.isfinite(a)):
            self.error(prim, name, "value is not finite (NaN or Inf)")

    def color(self, prim, name, default=None, *, names=()):
        v = self.value(prim, name, default, names=names, kind="color")
        return None if v is None else tuple(float(x) for x in v)


def open_stage(path: str, session_layer: str | None = None, mask=()):
    """(the stage, USD's diagnostics while composing it, one line each). The diagnostics are
    collected by a CoalescingDiagnosticDelegate rather than printed. ``session_layer``: a layer
    opened in place of the anonymous session layer; ``mask``: prim paths that limit the stage's
    population to them, their ancestors and descendants (usdrecord's --sessionLayer, --mask)."""
    for name in [path] + ([session_layer] if session_layer else []):
        if not Path(name).exists():
            raise SceneError(name, "", "", "no such file")
        if not Path(name).is_file():
            raise SceneError(name, "", "", "is not a regular file (a folder, device or FIFO)")
    for name in [path] + ([session_layer] if session_layer else []):
        check_layer(name)
    collector = UsdUtils.CoalescingDiagnosticDelegate()
    open_before = Sdf.Layer.Find(str(path)) is not None
    try:
        with signals_end_the_process():
            stage = _open(path, session_layer, mask)
        if stage is not None and open_before:
            # USD keeps a layer that something (a stage, a traceback) still holds, and would give
            # its old contents to this open: read again whatever changed on disk since
            stage.Reload()
    except Tf.ErrorException as e:
        raise SceneError(path, "", "", f"cannot be read as USD: {usd_error_text(e)}") from None
    finally:
        diagnostics = collector.TakeUncoalescedDiagnostics()
        del collector
    if stage is None:
        raise SceneError(path, "", "", "cannot be read as USD")
    return stage, [" ".join(d.commentary.split()) for d in diagnostics]


@contextlib.contextmanager
def signals_end_the_process():
    """Inside one long call into USD, Python's signal handlers cannot run until it returns: the
    default actions of SIGINT, SIGTERM and SIGHUP are restored meanwhile, so a signal ends the
    process there (with its status, 130, 143 or 129) instead of waiting. Only in the clshade
    command (whose SIGINT handler says so: ``clshade_command``), not in a library's caller (a
    notebook's interrupt must not kill its kernel); on the main thread, and only while a stage is
    opened (no output is being written then)."""
    if threading.current_thread() is not threading.main_thread() \
            or not getattr(signal.getsignal(signal.SIGINT), "clshade_command", False):
        yield
        return
    names = [n for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)]
    before = {n: signal.getsignal(getattr(signal, n)) for n in names}
    for n in names:
        if before[n] is not signal.SIG_IGN:
            signal.signal(getattr(signal, n), signal.SIG_DFL)
    try:
        yield
    finally:
        for n in names:
            if before[n] is not None:
                signal.signal(getattr(signal, n), before[n])


def usd_error_text(e: Exception) -> str:
    """USD's first error as one line: its commentary (``file:line:column: what``), without the
    C++ function and source file that ``str(e)`` puts before it."""
    texts = [" ".join(str(getattr(a, "commentary", "")).split()) for a in getattr(e, "args", ())]
    text = next((t for t in texts if t), "") or " ".join(str(e).split())
    return text[:300]


def _open(path: str, session_layer, mask):
    if not session_layer and not mask:
        return Usd.Stage.Open(str(path))
    root = Sdf.Layer.FindOrOpen(str(path))
    if root is None:
        raise SceneError(path, "", "", "cannot be read as USD")
    session = Sdf.Layer.FindOrOpen(str(session_layer)) if session_layer else Sdf.Layer.CreateAnonymous()
    if session is None:
        raise SceneError(str(session_layer), "", "", "cannot be read as USD (--sessionLayer)")
    if not mask:
        return Usd.Stage.Open(root, session)
    population = Usd.StagePopulationMask()
    for p in mask:
        if not Sdf.Path.IsValidPathString(p) or not Sdf.Path(p).IsAbsolutePath():
            raise SceneError(path, p, "", "is not an absolute prim path (--mask)")
        population.Add(Sdf.Path(p))
    return Usd.Stage.OpenMasked(root, session, population)


def render_pass_settings(path: str, pass_path: str) -> str:
    """The settings prim that a RenderPass's render source names (usdrecord's --renderPassPrimPath)."""
    stage, _ = open_stage(path)
    prim = stage.GetPrimAtPath(pass_path) if Sdf.Path.IsValidPathString(pass_path) else None
    if not prim or not prim.IsA(UsdRender.Pass):
        raise SceneError(path, pass_path, "", "is not a RenderPass prim (--renderPassPrimPath)")
    targets = UsdRender.Pass(prim).GetRenderSourceRel().GetTargets()
    if not targets:
        raise SceneError(path, pass_path, "renderSource", "names no render settings")
    return str(targets[0])


def time_code(stage, time):
    """--time: a number, "default" (USD's default time), or None: the stage's start time code
    where it authors a range, else the default time."""
    if isinstance(time, str) and time == "default":
        return Usd.TimeCode.Default()
    if time is not None:
        return Usd.TimeCode(float(time))
    if stage.HasAuthoredTimeCodeRange():
        return Usd.TimeCode(stage.GetStartTimeCode())
    return Usd.TimeCode.Default()


def render_settings_prim(stage, path: str | None = None, file: str = ""):
    """The render settings at ``path`` (usdrecord's --renderSettingsPrimPath), else the stage's
    (its renderSettingsPrimPath), else the first RenderSettings."""
    if path:
        prim = stage.GetPrimAtPath(path) if Sdf.Path.IsValidPathString(path) else None
        if not prim or not prim.IsA(UsdRender.Settings):
            raise SceneError(file, path, "", "is not a RenderSettings prim (--renderSettingsPrimPath)")
        return prim
    settings = UsdRender.Settings.GetStageRenderSettings(stage)
    if settings:
        return settings.GetPrim()
    for prim in stage.Traverse():
        if prim.GetTypeName() == "RenderSettings":
            return prim
    return None


def token(rd: Reader, prim, name, kind, default):
    if prim is None:
        return default
    v = rd.value(prim, name, kind="token")
    if v is None:
        return default
    try:
        return enum_from_name(kind, str(v))
    except ValueError as e:
        rd.error(prim, name, str(e))


USD_GLOBAL_AMBIENT = (0.0, 0.0, 0.0)   # nothing invented: Storm's preview surface has no ambient term


def read_settings(rd: Reader, prim, resolution) -> Settings:
    s = Settings(global_ambient=USD_GLOBAL_AMBIENT)
    if prim is None:
        return s if resolution is None else dataclasses.replace(s, width=resolution[0], height=resolution[1])
    res = rd.value(prim, "resolution", kind="int2")
    w, h = (int(res[0]), int(res[1])) if res is not None else (s.width, s.height)
    if resolution is not None:
        w, h = resolution
    try:
        check_resolution(w, h)
    except ValueError as e:
        rd.error(prim, "resolution", str(e))
    d = Fog()                                        # the defaults, stated once in clshade/scene/buffers.py
    fog = Fog(
        mode=token(rd, prim, "clshade:fog:mode", FogMode, d.mode),
        color=rd.color(prim, "clshade:fog:color", d.color),
        start=float(rd.value(prim, "clshade:fog:start", d.start)),
        end=float(rd.value(prim, "clshade:fog:end", d.end)),
        density=float(rd.value(prim, "clshade:fog:density", d.density)),
        distance=token(rd, prim, "clshade:fog:distance", FogDistance, d.distance),
        evaluation=token(rd, prim, "clshade:fog:evaluation", FogEvaluation, d.evaluation),
        table_size=int(rd.value(prim, "clshade:fog:tableSize", d.table_size)),
        authored=any(prim.GetAttribute(f"clshade:fog:{k}").HasAuthoredValue() for k in ("start", "end", "density")),
    )
    if fog.density < 0:
        rd.error(prim, "clshade:fog:density", f"must not be negative, got {fog.density}")
    if fog.table_size == 1 or fog.table_size < 0 or fog.table_size > MAX_TABLE:
        rd.error(prim, "clshade:fog:tableSize", f"must be 0 (exact) or from 2 to {MAX_TABLE}, got {fog.table_size}")
    return Settings(
        width=w, height=h,
        global_ambient=rd.color(prim, "clshade:globalAmbient", s.global_ambient),
        light_model=token(rd, prim, "clshade:lightModel", LightModel, s.light_model),
        shading=token(rd, prim, "clshade:shading", ShadingMode, s.shading),
        background=rd.color(prim, "clshade:background", s.background),
        fog=fog,
        exposure=float(rd.value(prim, "clshade:exposure", s.exposure)),
        display=token(rd, prim, "clshade:display", Display, s.display),
        light_cull=bool(rd.value(prim, "clshade:lightCull", s.light_cull)),
        samples=_samples(rd, prim, s.samples),
    )


def _samples(rd, prim, default: int) -> int:
    """clshade:samples, coverage samples per pixel (docs/spec.md §8)."""
    n = rd.value(prim, "clshade:samples", default)
    try:
        return check_samples(int(n))
    except (TypeError, ValueError) as e:
        rd.error(prim, "clshade:samples", str(e))


def select_variants(stage, path: str, variants) -> None:
    """--variant SET=NAME: every prim with that variant set shows NAME (in the session layer,
    as usdview's variant menu); repeated for sets that appear only inside a chosen variant."""
    with Usd.EditContext(stage, stage.GetSessionLayer()):
        for name, value in variants:
            prims = [p for p in stage.Traverse() if p.GetVariantSets().HasVariantSet(name)]
            if not prims:
                raise SceneError(path, "", "", f"no prim has a variant set {name!r} (--variant)")
            for prim in prims:
                vset = prim.GetVariantSets().GetVariantSet(name)
                if value not in vset.GetVariantNames():
                    raise SceneError(path, str(prim.GetPath()), f"variantSet {name}",
                                     f"has no variant {value!r} (it has {', '.join(vset.GetVariantNames())})")
                vset.SetVariantSelection(value)
