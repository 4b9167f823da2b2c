"""Light culling (--light-cull): a positional light is skipped where it adds under half an 8-bit
step, by the range its attenuation bounds; the error against the unculled image is bounded."""
import dataclasses

import numpy as np
import pytest

from clshade.opencl.features import defines, features_of
from clshade.scene.generate import floor_scene
from clshade.scene.lights import CULL_STEP, light_ranges, material_ranges
from clshade.scene import Light, LightModel, LightType, Material

MAT = Material(ambient=(0.3, 0.3, 0.3), diffuse=(0.7, 0.6, 0.5), specular=(0.4, 0.4, 0.4), shininess=20)


def lamps(n=48, attenuation=(1.0, 0.2, 3.0), ambient=(0.0, 0.0, 0.0)):
    rng = np.random.default_rng(3)
    return [Light(LightType.POINT if k % 3 else LightType.SPOT, position=(rng.uniform(-4, 4), 0.4, rng.uniform(-22, 1)),
                  direction=(0, -1, 0), spot_cutoff=60, spot_exponent=2, diffuse=tuple(rng.uniform(0.3, 1.0, 3)),
                  specular=(0.5, 0.5, 0.5), attenuation=attenuation, ambient=ambient) for k in range(n)]


def test_the_range_is_where_the_bound_falls_to_half_a_step():
    scene = floor_scene(lamps(4), material=MAT).with_settings(light_cull=True)
    R = light_ranges(scene)
    for k in range(4):
        s_c, s_l, s_q = scene.light_attenuation[k]
        bound = scene.light_diffuse[k].max() * 0.7 + scene.light_specular[k].max() * 0.4
        assert bound / (s_c + s_l * R[k] + s_q * R[k] ** 2) == pytest.approx(CULL_STEP, rel=1e-6)


def test_what_is_never_culled():
    sun = Light(LightType.DIRECTIONAL, direction=(0, -1, 0))
    scene = floor_scene([sun] + lamps(2, attenuation=(1, 0, 0)) + lamps(1, ambient=(0.1, 0.1, 0.1)),
                        material=MAT).with_settings(light_cull=True)
    assert np.all(np.isinf(light_ranges(scene)))      # directional, unattenuated, lecture ambient
    assert not features_of(scene).light_ranges
    opengl = scene.with_settings(light_model=LightModel.OPENGL)
    assert np.isfinite(light_ranges(opengl)[-1])      # the opengl model attenuates ambient too
    assert np.all(np.isinf(light_ranges(scene.with_settings(light_cull=False))))


def test_off_by_default_and_compiled_only_when_asked():
    scene = floor_scene(lamps(8), material=MAT)
    assert defines(features_of(scene))["HAS_LIGHT_RANGE"] == "0"
    assert defines(features_of(scene.with_settings(light_cull=True)))["HAS_LIGHT_RANGE"] == "1"


@pytest.mark.parametrize("mode", ["phong", "gouraud"])
def test_culled_image_within_half_a_step_per_culled_light(renderer, mode):
    from clshade.scene import ShadingMode
    scene = floor_scene(lamps(), material=MAT, size=(160, 120), extent=(10.0, 60.0), cells=(10, 60),
                        shading=ShadingMode[mode.upper()])
    exact = renderer.render(scene, read_back=True)
    culled = renderer.render(scene.with_settings(light_cull=True), read_back=True)
    covered = exact.vis_tri >= 0
    diff = np.abs(culled.color[..., :3] - exact.color[..., :3])[covered]
    # at each point at most every light beyond its range is missing, each under half a step
    assert diff.max() <= scene.num_lights * CULL_STEP
    assert diff.max() > 0                                  # something was culled
    assert np.all(culled.color[..., :3][covered] <= exact.color[..., :3][covered] + 1e-6)   # it only removes light


def test_kernels_and_reference_cull_alike(renderer):
    """Culling is per point (lane by lane): the reference leaves out the same lights, so the
    two agree as closely as without culling, up to points within rounding of a range."""
    from clshade.reference import shading as reference
    scene = floor_scene(lamps(), material=MAT, size=(160, 120), extent=(10.0, 60.0)).with_settings(light_cull=True)
    frame = renderer.render(scene, read_back=True)
    ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    err = np.abs(frame.color[..., :3][covered] - ref[covered]).max(axis=1)
    assert np.mean(err > 1e-5) < 0.01 and err.max() <= CULL_STEP + 1e-5


