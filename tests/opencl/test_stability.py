"""docs/spec.md §1's edge cases: defined, finite pixels within the precision clause."""
import dataclasses

import numpy as np
import pytest

from clshade.scene import Light, LightType, Material, Settings, ShadingMode

from conftest import kernel_vs_reference, quad_scene, sphere_scene

STEP = 1 / 255


def check(renderer, scene, tol=STEP):
    k, r, frame = kernel_vs_reference(renderer, scene)
    assert np.all(np.isfinite(frame.color)), "NaN or Inf in the image"
    assert frame.color.min() >= 0 and frame.color.max() <= 1
    assert np.abs(k - r).max() <= tol, np.abs(k - r).max()
    return k, r


@pytest.mark.parametrize("shininess", [1e4, 1e6])
def test_huge_shininess(renderer, shininess):
    light = Light(LightType.DIRECTIONAL, direction=(0, 0, -1), diffuse=(0, 0, 0), specular=(1, 1, 1))
    mat = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=shininess)
    k, r = check(renderer, sphere_scene([light], mat, size=(160, 120), settings=Settings(160, 120, global_ambient=(0, 0, 0))))
    if shininess <= 1e4:
        assert r.max() > 0.5                          # the highlight is there and matches


@pytest.mark.parametrize("exponent", [1e3, 1e6])
def test_huge_spot_exponent(renderer, exponent):
    spot = Light(LightType.SPOT, position=(0, 0, 3), direction=(0, 0, -1), diffuse=(1, 1, 1), specular=(0, 0, 0),
                 spot_cutoff=10, spot_exponent=exponent)
    check(renderer, sphere_scene([spot], Material(ambient=(0, 0, 0)), size=(160, 120),
                                 settings=Settings(160, 120, global_ambient=(0, 0, 0))))


def test_light_on_the_surface(renderer):
    light = Light(LightType.POINT, position=(0, 0, 0), attenuation=(1, 0, 0))
    check(renderer, quad_scene([light], Material(specular=(1, 1, 1), shininess=10)))


@pytest.mark.parametrize("attenuation", [(1e-30, 0, 0), (0, 0, 1e30), (0, 1e-38, 0)])
def test_extreme_attenuation(renderer, attenuation):
    light = Light(LightType.POINT, position=(0.3, 0.2, 1), attenuation=attenuation)
    check(renderer, quad_scene([light]))


def test_zero_and_non_unit_normals(renderer):
    s = quad_scene([Light(LightType.POINT, position=(0.5, 0.5, 2))])
    n = np.array([[0, 0, 0], [0, 0, 7], [0, 0, 1e-30], [1e30, 0, 1e30]], np.float32)
    check(renderer, dataclasses.replace(s, normals=n))


def test_huge_intensity(renderer):
    check(renderer, sphere_scene([Light(LightType.POINT, position=(1, 1, 2), diffuse=(1e30,) * 3,
                                        specular=(1e30,) * 3, attenuation=(1, 0, 1))]))


@pytest.mark.parametrize("offset", [1e6, 1e8])
def test_far_from_the_origin(renderer, offset):
    base = sphere_scene([Light(LightType.POINT, position=(1.5, 1.5, 2), attenuation=(1, 0, 0.1))])
    shift = np.array([offset, -offset, offset])
    cam = dataclasses.replace(base.camera, eye=base.camera.eye + shift)
    far = dataclasses.replace(base, positions=base.positions + shift, light_position=base.light_position + shift,
                              camera=cam)
    a = renderer.render(base, read_back=True)
    b = renderer.render(far, read_back=True)
    assert np.array_equal(a.vis_tri, b.vis_tri)
    assert np.abs(a.color - b.color).max() <= STEP      # the same picture, wherever it is


def test_near_1e_minus_4_far_1e7(renderer):
    base = sphere_scene([Light(LightType.DIRECTIONAL, direction=(0, 0, -1))])
    from clshade.scene import perspective_matrix
    cam = dataclasses.replace(base.camera, near=1e-4, far=1e7,
                              projection_matrix=perspective_matrix(45, 96 / 72, 1e-4, 1e7))
    check(renderer, dataclasses.replace(base, camera=cam))


def test_grazing_light(renderer):
    light = Light(LightType.DIRECTIONAL, direction=(1, 0, -1e-6), specular=(1, 1, 1))
    check(renderer, quad_scene([light], Material(specular=(1, 1, 1), shininess=50)))


@pytest.mark.parametrize("shading", list(ShadingMode))
@pytest.mark.parametrize("specialize", [True, False])
def test_a_shininess_below_the_smallest_normal_float_is_not_zero(renderer, shading, specialize):
    """A shininess of 1.4e-40 (a denormal float) is a positive exponent: where n . h <= 0 the
    highlight is 0 (0^s), not the 1 of a shininess of 0, although the colour stages flush
    denormals (opencl/pack.py normal_exponent). Found by the random scenes' property test."""
    light = Light(LightType.DIRECTIONAL, direction=(0, 0, 1), diffuse=(0, 0, 0), specular=(1, 0, 0))
    mat = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 0, 0), shininess=1.35567e-40)
    scene = quad_scene([light], mat, size=(48, 36), settings=Settings(48, 36), shading=shading)
    k, r, _ = kernel_vs_reference(renderer, scene, specialize=specialize)
    assert r.max() == 0 and np.abs(k - r).max() <= STEP
