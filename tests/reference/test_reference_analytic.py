"""The float64 reference (clshade/reference/) on cases with answers in closed form."""
import numpy as np
import pytest

from clshade import reference
from clshade.scene import Light, LightModel, LightType, Material, Settings
from clshade.scene.generate import quad_scene

N = np.array([[0.0, 0.0, 1.0]])


def lit(light, material=Material(ambient=(0.2, 0.2, 0.2), diffuse=(0.5, 0.5, 0.5), specular=(1, 1, 1),
                                 shininess=10), p=(0.0, 0.0, 0.0), v=(0.0, 0.0, 1.0), **settings):
    scene = quad_scene([light], material, settings=Settings(**settings))
    m = material
    one = lambda x: np.asarray([x], np.float64)  # noqa: E731
    return reference.lighting(one(p), N, one(v), one(m.ambient), one(m.diffuse), one(m.specular), one(m.emissive),
                              np.array([m.shininess], np.float64), scene)[0]


def test_a_light_along_the_normal():
    """n.l = 1 and h = n: i = a_glob m_amb + m_diff s_diff + m_spec s_spec, clamped."""
    sun = Light(LightType.DIRECTIONAL, direction=(0, 0, -1), diffuse=(0.4, 0.4, 0.4), specular=(0.3, 0.3, 0.3))
    assert lit(sun, global_ambient=(0.5, 0.5, 0.5)) == pytest.approx(0.5 * 0.2 + 0.5 * 0.4 + 0.3)


def test_a_light_at_sixty_degrees():
    """n.l = cos 60 = 1/2, the eye along n: n.h = cos 30, specular (cos 30)^10."""
    d = np.array([np.sin(np.pi / 3), 0, -np.cos(np.pi / 3)])
    sun = Light(LightType.DIRECTIONAL, direction=tuple(d), diffuse=(1, 1, 1), specular=(1, 1, 1))
    want = 0.5 * 0.5 + np.cos(np.pi / 6) ** 10
    assert lit(sun, global_ambient=(0, 0, 0)) == pytest.approx(want, rel=1e-12)


def test_attenuation_and_a_spot_cone():
    """d = 1 / (1 + r^2) at r = 2; a spot whose axis points at the point: c_spot = 1, and one
    that misses it by more than its cutoff: dark."""
    point = Light(LightType.POINT, position=(0, 0, 2), diffuse=(1, 1, 1), specular=(0, 0, 0), attenuation=(1, 0, 1))
    assert lit(point, global_ambient=(0, 0, 0)) == pytest.approx(0.5 / 5)
    spot = Light(LightType.SPOT, position=(0, 0, 2), direction=(0, 0, -1), spot_cutoff=10, spot_exponent=3,
                 diffuse=(1, 1, 1), specular=(0, 0, 0), attenuation=(1, 0, 0))
    assert lit(spot, global_ambient=(0, 0, 0)) == pytest.approx(0.5)
    assert lit(spot, p=(1.0, 0.0, 0.0), global_ambient=(0, 0, 0)) == pytest.approx(0.0)


def test_the_opengl_model_attenuates_the_lights_ambient():
    point = Light(LightType.POINT, position=(0, 0, 1), ambient=(1, 1, 1), diffuse=(0, 0, 0), specular=(0, 0, 0),
                  attenuation=(2, 0, 0))
    assert lit(point, global_ambient=(0, 0, 0)) == pytest.approx(0.2)
    assert lit(point, global_ambient=(0, 0, 0), light_model=LightModel.OPENGL) == pytest.approx(0.1)
