"""Procedural meshes for tests, benchmarks and demo scenes (plain numpy, no pxr)."""

from __future__ import annotations

import numpy as np

from . import (Camera, Material, Projection, SceneBuffers, Settings, ShadingMode, light_arrays, look_at,
               make_camera, material_arrays)


def uv_sphere(center=(0.0, 0.0, 0.0), radius=1.0, rings=16, segments=32):
    """(positions (V, 3), triangles (T, 3), normals (V, 3)) of a UV sphere, CCW outward."""
    theta = np.linspace(0, np.pi, rings + 1)
    phi = np.linspace(0, 2 * np.pi, segments + 1)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(th) * np.cos(ph), np.cos(th), -np.sin(th) * np.sin(ph)], axis=-1).reshape(-1, 3)
    pos = np.asarray(center, np.float64) + radius * n
    idx = np.arange((rings + 1) * (segments + 1)).reshape(rings + 1, segments + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    tris = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])
    # drop the degenerate triangles at the poles
    p = pos[tris]
    area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    tris = tris[area > 1e-12 * radius * radius]
    return pos, tris.astype(np.int32), n


def grid(size=(2.0, 2.0), cells=(1, 1), center=(0.0, 0.0, 0.0), axis="y"):
    """A flat grid of quads facing +axis ('y': the floor, 'z': a wall facing the viewer)."""
    nx, ny = cells
    u = np.linspace(-size[0] / 2, size[0] / 2, nx + 1)
    v = np.linspace(-size[1] / 2, size[1] / 2, ny + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    zeros = np.zeros_like(uu)
    if axis == "y":
        pos = np.stack([uu, zeros, -vv], axis=-1)
        normal = (0.0, 1.0, 0.0)
    else:
        pos = np.stack([uu, vv, zeros], axis=-1)
        normal = (0.0, 0.0, 1.0)
    pos = pos.reshape(-1, 3) + np.asarray(center, np.float64)
    idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int32)
    return pos, tris, np.tile(np.asarray(normal), (len(pos), 1))


# ------------------------------------------------------------------------------------------------
# Small test scenes (tests, `clshade check`)
# ------------------------------------------------------------------------------------------------

def sphere_scene(lights, material=None, shading=None, size=(96, 72), rings=16, **kw):
    """A unit sphere at the origin seen from (0, 0.4, 3.5), one material."""
    pos, tri, nrm = uv_sphere(rings=rings, segments=2 * rings)
    cam = make_camera((0, 0.4, 3.5), (0, 0, 0), fovy=45, aspect=size[0] / size[1], near=0.1, far=20)
    mat = material or Material(ambient=(0.3, 0.2, 0.1), diffuse=(0.7, 0.5, 0.3), specular=(0.8, 0.8, 0.8),
                               shininess=40)
    settings = kw.pop("settings", Settings(width=size[0], height=size[1]))
    return make_scene(pos, tri, nrm, camera=cam, lights=lights, materials=[mat],
                      shading=ShadingMode.PHONG if shading is None else shading, settings=settings, **kw)


def quad_scene(lights, material=None, size=(64, 48), z=0.0, eye_z=3.0, **kw):
    """A 2 x 2 quad in the plane z facing +z, seen head-on from eye_z."""
    cam = make_camera((0, 0, eye_z), (0, 0, z), fovy=45, aspect=size[0] / size[1], near=0.1, far=100)
    pos = [(-1, -1, z), (1, -1, z), (1, 1, z), (-1, 1, z)]
    settings = kw.pop("settings", Settings(width=size[0], height=size[1]))
    return make_scene(pos, [(0, 1, 2), (0, 2, 3)], normals=[(0, 0, 1)] * 4, camera=cam, lights=lights,
                      materials=[material or Material()], settings=settings, **kw)


