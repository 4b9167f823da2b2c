"""Kernel against the float64 reference, term by term, on PoCL: within 1e-5 before quantisation."""
import dataclasses

import numpy as np
import pytest

from pathlib import Path

from clshade import usd
from clshade.opencl.features import features_of
from clshade.scene import Light, LightModel, LightType, Material, ShadingMode, Settings

from conftest import kernel_vs_reference, sphere_scene

TOL = 1e-5
BLACK = (0.0, 0.0, 0.0)


def only(**kw):
    base = dict(ambient=BLACK, diffuse=BLACK, specular=BLACK, emissive=BLACK, shininess=0.0)
    base.update(kw)
    return Material(**base)


def no_ambient(size=(96, 72)):
    return Settings(width=size[0], height=size[1], global_ambient=BLACK)


def check(renderer, scene, tol=TOL, precision="single", **kw):
    k, r, frame = kernel_vs_reference(renderer, scene, precision, **kw)
    assert len(k) > 500, "the scene should cover pixels"
    assert np.all(np.isfinite(k))
    err = np.abs(k - r).max()
    assert err <= tol, f"max error {err:g}"
    return k, r


DIR = Light(LightType.DIRECTIONAL, direction=(-0.4, -0.6, -1), diffuse=(0.9, 0.7, 0.5), specular=(1, 1, 1))
POINT = Light(LightType.POINT, position=(1.5, 1.5, 2), diffuse=(0.8, 0.9, 0.6), specular=(0.7, 0.7, 0.7),
              attenuation=(0.3, 0.2, 0.1))
SPOT = Light(LightType.SPOT, position=(0, 2.5, 1.5), direction=(0, -1, -0.5), diffuse=(1, 1, 1),
             specular=(1, 1, 1), spot_cutoff=25, spot_exponent=8, attenuation=(1, 0, 0.05))


def test_global_ambient(renderer):
    s = sphere_scene([DIR], only(ambient=(0.5, 0.3, 0.2)), settings=Settings(96, 72, global_ambient=(0.4, 0.6, 0.8)))
    k, r = check(renderer, s)
    assert np.allclose(r, [0.2, 0.18, 0.16])        # a_glob * m_amb, everywhere


def test_emission(renderer):
    k, r = check(renderer, sphere_scene([DIR], only(emissive=(0.1, 0.6, 0.3)), settings=no_ambient()))
    assert np.allclose(r, [0.1, 0.6, 0.3])


def test_per_light_ambient(renderer):
    light = Light(LightType.DIRECTIONAL, direction=(0, 0, -1), ambient=(0.3, 0.2, 0.1), diffuse=BLACK, specular=BLACK)
    k, r = check(renderer, sphere_scene([light], only(ambient=(1, 1, 1)), settings=no_ambient()))
    assert np.allclose(r, [0.3, 0.2, 0.1])


def test_diffuse(renderer):
    check(renderer, sphere_scene([DIR], only(diffuse=(0.8, 0.6, 0.4)), settings=no_ambient()))


@pytest.mark.parametrize("shininess", [0.0, 1.0, 10.0, 128.0])
def test_specular(renderer, shininess):
    check(renderer, sphere_scene([DIR], only(specular=(1, 1, 1), shininess=shininess), settings=no_ambient()))


def test_attenuation(renderer):
    check(renderer, sphere_scene([POINT], only(diffuse=(1, 1, 1)), settings=no_ambient()))


@pytest.mark.parametrize("where", ["inside", "outside", "edge"])
def test_spot(renderer, where):
    cutoff = {"inside": 60.0, "outside": 2.0, "edge": 20.0}[where]
    spot = Light(LightType.SPOT, position=(0, 0, 3), direction=(0, 0, -1), diffuse=(1, 1, 1), specular=BLACK,
                 spot_cutoff=cutoff, spot_exponent=4)
    s = sphere_scene([spot], only(diffuse=(1, 1, 1)), settings=no_ambient())
    k, r, frame = kernel_vs_reference(renderer, s)
    err = np.abs(k - r).max(axis=1)
    if where == "edge":
        # pixels whose cone test rounds differently sit exactly on the edge: at most a handful
        assert np.mean(err > TOL) < 0.01
        assert np.any(r.max(axis=1) == 0) and np.any(r.max(axis=1) > 0)
    else:
        assert err.max() <= TOL
        lit = r.max(axis=1) > 0
        assert lit.mean() > 0.9 if where == "inside" else lit.mean() < 0.1


@pytest.mark.parametrize("kind", [LightType.DIRECTIONAL, LightType.POINT, LightType.SPOT])
def test_light_types(renderer, kind):
    check(renderer, sphere_scene([{LightType.DIRECTIONAL: DIR, LightType.POINT: POINT, LightType.SPOT: SPOT}[kind]]))


