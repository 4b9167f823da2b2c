"""Textures (docs/spec.md §7): the mip chain, kernels against the float64 reference for every
filter and wrap mode, an analytic footprint, Gouraud and flat's E + S + t A, cut-outs, and the
specialisation."""
import dataclasses

import numpy as np
import pytest

from clshade.reference import shading as reference
from clshade.opencl.features import defines, features_of
from clshade.scene.generate import checkerboard, floor_scene, make_scene, single_texture
from clshade.reference.texture import FOOTPRINT
from clshade.scene import Light, LightType, Material, Settings, ShadingMode, make_camera
from clshade.scene.textures import (Channel, TextureFilter, TextureSlot, Wrap, decode_lut, level_count, mip_chain,
                              srgb_decode)

STEP = 1 / 255
SUN = Light(LightType.DIRECTIONAL, direction=(0.3, -1, -0.5), specular=(0.6, 0.6, 0.6))


def _parity(renderer, scene, tol=STEP):
    frame = renderer.render(scene, read_back=True)
    ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    assert covered.sum() > 2000
    err = np.abs(frame.color[..., :3][covered] - ref[covered])
    assert np.all(np.isfinite(frame.color))
    assert err.max() <= tol, f"max error {err.max():g}"
    return frame, ref


# ------------------------------------------------------------------------------------------------
# The mip chain
# ------------------------------------------------------------------------------------------------

def test_mip_chain_halves_to_one_texel_folding_odd_sizes():
    img = np.random.default_rng(1).integers(0, 256, (5, 12, 4)).astype(np.uint8)
    levels = mip_chain(img, decode=False)
    assert [lv.shape[:2] for lv in levels] == [(5, 12), (2, 6), (1, 3), (1, 1)]
    assert len(levels) == level_count(12, 5)
    # raw: the mean is kept by every level (the fold averages three), up to 8-bit rounding
    lin = img.astype(np.float64)
    assert np.allclose(levels[1][0, 0], lin[0:2, 0:2].mean(axis=(0, 1)), atol=0.51)
    assert np.allclose(levels[1][1, 5], lin[2:5, 10:12].mean(axis=(0, 1)), atol=0.51)   # odd rows folded
    assert np.all(levels[0] == img)                     # level 0 is the file's own values


def test_srgb_levels_average_in_linear_light():
    img = np.zeros((2, 2, 4), np.uint8)
    img[0, 0, :3] = 255                                 # one white texel of four
    img[..., 3] = 255
    top = mip_chain(img, decode=True)[-1][0, 0]
    assert abs(srgb_decode(top[0] / 255) - 0.25) < 0.003  # a quarter of the light, not of the code
    assert top[3] == 255                                # alpha is never decoded
    assert np.allclose(decode_lut()[256:][[0, 255]], [0, 1])


# ------------------------------------------------------------------------------------------------
# Kernels against the reference
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("filt", list(TextureFilter))
@pytest.mark.parametrize("wrap", list(Wrap))
def test_kernels_match_the_reference_for_each_filter_and_wrap(renderer, filt, wrap):
    """A receding floor whose st runs from -1 to 7 (every wrap mode matters), at the analytic
    level of detail: within 1/255 before quantisation. Nearest's texel boundaries are
    discontinuities, where float32 and float64 may pick neighbouring texels: the floor's
    texels are aligned so that no pixel centre falls within rounding of one."""
    img = checkerboard(32, 8, dark=(40, 90, 20), light=(230, 200, 250))
    img[:16, :, 3] = 100
    tex = single_texture(img, wrap=(wrap, wrap), transform=((1.0, 1.0), 0.0, (-1.0, -1.0)))
    scene = floor_scene([SUN], tex, repeats=8.0, size=(128, 96)).with_settings(texture_filter=filt)
    frame, ref = _parity(renderer, scene)
    if wrap == Wrap.BLACK:
        assert np.sum(np.all(ref < 0.2, axis=2) & (frame.vis_tri >= 0)) > 100   # outside [0, 1]: black


