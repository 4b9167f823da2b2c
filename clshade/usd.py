"""USD -> SceneBuffers (SPEC section 5). Every pxr call of clshade is in this file.

    scene = load("scene.usda", resolution=(1280, 720))

Meshes are flattened into world space, fan-triangulated and split into vertices wherever a
normal, colour or material differs; lights and materials map onto the lecture's parameters
as SPEC section 5 says, `clshade:` attributes overriding them exactly. Bad input raises
SceneError naming the file, the prim and the attribute.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import SceneError
from .scene import (HEADLIGHT, Camera, Fog, FogDistance, FogEvaluation, FogMode, LightModel, LightType,
                    Projection, SceneBuffers, Settings, ShadingMode, enum_from_name, look_at,
                    perspective_matrix)

from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdLux, UsdRender, UsdShade  # noqa: E402

DEFAULT_MATERIAL = ((0.2, 0.2, 0.2), (0.8, 0.8, 0.8), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0)
LIGHT_TYPES = {"DistantLight", "SphereLight", "DiskLight", "RectLight", "DomeLight",
               "CylinderLight", "GeometryLight", "PortalLight", "PluginLight", "DomeLight_1"}


class _Reader:
    """Reads attributes and checks them: finite, of the expected shape."""

    def __init__(self, file: str, time):
        self.file, self.time = file, time
        self.warnings: list[str] = []

    def error(self, prim, attr, message):
        raise SceneError(self.file, str(prim.GetPath()) if prim else "", attr, message)

    def warn(self, prim, message):
        self.warnings.append(f"{prim.GetPath()}: {message}")

    def value(self, prim, name, default=None, *, names=()):
        """The attribute's value (first authored of name, *names), else its fallback, else default."""
        attrs = [prim.GetAttribute(n) for n in (name, *names)]
        attr = next((a for a in attrs if a and a.HasAuthoredValue()), None)
        if attr is None:
            attr = next((a for a in attrs if a), None)
        if attr is None:
            return default
        v = attr.Get(self.time)
        if v is None:
            return default
        self.check_finite(prim, attr.GetName(), v)
        return v

    def check_finite(self, prim, name, v):
        try:
            a = np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError):
            return
        if a.size and not np.all(np.isfinite(a)):
            self.error(prim, name, "value is not finite (NaN or Inf)")

    def color(self, prim, name, default=None, *, names=()):
        v = self.value(prim, name, default, names=names)
        return None if v is None else tuple(float(x) for x in v)


# ------------------------------------------------------------------------------------------------
# Stage, render settings
# ------------------------------------------------------------------------------------------------

@contextlib.contextmanager
def _captured_stderr():
    """Hold back what pxr prints on file descriptor 2 while composing; returns its lines."""
    lines: list = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(l for l in tmp.read().decode(errors="replace").splitlines() if l.strip())


def open_stage(path: str):
    if not Path(path).exists():
        raise SceneError(path, "", "", "no such file")
    try:
        with _captured_stderr() as captured:
            stage = Usd.Stage.Open(str(path))
    except Tf.ErrorException as e:
        msg = " ".join(str(e).split())
        raise SceneError(path, "", "", f"cannot be read as USD: {msg[:300]}") from None
    if stage is None:
        raise SceneError(path, "", "", "cannot be read as USD")
    return stage, [l for l in captured if "Warning" in l or "Error" in l]


def _time_code(stage, time):
    if time is not None:
        return Usd.TimeCode(float(time))
    if stage.HasAuthoredTimeCodeRange():
        return Usd.TimeCode(stage.GetStartTimeCode())
    return Usd.TimeCode.Default()


def _render_settings_prim(stage):
    path = stage.GetMetadata("renderSettingsPrimPath") if stage.HasAuthoredMetadata("renderSettingsPrimPath") else ""
    if path:
        prim = stage.GetPrimAtPath(path)
        if prim:
            return prim
    for prim in stage.Traverse():
        if prim.GetTypeName() == "RenderSettings":
            return prim
    return None


def _token(rd: _Reader, prim, name, kind, default):
    if prim is None:
        return default
    v = rd.value(prim, name)
    if v is None:
        return default
    try:
        return enum_from_name(kind, str(v))
    except ValueError as e:
        rd.error(prim, name, str(e))


