"""The scene on the device: SceneBuffers uploaded as OpenCL buffers (only those the features
need) with the per-upload values the kernels take (sizes, the run-time vector, each stage's
build options), all by the kernels' argument names; and the frame buffers reused from frame to
frame. The stages (stages.py) bind a kernel's arguments from ``DeviceScene.args`` by name."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pyopencl as cl
import pyopencl.cltypes as cltypes

from ..scene import FogMode, Projection, SceneBuffers
from ..scene.lights import material_ranges
from ..scene.samples import sample_offsets
from ..scene.textures import NUM_SLOTS, decode_lut
from .features import STAGES, TILE, FeatureSet, runtime_vector, stage_options
from .pack import pack_fog, pack_light_bounds, pack_lights, pack_materials, pack_params, saturate

MF = cl.mem_flags

# Every buffer the scene may upload, by the kernels' argument names; one the features leave out
# is bound to a small dummy buffer (its kernel reads it only in code that the build leaves out).
SCENE_BUFFERS = ("pos", "tris", "nrm", "colors", "vertex_material", "tri_material", "tri_shading",
                 "tri_double_sided", "tri_translucent", "sample_offsets", "materials", "lights", "mat_ranges", "light_bounds", "params", "fog",
                 "uv", "texels", "levels", "bindings", "mat_slots", "lut", "clusters", "cluster_away", "tri_prim")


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
    out[:, :3] = saturate(vectors, dtype) if np.issubdtype(dtype, np.floating) else vectors
    return out


# ------------------------------------------------------------------------------------------------
# Upload: SceneBuffers -> device buffers, only those the features need
# ------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class DeviceScene:
    fs: FeatureSet
    lanes: int                     # elements per work-item of the vector stages (-DLANES)
    args: dict                     # kernel argument name -> buffer or value (see upload)
    options: dict                  # stage -> its build options (features, lanes, device)
    uploaded_bytes: int
    small_area: int                # setup rasterizes triangles of at most this many pixels' box (stages.py)

    @property
    def nv(self) -> int:
        return int(self.args["nv"])

    @property
    def nt(self) -> int:
        return int(self.args["nt"])

    @property
    def width(self) -> int:
        return int(self.args["width"])

    @property
    def height(self) -> int:
        return int(self.args["height"])

    @property
    def npix(self) -> int:
        return int(self.args["npix"])

    @property
    def tiles(self) -> tuple:
        """(tiles across, tiles down) of TILE x TILE pixels over the image."""
        return int(self.args["tiles_x"]), -(-self.height // TILE)

    @property
    def raster_lanes(self) -> int:
        return raster_lanes(self.lanes, self.fs.double)

    def buffer(self, name: str) -> cl.Buffer:
        return self.args[name]

    def with_buffer(self, name: str, buf: cl.Buffer) -> "DeviceScene":
        """The same scene with one more buffer (the clusters' records and verdicts, made on the device)."""
        return dataclasses.replace(self, args={**self.args, name: buf})


def upload(ctx: cl.Context, scene: SceneBuffers, fs: FeatureSet, lanes: int, small_area: int,
           aovs: bool = False, kept: dict | None = None) -> DeviceScene:
    """The buffers the features need, and the values every frame binds; ``small_area``: the
    largest box (in pixels) of a triangle that setup rasterizes itself (stages.small_area);
    ``aovs``: also what the AOV stage reads (the normals, each triangle's prim); ``kept``: the
    renderer's {name: (array, buffer)} of the large arrays that frames of a range share (the
    texels, made read-only by scene/textures.py): the same array object is not uploaded again."""
    real = np.float64 if fs.double else np.float32
    cam = scene.camera
    s = scene.settings
    b, shared = {}, set()

    def put(name, array, share=False):
        share = share and not array.flags.writeable       # an array that cannot change under its buffer
        if share and kept is not None and name in kept and kept[name][0] is array:
            b[name] = kept[name][1]
            shared.add(name)
            return
        b[name] = _buf(ctx, array)
        if share and kept is not None:
            kept[name] = (array, b[name])          # the array held too: its id is not reused

    # positions relative to the eye, subtracted in float64: far from the origin, float32
    # then keeps the scene's own precision instead of the offset's
    put("pos", rows4(scene.positions - cam.eye, real))
    put("tris", rows4(scene.triangles, np.int32))
    if fs.needs_normals or not fs.specialized or aovs:
        put("nrm", rows4(scene.normals, real))
    if aovs:
        put("tri_prim", scene.prim_of_triangles())
    if fs.vertex_color or not fs.specialized:
        put("colors", rows4(scene.colors if len(scene.colors) else np.zeros((scene.num_vertices, 3)), real))
    if fs.needs_vertex_lighting:
        put("vertex_material", scene.vertex_material)
    put("tri_material", scene.tri_material)
    if fs.mixed_shading or not fs.specialized:
        put("tri_shading", scene.tri_shading)
    if fs.two_sided or not fs.specialized:
        put("tri_double_sided", scene.tri_double_sided)
    if fs.blend:
        put("tri_translucent", scene.translucent_triangles().astype(np.uint8))
    if fs.samples > 1:
        put("sample_offsets", sample_offsets(fs.samples).ravel())
    put("materials", pack_materials(scene, real))
    lights = pack_lights(scene, real)
    put("lights", lights)
    n_bounds = 0
    if fs.light_ranges:                       # light culling: each material's ranges; the tiles' bounds
        put("mat_ranges", saturate(material_ranges(scene) ** 2, real))
    if fs.light_tiles:
        bounds = pack_light_bounds(lights[:scene.num_lights], scene.light_counts(), lanes, real)
        put("light_bounds", bounds)
        n_bounds = bounds.shape[1]
    put("params", pack_params(scene, real))
    if fs.fog_mode != FogMode.NONE:
        put("fog", pack_fog(scene, real))
    _upload_textures(put, scene, fs, real)

    uploaded = sum(x.size for name, x in b.items() if name not in shared)
    dummy = _buf(ctx, np.zeros(16, np.float64))
    args = {name: b.get(name, dummy) for name in SCENE_BUFFERS}
    args.update(
        nv=np.int32(scene.num_vertices), nt=np.int32(scene.num_triangles), width=np.int32(s.width),
        height=np.int32(s.height), npix=np.int32(s.width * s.height), tiles_x=np.int32(-(-s.width // TILE)),
        n_tiles=np.int32(-(-s.width // TILE) * -(-s.height // TILE)), n_bounds=np.int32(n_bounds),
        fog_table_size=np.int32(fs.fog_table_size),
        key_min=np.float32(1.0 / cam.far if cam.projection == Projection.PERSPECTIVE else 0.0),  # beyond the far plane
        view_proj=cltypes.make_float16(*[float(x) for x in cam.clip_matrix().astype(np.float32).ravel()]),
        rt=cltypes.make_int16(*[int(x) for x in runtime_vector(fs)]), dummy=dummy)
    options = {stage: stage_options(fs, stage)
               + (f"-DLANES={raster_lanes(lanes, fs.double) if stage == 'raster' else lanes}",)
               + ((f"-DSMALL_AREA={small_area}",) if stage == "setup" else ()) for stage in STAGES}
    return DeviceScene(fs=fs, lanes=lanes, args=args, options=options, uploaded_bytes=uploaded, small_area=small_area)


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
        put("texels", tex.texels, share=True)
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

    def view(self, name: str, buf: cl.Buffer, offset: int, nbytes: int) -> cl.Buffer:
        """A sub-buffer of ``buf`` (one of its planes, planes.py), kept while ``buf`` is."""
        key = ("view", name, offset, nbytes)
        kept = self.bufs.get(key)
        if kept is None or kept[0] is not buf:
            kept = self.bufs[key] = (buf, buf.get_sub_region(offset, nbytes))
        return kept[1]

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
