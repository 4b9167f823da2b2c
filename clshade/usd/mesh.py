"""Gprims -> triangles. Three steps, so that a prototype drawn a thousand times is flattened once:

    polys = read_polys(rd, prim)          # Mesh or implicit surface, in the prim's own space
    local = flatten(rd, prim, polys, ...) # triangles; one vertex per distinct (point, normal,
                                          # colour, material); still in the prim's space
    out.add(local, matrices)              # world space, once per (instance) transform
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pxr import UsdGeom, UsdShade

from ..scene import Material, ShadingMode
from . import gprims
from .materials import Materials, PrimvarColor
from ..scene import limits
from ..scene.rows import unique_rows
from .reader import Reader, token
from .texture_slots import st_name

BLACK = (0.0, 0.0, 0.0)
VERTEX_DISPLAY_COLOR = PrimvarColor("displayColor (per vertex)", BLACK, 1.0)   # unbound faces


@dataclass(frozen=True)
class Polys:
    """One gprim's polygons as authored, in its own space."""
    points: np.ndarray              # (N, 3) float64
    counts: np.ndarray              # (F,) int64 face vertex counts
    indices: np.ndarray             # (sum counts,) int64
    normals: tuple | None           # (values (k, 3), interpolation) or None: computed
    left_handed: bool = False
    smooth: bool = True             # computed normals: smooth (subdivision) or per face
    holes: np.ndarray | None = None
    double_sided: bool = False
    authored: frozenset | None = None  # the prim's authored property names, where known (None:
                                       # look each attribute up)


@dataclass(frozen=True, slots=True)          # slots: a million small meshes, no dict each
class LocalMesh:
    """Triangles of one gprim, in its own space; every per-vertex quantity single-valued."""
    pos: np.ndarray       # (V, 3) float64
    nrm: np.ndarray | None  # (V, 3) float64, unit or zero, in the prim's space; None: smooth
                            # area-weighted normals, computed in world space (MeshOut.finish)
    col: np.ndarray | None  # (V, 3) float32; None: no vertex colours (zeros)
    vmat: np.ndarray | int  # (V,) int32, or one material for every vertex (small meshes by the
    tris: np.ndarray        # million keep memory down); tris (T, 3) int64, counter-clockwise = front
    tmat: np.ndarray | int  # (T,) int32, or one material for every triangle
    shading: int
    double_sided: bool
    path: str
    # where nrm is None and the faces are not all triangles: the polygons, for their normals
    # (face of each triangle; vertex and face of each face-vertex corner)
    n_faces: int = 0
    face_of_tri: np.ndarray | None = None
    corner_vertex: np.ndarray | None = None
    face_of_corner: np.ndarray | None = None
    uv: np.ndarray | None = None  # (V, 2) float32 st where a material of the mesh is textured


def primvar(rd, prim, name):
    """(values (N, k) float64, interpolation) of an authored primvar, else None."""
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar(name)
    if not pv or not pv.HasAuthoredValue():
        return None
    indices = pv.GetIndices(rd.time) if pv.IsIndexed() else None
    v = pv.Get(rd.time)
    if v is None:
        return None
    a = np.asarray(v, dtype=np.float64).reshape(len(v), -1)
    if a.size and not np.all(np.isfinite(a)):
        rd.error(prim, f"primvars:{name}", "value is not finite (NaN or Inf)")
    if indices is not None and len(indices):
        idx = np.asarray(indices, np.int64)
        if idx.min() < 0 or idx.max() >= len(a):
            rd.error(prim, f"primvars:{name}:indices", f"index {int(idx[(idx < 0) | (idx >= len(a))][0])} "
                     f"is out of range for {len(a)} values")
        a = a[idx]
    return a, str(pv.GetInterpolation())


