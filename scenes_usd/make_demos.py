"""Writes the demo scenes of scenes_usd/ (run from the project root: python scenes_usd/make_demos.py).

Each scene shows one idea of the lecture; the .usda files are committed, this script is how
they were made (and how to change them).
"""

from __future__ import annotations

import sys
from pathlib import Path

import math

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade, Vt

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from clshade.scene.generate import grid, uv_sphere  # noqa: E402

HERE = Path(__file__).resolve().parent


def new_stage(path, resolution=(640, 480), **settings):
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    rs = stage.DefinePrim("/Render/Settings", "RenderSettings")
    rs.CreateAttribute("resolution", Sdf.ValueTypeNames.Int2).Set(Gf.Vec2i(*resolution))
    stage.SetMetadata("renderSettingsPrimPath", "/Render/Settings")
    for name, (typ, value) in settings.items():
        rs.CreateAttribute(f"clshade:{name}", typ).Set(value)
    return stage, rs


def camera(stage, rs, eye, target, focal=35.0, clipping=(0.1, 100.0)):
    cam = UsdGeom.Camera.Define(stage, "/Camera")
    m = Gf.Matrix4d().SetLookAt(Gf.Vec3d(*eye), Gf.Vec3d(*target), Gf.Vec3d(0, 1, 0)).GetInverse()
    cam.AddTransformOp().Set(m)
    cam.GetFocalLengthAttr().Set(focal)
    cam.GetHorizontalApertureAttr().Set(36.0)
    cam.GetVerticalApertureAttr().Set(24.0)
    cam.GetClippingRangeAttr().Set(Gf.Vec2f(*clipping))
    rs.CreateRelationship("camera").SetTargets([cam.GetPath()])
    return cam


