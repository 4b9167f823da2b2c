"""Golden images: each demo scene at 160x90, on every OpenCL device and every vector width the
probe accepts there, within one 8-bit step of tests/opencl/golden/<demo>.png.

An intended change to what an image means moves them; regenerate (and look at them) with

    CLSHADE_REGENERATE_GOLDEN=1 python -m pytest tests/opencl/test_golden.py

which rewrites the PNGs from the default device and width, and fails so that the run is not
mistaken for a passing one.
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
        results = probe.probe_widths(d, info.index, False)       # the missing widths side by side
        out += [(info.index, w) for w in probe.WIDTHS if results[w].ok]
    return out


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
        assert diff.max() <= 1, (f"device {index}, width {width}: {int((diff > 1).any(axis=2).sum())} pixels "
                                 f"more than one step from {path.name}")
        tried.append((index, width))
    assert len(tried) >= 2, "at least two widths should run on any device"