def _settings(rd: _Reader, prim, resolution) -> Settings:
    s = Settings()
    if prim is None:
        return s if resolution is None else Settings(width=resolution[0], height=resolution[1])
    res = rd.value(prim, "resolution")
    w, h = (int(res[0]), int(res[1])) if res is not None else (s.width, s.height)
    if resolution is not None:
        w, h = resolution
    if w <= 0 or h <= 0:
        rd.error(prim, "resolution", f"must be positive, got {w}x{h}")
    fog = Fog(
        mode=_token(rd, prim, "clshade:fog:mode", FogMode, FogMode.NONE),
        color=rd.color(prim, "clshade:fog:color", (0.5, 0.5, 0.5)),
        start=float(rd.value(prim, "clshade:fog:start", 0.0)),
        end=float(rd.value(prim, "clshade:fog:end", 1.0)),
        density=float(rd.value(prim, "clshade:fog:density", 1.0)),
        distance=_token(rd, prim, "clshade:fog:distance", FogDistance, FogDistance.RADIAL),
        evaluation=_token(rd, prim, "clshade:fog:evaluation", FogEvaluation, FogEvaluation.PIXEL),
        table_size=int(rd.value(prim, "clshade:fog:tableSize", 0)),
    )
    if fog.density < 0:
        rd.error(prim, "clshade:fog:density", f"must not be negative, got {fog.density}")
    if fog.table_size == 1 or fog.table_size < 0:
        rd.error(prim, "clshade:fog:tableSize", f"must be 0 (exact) or at least 2, got {fog.table_size}")
    return Settings(
        width=w, height=h,
        global_ambient=rd.color(prim, "clshade:globalAmbient", s.global_ambient),
        light_model=_token(rd, prim, "clshade:lightModel", LightModel, LightModel.LECTURE),
        shading=_token(rd, prim, "clshade:shading", ShadingMode, ShadingMode.PHONG),
        background=rd.color(prim, "clshade:background", s.background),
        fog=fog,
    )


# ------------------------------------------------------------------------------------------------
# Materials
# ------------------------------------------------------------------------------------------------

def _texture_mean(rd, tex_shader):
    """Mean linear colour of a UsdUVTexture's image (textures are not sampled per pixel)."""
    asset = tex_shader.GetInput("file").Get(rd.time) if tex_shader.GetInput("file") else None
    path = getattr(asset, "resolvedPath", "") if asset is not None else ""
    if not path:
        return None
    try:
        from PIL import Image
        with Image.open(path) as im:
            im = im.convert("RGB")
            im.thumbnail((64, 64))
            c = np.asarray(im, np.float64).reshape(-1, 3).mean(axis=0) / 255.0
    except Exception:  # unreadable image: the fallback applies
        return None
    space = tex_shader.GetInput("sourceColorSpace")
    if not space or str(space.Get(rd.time) or "auto") != "raw":
        c = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)   # sRGB -> linear
    for name, op in (("scale", np.multiply), ("bias", np.add)):
        inp = tex_shader.GetInput(name)
        if inp and inp.Get(rd.time) is not None:
            c = op(c, np.asarray(inp.Get(rd.time), np.float64)[:3])
    return c


def _input_value(rd, shader, name, default):
    """An input's value. An input connected to a UsdUVTexture takes the texture's mean colour
    (its first channel for a float input), else the texture's fallback, else the default."""
    inp = shader.GetInput(name)
    if not inp:
        return default
    if inp.HasConnectedSource():
        source = inp.GetConnectedSource()
        src = UsdShade.Shader(source[0].GetPrim()) if source else None
        if not src:
            return default
        v = _texture_mean(rd, src)
        if v is None and src.GetInput("fallback") and src.GetInput("fallback").Get(rd.time) is not None:
            v = np.asarray(src.GetInput("fallback").Get(rd.time), np.float64)
        if v is None:
            return default
        channel = {"r": 0, "g": 1, "b": 2}.get(str(source[1]), 0)
        return float(v[min(channel, len(v) - 1)]) if isinstance(default, (int, float)) else tuple(v[:3])
    v = inp.Get(rd.time)
    if v is None:
        return default
    rd.check_finite(shader.GetPrim(), inp.GetAttr().GetName(), v)
    return v


