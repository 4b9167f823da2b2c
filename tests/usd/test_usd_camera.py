"""docs/spec.md §5: cameras, and usdview's framing (clshade/usd/camera.py)."""
import math

import numpy as np
import pytest

from clshade.scene import Projection

from usd_scenes import load, quad


# --- camera -------------------------------------------------------------------------------------

def test_camera_aperture_expands_to_image_aspect(tmp_path):
    body = """
    def Camera "Cam" {
        float focalLength = 50
        float horizontalAperture = 36
        float verticalAperture = 36
        float2 clippingRange = (0.5, 200)
        double3 xformOp:translate = (0, 0, 5)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    """ + quad()
    s = load(tmp_path, body, resolution=(200, 100))
    P = s.camera.projection_matrix
    assert P[1, 1] == pytest.approx(2 * 50 / 36)          # vertical kept
    assert P[0, 0] == pytest.approx(2 * 50 / 72)          # horizontal widened to 2:1
    assert (s.camera.near, s.camera.far) == pytest.approx((0.5, 200))
    s = load(tmp_path, body, resolution=(100, 200))
    assert s.camera.projection_matrix[0, 0] == pytest.approx(2 * 50 / 36)


def test_orthographic_camera(tmp_path):
    s = load(tmp_path, 'def Camera "C" { token projection = "orthographic" }' + quad())
    assert s.camera.projection == Projection.ORTHOGRAPHIC


def test_default_camera_frames_the_bounding_sphere(tmp_path):
    """With usdview's margin: the sphere fills 1/1.1 of the view's height."""
    s = load(tmp_path, quad())
    cam = s.camera
    center = np.zeros(3)
    dist = np.linalg.norm(cam.eye - center)
    assert dist == pytest.approx(1.1 * math.sqrt(2) / math.sin(math.radians(22.5)), rel=1e-6)
    assert cam.eye[1] > 0 and cam.eye[2] > 0                 # in front (+Z for Y up) and above
    assert np.allclose(cam.forward, (center - cam.eye) / dist)
    assert cam.near < dist - math.sqrt(2) and cam.far > dist + math.sqrt(2)


def test_default_camera_z_up(tmp_path):
    s = load(tmp_path, quad(), header='upAxis = "Z"')
    assert s.camera.eye[1] < 0 and s.camera.eye[2] > 0
