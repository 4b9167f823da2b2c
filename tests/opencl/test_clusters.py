"""Back-face culling by cluster (clshade/opencl/clusters.py, cl/clusters.cl, cl/setup.cl): a cluster is culled only
where every one of its triangles faces away from the eye by the margin, and culling changes no
pixel."""
import re
from pathlib import Path

import numpy as np
import pytest

from clshade.opencl import clusters, stages
from clshade.opencl.features import features_of
from clshade.scene.generate import make_scene, sphere_scene, uv_sphere
from clshade.opencl.layout import ClusterRecord
from clshade.scene import Light, LightType, Projection, ShadingMode

KERNELS = Path(__file__).resolve().parents[2] / "clshade/opencl/cl"
SUN = Light(LightType.DIRECTIONAL, direction=(-0.3, -0.5, -1))


def kernel_records(renderer, scene, verdicts=False) -> np.ndarray:
    """The kernels' cluster records, or (verdicts) their bytes: 1 = faces away."""
    import pyopencl as cl
    fs = features_of(scene)
    ds = renderer._upload(scene, fs, renderer.lanes(False))
    n_clusters = -(-scene.num_triangles // clusters.CLUSTER)
    out = np.empty(n_clusters, np.uint8) if verdicts else np.empty((n_clusters, ClusterRecord.STRIDE), np.float32)
    cl.enqueue_copy(renderer.queue, out, ds.buffer("cluster_away" if verdicts else "clusters"))
    return out


def bumpy_spheres(rings=24, seed=1):
    """Three spheres with noisy corners (triangles of every orientation), one of them close."""
    rng = np.random.default_rng(seed)
    parts, tris, n = [], [], 0
    for centre, radius in (((0, 0, 0), 1.0), ((1.6, 0.3, -1.5), 0.7), ((-0.8, -0.2, 2.2), 0.4)):
        pos, tri, _ = uv_sphere(center=centre, radius=radius, rings=rings, segments=2 * rings)
        pos = pos + rng.normal(scale=0.02 * radius, size=pos.shape)
        parts.append(pos)
        tris.append(tri + n)
        n += len(pos)
    base = sphere_scene([SUN], size=(160, 120))
    return make_scene(np.concatenate(parts), np.concatenate(tris), camera=base.camera, lights=[SUN],
                      shading=ShadingMode.PHONG, settings=base.settings)


def test_the_constants_agree_with_the_kernels():
    defs = (KERNELS / "defs.h").read_text()
    assert int(re.search(r"#define CLUSTER (\d+)", defs).group(1)) == clusters.CLUSTER
    margin = float(re.search(r"#define MARGIN ([0-9.]+)f", (KERNELS / "clusters.cl").read_text()).group(1))
    assert margin == clusters.MARGIN


def assert_only_faces_away(scene, culled):
    """Some clusters but not most are culled, and every triangle of those faces away from the
    eye by the margin (nearly: float32) at each corner's view ray."""
    assert 0.05 < culled.mean() < 0.8
    tri = np.flatnonzero(np.repeat(culled, clusters.CLUSTER)[:scene.num_triangles])
    p = scene.positions[scene.triangles[tri]] - scene.camera.eye             # (n, 3 corners, 3)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    cos_away = np.einsum("ikj,ij->ik", p, n) / np.linalg.norm(p, axis=2)     # each corner's view ray
    assert cos_away.min() >= 0.9 * clusters.MARGIN


def test_a_culled_cluster_holds_only_triangles_facing_away_by_the_margin(renderer):
    scene = bumpy_spheres()
    assert_only_faces_away(scene, clusters.faces_away(kernel_records(renderer, scene)))


def test_the_kernels_verdicts_are_the_test_of_their_records(renderer):
    """Setup reads a verdict byte per cluster, made with the records (clusters.cl): it culls
    only triangles facing away by the margin, and agrees with the test of the records."""
    scene = bumpy_spheres()
    away = kernel_records(renderer, scene, verdicts=True).astype(bool)
    assert_only_faces_away(scene, away)
    assert (away == clusters.faces_away(kernel_records(renderer, scene))).mean() > 0.99


def test_the_kernels_records_match_the_float64_reference(renderer):
    scene = bumpy_spheres()
    k = kernel_records(renderer, scene)
    ref = clusters.pack_clusters(scene)
    agree = clusters.faces_away(k) == clusters.faces_away(ref)
    assert agree.mean() > 0.99
    both = (k[:, ClusterRecord.SIN] < 1) & (ref[:, ClusterRecord.SIN] < 1)
    np.testing.assert_allclose(k[both, :ClusterRecord.SIN], ref[both, :ClusterRecord.SIN], atol=1e-4)


@pytest.mark.parametrize("mode", ["phong", "gouraud", "flat"])
def test_culling_by_cluster_changes_no_pixel(renderer, monkeypatch, mode):
    scene = bumpy_spheres().with_shading(ShadingMode[mode.upper()])
    assert features_of(scene).cluster_cull
    culled = renderer.render(scene, read_back=True)
    monkeypatch.setenv("CLSHADE_CLUSTER_CULL", "0")
    assert not features_of(scene).cluster_cull
    plain = renderer.render(scene, read_back=True)
    np.testing.assert_array_equal(culled.vis_tri, plain.vis_tri)
    np.testing.assert_array_equal(culled.image, plain.image)


def test_what_is_never_culled():
    import dataclasses
    scene = bumpy_spheres()
    ds = np.ones(scene.num_triangles, np.uint8)
    assert not features_of(dataclasses.replace(scene, tri_double_sided=ds)).cluster_cull
    ds[clusters.CLUSTER:] = 0                                   # only the first cluster double-sided
    rec = clusters.pack_clusters(dataclasses.replace(scene, tri_double_sided=ds))
    assert rec[0, ClusterRecord.SIN] == clusters.NEVER
    assert not features_of(scene, specialize=False).cluster_cull
    ortho = dataclasses.replace(scene, camera=dataclasses.replace(scene.camera, projection=Projection.ORTHOGRAPHIC))
    assert not features_of(ortho).cluster_cull
