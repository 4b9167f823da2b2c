"""Textures as the kernels read them (docs/spec.md §7): images with their mip chains, and the
bindings that say how a material's input reads one.

    tb = TextureBuilder()
    image = tb.image(key, rgba8, decode=True)         # (H, W, 4) uint8, first row = top
    b = tb.binding(image, channel=Channel.RGB, wrap=(Wrap.REPEAT, Wrap.REPEAT),
                   scale=(1, 1, 1), bias=(0, 0, 0))   # value = scale * texel + bias
    textures = tb.build(mat_slots)                    # Textures, one frozen record of arrays

Storage: 8 bits per channel, RGBA, every level of every image in one array. A 4096^2 image
with its mip chain is 22 MB (float32 would be 90 MB, and the published assets here carry
fifty 2048^2 images). The level-0 texels are the file's own 8-bit values, exactly; sRGB
images are decoded per texel when sampled (as OpenGL's SRGB8_ALPHA8), and their mip levels
are averaged in linear light and encoded again. 16-bit images are rounded to 8 bits.

Texel rows are stored bottom first, so that texel row j spans t in [j/h, (j+1)/h] (USD's
st = (0, 0) is the image's lower-left corner).

The enums mirror clshade/opencl/cl/defs.h (tests/opencl/test_defs_mirror.py checks them).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class TextureFilter(enum.IntEnum):
    NEAREST = 1
    BILINEAR = 2
    TRILINEAR = 3


class Wrap(enum.IntEnum):
    REPEAT = 0
    MIRROR = 1
    CLAMP = 2
    BLACK = 3


class Channel(enum.IntEnum):
    R = 0
    G = 1
    B = 2
    A = 3
    RGB = 4


class TextureSlot(enum.IntEnum):
    """What a binding replaces: the lecture's material quantity (defs.h SLOT_*)."""
    DIFFUSE = 0          # m_diff and m_amb
    EMISSIVE = 1         # m_emi
    SPECULAR = 2         # m_spec
    SHININESS = 3        # m_shi
    OPACITY = 4          # below the binding's threshold: a cutout (not drawn)


NUM_SLOTS = len(TextureSlot)


class BindingRecord:
    """One binding, in reals (defs.h BIND_*): value = SCALE * texel + BIAS, with texel the
    filtered, decoded texel's RGB (or one channel, replicated) at the transformed st."""
    LEVEL0 = 0           # index of the image's level 0 in Textures.levels
    LEVELS = 1           # its number of levels
    CHANNEL = 2          # Channel
    WRAP_S = 3           # Wrap
    WRAP_T = 4
    DECODE = 5           # 1: the image's RGB is sRGB-encoded
    XFORM = 6            # 6: s' = x0 s + x1 t + x2, t' = x3 s + x4 t + x5 (UsdTransform2d)
    SCALE = 12           # 3
    BIAS = 15            # 3
    THRESHOLD = 18       # the opacity slot's opacityThreshold
    STRIDE = 20


@dataclass(frozen=True)
class Textures:
    texels: np.ndarray     # (N, 4) uint8 RGBA: every level of every image, rows bottom first
    levels: np.ndarray     # (K, 4) int32: first texel, width, height, 0
    bindings: np.ndarray   # (B, BindingRecord.STRIDE) float64
    mat_slots: np.ndarray  # (M, NUM_SLOTS) int32: binding of each material's slot, -1 = its constant
    names: tuple = ()      # per binding: what it reads, for messages

    @property
    def num_bindings(self) -> int:
        return len(self.bindings)

    def slots_used(self, materials) -> frozenset:
        """The slots that a texture feeds among ``materials`` (indices)."""
        if not len(self.mat_slots) or not len(materials):
            return frozenset()
        used = self.mat_slots[np.asarray(materials, np.int64)] >= 0
        return frozenset(TextureSlot(s) for s in np.nonzero(used.any(axis=0))[0])

    def blended_materials(self) -> np.ndarray:
        """(M,) bool: the materials whose opacity a texture feeds without a threshold: blended
        with the texture's value (docs/spec.md §8), where a threshold makes a cut-out."""
        if not len(self.mat_slots):
            return np.zeros(0, bool)
        b = self.mat_slots[:, TextureSlot.OPACITY]
        threshold = self.bindings[np.maximum(b, 0), BindingRecord.THRESHOLD] if len(self.bindings) else np.zeros(len(b))
        return (b >= 0) & (threshold <= 0)

    @property
    def nbytes(self) -> int:
        return int(self.texels.nbytes + self.levels.nbytes + self.bindings.nbytes)