def read_polys(rd: Reader, prim) -> Polys | None:
    """The polygons of a Mesh or an implicit surface, checked; None if it has none."""
    if prim.IsA(UsdGeom.Mesh):
        return _mesh_polys(rd, prim)
    typ = str(prim.GetPrimTypeInfo().GetSchemaTypeName())      # a fallbackPrimTypes stand-in included
    v = lambda name, default: float(rd.value(prim, name, default))   # noqa: E731
    if typ == "Sphere":
        p = gprims.sphere(v("radius", 1.0))
    elif typ == "Cube":
        p = gprims.cube(v("size", 2.0))
    elif typ in ("Cylinder", "Cylinder_1"):
        r = v("radius", 1.0)
        p = gprims.cylinder(v("radiusBottom", r) if typ == "Cylinder_1" else r, v("height", 2.0),
                            v("radiusTop", r) if typ == "Cylinder_1" else None)
    elif typ == "Cone":
        p = gprims.cone(v("radius", 1.0), v("height", 2.0))
    elif typ in ("Capsule", "Capsule_1"):
        p = gprims.capsule(v("radius", 0.5), v("height", 1.0))
    elif typ == "Plane":
        p = gprims.plane(v("width", 2.0), v("length", 2.0))
    else:
        return None
    for name in ("radius", "size", "height", "width", "length", "radiusTop", "radiusBottom"):
        if prim.GetAttribute(name) and float(rd.value(prim, name, 0.0)) < 0:
            rd.error(prim, name, f"must not be negative, got {rd.value(prim, name)}")
    axis = str(rd.value(prim, "axis", "Z")) if prim.GetAttribute("axis") else "Z"
    if axis not in ("X", "Y", "Z"):
        rd.error(prim, "axis", f"must be X, Y or Z, got {axis!r}")
    p = gprims.to_axis(p, axis)
    ds = bool(rd.value(prim, "doubleSided", False))
    return Polys(p.points, p.counts, p.indices, (p.corner_normals, "faceVarying"), double_sided=ds)


def _mesh_polys(rd: Reader, prim) -> Polys | None:
    mesh, t = UsdGeom.Mesh(prim), rd.time
    points = mesh.GetPointsAttr().Get(t)
    counts = mesh.GetFaceVertexCountsAttr().Get(t)
    if points is not None and counts is not None:            # before the indices and any copy
        limits.check_bytes(len(counts) * limits.BYTES_PER_FACE + len(points) * limits.BYTES_PER_VERTEX,
                           rd.file, str(prim.GetPath()), "faceVertexCounts", f"{len(counts):.3g} faces")
    indices = mesh.GetFaceVertexIndicesAttr().Get(t)
    if points is None or counts is None or indices is None or len(points) == 0:
        return None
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
    authored = set(prim.GetAuthoredPropertyNames())       # one call, instead of one per attribute
    normals = primvar(rd, prim, "normals") if "primvars:normals" in authored else None
    if normals is None and "normals" in authored:
        v = mesh.GetNormalsAttr().Get(t)
        if v is not None and len(v):
            a = np.asarray(v, np.float64).reshape(-1, 3)
            if not np.all(np.isfinite(a)):
                rd.error(prim, "normals", "value is not finite (NaN or Inf)")
            normals = (a, str(mesh.GetNormalsInterpolation()))
    holes = mesh.GetHoleIndicesAttr().Get(t) if "holeIndices" in authored else None
    smooth = "subdivisionScheme" not in authored or str(mesh.GetSubdivisionSchemeAttr().Get(t)) != "none"
    if smooth and normals is not None:
        # USD: a subdivided surface defines its own normals; authored ones are ignored (as Storm)
        rd.warn("subdivision surfaces whose authored normals are ignored (USD: the surface defines its own; "
                "subdivisionScheme = \"none\" keeps them)", prim)
        normals = None
    return Polys(P, counts, indices, normals,
                 left_handed="orientation" in authored and mesh.GetOrientationAttr().Get(t) == UsdGeom.Tokens.leftHanded,
                 smooth=smooth,
                 holes=None if holes is None else np.asarray(holes, np.int64),
                 double_sided="doubleSided" in authored and bool(mesh.GetDoubleSidedAttr().Get(t)),
                 authored=frozenset(authored))


