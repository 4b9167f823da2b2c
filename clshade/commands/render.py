"""`clshade render` and the frame loop it shares with `clshade record`.

One process renders one image, or a range of time codes with the programs compiled once. A
stage without a camera is framed at the range's first frame and the camera kept still after
(usdview frames once). Every output name is checked before anything renders: a folder that
cannot be written, a name without a frame placeholder for a range, two frames on one name.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import SceneError
from ..output import check_output, write_atomic
from ..scene import SceneBuffers
from . import frames as names
from .options import Options, load_scene
from .outputs import aov_paths, check_bits, needs_float, write_frame


def timings_dict(scene: SceneBuffers, frame, renderer, load_s: float) -> dict:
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


@dataclass
class Job:
    """What a render or record command asks for."""
    scene: str
    options: Options
    output: str                       # a name, or a pattern with a frame placeholder
    frames: str | None = None         # a FrameSpec, or None: one image at options.time
    bits: int | None = None
    aovs: tuple = ()
    transform: object = None          # linear RGB -> display RGB (OpenColorIO), else the scene's
    precision: str = "single"
    specialize: bool = True
    repeat: int = 1
    device: str | None = None
    timings: str | None = None
    quiet: bool = False


def frame_list(job: Job) -> list:
    """[(time, output name)] of every frame, checked before anything renders."""
    if job.frames is None:
        if names.has_pattern(job.output):
            raise SceneError(job.output, "", "", "has a frame placeholder (#) but no --frames range was given")
        return [(job.options.time, job.output)]
    from ..usd.frames import frame_spec
    try:
        times, precision = frame_spec(job.frames)
        return list(zip(times, names.check_names(job.output, times, precision)))
    except ValueError as e:
        raise SceneError(job.output if "output name" in str(e) or "placeholder" in str(e) else job.scene,
                         "", "", f"--frames {job.frames}: {e}") from None


def check_outputs(job: Job, frames: list) -> None:
    check_bits(job.output, job.bits)
    for _, name in frames[:1]:
        check_output(name)
        for extra in aov_paths(name, job.aovs):
            check_output(extra, image=extra.endswith(".exr"))
    if job.timings:
        check_output(job.timings, image=False)


def run(job: Job) -> int:
    """Render every frame of the job; returns the exit status."""
    frames = frame_list(job)
    check_outputs(job, frames)
    renderer, records, said, framed = None, [], set(), None
    bar = _progress(len(frames), job.quiet)
    for t, out in frames:
        t0 = time.perf_counter()
        options = dataclasses.replace(job.options, time=t) if job.frames is not None else job.options
        scene = load_scene(job.scene, options) if framed is None else _load_framed(job.scene, options, framed)
        load_s = time.perf_counter() - t0
        if job.frames is not None and framed is None and scene.camera.path.startswith("<"):
            framed = scene.camera                     # a stage without a camera: framed once, kept still
        for w in scene.warnings:
            if w not in said:                          # once per kind, over all the frames
                said.add(w)
                _say(bar, f"clshade: warning: {w}")
        if renderer is None:
            from ..opencl.renderer import Renderer
            renderer = Renderer(job.device)
        wants_float = needs_float(out, job.bits, job.aovs) or job.transform is not None
        frame = renderer.render(scene, precision=job.precision, specialize=job.specialize, repeat=job.repeat,
                                read_back=wants_float, aovs=bool(job.aovs))
        write_frame(out, frame, scene, bits=job.bits, aovs=job.aovs, transform=job.transform)
        records.append({**timings_dict(scene, frame, renderer, load_s), "output": out, "time": t})
        if bar is not None:
            bar.update(1)
        elif not job.quiet:
            _say(None, _summary(out, scene, frame, renderer, load_s))
    if bar is not None:
        bar.close()
    if job.timings:
        info = records if job.frames is not None else records[0]
        write_atomic(job.timings, lambda tmp: Path(tmp).write_text(json.dumps(info, indent=2)))
    return 0


def _load_framed(path: str, options: Options, camera) -> SceneBuffers:
    """A later frame of a range, seen from the camera that framed the first."""
    from .options import apply_overrides
    from .. import usd
    return apply_overrides(usd.load(path, **options.load_kwargs(), framed=camera), options)


def _summary(out, scene, frame, renderer, load_s) -> str:
    return (f"{out}: {scene.settings.width}x{scene.settings.height}, {scene.num_triangles} triangles, "
            f"{scene.num_lights} lights; frame {frame.frame_s * 1e3:.1f} ms (median {frame.frame_median_s * 1e3:.1f}), "
            f"compile {frame.compile_s:.2f} s, load {load_s:.2f} s on {renderer.device_info.platform} / "
            f"{renderer.device_info.name}, vector width {frame.stats['vector_width']}")


def _progress(n: int, quiet: bool):
    """A bar over a range's frames (done/total, ETA) where standard error is a terminal."""
    if quiet or n < 2 or not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=n, desc="clshade", unit="frame", file=sys.stderr)


def _say(bar, text: str) -> None:
    if bar is not None:
        bar.write(text, file=sys.stderr)
    else:
        print(text, file=sys.stderr if text.startswith("clshade:") else sys.stdout)


def add_parser(sub, add_scene_options, add_device_option):
    r = sub.add_parser("render", help="render a scene to an image (the lecture's conventions)")
    add_scene_options(r)
    r.add_argument("output_name", nargs="?", metavar="OUT", help="output image (or -o)")
    r.add_argument("-o", "--output", help="output image: .png .jpg .tif .bmp .ppm .exr; with --frames, a frame "
                                          "placeholder ### or ###.### marks the frame number")
    r.add_argument("--frames", "-f", metavar="FRAMESPEC", help="time codes as usdrecord takes them: 3, 101:110, "
                                                               "101:110x2, 110:101, 1:2,5:6 (and A:B:STEP)")
    r.add_argument("--bits", type=int, choices=(8, 16, 32), help="bits a channel: 16 for 16-bit PNG or TIFF; "
                                                                 ".exr: 16 = half (default) or 32 = float")
    r.add_argument("--aov", metavar="depth,normal,primId", help="also write these per-pixel values (EXR channels, "
                                                                 "or .exr files beside the image)")
    r.add_argument("--precision", choices=("single", "double"), default="single")
    add_device_option(r)
    r.add_argument("--repeat", type=int, default=1, help="render N frames, report the best and median")
    r.add_argument("--timings", help="write timings and features as JSON")
    r.add_argument("--no-specialize", action="store_true", help="one generic kernel with runtime parameters")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing but warnings and errors")
    r.set_defaults(func=cmd_render)
    return r


def cmd_render(args) -> int:
    from .outputs import parse_aovs
    output = args.output or args.output_name
    if args.output and args.output_name:
        raise SceneError(args.output_name, "", "", "two output names given (OUT and -o)")
    if not output:
        raise SceneError(args.scene, "", "", "no output name: clshade render SCENE OUT.png (or -o OUT.png)")
    if args.repeat < 1:
        raise SceneError(args.scene, "", "", f"--repeat must be at least 1, got {args.repeat}")
    try:
        aovs = parse_aovs(args.aov or "")
    except ValueError as e:
        raise SceneError(output, "", "", f"--aov: {e}") from None
    job = Job(scene=args.scene, options=Options.from_args(args), output=output, frames=args.frames, bits=args.bits,
              aovs=aovs, precision=args.precision, specialize=not args.no_specialize, repeat=args.repeat,
              device=args.device, timings=args.timings, quiet=args.quiet)
    return run(job)
