"""OpenUSD's own imaging tests (../shared/storm_tests): each case's command line read from
CMakeLists.txt, its camera reproduced, its scene rendered by clshade at the baseline's size,
and its coverage (which pixels the scene covers) compared with Storm's baseline image by
intersection over union.

    for case in cases(): result = run(renderer, case)      # see test_storm.py

The test driver (testUsdImagingGLBasicDrawing.cpp, unitTestGLDrawing.cpp), as read here:
- without -camera: view = [rotate X by -90 on a Z-up stage] x translate(T), a 60 degree
  vertical field of view, near 1, far 100000; -frameAll sets T from the world bounds of the
  stage at the default time (purposes default and proxy), T = -centre - (0, 0, |size|) with Y
  and Z of the centre swapped on a Z-up stage (the driver's quirk); else -translate, else
  (0, -1000, -2500);
- a scene camera keeps its vertical aperture (window policy match-vertically);
- back faces are drawn unless -cullStyle says otherwise (its cull style is nothing);
- the clear colour is (1, 0.5, 0.1, 1) unless -clear; -times renders NAME_###.png per time,
  -complexities NAME_<c>.png per complexity.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
STORM = ROOT.parent / "shared" / "storm_tests"

# what clshade does not draw by design, and why a case that needs it is not counted
OUT_OF_SCOPE = {
    "curves": "BasisCurves (not drawn)",
    "points": "-shading points draws points, not surfaces",
    "framing": "data and display windows (CameraUtilFraming) not reproduced",
    "environment": "a dome light's texture fills the background: coverage cannot be read",
    "unreadable": "black texels on a black clear colour: coverage cannot be read",
}
# why the cases in scope that miss do (a substring of the case's name -> the reason)
KNOWN_MISSES = {
    "BasicDrawing_refined": "BasisCurves in the scene (not drawn) and subdivision refinement (-complexity 1.1)",
    "BasicDrawing_clipped": "BasisCurves (not drawn) and the driver's -clipPlane (not applied)",
    "BasicDrawing_id": "BasisCurves in the scene (not drawn)",
    "subdivTagsRefined": "subdivision refinement (-complexity 1.4): Storm draws the limit surface",
    "pi_varying": "instances covering under 0.5 % of the image (one ring of edge pixels decides the "
                  "IoU), and instancers of purpose render that Storm draws",
    "pi_pi_time": "instances covering 1.5 % of the image: a ring of edge pixels",
}


def known_miss(name: str) -> str:
    return next((why for key, why in KNOWN_MISSES.items() if key in name), "")


@dataclass
class Case:
    name: str                # the CTest name
    stage: Path
    baseline: Path
    flags: dict = field(default_factory=dict)     # -flag -> list of its arguments
    time: float | None = None
    complexity: float = 1.0

    @property
    def scope(self) -> str | None:
        """Why the case is out of scope (a key of OUT_OF_SCOPE), or None."""
        if "Curves" in self.name:
            return "curves"
        if "DomeLight" in self.name and "invis" not in self.name:
            return "environment"
        if "Mipmap" in self.name:
            return "unreadable"
        if self.flags.get("-shading", [""])[0] == "points":
            return "points"
        if "-dataWindow" in self.flags or "-displayWindow" in self.flags:
            return "framing"
        return None


# the purposes the test driver draws besides default (UsdImagingGLRenderParams' defaults)
DRIVER_PURPOSES = ("proxy",)

FLAG_ARITY = {"-stage": 1, "-write": 1, "-camera": 1, "-complexity": 1, "-shading": 1, "-cullStyle": 1,
              "-translate": 3, "-clear": 4, "-clipPlane": 4, "-dataWindow": 4, "-displayWindow": 4,
              "-windowPolicy": 1, "-pixelAspectRatio": 1, "-rendererAov": 1, "-renderer": 1,
              "-widgetSize": 2, "-guidesPurpose": 1, "-renderPurpose": 1, "-proxyPurpose": 1}
VARIADIC = ("-times", "-complexities")


def parse_flags(words: list) -> dict:
    flags, i = {}, 0
    while i < len(words):
        w = words[i]
        if w in VARIADIC:
            j = i + 1
            while j < len(words) and re.fullmatch(r"-?[\d.]+", words[j]):
                j += 1
            flags[w] = words[i + 1:j]
            i = j
        elif w.startswith("-"):
            n = FLAG_ARITY.get(w, 0)
            flags[w] = words[i + 1:i + 1 + n]
            i += 1 + n
        else:
            i += 1
    return flags


def cases() -> list:
    """Every case of testUsdImagingGLBasicDrawing whose folder is in the copy, one per frame."""
    text = (STORM / "CMakeLists.txt").read_text()
    out = []
    for name, body in re.findall(r"pxr_register_test\((\w+)\s+(.*?)\n\)", text, re.S):
        cmd = re.search(r'COMMAND\s+"([^"]*)"', body, re.S)
        env = re.search(r"TESTENV\s+(\w+)", body)
        if not cmd or not env or "testUsdImagingGLBasicDrawing " not in cmd.group(1) + " ":
            continue
        folder = STORM / "testenv" / env.group(1)
        if not folder.is_dir():
            continue
        flags = parse_flags(shlex.split(cmd.group(1))[1:])
        stage, write = folder / flags["-stage"][0], flags["-write"][0]
        stem = write[:-4] if write.endswith(".png") else write
        if "-times" in flags:
            for t in flags["-times"]:
                out.append(Case(f"{name}@{t}", stage, folder / "baseline" / f"{stem}_{int(float(t)):03d}.png",
                                flags, time=float(t)))
        elif "-complexities" in flags:
            for c in flags["-complexities"]:
                out.append(Case(f"{name}@{c}", stage, folder / "baseline" / f"{stem}_{float(c):g}.png",
                                flags, complexity=float(c)))
        else:
            c = float(flags.get("-complexity", ["1.0"])[0])
            out.append(Case(name, stage, folder / "baseline" / write, flags, complexity=c))
    return [c for c in out if c.baseline.is_file() and c.stage.is_file()]


def driver_camera(stage, case: Case, aspect: float):
    """The test driver's free camera as a clshade Camera."""
    from pxr import Gf, Usd, UsdGeom, UsdUtils

    from clshade.scene import Camera, perspective_matrix
    z_up = UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    if "-frameAll" in case.flags:
        quiet = UsdUtils.CoalescingDiagnosticDelegate()         # USD's warnings on bad extents
        cache = UsdGeom.BBoxCache(Usd.TimeCode.Default(), [UsdGeom.Tokens.default_, *DRIVER_PURPOSES], True)
        world = cache.ComputeWorldBound(stage.GetPseudoRoot()).ComputeAlignedRange()
        quiet.TakeUncoalescedDiagnostics()
        c, size = (world.GetMin() + world.GetMax()) / 2.0, world.GetSize().GetLength()
        T = (-c[0], -c[2], -c[1] - size) if z_up else (-c[0], -c[1], -c[2] - size)
    elif "-translate" in case.flags:
        T = tuple(float(x) for x in case.flags["-translate"])
    else:
        T = (0.0, -1000.0, -2500.0)
    view = Gf.Matrix4d().SetTranslate(Gf.Vec3d(*T))
    if z_up:
        view = Gf.Matrix4d().SetRotate(Gf.Rotation(Gf.Vec3d(1, 0, 0), -90.0)) * view
    V = np.array(view, np.float64)                  # row vectors: p_eye = p A + t
    A, t = V[:3, :3], V[3, :3]
    eye = -np.linalg.solve(A.T, t)
    return Camera(eye=eye, rotation=A.T.copy(), projection_matrix=perspective_matrix(60.0, aspect, 1.0, 100000.0),
                  near=1.0, far=100000.0, path="<Storm test driver camera>")


