"""Outputs beyond 8 bits (clshade/commands/outputs.py): OpenEXR reads back to the float image
within half-float rounding, 16-bit PNG and TIFF, alpha = coverage, and the AOVs match the float64
reference at covered pixels."""
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import clshade
from clshade import reference
from clshade.commands.cli import main
from clshade.commands.outputs import read_image
from clshade.scene.textures import srgb_encode

ROOT = Path(__file__).resolve().parents[2]
DEMO = str(ROOT / "scenes_usd" / "three_shadings.usda")


@pytest.fixture(scope="module")
def frame():
    return clshade.Renderer().render(DEMO, resolution=(120, 48))


def test_exr_holds_the_linear_image_and_its_aovs(tmp_path, frame):
    out = tmp_path / "f.exr"
    assert main(["render", DEMO, str(out), "--resolution", "120x48", "--aov", "depth,normal,primId", "-q"]) == 0
    pixels, names = read_image(str(out))
    assert sorted(names) == sorted(("R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z", "primId")) and names[:4] == tuple("RGBA")
    ch = {n: pixels[..., k] for k, n in enumerate(names)}
    alpha = ch["A"]
    covered = frame.prim_id >= 0
    assert np.array_equal(alpha > 0, covered) and np.all(alpha[~covered] == 0) and np.all(alpha[covered] == 1)
    want = frame.color * alpha[..., None]                                          # premultiplied
    assert np.abs(pixels[..., :3] - want).max() <= 2 ** -11 * max(1.0, want.max())  # half's rounding
    assert np.array_equal(ch["Z"][covered], frame.depth[covered])                  # depth stays float
    assert np.abs(np.stack([ch["N.X"], ch["N.Y"], ch["N.Z"]], axis=-1) - frame.normal).max() < 1e-3
    assert np.array_equal(ch["primId"][covered].astype(int), frame.prim_id[covered])
    ids = json.loads((tmp_path / "f.primId.json").read_text())["prims"]
    assert set(ids) == {str(i) for i in np.unique(frame.prim_id[covered])}


def test_exr_of_partly_covered_pixels_is_premultiplied_without_the_background(tmp_path):
    """A white surface over a coloured background at 4 samples: the EXR's colour is the
    surface's share alone, alpha times white, whatever the background (docs/spec.md §8)."""
    from clshade.commands.outputs import write_frame
    from clshade.opencl.renderer import Renderer
    from clshade.scene.generate import halfplane_scene
    scene = halfplane_scene(20, (48, 36)).with_settings(samples=4, background=(0.2, 0.4, 0.6))
    frame = Renderer().render(scene, read_back=True)
    write_frame(str(tmp_path / "e.exr"), frame, scene, bits=32)
    pixels, names = read_image(str(tmp_path / "e.exr"))
    alpha = pixels[..., 3]
    assert ((alpha > 0) & (alpha < 1)).any() and (alpha == 0).any()
    assert np.abs(pixels[..., :3] - alpha[..., None]).max() < 1e-6


def test_float_exr_and_16_bits(tmp_path, frame):
    assert main(["render", DEMO, str(tmp_path / "f.exr"), "--resolution", "120x48", "--bits", "32", "-q"]) == 0
    pixels, _ = read_image(str(tmp_path / "f.exr"))
    assert np.array_equal(pixels[..., :3], (frame.color * frame.alpha[..., None]).astype(np.float32))
    for name in ("s.png", "s.tif"):
        assert main(["render", DEMO, str(tmp_path / name), "--resolution", "120x48", "--bits", "16",
                     "--display", "srgb", "-q"]) == 0
        pixels, names = read_image(str(tmp_path / name))
        want = srgb_encode(frame.color.astype(np.float64))
        assert names[:4] == ("R", "G", "B", "A") and np.abs(pixels[..., :3] - want).max() <= 0.5 / 65535 + 1e-6
        assert np.array_equal(pixels[..., 3] > 0, frame.prim_id >= 0)
    assert main(["render", DEMO, str(tmp_path / "x.jpg"), "--bits", "16", "-q"]) == 2      # one clear refusal


def test_aovs_beside_an_8_bit_image(tmp_path):
    assert main(["render", DEMO, str(tmp_path / "i.png"), "--resolution", "60x24", "--aov", "depth", "-q"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["i.depth.exr", "i.png"]
    depth, names = read_image(str(tmp_path / "i.depth.exr"))
    alpha = np.asarray(Image.open(tmp_path / "i.png"))[..., 3]
    assert names == ("Z",) and np.array_equal(np.isfinite(depth[..., 0]), alpha == 255)
    assert main(["render", DEMO, str(tmp_path / "j.png"), "--aov", "albedo", "-q"]) == 2


def test_aovs_match_the_float64_reference(frame):
    """Depth and normals from the kernels' visibility against the float64 reference's at the
    same pixels (their barycentrics in float64, the positions and normals exact)."""
    scene = frame.scene
    depth, normal, prim = reference.aovs(scene, frame._frame.vis_tri, frame._frame.vis_bary)
    covered = frame._frame.vis_tri >= 0
    assert np.array_equal(prim, frame.prim_id)
    assert np.abs(frame.depth[covered] - depth[covered]).max() <= 1e-5 * np.abs(depth[covered]).max()
    assert np.abs(frame.normal[covered] - normal[covered]).max() < 1e-5
    assert np.all(np.isinf(frame.depth[~covered]))
