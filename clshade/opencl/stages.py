"""One function per pipeline stage, over explicit device buffers.

Each function enqueues one stage's kernel(s) with an explicit local size (so PoCL builds one
work-group function per kernel, not one per image size) and returns what the next stage
needs. ``render.py`` chains them. Buffers are described in each kernel's header comment.
"""

from __future__ import annotations

import numpy as np
import pyopencl as cl
import pyopencl.cltypes as cltypes

from .clusters import CLUSTER
from .upload import DeviceScene, FrameBuffers, texture_args
from .features import TILE, FeatureSet, stage_options
from .programs import Kernels
from .layout import ClusterRecord, LightBounds

LOCAL_1D = 64
TILE_GROUP = 8               # tiles per work-group of the tiles' pass (one work-item each)
MAX_PAIRS = 1 << 25          # tile-triangle pairs binned at once (128 MiB); more is chunked
SMALL_AREA = 64              # triangles with at most this many pixels in their box skip the tiles
MF = cl.mem_flags


def small_area(device: cl.Device) -> int:
    """SMALL_AREA where the device has 64-bit atomic max (setup's rasterization of small
    triangles needs it), else 0: every triangle goes through the tiles. CLSHADE_SMALL_AREA
    overrides (0 = tiles only)."""
    import os
    if "CLSHADE_SMALL_AREA" in os.environ:
        return int(os.environ["CLSHADE_SMALL_AREA"])
    return SMALL_AREA if "cl_khr_int64_extended_atomics" in device.extensions else 0


