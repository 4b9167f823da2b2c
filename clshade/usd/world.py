"""The scene's triangles in world space: every flattened gprim placed by its (instance)
matrices in one batched pass (numpy calls per mesh cost more than the arithmetic)."""

from __future__ import annotations

import numpy as np

from ..scene import limits
from .mesh import LocalMesh, cross, unit


class MeshOut:
    """The scene's triangles, gathered gprim by gprim (and instance by instance) and placed in
    world space all at once by ``finish``: points p M, normals n (M^-1)^T renormalised, the
    winding turned where det M < 0 (one batched pass instead of numpy calls per mesh)."""

    def __init__(self, file: str = ""):
        self.items = []                                       # (LocalMesh, (K, 4, 4) matrices)
        self.paths = []
        self.file = file
        self.need = 0                                         # bytes the placed triangles will take

    def add(self, local: LocalMesh, matrices: np.ndarray):
        k = len(matrices)
        self.need += k * (limits.BYTES_PER_INSTANCE + len(local.pos) * limits.BYTES_PER_VERTEX
                          + len(local.tris) * limits.BYTES_PER_TRIANGLE)
        limits.check_bytes(self.need, self.file, local.path, "", f"{len(self.paths) + k:.3g} placed gprims "
                           "(with their instances)")
        self.items.append((local, np.asarray(matrices, np.float64).reshape(-1, 4, 4)))
        self.paths.extend([local.path] * len(self.items[-1][1]))

    def finish(self) -> dict:
        """The SceneBuffers geometry fields."""
        if not self.items:
            z3 = np.zeros((0, 3))
            return dict(positions=z3, normals=z3.astype(np.float32), colors=z3.astype(np.float32),
                        uv=np.zeros((0, 2), np.float32),
                        vertex_material=np.zeros(0, np.int32), triangles=np.zeros((0, 3), np.int32),
                        tri_material=np.zeros(0, np.int32), tri_shading=np.zeros(0, np.uint8),
                        tri_double_sided=np.zeros(0, np.uint8), tri_prim=np.zeros(0, np.int32))
        locals_ = [lm for lm, Ms in self.items for _ in range(len(Ms))]
        M = np.concatenate([Ms for _, Ms in self.items])                      # (K, 4, 4), one per draw
        nv = np.array([len(lm.pos) for lm in locals_])
        nt = np.array([len(lm.tris) for lm in locals_])
        draw_of_v, draw_of_t = np.repeat(np.arange(len(M)), nv), np.repeat(np.arange(len(M)), nt)
        A, t = M[:, :3, :3], M[:, 3, :3]
        det = np.linalg.det(A)
        invertible = det != 0
        normal_m = A.copy()
        normal_m[invertible] = np.transpose(np.linalg.inv(A[invertible]), (0, 2, 1))
        P = np.concatenate([lm.pos for lm in locals_])
        N = np.concatenate([lm.nrm if lm.nrm is not None else np.zeros_like(lm.pos) for lm in locals_])
        pos = _rows_times(P, A, draw_of_v) + t[draw_of_v]
        first_v = np.concatenate([[0], np.cumsum(nv)[:-1]])
        tris = np.concatenate([lm.tris for lm in locals_]) + first_v[draw_of_t][:, None]
        flip = det[draw_of_t] < 0
        tris[flip] = tris[flip][:, [0, 2, 1]]
        N = _rows_times(N, normal_m, draw_of_v)
        deferred = [d for d, lm in enumerate(locals_) if lm.nrm is None]
        if deferred:
            self._smooth_normals(N, pos, tris, deferred, locals_, nt, first_v)
        nrm = unit(N).astype(np.float32)
        return dict(
            positions=pos, normals=nrm, colors=_per_vertex(locals_, "col", nv, 3),
            uv=_per_vertex(locals_, "uv", nv, 2, empty=True),
            vertex_material=_per_element(locals_, "vmat", nv),
            triangles=tris.astype(np.int32), tri_material=_per_element(locals_, "tmat", nt),
            tri_shading=np.repeat(np.array([lm.shading for lm in locals_], np.uint8), nt),
            tri_double_sided=np.repeat(np.array([lm.double_sided for lm in locals_], np.uint8), nt),
            tri_prim=draw_of_t.astype(np.int32))                  # each draw's path is in self.paths

    @staticmethod
    def _smooth_normals(N, pos, tris, deferred, locals_, nt, first_v):
        """Smooth normals of every deferred draw at once, in world space with the final winding:
        each polygon's area-weighted normal (its triangles' cross products summed) added to
        every point of the polygon, so the result does not depend on the triangulation."""
        is_tri = np.zeros(len(locals_), bool)                     # meshes of triangles: each its own face
        tri_meshes = [d for d in deferred if locals_[d].face_of_tri is None]
        is_tri[tri_meshes] = True
        if tri_meshes:
            T = tris[np.repeat(is_tri, nt)]
            face_n = cross(pos[T[:, 1]] - pos[T[:, 0]], pos[T[:, 2]] - pos[T[:, 0]])
            for k in range(3):
                np.add.at(N, T[:, k], face_n)
        deferred = [d for d in deferred if not is_tri[d]]
        if not deferred:
            return
        dl = [locals_[d] for d in deferred]
        n_faces = np.array([lm.n_faces for lm in dl])
        face_base = np.concatenate([[0], np.cumsum(n_faces)[:-1]]).astype(np.int64)
        is_deferred = np.zeros(len(locals_), bool)
        is_deferred[deferred] = True
        T = tris[np.repeat(is_deferred, nt)]                      # their triangles, in draw order
        nt_d = np.array([len(lm.face_of_tri) for lm in dl])
        nc_d = np.array([len(lm.corner_vertex) for lm in dl])
        tri_face = np.concatenate([lm.face_of_tri for lm in dl]) + np.repeat(face_base, nt_d)
        corner_v = np.concatenate([lm.corner_vertex for lm in dl]) + np.repeat(first_v[deferred], nc_d)
        corner_face = np.concatenate([lm.face_of_corner for lm in dl]) + np.repeat(face_base, nc_d)
        face_n = np.zeros((int(n_faces.sum()), 3))
        np.add.at(face_n, tri_face, cross(pos[T[:, 1]] - pos[T[:, 0]], pos[T[:, 2]] - pos[T[:, 0]]))
        np.add.at(N, corner_v, face_n[corner_face])


