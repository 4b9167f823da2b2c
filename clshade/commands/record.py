"""`clshade record`: a drop-in for OpenUSD's usdrecord, with its arguments, syntax and defaults.

    clshade record [options] usdFilePath outputImagePath

What usdrecord does (usdrecord.py and usdAppUtils/frameRecorder.cpp), clshade does: the image's
width from ``-w`` (960) and its height from the camera's aspect; the camera by path or name;
``--frames`` FrameSpecs and the ``###``/``###.###`` placeholder rule; the camera light on even
where the stage has lights (``--disableCameraLight``), with a scene ambient of 0.01 and the
fallback material's specular 0.1 and shininess 32; the sRGB display transform by default
(``--colorCorrectionMode``); purposes ``proxy`` besides ``default``; the background cleared to
alpha 0; a stage without a camera framed as usdrecord frames it. docs/record.md has the table
of every usdrecord flag and how clshade takes it.
"""

from __future__ import annotations

import sys

import numpy as np

from ..errors import SceneError
from ..scene import Display, Material
from .options import OPTIONS, Options, _argparse_type, _camera, _purposes

COMPLEXITIES = {"low": 0, "medium": 1, "high": 2, "veryhigh": 3}      # Storm's refine levels
COLOR_CORRECTION = ("disabled", "sRGB", "openColorIO")
# usdrecord's fallback material (GlfSimpleMaterial in frameRecorder.cpp): a gprim without a
# material keeps its displayColor (else OpenGL's 0.2 / 0.8) with this specular and shininess
RECORD_FALLBACK = Material(ambient=(0.2, 0.2, 0.2), diffuse=(0.8, 0.8, 0.8), specular=(0.1, 0.1, 0.1),
                           shininess=32.0, name="usdrecord's fallback")


def add_parser(sub):
    r = sub.add_parser("record", help="render as usdrecord does (its arguments and defaults)",
                       description="A drop-in for OpenUSD's usdrecord: the same arguments, syntax and defaults.")
    r.add_argument("usdFilePath", help="USD file to record")
    r.add_argument("outputImagePath", help="output image; for a frame range exactly one placeholder ### or ###.###")
    r.add_argument("--mask", metavar="PRIMPATH[,PRIMPATH...]", help="limit the stage's population to these prims")
    r.add_argument("--purposes", default="proxy", metavar="PURPOSE[,PURPOSE...]",
                   help="purposes drawn besides default (default: proxy)")
    r.add_argument("--sessionLayer", metavar="SESSIONLAYER", help="open the stage with this session layer")
    r.add_argument("--disableGpu", action="store_true", help="accepted: clshade runs on the CPU (PoCL) already")
    r.add_argument("--disableCameraLight", action="store_true", help="no camera light")
    r.add_argument("--camera", "-cam", help="camera prim path or name (default: the first camera, else framed)")
    t = r.add_mutually_exclusive_group()
    t.add_argument("--defaultTime", "-d", action="store_true", help="USD's default time code")
    t.add_argument("--frames", "-f", metavar="FRAMESPEC[,FRAMESPEC...]",
                   help="time codes: 123, 101:105, 105:101, 101:109x2, 101:104x0.5, comma-separated")
    r.add_argument("--complexity", "-c", choices=tuple(COMPLEXITIES), default="low",
                   help="refinement level (clshade draws meshes as authored at every level)")
    r.add_argument("--colorCorrectionMode", "-color", choices=COLOR_CORRECTION, default="sRGB",
                   help="display transform (default: sRGB; openColorIO through $OCIO)")
    r.add_argument("--renderer", "-r", help="accepted; clshade renders with its own OpenCL kernels")
    r.add_argument("--imageWidth", "-w", type=int, default=960, help="image width; the height follows the "
                                                                    "camera's aspect (default: 960)")
    r.add_argument("--enableDomeLightVisibility", action="store_true", help="accepted: dome lights light the "
                                                                            "scene, the background stays clear")
    r.add_argument("--renderPassPrimPath", "-rp", help="the render pass whose render source gives the settings")
    r.add_argument("--renderSettingsPrimPath", "-rs", help="the RenderSettings prim to use")
    r.add_argument("--traceToFile", help="accepted, not written")
    r.add_argument("--traceFormat", choices=("chrome", "trace"), help="accepted")
    r.add_argument("--memstats", action="store_true", help="accepted")
    r.add_argument("--device", help="OpenCL device (clshade's own option)")
    r.add_argument("--samples", type=_argparse_type(next(o for o in OPTIONS if o.name == "samples")), default=4,
                   help="coverage samples per pixel, 1 | 4 | 8 | 16 (clshade's own option; default 4, as Storm's "
                        "multisampling)")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing but warnings and errors")
    from .render import add_farm_options
    add_farm_options(r)
    r.set_defaults(func=cmd_record)
    return r


