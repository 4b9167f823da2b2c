"""The whole stage -> SceneBuffers."""

from __future__ import annotations

import numpy as np
from pxr import Usd, UsdGeom

from ..errors import SceneError
from ..scene import HEADLIGHT, Light, LightType, SceneBuffers, Settings, material_arrays, light_arrays
from .camera import default_camera, usd_camera
from .lights import read_lights
from .materials import DEFAULT_MATERIAL, Materials
from .mesh import MeshOut, flatten_mesh
from .reader import Reader, open_stage, read_settings, render_settings_prim, time_code


def load(path: str, *, time=None, camera_path: str | None = None, resolution=None,
         headlight: bool = True) -> SceneBuffers:
    """The stage at ``path`` as SceneBuffers: visible meshes, lights, materials, the camera
    (``camera_path``, else the render settings', else the first, else usdview's framing)."""
    path = str(path)
    stage, composition = open_stage(path)
    rd = Reader(path, time_code(stage, time))
    if composition:
        first = composition[0].split(" -- ")[1] if " -- " in composition[0] else composition[0]
        rd.warnings.append(f"{len(composition)} composition warnings from USD, the first: {first[:200]}")
    rs = render_settings_prim(stage)
    settings = read_settings(rd, rs, resolution)
    mats = Materials(rd)
    out = MeshOut()
    cameras = []
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        if prim.IsA(UsdGeom.Camera):
            cameras.append(prim)
        if not prim.IsA(UsdGeom.Mesh):
            continue
        img = UsdGeom.Imageable(prim)
        if img.ComputeVisibility(rd.time) == UsdGeom.Tokens.invisible:
            continue
        if img.ComputePurpose() == UsdGeom.Tokens.guide:
            continue
        flatten_mesh(rd, prim, mats, settings.shading, out)
    positions = np.concatenate(out.pos) if out.pos else np.zeros((0, 3))
    camera = _camera(rd, stage, rs, cameras, camera_path, positions, settings.width / settings.height)

    lights, global_ambient = read_lights(rd, stage, settings.global_ambient)
    if not lights and headlight:
        lights = [Light(LightType.POINT, position=tuple(camera.eye), direction=tuple(camera.forward),
                        path=HEADLIGHT)]
    lights.sort(key=lambda light: int(light.type))
    settings = Settings(**{**settings.__dict__, "global_ambient": global_ambient})
    materials = mats.materials or [DEFAULT_MATERIAL]

    def cat(parts, dtype, cols=None):
        if not parts:
            return np.zeros((0, cols) if cols else (0,), dtype)
        return np.concatenate(parts).astype(dtype)

    colors = cat(out.col, np.float32, 3)
    if not any(m.vertex_color for m in materials):
        colors = np.zeros((0, 3), np.float32)
    return SceneBuffers(
        positions=positions, normals=cat(out.nrm, np.float32, 3), colors=colors,
        vertex_material=cat(out.vmat, np.int32), triangles=cat(out.tris, np.int32, 3),
        tri_material=cat(out.tmat, np.int32), tri_shading=cat(out.tshade, np.uint8),
        tri_double_sided=cat(out.tds, np.uint8), **material_arrays(materials), **light_arrays(lights),
        camera=camera, settings=settings, source=path, mesh_paths=tuple(out.paths),
        light_paths=tuple(light.path for light in lights), material_names=tuple(m.name for m in materials),
        warnings=tuple(rd.warnings),
    )


def _camera(rd: Reader, stage, rs, cameras, camera_path, positions, aspect: float):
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
        return usd_camera(rd, cam_prim, aspect)
    return default_camera(positions, UsdGeom.GetStageUpAxis(stage), aspect)