def _material_record(rd: _Reader, material) -> tuple | None:
    """(ambient, diffuse, specular, emissive, shininess, 0) of a bound material, or None."""
    prim = material.GetPrim()
    shader = None
    source = material.ComputeSurfaceSource()
    if source and source[0]:
        shader = source[0]
        if shader.GetIdAttr().Get() != "UsdPreviewSurface":
            shader = None
    overrides = {k: rd.value(prim, f"clshade:{k}") for k in
                 ("ambient", "diffuse", "specular", "emissive", "shininess")}
    if shader is None and all(v is None for v in overrides.values()):
        rd.warn(prim, "no UsdPreviewSurface surface (MaterialX or another shader?): fallback material used")
        return None
    diffuse, emissive, specular, shininess = (0.18, 0.18, 0.18), (0.0, 0.0, 0.0), None, 68.0
    if shader is not None:
        if any(shader.GetInput(n) and shader.GetInput(n).HasConnectedSource() for n in ("diffuseColor", "emissiveColor")):
            rd.warn(prim, "textures are not sampled: their mean colour is used")
        diffuse = tuple(float(x) for x in _input_value(rd, shader, "diffuseColor", (0.18, 0.18, 0.18)))
        emissive = tuple(float(x) for x in _input_value(rd, shader, "emissiveColor", (0.0, 0.0, 0.0)))
        roughness = float(_input_value(rd, shader, "roughness", 0.5))
        metallic = float(_input_value(rd, shader, "metallic", 0.0))
        if int(_input_value(rd, shader, "useSpecularWorkflow", 0)) == 1:
            specular = tuple(float(x) for x in _input_value(rd, shader, "specularColor", (0.0, 0.0, 0.0)))
        else:
            specular = tuple(0.04 * (1 - metallic) + c * metallic for c in diffuse)
        shininess = (1 - roughness) * 120 + 8                 # Storm's mapping
    rec = [diffuse, diffuse, specular or (0.0, 0.0, 0.0), emissive, shininess]
    for i, k in enumerate(("ambient", "diffuse", "specular", "emissive", "shininess")):
        if overrides[k] is not None:
            rec[i] = float(overrides[k]) if k == "shininess" else tuple(float(x) for x in overrides[k])
    if rec[4] < 0:
        rd.error(prim, "clshade:shininess", f"must not be negative, got {rec[4]}")
    return (*rec, 0)


class _Materials:
    """Deduplicated material records; index 0.. in order of first use."""

    def __init__(self, rd):
        self.rd, self.records, self.index, self.names = rd, [], {}, []
        self.by_path: dict = {}

    def add(self, record, name) -> int:
        key = tuple(tuple(x) if isinstance(x, tuple) else x for x in record)
        if key not in self.index:
            self.index[key] = len(self.records)
            self.records.append(record)
            self.names.append(name)
        return self.index[key]

    def bound(self, prim) -> int | None:
        """Material index bound to prim (preview purpose, then all-purpose), or None."""
        mat, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial(UsdShade.Tokens.preview)
        if not mat:
            return None
        path = str(mat.GetPath())
        if path not in self.by_path:
            rec = _material_record(self.rd, mat)
            self.by_path[path] = None if rec is None else self.add(rec, path)
        return self.by_path[path]


# ------------------------------------------------------------------------------------------------
# Meshes
# ------------------------------------------------------------------------------------------------

def _matrix(xformable, time) -> np.ndarray:
    return np.array(xformable.ComputeLocalToWorldTransform(time), dtype=np.float64)


def _primvar(rd, prim, name):
    """(values (N, k) float64, interpolation) of an authored primvar, else None."""
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar(name)
    if not pv or not pv.HasAuthoredValue():
        return None
    v = pv.ComputeFlattened(rd.time)
    if v is None:
        return None
    a = np.asarray(v, dtype=np.float64).reshape(len(v), -1)
    if a.size and not np.all(np.isfinite(a)):
        rd.error(prim, f"primvars:{name}", "value is not finite (NaN or Inf)")
    return a, str(pv.GetInterpolation())


def _by_interpolation(rd, prim, attr, values, interp, n_points, face_of_corner, point_of_corner):
    """Index into `values` for each face-vertex corner, or raise when the count is wrong."""
    n_corners, n_faces = len(point_of_corner), int(face_of_corner.max()) + 1 if len(face_of_corner) else 0
    need = {"constant": 1, "uniform": n_faces, "vertex": n_points, "varying": n_points,
            "faceVarying": n_corners}.get(interp)
    if need is None:
        rd.error(prim, attr, f"unknown interpolation {interp!r}")
    if len(values) < need:
        rd.error(prim, attr, f"has {len(values)} values, {interp} interpolation needs {need}")
    if interp == "constant":
        return np.zeros(n_corners, np.int64)
    if interp == "uniform":
        return face_of_corner.astype(np.int64)
    if interp in ("vertex", "varying"):
        return point_of_corner.astype(np.int64)
    return np.arange(n_corners)


class _MeshOut:
    def __init__(self):
        self.pos, self.nrm, self.col, self.vmat = [], [], [], []
        self.tris, self.tmat, self.tshade, self.tds = [], [], [], []
        self.paths, self.nv = [], 0