def material(stage, path, diffuse, specular=(0.0, 0.0, 0.0), roughness=0.5, emissive=(0, 0, 0), shininess=None,
             opacity=None):
    mat = UsdShade.Material.Define(stage, path)
    sh = UsdShade.Shader.Define(stage, f"{path}/Surface")
    sh.CreateIdAttr("UsdPreviewSurface")
    sh.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*diffuse))
    sh.CreateInput("useSpecularWorkflow", Sdf.ValueTypeNames.Int).Set(1)
    sh.CreateInput("specularColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*specular))
    sh.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(roughness)
    sh.CreateInput("emissiveColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*emissive))
    if opacity is not None:                                  # below 1: blended (docs/spec.md §8)
        sh.CreateInput("opacity", Sdf.ValueTypeNames.Float).Set(opacity)
    mat.CreateSurfaceOutput().ConnectToSource(sh.ConnectableAPI(), "surface")
    if shininess is not None:
        mat.GetPrim().CreateAttribute("clshade:shininess", Sdf.ValueTypeNames.Float).Set(shininess)
    return mat


def mesh(stage, path, positions, triangles, normals=None, mat=None, shading=None, double_sided=False,
         translate=None, subdivision="none"):
    m = UsdGeom.Mesh.Define(stage, path)
    m.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(np.asarray(positions, np.float32)))
    m.GetFaceVertexCountsAttr().Set(Vt.IntArray([3] * len(triangles)))
    m.GetFaceVertexIndicesAttr().Set(Vt.IntArray(np.asarray(triangles).ravel().tolist()))
    m.GetSubdivisionSchemeAttr().Set(subdivision)
    if normals is not None:
        m.GetNormalsAttr().Set(Vt.Vec3fArray.FromNumpy(np.asarray(normals, np.float32)))
        m.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    m.GetDoubleSidedAttr().Set(double_sided)
    if translate is not None:
        m.AddTranslateOp().Set(Gf.Vec3d(*translate))
    if mat is not None:
        UsdShade.MaterialBindingAPI.Apply(m.GetPrim()).Bind(mat)
    if shading is not None:
        m.GetPrim().CreateAttribute("clshade:shading", Sdf.ValueTypeNames.Token).Set(shading)
    return m


def prototype(stage, name, positions, triangles, normals):
    """A mesh under a class prim: not drawn itself, referenced by `instance`. Its analytic normals
    are authored, so it is not a subdivision surface (which would define normals of its own)."""
    stage.CreateClassPrim("/Prototypes")
    return mesh(stage, f"/Prototypes/{name}", positions, triangles, normals, subdivision="none")


def instance(stage, path, proto, mat=None, shading=None, translate=(0, 0, 0), scale=1.0):
    prim = stage.DefinePrim(path)
    prim.GetReferences().AddInternalReference(proto.GetPath())
    x = UsdGeom.Xformable(prim)
    x.AddTranslateOp().Set(Gf.Vec3d(*translate))
    if scale != 1.0:
        x.AddScaleOp().Set(Gf.Vec3f(scale, scale, scale))
    if mat is not None:
        UsdShade.MaterialBindingAPI.Apply(prim).Bind(mat)
    if shading is not None:
        prim.CreateAttribute("clshade:shading", Sdf.ValueTypeNames.Token).Set(shading)
    return prim


def place(xform_api, translate=None, look_dir=None):
    """Translate a light and turn its -Z axis towards look_dir."""
    if look_dir is not None:
        d = Gf.Vec3d(*look_dir).GetNormalized()
        rot = Gf.Rotation(Gf.Vec3d(0, 0, -1), d)
        m = Gf.Matrix4d().SetRotate(rot)
        if translate is not None:
            m.SetTranslateOnly(Gf.Vec3d(*translate))
        xform_api.AddTransformOp().Set(m)
    elif translate is not None:
        xform_api.AddTranslateOp().Set(Gf.Vec3d(*translate))


def lecture_colours(light, color, intensity):
    """The lecture's light colour color * intensity, exactly (clshade:diffuse and :specular),
    and the same brightness in usdview and Storm (UsdLux intensity pi times as large: clshade
    and Storm divide a UsdLux light by pi, docs/spec.md §5)."""
    light.CreateColorAttr(Gf.Vec3f(*color))
    light.CreateIntensityAttr(intensity * math.pi)
    light.CreateNormalizeAttr(True)
    c = Gf.Vec3f(*(float(x) * intensity for x in color))
    for name in ("clshade:diffuse", "clshade:specular"):
        light.GetPrim().CreateAttribute(name, Sdf.ValueTypeNames.Color3f).Set(c)


def sphere_light(stage, path, pos, color, intensity=1.0, attenuation=None, ambient=None, radius=0.05):
    l = UsdLux.SphereLight.Define(stage, path)
    lecture_colours(l, color, intensity)
    l.CreateRadiusAttr(radius)
    place(l, translate=pos)
    if attenuation is not None:
        l.GetPrim().CreateAttribute("clshade:attenuation", Sdf.ValueTypeNames.Float3).Set(Gf.Vec3f(*attenuation))
    if ambient is not None:
        l.GetPrim().CreateAttribute("clshade:ambient", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*ambient))
    return l


def spot_light(stage, path, pos, target, color, cone, focus, intensity=1.0, attenuation=None):
    l = sphere_light(stage, path, None, color, intensity, attenuation)
    place(l, translate=pos, look_dir=np.subtract(target, pos))
    sh = UsdLux.ShapingAPI.Apply(l.GetPrim())
    sh.CreateShapingConeAngleAttr(cone)
    sh.CreateShapingFocusAttr(focus)
    return l


def distant_light(stage, path, direction, color, intensity=1.0, ambient=None):
    l = UsdLux.DistantLight.Define(stage, path)
    lecture_colours(l, color, intensity)
    place(l, look_dir=direction)
    if ambient is not None:
        l.GetPrim().CreateAttribute("clshade:ambient", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*ambient))
    return l


def three_shadings():
    stage, rs = new_stage(HERE / "three_shadings.usda", (900, 340),
                          globalAmbient=(Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.1, 0.1, 0.1)))
    camera(stage, rs, (0, 0.3, 7.0), (0, 0, 0), focal=45)
    mat = material(stage, "/Materials/Red", (0.7, 0.15, 0.1), specular=(0.8, 0.8, 0.8), shininess=60)
    ball = prototype(stage, "Ball", *uv_sphere(rings=10, segments=20))
    for x, mode in ((-2.3, "flat"), (0.0, "gouraud"), (2.3, "phong")):
        instance(stage, f"/World/{mode.capitalize()}", ball, mat, shading=mode, translate=(x, 0, 0))
    sphere_light(stage, "/Lights/Key", (3, 4, 5), (1, 1, 1), intensity=40)
    distant_light(stage, "/Lights/Fill", (1, -0.3, -1), (0.25, 0.25, 0.35))
    stage.GetRootLayer().Save()


