"""Blended transparency (docs/spec.md §8): sorted per pixel, whatever the order in the file."""

import dataclasses

import numpy as np
import pytest

from clshade.opencl.features import features_of, stage_options
from clshade.reference.coverage import exact_image
from clshade.scene import Fog, FogMode, Transparency
from clshade.scene.generate import layered_quads

STEP = 1 / 255


def reversed_order(scene):
    """The same scene with its triangles in the opposite order (as prims reversed in a file)."""
    return dataclasses.replace(scene, triangles=scene.triangles[::-1].copy(), tri_material=scene.tri_material[::-1].copy(),
                               tri_shading=scene.tri_shading[::-1].copy(),
                               tri_double_sided=scene.tri_double_sided[::-1].copy())


RED_OVER_BLUE = [(0.5, (1, 0, 0), 0.5), (0.0, (0, 0, 1), 1.0)]
THREE = [(0.2, (1, 0, 0), 0.5), (0.4, (0, 1, 0), 0.3), (0.6, (0.2, 0.4, 1), 0.6), (-0.5, (0.9, 0.9, 0.2), 1.0)]
SHIFTS = [(0, 0), (0.35, 0.25), (-0.3, 0.3), (0, 0)]


@pytest.mark.parametrize("flip", [False, True])
def test_half_opaque_red_over_blue(renderer, flip):
    scene = layered_quads(RED_OVER_BLUE if not flip else RED_OVER_BLUE[::-1])
    frame = renderer.render(scene, read_back=True)
    assert np.abs(frame.color[12, 16, :3] - (0.5, 0, 0.5)).max() <= STEP
    assert tuple(frame.image[12, 16]) == (128, 0, 128, 255)
    assert frame.stats["layers"] == 1


def test_three_translucent_quads_match_the_sorted_composite(renderer):
    scene = layered_quads(THREE, size=(48, 36), shifts=SHIFTS, background=(0.1, 0.1, 0.1))
    exact, alpha, edge = exact_image(scene)
    frame = renderer.render(scene, read_back=True)
    inside = ~edge
    assert np.abs(frame.color[..., :3] - exact)[inside].max() <= STEP
    assert np.abs(frame.color[..., 3] - alpha)[inside].max() <= STEP
    assert frame.stats["layers"] == 3
    again = renderer.render(reversed_order(scene))
    assert np.array_equal(again.image, frame.image)


def test_translucent_over_the_background_has_its_opacity_as_alpha(renderer):
    scene = layered_quads([(0.0, (0, 1, 0), 0.25)], background=(1, 0, 0))
    frame = renderer.render(scene, read_back=True)
    assert np.abs(frame.color[12, 16] - (0.75, 0.25, 0, 0.25)).max() <= STEP     # over the background colour
    assert frame.image[0, 0, 3] == 0


def test_fog_applies_to_each_layer_at_its_depth(renderer):
    scene = layered_quads(THREE, size=(48, 36), shifts=SHIFTS)
    scene = scene.with_settings(fog=Fog(mode=FogMode.LINEAR, start=2.0, end=6.0, color=(0.5, 0.5, 0.5)))
    exact, _, edge = exact_image(scene)
    frame = renderer.render(scene, read_back=True)
    assert np.abs(frame.color[..., :3] - exact)[~edge].max() <= STEP


def test_fewer_layers_leave_the_farthest_out(renderer):
    scene = layered_quads(THREE, size=(48, 36), shifts=SHIFTS)
    exact = renderer.render(scene, read_back=True)
    few = renderer.render(scene.with_settings(transparency=Transparency.LAYERS, transparency_layers=1), read_back=True)
    three = renderer.render(scene.with_settings(transparency=Transparency.LAYERS, transparency_layers=3))
    assert np.array_equal(three.image, exact.image)
    assert few.stats["layers"] == 1 and few.stats["layer_samples_left"] > 0
    assert np.abs(few.color - exact.color).max() > 0.05
    # where only one translucent quad lies over the opaque one, one layer is exact
    single = (np.abs(exact.color - few.color).max(axis=-1) == 0)
    assert single.sum() > 0


def test_samples_and_layers_together(renderer):
    scene = layered_quads(THREE, size=(48, 36), shifts=SHIFTS, background=(0.1, 0.1, 0.1))
    exact, alpha, edge = exact_image(scene)
    frame = renderer.render(scene.with_settings(samples=16), read_back=True)
    assert np.abs(frame.color[..., :3] - exact)[~edge].max() <= STEP
    err = np.abs(frame.color[..., 3] - alpha)[edge]
    assert np.sqrt(np.mean(err ** 2)) < 0.05


def test_an_opaque_scene_builds_and_runs_no_blending(renderer):
    opaque = layered_quads([(0.0, (0, 0, 1), 1.0), (0.5, (1, 0, 0), 1.0)])
    fs = features_of(opaque)
    assert not fs.blend
    assert not any("BLEND" in o for stage in ("setup", "raster", "shade") for o in stage_options(fs, stage))
    frame = renderer.render(opaque)
    assert "blend" not in frame.stages and "layers" not in frame.stats
    translucent = features_of(layered_quads(RED_OVER_BLUE))
    assert translucent.blend and "-DBLEND=1" in stage_options(translucent, "shade")
