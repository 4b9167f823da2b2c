"""Lights beyond the kernels' range (issue 33): a light whose distance squared would overflow
float32 is moved in along its direction with its colours scaled by the attenuation's ratio
(opencl/pack.py _within_reach), so the frame agrees with the float64 reference that reads the
light where it is."""
import numpy as np
import pytest

from clshade.scene import Light, LightModel, LightType, Material
from clshade.scene.generate import floor_scene

MAT = Material(ambient=(0.3, 0.3, 0.3), diffuse=(0.7, 0.6, 0.5), specular=(0.4, 0.4, 0.4), shininess=20)


@pytest.mark.parametrize("model", [LightModel.LECTURE, LightModel.OPENGL])
def test_lights_beyond_float32_agree_with_the_reference(renderer, model):
    from clshade.reference import shading as reference
    lights = [Light(LightType.POINT, position=(1e39, 3e38, -2e38), ambient=(0.1, 0.1, 0.1)),   # no fall-off: a sun
              Light(LightType.POINT, position=(0.0, 1e30, 0.0), attenuation=(1.0, 0.0, 1.0),
                    diffuse=(1e36, 1e36, 1e36), ambient=(1e36, 0, 0)),                       # d r^2 = 1e-24: 1e12 left
              Light(LightType.SPOT, position=(0.0, -1e200, 0.0), direction=(0, 1, 0), spot_cutoff=30,
                    attenuation=(0.0, 1.0, 0.0))]                                          # far below: nothing
    scene = floor_scene(lights, material=MAT, size=(64, 48)).with_settings(light_model=model)
    frame = renderer.render(scene, read_back=True)
    ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    assert covered.any() and np.all(np.isfinite(frame.color))
    assert np.abs(frame.color[..., :3][covered] - np.clip(ref[covered], 0, 1)).max() < 1 / 255
