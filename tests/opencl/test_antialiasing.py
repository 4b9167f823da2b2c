"""Anti-aliasing (docs/spec.md §8): coverage samples against exact covered areas."""

from pathlib import Path

import numpy as np
import pyopencl as cl
import pytest

from clshade import usd
from clshade.opencl.features import features_of, stage_options
from clshade.reference import raster
from clshade.reference.coverage import exact_image
from clshade.scene.generate import halfplane_scene
from clshade.scene.samples import SAMPLE_COUNTS, sample_offsets, sample_positions

ROOT = Path(__file__).resolve().parents[2]

SIZE = (64, 48)


def _F(u):
    """The antiderivative of clamp(u, 0, 1)."""
    return np.where(u < 0, 0.0, np.where(u > 1, u - 0.5, u * u / 2))


def covered_areas(angle_deg: float, size=SIZE) -> np.ndarray:
    """Closed form: the area of each pixel's square under halfplane_scene's edge (below the line
    y = H/2 + m (x - W/2)): the integral over the square's width of clamp(y0 + 1 - line(x), 0, 1)."""
    W, H = size
    m = np.tan(np.radians(angle_deg))
    x0, y0 = np.meshgrid(np.arange(W, dtype=float), np.arange(H, dtype=float))
    u0 = y0 + 1 - (H / 2 + m * (x0 - W / 2))
    return (_F(u0) - _F(u0 - m)) / m


@pytest.mark.parametrize("angle", [3, 20])
def test_the_reference_coverage_is_the_closed_form(angle):
    _, alpha, _ = exact_image(halfplane_scene(angle, SIZE))
    assert np.abs(alpha - covered_areas(angle)).max() < 1e-9


# (samples, RMS bound, largest error bound) over the edge pixels, at 3 and at 20 degrees
BOUNDS = [(16, 0.05, 1 / 8 + 1 / 255), (4, 0.13, 0.3)]


@pytest.mark.parametrize("angle", [3, 20])
@pytest.mark.parametrize("samples,rms_bound,max_bound", BOUNDS)
def test_half_plane_edge_coverage(renderer, angle, samples, rms_bound, max_bound):
    exact = covered_areas(angle)
    edge = (exact > 1e-9) & (exact < 1 - 1e-9)
    frame = renderer.render(halfplane_scene(angle, SIZE).with_settings(samples=samples))
    alpha = frame.image[..., 3] / 255.0
    err = (alpha - exact)[edge]
    assert np.sqrt(np.mean(err ** 2)) < rms_bound
    assert np.abs(err).max() <= max_bound
    # white on black: the colour is the coverage too, resolved in linear light
    assert np.array_equal(frame.image[..., 0], frame.image[..., 3])


def test_one_sample_is_the_centre_and_more_samples_do_better(renderer):
    exact = covered_areas(20)
    edge = (exact > 1e-9) & (exact < 1 - 1e-9)
    rms = []
    for n in SAMPLE_COUNTS:
        alpha = renderer.render(halfplane_scene(20, SIZE).with_settings(samples=n)).image[..., 3] / 255.0
        if n == 1:
            assert set(np.unique(alpha)) <= {0.0, 1.0}
        rms.append(np.sqrt(np.mean((alpha - exact)[edge] ** 2)))
    assert rms == sorted(rms, reverse=True) and rms[-1] < rms[0] / 5


def test_each_sample_plane_is_the_references_words(renderer):
    """The kernels' plane s is the reference rasterizer's words at sample s's offset, bit for bit."""
    scene = usd.load(str(ROOT / "scenes_usd" / "three_shadings.usda"), resolution=(48, 27))
    n = 4
    renderer.render(scene.with_settings(samples=n))
    buf = renderer.frame_buffers.bufs["vis_packed"]
    npix = 48 * 27
    words = np.empty(buf.size // 8, np.uint64)
    cl.enqueue_copy(renderer.queue, words, buf)
    align = max(16, renderer.device.mem_base_addr_align // 64)         # as opencl/planes.py plane_words
    plane = -(-npix // align) * align
    for s, offset in enumerate(sample_offsets(n)):
        want = raster.visibility_words(scene, sample=tuple(int(v) for v in offset)).ravel()
        got = words[s * plane: s * plane + npix]
        assert np.array_equal(got, want), f"sample {s}"


def test_patterns_are_n_rooks_and_exact_in_sub_pixels():
    for n in SAMPLE_COUNTS:
        p = sample_positions(n)
        assert len(set(np.floor(p[:, 0] * n))) == n and len(set(np.floor(p[:, 1] * n))) == n
        assert np.array_equal(sample_offsets(n), (p - 0.5) * 256)
    assert np.array_equal(sample_offsets(1), [[0, 0]])


def test_one_sample_compiles_no_sample_loop(renderer):
    scene = halfplane_scene(20, SIZE)
    one, four = features_of(scene), features_of(scene.with_settings(samples=4))
    assert not any("SAMPLES" in o or "BLEND" in o for stage in ("setup", "raster", "shade", "light")
                   for o in stage_options(one, stage))
    for stage in ("setup", "raster", "shade"):                # the stages that loop over the samples
        assert "-DSAMPLES=4" in stage_options(four, stage)
    # and the lighting, built in one program with the shading (programs.py PROGRAMS)
    assert stage_options(four, "light") == stage_options(four, "shade")
    for stage in ("fog", "cutout", "bin", "transform"):       # the others build as for one sample
        assert stage_options(four, stage) == stage_options(one, stage)


def test_a_frame_beyond_the_memory_budget_is_one_clear_error(renderer, monkeypatch):
    from clshade.errors import SceneError
    monkeypatch.setenv("CLSHADE_MEMORY_GB", "0.5")
    scene = halfplane_scene(20, (4096, 4096))
    with pytest.raises(SceneError, match="4096x4096 with 16 sample"):
        renderer.render(scene.with_settings(samples=16))          # about 2.6 GiB of frame buffers
