"""The lights' reach and the exposure (clshade/scene/lights.py), in closed form."""
import math

import numpy as np

from clshade.scene import Light, LightModel, LightType, Material
from clshade.scene.generate import quad_scene
from clshade.scene.lights import CULL_STEP, exposure_scale, light_ranges, material_ranges


def test_exposure_scale_saturates():
    assert exposure_scale(0) == 1 and exposure_scale(3) == 8 and exposure_scale(-1) == 0.5
    assert math.isfinite(exposure_scale(1e30)) and exposure_scale(1e30) == 2.0 ** 127
    assert exposure_scale(-1e30) == 2.0 ** -149


def test_an_inverse_square_light_reaches_where_it_adds_half_a_step():
    """s_q r^2 = bound / step: with s_diff = 2, m_diff = 0.5 and no specular, r = sqrt(1 / step)."""
    light = Light(LightType.POINT, diffuse=(2, 2, 2), specular=(0, 0, 0), attenuation=(0, 0, 1))
    scene = quad_scene([light], Material(ambient=(0, 0, 0), diffuse=(0.5, 0.25, 0.5))).with_settings(light_cull=True)
    assert light_ranges(scene)[0] == np.float64(1 / CULL_STEP) ** 0.5
    doubled = scene.with_settings(exposure=2.0)                    # 4x the light: twice the reach
    assert light_ranges(doubled)[0] == np.float64(4 / CULL_STEP) ** 0.5


def test_what_is_never_culled():
    sun = Light(LightType.DIRECTIONAL)
    ambient = Light(LightType.POINT, ambient=(0.1, 0.1, 0.1), attenuation=(0, 0, 1))
    unattenuated = Light(LightType.POINT, attenuation=(1, 0, 0))
    scene = quad_scene([sun, ambient, unattenuated]).with_settings(light_cull=True)
    r = light_ranges(scene)
    assert np.all(np.isinf(r))                                   # lecture model: ambient at every distance
    opengl = scene.with_settings(light_model=LightModel.OPENGL)  # d scales the ambient term there
    assert np.isinf(light_ranges(opengl)[0]) and np.isfinite(light_ranges(opengl)[1])
    assert np.isinf(light_ranges(scene.with_settings(light_cull=False))).all()


def test_each_material_reaches_no_farther_than_the_scene():
    light = Light(LightType.POINT, attenuation=(0, 0, 1))
    scene = quad_scene([light], Material(diffuse=(0.8, 0.8, 0.8), specular=(0.5, 0.5, 0.5))).with_settings(light_cull=True)
    assert np.array_equal(material_ranges(scene)[0], light_ranges(scene))