@pytest.mark.parametrize("n", [1, 2, 5, 16])
def test_many_lights(renderer, n):
    rng = np.random.default_rng(n)
    lights = []
    for i in range(n):
        kind = LightType(i % 3)
        lights.append(Light(kind, position=tuple(rng.uniform(-3, 3, 3) + (0, 0, 3)),
                            direction=tuple(rng.normal(size=3) - (0, 0, 1)),
                            ambient=tuple(rng.uniform(0, 0.05, 3)), diffuse=tuple(rng.uniform(0, 0.3, 3)),
                            specular=tuple(rng.uniform(0, 0.3, 3)), attenuation=(1, 0.1, 0.05),
                            spot_cutoff=float(rng.uniform(10, 80)), spot_exponent=float(rng.uniform(0, 20))))
    check(renderer, sphere_scene(lights))


@pytest.mark.parametrize("mode", list(ShadingMode))
@pytest.mark.parametrize("model", list(LightModel))
def test_shading_modes_and_light_models(renderer, mode, model):
    s = sphere_scene([DIR, POINT, SPOT], shading=mode, settings=Settings(96, 72, light_model=model))
    check(renderer, s)


@pytest.mark.parametrize("mode", list(ShadingMode))
def test_double_precision(renderer, mode):
    if not renderer.fp64:
        pytest.skip("device without fp64")
    check(renderer, sphere_scene([DIR, POINT, SPOT], shading=mode), tol=1e-12, precision="double")


def test_generic_kernel_matches_specialised(renderer):
    s = sphere_scene([DIR, POINT, SPOT])
    a = renderer.render(s, read_back=True)
    b = renderer.render(s, read_back=True, specialize=False)
    assert np.abs(a.color - b.color).max() <= 1e-6
    assert a.features.describe()["left_out"] and not b.features.describe()["left_out"]


def test_opengl_model_differs_where_spec_says():
    """opengl attenuates the per-light ambient and drops specular on faces away from the light."""
    from clshade.reference import shading as reference
    from clshade.scene import make_camera
    from clshade.scene.generate import make_scene
    p = np.array([[0.0, 0.0, 0.0]])
    n = np.array([[0.0, 0.0, 1.0]])
    v = np.array([[0.0, 0.0, 1.0]])
    light = Light(LightType.POINT, position=(0, 0, -1), ambient=(0.5, 0.5, 0.5), diffuse=(1, 1, 1),
                  specular=(1, 1, 1), attenuation=(2, 0, 0))
    sc = make_scene([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)], camera=make_camera((0, 0, 3), (0, 0, 0)),
                    lights=[light], settings=Settings(global_ambient=BLACK))
    mats = [np.array([[1.0, 1, 1]])] * 3 + [np.zeros((1, 3)), np.array([0.0])]
    lec = reference.lighting(p, n, v, *mats, sc, LightModel.LECTURE)
    gl = reference.lighting(p, n, v, *mats, sc, LightModel.OPENGL)
    assert np.allclose(lec, 0.5)                  # ambient unattenuated; l + v = 0: no highlight
    assert np.allclose(gl, 0.25)                  # ambient attenuated, no specular from behind


@pytest.mark.parametrize("specialize", [True, False])
def test_mixed_shading_modes_in_one_scene(renderer, specialize):
    """Flat, Gouraud and Phong meshes side by side: each 16-pixel group computes the modes its
    pixels use and picks per pixel."""
    scene = usd.load(str(Path(__file__).resolve().parents[2] / "scenes_usd" / "three_shadings.usda"),
                     resolution=(180, 68))
    assert len(np.unique(scene.tri_shading)) == 3
    k, r, frame = kernel_vs_reference(renderer, scene, specialize=specialize)
    assert len(np.unique(scene.tri_shading[frame.vis_tri[frame.vis_tri >= 0]])) == 3
    assert np.abs(k - r).max() < TOL


@pytest.mark.parametrize("mode", list(ShadingMode))
@pytest.mark.parametrize("ev", [-1.5, 0.0, 2.0])
def test_exposure_scales_i_tot_before_the_clamp(renderer, mode, ev):
    """docs/spec.md §5: i_tot times 2^EV, every term, before the clamp; exactly as the reference."""
    base = sphere_scene([DIR, POINT], only(ambient=(0.3, 0.2, 0.1), diffuse=(0.6, 0.5, 0.4), specular=(0.5, 0.5, 0.5),
                                           emissive=(0.05, 0.1, 0), shininess=20))
    s = base.with_shading(mode).with_settings(exposure=ev)
    k, r = check(renderer, s)
    k0, r0 = kernel_vs_reference(renderer, base.with_shading(mode))[:2]
    unclamped = (r0 < 1).all(axis=1)
    if ev < 0 and mode == ShadingMode.PHONG:                 # where nothing clamped: exactly 2^EV
        assert unclamped.mean() > 0.5 and np.allclose(r[unclamped], r0[unclamped] * 2.0 ** ev, atol=1e-12)
    assert (ev > 0) == (r.mean() > r0.mean()) or ev == 0