def _flatten_mesh(rd: _Reader, prim, mats: _Materials, default_shading, out: _MeshOut):
    mesh = UsdGeom.Mesh(prim)
    t = rd.time
    points = mesh.GetPointsAttr().Get(t)
    counts = mesh.GetFaceVertexCountsAttr().Get(t)
    indices = mesh.GetFaceVertexIndicesAttr().Get(t)
    if points is None or counts is None or indices is None or len(points) == 0:
        return
    P = np.asarray(points, np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(P)):
        rd.error(prim, "points", "value is not finite (NaN or Inf)")
    counts = np.asarray(counts, np.int64)
    indices = np.asarray(indices, np.int64)
    if np.any(counts < 0):
        rd.error(prim, "faceVertexCounts", "has a negative count")
    if counts.sum() != len(indices):
        rd.error(prim, "faceVertexCounts", f"add up to {counts.sum()}, but faceVertexIndices has {len(indices)} entries")
    if len(indices) and (indices.min() < 0 or indices.max() >= len(P)):
        bad = int(indices[(indices < 0) | (indices >= len(P))][0])
        rd.error(prim, "faceVertexIndices", f"index {bad} is out of range for {len(P)} points")

    # --- fan triangulation, holes skipped --------------------------------------------------
    n_faces = len(counts)
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    keep = counts >= 3
    holes = mesh.GetHoleIndicesAttr().Get(t)
    if holes is not None and len(holes):
        h = np.asarray(holes, np.int64)
        keep[h[(h >= 0) & (h < n_faces)]] = False
    n_tri = np.where(keep, counts - 2, 0)
    face_of_tri = np.repeat(np.arange(n_faces), n_tri)
    k = np.arange(n_tri.sum()) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)     # fan step 0..
    base = offsets[face_of_tri]
    corner_tri = np.stack([base, base + k + 1, base + k + 2], axis=1)          # corner indices
    if len(corner_tri) == 0:
        return
    face_of_corner = np.repeat(np.arange(n_faces), counts)

    M = _matrix(UsdGeom.Xformable(prim), t)
    flip = (mesh.GetOrientationAttr().Get(t) == UsdGeom.Tokens.leftHanded) != (np.linalg.det(M[:3, :3]) < 0)
    if flip:
        corner_tri = corner_tri[:, [0, 2, 1]]
    Pw = P @ M[:3, :3] + M[3, :3]
    normal_matrix = np.linalg.inv(M[:3, :3]).T if abs(np.linalg.det(M[:3, :3])) > 0 else M[:3, :3]

    # --- normals: primvars:normals, normals, else computed ------------------------------------
    normals = _primvar(rd, prim, "normals")
    if normals is None and mesh.GetNormalsAttr().HasAuthoredValue():
        v = mesh.GetNormalsAttr().Get(t)
        if v is not None and len(v):
            a = np.asarray(v, np.float64).reshape(-1, 3)
            if not np.all(np.isfinite(a)):
                rd.error(prim, "normals", "value is not finite (NaN or Inf)")
            normals = (a, str(mesh.GetNormalsInterpolation()))
    if normals is not None:
        n_vals = normals[0][:, :3] @ normal_matrix.T
        n_idx = _by_interpolation(rd, prim, "normals", normals[0], normals[1], len(P), face_of_corner, indices)
    else:
        tri_pts = Pw[indices[corner_tri]]
        face_n = np.cross(tri_pts[:, 1] - tri_pts[:, 0], tri_pts[:, 2] - tri_pts[:, 0])   # area-weighted
        if str(mesh.GetSubdivisionSchemeAttr().Get(t)) == "none":
            per_face = np.zeros((n_faces, 3))
            np.add.at(per_face, face_of_tri, face_n)
            n_vals, n_idx = per_face, face_of_corner.astype(np.int64)
        else:
            # each face's area-weighted normal (its triangles' cross products summed) added to
            # every point of the face, so the result does not depend on the triangulation
            per_face = np.zeros((n_faces, 3))
            np.add.at(per_face, face_of_tri, face_n)
            per_point = np.zeros((len(P), 3))
            np.add.at(per_point, indices, per_face[face_of_corner])
            n_vals, n_idx = per_point, indices
    length = np.linalg.norm(n_vals, axis=1, keepdims=True)
    n_vals = np.where(length > 0, n_vals / np.where(length > 0, length, 1), 0.0)

    # --- materials per face: GeomSubsets of family materialBind, else the mesh's -------------
    mesh_mat = mats.bound(prim)
    face_mat = np.full(n_faces, -1 if mesh_mat is None else mesh_mat, np.int64)
    for subset in UsdShade.MaterialBindingAPI(prim).GetMaterialBindSubsets():
        m = mats.bound(subset.GetPrim())
        ids = np.asarray(subset.GetIndicesAttr().Get(t) or [], np.int64)
        if len(ids) and (ids.min() < 0 or ids.max() >= n_faces):
            rd.error(subset.GetPrim(), "indices", f"face index out of range for {n_faces} faces")
        if m is not None:
            face_mat[ids] = m

    # --- display colour where no material is bound ---------------------------------------------
    col_vals, col_idx = None, None
    if np.any(face_mat < 0):
        dc = _primvar(rd, prim, "displayColor")
        if dc is not None and len(dc[0]):
            vals, interp = dc[0][:, :3], dc[1]
            idx = _by_interpolation(rd, prim, "primvars:displayColor", vals, interp, len(P), face_of_corner, indices)
            if interp in ("constant", "uniform"):
                face_col = vals[0:1].repeat(n_faces, 0) if interp == "constant" else vals[:n_faces]
                for f in np.nonzero(face_mat < 0)[0]:
                    c = tuple(float(x) for x in face_col[f])
                    face_mat[f] = mats.add((c, c, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0), f"displayColor{c}")
            else:
                col_vals, col_idx = vals, idx
                vc_mat = mats.add(((0.0,) * 3, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, 0.0, 1), "displayColor (per vertex)")
                face_mat[face_mat < 0] = vc_mat
        face_mat[face_mat < 0] = mats.add(DEFAULT_MATERIAL, "default")

    # --- vertices: one per distinct (point, normal, colour, material) ----------------------------
    corner_mat = face_mat[face_of_corner]
    key_cols = [indices, n_idx] + ([col_idx] if col_idx is not None else []) + [corner_mat]
    used = np.unique(corner_tri.ravel())
    keys = np.stack([c[used] for c in key_cols], axis=1)
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    corner_to_vertex = np.full(len(indices), -1, np.int64)
    corner_to_vertex[used] = inverse
    first_corner = np.zeros(len(uniq), np.int64)
    first_corner[inverse] = used
    v_point = indices[first_corner]

    out.pos.append(Pw[v_point])
    out.nrm.append(n_vals[n_idx[first_corner]].astype(np.float32))
    out.col.append(col_vals[col_idx[first_corner]].astype(np.float32) if col_vals is not None
                   else np.zeros((len(uniq), 3), np.float32))
    out.vmat.append(corner_mat[first_corner].astype(np.int32))
    out.tris.append((corner_to_vertex[corner_tri] + out.nv).astype(np.int32))
    out.tmat.append(face_mat[face_of_tri].astype(np.int32))
    shading = _token(rd, prim, "clshade:shading", ShadingMode, default_shading)
    out.tshade.append(np.full(len(corner_tri), int(shading), np.uint8))
    ds = bool(mesh.GetDoubleSidedAttr().Get(t))
    out.tds.append(np.full(len(corner_tri), int(ds), np.uint8))
    out.paths.append(str(prim.GetPath()))
    out.nv += len(uniq)