def spotlight():
    stage, rs = new_stage(HERE / "spotlight.usda", (800, 400),
                          globalAmbient=(Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.05, 0.05, 0.05)))
    camera(stage, rs, (0, 3.2, 3.4), (0, 0, -0.2), focal=30)
    mat = material(stage, "/Materials/Floor", (0.8, 0.8, 0.8), specular=(0.2, 0.2, 0.2), shininess=20)
    pos, tri, nrm = grid(size=(2.4, 2.4), cells=(4, 4), axis="y")
    for x, mode in ((-1.3, "gouraud"), (1.3, "phong")):
        mesh(stage, f"/World/Floor{mode.capitalize()}", pos, tri, nrm, mat, shading=mode, translate=(x, 0, 0))
        # aimed at the middle of a cell, its cone reaching no vertex: Gouraud cannot see it
        spot_light(stage, f"/Lights/Spot{mode.capitalize()}", (x + 0.3, 2.0, 0.3), (x + 0.3, 0, 0.3),
                   (1.0, 0.95, 0.8), cone=10, focus=5, attenuation=(1, 0, 0))
    stage.GetRootLayer().Save()


def multi_light():
    stage, rs = new_stage(HERE / "multi_light.usda", (800, 600),
                          globalAmbient=(Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.08, 0.08, 0.1)))
    camera(stage, rs, (0, 2.5, 6.5), (0, 0.4, 0), focal=32)
    white = material(stage, "/Materials/White", (0.8, 0.8, 0.8), specular=(0.6, 0.6, 0.6), shininess=80)
    glow = material(stage, "/Materials/Glow", (0.2, 0.2, 0.2), emissive=(0.6, 0.3, 0.0))
    floor_m = material(stage, "/Materials/Floor", (0.6, 0.6, 0.6), specular=(0.1, 0.1, 0.1), shininess=10)
    ball = prototype(stage, "Ball", *uv_sphere(rings=24, segments=48))
    instance(stage, "/World/SphereA", ball, white, translate=(-1.2, 1, 0))
    instance(stage, "/World/SphereB", ball, white, translate=(1.2, 0.6, 0.5), scale=0.6)
    instance(stage, "/World/Lamp", ball, glow, translate=(0.1, 0.25, 1.6), scale=0.25)
    fp, ft, fn = grid(size=(8, 8), cells=(16, 16), axis="y")
    mesh(stage, "/World/Floor", fp, ft, fn, floor_m)
    sphere_light(stage, "/Lights/RedPoint", (-3, 2, 2), (1.0, 0.2, 0.2), attenuation=(1, 0.1, 0.05),
                 ambient=(0.05, 0.0, 0.0))
    sphere_light(stage, "/Lights/BluePoint", (3, 1.5, 1), (0.2, 0.4, 1.0), attenuation=(0.5, 0.2, 0.1))
    spot_light(stage, "/Lights/GreenSpot", (0, 4, 0), (1.2, 0.6, 0.5), (0.3, 1.0, 0.3), cone=25, focus=8,
               attenuation=(1, 0, 0.02))
    spot_light(stage, "/Lights/WarmSpot", (-2, 3.5, 3), (-1.2, 0, 0), (1.0, 0.8, 0.5), cone=18, focus=20,
               attenuation=(1, 0.05, 0))
    distant_light(stage, "/Lights/Moon", (-0.3, -1, -0.5), (0.15, 0.15, 0.2), ambient=(0.03, 0.03, 0.04))
    stage.GetRootLayer().Save()


