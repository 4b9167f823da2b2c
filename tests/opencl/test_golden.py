"""Golden images: each demo scene at 160x90, on every OpenCL device and every vector width the
probe accepts there, within one 8-bit step of tests/opencl/golden/<demo>.png.

An intended change to what an image means moves them; regenerate (and look at them) with

    CLSHADE_REGENERATE_GOLDEN=1 python -m pytest tests/opencl/test_golden.py

which rewrites the PNGs from the default device and width, and fails so that the run is not
mistaken for a passing one. A failing comparison writes the image, the golden and their
difference (times 16) side by side into tests/opencl/golden/failed/ (not committed).
"""

import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from clshade.opencl import probe

from clshade import usd
from clshade.opencl.devices import all_devices
from clshade.output import save_image
from clshade.opencl.renderer import Renderer

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent / "golden"
DEMOS = sorted((ROOT / "scenes_usd").glob("*.usda"))
SIZE = (160, 90)
_RENDERERS: dict = {}


def configurations():
    """(device index, width) for every device and every width the probe accepts there."""
    out = []
    for info, d in all_devices():
        results = probe.probe_lanes(d, info.index, False)       # the missing widths side by side
        out += [(info.index, w) for w in probe.LANE_CHOICES if results[w].ok]
    return out


def write_beside(name: str, index: str, width: int, image: np.ndarray, golden: np.ndarray,
                 folder: Path = GOLDEN / "failed") -> Path:
    """The image, the golden and 16 times their difference side by side, for a person to look at."""
    diff = np.clip(np.abs(image - golden) * 16, 0, 255)
    diff[..., 3] = 255
    out = folder / f"{name}_{index.replace(':', '-')}_w{width}.png"
    out.parent.mkdir(exist_ok=True)
    save_image(str(out), np.concatenate([image, golden, diff], axis=1).astype(np.uint8))
    return out


def test_a_failed_comparison_is_written_beside(tmp_path):
    a = np.zeros((4, 6, 4), int)
    b = a.copy()
    b[1, 2] = (9, 0, 0, 255)
    out = write_beside("demo", "0:0", 8, a, b, folder=tmp_path)
    picture = np.asarray(Image.open(out))
    assert picture.shape == (4, 18, 4) and tuple(picture[1, 12 + 2, :3]) == (144, 0, 0)


@pytest.mark.parametrize("demo", DEMOS, ids=lambda p: p.stem)
def test_demo_matches_its_golden_image(demo):
    scene = usd.load(str(demo), resolution=SIZE)
    path = GOLDEN / f"{demo.stem}.png"
    if os.environ.get("CLSHADE_REGENERATE_GOLDEN"):
        save_image(str(path), Renderer().render(scene).image)
        pytest.fail(f"regenerated {path.name}: look at it, then run again without CLSHADE_REGENERATE_GOLDEN")
    golden = np.asarray(Image.open(path).convert("RGBA")).astype(int)
    tried = []
    for index, width in configurations():
        renderer = _RENDERERS.setdefault((index, width), Renderer(index, lanes=width))
        image = renderer.render(scene).image.astype(int)
        diff = np.abs(image - golden)
        if diff.max() > 1:
            beside = write_beside(demo.stem, index, width, image, golden)
            pytest.fail(f"device {index}, width {width}: {int((diff > 1).any(axis=2).sum())} pixels more than "
                        f"one step from {path.name} (image, golden and difference: {beside})")
        tried.append((index, width))
    assert len(tried) >= 2, "at least two widths should run on any device"