# ------------------------------------------------------------------------------------------------
# Lights
# ------------------------------------------------------------------------------------------------

def _light_area(rd, prim, typ) -> float:
    if typ == "SphereLight":
        if rd.value(prim, "treatAsPoint", False):
            return 1.0
        r = float(rd.value(prim, "inputs:radius", 0.5, names=("radius",)))
        area = math.pi * r * r
    elif typ == "DiskLight":
        r = float(rd.value(prim, "inputs:radius", 0.5, names=("radius",)))
        area = math.pi * r * r
    elif typ == "RectLight":
        area = float(rd.value(prim, "inputs:width", 1.0, names=("width",))) * float(
            rd.value(prim, "inputs:height", 1.0, names=("height",)))
    elif typ == "DistantLight":
        angle = math.radians(float(rd.value(prim, "inputs:angle", 0.53, names=("angle",))))
        area = 2 * math.pi * (1 - math.cos(angle / 2))
    else:
        area = 1.0
    return area if area > 0 else 1.0


def _lights(rd: _Reader, stage, global_ambient):
    lights, dome = [], np.zeros(3)
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        typ = prim.GetTypeName()
        if typ not in LIGHT_TYPES and not prim.HasAPI(UsdLux.LightAPI):
            continue
        if UsdGeom.Imageable(prim) and UsdGeom.Imageable(prim).ComputeVisibility(rd.time) == UsdGeom.Tokens.invisible:
            continue
        color = np.array(rd.color(prim, "inputs:color", (1.0, 1.0, 1.0), names=("color",)))
        intensity = float(rd.value(prim, "inputs:intensity", 1.0, names=("intensity",)))
        exposure = float(rd.value(prim, "inputs:exposure", 0.0, names=("exposure",)))
        radiance = color * intensity * 2.0 ** exposure
        if typ == "DomeLight" or typ == "DomeLight_1":
            dome += radiance
            continue
        if typ not in ("DistantLight", "SphereLight", "DiskLight", "RectLight"):
            rd.warn(prim, f"light type {typ} is not supported: skipped")
            continue
        if not rd.value(prim, "inputs:normalize", False, names=("normalize",)):
            radiance = radiance * _light_area(rd, prim, typ)
        M = _matrix(UsdGeom.Xformable(prim), rd.time)
        position = M[3, :3].copy()
        direction = np.array([0.0, 0.0, -1.0]) @ M[:3, :3]
        norm = np.linalg.norm(direction)
        direction = direction / norm if norm > 0 else np.array([0.0, 0.0, -1.0])
        kind = LightType.DIRECTIONAL if typ == "DistantLight" else LightType.POINT
        cutoff, exponent = 180.0, 0.0
        cone = rd.value(prim, "inputs:shaping:cone:angle", None, names=("shaping:cone:angle",))
        if kind == LightType.POINT and cone is not None and float(cone) < 180:
            kind, cutoff = LightType.SPOT, float(cone)
            exponent = float(rd.value(prim, "inputs:shaping:focus", 0.0, names=("shaping:focus",)))
        atten = (1.0, 0.0, 0.0) if kind == LightType.DIRECTIONAL else (0.0, 0.0, 1.0)
        rec = {
            "type": kind, "position": position, "direction": direction,
            "ambient": rd.color(prim, "clshade:ambient", (0.0, 0.0, 0.0)),
            "diffuse": rd.color(prim, "clshade:diffuse", tuple(radiance)),
            "specular": rd.color(prim, "clshade:specular", tuple(radiance)),
            "attenuation": rd.color(prim, "clshade:attenuation", atten),
            "cutoff": float(rd.value(prim, "clshade:spotCutoff", cutoff)),
            "exponent": float(rd.value(prim, "clshade:spotExponent", exponent)),
            "path": str(prim.GetPath()),
        }
        if prim.GetAttribute("clshade:spotCutoff").HasAuthoredValue() and kind == LightType.POINT:
            rec["type"] = LightType.SPOT
        for name, v in (("clshade:diffuse", rec["diffuse"]), ("clshade:specular", rec["specular"])):
            if not np.all(np.isfinite(v)):
                rd.error(prim, name if prim.GetAttribute(name).HasAuthoredValue() else "inputs:intensity",
                         "gives a colour that is not finite")
        a = np.asarray(rec["attenuation"])
        if np.any(a < 0):
            rd.error(prim, "clshade:attenuation", f"coefficients must not be negative, got {tuple(a)}")
        if rec["type"] != LightType.DIRECTIONAL and not np.any(a > 0):
            rd.error(prim, "clshade:attenuation", "all three coefficients are zero")
        if rec["exponent"] < 0:
            rd.error(prim, "clshade:spotExponent", f"must not be negative, got {rec['exponent']}")
        if not 0 <= rec["cutoff"] <= 180:
            rd.error(prim, "clshade:spotCutoff", f"must lie in [0, 180] degrees, got {rec['cutoff']}")
        lights.append(rec)
    return lights, tuple(float(x) for x in np.asarray(global_ambient) + dome)