def fog_corridor():
    stage, rs = new_stage(
        HERE / "fog_corridor.usda", (960, 540),
        **{"fog:mode": (Sdf.ValueTypeNames.Token, "exp2"),
           "fog:color": (Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.6, 0.65, 0.7)),
           "fog:density": (Sdf.ValueTypeNames.Float, 0.07),
           "fog:start": (Sdf.ValueTypeNames.Float, 2.0),
           "fog:end": (Sdf.ValueTypeNames.Float, 30.0),
           "fog:distance": (Sdf.ValueTypeNames.Token, "radial"),
           "background": (Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.6, 0.65, 0.7)),
           "globalAmbient": (Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.15, 0.15, 0.15))})
    camera(stage, rs, (0, 1.2, 2.0), (0, 1.0, -10), focal=18, clipping=(0.1, 60))   # 90 degrees wide
    stone = material(stage, "/Materials/Stone", (0.75, 0.55, 0.4), specular=(0.3, 0.3, 0.3), shininess=30)
    floor_m = material(stage, "/Materials/Floor", (0.5, 0.5, 0.55))
    ball = prototype(stage, "Ball", *uv_sphere(rings=12, segments=24))
    for i in range(12):
        for side in (-1, 1):
            instance(stage, f"/World/Row{i:02d}_{'L' if side < 0 else 'R'}", ball, stone,
                     translate=(side * 2.2, 0.5, -2.5 * i), scale=0.5)
    fp, ft, fn = grid(size=(8, 40), cells=(8, 40), axis="y", center=(0, 0, -16))
    mesh(stage, "/World/Floor", fp, ft, fn, floor_m)
    distant_light(stage, "/Lights/Sun", (-0.4, -1, -0.6), (1.0, 0.95, 0.9))
    sphere_light(stage, "/Lights/Lamp", (0, 2.5, 0), (0.6, 0.6, 0.5), attenuation=(1, 0.1, 0.02))
    stage.GetRootLayer().Save()


def textured_material(stage, path, file, specular=(0.1, 0.1, 0.1), roughness=0.6, wrap="repeat"):
    """UsdPreviewSurface whose diffuseColor is a UsdUVTexture at the mesh's st."""
    mat = material(stage, path, (0.5, 0.5, 0.5), specular=specular, roughness=roughness)
    surface = UsdShade.Shader.Get(stage, f"{path}/Surface")
    reader = UsdShade.Shader.Define(stage, f"{path}/St")
    reader.CreateIdAttr("UsdPrimvarReader_float2")
    reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set("st")
    tex = UsdShade.Shader.Define(stage, f"{path}/Texture")
    tex.CreateIdAttr("UsdUVTexture")
    tex.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(file)
    tex.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(reader.ConnectableAPI(), "result")
    for axis in ("wrapS", "wrapT"):
        tex.CreateInput(axis, Sdf.ValueTypeNames.Token).Set(wrap)
    surface.GetInput("diffuseColor").ConnectToSource(tex.ConnectableAPI(), "rgb")
    return mat


def with_st(m, st, interpolation=UsdGeom.Tokens.vertex):
    pv = UsdGeom.PrimvarsAPI(m.GetPrim()).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, interpolation)
    pv.Set(Vt.Vec2fArray.FromNumpy(np.asarray(st, np.float32)))


def texture_images():
    """The demo's images: a checkerboard (16 x 16 checks) and a ring target, 8-bit sRGB."""
    from PIL import Image
    from clshade.scene.generate import checkerboard
    (HERE / "textures").mkdir(exist_ok=True)
    Image.fromarray(checkerboard(512, 16, dark=(25, 25, 30), light=(235, 230, 220))[..., :3]).save(
        HERE / "textures" / "checker.png")
    y, x = np.mgrid[0:256, 0:256] / 255.0 - 0.5
    r = np.hypot(x, y)
    rings = (np.floor(r * 16) % 2).astype(bool)
    img = np.where(rings[..., None], [200, 60, 40], [240, 200, 80]).astype(np.uint8)
    img[np.abs(x) < 0.02] = img[np.abs(y) < 0.02] = (30, 60, 160)
    Image.fromarray(img).save(HERE / "textures" / "target.png")