def options_of(args) -> Options:
    """The usdrecord command line as clshade's options."""
    try:
        purposes = _purposes(args.purposes)
        camera = _camera(args.camera) if args.camera else None
    except ValueError as e:
        raise SceneError(args.usdFilePath, "", "", str(e)) from None
    mask = tuple(args.mask.replace(",", " ").split()) if args.mask else ()
    display = Display.SRGB if args.colorCorrectionMode == "sRGB" else Display.NONE
    return Options(camera=camera, time="default" if args.defaultTime else None, purposes=purposes,
                   display=display, camera_light="off" if args.disableCameraLight else "on",
                   image_width=max(args.imageWidth, 1), framing="usdrecord", fallback_material=RECORD_FALLBACK,
                   session_layer=args.sessionLayer, mask=mask,
                   render_settings=args.renderSettingsPrimPath or _pass_settings(args), samples=args.samples)


def _pass_settings(args) -> str | None:
    """--renderPassPrimPath: its render source's settings prim, as usdrecord resolves it."""
    if not args.renderPassPrimPath:
        return None
    from ..usd.reader import render_pass_settings
    return render_pass_settings(args.usdFilePath, args.renderPassPrimPath)


def cmd_record(args) -> int:
    from .animate import Job
    from .render import farm_fields, start
    if args.renderSettingsPrimPath and args.renderPassPrimPath:
        raise SceneError(args.usdFilePath, "", "", "give --renderSettingsPrimPath or --renderPassPrimPath, not both")
    notes = []
    if args.renderer:
        notes.append(f"--renderer {args.renderer}: clshade renders with its own OpenCL kernels")
    if args.complexity != "low":
        notes.append(f"--complexity {args.complexity} (Storm's refine level {COMPLEXITIES[args.complexity]}): "
                     "subdivision refinement is not applied, meshes are drawn as authored")
    for note in notes:
        if not args.quiet:
            print(f"clshade: note: {note}", file=sys.stderr)
    transform = ocio_transform() if args.colorCorrectionMode == "openColorIO" else None
    job = Job(scene=args.usdFilePath, options=options_of(args), output=args.outputImagePath, frames=args.frames,
              transform=transform, device=args.device, quiet=args.quiet, **farm_fields(args))
    return start(job, args)


def ocio_transform():
    """Linear RGB -> display RGB through OpenColorIO's current config ($OCIO, else its built-in
    default), its default display and view from the scene-linear role, as Storm's openColorIO
    color correction does; one clear line where the package is missing."""
    try:
        import PyOpenColorIO as ocio
    except ImportError:
        raise SceneError("", "", "", "--colorCorrectionMode openColorIO needs OpenColorIO: "
                                     "pip install 'clshade[ocio]'") from None
    import os
    try:
        config = ocio.GetCurrentConfig() if os.environ.get("OCIO") else ocio.Config.CreateFromBuiltinConfig(
            "ocio://default")
        display = config.getDefaultDisplay()
        transform = ocio.DisplayViewTransform(src=ocio.ROLE_SCENE_LINEAR, display=display,
                                              view=config.getDefaultView(display))
        cpu = config.getProcessor(transform).getDefaultCPUProcessor()
    except Exception as e:  # noqa: BLE001  (OpenColorIO raises its own Exception type)
        raise SceneError(os.environ.get("OCIO", ""), "", "", f"OpenColorIO: {str(e).splitlines()[0][:200]}") from None

    def apply(rgb):
        out = rgb.astype(np.float32, copy=True)
        cpu.applyRGB(out)
        return out
    return apply