# ------------------------------------------------------------------------------------------------
# Camera
# ------------------------------------------------------------------------------------------------

def _usd_camera(rd: _Reader, prim, aspect: float) -> Camera:
    cam = UsdGeom.Camera(prim).GetCamera(rd.time)
    for name in ("focalLength", "horizontalAperture", "verticalAperture"):
        v = getattr(cam, name)
        if not math.isfinite(v) or v <= 0:
            rd.error(prim, name, f"must be positive and finite, got {v}")
    # expand the aperture in one direction so that it matches the image (Storm's default)
    h, v = cam.horizontalAperture, cam.verticalAperture
    if aspect > h / v:
        cam.horizontalAperture = v * aspect
    else:
        cam.verticalAperture = h / aspect
    frustum = cam.frustum
    view = np.array(frustum.ComputeViewMatrix(), np.float64).T          # column vectors
    proj = np.array(frustum.ComputeProjectionMatrix(), np.float64).T
    near_far = frustum.GetNearFar()
    near, far = near_far.min, near_far.max
    if not (0 < near < far) or not math.isfinite(far):
        rd.error(prim, "clippingRange", f"needs 0 < near < far, got ({near}, {far})")
    rot = view[:3, :3]
    scale = np.linalg.norm(rot, axis=1, keepdims=True)
    ortho = frustum.GetProjectionType() == Gf.Frustum.Orthographic
    return Camera(eye=np.array(frustum.GetPosition(), np.float64), rotation=rot / scale,
                  projection_matrix=proj, near=float(near), far=float(far),
                  projection=Projection.ORTHOGRAPHIC if ortho else Projection.PERSPECTIVE,
                  path=str(prim.GetPath()))