def no_textures(num_materials: int) -> Textures:
    return Textures(np.zeros((0, 4), np.uint8), np.zeros((0, 4), np.int32),
                    np.zeros((0, BindingRecord.STRIDE)), np.full((num_materials, NUM_SLOTS), -1, np.int32))


# ------------------------------------------------------------------------------------------------
# Colour and the mip chain
# ------------------------------------------------------------------------------------------------

def srgb_decode(c):
    """sRGB's transfer function, encoded [0, 1] -> linear."""
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def srgb_encode(c):
    """sRGB's transfer function, linear [0, 1] (clamped to it) -> encoded, in c's precision."""
    c = np.clip(np.asarray(c, np.result_type(c, np.float32)), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def decode_lut() -> np.ndarray:
    """(512,) the value of each 8-bit code: raw (code / 255), then sRGB-decoded."""
    codes = np.arange(256) / 255.0
    return np.concatenate([codes, srgb_decode(codes)])


def _halve(a: np.ndarray, axis: int) -> np.ndarray:
    """Half the size along ``axis`` by a 2-box filter; an odd size rounds down and its last
    row (column) is folded into the last output, which then averages three."""
    n = a.shape[axis]
    if n == 1:
        return a
    a = np.moveaxis(a, axis, 0)
    m = n // 2
    out = (a[0:2 * m:2] + a[1:2 * m:2]) / 2
    if n % 2:
        out[-1] = (a[2 * m - 2] + a[2 * m - 1] + a[2 * m]) / 3
    return np.moveaxis(out, 0, axis)


def mip_chain(rgba8: np.ndarray, decode: bool) -> list:
    """Levels 0.. of an (H, W, 4) uint8 image (rows bottom first), each half the size of the one
    before down to 1 x 1, averaged in linear light where ``decode``; uint8 each."""
    levels = [np.ascontiguousarray(rgba8, np.uint8)]
    lut = decode_lut().astype(np.float32)                  # each code's value (float32 suffices
    raw = lut[:256]                                        # for 8-bit levels)
    lin = np.take(lut[256:] if decode else raw, levels[0])   # uint8 codes index it, the whole image
    lin[..., 3] = np.take(raw, levels[0][..., 3])            # in one pass (half the time of [..., :3])
    while lin.shape[0] > 1 or lin.shape[1] > 1:
        lin = _halve(_halve(lin, 0), 1)
        enc = lin.copy()
        if decode:
            enc[..., :3] = srgb_encode(enc[..., :3])       # in float32
        levels.append(np.rint(np.clip(enc, 0, 1) * 255).astype(np.uint8))
    return levels


def level_count(width: int, height: int) -> int:
    return 1 + int(np.floor(np.log2(max(width, height, 1))))


# ------------------------------------------------------------------------------------------------
# Building
# ------------------------------------------------------------------------------------------------

def transform_matrix(transform) -> np.ndarray:
    """UsdTransform2d (scale, rotation in degrees, translation), applied in that order, as the
    2x3 matrix of st' = A st + b; None = the identity."""
    if transform is None:
        return np.array([[1.0, 0, 0], [0, 1.0, 0]])
    (sx, sy), deg, (tx, ty) = transform
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c * sx, -s * sy, tx], [s * sx, c * sy, ty]])


