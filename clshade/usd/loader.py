"""The whole stage -> SceneBuffers."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import sys

import numpy as np
from pxr import Sdf, Usd, UsdGeom, UsdUtils

from ..errors import SceneError
from ..scene import HEADLIGHT, Light, LightType, Material, SceneBuffers, check_resolution, material_arrays, light_arrays
from ..scene.clip import clip_geometry
from .cache import flattened, textures as kept_textures
from .camera import RECORD_APERTURE, aperture_aspect, clip_planes, default_camera, record_camera, usd_camera
from .lights import read_lights
from .materials import Materials
from .texture_slots import build_textures
from .images import LevelBuilder
from .instancer import instances
from .mesh import flatten, read_polys
from .world import MeshOut
from .reader import Reader, open_stage, read_settings, render_settings_prim, select_variants, time_code


# The camera light (docs/spec.md §5): "auto" lights a stage without lights of its own (clshade
# render), "on" lights every stage (usdrecord's, with its ambient), "off" none.
CAMERA_LIGHTS = ("auto", "on", "off")
RECORD_AMBIENT = 0.01            # usdrecord's scene ambient and its camera light's ambient (frameRecorder.cpp)


def load(path: str, *, time=None, camera: str | None = None, resolution=None, image_width: int | None = None,
         camera_light: str = "auto", purposes=("proxy",), variants=(), session_layer: str | None = None,
         mask=(), render_settings: str | None = None, framing: str = "usdview",
         fallback_material: Material | None = None, conform: str = "expand", framed=None,
         cache=None) -> SceneBuffers:
    """The stage at ``path`` as SceneBuffers: visible gprims (of purpose ``default`` and those
    in ``purposes``: usdrecord draws ``proxy``), lights, materials, the camera (``camera``, a
    prim path or a camera's name, else the render settings', else the first, else the stage
    framed as usdview frames it, or with ``framing="usdrecord"`` as usdrecord does).

    ``image_width``: the image's height follows from the camera's aspect (usdrecord's -w);
    ``camera_light``: one of CAMERA_LIGHTS; ``fallback_material``: what a gprim without a
    material or displayColor gets (None: OpenGL's default material); ``session_layer``,
    ``mask``, ``render_settings``: usdrecord's --sessionLayer, --mask and
    --renderSettingsPrimPath; ``framed``: the Camera that a stage without a camera is seen from
    (a range keeps its first frame's framing); ``cache``: a usd.cache.RangeCache that the frames
    of a range share (the stage opened once, the lights that do not vary read once)."""
    path = str(path)
    if camera_light not in CAMERA_LIGHTS:
        raise ValueError(f"camera_light must be one of {', '.join(CAMERA_LIGHTS)}, got {camera_light!r}")
    clock = Clock()
    collector = UsdUtils.CoalescingDiagnosticDelegate()     # USD's own warnings: one line in the end
    stage, composition = _stage(path, session_layer, mask, tuple(variants), cache)
    clock.lap("open the stage")
    rd = Reader(path, time_code(stage, time))
    composition = _without_mtlx_notes(composition)
    if composition:
        first = composition[0].split(" -- ")[1] if " -- " in composition[0] else composition[0]
        rd.summary(f"USD composition warnings: {len(composition)}, the first: {first[:200]}")
    rs = render_settings_prim(stage, render_settings, path)
    settings = read_settings(rd, rs, resolution)
    with _level_builder(cache) as levels:
        mats = Materials(rd, fallback_material, cache, levels)
        out = MeshOut(path)
        cameras = []
        walk = Walk(rd, mats, settings.shading, out, set(purposes), cache)
        walk.subtree(stage.GetPseudoRoot(), None, None, cameras)
        walk.progress.close()
        clock.lap("read meshes and materials")
        geometry = out.finish()
        clock.lap("place in world space")
        positions = geometry["positions"]
        cam_prim = _camera_prim(rd, stage, rs, cameras, camera)
        settings, camera = _view(rd, stage, settings, cam_prim, positions, image_width, framing, framed, conform)
        if cam_prim is not None:
            geometry = clip_geometry(geometry, clip_planes(rd, cam_prim))   # the camera's clippingPlanes
            if not (rs is not None and rs.GetAttribute("clshade:exposure").HasAuthoredValue()):
                settings = dataclasses.replace(settings, exposure=float(rd.value(cam_prim, "exposure", 0.0)))

        lights, global_ambient, domes = read_lights(rd, stage, settings.global_ambient, cache)
        clock.lap("camera and lights")
        if camera_light == "on" or (camera_light == "auto" and not lights and not _has_dome(stage, rd)):
            lights.append(camera_light_at(camera, RECORD_AMBIENT if camera_light == "on" else 0.0))
            if camera_light == "on":
                global_ambient = tuple(float(x) + RECORD_AMBIENT for x in global_ambient)
        lights.sort(key=lambda light: int(light.type))
        settings = dataclasses.replace(settings, global_ambient=global_ambient)
        materials = mats.materials or [mats.fallback]

        diagnostics = [" ".join(d.commentary.split()) for d in collector.TakeUncoalescedDiagnostics()]
        del collector
        diagnostics = _without_mtlx_notes(diagnostics)
        if diagnostics:
            rd.summary(f"USD warnings while reading: {len(diagnostics)}, the first: {diagnostics[0][:200]}")
        if not any(m.vertex_color for m in materials):
            geometry["colors"] = np.zeros((0, 3), np.float32)
        if mats.cut:
            geometry = _without_materials(geometry, mats.cut)
        textures = kept_textures(cache, rd, mats.slots, len(materials),
                                 lambda: build_textures(rd, mats.slots, len(materials), mats.prims, levels))
    clock.lap("textures: decode, mip chains, texels")
    for m, (prim, name) in mats.missing_st.items():
        if textures is not None and textures.mat_slots[m].max() >= 0:
            rd.warn("textured meshes without their st primvar (st = (0, 0) used)", prim, name)
    if textures is None:
        geometry["uv"] = np.zeros((0, 2), np.float32)
    return SceneBuffers(
        **geometry, **material_arrays(materials), **light_arrays(lights),
        camera=camera, settings=settings, source=path, mesh_paths=tuple(out.paths),
        light_paths=tuple(light.path for light in lights), material_names=tuple(m.name for m in materials),
        material_inputs=tuple(mats.sources.get(i, {}) for i in range(len(materials))),
        warnings=tuple(rd.warnings), textures=textures, domes=domes, inputs=_inputs(stage, rd),
        load_seconds=clock.laps,
    )


def _level_builder(cache):
    """What builds the load's mip chains in the background (images.LevelBuilder); nothing for a
    range's later frame, which reuses the textures its first frame built."""
    reuses = cache is not None and cache.keep_meshes and cache.textures
    return contextlib.nullcontext() if reuses else LevelBuilder()


def _inputs(stage, rd: Reader) -> tuple:
    """The real paths of the layers the stage composed and the images read (an output that
    names one of them is refused: it would destroy the input)."""
    files = {layer.realPath.split("[")[0] for layer in stage.GetUsedLayers() if layer.realPath}
    files |= rd.__dict__.get("images", set())
    return tuple(sorted(os.path.realpath(f) for f in files))


def _without_materials(geometry: dict, cut: set) -> dict:
    """The triangles of materials cut out everywhere (opacity below opacityThreshold) removed."""
    keep = ~np.isin(geometry["tri_material"], sorted(cut))
    out = dict(geometry)
    for f in ("triangles", "tri_material", "tri_shading", "tri_double_sided", "tri_prim"):
        out[f] = geometry[f][keep]
    return out


def _view(rd: Reader, stage, settings, cam_prim, positions, image_width, framing, framed, conform):
    """(the settings with the image's size, the Camera): the camera prim's, else ``framed``,
    else the stage framed as usdview (or usdrecord) frames it."""
    if image_width is not None:             # usdrecord: the height from the camera's aspect
        aspect = aperture_aspect(rd, cam_prim) if cam_prim is not None else RECORD_APERTURE[0] / RECORD_APERTURE[1]
        settings = dataclasses.replace(settings, width=int(image_width), height=max(int(image_width / aspect), 1))
        check_image(rd, settings)
    aspect = settings.width / settings.height
    if cam_prim is not None:
        return settings, usd_camera(rd, cam_prim, aspect, conform)
    if framed is not None:
        return settings, framed
    frame = record_camera if framing == "usdrecord" else default_camera
    return settings, frame(positions, UsdGeom.GetStageUpAxis(stage), aspect)


def _stage(path: str, session_layer, mask, variants: tuple, cache):
    """(the stage with its variants selected, its composition warnings), opened once a range."""
    def opened():
        stage, composition = open_stage(path, session_layer, mask)
        select_variants(stage, path, variants)          # (a variant's composition warnings too)
        return stage, composition
    if cache is None:
        return opened()
    return cache.stage((path, session_layer, tuple(mask), variants), opened)


def _has_dome(stage, rd: Reader) -> bool:
    """Whether a visible DomeLight lights the stage (then a stage without other lights gets no
    camera light: the dome is its light, as usdview shows it)."""
    for prim in stage.Traverse():
        if prim.GetTypeName() in ("DomeLight", "DomeLight_1"):
            img = UsdGeom.Imageable(prim)
            if not img or img.ComputeVisibility(rd.time) != UsdGeom.Tokens.invisible:
                return True
    return False


def camera_light_at(camera, ambient: float) -> Light:
    """usdview's camera light: at the eye, converted as every UsdLux light of intensity 1 is
    (s_diff = s_spec = 1/pi, docs/spec.md §5), no attenuation; ``ambient``: its s_amb."""
    c = (1 / math.pi,) * 3
    return Light(LightType.POINT, position=tuple(camera.eye), direction=tuple(camera.forward), ambient=(ambient,) * 3,
                 diffuse=c, specular=c, path=HEADLIGHT)


def check_image(rd: Reader, settings) -> None:
    try:
        check_resolution(settings.width, settings.height)
    except ValueError as e:
        raise SceneError(rd.file, "", "", f"image {e}") from None


def _camera_prim(rd: Reader, stage, rs, cameras, camera: str | None):
    """--camera (a prim path, or a camera's name as usdrecord takes it), the render settings'
    camera, the first camera, else None (the stage is framed)."""
    if camera:
        if "/" not in camera:                      # a name: the first camera of that name
            for prim in stage.Traverse():
                if prim.GetName() == camera and prim.IsA(UsdGeom.Camera):
                    return prim
            raise SceneError(rd.file, camera, "", "no Camera prim has this name")
        prim = stage.GetPrimAtPath(camera) if Sdf.Path.IsValidPathString(camera) else None
        if not prim or not prim.IsA(UsdGeom.Camera):
            raise SceneError(rd.file, camera, "", "is not a Camera prim")
        return prim
    if rs is not None and rs.GetRelationship("camera") and rs.GetRelationship("camera").GetTargets():
        target = rs.GetRelationship("camera").GetTargets()[0]
        prim = stage.GetPrimAtPath(target)
        if not prim or not prim.IsA(UsdGeom.Camera):
            rd.error(rs, "camera", f"target {target} is not a Camera prim")
        return prim
    return cameras[0] if cameras else None


class Clock:
    """The loader's own costs, part by part: ``lap(name)`` adds the time since the last lap."""

    def __init__(self):
        import time
        self.now, self.laps = time.perf_counter, ()
        self.last = self.now()

    def lap(self, name: str) -> None:
        t = self.now()
        self.laps += ((name, t - self.last),)
        self.last = t


class Progress:
    """A count of the prims read, on standard error, once loading has taken two seconds (and
    only where standard error is a terminal)."""

    def __init__(self, after_s: float = 2.0):
        import time
        self.clock, self.start, self.after_s = time.perf_counter, time.perf_counter(), after_s
        self.n, self.bar = 0, None

    def tick(self):
        self.n += 1
        if self.n % 1000:
            return
        if self.bar is None and self.clock() - self.start > self.after_s and sys.stderr.isatty():
            from tqdm import tqdm
            self.bar = tqdm(desc="clshade: reading", unit=" prims", file=sys.stderr, initial=self.n, leave=False)
        elif self.bar is not None:
            self.bar.update(1000)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _without_mtlx_notes(lines: list) -> list:
    """USD's lines without those about .mtlx files, where the MaterialX library reads them
    (usd/mtlx.py: usd-core cannot compose them)."""
    if not any(".mtlx" in line for line in lines) or not _have_materialx():
        return lines
    return [line for line in lines if ".mtlx" not in line]


def _have_materialx() -> bool:
    import importlib.util
    return importlib.util.find_spec("MaterialX") is not None


class Walk:
    """Draws every visible gprim of a subtree into ``out``: a depth-first walk that prunes
    invisible subtrees and purposes not drawn.

    PointInstancers, as Storm draws them: the subtree beneath an instancer is drawn only as its
    instances; a prototype elsewhere is drawn where it is authored too (a prototype under an
    ``over``, which a stage traversal does not visit, only as instances); a prototype's purpose
    is its own, inherited within the prototype (the instancer's purpose hides its instances)."""

    PROTOTYPE_PREDICATE = Usd.TraverseInstanceProxies(Usd.PrimIsActive & Usd.PrimIsLoaded & ~Usd.PrimIsAbstract)

    def __init__(self, rd: Reader, mats: Materials, shading, out: MeshOut, purposes: set, cache=None):
        self.rd, self.mats, self.shading, self.out, self.range = rd, mats, shading, out, cache
        self.purposes = {"default"} | set(purposes)
        self.cache: dict = {}            # instance proxies of one prototype prim: flattened once
        self.progress = Progress()
        self.instancing: list = []       # the instancers being expanded, outermost first

    def subtree(self, root, space_root, to_world, cameras=None):
        """Visit ``root`` and below. A gprim G is placed by its local-to-world matrix, or, under
        a prototype root R, by rel(G -> R) times each matrix of ``to_world`` (K, 4, 4)."""
        rd = self.rd
        prototype = space_root is not None
        purpose = {root.GetPath().GetParentPath(): "default" if prototype else self._computed_purpose(root.GetParent())}
        predicate = self.PROTOTYPE_PREDICATE if prototype else Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)
        it = iter(Usd.PrimRange(root, predicate))
        for prim in it:
            self.progress.tick()
            img = UsdGeom.Imageable(prim)
            if img:
                own = img.GetPurposeAttr()
                p = str(own.Get()) if own.HasAuthoredValue() else purpose.get(prim.GetPath().GetParentPath(), "default")
                if p != "default":                   # only what children inherit (memory: 10^6 prims)
                    purpose[prim.GetPath()] = p
                if img.GetVisibilityAttr().Get(rd.time) == UsdGeom.Tokens.invisible:
                    it.PruneChildren()                  # invisibility is inherited, whatever lies below
                    continue
                if p not in self.purposes:
                    continue                            # a child may author a purpose that is drawn
            elif prim.GetPath().GetParentPath() in purpose:      # not imageable: passes its parent's on
                purpose[prim.GetPath()] = purpose[prim.GetPath().GetParentPath()]
            if cameras is not None and prim.IsA(UsdGeom.Camera):
                cameras.append(prim)
            if prim.IsA(UsdGeom.PointInstancer):
                it.PruneChildren()
                self._instancer(prim, space_root, to_world)
            elif prim.IsA(UsdGeom.Gprim):
                self._gprim(prim, space_root, to_world)

    def _computed_purpose(self, prim) -> str:
        if not prim or prim.GetPath() == Sdf.Path.absoluteRootPath or not UsdGeom.Imageable(prim):
            return "default"
        return str(UsdGeom.Imageable(prim).ComputePurpose())

    def _matrices(self, prim, space_root, to_world) -> np.ndarray:
        if space_root is None:
            return self.rd.local_to_world(prim)[None]
        rel = np.array(self.rd.xforms.ComputeRelativeTransform(prim, space_root)[0], np.float64)
        return rel[None] @ to_world

    def _instancer(self, prim, space_root, to_world):
        """Each prototype's subtree, once per instance of this instancer times each placement
        of the instancer itself. A prototype that holds (or is) an instancer being expanded is
        a cycle: refused, naming its prims, before it multiplies without end."""
        path = prim.GetPath()
        if path in self.instancing:
            chain = self.instancing[self.instancing.index(path):] + [path]
            self.rd.error(prim, "prototypes", "the prototypes form a cycle: " + " -> ".join(map(str, chain)))
        here = self._matrices(prim, space_root, to_world)          # (K, 4, 4)
        self.instancing.append(path)
        try:
            for proto, X in instances(self.rd, prim, placements=len(here)):
                self.subtree(proto, proto, (X[:, None] @ here[None]).reshape(-1, 4, 4))
        finally:
            self.instancing.pop()

    def _gprim(self, prim, space_root, to_world):
        if prim.HasAPI("SkelBindingAPI") and prim.GetAttribute("primvars:skel:jointIndices").HasAuthoredValue():
            self.rd.warn("skinned meshes drawn in their bind pose (UsdSkel is not evaluated)", prim)
        key = None
        if prim.IsInstanceProxy():
            key = (str(prim.GetPrimInPrototype().GetPath()), self.mats.bound(prim))
        local = self.cache.get(key) if key else None
        if local is None:
            local = flattened(self.range, self.rd, self.mats, prim, self.shading, lambda: self._flatten(prim))
            if local is None:
                return
            if key:
                self.cache[key] = local
        self.out.add(local, self._matrices(prim, space_root, to_world))

    def _flatten(self, prim):
        polys = read_polys(self.rd, prim)
        if polys is None:
            if not prim.IsA(UsdGeom.Mesh):
                self.rd.warn(f"{prim.GetTypeName()} prims are not drawn (not supported)", prim)
            return None
        return flatten(self.rd, prim, polys, self.mats, self.shading)
