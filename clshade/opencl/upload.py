"""The scene on the device: SceneBuffers uploaded as OpenCL buffers (only those the features
need), and the frame buffers reused from frame to frame. ``ops.py``'s stages read both."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pyopencl as cl

from .features import FeatureSet, runtime_vector
from ..scene.lights import material_ranges
from .pack import pack_fog, pack_light_bounds, pack_lights, pack_materials, pack_params, saturate
from ..scene import FogMode, Projection, SceneBuffers
from ..scene.textures import NUM_SLOTS, decode_lut

MF = cl.mem_flags


def raster_lanes(lanes: int, double: bool) -> int:
    """Lanes of the rasterizer's stage (raster.cl), which steps a row's edge functions as 64-bit
    integers where they do not fit 32 bits: as many as fill the register that ``lanes`` shading
    lanes fill (half, in single precision)."""
    return lanes if double else max(1, lanes // 2)


def _buf(ctx, array: np.ndarray) -> cl.Buffer:
    a = np.ascontiguousarray(array)
    if a.nbytes == 0:
        a = np.zeros(4, np.uint8)
    return cl.Buffer(ctx, MF.READ_ONLY | MF.COPY_HOST_PTR, hostbuf=a)


def rows4(vectors: np.ndarray, dtype) -> np.ndarray:
    """(N, 3) -> (N, 4) with a zero 4th column: each lane of a kernel then reads its vertex's
    3-vector (or triangle's corners) with one vector load (cl/lanes.h gather3_rows,
    triangle_corners), not three."""
    out = np.zeros((len(vectors), 4), dtype)
    out[:, :3] = vectors
    return out


# ------------------------------------------------------------------------------------------------
# Upload: SceneBuffers -> device buffers, only those the features need
# ------------------------------------------------------------------------------------------------

@dataclass
class DeviceScene:
    fs: FeatureSet
    nv: int
    nt: int
    width: int
    height: int
    buffers: dict                  # name -> cl.Buffer (absent: not uploaded)
    rt: np.ndarray                 # int16 runtime vector
    view_proj: np.ndarray          # (16,) float32 row-major: eye-relative world -> clip
    key_min: float                 # depth keys below it lie beyond the far plane
    fog_n: int                     # fog table size (0 = exact)
    lanes: int                     # elements per work-item of the vector stages (-DLANES)
    uploaded_bytes: int = 0
    dummy: cl.Buffer = None
    memo: dict = field(default_factory=dict)   # what the host computes once per upload (ops.py)

    def get(self, name: str) -> cl.Buffer:
        return self.buffers.get(name, self.dummy)

    @property
    def raster_lanes(self) -> int:
        return raster_lanes(self.lanes, self.fs.double)


def upload(ctx: cl.Context, queue: cl.CommandQueue, scene: SceneBuffers, fs: FeatureSet,
           lanes: int) -> DeviceScene:
    real = np.float64 if fs.double else np.float32
    cam = scene.camera
    s = scene.settings
    b = {}

    def put(name, array):
        b[name] = _buf(ctx, array)

    # positions relative to the eye, subtracted in float64: far from the origin, float32
    # then keeps the scene's own precision instead of the offset's
    put("pos", rows4(scene.positions - cam.eye, real))
    put("tris", rows4(scene.triangles, np.int32))
    if fs.needs_normals or not fs.specialized:
        put("nrm", rows4(scene.normals, real))
    if fs.vertex_color or not fs.specialized:
        put("colors", rows4(scene.colors if len(scene.colors) else np.zeros((scene.num_vertices, 3)), real))
    if fs.needs_vertex_lighting:
        put("vertex_material", scene.vertex_material)
    put("tri_material", scene.tri_material)
    if fs.mixed_shading or not fs.specialized:
        put("tri_shading", scene.tri_shading)
    if fs.two_sided or not fs.specialized:
        put("tri_double_sided", scene.tri_double_sided)
    put("materials", pack_materials(scene, real))
    lights = pack_lights(scene, real)
    put("lights", lights)
    if fs.light_ranges:                       # light culling: each material's ranges; the tiles' bounds
        put("mat_ranges", saturate(material_ranges(scene) ** 2, real))
    if fs.light_tiles:
        put("light_bounds", pack_light_bounds(lights[:scene.num_lights], scene.light_counts(), lanes, real))
    put("params", pack_params(scene, real))
    fog_rec, fog_n = pack_fog(scene, real)
    if fs.fog_mode != FogMode.NONE:
        put("fog", fog_rec)
    _upload_textures(put, scene, fs, real)

    key_min = 1.0 / cam.far if cam.projection == Projection.PERSPECTIVE else 0.0
    uploaded = sum(x.size for x in b.values())
    return DeviceScene(fs=fs, nv=scene.num_vertices, nt=scene.num_triangles, width=s.width,
                       height=s.height, buffers=b, rt=runtime_vector(fs),
                       view_proj=cam.clip_matrix().astype(np.float32).ravel(), key_min=key_min, fog_n=fog_n, lanes=lanes,
                       uploaded_bytes=uploaded, dummy=_buf(ctx, np.zeros(16, np.float64)))


TEXTURE_BUFFERS = ("uv", "texels", "levels", "bindings", "mat_slots", "lut")     # texture.h's order


def texture_args(ds: "DeviceScene") -> list:
    return [ds.get(name) for name in TEXTURE_BUFFERS]


def _upload_textures(put, scene: SceneBuffers, fs: FeatureSet, real):
    """Texels, levels, bindings and the code table where the build samples textures (the
    generic build reads st and the slots of every material, so it gets them always)."""
    tex = scene.textures
    if not (fs.textures or not fs.specialized):
        return
    n_mat = len(scene.mat_diffuse)
    uv = scene.uv if len(scene.uv) == scene.num_vertices else np.zeros((scene.num_vertices, 2))
    put("uv", uv.astype(real))
    put("mat_slots", tex.mat_slots if tex is not None else np.full((n_mat, NUM_SLOTS), -1, np.int32))
    if tex is not None and tex.num_bindings:
        put("texels", tex.texels)
        put("levels", tex.levels)
        put("bindings", saturate(tex.bindings, real))
        put("lut", decode_lut().astype(real))


# ------------------------------------------------------------------------------------------------
# Frame buffers, reused between frames of the same size
# ------------------------------------------------------------------------------------------------

@dataclass
class FrameBuffers:
    ctx: cl.Context
    sizes: dict = field(default_factory=dict)
    bufs: dict = field(default_factory=dict)

    def get(self, name: str, nbytes: int) -> cl.Buffer:
        nbytes = max(int(nbytes), 16)
        if self.sizes.get(name, 0) < nbytes:
            self.bufs[name] = cl.Buffer(self.ctx, MF.READ_WRITE, nbytes)
            self.sizes[name] = nbytes
        return self.bufs[name]

    def host(self, name: str, shape: tuple, dtype) -> tuple[np.ndarray, cl.Buffer]:
        """A host array reused from frame to frame (a new 8 MB array a frame cost 2-3 ms of
        page faults at 1080p), and a buffer over the same memory (CL_MEM_USE_HOST_PTR): a kernel
        writing it on a CPU device writes the array itself, and reading the buffer into the
        array is then no copy at all (PoCL skips it: 1.3 ms less at 1080p); on other devices
        the read copies as usual. The caller copies what it keeps."""
        key = ("host", name)
        a, buf = self.bufs.get(key, (None, None))
        if a is None or a.shape != tuple(shape) or a.dtype != dtype:
            nbytes = max(int(np.prod(shape)) * np.dtype(dtype).itemsize, 16)
            raw = np.empty(nbytes + 4096, np.uint8)
            start = (-raw.ctypes.data) % 4096          # page-aligned, as drivers use it in place
            a = raw[start:start + nbytes].view(dtype)[:int(np.prod(shape))].reshape(shape)
            buf = cl.Buffer(self.ctx, MF.READ_WRITE | MF.USE_HOST_PTR, hostbuf=raw[start:start + nbytes])
            self.bufs[key] = (a, buf)
        return a, buf
