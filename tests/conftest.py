import numpy as np
import pytest

from clshade.opencl.renderer import Renderer
from clshade.scene.generate import quad_scene, sphere_scene  # noqa: F401  (tests import them from here)


@pytest.fixture(scope="session")
def renderer():
    return Renderer()


def kernel_vs_reference(renderer, scene, precision="single", **kw):
    """(kernel colours, reference colours) over the covered pixels, same visibility."""
    from clshade.reference import shading as reference
    frame = renderer.render(scene, precision=precision, read_back=True, **kw)
    ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    return frame.color[..., :3][covered].astype(np.float64), ref[covered], frame