def _by_interpolation(rd, prim, attr, values, interp, n_points, face_of_corner, point_of_corner):
    """Index into `values` for each face-vertex corner; None (with a warning: the caller's
    fallback applies, as in Storm) when there are fewer values than the interpolation needs."""
    n_corners, n_faces = len(point_of_corner), int(face_of_corner.max()) + 1 if len(face_of_corner) else 0
    need = {"constant": 1, "uniform": n_faces, "vertex": n_points, "varying": n_points,
            "faceVarying": n_corners}.get(interp)
    if need is None:
        rd.error(prim, attr, f"unknown interpolation {interp!r}")
    if len(values) < need:
        rd.warn("primvars with fewer values than their interpolation needs (ignored, as in Storm)", prim,
                f"{attr}: {len(values)} values, {interp} needs {need}")
        return None
    if interp == "constant":
        return np.zeros(n_corners, np.int64)
    if interp == "uniform":
        return face_of_corner.astype(np.int64)
    if interp in ("vertex", "varying"):
        return point_of_corner.astype(np.int64, copy=False)
    return np.arange(n_corners)


def _triangles_only(polys: Polys) -> bool:
    return (polys.holes is None or not len(polys.holes)) and bool(np.all(polys.counts == 3))


def _triangulate(polys: Polys):
    """Fan triangulation, holes skipped: (corners of each triangle (T, 3), face of each
    triangle, face of each face-vertex corner)."""
    counts = polys.counts
    n_faces = len(counts)
    if _triangles_only(polys):                                                   # triangles already
        corner_tri = np.arange(3 * n_faces, dtype=np.int64).reshape(-1, 3)
        face = np.arange(n_faces)
        return corner_tri, face, np.repeat(face, 3)
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    keep = counts >= 3
    if polys.holes is not None and len(polys.holes):
        h = polys.holes
        keep[h[(h >= 0) & (h < n_faces)]] = False
    n_tri = np.where(keep, counts - 2, 0)
    face_of_tri = np.repeat(np.arange(n_faces), n_tri)
    k = np.arange(n_tri.sum()) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)     # fan step 0..
    base = offsets[face_of_tri]
    corner_tri = np.stack([base, base + k + 1, base + k + 2], axis=1)          # corner indices
    return corner_tri, face_of_tri, np.repeat(np.arange(n_faces), counts)


def _normals(rd: Reader, prim, polys: Polys, corner_tri, face_of_tri, face_of_corner):
    """(unit normals in the prim's space, index into them per corner): authored, else computed
    (area-weighted: they follow any linear map by its cofactor matrix, so computing them
    before the transform gives the world-space area-weighted normals)."""
    P, indices, n_faces = polys.points, polys.indices, len(polys.counts)
    if polys.normals is not None:
        vals, interp = polys.normals
        n_vals = vals[:, :3]
        n_idx = _by_interpolation(rd, prim, "normals", vals, interp, len(P), face_of_corner, indices)
    if polys.normals is None or n_idx is None:
        tri_pts = P[indices[corner_tri]]
        face_n = cross(tri_pts[:, 1] - tri_pts[:, 0], tri_pts[:, 2] - tri_pts[:, 0])
        per_face = np.zeros((n_faces, 3))
        np.add.at(per_face, face_of_tri, face_n)
        if not polys.smooth:
            n_vals, n_idx = per_face, face_of_corner.astype(np.int64)
        else:
            # each face's normal added to every point of the face: independent of triangulation
            n_vals = np.zeros((len(P), 3))
            np.add.at(n_vals, indices, per_face[face_of_corner])
            n_idx = indices
    return unit(n_vals), n_idx


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b of (N, 3) arrays (np.cross costs ten times more on small arrays)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def unit(v: np.ndarray) -> np.ndarray:
    """Rows made unit length; zero rows stay zero."""
    length = np.sqrt(np.einsum("ij,ij->i", v, v))[:, None]
    return np.where(length > 0, v / np.where(length > 0, length, 1), 0.0)


