"""The frame's per-sample planes, and the stages of anti-aliasing and blended transparency
(docs/spec.md §8).

With N coverage samples a pixel has N visibility words, one plane of the image each: plane s
is rasterized with the triangles moved by minus sample s's offset (setup.cl), so it holds
what lies under that sample. With one sample there is one plane, the frame's words as ever.
The rasterizing stages see one plane at a time (an OpenCL sub-buffer); the shading stages take
the whole buffer and the plane's size.

Translucent triangles (opacity < 1) are left out of the opaque planes and peeled front to back
above them: layer k at a sample is the nearest translucent word behind layer k - 1 and in front
of the opaque word (the layer's plane starts as the opaque words, and its floor is the layer
before), and blend_layer composites it under the layers before it into ``accum``:
C += T a c, T *= 1 - a. The shading stage then adds T times the opaque surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyopencl as cl

from ..errors import SceneError
from ..scene import limits
from ..scene.buffers import MAX_LAYERS
from .stages import LOCAL_1D, StageContext, _lanes, _or_dummy, _real_size, clear_words



@dataclass(frozen=True)
class Planes:
    """A buffer (named ``name`` among the frame buffers) of ``count`` planes of ``plane`` 64-bit
    words."""
    buffer: cl.Buffer
    name: str
    plane: int
    count: int

    def view(self, ctx: StageContext, s: int) -> cl.Buffer:
        """Plane s on its own (a sub-buffer; the buffer itself where there is one plane), for
        the stages that take one plane at a time (cutout.cl)."""
        if self.count == 1:
            return self.buffer
        return ctx.buffers.view(self.name, self.buffer, 8 * self.plane * s, 8 * self.plane)


BASE_PIXEL_BYTES = 40     # what one sample's frame takes a pixel (visibility, colours, image, tiles)


def frame_bytes(fs, width: int, height: int) -> int:
    """About what a frame's buffers take on the device: the one-sample frame, and per further
    sample a visibility word (and a floor where it peels); with blending, per sample two
    layers' words, their floor and the accumulator."""
    real = 8 if fs.double else 4
    per_sample = 8 + (8 if fs.cutouts or fs.blend else 0) + (16 + 4 * real if fs.blend else 0)
    return width * height * (BASE_PIXEL_BYTES + per_sample * fs.samples)


def check_frame_memory(fs, scene, device) -> None:
    """SceneError where the frame's buffers would pass the memory budget (scene/limits.py) or
    the device's memory: the sample count or the resolution is too large to render."""
    s = scene.settings
    need = frame_bytes(fs, s.width, s.height)
    room = min(limits.budget_bytes(), int(device.global_mem_size))
    if need > room:
        raise SceneError(scene.source, "", "", f"{s.width}x{s.height} with {fs.samples} sample(s) a pixel"
                         + (" and blended layers" if fs.blend else "") + f": the frame needs about "
                         f"{need / limits.GIB:.3g} GiB, more than the {room / limits.GIB:.3g} GiB this process and "
                         "device can use (fewer --samples, a smaller --resolution, or CLSHADE_MEMORY_GB)")


def plane_words(ctx: StageContext) -> int:
    """Words per plane: the image's pixels, rounded up so that every plane's start meets the
    device's sub-buffer alignment (one plane: the pixels exactly)."""
    npix = ctx.scene.npix
    if ctx.scene.fs.samples == 1:
        return npix
    align = max(16, int(ctx.queue.device.mem_base_addr_align) // 64)      # bits -> 64-bit words
    return -(-npix // align) * align


def planes(ctx: StageContext, name: str, value: int | None = None) -> Planes:
    """``fs.samples`` planes named ``name``, every word ``value`` (None: as they are, for a
    stage that writes them whole)."""
    n, plane = ctx.scene.fs.samples, plane_words(ctx)
    buf = ctx.buffers.get(name, 8 * plane * n)
    if value is not None:
        clear_words(ctx, buf, plane * n, value)
    return Planes(buf, name, plane, n)


def copy_planes(ctx: StageContext, src: Planes, dst: Planes) -> None:
    cl.enqueue_copy(ctx.queue, dst.buffer, src.buffer, byte_count=8 * src.plane * src.count)


def layer_accumulator(ctx: StageContext) -> cl.Buffer:
    """Per sample (premultiplied colour 0, transmittance 1): nothing in front yet."""
    fs, plane = ctx.scene.fs, plane_words(ctx)
    real = np.float64 if fs.double else np.float32
    buf = ctx.buffers.get("accum", 4 * _real_size(fs) * plane * fs.samples)
    cl.enqueue_fill_buffer(ctx.queue, buf, np.array([0, 0, 0, 1], real), 0, 4 * _real_size(fs) * plane * fs.samples)
    return buf


def blend_layer(ctx: StageContext, vis: Planes, layer: Planes, accum: cl.Buffer, vcolor, fcolor, table, vfog,
                clip) -> int:
    """Composite the translucent layer ``layer`` under what ``accum`` holds (shade.cl
    blend_layer); returns how many samples had a surface in it (0: the peeling is done)."""
    n = ctx.buffers.get("n_layer", 4)
    cl.enqueue_fill_buffer(ctx.queue, n, np.int32(0), 0, 4)
    ds = ctx.scene
    ctx.run("shade", "blend_layer", _lanes(ds.npix, ds.lanes), (LOCAL_1D,), vis=vis.buffer, layer=layer.buffer,
            accum=accum, n_layer=n, vcolor=_or_dummy(ctx, vcolor), fcolor=_or_dummy(ctx, fcolor),
            fog_table=_or_dummy(ctx, table), vfog=_or_dummy(ctx, vfog), clip=_or_dummy(ctx, clip),
            tile_lights=ds.args["dummy"], plane=np.int32(vis.plane))
    count = np.zeros(1, np.int32)
    cl.enqueue_copy(ctx.queue, count, n)
    return int(count[0])