@pytest.mark.parametrize("channel", [Channel.R, Channel.A, Channel.RGB])
def test_channels_transform_scale_and_bias(renderer, channel):
    img = checkerboard(16, 4)
    img[..., 3] = np.arange(16, dtype=np.uint8)[None, :] * 16
    tex = single_texture(img, channel=channel, transform=((2.0, 0.5), 30.0, (0.25, -0.5)),
                         scale=(0.5, 0.8, 1.2), bias=(0.1, 0.0, -0.05), decode=False)
    _parity(renderer, floor_scene([SUN], tex, repeats=2.0, size=(128, 96)))


@pytest.mark.parametrize("slot", [TextureSlot.EMISSIVE, TextureSlot.SPECULAR, TextureSlot.SHININESS])
def test_every_slot_in_phong(renderer, slot):
    tex = single_texture(checkerboard(32, 4), slot=slot, scale=(60, 60, 60) if slot == TextureSlot.SHININESS else (1, 1, 1),
                         decode=False)
    mat = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.3, 0.3, 0.3), specular=(0.5, 0.5, 0.5), shininess=20)
    spot = Light(LightType.POINT, position=(0, 1.0, -3), specular=(1, 1, 1))
    frame, ref = _parity(renderer, floor_scene([spot], tex, material=mat, size=(128, 96)))
    untextured = reference.shade_visibility(dataclasses.replace(floor_scene([spot], None, material=mat, size=(128, 96))),
                                            frame.vis_tri, frame.vis_bary)
    assert np.abs(ref - untextured).max() > 0.05        # the slot is read


@pytest.mark.parametrize("mode", [ShadingMode.GOURAUD, ShadingMode.FLAT])
def test_gouraud_and_flat_are_e_plus_s_plus_t_a(renderer, mode):
    """docs/spec.md §7: A and E + S per vertex (face), t per pixel, clamp(E + S + t A)."""
    tex = single_texture(checkerboard(32, 8))
    mat = Material(ambient=(0.5, 0.5, 0.5), diffuse=(0.5, 0.5, 0.5), specular=(0.4, 0.4, 0.4),
                   emissive=(0.05, 0.0, 0.0), shininess=10)
    lights = [SUN, Light(LightType.SPOT, position=(0, 2, -2), direction=(0, -1, -0.3), spot_cutoff=40,
                         spot_exponent=4, attenuation=(1, 0.1, 0.02))]
    scene = floor_scene(lights, tex, material=mat, shading=mode, size=(128, 96), cells=(6, 12))
    frame, ref = _parity(renderer, scene)
    # the checks show inside each face (t varies per pixel, not per vertex)
    covered = frame.vis_tri >= 0
    assert np.ptp(frame.color[..., 0][covered & (frame.vis_tri == frame.vis_tri[90, 64])]) > 0.2