def flatten(rd: Reader, prim, polys: Polys, mats: Materials, default_shading) -> LocalMesh | None:
    """One gprim's triangles in its own space, one vertex per distinct (point, normal, colour,
    material); None if it has no triangles."""
    corner_tri, face_of_tri, face_of_corner = _triangulate(polys)
    if len(corner_tri) == 0:
        return None
    if polys.left_handed:
        corner_tri = corner_tri[:, [0, 2, 1]]
    if polys.normals is None and polys.smooth:
        n_vals, n_idx = None, polys.indices          # smooth normals: computed in world space by finish()
    else:
        n_vals, n_idx = _normals(rd, prim, polys, corner_tri, face_of_tri, face_of_corner)
    face_mat, corner_col = _face_materials(rd, prim, mats, len(polys.points), polys.indices,
                                           face_of_corner, len(polys.counts),
                                           polys.authored is None or "primvars:displayColor" in polys.authored)
    corner_uv = _corner_uv(rd, prim, mats, face_mat, face_of_corner, len(polys.points), polys.indices)
    uv_idx = None
    if corner_uv is not None:
        uv_vals, uv_idx = unique_rows(corner_uv)
    col_idx = None
    if corner_col is not None:
        col_vals, col_idx = unique_rows(corner_col)
    indices = polys.indices
    shading = int(token(rd, prim, "clshade:shading", ShadingMode, default_shading)
                  if polys.authored is None or "clshade:shading" in polys.authored else default_shading)
    if col_idx is None and uv_idx is None and n_idx is indices and (len(face_mat) == 0 or np.all(face_mat == face_mat[0])):
        # the common case: normals per point (or computed), one material: the points are the
        # vertices, no splitting needed
        m = int(face_mat[0]) if len(face_mat) else 0
        return LocalMesh(pos=polys.points, nrm=n_vals, col=None, vmat=m, tris=indices[corner_tri], tmat=m,
                         shading=shading, double_sided=polys.double_sided, path=str(prim.GetPath()),
                         **({} if n_vals is not None or _triangles_only(polys) else
                            dict(n_faces=len(polys.counts), face_of_tri=face_of_tri, corner_vertex=indices,
                                 face_of_corner=face_of_corner)))
    if n_vals is None:          # vertices will be split: smooth normals shared across the splits, now
        n_vals, n_idx = _normals(rd, prim, polys, corner_tri, face_of_tri, face_of_corner)
    corner_mat = face_mat[face_of_corner]
    key_cols = [indices, n_idx] + [x for x in (col_idx, uv_idx) if x is not None] + [corner_mat]
    used = np.unique(corner_tri.ravel())
    keys = np.stack([c[used] for c in key_cols], axis=1)
    uniq, inverse = unique_rows(keys)
    corner_to_vertex = np.full(len(indices), -1, np.int64)
    corner_to_vertex[used] = inverse
    first_corner = np.zeros(len(uniq), np.int64)
    first_corner[inverse] = used
    return LocalMesh(
        pos=polys.points[indices[first_corner]], nrm=n_vals[n_idx[first_corner]],
        col=(col_vals[col_idx[first_corner]].astype(np.float32) if col_idx is not None
             else np.zeros((len(uniq), 3), np.float32)),
        vmat=corner_mat[first_corner].astype(np.int32), tris=corner_to_vertex[corner_tri],
        tmat=face_mat[face_of_tri].astype(np.int32), shading=shading,
        double_sided=polys.double_sided, path=str(prim.GetPath()),
        uv=None if uv_idx is None else uv_vals[uv_idx[first_corner]].astype(np.float32))


def _corner_uv(rd: Reader, prim, mats: Materials, face_mat, face_of_corner, n_points, indices):
    """st per face-vertex corner (C, 2) where a face's material is textured (each material's
    own st primvar), else None."""
    textured = [int(m) for m in np.unique(face_mat) if int(m) in mats.slots]
    if not textured:
        return None
    uv = np.zeros((len(indices), 2))
    for m in textured:
        name = st_name(mats.slots[m])
        if name is None:                   # its textures' st are constants: no primvar read
            continue
        pv = primvar(rd, prim, name)
        idx = None if pv is None or not len(pv[0]) else _by_interpolation(
            rd, prim, f"primvars:{name}", pv[0], pv[1], n_points, face_of_corner, indices)
        if idx is None:
            mats.missing_st.setdefault(m, (prim, f"primvars:{name}"))    # said if the texture is read
            continue
        vals = pv[0][:, :2] if pv[0].shape[1] >= 2 else np.c_[pv[0][:, :1], np.zeros(len(pv[0]))]
        sel = (face_mat == m)[face_of_corner]
        uv[sel] = vals[idx][sel]
    return uv


