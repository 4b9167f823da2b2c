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

from .options import Options, _resolution, add_device_option, add_scene_options, load_scene
from .signals import SIGNAL_LINES, Terminated, _on_signal, command_starts, ended as signal_ended
from ..errors import SceneError
from ..output import check_output, save_image, write_atomic
from ..scene import SceneBuffers


# ------------------------------------------------------------------------------------------------
# Commands (render and record: render.py, record.py)
# ------------------------------------------------------------------------------------------------

def _scene(args):
    return load_scene(args.scene, Options.from_args(args))


def need(module: str, extra: str, what: str) -> None:
    """One clear line (exit status 1) where an optional part of clshade is not installed."""
    import importlib.util
    if importlib.util.find_spec(module) is None:
        raise RuntimeError(f"{what} needs {module}, which is not installed: pip install 'clshade[{extra}]'")


def cmd_info(args) -> int:
    from ..opencl import probe
    from ..opencl.devices import choose_device
    from .info import describe_scene
    import time
    t0 = time.perf_counter()
    scene = _scene(args)
    print(describe_scene(scene))
    if args.timings:
        print(f"loading    {time.perf_counter() - t0:.3f} s: "
              + ", ".join(f"{name} {seconds:.3f} s" for name, seconds in scene.load_seconds))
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
        try:                     # a node's warm-up: the generic builds too (--no-specialize, report)
            print(f"      width   {probe.lanes(d, info.index, False, generic=True)} for the generic builds")
        except DeviceError as e:
            print(f"      width   none for the generic builds ({e})")
    print(f"* default: {why}; --device P:D or CLSHADE_DEVICE picks another")
    return 0


def cmd_fog_plot(args) -> int:
    need("matplotlib", "report", "clshade fog-plot")
    from .plots import fog_curves
    check_output(args.output)
    scene = _scene(args)
    write_atomic(args.output, lambda tmp: fog_curves(scene, tmp))
    print(args.output)
    return 0


def cmd_preview(args) -> int:
    need("pyvista", "preview", "clshade preview")
    from .preview import Preview
    from ..opencl.renderer import Renderer
    if args.screenshot is not None:
        check_output(args.screenshot)
    elif not _has_display():
        print("clshade: preview needs a display (none found: $DISPLAY and $WAYLAND_DISPLAY are unset); "
              "use --screenshot OUT.png to render the preview off-screen", file=sys.stderr)
        return 1
    from .animate import distinct, refuse_inputs
    distinct(args.screenshot, args.camera_from_preview)
    scene = _scene(args)
    for out in (args.screenshot, args.camera_from_preview):
        if out:
            refuse_inputs(out, scene.inputs, args.scene)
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
    from .animate import distinct
    distinct(args.output, args.json)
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
    need("matplotlib", "report", "clshade report")
    from tqdm import tqdm
    from . import report
    from ..opencl.renderer import Renderer
    check_folder(args.output)
    scene = _scene(args)
    if scene.num_triangles == 0:
        raise SceneError(args.scene, "", "", "draws no triangles: there is nothing for a report to measure")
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


def check_folder(path: str) -> None:
    """Refuse (SceneError) an output folder that cannot be made or written, before any work."""
    import os
    if not path.strip():
        raise SceneError("-o", "", "", "the output folder's name is empty")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise SceneError(path, "", "", "exists and is not a folder (-o names the report's folder)")
    existing = next(a for a in [p, *p.absolute().parents] if a.exists())
    if not os.access(existing, os.W_OK | os.X_OK):
        raise SceneError(path, "", "", f"cannot be written ({existing} is not writable)")


class OneLineParser(argparse.ArgumentParser):
    """argparse, with a bad option answered in one line (and exit status 2), not the usage."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    import clshade
    p = OneLineParser(prog="clshade", description="The classic lighting model, exactly and fast, on OpenCL.")
    p.add_argument("--version", action="version", version=f"clshade {clshade.__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    from . import record, render
    render.add_parser(sub, add_scene_options, add_device_option)
    record.add_parser(sub)

    i = sub.add_parser("info", help="what a scene holds and which features it needs")
    add_scene_options(i)
    i.add_argument("--timings", action="store_true", help="also the loader's own costs, part by part")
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
        if not any("--quiet" in a.option_strings for a in command._actions):
            command.add_argument("-q", "--quiet", action="store_true", help="print nothing but warnings and errors")
    return p


def _values_that_start_with_a_dash(parser: argparse.ArgumentParser, argv: list) -> list:
    """``--device -1:-1`` and ``--exposure -1e30`` as ``--device=-1:-1``: argparse takes a value
    that starts with '-' (and is not a plain negative number) for an option, and says "expected
    one argument". A token after an option that takes one value is its value, unless it is
    itself one of clshade's options."""
    takes_one, options = set(), set()
    for p in [parser] + [a for act in parser._actions if isinstance(act, argparse._SubParsersAction)
                         for a in act.choices.values()]:
        for act in p._actions:
            options.update(act.option_strings)
            if act.nargs is None and act.option_strings and not isinstance(act, argparse._StoreConstAction):
                takes_one.update(act.option_strings)
    out, i = [], 0
    while i < len(argv):
        tok = str(argv[i])
        if tok in takes_one and i + 1 < len(argv) and str(argv[i + 1]).startswith("-") \
                and str(argv[i + 1]) not in options and str(argv[i + 1]) != "-":
            value = str(argv[i + 1])
            out.append(f"{tok}={value}" if tok.startswith("--") else tok + value)
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv=None) -> int:
    import os
    import signal
    for stream in (sys.stdout, sys.stderr):       # a path that the terminal's encoding lacks: \xe8, not a traceback
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    parser = build_parser()
    args = parser.parse_args(_values_that_start_with_a_dash(parser, sys.argv[1:] if argv is None else list(argv)))
    if args.verbose:
        os.environ["CLSHADE_VERBOSE"] = "1"
        os.environ["PYOPENCL_COMPILER_OUTPUT"] = "1"
    if args.quiet:
        os.environ["CLSHADE_QUIET"] = "1"             # the probe's first-use line too
    command_starts()
    signals = [getattr(signal, n) for n in SIGNAL_LINES if hasattr(signal, n)]
    previous = {sig: signal.signal(sig, _on_signal) for sig in signals}
    try:
        return args.func(args)
    except (KeyboardInterrupt, Terminated) as e:
        return signal_ended(e)
    except MemoryError:
        print("clshade: out of memory: the scene needs more than this machine has (see CLSHADE_MEMORY_GB "
              "in docs/cli.md)", file=sys.stderr)
        return 2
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
        for sig, handler in previous.items():
            # None: not set from Python, nothing to restore; after a signal they stay ignored
            # while the process ends (exit handlers run), so a second Ctrl-C cannot break them
            if handler is not None and signal.getsignal(sig) is not signal.SIG_IGN:
                signal.signal(sig, handler)


if __name__ == "__main__":
    sys.exit(main())