def textured():
    """A checkerboard floor receding to the horizon under a spot light, and a textured box:
    nearest aliases far away, bilinear shimmers there, trilinear does neither
    (clshade report scenes_usd/textured.usda)."""
    texture_images()
    stage, rs = new_stage(HERE / "textured.usda", (640, 360),
                          globalAmbient=(Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.25, 0.25, 0.25)))
    camera(stage, rs, (0, 1.2, 3.0), (0, 0.6, -4.0), focal=28, clipping=(0.1, 200.0))
    floor_m = textured_material(stage, "/Materials/Checker", "./textures/checker.png")
    pos, tri, nrm = grid(size=(40, 120), cells=(8, 24), axis="y", center=(0, 0, -56))
    floor = mesh(stage, "/World/Floor", pos, tri, nrm, floor_m)
    with_st(floor, np.c_[(pos[:, 0] + 20) / 40, (pos[:, 2] + 116) / 120] * np.array([10, 30]))
    box_m = textured_material(stage, "/Materials/Target", "./textures/target.png", specular=(0.3, 0.3, 0.3),
                              roughness=0.3, wrap="clamp")
    faces = [[(-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)], [(1, -1, -1), (-1, -1, -1), (-1, 1, -1), (1, 1, -1)],
             [(1, -1, 1), (1, -1, -1), (1, 1, -1), (1, 1, 1)], [(-1, -1, -1), (-1, -1, 1), (-1, 1, 1), (-1, 1, -1)],
             [(-1, 1, 1), (1, 1, 1), (1, 1, -1), (-1, 1, -1)]]          # the box's faces, outward, each its st square
    bpos = np.array(faces, np.float64).reshape(-1, 3) * 0.6
    btri = np.concatenate([np.array([(0, 1, 2), (0, 2, 3)]) + 4 * f for f in range(len(faces))])
    box = mesh(stage, "/World/Box", bpos, btri, None, box_m)
    with_st(box, np.tile([(0, 0), (1, 0), (1, 1), (0, 1)], (len(faces), 1)))
    UsdGeom.XformCommonAPI(box.GetPrim()).SetTranslate(Gf.Vec3d(1.7, 0.6, -1.6))
    UsdGeom.XformCommonAPI(box.GetPrim()).SetRotate(Gf.Vec3f(0, 30, 0))
    spot_light(stage, "/Lights/Spot", (0.0, 4.0, -3.0), (0.0, 0.0, -6.0), (1.0, 0.95, 0.85), cone=40, focus=2,
               intensity=1.5, attenuation=(1, 0.02, 0.005))
    distant_light(stage, "/Lights/Sky", (0.2, -1, -0.3), (0.35, 0.38, 0.45))
    stage.GetRootLayer().Save()


def city_street(lamps_per_side=96, spots=64, length=300.0):
    """A street at night: 256 lights (two rows of lamps and a row of spots down the middle),
    each attenuated as 1 / (1 + r^2), so that beyond about 40 units it adds under half an 8-bit
    step;
    clshade:lightCull skips it there (clshade report measures what that costs in error)."""
    stage, rs = new_stage(HERE / "city_street.usda", (960, 540),
                          globalAmbient=(Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.02, 0.02, 0.03)),
                          lightCull=(Sdf.ValueTypeNames.Bool, True))
    camera(stage, rs, (0.0, 3.0, 6.0), (0.0, 1.0, -30.0), focal=24, clipping=(0.1, 400.0))
    road = material(stage, "/Materials/Road", (0.35, 0.35, 0.38), specular=(0.3, 0.3, 0.3), shininess=30)
    wall = material(stage, "/Materials/Wall", (0.6, 0.5, 0.4), specular=(0.1, 0.1, 0.1), shininess=10)
    pos, tri, nrm = grid(size=(16.0, length), cells=(16, 300), axis="y", center=(0, 0, -length / 2 + 5))
    mesh(stage, "/World/Street", pos, tri, nrm, road)
    for side in (-1, 1):                                    # the house fronts: walls facing the street
        wp, wt, _ = grid(size=(length, 12.0), cells=(300, 12), axis="z")
        wp = np.c_[np.full(len(wp), side * 8.0), wp[:, 1] + 6.0, -wp[:, 0] - length / 2 + 5]
        facing = np.array([-side * 1.0, 0.0, 0.0])
        g = np.cross(wp[wt[0, 1]] - wp[wt[0, 0]], wp[wt[0, 2]] - wp[wt[0, 0]])
        wt = wt[:, ::-1] if g @ facing < 0 else wt          # counter-clockwise seen from the street
        mesh(stage, f"/World/Houses{'L' if side < 0 else 'R'}", wp, wt, np.tile(facing, (len(wp), 1)), wall)
    rng = np.random.default_rng(7)
    warm = lambda: tuple(float(x) for x in rng.uniform([0.8, 0.6, 0.3], [1.0, 0.8, 0.5]))  # noqa: E731
    step = length / lamps_per_side
    for i in range(lamps_per_side):
        z = 5 - (i + 0.5) * step
        for side in (-1, 1):
            sphere_light(stage, f"/Lights/Lamp{'L' if side < 0 else 'R'}{i:03d}", (side * 6.5, 3.0, z), warm(),
                         intensity=2.0, attenuation=(1.0, 0.0, 1.0))
    for i in range(spots):
        z = 5 - (i + 0.5) * length / spots
        spot_light(stage, f"/Lights/Spot{i:03d}", (0.0, 5.0, z), (0.0, 0.0, z - 1.0), (0.7, 0.8, 1.0), cone=35,
                   focus=4, intensity=3.0, attenuation=(1.0, 0.0, 1.0))
    stage.GetRootLayer().Save()


