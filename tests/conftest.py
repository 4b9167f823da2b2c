import numpy as np
import pytest

from clshade.render import Renderer
from clshade.scene import Material, Settings, make_camera, make_scene
from clshade import generate


@pytest.fixture(scope="session")
def renderer():
    return Renderer()


def sphere_scene(lights, material=None, shading=None, size=(96, 72), **kw):
    from clshade.scene import ShadingMode
    pos, tri, nrm = generate.uv_sphere(rings=16, segments=32)
    cam = make_camera((0, 0.4, 3.5), (0, 0, 0), fovy=45, aspect=size[0] / size[1], near=0.1, far=20)
    mat = material or Material(ambient=(0.3, 0.2, 0.1), diffuse=(0.7, 0.5, 0.3), specular=(0.8, 0.8, 0.8),
                               shininess=40)
    settings = kw.pop("settings", Settings(width=size[0], height=size[1]))
    return make_scene(pos, tri, nrm, camera=cam, lights=lights, materials=[mat],
                      shading=ShadingMode.PHONG if shading is None else shading, settings=settings, **kw)


def quad_scene(lights, material=None, size=(64, 48), z=0.0, eye_z=3.0, **kw):
    cam = make_camera((0, 0, eye_z), (0, 0, z), fovy=45, aspect=size[0] / size[1], near=0.1, far=100)
    pos = [(-1, -1, z), (1, -1, z), (1, 1, z), (-1, 1, z)]
    settings = kw.pop("settings", Settings(width=size[0], height=size[1]))
    return make_scene(pos, [(0, 1, 2), (0, 2, 3)], normals=[(0, 0, 1)] * 4, camera=cam, lights=lights,
                      materials=[material or Material()], settings=settings, **kw)


def kernel_vs_reference(renderer, scene, precision="single", **kw):
    """(kernel colours, reference colours) over the covered pixels, same visibility."""
    from clshade import reference
    frame = renderer.render(scene, precision=precision, read_back=True, **kw)
    ref = reference.shade_visibility(scene, frame.vis_tri, frame.vis_bary)
    covered = frame.vis_tri >= 0
    return frame.color[..., :3][covered].astype(np.float64), ref[covered], frame
