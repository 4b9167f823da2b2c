"""`clshade render`: its command line.

The frames themselves, one or a range, in one process, as a farm's shard or on Dask, are
animate.py's. Every output name is checked before anything renders: a folder that cannot be
written, a name without a frame placeholder for a range, two frames on one name.
"""

from __future__ import annotations

from ..errors import SceneError
from ..output import PNG_COMPRESSION
from .options import Options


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
    r.add_argument("--aov", metavar="depth,normal,primId", action="append",
                   help="also write these per-pixel values (EXR channels, or .exr files beside the image); "
                        "repeatable: --aov depth --aov normal")
    r.add_argument("--precision", choices=("single", "double"), default="single")
    add_device_option(r)
    r.add_argument("--repeat", type=int, default=1, help="render N frames, report the best and median")
    r.add_argument("--timings", help="write timings and features as JSON")
    r.add_argument("--no-specialize", action="store_true", help="one generic kernel with runtime parameters")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing but warnings and errors")
    add_farm_options(r)
    r.set_defaults(func=cmd_render)
    return r


def add_farm_options(p):
    """The options of a range on a farm (animate.py), shared by render and record."""
    p.add_argument("--shard", metavar="I/N", help="render frames I, I+N, I+2N, ... of the range (0 <= I < N; "
                                                  "default: Slurm's SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT)")
    p.add_argument("--no-overwrite", action="store_true", help="skip frames whose file exists; claim the others "
                                                               "with an empty placeholder (many machines, one folder)")
    p.add_argument("--continue-on-error", action="store_true", help="render every frame that can be; exit 1 "
                                                                    "with a summary if some could not")
    p.add_argument("--png-compression", type=int, choices=range(10), default=PNG_COMPRESSION, metavar="0-9",
                   help=f"zlib level of PNG files (default {PNG_COMPRESSION}: fast)")
    p.add_argument("--scheduler", metavar="local|tcp://HOST:8786", help="render the range on a Dask cluster: "
                                                                         "a local one sized to the cores, or this one")


def farm_fields(args) -> dict:
    """The Job fields of add_farm_options' options."""
    from .animate import shard_of
    try:
        shard = shard_of(args.shard)
    except ValueError as e:
        raise SceneError("", "", "", f"--shard: {e}") from None
    return dict(shard=shard, no_overwrite=args.no_overwrite, continue_on_error=args.continue_on_error,
                png_compression=args.png_compression)


def start(job, args) -> int:
    """The job in this process, or on Dask with --scheduler."""
    if getattr(args, "scheduler", None):
        from .dask_frames import run_on_dask
        return run_on_dask(job, args.scheduler)
    from .animate import run
    return run(job)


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
        aovs = parse_aovs(",".join(args.aov or []))
    except ValueError as e:
        raise SceneError(output, "", "", f"--aov: {e}") from None
    from .animate import Job
    job = Job(scene=args.scene, options=Options.from_args(args), output=output, frames=args.frames, bits=args.bits,
              aovs=aovs, precision=args.precision, specialize=not args.no_specialize, repeat=args.repeat,
              device=args.device, timings=args.timings, quiet=args.quiet, **farm_fields(args))
    return start(job, args)
