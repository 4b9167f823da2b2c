"""The camera: a pinhole (or orthographic) camera in world space, and its constructors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .enums import Projection


@dataclass(frozen=True)
class Camera:
    """A pinhole (or orthographic) camera in world space.

    ``rotation`` maps world directions to eye space (rows: right, up, backward; the camera looks
    along -Z of eye space, as in OpenGL). ``projection_matrix`` maps eye space to clip space
    (column-vector convention, OpenGL's clip volume -w <= x, y, z <= w).
    """

    eye: np.ndarray                      # (3,) float64, world position of the eye
    rotation: np.ndarray                 # (3, 3) float64, world -> eye rotation
    projection_matrix: np.ndarray        # (4, 4) float64, eye -> clip
    near: float
    far: float
    projection: Projection = Projection.PERSPECTIVE
    path: str = "<default camera>"

    @property
    def forward(self) -> np.ndarray:
        """World-space viewing direction (unit)."""
        return -self.rotation[2]

    def clip_matrix(self) -> np.ndarray:
        """(4, 4) float64: eye-relative world positions (column vectors) to clip space, the
        projection after the rotation. The kernels get it in float32 (transform.cl)."""
        rotate = np.eye(4)
        rotate[:3, :3] = self.rotation
        return self.projection_matrix @ rotate

    def world_to_clip(self, points: np.ndarray) -> np.ndarray:
        """(N, 4) clip-space positions of world points (N, 3), made eye-relative first."""
        rel = np.asarray(points, np.float64) - self.eye
        return np.c_[rel, np.ones(len(rel))] @ self.clip_matrix().T

    def max_visible_distance(self, radial: bool) -> float:
        """Largest eye distance inside the frustum: the far plane, or (radial) its farthest corner."""
        if not radial:
            return float(self.far)
        inv = np.linalg.inv(self.projection_matrix)
        corners = [inv @ np.array([x, y, 1.0, 1.0]) for x in (-1, 1) for y in (-1, 1)]
        return float(max(np.linalg.norm(c[:3] / c[3]) for c in corners))


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """World -> eye rotation for a camera at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    if np.linalg.norm(right) < 1e-12:  # looking along up: pick another up
        right = np.cross(np.array([0.0, 0.0, 1.0]) if abs(back[2]) < 0.9 else np.array([1.0, 0, 0]), back)
    right /= np.linalg.norm(right)
    true_up = np.cross(back, right)
    return np.stack([right, true_up, back])


def perspective_matrix(fovy_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL's gluPerspective."""
    f = 1.0 / np.tan(np.radians(fovy_deg) / 2.0)
    return np.array([
        [f / aspect, 0, 0, 0],
        [0, f, 0, 0],
        [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
        [0, 0, -1, 0],
    ], dtype=np.float64)


def make_camera(eye, target, up=(0, 1, 0), fovy=45.0, aspect=4 / 3, near=0.1, far=100.0) -> Camera:
    return Camera(eye=np.asarray(eye, dtype=np.float64), rotation=look_at(eye, target, up),
                  projection_matrix=perspective_matrix(fovy, aspect, near, far), near=near, far=far)