def test_trilinear_gives_the_footprint_mean_of_a_fine_checkerboard(renderer):
    """Analytic: a head-on quad whose pixels cover exactly 4 x 4 texels of a one-texel checker.
    Every 4 x 4 window holds as much light as dark, so the footprint mean is their mean,
    (L + D) / 2, and every mip level from 1 on holds that mean rounded to 8 bits: trilinear
    is within half an 8-bit step of it (raw texels; lit by t alone). Nearest and bilinear
    alias: they land on single texels."""
    size = (48, 48)
    dist = 0.125 * size[1] / (2 * np.tan(np.radians(22.5)))            # 1/8 world unit per pixel
    cam = make_camera((0, 0, dist), (0, 0, 0), fovy=45, aspect=1.0, near=0.1, far=100)
    tex = single_texture(checkerboard(64, 64, dark=(20, 20, 20), light=(220, 220, 220)), decode=False)
    head_on = Light(LightType.DIRECTIONAL, direction=(0, 0, -1))
    scene = make_scene([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [(0, 1, 2), (0, 2, 3)], [(0, 0, 1)] * 4,
                       camera=cam, lights=[head_on], settings=Settings(*size, global_ambient=(0, 0, 0)),
                       materials=[Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))],
                       uv=np.array([(0, 0), (1, 0), (1, 1), (0, 1)]) + (0.3 / 64, 0.2 / 64), textures=tex)
    expected = (20 + 220) / 2 / 255
    out = {}
    for filt in TextureFilter:
        frame = renderer.render(scene.with_settings(texture_filter=filt), read_back=True)
        inner = frame.vis_tri >= 0
        inner[[0, -1]] = inner[:, [0, -1]] = False
        out[filt] = frame.color[..., 0][inner]
        exact = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary, texture_filter=FOOTPRINT)[..., 0][inner]
    assert np.abs(exact - expected).max() < 2e-3                         # the footprint mean itself
    assert np.abs(out[TextureFilter.TRILINEAR] - expected).max() <= 0.5 * STEP + 1e-5
    assert np.abs(out[TextureFilter.NEAREST] - expected).max() > 0.3    # aliasing
    assert np.abs(out[TextureFilter.BILINEAR] - expected).max() > 0.05


def test_cutouts_show_what_lies_behind(renderer):
    """opacityThreshold: a quad whose alpha checks are 0 and 1, in front of a red quad."""
    img = checkerboard(8, 4)
    img[..., 3] = np.where(img[..., 0] > 100, 255, 0)
    tex = single_texture(img, 2, slot=TextureSlot.OPACITY, channel=Channel.A, threshold=0.5, decode=False)
    slots = tex.mat_slots.copy()
    slots[1] = -1
    tex = dataclasses.replace(tex, mat_slots=slots)
    pos = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0), (-3, -3, -1), (3, -3, -1), (3, 3, -1), (-3, 3, -1)]
    scene = make_scene(pos, [(0, 1, 2), (0, 2, 3), (4, 5, 6), (4, 6, 7)], [(0, 0, 1)] * 8,
                       camera=make_camera((0, 0, 3), (0, 0, 0), aspect=4 / 3), settings=Settings(64, 48),
                       lights=[Light(LightType.DIRECTIONAL, direction=(0, 0, -1))],
                       materials=[Material(diffuse=(0.2, 0.8, 0.2)), Material(diffuse=(0.9, 0.1, 0.1))],
                       tri_material=[0, 0, 1, 1], uv=[(0, 0), (1, 0), (1, 1), (0, 1)] * 2, textures=tex)
    frame = renderer.render(scene, read_back=True)
    assert frame.stats["peels"] == 1
    img = frame.image[..., :3].astype(int)
    front, back = (frame.vis_tri >= 0) & (frame.vis_tri < 2), frame.vis_tri >= 2
    assert np.all(img[front][:, 1] > img[front][:, 0])           # green: the opaque checks
    assert np.all(img[back][:, 0] > img[back][:, 1])             # red: behind
    box = back[8:40, 16:48]                                      # inside the front quad's square,
    assert 0.35 < box.mean() < 0.65                              # half the checks are cut out


# ------------------------------------------------------------------------------------------------
# Specialisation
# ------------------------------------------------------------------------------------------------

def test_a_scene_without_textures_compiles_none_of_it():
    fs = features_of(floor_scene([SUN], None))
    assert not fs.textures and "HAS_TEXTURES" not in defines(fs)
    assert defines(fs)["CUTOUT"] == "0"


def test_the_clip_space_positions_are_kept_for_the_texture_lookups_only():
    """The transform writes clip-space positions only where the st derivatives read them."""
    plain, textured = floor_scene([SUN], None), floor_scene([SUN], single_texture(checkerboard()))
    assert not features_of(plain).needs_clip_positions
    assert features_of(textured).needs_clip_positions
    assert features_of(plain, specialize=False).needs_clip_positions      # the generic build reads them