def halfplane_scene(angle_deg: float, size=(64, 48)) -> SceneBuffers:
    """One emissive white quad whose upper edge crosses the image's centre at ``angle_deg`` to
    the horizontal (image y down: the covered half is below the line y = H/2 + tan(a) (x - W/2)),
    seen by an orthographic camera whose world units are pixels; the quad's other sides lie
    outside the image. Every pixel's covered area is known in closed form (the anti-aliasing
    test)."""
    W, H = size
    slope = np.tan(np.radians(angle_deg))
    line = lambda x: H / 2 + slope * (x - W / 2)                 # noqa: E731  image y of the edge
    xs = (-0.5 * W, 1.5 * W)
    image = [(xs[0], line(xs[0])), (xs[0], 1.5 * H), (xs[1], 1.5 * H), (xs[1], line(xs[1]))]
    pos = [(x - W / 2, H / 2 - y, 0.0) for x, y in image]        # counter-clockwise seen from +z
    proj = np.diag([2.0 / W, 2.0 / H, -2.0 / 9.0, 1.0])
    proj[2, 3] = -11.0 / 9.0                                     # z in [-10, -1] of eye space
    cam = Camera(eye=np.array([0.0, 0.0, 5.0]), rotation=look_at((0, 0, 5), (0, 0, 0)), projection_matrix=proj,
                 near=1.0, far=10.0, projection=Projection.ORTHOGRAPHIC)
    mat = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), emissive=(1, 1, 1))
    return make_scene(pos, [(0, 1, 2), (0, 2, 3)], normals=[(0, 0, 1)] * 4, camera=cam, materials=[mat],
                      settings=Settings(width=W, height=H, global_ambient=(0, 0, 0)))


def layered_quads(layers, size=(32, 24), background=(0.0, 0.0, 0.0), extent=1.0, **kw):
    """Overlapping quads facing the viewer, one per (z, emissive colour, opacity) in ``layers``
    (in that order in the buffers), unlit: each shows its emission exactly. The viewer sits at
    z = 4 looking down -z; quad k spans [-extent, extent]^2 shifted by ``kw['shifts'][k]``."""
    shifts = kw.pop("shifts", [(0.0, 0.0)] * len(layers))
    cam = make_camera((0, 0, 4), (0, 0, 0), fovy=45, aspect=size[0] / size[1], near=0.1, far=100)
    pos, tris, mats = [], [], []
    for k, ((z, color, opacity), (dx, dy)) in enumerate(zip(layers, shifts)):
        e = extent
        pos += [(-e + dx, -e + dy, z), (e + dx, -e + dy, z), (e + dx, e + dy, z), (-e + dx, e + dy, z)]
        tris += [(4 * k, 4 * k + 1, 4 * k + 2), (4 * k, 4 * k + 2, 4 * k + 3)]
        mats.append(Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), emissive=tuple(color), opacity=float(opacity)))
    settings = Settings(width=size[0], height=size[1], global_ambient=(0, 0, 0), background=tuple(background))
    return make_scene(pos, tris, normals=[(0, 0, 1)] * len(pos), camera=cam, materials=mats,
                      tri_material=np.repeat(np.arange(len(layers)), 2), settings=settings)


# ------------------------------------------------------------------------------------------------
# Scenes from plain lists
# ------------------------------------------------------------------------------------------------

def make_scene(positions, triangles, normals=None, *, camera: Camera, lights=(), materials=None,
               tri_material=None, shading=ShadingMode.PHONG, double_sided=False, colors=None,
               settings: Settings | None = None, source="<memory>", uv=None, textures=None) -> SceneBuffers:
    """Build SceneBuffers from plain lists (one mesh). Lights are sorted by type. ``uv``: (V, 2)
    texture coordinates; ``textures``: a textures.Textures whose mat_slots cover ``materials``."""
    positions = np.ascontiguousarray(positions, np.float64).reshape(-1, 3)
    triangles = np.ascontiguousarray(triangles, dtype=np.int32).reshape(-1, 3)
    if normals is None:
        normals = vertex_normals(positions, triangles)
    normals = np.ascontiguousarray(normals, dtype=np.float32).reshape(-1, 3)
    materials = list(materials) if materials else [Material()]
    t = len(triangles)
    tri_material = np.zeros(t, np.int32) if tri_material is None else np.asarray(tri_material, np.int32)
    vertex_material = np.zeros(len(positions), np.int32)
    vertex_material[triangles.ravel()] = np.repeat(tri_material, 3)
    lights = sorted(lights, key=lambda l: int(l.type))
    if settings is None:
        settings = Settings()
    return SceneBuffers(
        positions=positions, normals=normals,
        colors=np.zeros((0, 3), np.float32) if colors is None else np.ascontiguousarray(colors, np.float32).reshape(-1, 3),
        vertex_material=vertex_material, triangles=triangles, tri_material=tri_material,
        tri_shading=np.full(t, int(shading), np.uint8),
        tri_double_sided=np.full(t, int(bool(double_sided)), np.uint8),
        **material_arrays(materials), **light_arrays(lights),
        camera=camera, settings=settings, source=source, mesh_paths=("/mesh",),
        light_paths=tuple(l.path or f"/light{i}" for i, l in enumerate(lights)),
        material_names=tuple(m.name or f"material{i}" for i, m in enumerate(materials)),
        uv=np.zeros((0, 2), np.float32) if uv is None else np.ascontiguousarray(uv, np.float32).reshape(-1, 2),
        textures=textures,
    )


