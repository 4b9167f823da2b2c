"""The driver: upload a scene, run the stages, time them.

    renderer = Renderer()                       # picks the OpenCL device
    frame = renderer.render(scene, repeat=3)    # SceneBuffers -> Frame
    frame.image                                 # (H, W, 4) uint8 RGBA

Frame time covers every stage from scene buffers on the device to the finished 8-bit image
in host memory, the stages enqueued back to back; markers between the stages give the stage
breakdown of the same frame (OpenCL profiling). Upload and compile time are reported apart.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field

import numpy as np
import pyopencl as cl

from . import caches, planes, probe, stages
from .upload import FrameBuffers, upload
from .devices import choose_device
from .features import FeatureSet, features_of
from .programs import Programs
from .stages import StageContext
from ..scene import SceneBuffers, ShadingMode

MAX_PEELS = 8          # opacity cut-outs seen through: at most this many layers per pixel
ALL_ONES = 0xFFFFFFFFFFFFFFFF   # a peeling floor that takes every word
STATES_KEPT = 16       # frame states (a feature set, width, size, triangle count) kept per Renderer


@dataclass
class Frame:
    image: np.ndarray                       # (H, W, 4) uint8
    frame_s: float                          # best of the repeated frames
    frame_median_s: float
    frame_times: list
    compile_s: float                        # building the programs, and their code generated at the first
                                            # launch (the warm-up frame's excess over a timed frame)
    upload_s: float
    stages: dict                            # stage -> seconds, from one frame waited on per stage
    features: FeatureSet
    stats: dict = field(default_factory=dict)
    color: np.ndarray | None = None         # (H, W, 4) float colours before quantisation
    vis_tri: np.ndarray | None = None       # (H, W) int32, -1 = background
    vis_bary: np.ndarray | None = None      # (H, W, 2) barycentrics (b1, b2)
    depth: np.ndarray | None = None         # (H, W) float32 along the view, +Inf on the background (aovs)
    normal: np.ndarray | None = None        # (H, W, 3) float32 unit world normals, 0 on the background
    prim_id: np.ndarray | None = None       # (H, W) int32 index into the scene's mesh_paths, -1 background


@dataclass
class FrameState:
    """What one frame leaves for the next frame of the same render: the room that the setup
    stage's larger pieces and the tiles' lists of pairs needed (0: not known yet), and whether
    the pairs exceed MAX_PAIRS (the host then reads the counts between the passes, stages.py)."""
    large_cap: int = 0
    pair_cap: int = 0
    chunked: bool = False


def stage_times(markers) -> dict:
    """Seconds per stage from the device's end times of the markers between the stages. PoCL
    at times keeps no time for a marker; that stage's time then goes to the next one timed."""
    out, last = {}, None
    for name, marker in markers:
        try:
            end = marker.profile.end
        except cl.Error:
            end = None
        if name != "start":
            out.setdefault(name, 0.0)
            if end is not None and last is not None:
                out[name] += (end - last) * 1e-9
        if end is not None:
            last = end
    return out


class Gate:
    """A barrier at the queue's end that holds every command after it until open() (a user
    event); open() again does nothing, also where a signal (Ctrl-C) interrupted the first
    call after the event was set: the event's own status says whether it is open."""
    def __init__(self, q):
        self.event = cl.UserEvent(q.context)
        cl.enqueue_barrier(q, wait_for=[self.event])

    def open(self):
        complete = cl.command_execution_status.COMPLETE
        if self.event is not None and self.event.command_execution_status != complete:
            self.event.set_status(complete)
        self.event = None