def _round_up(n: int, m: int) -> int:
    return max(m, (n + m - 1) // m * m)


def _lanes(n: int, lanes: int) -> tuple:
    """Global size for a shading stage over n elements, ``lanes`` per work-item."""
    return (_round_up(-(-n // lanes), LOCAL_1D),)


def _memo(ds: DeviceScene, key, make):
    """A value the host needs every frame, made once per upload (the device waits for the
    frame's first stages to be enqueued, render.py: the host's time is frame time)."""
    if key not in ds.memo:
        ds.memo[key] = make()
    return ds.memo[key]


def _options(ds: DeviceScene, stage: str) -> tuple:
    """A stage's build options: the scene's defines and the device's vector width."""
    lanes = ds.raster_lanes if stage == "raster" else ds.lanes
    return _memo(ds, ("options", stage), lambda: stage_options(ds.fs, stage) + (f"-DLANES={lanes}",))


def _tile_grid(ds: DeviceScene) -> tuple:
    """(tiles across, tiles down) of TILE x TILE pixels over the image."""
    return -(-ds.width // TILE), -(-ds.height // TILE)


def _rt(ds: DeviceScene):
    return _memo(ds, "rt", lambda: cltypes.make_int16(*[int(x) for x in ds.rt]))


def _real_size(fs: FeatureSet) -> int:
    return 8 if fs.double else 4


# ------------------------------------------------------------------------------------------------
# Stages
# ------------------------------------------------------------------------------------------------

def transform(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers) -> cl.Buffer:
    clip = fb.get("clip", 16 * ds.nv)
    kern = k.kernel("transform", "transform", _options(ds, "transform"))
    kern(q, (_round_up(ds.nv, LOCAL_1D),), (LOCAL_1D,), ds.get("pos"), clip,
         _memo(ds, "view_proj", lambda: cltypes.make_float16(*[float(x) for x in ds.view_proj])), np.int32(ds.nv))
    return clip


def setup_size(k: Kernels, q, fs: FeatureSet, lanes: int) -> int:
    out = np.zeros(1, np.int32)
    buf = cl.Buffer(k.context, MF.WRITE_ONLY, 4)
    k.kernel("setup", "setup_size", stage_options(fs, "setup") + (f"-DLANES={lanes}",))(q, (1,), (1,), buf)
    cl.enqueue_copy(q, out, buf)
    return int(out[0])


def used_marks(q, ds: DeviceScene, fb: FrameBuffers) -> tuple:
    """(vertex_used, tri_used): zeroed byte masks that setup marks for the lighting stages
    (None where the frame lights no vertices, or no faces)."""
    out = []
    for name, n, needed in (("vertex_used", ds.nv, ds.fs.needs_vertex_lighting),
                            ("tri_used", ds.nt, ds.fs.needs_face_lighting)):
        buf = fb.get(name, n) if needed else None
        if buf is not None:
            cl.enqueue_fill_buffer(q, buf, np.uint8(0), 0, max(n, 1))
        out.append(buf)
    return tuple(out)


def cluster_bounds(k: Kernels, q, ds: DeviceScene) -> None:
    """The records of back-face culling by cluster (clusters.cl), once per upload, into
    ds.buffers["clusters"]."""
    n_clusters = -(-ds.nt // CLUSTER)
    buf = cl.Buffer(q.context, cl.mem_flags.READ_WRITE, 4 * ClusterRecord.STRIDE * max(n_clusters, 1))
    if n_clusters:
        kern = k.kernel("clusters", "cluster_bounds", _options(ds, "clusters"))
        kern(q, (_round_up(n_clusters, LOCAL_1D),), (LOCAL_1D,), ds.get("tris"), ds.get("pos"),
             ds.get("tri_double_sided"), buf, np.int32(ds.nt), np.int32(n_clusters))
    ds.buffers["clusters"] = buf


def setup_triangles(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers, clip: cl.Buffer,
                    record_size: int, vis: cl.Buffer, cap: int, floor=None,
                    used=(None, None)) -> tuple[cl.Buffer, cl.Buffer]:
    """Clip, cull and set up every triangle; the small ones are rasterized into ``vis`` at
    once, and the drawn ones marked in ``used`` (used_marks). Returns (the buffer of the larger
    pieces, room for ``cap``; the buffer of their number, which may exceed cap: the frame then
    runs again with more room, and the small triangles' max is idempotent)."""
    kern = k.kernel("setup", "setup_triangles", _setup_options(ds, q))
    large = fb.get("large", record_size * cap)
    n_large = fb.get("n_large", 4)
    cl.enqueue_fill_buffer(q, n_large, np.int32(0), 0, 4)
    kern(q, _lanes(ds.nt, ds.lanes), (LOCAL_1D,), ds.get("tris"),
         ds.get("clusters"), clip,
         ds.get("tri_double_sided"), large, n_large, vis, floor or ds.dummy,
         *(u if u is not None else ds.dummy for u in used),
         np.int32((used[0] is not None) | (used[1] is not None) << 1), np.int32(cap), np.int32(ds.nt),
         np.int32(ds.width), np.int32(ds.height), np.float32(ds.key_min), _rt(ds))
    return large, n_large


def first_caps(ds: DeviceScene, device: cl.Device) -> tuple[int, int]:
    """Room for the larger pieces and for the tile-piece pairs before a frame has said how
    much it needs."""
    large = max(1024, ds.nt // 64) if small_area(device) else ds.nt + 1024
    return large, min(4 * large, MAX_PAIRS)


def _setup_options(ds: DeviceScene, q) -> tuple:
    return _memo(ds, "setup_options", lambda: _options(ds, "setup") + (f"-DSMALL_AREA={small_area(q.device)}",))


def _clear_words(k: Kernels, q, ds: DeviceScene, words: cl.Buffer, n: int, value: int) -> None:
    """words[0 .. n) = value (clear.cl: faster than a fill on PoCL)."""
    kern = k.kernel("clear", "clear_words", _options(ds, "clear"))
    kern(q, _lanes(n, ds.lanes), (LOCAL_1D,), words, np.int32(n), np.uint32(value & 0xFFFFFFFF),
         np.uint32(value >> 32))


def clear_visibility(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers) -> cl.Buffer:
    """The packed visibility words (depth key over ~triangle id), all 0 = background."""
    npix = ds.width * ds.height
    vis = fb.get("vis_packed", 8 * npix)
    _clear_words(k, q, ds, vis, npix, 0)
    return vis


def resolve_visibility(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers, vis: cl.Buffer):
    """For reading back only: the words -> (vis_tri, vis_bary), the triangle id and the
    barycentrics per pixel that the shading stage computes from them (shade.cl)."""
    npix = ds.width * ds.height
    vis_tri = fb.get("vis_tri", 4 * npix)
    vis_bary = fb.get("vis_bary", 2 * _real_size(ds.fs) * npix)
    kern = k.kernel("shade", "resolve_visibility", _options(ds, "shade"))
    kern(q, _lanes(npix, ds.lanes), (LOCAL_1D,), vis, ds.get("tris"), ds.get("pos"), ds.get("params"),
         vis_tri, vis_bary, np.int32(npix), np.int32(ds.width), np.int32(ds.height), _rt(ds))
    return vis_tri, vis_bary


def peel_floor(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers) -> cl.Buffer:
    """The cut-outs' floor words, all ones: the first pass takes every word."""
    npix = ds.width * ds.height
    floor = fb.get("floor", 8 * npix)
    _clear_words(k, q, ds, floor, npix, 0xFFFFFFFFFFFFFFFF)
    return floor


def cutout(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers, clip, packed, floor) -> int:
    """Clear the packed words of the pixels whose surface is cut out (their old words become
    the floor of the next pass); returns how many."""
    npix = ds.width * ds.height
    n_cut = fb.get("n_cut", 4)
    cl.enqueue_fill_buffer(q, n_cut, np.int32(0), 0, 4)
    kern = k.kernel("cutout", "cutout", _options(ds, "cutout"))
    kern(q, _lanes(npix, ds.lanes), (LOCAL_1D,), ds.get("tris"), ds.get("pos"), ds.get("params"), clip,
         ds.get("tri_material"),
         *texture_args(ds), packed, floor, n_cut,
         np.int32(npix), np.int32(ds.width), np.int32(ds.height), _rt(ds))
    count = np.zeros(1, np.int32)
    cl.enqueue_copy(q, count, n_cut)
    return int(count[0])


def bin_and_rasterize(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers, setup: cl.Buffer,
                      n_setup: cl.Buffer, setup_cap: int, vis: cl.Buffer, floor=None,
                      pair_cap: int = 0) -> dict:
    """Bin the larger set-up pieces into tiles and rasterize them per pixel into the packed
    visibility words (the small triangles are in them already, from setup_triangles).

    With ``pair_cap``, every count stays on the device (bin.cl) until the frame reads it with
    the image: the returned statistics' "large_pieces" and "pairs" are (buffer, byte offset)
    of an int; the frame runs again where they exceed the room. With pair_cap 0 the
    host reads the counts between the passes and splits the pieces into chunks, rasterized one
    after the other into the same words, wherever the pairs would exceed MAX_PAIRS (memory
    stays bounded).
    """
    tiles_x, tiles_y = _tile_grid(ds)
    n_tiles = tiles_x * tiles_y
    opts = _options(ds, "bin")
    count_k, scan_k, fill_k = (k.kernel("bin", name, opts) for name in ("bin_count", "tile_scan", "bin_fill"))
    tiles_k = k.kernel("raster", "raster_tiles", _options(ds, "raster"))
    tile_count = fb.get("tile_count", 4 * n_tiles)
    tile_start = fb.get("tile_start", 4 * (n_tiles + 1))
    tile_fill = fb.get("tile_fill", 4 * n_tiles)

    def count(first, n):                 # tile_count: the pairs of pieces first .. first + n - 1
        cl.enqueue_fill_buffer(q, tile_count, np.int32(0), 0, 4 * n_tiles)
        count_k(q, (_round_up(max(n, 1), LOCAL_1D),), (LOCAL_1D,), setup, n_setup, tile_count,
                np.int32(first), np.int32(n), np.int32(tiles_x))

    def draw(first, n, cap):             # scan, fill the lists, rasterize the tiles
        tile_list = fb.get("tile_list", 4 * max(cap, 1))
        scan_k(q, (1,), (1,), tile_count, tile_start, tile_fill, np.int32(n_tiles))
        fill_k(q, (_round_up(max(n, 1), LOCAL_1D),), (LOCAL_1D,), setup, n_setup, tile_start, tile_fill,
               tile_list, np.int32(first), np.int32(n), np.int32(tiles_x), np.int32(cap))
        tiles_k(q, (_round_up(n_tiles, TILE_GROUP),), (TILE_GROUP,), setup, tile_start, tile_list, vis,
                floor or ds.dummy, np.int32(n_tiles), np.int32(cap), np.int32(ds.width),
                np.int32(ds.height), np.int32(tiles_x), np.float32(ds.key_min))

    stats = {"small_area": _memo(ds, "small_area", lambda: small_area(q.device))}
    if pair_cap:
        count(0, setup_cap)
        draw(0, setup_cap, pair_cap)
        stats.update(large_pieces=(n_setup, 0), pairs=(tile_start, 4 * n_tiles), chunks=1)
        return stats

    n_large = np.zeros(1, np.int32)
    cl.enqueue_copy(q, n_large, n_setup)
    counts = np.empty(n_tiles, np.int32)
    chunks = [(0, min(int(n_large[0]), setup_cap))]
    stats.update(pairs=0, chunks=0, large_pieces=int(n_large[0]))
    while chunks:
        first, n = chunks.pop(0)
        count(first, n)
        cl.enqueue_copy(q, counts, tile_count)
        total = int(counts.sum(dtype=np.int64))
        if total > MAX_PAIRS and n > 1:
            half = n // 2
            chunks[:0] = [(first, half), (first + half, n - half)]
            continue
        draw(first, n, total)
        stats["pairs"] += total
        stats["chunks"] += 1
    return stats


def vertex_color_parts(fs: FeatureSet) -> int:
    """Colours per vertex (face) side: 2 where a textured diffuse colour keeps E + S and A apart."""
    return 2 if fs.modulate else 1


def light_vertices(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers, used=None) -> cl.Buffer:
    """Gouraud's vertex colours; with ``used`` (setup's marks) only where a drawn triangle needs them."""
    sides = 2 if ds.fs.two_sided or not ds.fs.specialized else 1
    vcolor = fb.get("vcolor", 4 * sides * vertex_color_parts(ds.fs) * _real_size(ds.fs) * ds.nv)
    kern = k.kernel("light", "light_vertices", _options(ds, "light"))
    kern(q, _lanes(ds.nv, ds.lanes), (LOCAL_1D,), ds.get("pos"), ds.get("nrm"),
         ds.get("colors"), ds.get("vertex_material"), ds.get("materials"), ds.get("lights"),
         ds.get("params"), ds.get("mat_slots"), ds.get("mat_ranges"), vcolor, used if used is not None else ds.dummy,
         np.int32(used is not None), np.int32(ds.nv), _rt(ds))
    return vcolor


def light_faces(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers, used=None) -> cl.Buffer:
    """Flat shading's face colours; with ``used`` (setup's marks) only for drawn triangles."""
    fcolor = fb.get("fcolor", 4 * vertex_color_parts(ds.fs) * _real_size(ds.fs) * ds.nt)
    kern = k.kernel("light", "light_faces", _options(ds, "light"))
    kern(q, _lanes(ds.nt, ds.lanes), (LOCAL_1D,), ds.get("tris"), ds.get("pos"),
         ds.get("colors"), ds.get("tri_material"), ds.get("materials"), ds.get("lights"),
         ds.get("params"), ds.get("mat_slots"), ds.get("mat_ranges"), fcolor, used if used is not None else ds.dummy,
         np.int32(used is not None), np.int32(ds.nt), _rt(ds))
    return fcolor


def fog_table(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers) -> cl.Buffer:
    table = fb.get("fog_table", _real_size(ds.fs) * max(ds.fog_n, 2))
    kern = k.kernel("fog", "fog_table", _options(ds, "fog"))
    kern(q, _lanes(ds.fog_n, ds.lanes), (LOCAL_1D,), table, np.int32(ds.fog_n),
         ds.get("fog"), _rt(ds))
    return table


def vertex_fog(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers, table) -> cl.Buffer:
    vfog = fb.get("vfog", _real_size(ds.fs) * ds.nv)
    kern = k.kernel("fog", "vertex_fog", _options(ds, "fog"))
    kern(q, _lanes(ds.nv, ds.lanes), (LOCAL_1D,), ds.get("pos"), ds.get("params"),
         ds.get("fog"), table if table is not None else ds.dummy, np.int32(ds.fog_n), vfog,
         np.int32(ds.nv), _rt(ds))
    return vfog


def light_tiles(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers, vis: cl.Buffer) -> cl.Buffer:
    """Each screen tile's list of the positional lights that may reach one of its pixels
    (light_tiles.cl: from the tile's depth range in ``vis``), for Phong's light culling:
    (tiles, mask_words) uint32 bit masks."""
    tiles_x, tiles_y = _tile_grid(ds)
    n = tiles_x * tiles_y
    masks = fb.get("tile_lights", 4 * ds.fs.mask_words * n)
    kern = k.kernel("light_tiles", "light_tiles", _options(ds, "light_tiles"))
    bounds = ds.get("light_bounds")
    n_bounds = bounds.size // (LightBounds.ROWS * _real_size(ds.fs))
    kern(q, (_round_up(n, LOCAL_1D),), (LOCAL_1D,), vis, bounds, ds.get("params"), masks,
         np.int32(ds.width), np.int32(ds.height), np.int32(tiles_x), np.int32(n), np.int32(n_bounds))
    return masks


def shade(k: Kernels, q, ds: DeviceScene, fb: FrameBuffers, vis: cl.Buffer, vcolor, fcolor, table, vfog,
          clip=None, store_float: bool = False, tiles=None) -> tuple:
    """The image from the visibility words ``vis`` (the barycentrics come from each pixel's ray,
    shade.cl): ((the (H, W, 4) uint8 image, a host array reused by the next frame, and the
    buffer over it that the kernel writes: the image is there after the driver reads the
    buffer into it), the float colour buffer, written only with ``store_float``)."""
    npix = ds.width * ds.height
    image, rgba = fb.host("image", (ds.height, ds.width, 4), np.uint8)
    color = fb.get("color", 4 * _real_size(ds.fs) * npix) if store_float else ds.dummy
    d = ds.dummy
    kern = k.kernel("shade", "shade", _options(ds, "shade"))
    kern(q, _lanes(npix, ds.lanes), (LOCAL_1D,), vis, ds.get("tris"), ds.get("pos"), ds.get("nrm"),
         ds.get("colors"), ds.get("tri_material"), ds.get("tri_shading"),
         ds.get("materials"), ds.get("lights"), ds.get("params"),
         *(x if x is not None else d for x in (vcolor, fcolor)), ds.get("fog"),
         table if table is not None else d, np.int32(ds.fog_n), vfog if vfog is not None else d,
         clip if clip is not None else d, *texture_args(ds),
         tiles if tiles is not None else d, np.int32(_tile_grid(ds)[0]), ds.get("mat_ranges"),
         rgba, color, np.int32(store_float),
         np.int32(npix), np.int32(ds.width), np.int32(ds.height), _rt(ds))
    return (image, rgba), color
