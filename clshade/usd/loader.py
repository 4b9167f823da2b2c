"""The whole stage -> SceneBuffers."""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
from pxr import Sdf, Usd, UsdGeom, UsdUtils

from ..errors import SceneError
from ..scene import HEADLIGHT, Light, LightType, SceneBuffers, material_arrays, light_arrays
from ..scene.clip import clip_geometry
from .camera import clip_planes, default_camera, usd_camera
from .lights import read_lights
from .materials import DEFAULT_MATERIAL, Materials
from .texture_slots import build_textures
from .instancer import instances
from .mesh import flatten, read_polys
from .world import MeshOut
from .reader import Reader, open_stage, read_settings, render_settings_prim, select_variants, time_code


def load(path: str, *, time=None, camera_path: str | None = None, resolution=None,
         headlight: bool = True, purposes=("proxy",), conform: str = "expand", variants=()) -> SceneBuffers:
    """The stage at ``path`` as SceneBuffers: visible gprims (of purpose ``default`` and those
    in ``purposes``: usdrecord draws ``proxy``), lights, materials, the camera (``camera_path``,
    else the render settings', else the first, else usdview's framing)."""
    path = str(path)
    stage, composition = open_stage(path)
    select_variants(stage, path, variants)
    rd = Reader(path, time_code(stage, time))
    composition = [c for c in composition if not (".mtlx" in c and _have_materialx())]
    if composition:
        first = composition[0].split(" -- ")[1] if " -- " in composition[0] else composition[0]
        rd.summary(f"USD composition warnings: {len(composition)}, the first: {first[:200]}")
    collector = UsdUtils.CoalescingDiagnosticDelegate()     # USD's own warnings: one line in the end
    rs = render_settings_prim(stage)
    settings = read_settings(rd, rs, resolution)
    mats = Materials(rd)
    out = MeshOut()
    cameras = []
    walk = Walk(rd, mats, settings.shading, out, set(purposes))
    walk.subtree(stage.GetPseudoRoot(), None, None, cameras)
    walk.progress.close()
    geometry = out.finish()
    positions = geometry["positions"]
    camera, cam_prim = _camera(rd, stage, rs, cameras, camera_path, positions, settings.width / settings.height, conform)
    if cam_prim is not None:
        geometry = clip_geometry(geometry, clip_planes(rd, cam_prim))   # the camera's clippingPlanes
        if not (rs is not None and rs.GetAttribute("clshade:exposure").HasAuthoredValue()):
            settings = dataclasses.replace(settings, exposure=float(rd.value(cam_prim, "exposure", 0.0)))

    lights, global_ambient = read_lights(rd, stage, settings.global_ambient)
    if not lights and headlight:
        lights = [Light(LightType.POINT, position=tuple(camera.eye), direction=tuple(camera.forward),
                        path=HEADLIGHT)]
    lights.sort(key=lambda light: int(light.type))
    settings = dataclasses.replace(settings, global_ambient=global_ambient)
    materials = mats.materials or [DEFAULT_MATERIAL]

    diagnostics = [" ".join(d.commentary.split()) for d in collector.TakeUncoalescedDiagnostics()]
    del collector
    if diagnostics:
        rd.summary(f"USD warnings while reading: {len(diagnostics)}, the first: {diagnostics[0][:200]}")
    if not any(m.vertex_color for m in materials):
        geometry["colors"] = np.zeros((0, 3), np.float32)
    if mats.cut:
        geometry = _without_materials(geometry, mats.cut)
    textures = build_textures(rd, mats.slots, len(materials), mats.prims)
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
        warnings=tuple(rd.warnings), textures=textures,
    )


def _without_materials(geometry: dict, cut: set) -> dict:
    """The triangles of materials cut out everywhere (opacity below opacityThreshold) removed."""
    keep = ~np.isin(geometry["tri_material"], sorted(cut))
    out = dict(geometry)
    for f in ("triangles", "tri_material", "tri_shading", "tri_double_sided"):
        out[f] = geometry[f][keep]
    return out


def _camera(rd: Reader, stage, rs, cameras, camera_path, positions, aspect: float, conform: str):
    """--camera, the render settings' camera, the first camera, else the default framing."""
    cam_prim = None
    if camera_path:
        cam_prim = stage.GetPrimAtPath(camera_path)
        if not cam_prim or not cam_prim.IsA(UsdGeom.Camera):
            raise SceneError(rd.file, camera_path, "", "is not a Camera prim")
    elif rs is not None and rs.GetRelationship("camera") and rs.GetRelationship("camera").GetTargets():
        target = rs.GetRelationship("camera").GetTargets()[0]
        cam_prim = stage.GetPrimAtPath(target)
        if not cam_prim or not cam_prim.IsA(UsdGeom.Camera):
            rd.error(rs, "camera", f"target {target} is not a Camera prim")
    elif cameras:
        cam_prim = cameras[0]
    if cam_prim is not None:
        return usd_camera(rd, cam_prim, aspect, conform), cam_prim
    return default_camera(positions, UsdGeom.GetStageUpAxis(stage), aspect), None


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

    def __init__(self, rd: Reader, mats: Materials, shading, out: MeshOut, purposes: set):
        self.rd, self.mats, self.shading, self.out = rd, mats, shading, out
        self.purposes = {"default"} | set(purposes)
        self.cache: dict = {}            # instance proxies of one prototype prim: flattened once
        self.progress = Progress()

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
                hidden = img.GetVisibilityAttr().Get(rd.time) == UsdGeom.Tokens.invisible
                if hidden or p not in self.purposes:
                    it.PruneChildren()
                    continue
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
        here = self._matrices(prim, space_root, to_world)          # (K, 4, 4)
        for proto, X in instances(self.rd, prim):
            self.subtree(proto, proto, (X[:, None] @ here[None]).reshape(-1, 4, 4))

    def _gprim(self, prim, space_root, to_world):
        key = None
        if prim.IsInstanceProxy():
            key = (str(prim.GetPrimInPrototype().GetPath()), self.mats.bound(prim))
        local = self.cache.get(key) if key else None
        if local is None:
            polys = read_polys(self.rd, prim)
            if polys is None:
                if not prim.IsA(UsdGeom.Mesh):
                    self.rd.warn(f"{prim.GetTypeName()} prims are not drawn (not supported)", prim)
                return
            local = flatten(self.rd, prim, polys, self.mats, self.shading)
            if local is None:
                return
            if key:
                self.cache[key] = local
        self.out.add(local, self._matrices(prim, space_root, to_world))