def baseline_coverage(case: Case) -> np.ndarray:
    """(H, W) bool: the pixels Storm's baseline covers. Its alpha where the clear colour's alpha
    is below 1; else every pixel that differs from the clear colour, except at an edge (a pixel
    beside one of the clear colour), where it must be at least half way from the clear colour
    to the object (the object's colour taken as the farthest of its 3x3 neighbours): Storm's
    edges are anti-aliased."""
    from PIL import Image
    img = np.asarray(Image.open(case.baseline).convert("RGBA"), np.float64) / 255.0
    clear = np.array([float(x) for x in case.flags.get("-clear", ["1", "0.5", "0.1", "1"])])
    if clear[3] < 1:
        return img[..., 3] >= 0.5
    diff = np.abs(img[..., :3] - clear[:3]).max(axis=2)
    differs = diff > 6 / 255
    near_max, edge = neighbourhood(diff, differs)
    return differs & (~edge | (diff >= 0.5 * near_max))


def neighbourhood(contrast: np.ndarray, differs: np.ndarray) -> tuple:
    """(the largest contrast of each pixel's 3x3 neighbourhood, whether a pixel lies beside one
    that does not differ): the half-way rule's two parts."""
    h, w = contrast.shape
    pad, pad_bg = np.pad(contrast, 1, mode="edge"), np.pad(~differs, 1, mode="edge")
    windows = [(dy, dx) for dy in range(3) for dx in range(3)]
    near_max = np.max([pad[dy:dy + h, dx:dx + w] for dy, dx in windows], axis=0)
    edge = np.any([pad_bg[dy:dy + h, dx:dx + w] for dy, dx in windows], axis=0)
    return near_max, edge


def iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.logical_or(a, b).sum()
    return 1.0 if union == 0 else float(np.logical_and(a, b).sum() / union)


# testUsdImagingGLBasicDrawing.cpp's lighting: with -lighting and without -sceneLights, one
# GlfSimpleLight of diffuse and specular (1, 1, 1) at (0, -0.5, 0.5, 0) (a directional light, world
# space), or at the camera with -camlight; Storm's preview surface divides a simple light's
# diffuse by pi, as clshade's UsdLux conversion does. Without -lighting Storm draws unlit colours:
# here the materials' own colours, as a global ambient of 1 with no light.
DRIVER_LIGHT_POSITION = (0.0, -0.5, 0.5)


STORM_FALLBACK_COLOR = 0.5      # UsdImaging's displayColor where a gprim has neither material nor colour


def storm_fallbacks(scene, lit: bool):
    """The gprims without a material as Storm draws them: their displayColor, else grey 0.5, lit
    by its fallback surface's simple lighting, which does not divide a light by pi as the preview
    surface does (so their diffuse colour is pi times larger here, where every light is /pi)."""
    import dataclasses
    names = scene.material_names
    fallback = np.array([n == "default" or n.startswith("displayColor") for n in names] + [False] * 0, bool)
    if not fallback.any():
        return scene
    diffuse, ambient = scene.mat_diffuse.copy(), scene.mat_ambient.copy()
    default = np.array([n == "default" for n in names])
    diffuse[default] = ambient[default] = STORM_FALLBACK_COLOR
    colors = scene.colors
    if lit:
        diffuse[fallback] *= np.float32(np.pi)
        colors = (colors * np.float32(np.pi)).astype(np.float32) if len(colors) else colors
    return dataclasses.replace(scene, mat_diffuse=diffuse, mat_ambient=ambient, colors=colors)


def driver_lights(case: Case, scene):
    """The scene lit as the driver lights it."""
    import dataclasses
    import math

    from clshade.scene import HEADLIGHT, Light, LightType
    scene = storm_fallbacks(scene, "-lighting" in case.flags)
    if "-lighting" not in case.flags:
        return scene.with_lights([]).with_settings(global_ambient=(1.0, 1.0, 1.0))
    if "-sceneLights" in case.flags:
        return scene
    scene = dataclasses.replace(scene, domes=()).with_settings(global_ambient=(0.0, 0.0, 0.0))   # no scene light
    c = (1 / math.pi,) * 3
    if "-camlight" in case.flags:
        light = Light(LightType.POINT, position=tuple(scene.camera.eye), diffuse=c, specular=c, path=HEADLIGHT)
    else:
        d = -np.asarray(DRIVER_LIGHT_POSITION) / np.linalg.norm(DRIVER_LIGHT_POSITION)
        light = Light(LightType.DIRECTIONAL, direction=tuple(d), diffuse=c, specular=c, path="<driver light>")
    return scene.with_lights([light])


def scene_of(case: Case, width: int, height: int):
    """The case's scene as clshade loads it, seen and lit as the driver sees and lights it."""
    from pxr import Usd

    from clshade import usd
    from clshade.scene import CullStyle, cull_style_from_name
    camera_path = case.flags.get("-camera", [None])[0]
    scene = usd.load(str(case.stage), time="default" if case.time is None else case.time,
                     camera=camera_path, resolution=(width, height), purposes=DRIVER_PURPOSES,
                     conform="vertical", camera_light="off")
    if camera_path is None:
        stage = Usd.Stage.Open(str(case.stage))
        scene = scene.with_camera(driver_camera(stage, case, width / height))
    scene = driver_lights(case, scene)
    style = case.flags.get("-cullStyle", [None])[0]
    return scene.with_cull_style(cull_style_from_name(style) if style else CullStyle.NOTHING)