def default_camera(positions: np.ndarray, up_axis: str, aspect: float) -> Camera:
    """usdview's framing: 45 degrees vertical field of view, looking at the centre of the
    bounding box from the front and a little above, at the distance that frames its sphere."""
    if len(positions):
        lo, hi = positions.min(axis=0), positions.max(axis=0)
    else:
        lo, hi = -np.ones(3), np.ones(3)
    center = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6 * max(1.0, float(np.abs(center).max())), 1e-30)
    up = np.array([0.0, 0.0, 1.0]) if up_axis == "Z" else np.array([0.0, 1.0, 0.0])
    front = np.array([0.0, -1.0, 0.0]) if up_axis == "Z" else np.array([0.0, 0.0, 1.0])
    elevation = math.radians(20)
    direction = front * math.cos(elevation) + up * math.sin(elevation)
    half = math.radians(45 / 2)
    half = min(half, math.atan(math.tan(half) * aspect))
    distance = radius / math.sin(half)
    eye = center + direction * distance
    near = max((distance - radius) * 0.5, distance * 1e-4)
    far = (distance + radius) * 1.5
    return Camera(eye=eye, rotation=look_at(eye, center, up),
                  projection_matrix=perspective_matrix(45.0, aspect, near, far), near=near, far=far,
                  path="<default camera>")


# ------------------------------------------------------------------------------------------------
# The whole scene
# ------------------------------------------------------------------------------------------------

def load(path: str, *, time=None, camera_path: str | None = None, resolution=None,
         headlight: bool = True) -> SceneBuffers:
    path = str(path)
    stage, composition = open_stage(path)
    rd = _Reader(path, _time_code(stage, time))
    if composition:
        first = composition[0].split(" -- ")[1] if " -- " in composition[0] else composition[0]
        rd.warnings.append(f"{len(composition)} composition warnings from USD, the first: {first[:200]}")
    rs = _render_settings_prim(stage)
    settings = _settings(rd, rs, resolution)
    aspect = settings.width / settings.height

    mats = _Materials(rd)
    out = _MeshOut()
    cameras = []
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        if prim.IsA(UsdGeom.Camera):
            cameras.append(prim)
        if not prim.IsA(UsdGeom.Mesh):
            continue
        img = UsdGeom.Imageable(prim)
        if img.ComputeVisibility(rd.time) == UsdGeom.Tokens.invisible:
            continue
        if img.ComputePurpose() == UsdGeom.Tokens.guide:
            continue
        _flatten_mesh(rd, prim, mats, settings.shading, out)

    positions = np.concatenate(out.pos) if out.pos else np.zeros((0, 3))

    # camera: --camera, the render settings' camera, the first camera, else the default
    cam_prim = None
    if camera_path:
        cam_prim = stage.GetPrimAtPath(camera_path)
        if not cam_prim or not cam_prim.IsA(UsdGeom.Camera):
            raise SceneError(path, camera_path, "", "is not a Camera prim")
    elif rs is not None and rs.GetRelationship("camera") and rs.GetRelationship("camera").GetTargets():
        target = rs.GetRelationship("camera").GetTargets()[0]
        cam_prim = stage.GetPrimAtPath(target)
        if not cam_prim or not cam_prim.IsA(UsdGeom.Camera):
            rd.error(rs, "camera", f"target {target} is not a Camera prim")
    elif cameras:
        cam_prim = cameras[0]
    camera = (_usd_camera(rd, cam_prim, aspect) if cam_prim is not None
              else default_camera(positions, UsdGeom.GetStageUpAxis(stage), aspect))

    lights, global_ambient = _lights(rd, stage, settings.global_ambient)
    if not lights and headlight:
        lights = [{"type": LightType.POINT, "position": camera.eye.copy(),
                   "direction": camera.forward.copy(), "ambient": (0.0, 0.0, 0.0),
                   "diffuse": (1.0, 1.0, 1.0), "specular": (1.0, 1.0, 1.0),
                   "attenuation": (1.0, 0.0, 0.0), "cutoff": 180.0, "exponent": 0.0,
                   "path": HEADLIGHT}]
    lights.sort(key=lambda r: int(r["type"]))
    settings = Settings(**{**settings.__dict__, "global_ambient": global_ambient})

    recs = mats.records or [DEFAULT_MATERIAL]

    def col(key, dtype=np.float32, cols=3):
        if not lights:
            return np.zeros((0, cols) if cols else (0,), dtype)
        return np.array([r[key] for r in lights], dtype)

    def cat(parts, dtype, cols=None):
        if not parts:
            return np.zeros((0, cols) if cols else (0,), dtype)
        return np.concatenate(parts).astype(dtype)

    colors = cat(out.col, np.float32, 3)
    if not any(r[5] for r in recs):
        colors = np.zeros((0, 3), np.float32)
    return SceneBuffers(
        positions=positions, normals=cat(out.nrm, np.float32, 3), colors=colors,
        vertex_material=cat(out.vmat, np.int32), triangles=cat(out.tris, np.int32, 3),
        tri_material=cat(out.tmat, np.int32), tri_shading=cat(out.tshade, np.uint8),
        tri_double_sided=cat(out.tds, np.uint8),
        mat_ambient=np.array([r[0] for r in recs], np.float32),
        mat_diffuse=np.array([r[1] for r in recs], np.float32),
        mat_specular=np.array([r[2] for r in recs], np.float32),
        mat_emissive=np.array([r[3] for r in recs], np.float32),
        mat_shininess=np.array([r[4] for r in recs], np.float32),
        mat_vertex_color=np.array([r[5] for r in recs], np.uint8),
        light_type=col("type", np.uint8, None), light_position=col("position", np.float64),
        light_direction=col("direction", np.float64), light_ambient=col("ambient"),
        light_diffuse=col("diffuse"), light_specular=col("specular"),
        light_attenuation=col("attenuation"), light_spot_cutoff=col("cutoff", np.float32, None),
        light_spot_exponent=col("exponent", np.float32, None),
        camera=camera, settings=settings, source=path, mesh_paths=tuple(out.paths),
        light_paths=tuple(r["path"] for r in lights), material_names=tuple(mats.names or ["default"]),
        warnings=tuple(rd.warnings),
    )


