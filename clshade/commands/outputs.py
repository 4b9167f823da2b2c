"""A rendered frame written as files: 8-bit images, 16-bit PNG and TIFF, OpenEXR, and AOVs.

- 8 bits (PNG, JPEG, TIFF, BMP, PPM; the default): the kernels' image, the display transform
  applied, alpha = coverage (0 on the background) where the format has alpha.
- 16 bits (PNG, TIFF: ``bits=16``): the float colours with the display transform, alpha likewise.
- OpenEXR (``.exr``; half floats, or floats with ``bits=32``): the linear colours, alpha
  premultiplied as EXR expects (the background is 0 in every channel).
- AOVs (``aovs``: depth, normal, primId): channels of the EXR (``Z``; ``N.X N.Y N.Z``; ``primId``,
  float whatever ``bits`` says, so that ids stay exact), else EXR files beside the image
  (``out.depth.exr``, ...); beside either, ``out.primId.json`` names the prim of every id the
  image shows.

Every file goes through clshade.output.write_atomic: whole or not at all. OpenImageIO writes the
16-bit and float formats (the ``exr`` extra); Pillow the 8-bit ones.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import SceneError
from ..output import PNG_COMPRESSION, image_format, save_image, write_atomic
from ..scene import Display
from ..scene.textures import srgb_encode

AOVS = ("depth", "normal", "primId")
SIXTEEN_BITS = {".png", ".tif", ".tiff"}


def parse_aovs(value) -> tuple:
    names = value.replace(",", " ").split() if isinstance(value, str) else list(value)
    bad = [n for n in names if n not in AOVS]
    if bad:
        raise ValueError(f"{bad[0]!r} is not an AOV ({', '.join(AOVS)})")
    return tuple(dict.fromkeys(names))


def check_bits(path: str, bits: int | None) -> int:
    """The bits per channel that ``path`` is written with (8, 16 or 32; EXR: 16 = half)."""
    ext = Path(path).suffix.lower()
    if bits is None:
        return 16 if ext == ".exr" else 8
    if ext == ".exr" and bits not in (16, 32):
        raise SceneError(path, "", "", f"OpenEXR is written with 16 (half) or 32 (float) bits, not {bits}")
    if ext != ".exr" and bits == 16 and ext not in SIXTEEN_BITS:
        raise SceneError(path, "", "", f"16 bits a channel are written as .png or .tif, not {ext or 'no extension'}")
    if ext != ".exr" and bits not in (8, 16):
        raise SceneError(path, "", "", f"{bits} bits a channel: only OpenEXR holds floats (.exr)")
    if (ext == ".exr" or bits == 16) and not have_openimageio():
        raise SceneError(path, "", "", "OpenEXR and 16-bit images need OpenImageIO: pip install 'clshade[exr]'")
    return bits


def have_openimageio() -> bool:
    import importlib.util
    return importlib.util.find_spec("OpenImageIO") is not None


def needs_float(path: str, bits: int | None, aovs=()) -> bool:
    """Whether writing ``path`` needs the float colours read back (and aovs their stage)."""
    return Path(path).suffix.lower() == ".exr" or bits == 16 or bool(aovs)


def aov_paths(path: str, aovs) -> list:
    """The files that writing ``path`` with ``aovs`` makes beside it."""
    p = Path(path)
    out = [] if p.suffix.lower() == ".exr" else [str(p.with_name(f"{p.stem}.{a}.exr")) for a in aovs]
    return out + ([str(p.with_name(f"{p.stem}.primId.json"))] if "primId" in aovs else [])


def write_frame(path: str, frame, scene, *, bits: int | None = None, aovs=(), display: Display | None = None,
                transform=None, png_compression: int = PNG_COMPRESSION) -> list:
    """Write ``frame`` (clshade.opencl.Frame, with its float colours and AOVs read back where
    ``needs_float``); ``transform``: a function from linear RGB to display RGB in place of the
    scene's display transform (OpenColorIO). Returns the files written."""
    bits = check_bits(path, bits)
    ext = Path(path).suffix.lower()
    display = scene.settings.display if display is None else display
    written = [path]
    if ext == ".exr":
        _write_exr(path, frame, scene.settings.background, bits, aovs)
    elif bits == 16:
        rgb = _display(frame.color[..., :3], display, transform)
        rgba = np.concatenate([rgb, frame.color[..., 3:4]], axis=2)
        _write_oiio(path, np.round(np.clip(rgba, 0, 1) * 65535).astype(np.uint16), "uint16", ("R", "G", "B", "A"))
    elif transform is not None:
        rgb = np.round(np.clip(transform(frame.color[..., :3].astype(np.float32)), 0, 1) * 255)
        save_image(path, np.concatenate([rgb.astype(np.uint8), frame.image[..., 3:4]], axis=2), png_compression)
    else:
        save_image(path, frame.image, png_compression)
    if ext != ".exr":
        for name, target in zip(aovs, aov_paths(path, aovs)):
            _write_exr_channels(target, _aov_channels(frame, name), 32)
            written.append(target)
    if "primId" in aovs:
        target = str(Path(path).with_name(f"{Path(path).stem}.primId.json"))
        ids = sorted(int(i) for i in np.unique(frame.prim_id) if i >= 0)
        text = json.dumps({"scene": scene.source, "background": -1,
                           "prims": {str(i): scene.mesh_paths[i] if i < len(scene.mesh_paths) else "" for i in ids}},
                          indent=1)
        write_atomic(target, lambda tmp: Path(tmp).write_text(text))
        written.append(target)
    return written


