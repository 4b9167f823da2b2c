"""Textured dome lights in the kernels (HAS_DOME, lighting.h dome_irradiance) against the float64
reference, in every shading mode; a scene without a dome compiles none of it."""
import dataclasses

import numpy as np
import pytest

from clshade import reference
from clshade.opencl.features import defines, features_of
from clshade.scene import Light, LightType, Material, ShadingMode
from clshade.scene.dome import DomeMap
from clshade.scene.generate import sphere_scene

SKY = np.zeros((32, 64, 3))
SKY[:16] = (1.0, 0.6, 0.3)
SKY[16:, :32] = (0.0, 0.2, 0.4)


def domed(shading, lights=()):
    s = sphere_scene(list(lights), Material(ambient=(0.7, 0.7, 0.7), diffuse=(0.7, 0.7, 0.7), specular=(0.3, 0.3, 0.3),
                                           shininess=20), shading=shading)
    turn = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])          # the dome's +Y up to world -Z... any rotation
    return dataclasses.replace(s, domes=(DomeMap(SKY, turn, "/Sky"),)).with_settings(global_ambient=(0.0, 0.0, 0.0))


@pytest.mark.parametrize("shading", [ShadingMode.PHONG, ShadingMode.GOURAUD, ShadingMode.FLAT])
def test_a_textured_dome_matches_the_reference(renderer, shading):
    scene = domed(shading, [Light(LightType.DIRECTIONAL, direction=(0.3, -1, -0.5), diffuse=(0.4, 0.4, 0.4))])
    frame = renderer.render(scene, read_back=True)
    assert frame.features.dome and defines(frame.features)["HAS_DOME"] == "1"
    ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    assert np.abs(frame.color[..., :3][covered] - ref[covered]).max() < 1e-5
    lit = frame.color[..., :3][covered]
    assert lit.max() > 0.3 and lit.min() < lit.max() / 4                  # light by normal, not flat ambient


def test_without_a_dome_none_is_compiled():
    fs = features_of(sphere_scene([Light(LightType.DIRECTIONAL)]))
    assert not fs.dome and defines(fs)["HAS_DOME"] == "0"
