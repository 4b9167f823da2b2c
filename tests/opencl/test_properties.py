"""Property-based tests (hypothesis) over random finite scenes in the domain of docs/spec.md: the image
is finite and in [0, 1], and within one 8-bit step of the float64 reference wherever the exact
value is well-conditioned (the same measured-sensitivity bound as `clshade check`).

The generic build is used so that each example costs a frame, not a compile; the specialised
builds have their own parity tests."""
import numpy as np
from hypothesis import HealthCheck, given, settings, strategies as st

from clshade.commands import check
from clshade.scene.generate import quad_scene, sphere_scene
from clshade.scene import Fog, FogDistance, FogEvaluation, FogMode, Light, LightModel, LightType, Material, Settings, ShadingMode

unit = st.floats(0, 1)
color = st.tuples(unit, unit, unit)
bright = st.tuples(*[st.floats(0, 4)] * 3)
coord = st.floats(-4, 4)
position = st.tuples(coord, coord, st.floats(-1, 5))
direction = st.tuples(coord, coord, coord).filter(lambda d: np.linalg.norm(d) > 1e-3)
exponent = st.one_of(st.just(0.0), st.floats(0, 10), st.floats(10, 1e6))


@st.composite
def lights(draw):
    kind = draw(st.sampled_from(list(LightType)))
    return Light(kind, position=draw(position), direction=tuple(np.array(draw(direction)) / np.linalg.norm(draw(direction))),
                 ambient=draw(color), diffuse=draw(bright), specular=draw(bright),
                 attenuation=draw(st.tuples(st.floats(0, 4), st.floats(0, 4), st.floats(0, 4))),
                 spot_cutoff=draw(st.floats(0, 180)), spot_exponent=draw(exponent))


@st.composite
def scenes(draw):
    material = Material(ambient=draw(color), diffuse=draw(color), specular=draw(color), emissive=draw(color),
                        shininess=draw(exponent))
    fog = Fog(mode=draw(st.sampled_from(list(FogMode))), color=draw(color), start=draw(st.floats(0, 5)),
              end=draw(st.floats(0, 10)), density=draw(st.floats(0, 3)),
              distance=draw(st.sampled_from(list(FogDistance))), evaluation=draw(st.sampled_from(list(FogEvaluation))),
              table_size=draw(st.sampled_from([0, 0, 16, 256])))
    s = Settings(48, 36, global_ambient=draw(color), light_model=draw(st.sampled_from(list(LightModel))), fog=fog)
    ls = draw(st.lists(lights(), min_size=0, max_size=4))
    shading = draw(st.sampled_from(list(ShadingMode)))
    if draw(st.booleans()):
        return sphere_scene(ls, material, shading=shading, size=(48, 36), rings=8, settings=s)
    return quad_scene(ls, material, size=(48, 36), settings=s, shading=shading)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(scene=scenes())
def test_random_scenes_are_finite_in_range_and_accurate(renderer, scene):
    row = check.run_case(renderer, check.Case("random", "property", scene), specialize=False)
    assert row["nonfinite"] == 0
    assert row["pass"], row