def _per_element(locals_, attr: str, counts: np.ndarray) -> np.ndarray:
    """(sum counts,) int32 of each mesh's array, or its one value repeated."""
    values = [getattr(lm, attr) for lm in locals_]
    if all(isinstance(v, int) for v in values):
        return np.repeat(np.array(values, np.int32), counts)
    return np.concatenate([np.full(n, v, np.int32) if isinstance(v, int) else np.asarray(v, np.int32)
                           for v, n in zip(values, counts)])


def _per_vertex(locals_, attr: str, nv: np.ndarray, cols: int, empty: bool = False) -> np.ndarray:
    """(V, cols) float32 of each mesh's per-vertex array (zeros where it has none); where no
    mesh has one, zeros, or with ``empty`` (0, cols)."""
    if all(getattr(lm, attr) is None for lm in locals_):
        return np.zeros((0 if empty else int(nv.sum()), cols), np.float32)
    return np.concatenate([np.zeros((n, cols), np.float32) if getattr(lm, attr) is None else getattr(lm, attr)
                           for lm, n in zip(locals_, nv)]).astype(np.float32)


def _rows_times(rows: np.ndarray, matrices: np.ndarray, which: np.ndarray, chunk: int = 1 << 18) -> np.ndarray:
    """rows[v] @ matrices[which[v]] for every v, in chunks (the gathered (V, 3, 3) matrices of
    a million meshes would take more memory than the scene)."""
    out = np.empty_like(rows)
    for a in range(0, len(rows), chunk):
        b = min(a + chunk, len(rows))
        out[a:b] = np.einsum("vi,vij->vj", rows[a:b], matrices[which[a:b]])
    return out