# ------------------------------------------------------------------------------------------------
# A view as a USD camera (preview --camera-from-preview)
# ------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class View:
    """A viewpoint as the preview holds it: eye, world -> eye rotation (rows right, up, back),
    vertical field of view, clipping range, image size; ``half_height`` > 0 for orthographic."""

    eye: tuple
    rotation: tuple
    fovy: float
    near: float
    far: float
    width: int
    height: int
    half_height: float = 0.0


PREVIEW_CAMERA = "/PreviewCamera"


def _define_camera(stage, path: str, view: View):
    cam = UsdGeom.Camera.Define(stage, path)
    world = np.eye(4)
    world[:3, :3] = np.asarray(view.rotation, np.float64)   # camera -> world, row vectors
    world[3, :3] = view.eye
    cam.AddTransformOp().Set(Gf.Matrix4d(world.tolist()))
    aspect = view.width / view.height
    if view.half_height > 0:
        # orthographic apertures are in tenths of a scene unit (Gf.Camera.APERTURE_UNIT)
        cam.GetProjectionAttr().Set(UsdGeom.Tokens.orthographic)
        vertical = 2 * view.half_height / Gf.Camera.APERTURE_UNIT
    else:
        vertical = 2 * 50.0 * math.tan(math.radians(view.fovy) / 2)
    cam.GetFocalLengthAttr().Set(50.0)
    cam.GetVerticalApertureAttr().Set(vertical)
    cam.GetHorizontalApertureAttr().Set(vertical * aspect)
    cam.GetClippingRangeAttr().Set(Gf.Vec2f(view.near, view.far))
    return cam.GetPrim()


def view_camera(view: View) -> Camera:
    """The Camera that ``clshade render`` gets from this view written as USD. USD stores the
    focal length, apertures and clipping range as float32, so the view goes through a USD
    camera here too: the preview and the written file give the same image."""
    stage = Usd.Stage.CreateInMemory()
    prim = _define_camera(stage, PREVIEW_CAMERA, view)
    return _usd_camera(_Reader("<preview>", Usd.TimeCode.Default()), prim, view.width / view.height)


def write_view(path: str, scene_path: str, view: View):
    """Write a layer that sublayers the scene and renders it from ``view``:
    ``clshade render OUT.usda -o view.png`` gives the preview's image. Written whole or not at all."""
    from .output import write_atomic
    path, scene_path = Path(path), Path(scene_path)
    source, _ = open_stage(str(scene_path))

    def write(tmp):
        layer = Sdf.Layer.CreateNew(tmp)
        layer.subLayerPaths.append(os.path.relpath(scene_path.resolve(), path.resolve().parent))
        stage = Usd.Stage.Open(layer)
        # stage metadata is read from the root layer only: carry it over
        UsdGeom.SetStageUpAxis(stage, UsdGeom.GetStageUpAxis(source))
        for key in ("startTimeCode", "endTimeCode", "timeCodesPerSecond", "metersPerUnit"):
            if source.HasAuthoredMetadata(key):
                stage.SetMetadata(key, source.GetMetadata(key))
        cam_path = PREVIEW_CAMERA
        while stage.GetPrimAtPath(cam_path):
            cam_path += "_"
        _define_camera(stage, cam_path, view)
        rs = _render_settings_prim(source)
        if rs is not None:
            settings = stage.OverridePrim(rs.GetPath())
            if source.HasAuthoredMetadata("renderSettingsPrimPath"):
                stage.SetMetadata("renderSettingsPrimPath", source.GetMetadata("renderSettingsPrimPath"))
        else:
            settings = UsdRender.Settings.Define(stage, "/Render/PreviewSettings").GetPrim()
        settings.CreateRelationship("camera").SetTargets([Sdf.Path(cam_path)])
        settings.CreateAttribute("resolution", Sdf.ValueTypeNames.Int2).Set(Gf.Vec2i(view.width, view.height))
        layer.Save()

    write_atomic(str(path), write)
