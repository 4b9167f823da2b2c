"""Textured domes as nine spherical-harmonic coefficients (clshade/scene/dome.py), against
irradiances known in closed form and against the integral of the map."""
import numpy as np
import pytest

from clshade.scene import dome

NORMALS = np.array([[0, 0, 1], [1, 0, 0], [0, -1, 0], [0.6, 0.8, 0], [0, 1, 0]], np.float64)


def test_a_uniform_dome_gives_its_radiance():
    """E(n) / pi = L for a dome of constant radiance L, whatever the normal."""
    c = dome.polynomial(np.full((32, 64, 3), 0.7))
    assert dome.evaluate(c, NORMALS) == pytest.approx(np.full((5, 3), 0.7), abs=2e-3)


def test_a_sky_over_a_dark_ground():
    """Radiance 1 above the horizon (+Y), 0 below: E / pi = (1 + n_y) / 2 exactly, which the
    order-2 series gives to within a few hundredths (its known bound for a step)."""
    sky = np.zeros((64, 128, 3))
    sky[:32] = 1
    want = (1 + NORMALS[:, 1]) / 2
    assert dome.exact(sky, NORMALS)[:, 0] == pytest.approx(want, abs=2e-3)
    assert dome.evaluate(dome.polynomial(sky), NORMALS)[:, 0] == pytest.approx(want, abs=0.05)
    assert np.all(dome.irradiance([dome.DomeMap(sky, np.eye(3))], NORMALS) >= 0)


def test_the_lat_long_convention_and_the_domes_rotation():
    """OpenEXR's lat-long: the left edge is longitude +pi, longitude +pi/2 is +X and 0 is +Z,
    the top row +Y; a dome turned by R lights R's directions."""
    d, _ = dome.directions(2, 1)                        # two texels on the equator, at +pi/2 and -pi/2
    assert np.allclose(d[0], [(1, 0, 0), (-1, 0, 0)], atol=1e-12)
    d, solid = dome.directions(4, 2)
    assert np.all(d[0, :, 1] > 0) and solid.sum() == pytest.approx(4 * np.pi, rel=0.15)
    bright = np.zeros((32, 64, 3))
    bright[:, 16, :] = 1                                  # a meridian at longitude +pi/2: +X
    e = dome.irradiance([dome.DomeMap(bright, np.eye(3))], np.array([[1.0, 0, 0], [-1.0, 0, 0]]))
    assert e[0, 0] > 10 * e[1, 0]
    turn = np.array([[0, 0, -1.0], [0, 1, 0], [1.0, 0, 0]])     # +X -> -Z
    e = dome.irradiance([dome.DomeMap(bright, turn)], np.array([[0, 0, -1.0], [0, 0, 1.0]]))
    assert e[0, 0] > 10 * e[1, 0]


def test_an_integrated_dome_is_the_integral():
    img = np.random.default_rng(1).uniform(0, 2, (16, 32, 3))
    m = dome.DomeMap(img, np.eye(3))
    assert np.allclose(dome.irradiance([m.integrated()], NORMALS), dome.exact(img, NORMALS))
    assert np.abs(dome.irradiance([m], NORMALS) - dome.exact(img, NORMALS)).max() < 0.1 * img.mean()