def _with_dim_material(scene):
    """The scene with a second, dim material on every other triangle."""
    dim = Material(ambient=(0.3, 0.3, 0.3), diffuse=(0.12, 0.1, 0.1), specular=(0.05, 0.05, 0.05), shininess=20)
    fields = {"mat_ambient": dim.ambient, "mat_diffuse": dim.diffuse, "mat_specular": dim.specular,
              "mat_emissive": dim.emissive, "mat_vertex_color": 0}
    extra = {f: np.concatenate([getattr(scene, f), np.asarray([v], getattr(scene, f).dtype)])
             for f, v in fields.items()}
    tri_material = (np.arange(scene.num_triangles) // 2 % 2).astype(np.int32)
    return dataclasses.replace(scene, **extra, mat_shininess=np.append(scene.mat_shininess, np.float32(20)),
                               tri_material=tri_material, vertex_material=np.zeros(scene.num_vertices, np.int32))


def test_each_material_culls_by_its_own_range(renderer, monkeypatch):
    """A light's range for a material bounds what it adds to that material: a dim material
    culls a light nearer than the scene's brightest one does (clshade/scene/lights.py material_ranges), and the
    kernels cull each point by its own material's range, as the reference does."""
    from clshade.reference import shading as reference
    scene = _with_dim_material(floor_scene(lamps(), material=MAT, size=(160, 120), extent=(10.0, 60.0),
                                           cells=(10, 60))).with_settings(light_cull=True)
    R = material_ranges(scene)
    assert np.array_equal(R[0], light_ranges(scene)) and np.all(R[1] < R[0])
    for k in range(3):
        s_c, s_l, s_q = scene.light_attenuation[k]
        bound = scene.light_diffuse[k].max() * 0.12 + scene.light_specular[k].max() * 0.05
        assert bound / (s_c + s_l * R[1, k] + s_q * R[1, k] ** 2) == pytest.approx(CULL_STEP, rel=1e-6)
    frame = renderer.render(scene, read_back=True)
    covered = frame.vis_tri >= 0
    err = lambda ref: np.abs(frame.color[..., :3][covered] - ref[covered]).max(axis=1)  # noqa: E731
    own = err(reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary))
    assert np.mean(own > 1e-5) < 0.01 and own.max() <= CULL_STEP + 1e-5
    # the scene's ranges for every material leave more light on the dim one than the kernels do
    monkeypatch.setattr(reference, "material_ranges", lambda s: np.broadcast_to(light_ranges(s), R.shape))
    assert np.mean(err(reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)) > 1e-5) > 0.05


def _tile_masks(renderer, scene):
    """The tile lists of the last frame: (tiles, lights) bool."""
    import pyopencl as cl
    fs = features_of(scene)
    tiles_x, tiles_y = -(-scene.settings.width // 16), -(-scene.settings.height // 16)
    words = np.empty((tiles_x * tiles_y, fs.mask_words), np.uint32)
    cl.enqueue_copy(renderer.queue, words, renderer.frame_buffers.get("tile_lights", words.nbytes))
    bits = np.unpackbits(words.view(np.uint8).reshape(len(words), -1), axis=1, bitorder="little")
    return bits[:, :scene.num_lights].astype(bool), tiles_x


def test_tile_lists_keep_every_light_a_pixel_is_within_range_of(renderer):
    """Phong's per-tile light lists (light_tiles.cl) are conservative: wherever a covered pixel
    lies within a light's range, the light is on its tile's list; and they do leave lights out."""
    scene = floor_scene(lamps(), material=MAT, size=(160, 120), extent=(10.0, 60.0)).with_settings(light_cull=True)
    assert features_of(scene).light_tiles
    frame = renderer.render(scene, read_back=True)
    assert "light_tiles" in frame.stages
    listed, tiles_x = _tile_masks(renderer, scene)
    ys, xs = np.nonzero(frame.vis_tri >= 0)
    t = frame.vis_tri[ys, xs]
    b1, b2 = frame.vis_bary[ys, xs, 0].astype(np.float64), frame.vis_bary[ys, xs, 1].astype(np.float64)
    corners = scene.positions[scene.triangles[t]]
    p = corners[:, 0] * (1 - b1 - b2)[:, None] + corners[:, 1] * b1[:, None] + corners[:, 2] * b2[:, None]
    d2 = ((p[:, None, :] - scene.light_position[None]) ** 2).sum(-1)
    reach = d2 < (light_ranges(scene) * (1 - 1e-4))[None] ** 2          # (pixels, lights)
    # a spot light reaches only the points inside its cone (a margin for the rounding of l)
    to_p = (p[:, None, :] - scene.light_position[None]) / np.sqrt(d2)[..., None]
    cos_to_p = (to_p * scene.light_direction[None]).sum(-1)
    spot = scene.light_type == LightType.SPOT
    inside = cos_to_p >= np.cos(np.radians(scene.light_spot_cutoff))[None] + 1e-4
    reach &= ~spot[None] | inside
    tile = ys // 16 * tiles_x + xs // 16
    assert reach.any() and not (reach & ~listed[tile]).any()
    assert listed[np.unique(tile)].mean() < 0.9                           # and lights are left out
    # the cones leave spot lights out of tiles that are within their range
    near = (d2 < light_ranges(scene)[None] ** 2)[:, spot]
    assert (near & ~listed[tile][:, spot]).any()


def test_tile_lists_change_no_pixel(renderer, monkeypatch):
    """With and without the tile lists (CLSHADE_LIGHT_TILES=0 tests every light per vector of
    pixels) the image is the same, bit for bit."""
    scene = floor_scene(lamps(), material=MAT, size=(160, 120), extent=(10.0, 60.0)).with_settings(light_cull=True)
    tiled = renderer.render(scene, read_back=True)
    monkeypatch.setenv("CLSHADE_LIGHT_TILES", "0")
    assert not features_of(scene).light_tiles
    plain = renderer.render(scene, read_back=True)
    assert "light_tiles" not in plain.stages
    np.testing.assert_array_equal(tiled.image, plain.image)
    np.testing.assert_array_equal(tiled.color, plain.color)