class Renderer:
    """An OpenCL context and queue with its program cache and reusable frame buffers."""

    def __init__(self, device: str | None = None, lanes: int | None = None):
        """``device``: as ``--device`` (None = the default); ``lanes``: the vector width of the
        shading stages, for both precisions (None = what the probe picks for the device, or
        CLSHADE_VECTOR_WIDTH; the probe's child sets it to the width it tries)."""
        self.device_info, self.device = choose_device(device)
        self.context = cl.Context([self.device])
        self.queue = cl.CommandQueue(self.context, properties=cl.command_queue_properties.PROFILING_ENABLE)
        self.programs = Programs(self.context, self.device)
        self.frame_buffers = FrameBuffers(self.context)
        self._setup_size: dict = {}
        self._kept: dict = {}                 # upload.py: the texels that frames of a range share
        self._states: dict = {}                   # (features, lanes, size, triangles) -> FrameState
        self._lanes = lanes

    @property
    def fp64(self) -> bool:
        return self.device_info.fp64

    def forget(self) -> None:
        """Forget the frame states met so far: the next frame of each runs its warm-up again."""
        self._states.clear()

    def lanes(self, double: bool = False, generic: bool = False, coverage: bool = False, prebuild=None) -> int:
        """Elements per work-item of the shading stages in this precision, for the specialised or
        the generic builds, and with ``coverage`` those of several samples or blending too
        (clshade/opencl/probe.py; ``prebuild``: a probe.Prebuild of the render that asks)."""
        if self._lanes is not None:
            return self._lanes
        return probe.lanes(self.device, self.device_info.index, double, generic, coverage, prebuild)

    def render(self, scene: SceneBuffers, *, precision: str = "single", specialize: bool = True,
               repeat: int = 1, read_back: bool = False, aovs: bool = False) -> Frame:
        """Render ``scene``; ``read_back`` also reads the float colours and the visibility (the
        triangle and barycentrics per pixel) into the Frame; ``aovs`` the depth, normal and prim
        id per pixel too (aov.cl)."""
        if precision == "double" and not self.fp64:
            raise RuntimeError(f"{self.device_info.name} has no double precision (cl_khr_fp64)")
        fs = features_of(scene, precision, specialize)
        planes.check_frame_memory(fs, scene, self.device)
        lanes = self.lanes(fs.double, generic=not fs.specialized, coverage=fs.samples > 1 or fs.blend,
                           prebuild=probe.Prebuild(scene, precision, specialize, aovs))
        compile0 = self.programs.compile_s
        t0 = time.perf_counter()
        ds = self._upload(scene, fs, lanes, aovs)
        self.queue.finish()
        upload_s = time.perf_counter() - t0 - (self.programs.compile_s - compile0)
        # a feature set met before needs no warm-up frame: its programs are built, and the room its
        # frames needed carries over (a frame that needs more runs again, _frame)
        key = (fs, lanes, ds.width, ds.height, ds.nt)
        state = self._states.get(key)
        warm_s = 0.0
        if state is None:
            state = FrameState()
            t, built, kernels = time.perf_counter(), self.programs.compile_s, self.programs.kernels_made
            self._warm(fs, ds, state)              # builds every program before timing
            if self.programs.kernels_made > kernels:          # some kernel's first launch: its code made
                warm_s = time.perf_counter() - t - (self.programs.compile_s - built)
            while len(self._states) >= STATES_KEPT:
                self._states.pop(next(iter(self._states)))     # the oldest
            self._states[key] = state

        # timed frames run the stages back to back and wait once, for the image; the stage
        # times come from markers between the stages (OpenCL profiling), read afterwards
        times, best = [], None
        for _ in range(max(1, repeat)):
            t = time.perf_counter()
            out = self._frame(ds, state)
            total = time.perf_counter() - t
            times.append(total)
            if best is None or total < best[0]:
                best = (total, out)
        image, markers, stats, vis, color = best[1]
        image = image.copy()            # every frame renders the same image into one host array
        # PoCL generates a kernel's code at its first launch (its work-group function, 0.1-1 s a
        # kernel), in the warm-up frame: what that frame took beyond a timed one is compiling
        # (where the warm-up launched a kernel for the first time)
        compile_s = self.programs.compile_s - compile0 + max(0.0, warm_s - best[0])
        frame = Frame(image=image, frame_s=best[0], frame_median_s=statistics.median(times),
                      frame_times=times, compile_s=compile_s, upload_s=upload_s,
                      stages=stage_times(markers), features=fs, stats=stats)
        frame.stats["uploaded_bytes"] = ds.uploaded_bytes
        frame.stats["fog_table_size"] = fs.fog_table_size
        frame.stats["vector_width"] = lanes
        caches.note_good_run()           # what PoCL's cache holds now works: recorded at exit (caches.py)
        if read_back or aovs:           # one more frame that keeps the float colours
            image, _, _, vis, color = self._frame(ds, state, store_float=True)
            self._read_back(frame, ds, fs, vis, color)
            if aovs:
                self._read_aovs(frame, ds, vis)
        return frame

    def light_colors(self, scene: SceneBuffers, where: str = "vertices") -> np.ndarray:
        """Lit colours from the lighting kernels, (V, 3) per vertex (as Gouraud shading computes
        them, front side) or (T, 3) per face (as flat shading does), float in [0, 1]. The
        preview colours its meshes with these."""
        mode = ShadingMode.GOURAUD if where == "vertices" else ShadingMode.FLAT
        count = scene.num_vertices if where == "vertices" else scene.num_triangles
        if count == 0 or scene.num_triangles == 0:
            return np.zeros((count, 3), np.float32)
        scene = scene.with_shading(mode)
        fs = features_of(scene)
        ctx = self._context(upload(self.context, scene, fs, self.lanes(False),
                                   stages.small_area(self.device)))
        stage = stages.light_vertices if where == "vertices" else stages.light_faces
        sides = 2 if where == "vertices" and fs.two_sided else 1
        out = np.empty((count, sides, stages.vertex_color_parts(fs), 4), np.float32)   # rows of 4
        cl.enqueue_copy(self.queue, out, stage(ctx))
        out = out[..., :3]
        if not fs.modulate:
            return out[:, 0, 0]
        # a textured diffuse colour: E + S and A apart (docs/spec.md §7), t taken as its mean
        mean = scene.mat_diffuse[scene.vertex_material if where == "vertices" else scene.tri_material]
        return np.clip(out[:, 0, 0] + mean * out[:, 0, 1], 0.0, 1.0).astype(np.float32)

    # --------------------------------------------------------------------------------------
    def _context(self, ds) -> StageContext:
        return StageContext(self.programs, self.queue, ds, self.frame_buffers)

    def _upload(self, scene: SceneBuffers, fs: FeatureSet, lanes: int, aovs: bool = False):
        """The scene on the device, with its clusters' records and verdicts where the build
        culls by them (clusters.cl, once per upload)."""
        ds = upload(self.context, scene, fs, lanes, stages.small_area(self.device), aovs, self._kept)
        if fs.cluster_cull:
            records, away = stages.cluster_bounds(self._context(ds))
            ds = ds.with_buffer("clusters", records).with_buffer("cluster_away", away)
        return ds

    def _warm(self, fs: FeatureSet, ds, state: "FrameState"):
        """Build what the frame needs: the record size of set-up triangles, then one frame."""
        key = fs.double
        if key not in self._setup_size:
            self._setup_size[key] = stages.setup_size(self.programs, self.queue, ds.options["setup"])
        self._frame(ds, state)

    def _frame(self, ds, state: "FrameState", store_float: bool = False):
        """One frame: (image, stage markers, statistics, visibility words, colour buffer).

        The stages are enqueued back to back; a marker after each one dates its end on the
        device. The host waits once, for the image; the counts that sized the buffers arrive
        with it, and where they did not fit, the frame runs again with the room they need."""
        if not state.large_cap:
            state.large_cap, state.pair_cap = stages.first_caps(ds)
        while True:
            out = self._frame_once(ds, state, store_float)
            stats = out[2]
            large, pairs = stats["large_pieces"], stats["pairs"]
            if large <= state.large_cap and (state.chunked or pairs <= state.pair_cap):
                return out
            state.large_cap = max(state.large_cap, 2 * large)
            if pairs > stages.MAX_PAIRS:
                state.chunked = True
            state.pair_cap = min(max(state.pair_cap, 2 * pairs), stages.MAX_PAIRS)

    def _frame_once(self, ds, state: "FrameState", store_float: bool):
        q = self.queue
        # The device starts once setup is enqueued, behind the stages before it: enqueueing while
        # the device runs (its threads on every core) leaves it waiting for the host between
        # short stages, while setup, the longest, leaves the host time to enqueue the rest. What
        # reads counts back mid-frame (chunked tiles, cut-outs) comes after it.
        gate = Gate(q)
        markers, stats = [("start", cl.enqueue_marker(q))], {}
        try:
            (image, buf), color, vis, passes = self._enqueue_frame(ds, state, store_float, markers, stats, gate)
        finally:                                  # opened whatever happened, so the queue drains
            gate.open()
        cl.enqueue_copy(q, image, buf, is_blocking=False)     # no copy where buf is image's memory
        counts = [(p.large_pieces.read(q), p.pairs.read(q)) for p in passes]   # read with the image
        q.finish()
        stats.update(large_pieces=max(int(c[0][0]) for c in counts),           # the most of any pass
                     pairs=max(int(c[1][0]) for c in counts), chunks=passes[-1].chunks)
        return image, markers, stats, vis, color

    def _enqueue_frame(self, ds, state: "FrameState", store_float: bool, markers: list, stats: dict, gate):
        """Every stage of one frame, a marker after each, the gate opened once setup is
        enqueued; returns ((image, its buffer), the float colours, the visibility words, each
        rasterization pass's counts)."""
        ctx, fs = self._context(ds), ds.fs

        def stage(name, fn, *args):
            out = fn(ctx, *args)
            markers.append((name, cl.enqueue_marker(self.queue)))
            return out

        clip, window = stage("transform", stages.transform)
        vis = stage("clear", planes.planes, "vis_packed", 0)          # a plane per coverage sample
        # the peeling floor (the cut-outs'; with blending, the build reads one in every pass)
        floor = planes.planes(ctx, "floor", ALL_ONES) if fs.cutouts or fs.blend else None
        # what the lighting stages need (with blending, every vertex and face: the translucent
        # layers are rasterized after the lighting)
        used = stages.used_marks(ctx) if not fs.blend else (None, None)
        passes = []

        def rasterize(into, below, layer_pass=0):
            # every sample's plane at once; setup rasterizes the small triangles too, the tiles
            # take the larger pieces
            large, n_large = stage("setup", stages.setup_triangles, window, self._setup_size[fs.double], into.buffer,
                                   state.large_cap, below.buffer if below else None, used, into.plane, layer_pass)
            gate.open()
            passes.append(stage("raster", stages.bin_and_rasterize, large, n_large, state.large_cap, into.buffer,
                                below.buffer if below else None, 0 if state.chunked else state.pair_cap, into.plane))

        for peel in range(MAX_PEELS + 1):
            rasterize(vis, floor)
            # cut-out pixels lose their word (the background, after the last pass)
            n_cut = sum(stage("cutout", stages.cutout, clip, vis.view(ctx, s), floor.view(ctx, s))
                        for s in range(fs.samples)) if fs.cutouts else 0
            stats["peels"] = peel
            if n_cut == 0:
                break
        stats["small_area"] = ds.small_area
        table = stage("fog_table", stages.fog_table) if fs.needs_fog_table and fs.fog_table_size else None
        vfog = stage("vertex_fog", stages.vertex_fog, table) if fs.needs_vertex_fog else None
        vcolor = stage("light_vertices", stages.light_vertices, used[0]) if fs.needs_vertex_lighting else None
        fcolor = stage("light_faces", stages.light_faces, used[1]) if fs.needs_face_lighting else None
        tiles = stage("light_tiles", stages.light_tiles, vis.buffer) if fs.light_tiles else None
        accum = None
        if fs.blend:
            accum = planes.layer_accumulator(ctx)
            # the first layer's floor takes every word: the opaque passes' floor where no cut-out
            # changed it; each layer's words start as a copy of the opaque ones
            below = planes.planes(ctx, "layer_b", ALL_ONES) if fs.cutouts else floor
            into = planes.planes(ctx, "layer_a")
            limit = fs.layers or planes.MAX_LAYERS        # the bound: farther layers are left out
            for k in range(limit):            # front to back: each layer behind the one before
                planes.copy_planes(ctx, vis, into)
                rasterize(into, below, layer_pass=1)
                found = stage("blend", planes.blend_layer, vis, into, accum, vcolor, fcolor, table, vfog, clip)
                stats["layers"], stats["layer_samples_left"] = k + (found > 0), found if k + 1 == limit else 0
                if not found:
                    break
                below, into = into, below
        rgba, color = stage("shade", stages.shade, vis.buffer, vcolor, fcolor, table, vfog, clip, store_float, tiles,
                            vis.plane, accum)
        return rgba, color, vis.buffer, passes

    def _read_aovs(self, frame: Frame, ds, vis):
        h, w = ds.height, ds.width
        if ds.nt == 0:                 # the background everywhere (docs/cli.md: the AOVs' background values)
            frame.depth, frame.prim_id = np.full((h, w), np.inf, np.float32), np.full((h, w), -1, np.int32)
            frame.normal = np.zeros((h, w, 3), np.float32)
            return
        depth, normal, prim = stages.aovs(self._context(ds), vis)
        frame.depth, frame.prim_id = np.empty((h, w), np.float32), np.empty((h, w), np.int32)
        n4 = np.empty((h, w, 4), np.float32)
        for host, buf in ((frame.depth, depth), (n4, normal), (frame.prim_id, prim)):
            cl.enqueue_copy(self.queue, host, buf)
        frame.normal = np.ascontiguousarray(n4[..., :3])

    def _read_back(self, frame: Frame, ds, fs: FeatureSet, vis, color):
        h, w = ds.height, ds.width
        real = np.float64 if fs.double else np.float32
        frame.color = np.empty((h, w, 4), real)
        frame.vis_tri = np.empty((h, w), np.int32)
        frame.vis_bary = np.empty((h, w, 2), real)
        cl.enqueue_copy(self.queue, frame.color, color)
        if ds.nt == 0:                 # nothing to see (the kernel reads triangle 0 for background lanes)
            frame.vis_tri.fill(-1)
            frame.vis_bary.fill(0)
            return
        vis_tri, vis_bary = stages.resolve_visibility(self._context(ds), vis)
        cl.enqueue_copy(self.queue, frame.vis_tri, vis_tri)
        cl.enqueue_copy(self.queue, frame.vis_bary, vis_bary)
        frame.vis_bary[frame.vis_tri < 0] = 0          # background: no barycentrics were written
