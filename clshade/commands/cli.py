"""clshade's command line: argument parsing and exit codes only.

    clshade render SCENE -o OUT.png [options]
    clshade info SCENE
    clshade devices
    clshade fog-plot SCENE -o OUT.png
    clshade preview SCENE [--screenshot OUT.png] [--camera-from-preview OUT.usda]
    clshade check [-k NAME] [-o TABLE.md] [--json FILE]
    clshade report SCENE -o DIR

Exit status: 0 done, 2 bad input (one line naming file, prim and attribute), 1 other failure.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .options import _resolution, add_device_option, add_scene_options, load_scene
from ..errors import SceneError
from ..output import check_output, save_image, write_atomic
from ..scene import SceneBuffers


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


# ------------------------------------------------------------------------------------------------
# Commands
# ------------------------------------------------------------------------------------------------

def cmd_render(args) -> int:
    """One image, or with --frames one per time code: the renderer (and its compiled kernels)
    serves every frame; --timings gets one record, or a list of them."""
    import time
    from . import frames
    from ..opencl.renderer import Renderer
    times = [args.time]
    if args.frames is not None:
        try:
            times = frames.parse_frames(args.frames)
        except ValueError as e:
            raise SceneError(args.scene, "", "", f"--frames {e}") from None
        if not frames.has_pattern(args.output):
            raise SceneError(args.output, "", "", "--frames needs an output name with # for the frame number")
    check_output(args.output if args.frames is None else frames.frame_path(args.output, times[0]))
    if args.timings:
        check_output(args.timings, image=False)
    renderer, records, said = None, [], set()
    for t in times:
        args.time = t
        out = frames.frame_path(args.output, t) if args.frames is not None else args.output
        t0 = time.perf_counter()
        scene = load_scene(args)
        load_s = time.perf_counter() - t0
        for w in scene.warnings:
            if w not in said:                          # once per kind, over all the frames
                said.add(w)
                print(f"clshade: warning: {w}", file=sys.stderr)
        renderer = renderer or Renderer(args.device)
        frame = renderer.render(scene, precision=args.precision, specialize=not args.no_specialize,
                                repeat=args.repeat)
        save_image(out, frame.image)
        records.append({**timings_dict(scene, frame, renderer, load_s), "output": out,
                        "time": None if t is None else t})
        if not args.quiet:
            print(f"{out}: {scene.settings.width}x{scene.settings.height}, {scene.num_triangles} triangles, "
                  f"{scene.num_lights} lights; frame {frame.frame_s * 1e3:.1f} ms (median {frame.frame_median_s * 1e3:.1f}), "
                  f"compile {frame.compile_s:.2f} s, load {load_s:.2f} s on {renderer.device_info.platform} / "
                  f"{renderer.device_info.name}, vector width {frame.stats['vector_width']}")
    if args.timings:
        info = records if args.frames is not None else records[0]
        write_atomic(args.timings, lambda tmp: Path(tmp).write_text(json.dumps(info, indent=2)))
    return 0


def cmd_info(args) -> int:
    from ..opencl import probe
    from ..opencl.devices import choose_device
    from .info import describe_scene
    print(describe_scene(load_scene(args)))
    info, device = choose_device(args.device)
    widths = [f"{probe.lanes(device, info.index, False)} in single precision"]
    if info.fp64:
        widths.append(f"{probe.lanes(device, info.index, True)} in double")
    print(f"device     {info.index} {info.platform} / {info.name} (target {probe.target(device) or '-'}), "
          f"vector width {', '.join(widths)}")
    return 0


def cmd_devices(args) -> int:
    from ..opencl import probe
    from ..opencl.devices import all_devices, default_device
    from ..errors import DeviceError
    devices = all_devices()
    if not devices:
        print("clshade: no OpenCL device found (is pocl-binary-distribution installed?)", file=sys.stderr)
        return 1
    if not probe.known(devices):
        print("clshade: probing which vector widths each device runs (once per device) ...", file=sys.stderr)
    (default, _), why = default_device(devices)
    for info, d in devices:
        print(("* " if info.index == default.index else "  ") + str(info))
        print(f"      target  {probe.target(d) or '-'}")
        for double in (False, True):
            if double and not info.fp64:
                continue
            try:
                w = str(probe.lanes(d, info.index, double))
            except DeviceError as e:
                w = f"none ({e})"
            print(f"      width   {w} in {'double' if double else 'single'} precision")
    print(f"* default: {why}; --device P:D or CLSHADE_DEVICE picks another")
    return 0


def cmd_fog_plot(args) -> int:
    from .plots import fog_curves
    check_output(args.output)
    scene = load_scene(args)
    write_atomic(args.output, lambda tmp: fog_curves(scene, tmp))
    print(args.output)
    return 0


def cmd_preview(args) -> int:
    from .preview import Preview
    from ..opencl.renderer import Renderer
    if args.screenshot is not None:
        check_output(args.screenshot)
    elif not _has_display():
        print("clshade: preview needs a display (none found: $DISPLAY and $WAYLAND_DISPLAY are unset); "
              "use --screenshot OUT.png to render the preview off-screen", file=sys.stderr)
        return 1
    scene = load_scene(args)
    for w in scene.warnings:
        print(f"clshade: warning: {w}", file=sys.stderr)
    headless = args.screenshot is not None
    preview = Preview(scene, Renderer(args.device), off_screen=headless, window_size=args.window_size,
                      camera_out=args.camera_from_preview, overview=args.overview)
    if headless:
        preview.screenshot(args.screenshot)
        print(args.screenshot)
        if args.camera_from_preview:
            preview.save_camera()
        return 0
    from .preview import HELP
    print("clshade preview keys:\n" + HELP)
    preview.show()
    return 0


def _has_display() -> bool:
    import os
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or sys.platform in ("darwin", "win32")


def cmd_check(args) -> int:
    from tqdm import tqdm
    from . import check
    from ..opencl.renderer import Renderer
    for path in (args.output, args.json):
        if path:
            check_output(path, image=False)
    selected = check.selected_cases(args.select)
    if not selected:
        print(f"clshade: no check case matches {' or '.join(map(repr, args.select))}; the cases: "
              + ", ".join(c.name for c in check.cases()[:6]) + ", ...", file=sys.stderr)
        return 2
    renderer = Renderer(args.device)
    rows = []
    for case in tqdm(selected, desc="clshade check", unit="case", disable=args.quiet, file=sys.stderr):
        rows.append(check.run_case(renderer, case))
    text = (f"clshade check on {renderer.device_info.platform} / {renderer.device_info.name}: single precision "
            f"against the float64 reference, error in 8-bit steps before quantisation\n\n{check.table(rows)}\n")
    print(text)
    failed = [r["case"] for r in rows if not r["pass"]]
    print(f"{len(rows) - len(failed)} of {len(rows)} cases pass" + (f"; failed: {', '.join(failed)}" if failed else ""))
    if args.output:
        write_atomic(args.output, lambda tmp: Path(tmp).write_text(text))
    if args.json:
        write_atomic(args.json, lambda tmp: Path(tmp).write_text(json.dumps(rows, indent=2)))
    return 1 if failed else 0


def cmd_report(args) -> int:
    from tqdm import tqdm
    from . import report
    from ..opencl.renderer import Renderer
    scene = load_scene(args)
    for w in scene.warnings:
        print(f"clshade: warning: {w}", file=sys.stderr)
    renderer = Renderer(args.device)
    rings = report.SWEEP_RINGS if not args.quick else report.SWEEP_RINGS[:4]
    sweep = not args.no_sweep
    configs = report.configurations(scene, renderer.fp64)
    total = len(configs) + (2 * len(rings) if sweep else 0)
    with tqdm(total=total, desc="clshade report", unit="config", disable=args.quiet, file=sys.stderr) as bar:
        result = report.run(scene, renderer, configs=configs, sweep=sweep, sweep_rings=rings,
                            timing=report.QUICK if args.quick else report.Timing(), progress=lambda: bar.update(1))
    written = report.write(result, scene, args.output, renderer)
    front = report.pareto(result["rows"])
    if not args.quiet:
        print(f"{args.output}: {len(result['rows'])} configurations in {result['seconds']:.0f} s; Pareto front: "
              + "; ".join(f"{r['config']} ({r['frame_median_ms']:.1f} ms, RMS {r['error_rms']:.2f})" for r in front))
        print("wrote " + ", ".join(Path(p).name for p in written))
    return 0


class OneLineParser(argparse.ArgumentParser):
    """argparse, with a bad option answered in one line (and exit status 2), not the usage."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="clshade", description="The classic lighting model, exactly and fast, on OpenCL.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    r = sub.add_parser("render", help="render a scene to an image")
    add_scene_options(r)
    r.add_argument("-o", "--output", required=True, help="output image (.png); with --frames, # marks the frame number")
    r.add_argument("--frames", metavar="A:B[:STEP]", help="render the time codes A to B (inclusive) in one process, "
                                                          "as usdrecord: -o out_####.png")
    r.add_argument("--precision", choices=("single", "double"), default="single")
    add_device_option(r)
    r.add_argument("--repeat", type=int, default=1, help="render N frames, report the best and median")
    r.add_argument("--timings", help="write timings and features as JSON")
    r.add_argument("--no-specialize", action="store_true", help="one generic kernel with runtime parameters")
    r.add_argument("-q", "--quiet", action="store_true")
    r.set_defaults(func=cmd_render)

    i = sub.add_parser("info", help="what a scene holds and which features it needs")
    add_scene_options(i)
    add_device_option(i)
    i.set_defaults(func=cmd_info)

    d = sub.add_parser("devices", help="list OpenCL devices (* = default)")
    d.set_defaults(func=cmd_devices)

    f = sub.add_parser("fog-plot", help="plot the fog curves f(z) of a scene's fog settings")
    add_scene_options(f)
    f.add_argument("-o", "--output", required=True)
    f.set_defaults(func=cmd_fog_plot)

    k = sub.add_parser("check", help="stiff and extreme scenes against the float64 reference, beside the naive formulation")
    k.add_argument("-k", "--select", action="append", help="only cases whose name contains this (repeatable)")
    k.add_argument("-o", "--output", help="also write the table as Markdown")
    k.add_argument("--json", help="write the results as JSON")
    add_device_option(k)
    k.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    k.set_defaults(func=cmd_check)

    e = sub.add_parser("report", help="error against run time of every approximation, on one scene")
    add_scene_options(e)
    e.add_argument("-o", "--output", required=True, help="output folder (report.md, report.json, PNGs)")
    e.add_argument("--no-sweep", action="store_true", help="leave out the tessellation sweep")
    e.add_argument("--quick", action="store_true", help="fewer frames per configuration and a shorter sweep")
    add_device_option(e)
    e.add_argument("-q", "--quiet", action="store_true")
    e.set_defaults(func=cmd_report)

    from .preview import HELP
    v = sub.add_parser("preview", help="look at a scene, its lights and clshade's shading in a pyvista window",
                       epilog="keys:\n" + HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_options(v)
    v.add_argument("--screenshot", metavar="OUT.png", help="render the preview off-screen to OUT.png and exit")
    v.add_argument("--camera-from-preview", metavar="OUT.usda",
                   help="write the view (on exit, or key x) as a layer over the scene that 'clshade render' renders")
    v.add_argument("--overview", action="store_true",
                   help="start from above and behind the scene camera (key o) rather than at it (key c)")
    v.add_argument("--window-size", type=_resolution, help="window WxH (default: two panes of the scene's aspect)")
    add_device_option(v)
    v.set_defaults(func=cmd_preview)

    for command in sub.choices.values():
        command.add_argument("--verbose", action="store_true",
                             help="show the OpenCL compiler's warnings and build logs")
    return p


class Terminated(BaseException):
    """SIGTERM, raised where the process is, so that files being written are removed whole."""


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv=None) -> int:
    import os
    import signal
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.verbose:
        os.environ["CLSHADE_VERBOSE"] = "1"
        os.environ["PYOPENCL_COMPILER_OUTPUT"] = "1"
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("clshade: interrupted (files are written whole or not at all)", file=sys.stderr)
        return 130
    except Terminated:
        print("clshade: terminated (files are written whole or not at all)", file=sys.stderr)
        return 143
    except SceneError as e:
        print(f"clshade: {e}", file=sys.stderr)
        return 2
    except (RuntimeError, OSError) as e:
        print(f"clshade: {e}", file=sys.stderr)
        return 1
    except Exception as e:                       # noqa: BLE001
        from ..opencl.devices import OpenCLError
        if not isinstance(e, OpenCLError):
            raise
        print(f"clshade: OpenCL error: {str(e).strip().splitlines()[0]}; try another --device "
              "(see 'clshade devices')", file=sys.stderr)
        return 1
    finally:
        if previous is not None:                   # None: not set from Python, nothing to restore
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