def _display(rgb: np.ndarray, display: Display, transform) -> np.ndarray:
    if transform is not None:
        return transform(rgb.astype(np.float32))
    return srgb_encode(np.clip(rgb, 0, 1)) if display == Display.SRGB else rgb


def _aov_channels(frame, name: str) -> dict:
    if name == "depth":
        return {"Z": frame.depth}
    if name == "normal":
        return {"N.X": frame.normal[..., 0], "N.Y": frame.normal[..., 1], "N.Z": frame.normal[..., 2]}
    return {"primId": frame.prim_id.astype(np.float32)}


def _write_exr(path: str, frame, background, bits: int, aovs) -> None:
    alpha = frame.color[..., 3]
    # premultiplied: the kernels composite over the background colour, c = premultiplied +
    # (1 - alpha) background (docs/spec.md §8), so the background's share comes off
    channels = {c: frame.color[..., k] - (1 - alpha) * np.float32(background[k]) for k, c in enumerate("RGB")}
    channels["A"] = alpha
    for name in aovs:
        channels.update(_aov_channels(frame, name))
    _write_exr_channels(path, channels, bits)


def _write_exr_channels(path: str, channels: dict, bits: int) -> None:
    names = tuple(channels)
    data = np.ascontiguousarray(np.stack([np.asarray(channels[n], np.float32) for n in names], axis=2))
    # depth and ids stay float (half holds integers only to 2048); colours and normals as asked
    formats = tuple("float" if bits == 32 or n in ("Z", "primId") else "half" for n in names)
    _write_oiio(path, data, "half" if bits == 16 else "float", names, formats)


def _write_oiio(path: str, data: np.ndarray, fmt: str, names: tuple, formats: tuple | None = None) -> None:
    import OpenImageIO as oiio
    h, w, n = data.shape

    def write(tmp):
        spec = oiio.ImageSpec(w, h, n, fmt)
        spec.channelnames = names
        if formats is not None and len(set(formats)) > 1:
            spec.channelformats = tuple(oiio.TypeDesc(f) for f in formats)
        if not path.lower().endswith(".exr"):
            spec.attribute("oiio:UnassociatedAlpha", 1)      # our PNG/TIFF alpha is not premultiplied
        out = oiio.ImageOutput.create(tmp)
        if out is None or not out.open(tmp, spec) or not out.write_image(data) or not out.close():
            raise OSError(f"cannot write {path}: {oiio.geterror() or (out.geterror() if out else 'no writer')}")
    write_atomic(path, write)


def read_image(path: str) -> tuple:
    """(pixels as float32 (H, W, C), channel names): what a test reads an EXR or 16-bit file back with."""
    import OpenImageIO as oiio
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)
    inp = oiio.ImageInput.open(path, config)
    if inp is None:
        raise OSError(f"cannot read {path}: {oiio.geterror()}")
    try:
        spec = inp.spec()
        return np.asarray(inp.read_image("float"), np.float32), tuple(spec.channelnames)
    finally:
        inp.close()


__all__ = ["AOVS", "aov_paths", "check_bits", "image_format", "needs_float", "parse_aovs", "read_image",
           "write_frame"]


def timings_dict(scene, frame, renderer, load_s: float) -> dict:
    """The timing record of a frame (--timings, Frame.timings)."""
    s = scene.settings
    return {
        "scene": scene.source,
        "device": str(renderer.device_info),
        "frame_s": frame.frame_s, "frame_median_s": frame.frame_median_s,
        "frame_times_s": frame.frame_times, "compile_s": frame.compile_s,
        "load_s": load_s, "upload_s": frame.upload_s,
        "vector_width": frame.stats.get("vector_width"),
        "stages": frame.stages, "triangles": scene.num_triangles, "vertices": scene.num_vertices,
        "pixels": s.width * s.height, "resolution": [s.width, s.height], "lights": scene.num_lights,
        "features": frame.features.describe(), "stats": frame.stats,
    }