def carousel(frames=48):
    """An animation of 48 frames (24 fps): the camera circles a ring of spheres, two coloured
    lights circle the other way, and one sphere bounces (its points' transform varies), so a
    range re-reads transforms, lights and the camera (bench_frames.py, tests/commands/test_animate.py)."""
    stage, rs = new_stage(HERE / "carousel.usda", (640, 360),
                          globalAmbient=(Sdf.ValueTypeNames.Color3f, Gf.Vec3f(0.06, 0.06, 0.08)))
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(frames)
    stage.SetTimeCodesPerSecond(24)
    cam = UsdGeom.Camera.Define(stage, "/Camera")
    cam.GetFocalLengthAttr().Set(30.0)
    cam.GetHorizontalApertureAttr().Set(36.0)
    cam.GetVerticalApertureAttr().Set(20.25)
    cam.GetClippingRangeAttr().Set(Gf.Vec2f(0.1, 100.0))
    rs.CreateRelationship("camera").SetTargets([cam.GetPath()])
    op = cam.AddTransformOp()
    for f in range(1, frames + 1):
        a = 2 * math.pi * (f - 1) / frames
        eye = Gf.Vec3d(9 * math.sin(a), 3.5, 9 * math.cos(a))
        op.Set(Gf.Matrix4d().SetLookAt(eye, Gf.Vec3d(0, 0.6, 0), Gf.Vec3d(0, 1, 0)).GetInverse(), f)
    ball = prototype(stage, "Ball", *uv_sphere(rings=16, segments=32))
    colours = [(0.8, 0.2, 0.2), (0.9, 0.7, 0.2), (0.3, 0.8, 0.3), (0.2, 0.5, 0.9), (0.7, 0.3, 0.8), (0.8, 0.8, 0.8)]
    for k, c in enumerate(colours):
        m = material(stage, f"/Materials/M{k}", c, specular=(0.6, 0.6, 0.6), shininess=50)
        a = 2 * math.pi * k / len(colours)
        inst = instance(stage, f"/World/Ball{k}", ball, m, translate=(3 * math.sin(a), 0.6, 3 * math.cos(a)), scale=0.6)
        if k == 0:                                          # the bouncing one
            t = UsdGeom.Xformable(inst).GetOrderedXformOps()[0]
            for f in range(1, frames + 1):
                t.Set(Gf.Vec3d(3 * math.sin(a), 0.6 + 1.5 * abs(math.sin(math.pi * (f - 1) / 12)), 3 * math.cos(a)), f)
    floor_m = material(stage, "/Materials/Floor", (0.5, 0.5, 0.5), specular=(0.2, 0.2, 0.2), shininess=20)
    fp, ft, fn = grid(size=(14, 14), cells=(14, 14), axis="y")
    mesh(stage, "/World/Floor", fp, ft, fn, floor_m)
    for name, colour, phase in (("Warm", (1.0, 0.6, 0.3), 0.0), ("Cool", (0.3, 0.5, 1.0), math.pi)):
        light = sphere_light(stage, f"/Lights/{name}", None, colour, intensity=3.0, attenuation=(1, 0, 0.05))
        op = light.AddTranslateOp()
        for f in range(1, frames + 1):
            a = phase - 2 * math.pi * (f - 1) / frames
            op.Set(Gf.Vec3d(4.5 * math.sin(a), 2.5, 4.5 * math.cos(a)), f)
    distant_light(stage, "/Lights/Moon", (-0.3, -1, -0.4), (0.2, 0.2, 0.25))
    stage.GetRootLayer().Save()


if __name__ == "__main__":
    from make_glass import glass                 # (beside this file: it uses the helpers above)
    glass()
    carousel()
    textured()
    city_street()
    three_shadings()
    spotlight()
    multi_light()
    fog_corridor()
    print("wrote", ", ".join(p.name for p in sorted(HERE.glob("*.usda"))))