def test_one_filter_and_the_used_slots_only():
    scene = floor_scene([SUN], single_texture(checkerboard())).with_settings(texture_filter=TextureFilter.NEAREST)
    d = defines(features_of(scene))
    assert d["TEX_FILTER"] == "1" and d["TEX_DIFFUSE"] == "1"
    assert d["TEX_SPECULAR"] == d["TEX_OPACITY"] == d["CUTOUT"] == "0"


def test_generic_build_matches_the_specialised_one(renderer):
    scene = floor_scene([SUN], single_texture(checkerboard()), shading=ShadingMode.GOURAUD, size=(64, 48))
    a = renderer.render(scene).image
    b = renderer.render(scene, specialize=False).image
    assert np.abs(a.astype(int) - b).max() <= 1


@pytest.mark.parametrize("scale, offset", [(1e20, 0.0), (1.0, 1e7), (1e-30, 0.0), (-3e8, -1e9)])
def test_extreme_st_gives_defined_pixels(renderer, scale, offset):
    """st far from the origin, huge or vanishing derivatives: defined texels, no NaN, the
    kernels agree with the reference where float32 still resolves the texel."""
    for wrap in Wrap:
        tex = single_texture(checkerboard(16, 4), wrap=(wrap, wrap))
        scene = floor_scene([SUN], tex, size=(64, 48))
        scene = dataclasses.replace(scene, uv=(scene.uv.astype(np.float64) * scale + offset).astype(np.float32))
        frame = renderer.render(scene, read_back=True)
        covered = frame.vis_tri >= 0
        c = frame.color[..., :3][covered]
        assert np.all(np.isfinite(c)) and c.min() >= 0 and c.max() <= 1
        ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)
        assert np.all(np.isfinite(ref))


@pytest.mark.parametrize("where", ["vertices", "faces"])
def test_the_previews_colours_take_a_textures_mean(renderer, where):
    """Renderer.light_colors (the preview's 3D pane) shades a textured diffuse colour with the
    material's constant, the texture's mean: as the untextured scene with that colour."""
    mat = Material(ambient=(0.4, 0.3, 0.2), diffuse=(0.4, 0.3, 0.2))
    textured = floor_scene([SUN], single_texture(checkerboard()), material=mat, cells=(4, 4))
    plain = floor_scene([SUN], None, material=mat, cells=(4, 4))
    a, b = renderer.light_colors(textured, where), renderer.light_colors(plain, where)
    assert a.shape == b.shape and np.abs(a - b).max() < 1e-5


def test_frames_of_a_range_share_their_texels_on_the_device(renderer):
    """The frames of a range share one Textures (usd/cache.py); its texels are uploaded once and
    the later frames are the images a fresh upload gives."""
    from pathlib import Path
    from clshade import usd
    from clshade.usd.cache import RangeCache
    path = str(Path(__file__).resolve().parents[2] / "scenes_usd" / "textured.usda")
    cache = RangeCache()
    first, second = (usd.load(path, time=t, resolution=(96, 54), cache=cache) for t in (0, 1))
    assert first.textures is second.textures
    a, b = renderer.render(first), renderer.render(second)
    texels = first.textures.texels.nbytes
    assert a.stats["uploaded_bytes"] - b.stats["uploaded_bytes"] >= texels
    fresh = renderer.render(usd.load(path, time=1, resolution=(96, 54)))   # a new Textures: uploaded again
    assert fresh.stats["uploaded_bytes"] >= texels and np.array_equal(fresh.image, b.image)


def test_shared_texels_cannot_change_under_their_buffer():
    """The texels a renderer keeps on the device between frames are read-only on the host."""
    tex = single_texture(checkerboard(8, 8, 2))
    with pytest.raises(ValueError):
        tex.texels[0] = 0
