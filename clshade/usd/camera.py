"""UsdGeom.Camera -> Camera, and usdview's framing where a stage has none."""

from __future__ import annotations

import math

import numpy as np
from pxr import Gf, UsdGeom

from ..scene import Camera, Projection, look_at, perspective_matrix
from .reader import Reader


def usd_camera(rd: Reader, prim, aspect: float, conform: str = "expand") -> Camera:
    """The camera prim at rd.time; its aperture conformed to the image's aspect: ``expand``
    (Storm's default, widened in one direction) or ``vertical`` (the vertical aperture kept,
    as Storm's test driver does with its match-vertically window policy)."""
    cam = UsdGeom.Camera(prim).GetCamera(rd.time)
    for name in ("focalLength", "horizontalAperture", "verticalAperture"):
        v = getattr(cam, name)
        if not math.isfinite(v) or v <= 0:
            rd.error(prim, name, f"must be positive and finite, got {float(v)}")
    # expand the aperture in one direction so that it matches the image (Storm's default)
    h, v = cam.horizontalAperture, cam.verticalAperture
    if conform == "vertical":
        cam.horizontalAperture = v * aspect
    elif aspect > h / v:
        cam.horizontalAperture = v * aspect
    else:
        cam.verticalAperture = h / aspect
    frustum = cam.frustum
    view = np.array(frustum.ComputeViewMatrix(), np.float64).T          # column vectors
    if not np.all(np.isfinite(view)):
        rd.error(prim, "xformOpOrder", "the camera's transform is not finite at this time")
    proj = np.array(frustum.ComputeProjectionMatrix(), np.float64).T
    shift = max(abs(cam.horizontalApertureOffset) / cam.horizontalAperture,
                abs(cam.verticalApertureOffset) / cam.verticalAperture)
    if not np.all(np.isfinite(proj)) or not shift < 1e6:     # the view off by a million frames or more
        name = ("horizontalApertureOffset" if abs(cam.horizontalApertureOffset) / cam.horizontalAperture
                >= abs(cam.verticalApertureOffset) / cam.verticalAperture else "verticalApertureOffset")
        rd.error(prim, name, f"shifts the view by {shift:.3g} apertures (at most 1e6)")
    near_far = frustum.GetNearFar()
    near, far = near_far.min, near_far.max
    if not (0 < near < far) or not math.isfinite(far):
        rd.error(prim, "clippingRange", f"needs 0 < near < far, got ({near}, {far})")
    rot = view[:3, :3]
    scale = np.linalg.norm(rot, axis=1, keepdims=True)
    ortho = frustum.GetProjectionType() == Gf.Frustum.Orthographic
    return Camera(eye=np.array(frustum.GetPosition(), np.float64), rotation=rot / scale,
                  projection_matrix=proj, near=float(near), far=float(far),
                  projection=Projection.ORTHOGRAPHIC if ortho else Projection.PERSPECTIVE,
                  path=str(prim.GetPath()))


def clip_planes(rd: Reader, prim) -> list:
    """The camera's clippingPlanes in world space: (a, b, c, d) keeping a x + b y + c z + d >= 0
    (authored in the camera's space; h_world = M^-1 h for row-vector points p M)."""
    cam = UsdGeom.Camera(prim).GetCamera(rd.time)
    planes = [np.asarray(h, np.float64) for h in cam.clippingPlanes]
    if not planes:
        return []
    for h in planes:
        if not np.all(np.isfinite(h)):
            rd.error(prim, "clippingPlanes", "a plane is not finite")
    inv = np.linalg.inv(np.array(cam.transform, np.float64))
    return [inv @ h for h in planes]


RECORD_APERTURE = (20.955, 15.2908)      # GfCamera's default apertures (mm), usdrecord's framing camera
RECORD_FOCAL_LENGTH = 50.0
RECORD_CLIPPING = (1.0, 1e6)


def record_camera(positions: np.ndarray, up_axis: str, aspect: float) -> Camera:
    """usdrecord's framing of a stage without a camera (usdAppUtils/frameRecorder.cpp): GfCamera's
    default 50 mm lens looking along -Y-up's -Z (Z up: along +Y), backed away from the bounds'
    centre until the bounds' half-diagonal in the focal plane fills the horizontal field of
    view, plus half the bounds' depth; clipping range [1, 1e6]."""
    if len(positions):
        lo, hi = positions.min(axis=0), positions.max(axis=0)
    else:
        lo, hi = np.zeros(3), np.zeros(3)
    center, dim = (lo + hi) / 2, hi - lo
    z_up = up_axis == "Z"
    across, depth = (np.hypot(dim[0], dim[2]), dim[1]) if z_up else (np.hypot(dim[0], dim[1]), dim[2])
    half_fov = math.atan(RECORD_APERTURE[0] / 2 / RECORD_FOCAL_LENGTH)
    distance = (across / 2) / math.tan(half_fov) + depth / 2
    near, far = RECORD_CLIPPING
    if distance < near:
        distance += near
    back = np.array([0.0, -1.0, 0.0]) if z_up else np.array([0.0, 0.0, 1.0])
    up = np.array([0.0, 0.0, 1.0]) if z_up else np.array([0.0, 1.0, 0.0])
    eye = center + back * distance
    vertical = RECORD_APERTURE[1]
    if aspect < RECORD_APERTURE[0] / RECORD_APERTURE[1]:          # expand: the image is taller
        vertical = RECORD_APERTURE[0] / aspect
    fovy = math.degrees(2 * math.atan(vertical / 2 / RECORD_FOCAL_LENGTH))
    return Camera(eye=eye, rotation=look_at(eye, center, up), projection_matrix=perspective_matrix(fovy, aspect, near, far),
                  near=near, far=far, path="<usdrecord's framing>")


def aperture_aspect(rd: Reader, prim) -> float:
    """The camera's horizontal over vertical aperture (usdrecord takes the image's height from it)."""
    cam = UsdGeom.Camera(prim).GetCamera(rd.time)
    a = cam.aspectRatio
    return float(a) if math.isfinite(a) and abs(a) > 1e-4 else 1.0


FRAME_FIT = 1.1          # usdview's frameFit: the bounds fill 1/1.1 of the view (stageView.resetCam)


def default_camera(positions: np.ndarray, up_axis: str, aspect: float) -> Camera:
    """usdview's framing: 45 degrees vertical field of view, looking at the centre of the
    bounding box from the front and a little above, at the distance that frames its sphere
    with usdview's margin (FRAME_FIT)."""
    if len(positions):
        lo, hi = positions.min(axis=0), positions.max(axis=0)
    else:
        lo, hi = -np.ones(3), np.ones(3)
    center = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6 * max(1.0, float(np.abs(center).max())), 1e-30)
    up = np.array([0.0, 0.0, 1.0]) if up_axis == "Z" else np.array([0.0, 1.0, 0.0])
    front = np.array([0.0, -1.0, 0.0]) if up_axis == "Z" else np.array([0.0, 0.0, 1.0])
    elevation = math.radians(20)
    direction = front * math.cos(elevation) + up * math.sin(elevation)
    half = math.radians(45 / 2)
    half = min(half, math.atan(math.tan(half) * aspect))
    distance = FRAME_FIT * radius / math.sin(half)
    eye = center + direction * distance
    near = max((distance - radius) * 0.5, distance * 1e-4)
    far = (distance + radius) * 1.5
    return Camera(eye=eye, rotation=look_at(eye, center, up),
                  projection_matrix=perspective_matrix(45.0, aspect, near, far), near=near, far=far,
                  path="<default camera>")
