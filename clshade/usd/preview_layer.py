"""A preview view as a USD camera (preview --camera-from-preview): written as a layer over the
scene, and read back the way `clshade render` reads it."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdRender

from ..scene import Camera
from .camera import usd_camera
from .reader import Reader, open_stage, render_settings_prim


@dataclass(frozen=True)
class View:
    """A viewpoint as the preview holds it: eye, world -> eye rotation (rows right, up, back),
    vertical field of view, clipping range, image size; ``half_height`` > 0 for orthographic."""

    eye: tuple
    rotation: tuple
    fovy: float
    near: float
    far: float
    width: int
    height: int
    half_height: float = 0.0


PREVIEW_CAMERA = "/PreviewCamera"


def _define_camera(stage, path: str, view: View):
    """A UsdGeom.Camera for the view, written from a Gf.Camera (focal length 50, apertures
    from the field of view and the image's aspect, the clipping range)."""
    world = np.eye(4)
    world[:3, :3] = np.asarray(view.rotation, np.float64)   # camera -> world, row vectors
    world[3, :3] = view.eye
    aspect = view.width / view.height
    if view.half_height > 0:
        # orthographic apertures are in tenths of a scene unit (Gf.Camera.APERTURE_UNIT)
        projection, vertical = Gf.Camera.Orthographic, 2 * view.half_height / Gf.Camera.APERTURE_UNIT
    else:
        projection, vertical = Gf.Camera.Perspective, 2 * 50.0 * math.tan(math.radians(view.fovy) / 2)
    camera = Gf.Camera(Gf.Matrix4d(world.tolist()), projection, vertical * aspect, vertical, 0.0, 0.0, 50.0,
                       Gf.Range1f(view.near, view.far))
    usd_cam = UsdGeom.Camera.Define(stage, path)
    usd_cam.SetFromCamera(camera, Usd.TimeCode.Default())
    return usd_cam.GetPrim()


def view_camera(view: View) -> Camera:
    """The Camera that ``clshade render`` gets from this view written as USD. USD stores the
    focal length, apertures and clipping range as float32, so the view goes through a USD
    camera here too: the preview and the written file give the same image."""
    stage = Usd.Stage.CreateInMemory()
    prim = _define_camera(stage, PREVIEW_CAMERA, view)
    return usd_camera(Reader("<preview>", Usd.TimeCode.Default()), prim, view.width / view.height)


def write_view(path: str, scene_path: str, view: View):
    """Write a layer that sublayers the scene and renders it from ``view``:
    ``clshade render OUT.usda -o view.png`` gives the preview's image. Written whole or not at all."""
    from ..output import write_atomic
    path, scene_path = Path(path), Path(scene_path)
    source, _ = open_stage(str(scene_path))

    def write(tmp):
        layer = Sdf.Layer.CreateNew(tmp)
        layer.subLayerPaths.append(os.path.relpath(scene_path.resolve(), path.resolve().parent))
        stage = Usd.Stage.Open(layer)
        # stage metadata is read from the root layer only: carry it over
        UsdGeom.SetStageUpAxis(stage, UsdGeom.GetStageUpAxis(source))
        for key in ("startTimeCode", "endTimeCode", "timeCodesPerSecond", "metersPerUnit"):
            if source.HasAuthoredMetadata(key):
                stage.SetMetadata(key, source.GetMetadata(key))
        cam_path = PREVIEW_CAMERA
        while stage.GetPrimAtPath(cam_path):
            cam_path += "_"
        _define_camera(stage, cam_path, view)
        rs = render_settings_prim(source)
        if rs is not None:
            settings = stage.OverridePrim(rs.GetPath())
            if source.HasAuthoredMetadata("renderSettingsPrimPath"):
                stage.SetMetadata("renderSettingsPrimPath", source.GetMetadata("renderSettingsPrimPath"))
        else:
            settings = UsdRender.Settings.Define(stage, "/Render/PreviewSettings").GetPrim()
        settings.CreateRelationship("camera").SetTargets([Sdf.Path(cam_path)])
        settings.CreateAttribute("resolution", Sdf.ValueTypeNames.Int2).Set(Gf.Vec2i(view.width, view.height))
        layer.Save()

    write_atomic(str(path), write)