def test_exposure_is_compiled_only_where_used():
    from clshade.opencl.features import defines, features_of
    s = sphere_scene([DIR], only(diffuse=(1, 1, 1)))
    assert defines(features_of(s))["HAS_EXPOSURE"] == "0"
    assert defines(features_of(s.with_settings(exposure=1.0)))["HAS_EXPOSURE"] == "1"


def test_srgb_display_transform_matches_the_reference(renderer):
    """--display srgb encodes the clamped colour with sRGB's transfer function as the shading
    stage stores it: the 8-bit image is the reference's encoded value, rounded, within one step."""
    from clshade.reference import shading as reference
    from clshade.scene import Display
    s = sphere_scene([DIR], only(diffuse=(0.8, 0.6, 0.4), ambient=(0.2, 0.2, 0.2))).with_settings(display=Display.SRGB)
    frame = renderer.render(s, read_back=True)
    linear = reference.shade_visibility(s, frame.vis_tri, frame.vis_bary)
    want = np.rint(reference.display(s, linear) * 255)
    got = frame.image[..., :3].astype(float)
    assert np.abs(got - want).max() <= 1
    plain = renderer.render(s.with_settings(display=Display.NONE)).image[..., :3].astype(float)
    covered = frame.vis_tri >= 0
    assert got[covered].mean() > plain[covered].mean() + 20          # mid-tones brighter, as usdview shows


@pytest.mark.parametrize("kind", ["directional", "spot"])
def test_a_bright_light_dimmed_by_exposure_or_its_cone_is_not_capped_first(renderer, kind):
    """A light 8x as bright under EV -3 is the same light at EV 0, also where its term passes 2
    before the exposure or the spot factor brings it below 1 (each light's share is capped at 2
    only after both, docs/NOTES.md)."""
    light = DIR if kind == "directional" else SPOT

    def lit(scale, ev):
        bright = Light(light.type, position=light.position, direction=light.direction,
                       diffuse=tuple(scale * c for c in light.diffuse), spot_cutoff=light.spot_cutoff,
                       spot_exponent=light.spot_exponent, attenuation=light.attenuation)
        return sphere_scene([bright], only(diffuse=(1, 1, 1)), settings=no_ambient()).with_settings(exposure=ev)

    k8, r8 = check(renderer, lit(8.0, -3.0))
    k1, r1 = check(renderer, lit(1.0, 0.0))
    assert np.abs(r8 - r1).max() < 1e-9 and np.abs(k8 - k1).max() < 2e-6
    assert (r1 > 0.25).mean() > 0.1                # terms above 2 before the exposure: 8 r1 > 2


def _with_hidden_material(scene, shininess):
    """The scene with a second material, of another shininess, on one triangle facing away."""
    centroid_z = scene.positions[scene.triangles].mean(axis=1)[:, 2]
    tri_material = scene.tri_material.copy()
    tri_material[np.argmin(centroid_z)] = 1
    extra = {f: np.concatenate([getattr(scene, f), getattr(scene, f)[:1]])
             for f in ("mat_ambient", "mat_diffuse", "mat_specular", "mat_emissive", "mat_vertex_color")}
    return dataclasses.replace(scene, **extra, tri_material=tri_material,
                               mat_shininess=np.append(scene.mat_shininess, np.float32(shininess)))


@pytest.mark.parametrize("shininess", [40.0, 7.0])
def test_shared_exponents_built_in_change_no_pixel(renderer, shininess):
    """A shininess and a spot exponent that the whole scene shares are compile-time constants,
    and so are the 2-4 integer shininesses of a scene's materials (clshade/opencl/features.py): the same
    pixels, bit for bit, as the same exponents read at run time."""
    base = sphere_scene([POINT, SPOT], only(diffuse=(0.5, 0.4, 0.3), specular=(1, 1, 1), shininess=shininess),
                        settings=no_ambient())
    dark = Light(LightType.SPOT, position=(0, -2, 1), direction=(0, 1, 0), diffuse=BLACK, specular=BLACK,
                 spot_cutoff=40, spot_exponent=3)      # adds exact zeros, after the others
    run_time = _with_hidden_material(base.with_lights([POINT, SPOT, dark]), shininess + 0.5)
    in_set = _with_hidden_material(base, shininess + 1)
    assert (features_of(base).shininess_int, features_of(base).spot_exponent_int) == (int(shininess), 8)
    assert features_of(run_time).shininess_int == features_of(run_time).spot_exponent_int == 0
    assert features_of(run_time).shininess_set == ()
    assert features_of(in_set).shininess_set == (int(shininess), int(shininess) + 1)
    k, r = check(renderer, base)
    assert np.array_equal(k, kernel_vs_reference(renderer, run_time)[0])
    assert np.array_equal(k, kernel_vs_reference(renderer, in_set)[0])