def vertex_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (unnormalised cross products summed, then normalised)."""
    p = np.asarray(positions, np.float64)
    tri = np.asarray(triangles).reshape(-1, 3)
    face = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    n = np.zeros_like(p)
    for k in range(3):
        np.add.at(n, tri[:, k], face)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(length > 0, n / np.where(length > 0, length, 1), 0.0)


# ------------------------------------------------------------------------------------------------
# Textured scenes (tests, benchmarks, the textured demo)
# ------------------------------------------------------------------------------------------------

def checkerboard(size: int = 64, squares: int = 8, dark=(30, 30, 30), light=(230, 230, 230)) -> np.ndarray:
    """(size, size, 4) uint8 RGBA: squares x squares checks, opaque, first row the top."""
    i = np.arange(size) * squares // size
    odd = (i[:, None] + i[None, :]) % 2 == 1
    img = np.empty((size, size, 4), np.uint8)
    img[..., :3] = np.where(odd[..., None], np.array(light, np.uint8), np.array(dark, np.uint8))
    img[..., 3] = 255
    return img


def single_texture(image: np.ndarray, n_materials: int = 1, *, slot=None, decode=True, wrap=None,
                   channel=None, transform=None, scale=(1.0, 1.0, 1.0), bias=(0.0, 0.0, 0.0), threshold=0.0):
    """Textures in which every material's ``slot`` (default: the diffuse colour) reads one image."""
    from .textures import NUM_SLOTS, Channel, TextureBuilder, TextureSlot, Wrap
    tb = TextureBuilder()
    b = tb.binding(tb.image("image", image, decode), channel=Channel.RGB if channel is None else channel,
                   wrap=wrap or (Wrap.REPEAT, Wrap.REPEAT), scale=scale, bias=bias, decode=decode,
                   transform=transform, threshold=threshold, name="image")
    slots = np.full((n_materials, NUM_SLOTS), -1, np.int32)
    slots[:, TextureSlot.DIFFUSE if slot is None else slot] = b
    return tb.build(slots)


def floor_scene(lights, textures=None, *, size=(96, 72), repeats=8.0, extent=(8.0, 24.0), eye=(0.0, 1.5, 2.0),
                material=None, shading=ShadingMode.PHONG, settings=None, cells=(1, 1)):
    """A floor (y = 0) of extent (width, depth) receding from z = 2 to the horizon, st from 0 to
    ``repeats`` across it, seen from ``eye`` looking down the -z axis."""
    w, d = extent
    pos, tri, nrm = grid((w, d), cells, center=(0.0, 0.0, -d / 2 + 2.0), axis="y")
    uv = np.c_[(pos[:, 0] + w / 2) / w, (pos[:, 2] + d - 2.0) / d] * repeats
    cam = make_camera(eye, (0.0, 0.0, -6.0), fovy=50, aspect=size[0] / size[1], near=0.1, far=60)
    settings = settings or Settings(width=size[0], height=size[1])
    return make_scene(pos, tri, nrm, camera=cam, lights=lights, shading=shading, settings=settings,
                      materials=[material or Material(ambient=(0.8, 0.8, 0.8), diffuse=(0.8, 0.8, 0.8))],
                      uv=uv, textures=textures)
