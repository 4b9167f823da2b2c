"""One function per pipeline stage, over explicit device buffers.

Each stage takes the frame's ``StageContext`` (programs, queue, the uploaded scene, the frame
buffers) and the buffers the stages before it made, enqueues its kernel(s) with an explicit
local size (so PoCL builds one work-group function per kernel, not one per image size), and
returns what it makes; it writes into none of its inputs. Kernel arguments are bound by name
(programs.Kernel): a stage names the buffers of this frame, the scene's come from
``DeviceScene.args``. renderer.py chains the stages; each kernel's header comment lists its
buffers.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pyopencl as cl

from ..errors import environment_number
from .clusters import CLUSTER
from .features import FeatureSet
from .layout import ClusterRecord
from .programs import Programs
from .upload import DeviceScene, FrameBuffers

LOCAL_1D = 64
TILE_GROUP = 8               # tiles per work-group of the tiles' pass (one work-item each)
MAX_PAIRS = 1 << 25          # tile-triangle pairs binned at once (128 MiB); more is chunked
SMALL_AREA = 64              # triangles with at most this many pixels in their box skip the tiles


@dataclass(frozen=True)
class StageContext:
    """What every stage of a frame works with."""
    programs: Programs
    queue: cl.CommandQueue
    scene: DeviceScene
    buffers: FrameBuffers

    def kernel(self, stage: str, name: str):
        return self.programs.kernel(stage, name, self.scene.options[stage])

    def run(self, stage: str, name: str, global_size, local_size, *, widen: bool = True, **args):
        """Enqueue one kernel, its arguments bound by name (the scene's from its args); ``widen``:
        the grid may be widened to the device's least (programs.min_grid)."""
        self.kernel(stage, name)(self.queue, global_size, local_size, self.scene.args, widen=widen, **args)


@dataclass(frozen=True)
class Count:
    """An int that a stage leaves on the device, at a byte offset of a buffer; the driver reads
    it with the image (``read``). ``value``: one the host knows already (no buffer)."""
    buffer: cl.Buffer | None = None
    offset: int = 0
    value: int = 0

    def read(self, q) -> np.ndarray:
        """A one-int array that holds the count once the queue has finished."""
        out = np.array([self.value], np.int32)
        if self.buffer is not None:
            cl.enqueue_copy(q, out, self.buffer, src_offset=self.offset, is_blocking=False)
        return out


@dataclass(frozen=True)
class Raster:
    """What the tiles' pass leaves: the number of larger pieces setup found and of tile-piece
    pairs binned (counts on the device, read with the image), and how many chunks drew them."""
    large_pieces: Count
    pairs: Count
    chunks: int


def small_area(device: cl.Device) -> int:
    """SMALL_AREA where the device has 64-bit atomic max (setup's rasterization of small
    triangles needs it), else 0: every triangle goes through the tiles. CLSHADE_SMALL_AREA
    overrides (0 = tiles only)."""
    if os.environ.get("CLSHADE_SMALL_AREA", "").strip():
        return environment_number("CLSHADE_SMALL_AREA", 0, integer=True, low=0, high=1 << 20)
    return SMALL_AREA if "cl_khr_int64_extended_atomics" in device.extensions else 0


def _round_up(n: int, m: int) -> int:
    return max(m, (n + m - 1) // m * m)


def _lanes(n: int, lanes: int) -> tuple:
    """Global size for a shading stage over n elements, ``lanes`` per work-item."""
    return (_round_up(-(-n // lanes), LOCAL_1D),)


def _real_size(fs: FeatureSet) -> int:
    return 8 if fs.double else 4


def _or_dummy(ctx: StageContext, buf):
    return buf if buf is not None else ctx.scene.args["dummy"]


# ------------------------------------------------------------------------------------------------
# Stages
# ------------------------------------------------------------------------------------------------

def transform(ctx: StageContext) -> tuple:
    """(clip, window): the vertices in clip space (None where no stage reads them: features.py
    needs_clip_positions), and as setup reads them (snapped window positions, depth keys and
    outcodes: cl/raster.h window_vertices)."""
    ds = ctx.scene
    clip = ctx.buffers.get("clip", 16 * ds.nv) if ds.fs.needs_clip_positions else None
    window = ctx.buffers.get("window", 16 * ds.nv)
    ctx.run("transform", "transform", _lanes(ds.nv, ds.lanes), (LOCAL_1D,), clip=_or_dummy(ctx, clip), window=window)
    return clip, window


def setup_size(programs: Programs, q, options: tuple) -> int:
    """The size of a set-up triangle's record on the device (raster.h SetupTri, which no define
    changes), from the setup program the frame builds anyway (``options``: its options)."""
    out = np.zeros(1, np.int32)
    buf = cl.Buffer(programs.context, cl.mem_flags.WRITE_ONLY, 4)
    kern = programs.kernel("setup", "setup_size", options)
    kern(q, (1,), (1,), {}, out=buf)
    cl.enqueue_copy(q, out, buf)
    return int(out[0])


def used_marks(ctx: StageContext) -> tuple:
    """(vertex_used, tri_used): zeroed byte masks that setup marks for the lighting stages
    (None where the frame lights no vertices, or no faces)."""
    out = []
    ds = ctx.scene
    for name, n, needed in (("vertex_used", ds.nv, ds.fs.needs_vertex_lighting),
                            ("tri_used", ds.nt, ds.fs.needs_face_lighting)):
        buf = ctx.buffers.get(name, n) if needed else None
        if buf is not None:
            cl.enqueue_fill_buffer(ctx.queue, buf, np.uint8(0), 0, max(n, 1))
        out.append(buf)
    return tuple(out)


def cluster_bounds(ctx: StageContext) -> tuple[cl.Buffer, cl.Buffer]:
    """The records of back-face culling by cluster and their verdicts, a byte each: 1 where the
    eye sees the whole cluster from behind (clusters.cl), once per upload."""
    n_clusters = -(-ctx.scene.nt // CLUSTER)
    records = cl.Buffer(ctx.queue.context, cl.mem_flags.READ_WRITE, 4 * ClusterRecord.STRIDE * max(n_clusters, 1))
    away = cl.Buffer(ctx.queue.context, cl.mem_flags.READ_WRITE, max(n_clusters, 1))
    if n_clusters:
        ctx.run("clusters", "cluster_bounds", (_round_up(n_clusters, LOCAL_1D),), (LOCAL_1D,),
                clusters=records, cluster_away=away, n_clusters=np.int32(n_clusters))
    return records, away


def setup_triangles(ctx: StageContext, window: cl.Buffer, record_size: int, vis: cl.Buffer, cap: int,
                    floor=None, used=(None, None), plane: int = 0, layer_pass: int = 0) -> tuple[cl.Buffer, Count]:
    """Clip, cull and set up every triangle from its corners' ``window`` records (transform);
    the small ones are rasterized into ``vis`` at once (every sample's plane of ``plane``
    words: planes.py), and the drawn ones marked in ``used`` (used_marks). ``layer_pass``
    with blending: 0 the opaque triangles, 1 the translucent ones. Returns (the buffer of the
    larger pieces, room for ``cap``; their number, which may exceed cap: the frame then runs
    again with more room, and the small triangles' max is idempotent)."""
    large = ctx.buffers.get("large", record_size * cap)
    n_large = ctx.buffers.get("n_large", 4)
    cl.enqueue_fill_buffer(ctx.queue, n_large, np.int32(0), 0, 4)
    ctx.run("setup", "setup_triangles", _lanes(ctx.scene.nt, ctx.scene.lanes), (LOCAL_1D,),
            window=window, large=large, n_large=n_large, vis=vis, peel_floor=_or_dummy(ctx, floor),
            vertex_used=_or_dummy(ctx, used[0]), tri_used=_or_dummy(ctx, used[1]),
            marks=np.int32((used[0] is not None) | (used[1] is not None) << 1), cap=np.int32(cap),
            layer_pass=np.int32(layer_pass), plane=np.int32(plane))
    return large, Count(n_large)


def first_caps(ds: DeviceScene) -> tuple[int, int]:
    """Room for the larger pieces and for the tile-piece pairs before a frame has said how
    much it needs."""
    large = max(1024, ds.nt // 64) if ds.small_area else ds.nt + 1024
    return large, min(4 * large, MAX_PAIRS)


def clear_words(ctx: StageContext, words: cl.Buffer, n: int, value: int) -> None:
    """words[0 .. n) = value (clear.cl: faster than a fill on PoCL)."""
    ctx.run("clear", "clear_words", _lanes(n, ctx.scene.lanes), (LOCAL_1D,), words=words, n=np.int32(n),
            lo=np.uint32(value & 0xFFFFFFFF), hi=np.uint32(value >> 32))


def resolve_visibility(ctx: StageContext, vis: cl.Buffer):
    """For reading back only: the words -> (vis_tri, vis_bary), the triangle id and the
    barycentrics per pixel that the shading stage computes from them (shade.cl)."""
    npix = ctx.scene.npix
    vis_tri = ctx.buffers.get("vis_tri", 4 * npix)
    vis_bary = ctx.buffers.get("vis_bary", 2 * _real_size(ctx.scene.fs) * npix)
    ctx.run("shade", "resolve_visibility", _lanes(npix, ctx.scene.lanes), (LOCAL_1D,), vis=vis,
            vis_tri=vis_tri, vis_bary=vis_bary)
    return vis_tri, vis_bary


def cutout(ctx: StageContext, clip, vis, floor) -> int:
    """Clear the visibility words of the pixels whose surface is cut out (their old words become
    the floor of the next pass); returns how many."""
    n_cut = ctx.buffers.get("n_cut", 4)
    cl.enqueue_fill_buffer(ctx.queue, n_cut, np.int32(0), 0, 4)
    ctx.run("cutout", "cutout", _lanes(ctx.scene.npix, ctx.scene.lanes), (LOCAL_1D,), clip=clip, vis=vis,
            peel_floor=floor, n_cut=n_cut)
    count = np.zeros(1, np.int32)
    cl.enqueue_copy(ctx.queue, count, n_cut)
    return int(count[0])


def bin_and_rasterize(ctx: StageContext, large: cl.Buffer, n_large: Count, large_cap: int, vis: cl.Buffer,
                      floor=None, pair_cap: int = 0, plane: int = 0) -> Raster:
    """Bin the larger set-up pieces into tiles and rasterize them per pixel into the packed
    visibility words (the small triangles are in them already, from setup_triangles).

    With ``pair_cap``, every count stays on the device (bin.cl) until the frame reads it with
    the image; the frame runs again where they exceed the room. With pair_cap 0 the host
    reads the counts between the passes and splits the pieces into chunks, rasterized one
    after the other into the same words, wherever the pairs would exceed MAX_PAIRS (memory
    stays bounded). Its grids, over pieces and tiles, are not widened (programs.Kernel): they
    pass PoCL's small-grid limit only past 65 535 pieces or 16 Mpx, and a large frame would
    pay for the widening every frame.
    """
    tiles_x, tiles_y = ctx.scene.tiles
    n_tiles = tiles_x * tiles_y
    tile_count = ctx.buffers.get("tile_count", 4 * n_tiles)
    tile_start = ctx.buffers.get("tile_start", 4 * (n_tiles + 1))
    tile_fill = ctx.buffers.get("tile_fill", 4 * n_tiles)
    pieces = dict(setup=large, count=n_large.buffer)

    def count(first, n):                 # tile_count: the pairs of pieces first .. first + n - 1
        cl.enqueue_fill_buffer(ctx.queue, tile_count, np.int32(0), 0, 4 * n_tiles)
        ctx.run("bin", "bin_count", (_round_up(max(n, 1), LOCAL_1D),), (LOCAL_1D,), widen=False, **pieces,
                tile_count=tile_count, first=np.int32(first), n=np.int32(n))

    def draw(first, n, cap):             # scan, fill the lists, rasterize the tiles
        tile_list = ctx.buffers.get("tile_list", 4 * max(cap, 1))
        ctx.run("bin", "tile_scan", (1,), (1,), tile_count=tile_count, tile_start=tile_start, tile_fill=tile_fill)
        ctx.run("bin", "bin_fill", (_round_up(max(n, 1), LOCAL_1D),), (LOCAL_1D,), widen=False, **pieces,
                tile_start=tile_start, tile_fill=tile_fill, tile_list=tile_list, first=np.int32(first),
                n=np.int32(n), cap=np.int32(cap))
        ctx.run("raster", "raster_tiles", (_round_up(n_tiles, TILE_GROUP),), (TILE_GROUP,), widen=False,
                large=large, tile_start=tile_start, tile_list=tile_list, vis_planes=vis,
                floor_planes=_or_dummy(ctx, floor), cap=np.int32(cap), plane=np.int32(plane))

    if pair_cap:
        count(0, large_cap)
        draw(0, large_cap, pair_cap)
        return Raster(large_pieces=n_large, pairs=Count(tile_start, 4 * n_tiles), chunks=1)

    n_read = n_large.read(ctx.queue)
    ctx.queue.finish()
    counts = np.empty(n_tiles, np.int32)
    chunks = [(0, min(int(n_read[0]), large_cap))]
    pairs = n_chunks = 0
    while chunks:
        first, n = chunks.pop(0)
        count(first, n)
        cl.enqueue_copy(ctx.queue, counts, tile_count)
        total = int(counts.sum(dtype=np.int64))
        if total > MAX_PAIRS and n > 1:
            half = n // 2
            chunks[:0] = [(first, half), (first + half, n - half)]
            continue
        draw(first, n, total)
        pairs += total
        n_chunks += 1
    return Raster(large_pieces=Count(value=int(n_read[0])), pairs=Count(value=pairs), chunks=n_chunks)


def aovs(ctx: StageContext, vis: cl.Buffer) -> tuple:
    """(depth, normal, prim_id) buffers of the frame's pixels (aov.cl): float, float4 and int."""
    npix = ctx.scene.npix
    depth, normal, prim = (ctx.buffers.get(name, size * npix) for name, size in
                           (("aov_depth", 4), ("aov_normal", 16), ("aov_prim", 4)))
    ctx.run("aov", "aovs", _lanes(npix, ctx.scene.lanes), (LOCAL_1D,), vis=vis, depth=depth, normal=normal,
            prim_id=prim)
    return depth, normal, prim


def vertex_color_parts(fs: FeatureSet) -> int:
    """Colours per vertex (face) side: 2 where a textured diffuse colour keeps E + S and A apart."""
    return 2 if fs.modulate else 1


def light_vertices(ctx: StageContext, used=None) -> cl.Buffer:
    """Gouraud's vertex colours; with ``used`` (setup's marks) only where a drawn triangle needs them."""
    fs, nv = ctx.scene.fs, ctx.scene.nv
    sides = 2 if fs.two_sided or not fs.specialized else 1
    vcolor = ctx.buffers.get("vcolor", 4 * sides * vertex_color_parts(fs) * _real_size(fs) * nv)
    ctx.run("light", "light_vertices", _lanes(nv, ctx.scene.lanes), (LOCAL_1D,), vcolor=vcolor,
            vertex_used=_or_dummy(ctx, used), masked=np.int32(used is not None))
    return vcolor


def light_faces(ctx: StageContext, used=None) -> cl.Buffer:
    """Flat shading's face colours; with ``used`` (setup's marks) only for drawn triangles."""
    fs, nt = ctx.scene.fs, ctx.scene.nt
    fcolor = ctx.buffers.get("fcolor", 4 * vertex_color_parts(fs) * _real_size(fs) * nt)
    ctx.run("light", "light_faces", _lanes(nt, ctx.scene.lanes), (LOCAL_1D,), fcolor=fcolor,
            tri_used=_or_dummy(ctx, used), masked=np.int32(used is not None))
    return fcolor


def fog_table(ctx: StageContext) -> cl.Buffer:
    n = ctx.scene.fs.fog_table_size
    table = ctx.buffers.get("fog_table", _real_size(ctx.scene.fs) * max(n, 2))
    ctx.run("fog", "fog_table", _lanes(n, ctx.scene.lanes), (LOCAL_1D,), fog_table=table)
    return table


def vertex_fog(ctx: StageContext, table) -> cl.Buffer:
    vfog = ctx.buffers.get("vfog", _real_size(ctx.scene.fs) * ctx.scene.nv)
    ctx.run("fog", "vertex_fog", _lanes(ctx.scene.nv, ctx.scene.lanes), (LOCAL_1D,),
            fog_table=_or_dummy(ctx, table), vfog=vfog)
    return vfog


def light_tiles(ctx: StageContext, vis: cl.Buffer) -> cl.Buffer:
    """Each screen tile's list of the positional lights that may reach one of its pixels
    (light_tiles.cl: from the tile's depth range in ``vis``), for Phong's light culling:
    (tiles, mask_words) uint32 bit masks. A grid over tiles: not widened (bin_and_rasterize)."""
    tiles_x, tiles_y = ctx.scene.tiles
    n = tiles_x * tiles_y
    masks = ctx.buffers.get("tile_lights", 4 * ctx.scene.fs.mask_words * n)
    ctx.run("light_tiles", "light_tiles", (_round_up(n, LOCAL_1D),), (LOCAL_1D,), widen=False, vis=vis,
            tile_lights=masks)
    return masks


def shade(ctx: StageContext, vis: cl.Buffer, vcolor, fcolor, table, vfog, clip=None, store_float: bool = False,
          tiles=None, plane: int = 0, accum=None) -> tuple:
    """The image from the visibility words ``vis`` (the barycentrics come from each pixel's ray,
    shade.cl; with several samples, planes of ``plane`` words each; ``accum``: the translucent
    layers composited in front, planes.py): ((the (H, W, 4) uint8 image, a host array reused by
    the next frame, and the buffer over it that the kernel writes: the image is there after the
    driver reads the buffer into it), the float colour buffer, written only with ``store_float``)."""
    ds = ctx.scene
    image, rgba = ctx.buffers.host("image", (ds.height, ds.width, 4), np.uint8)
    color = ctx.buffers.get("color", 4 * _real_size(ds.fs) * ds.npix) if store_float else None
    ctx.run("shade", "shade", _lanes(ds.npix, ds.lanes), (LOCAL_1D,), vis=vis, vcolor=_or_dummy(ctx, vcolor),
            fcolor=_or_dummy(ctx, fcolor), fog_table=_or_dummy(ctx, table), vfog=_or_dummy(ctx, vfog),
            clip=_or_dummy(ctx, clip), tile_lights=_or_dummy(ctx, tiles), rgba=rgba, color=_or_dummy(ctx, color),
            store_float=np.int32(store_float), plane=np.int32(plane), accum=_or_dummy(ctx, accum))
    return (image, rgba), _or_dummy(ctx, color)
