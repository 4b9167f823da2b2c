"""A textured dome light as diffuse light by normal: nine spherical-harmonic coefficients.

A dome of radiance L(w) lights a Lambert surface of normal n with irradiance
E(n) = ∫ L(w) max(n·w, 0) dw; Storm's preview surface reflects m_diff E(n) / pi of it, which
enters the lecture's equation as a_glob m_amb does (docs/spec.md §5). E is smooth: its
spherical-harmonic series up to order 2 keeps it within a few percent (Ramamoorthi and Hanrahan
2001, "An efficient representation for irradiance environment maps"): project L onto the nine
Y_lm, scale band l by A_l (pi, 2 pi / 3, pi / 4), and E(n) / pi is a quadratic polynomial in n.
``polynomial`` folds the basis constants in, so that the kernels evaluate

    E(n) / pi = c0 + c1 y + c2 z + c3 x + c4 xy + c5 yz + c6 (3 z^2 - 1) + c7 xz + c8 (x^2 - y^2)

per channel. ``exact`` integrates the map itself: the report measures the nine coefficients'
error against it. Directions are world axes; the lat-long image follows OpenEXR's convention
(the top row is +Y, the centre column looks along +Z, longitude +pi/2 is +X), turned by the
dome's transform.
"""

from __future__ import annotations

import numpy as np

# the real spherical harmonics' constants, band by band (Y00; Y1-1 Y10 Y11; Y2-2 Y2-1 Y20 Y21 Y22)
BASIS = np.array([0.282095, 0.488603, 0.488603, 0.488603, 1.092548, 1.092548, 0.315392, 1.092548, 0.546274])
BAND_SCALE = np.array([np.pi] + [2 * np.pi / 3] * 3 + [np.pi / 4] * 5)        # A_l: the cosine lobe's


def directions(width: int, height: int) -> tuple:
    """(unit directions (H, W, 3) of the texel centres of a lat-long image, their solid angles (H, W))."""
    lon = np.pi - (np.arange(width) + 0.5) / width * 2 * np.pi            # +pi at the left edge
    lat = np.pi / 2 - (np.arange(height) + 0.5) / height * np.pi          # +pi/2 at the top
    lon, lat = np.meshgrid(lon, lat)
    d = np.stack([np.cos(lat) * np.sin(lon), np.sin(lat), np.cos(lat) * np.cos(lon)], axis=-1)
    solid = np.cos(lat) * (2 * np.pi / width) * (np.pi / height)
    return d, solid


def basis(d: np.ndarray) -> np.ndarray:
    """(..., 9): the nine real spherical harmonics at unit directions d (..., 3)."""
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return BASIS * np.stack([np.ones_like(x), y, z, x, x * y, y * z, 3 * z * z - 1, x * z, x * x - y * y], axis=-1)


def polynomial(latlong: np.ndarray, rotation: np.ndarray | None = None) -> np.ndarray:
    """(9, 3): the coefficients c of E(n) / pi for a linear RGB lat-long image (H, W, 3) of
    radiance, its directions turned by ``rotation`` (3, 3: dome-local row vectors to world)."""
    h, w = latlong.shape[:2]
    d, solid = directions(w, h)
    if rotation is not None:
        d = d @ rotation
    L = np.einsum("hwk,hwc,hw->kc", basis(d), np.asarray(latlong, np.float64)[..., :3], solid)   # L_lm
    return (BAND_SCALE / np.pi * BASIS)[:, None] * L             # E_lm / pi with the basis' constants


def evaluate(c: np.ndarray, n: np.ndarray) -> np.ndarray:
    """E(n) / pi (..., 3) at unit normals n (..., 3) from ``polynomial``'s coefficients."""
    x, y, z = n[..., 0], n[..., 1], n[..., 2]
    terms = np.stack([np.ones_like(x), y, z, x, x * y, y * z, 3 * z * z - 1, x * z, x * x - y * y], axis=-1)
    return terms @ c


def exact(latlong: np.ndarray, n: np.ndarray, rotation: np.ndarray | None = None) -> np.ndarray:
    """E(n) / pi (N, 3) by integrating the map over the hemisphere of each normal (N, 3)."""
    h, w = latlong.shape[:2]
    d, solid = directions(w, h)
    if rotation is not None:
        d = d @ rotation
    weights = np.maximum(np.asarray(n, np.float64) @ d.reshape(-1, 3).T, 0.0) * solid.ravel()   # (N, H W)
    return weights @ np.asarray(latlong, np.float64)[..., :3].reshape(-1, 3) / np.pi


class DomeMap:
    """One textured dome: its lat-long radiance (linear RGB, color * intensity * 2^exposure
    applied; a small copy of the file's image) and the rotation of its directions to world."""

    def __init__(self, latlong: np.ndarray, rotation: np.ndarray, path: str = "", exact: bool = False):
        self.latlong = np.ascontiguousarray(latlong, np.float64)
        self.rotation = np.asarray(rotation, np.float64).reshape(3, 3)
        self.path = path
        self.exact = exact             # the float64 reference integrates the map itself (the report's exact image)
        self.coefficients = polynomial(self.latlong, self.rotation)

    def integrated(self) -> "DomeMap":
        """The same dome, lit by the exact integral of its map in the float64 reference."""
        return DomeMap(self.latlong, self.rotation, self.path, exact=True)

    def __repr__(self) -> str:
        return f"DomeMap({self.path!r}, {self.latlong.shape[1]}x{self.latlong.shape[0]})"


def coefficients(domes) -> np.ndarray:
    """(9, 3): the sum of the domes' polynomials (zero without any)."""
    return sum((d.coefficients for d in domes), np.zeros((9, 3)))


def irradiance(domes, n: np.ndarray) -> np.ndarray:
    """E(n) / pi of every dome at normals n (N, 3): the nine coefficients' polynomial, never
    negative (order 2 rings a little below zero where a bright sky meets a dark ground), or for
    a dome made ``integrated`` the integral of its map."""
    n = np.asarray(n, np.float64)
    fitted = [d for d in domes if not d.exact]
    out = np.maximum(evaluate(coefficients(fitted), n), 0.0) if fitted else np.zeros((len(n), 3))
    for d in domes:
        if d.exact:
            for a in range(0, len(n), 4096):                   # (4096, H W) weights at a time
                out[a:a + 4096] += exact(d.latlong, n[a:a + 4096], d.rotation)
    return out


def shrink(image: np.ndarray, width: int = 128) -> np.ndarray:
    """A lat-long image box-filtered down to ``width`` x ``width / 2`` texels (order 2 needs no more)."""
    h, w = image.shape[:2]
    if w <= width:
        return np.asarray(image, np.float64)
    fy, fx = max(1, h // (width // 2)), max(1, w // width)
    h2, w2 = h // fy * fy, w // fx * fx
    return np.asarray(image[:h2, :w2], np.float64).reshape(h2 // fy, fy, w2 // fx, fx, -1).mean(axis=(1, 3))
