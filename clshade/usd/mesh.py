"""UsdGeom.Mesh -> world-space triangles, split into vertices wherever a normal, colour or
material differs."""

from __future__ import annotations

import numpy as np
from pxr import UsdGeom, UsdShade

from ..scene import Material, ShadingMode
from .materials import DEFAULT_MATERIAL, Materials
from .reader import Reader, token

BLACK = (0.0, 0.0, 0.0)


def primvar(rd, prim, name):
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


class MeshOut:
    def __init__(self):
        self.pos, self.nrm, self.col, self.vmat = [], [], [], []
        self.tris, self.tmat, self.tshade, self.tds = [], [], [], []
        self.paths, self.nv = [], 0


def flatten_mesh(rd: Reader, prim, mats: Materials, default_shading, out: MeshOut):
    """Append one mesh, in world space, to ``out``: triangles, and one vertex per distinct
    (point, normal, colour, material)."""
    mesh = UsdGeom.Mesh(prim)
    t = rd.time
    topology = _topology(rd, prim, mesh)
    if topology is None:
        return
    P, counts, indices = topology
    corner_tri, face_of_tri, face_of_corner = _triangulate(mesh, counts, t)
    if len(corner_tri) == 0:
        return
    n_faces = len(counts)
    M = rd.local_to_world(prim)
    flip = (mesh.GetOrientationAttr().Get(t) == UsdGeom.Tokens.leftHanded) != (np.linalg.det(M[:3, :3]) < 0)
    if flip:
        corner_tri = corner_tri[:, [0, 2, 1]]
    Pw = P @ M[:3, :3] + M[3, :3]
    n_vals, n_idx = _normals(rd, prim, mesh, M, P, Pw, indices, corner_tri, face_of_tri, face_of_corner, n_faces)
    face_mat, col_vals, col_idx = _face_materials(rd, prim, mats, len(P), indices, face_of_corner, n_faces)
    _emit(rd, prim, mesh, out, Pw, indices, corner_tri, face_of_tri, face_of_corner, face_mat,
          n_vals, n_idx, col_vals, col_idx, default_shading)


def _topology(rd: Reader, prim, mesh):
    """(points (N, 3), face vertex counts, face vertex indices), checked; None if empty."""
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
    return P, counts, indices


def _triangulate(mesh, counts, t):
    """Fan triangulation, holes skipped: (corners of each triangle (T, 3), face of each
    triangle, face of each face-vertex corner)."""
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
    return corner_tri, face_of_tri, np.repeat(np.arange(n_faces), counts)


def _normals(rd: Reader, prim, mesh, M, P, Pw, indices, corner_tri, face_of_tri, face_of_corner, n_faces):
    """(unit normals, index into them per corner): primvars:normals, normals, else computed."""
    t = rd.time
    normal_matrix = np.linalg.inv(M[:3, :3]).T if abs(np.linalg.det(M[:3, :3])) > 0 else M[:3, :3]

    normals = primvar(rd, prim, "normals")
    if normals is None and mesh.GetNormalsAttr().HasAuthoredValue():
        v = mesh.GetNormalsAttr().Get(t)
        if v is not None and len(v):
            a = np.asarray(v, np.float64).reshape(-1, 3)
            if not np.all(np.isfinite(a)):
                rd.error(prim, "normals", "value is not finite (NaN or Inf)")
            normals = (a, str(mesh.GetNormalsInterpolation()))
    if normals is not None:
        n_vals = normals[0][:, :3] @ normal_matrix          # row vectors: n' = n (M^-1)^T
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
    return np.where(length > 0, n_vals / np.where(length > 0, length, 1), 0.0), n_idx


def _face_materials(rd: Reader, prim, mats: Materials, n_points, indices, face_of_corner, n_faces):
    """(material per face, per-vertex display colours and their index per corner, or None):
    GeomSubsets of family materialBind, else the mesh's binding, else displayColor, else
    OpenGL's default material."""
    t = rd.time
    mesh_mat = mats.bound(prim)
    face_mat = np.full(n_faces, -1 if mesh_mat is None else mesh_mat, np.int64)
    for subset in UsdShade.MaterialBindingAPI(prim).GetMaterialBindSubsets():
        m = mats.bound(subset.GetPrim())
        ids = np.asarray(subset.GetIndicesAttr().Get(t) or [], np.int64)
        if len(ids) and (ids.min() < 0 or ids.max() >= n_faces):
            rd.error(subset.GetPrim(), "indices", f"face index out of range for {n_faces} faces")
        if m is not None:
            face_mat[ids] = m

    col_vals, col_idx = None, None
    if np.any(face_mat < 0):
        dc = primvar(rd, prim, "displayColor")
        if dc is not None and len(dc[0]):
            vals, interp = dc[0][:, :3], dc[1]
            idx = _by_interpolation(rd, prim, "primvars:displayColor", vals, interp, n_points, face_of_corner, indices)
            if interp in ("constant", "uniform"):
                face_col = vals[0:1].repeat(n_faces, 0) if interp == "constant" else vals[:n_faces]
                for f in np.nonzero(face_mat < 0)[0]:
                    c = tuple(float(x) for x in face_col[f])
                    face_mat[f] = mats.add(Material(ambient=c, diffuse=c, specular=BLACK, name=f"displayColor{c}"))
            else:
                col_vals, col_idx = vals, idx
                vc_mat = mats.add(Material(ambient=BLACK, diffuse=BLACK, specular=BLACK, vertex_color=True,
                                           name="displayColor (per vertex)"))
                face_mat[face_mat < 0] = vc_mat
        face_mat[face_mat < 0] = mats.add(DEFAULT_MATERIAL)
    return face_mat, col_vals, col_idx


def _emit(rd: Reader, prim, mesh, out: MeshOut, Pw, indices, corner_tri, face_of_tri, face_of_corner,
          face_mat, n_vals, n_idx, col_vals, col_idx, default_shading):
    """One vertex per distinct (point, normal, colour, material), appended to ``out``."""
    t = rd.time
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
    shading = token(rd, prim, "clshade:shading", ShadingMode, default_shading)
    out.tshade.append(np.full(len(corner_tri), int(shading), np.uint8))
    ds = bool(mesh.GetDoubleSidedAttr().Get(t))
    out.tds.append(np.full(len(corner_tri), int(ds), np.uint8))
    out.paths.append(str(prim.GetPath()))
    out.nv += len(uniq)