def _face_materials(rd: Reader, prim, mats: Materials, n_points, indices, face_of_corner, n_faces,
                    has_display_color=True):
    """(material per face, colour per face-vertex corner (C, 3) or None): GeomSubsets of family
    materialBind, else the gprim's binding, else displayColor, else OpenGL's default material.
    Corner colours serve the materials whose colours come from a primvar (unbound faces with a
    varying displayColor; a diffuseColor fed by a UsdPrimvarReader)."""
    t = rd.time
    mesh_mat = mats.bound(prim)
    face_mat = np.full(n_faces, -1 if mesh_mat is None else mesh_mat, np.int64)
    claimed = np.zeros(n_faces, bool)             # overlapping subsets: the first that lists a face wins (Storm)
    for subset in UsdShade.MaterialBindingAPI(prim).GetMaterialBindSubsets():
        m = mats.bound(subset.GetPrim())
        ids = np.asarray(subset.GetIndicesAttr().Get(t) or [], np.int64)
        if len(ids) and (ids.min() < 0 or ids.max() >= n_faces):
            rd.error(subset.GetPrim(), "indices", f"face index out of range for {n_faces} faces")
        ids = ids[~claimed[ids]]
        claimed[ids] = True
        if m is not None:
            face_mat[ids] = m

    corner_col = None

    def corner_values(name, fallback):
        """The primvar per corner, or the fallback where the mesh has none (None: no fallback)."""
        pv = primvar(rd, prim, name)
        if pv is None or not len(pv[0]):
            return None if fallback is None else np.tile(np.asarray(fallback, np.float64)[:3], (len(indices), 1))
        vals = np.repeat(pv[0][:, :1], 3, axis=1) if pv[0].shape[1] < 3 else pv[0][:, :3]
        idx = _by_interpolation(rd, prim, f"primvars:{name}", pv[0], pv[1], n_points, face_of_corner, indices)
        if idx is None:
            return None if fallback is None else np.tile(np.asarray(fallback, np.float64)[:3], (len(indices), 1))
        return vals[idx]

    for m, spec in mats.primvar.items():
        faces = face_mat == m
        if np.any(faces) and spec.name != "displayColor (per vertex)":
            corner_col = np.zeros((len(indices), 3)) if corner_col is None else corner_col
            sel = faces[face_of_corner]
            corner_col[sel] = corner_values(spec.name, spec.fallback)[sel] * spec.scale

    if np.any(face_mat < 0):
        dc = primvar(rd, prim, "displayColor") if has_display_color else None
        if dc is not None and len(dc[0]) and _by_interpolation(rd, prim, "primvars:displayColor", dc[0], dc[1], n_points,
                                                               face_of_corner, indices) is None:
            dc = None                                              # the default material, as Storm
        if dc is not None and len(dc[0]) and dc[1] in ("constant", "uniform"):
            face_col = dc[0][0:1, :3].repeat(n_faces, 0) if dc[1] == "constant" else dc[0][:n_faces, :3]
            for f in np.nonzero(face_mat < 0)[0]:
                c = tuple(float(x) for x in face_col[f])
                face_mat[f] = mats.add(mats.display_color(c))
        elif dc is not None and len(dc[0]):
            vc = mats.add(mats.display_color(BLACK, vertex_color=True), VERTEX_DISPLAY_COLOR)
            sel = (face_mat < 0)[face_of_corner]
            corner_col = np.zeros((len(indices), 3)) if corner_col is None else corner_col
            corner_col[sel] = corner_values("displayColor", None)[sel]
            face_mat[face_mat < 0] = vc
        face_mat[face_mat < 0] = mats.add(mats.fallback)
    return face_mat, corner_col