def run(renderer, case: Case) -> dict:
    """Render the case; its IoU against the baseline's coverage, and each side's coverage."""
    from PIL import Image

    from clshade.scene import Display
    with Image.open(case.baseline) as im:
        width, height = im.size
        base = np.asarray(im.convert("RGB"), np.float64) / 255
    storm = baseline_coverage(case)
    # the driver corrects no colour; Storm multisamples its render buffers (hdx taskController.cpp)
    clear = tuple(float(x) for x in case.flags.get("-clear", ["1", "0.5", "0.1", "1"])[:3])
    # over the driver's clear colour, as translucent surfaces and edges blend with it in Storm's
    scene = scene_of(case, width, height).with_settings(display=Display.NONE, samples=STORM_SAMPLES,
                                                        background=clear)
    brightness = colour = specular = alpha = float("nan")
    if scene.num_triangles == 0:
        ours = np.zeros_like(storm)
    else:
        frame = renderer.render(scene, read_back=True)
        # coverage from the pixel centres (one sample: the half-way rule's reading of Storm's
        # edges is a threshold, which sampled coverage meets best at the centre), the colours
        # and the fractional coverage (alpha) from Storm's 4 samples
        ours = covered(renderer.render(scene.with_settings(samples=1)).image[..., 3])
        alpha = alpha_difference(case, frame.image[..., 3] / 255.0)
        both = interior(ours & storm)
        if both.any():        # where both cover (edges aside: Storm's are anti-aliased)
            mine = frame.image[..., :3][both].astype(np.float64)
            theirs = base[both] * 255
            brightness = float(mine.mean() / max(theirs.mean(), 1e-3))
            colour = float(np.abs(mine - theirs).mean())
            specular = specular_share(renderer, scene, frame, both, theirs)
    return {"case": case.name, "iou": iou(ours, storm), "ours": float(ours.mean()), "storm": float(storm.mean()),
            "brightness": brightness, "colour": colour, "specular": specular, "alpha": alpha, "scope": case.scope,
            "warnings": scene.warnings}


STORM_SAMPLES = 4               # hdx/taskController.cpp MSAA_SAMPLE_COUNT


def covered(alpha: np.ndarray) -> np.ndarray:
    """Our covered pixels, read by baseline_coverage's rule with the 8-bit alpha (coverage
    times opacity) as the contrast: a pixel of alpha above 6, and where it lies beside an
    uncovered one (an edge), above half the largest alpha of its 3x3 neighbourhood (by more than
    the rounding of a half). Opaque surfaces at one sample: the pixels whose centre they cover;
    a translucent surface as Storm's shows it (a textured opacity's soft cut too)."""
    a = np.asarray(alpha, np.int32)
    differs = a > 6
    near_max, edge = neighbourhood(a, differs)
    return differs & (~edge | (2 * a > near_max + 1))


def alpha_difference(case: Case, ours: np.ndarray) -> float:
    """Where the baseline keeps alpha (a clear colour of alpha below 1): the mean absolute
    difference of the covered fraction, in 8-bit steps, over the pixels either side covers only
    in part (the edges); NaN otherwise."""
    from PIL import Image
    clear = [float(x) for x in case.flags.get("-clear", ["1", "0.5", "0.1", "1"])]
    if clear[3] >= 1:
        return float("nan")
    theirs = np.asarray(Image.open(case.baseline).convert("RGBA"), np.float64)[..., 3] / 255.0
    part = ((theirs > 0) & (theirs < 1)) | ((ours > 0) & (ours < 1))
    return float(np.abs(ours - theirs)[part].mean() * 255) if part.any() else 0.0


def interior(mask: np.ndarray) -> np.ndarray:
    """The mask less its boundary pixels (a pixel whose 4 neighbours are all in it)."""
    m = np.pad(mask, 1)
    return mask & m[:-2, 1:-1] & m[2:, 1:-1] & m[1:-1, :-2] & m[1:-1, 2:]


def specular_share(renderer, scene, frame, both, theirs) -> float:
    """How much of the colour difference the specular term explains: the mean absolute
    difference left when both images lose their brightest tenth (Storm's GGX highlights are
    wider and softer than Blinn's; the highlights of either are what the tenth holds)."""
    mine = frame.image[..., :3][both].astype(np.float64)
    keep = (mine.max(axis=1) <= np.percentile(mine.max(axis=1), 90)) & (theirs.max(axis=1) <= np.percentile(theirs.max(axis=1), 90))
    if not keep.any():
        return float("nan")
    return float(np.abs(mine[keep] - theirs[keep]).mean())