class TextureBuilder:
    """Collects images (each once, whatever the number of bindings) and bindings."""

    def __init__(self):
        self.images: dict = {}               # key -> (first level index, level count)
        self.level_arrays: list = []
        self.rows: list = []
        self.names: list = []

    def image(self, key, rgba8: np.ndarray, decode: bool, chain: list | None = None) -> tuple:
        """The image's (first level, level count); ``rgba8`` rows top first, as files store them."""
        key = (key, bool(decode))
        if key not in self.images:
            levels = chain if chain is not None else mip_chain(rgba8[::-1], decode)
            self.images[key] = (len(self.level_arrays), len(levels))
            self.level_arrays.extend(levels)
        return self.images[key]

    def binding(self, image: tuple, *, channel: Channel, wrap: tuple, scale, bias, decode: bool,
                transform=None, threshold: float = 0.0, name: str = "") -> int:
        R = BindingRecord
        row = np.zeros(R.STRIDE)
        row[R.LEVEL0], row[R.LEVELS] = image
        row[R.CHANNEL], row[R.WRAP_S], row[R.WRAP_T] = int(channel), int(wrap[0]), int(wrap[1])
        row[R.DECODE] = 1.0 if decode else 0.0
        row[R.XFORM:R.XFORM + 6] = transform_matrix(transform).ravel()
        row[R.SCALE:R.SCALE + 3] = np.resize(np.asarray(scale, np.float64), 3)
        row[R.BIAS:R.BIAS + 3] = np.resize(np.asarray(bias, np.float64), 3)
        row[R.THRESHOLD] = threshold
        self.rows.append(row)
        self.names.append(name)
        return len(self.rows) - 1

    def build(self, mat_slots: np.ndarray) -> Textures:
        sizes = [lv.shape[1] * lv.shape[0] for lv in self.level_arrays]
        first = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64) if sizes else np.zeros(0, np.int64)
        if sizes and first[-1] + sizes[-1] >= 2 ** 31:
            raise ValueError("textures of more than 2^31 texels in all")
        levels = np.array([[f, lv.shape[1], lv.shape[0], 0] for f, lv in zip(first, self.level_arrays)],
                          np.int32).reshape(-1, 4)
        # each level copied once, into its place (a level 0 with its rows reversed is a view:
        # reshaped for a concatenate it was copied twice; 512 MiB of texels took 0.45 s)
        texels = np.empty((sum(sizes), 4), np.uint8)
        for f, n, lv in zip(first, sizes, self.level_arrays):
            texels[f:f + n].reshape(lv.shape)[...] = lv
        texels.flags.writeable = False          # the frames of a range share them on the device (upload.py)
        bindings = np.array(self.rows, np.float64).reshape(-1, BindingRecord.STRIDE)
        return Textures(texels, levels, bindings, np.asarray(mat_slots, np.int32).reshape(-1, NUM_SLOTS),
                        tuple(self.names))


def mean_slot_warnings(scene) -> tuple:
    """docs/spec.md §7: a textured specular colour, emission or roughness in Gouraud or flat
    shading takes its mean; one line per slot, with the count of materials and the first."""
    tex = scene.textures
    if tex is None or not tex.num_bindings or not scene.num_triangles:
        return ()
    per_vertex = scene.tri_shading != 2                               # ShadingMode.PHONG
    mats = np.unique(scene.tri_material[per_vertex])
    lines = []
    for slot, name in ((TextureSlot.SPECULAR, "specular colour"), (TextureSlot.EMISSIVE, "emission"),
                       (TextureSlot.SHININESS, "roughness")):
        hit = [int(m) for m in mats if tex.mat_slots[m, slot] >= 0]
        if hit:
            first = scene.material_names[hit[0]] if hit[0] < len(scene.material_names) else str(hit[0])
            lines.append(f"{len(hit)} materials use a textured {name} in gouraud or flat shading "
                         f"(its mean used), first {first}")
    return tuple(lines)
