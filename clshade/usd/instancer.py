"""UsdGeom.PointInstancer: which prototype each instance draws, and where."""

from __future__ import annotations

import numpy as np
from pxr import Gf, UsdGeom

from ..scene import limits
from .reader import Reader


def instances(rd: Reader, prim, placements: int = 1) -> list:
    """[(prototype prim, (K, 4, 4) float64 row-vector matrices from the prototype root's parent
    space to the instancer's space)], one entry per prototype that has instances. The matrices
    are ``ComputeInstanceTransformsAtTime`` (positions, orientations, scales, the prototype
    root's own transform), with ``invisibleIds`` and inactive ids masked out. ``placements``: how
    many times the instancer itself is drawn (nested instancers): the instances' matrices,
    times that, are checked against the memory budget before they are made (scene/limits.py)."""
    pi = UsdGeom.PointInstancer(prim)
    targets = pi.GetPrototypesRel().GetTargets()
    protos = [prim.GetStage().GetPrimAtPath(t) for t in targets]
    ids = pi.GetProtoIndicesAttr().Get(rd.time)
    if ids is None or not protos or pi.GetPositionsAttr().Get(rd.time) is None:
        rd.warn("PointInstancers without prototypes, protoIndices or positions (not drawn, as in Storm)", prim)
        return []
    if not len(ids):
        return []
    limits.check_bytes(len(ids) * placements * limits.BYTES_PER_INSTANCE, rd.file, str(prim.GetPath()),
                       "protoIndices", f"{len(ids) * placements:.3g} instances")
    ids = np.asarray(ids, np.int64)
    if ids.min() < 0 or ids.max() >= len(protos):
        bad = int(ids[(ids < 0) | (ids >= len(protos))][0])
        rd.error(prim, "protoIndices", f"index {bad} is out of range for {len(protos)} prototypes")
    for name in ("positions", "orientations", "scales"):
        rd.value(prim, name)                                        # finite, or refused
    xf = pi.ComputeInstanceTransformsAtTime(rd.time, rd.time, UsdGeom.PointInstancer.IncludeProtoXform,
                                            UsdGeom.PointInstancer.IgnoreMask)
    if xf is None or len(xf) != len(ids):
        xf = _lenient_transforms(rd, pi, protos, ids)
    if xf is None:
        return []
    matrices = np.array(xf, np.float64).reshape(-1, 4, 4)
    mask = pi.ComputeMaskAtTime(rd.time)
    keep = np.asarray(mask, bool) if mask is not None and len(mask) else np.ones(len(ids), bool)
    out = []
    for k, proto in enumerate(protos):
        sel = keep & (ids == k)
        if np.any(sel) and proto:
            out.append((proto, matrices[sel]))
    return out


def _lenient_transforms(rd: Reader, pi, protos, ids):
    """Instance transforms where the arrays disagree in length (USD gives none; Storm draws the
    first len(protoIndices) positions): scale, then orientation, then position, after the
    prototype root's own transform; an orientations or scales array of another length is
    left out. None (with a warning) where there are fewer positions than instances."""
    t, n = rd.time, len(ids)
    positions = pi.GetPositionsAttr().Get(t)
    if positions is None or len(positions) < n:
        rd.warn("PointInstancers with fewer positions than protoIndices (not drawn)", pi.GetPrim())
        return None
    rd.warn("PointInstancers whose arrays differ in length (the first len(protoIndices) used, as Storm)",
            pi.GetPrim())
    orient = pi.GetOrientationsAttr().Get(t)
    scales = pi.GetScalesAttr().Get(t)
    out = []
    for k in range(n):
        m = Gf.Matrix4d(1.0)
        if scales is not None and len(scales) == n:
            m = m * Gf.Matrix4d().SetScale(Gf.Vec3d(scales[k]))
        if orient is not None and len(orient) == n:
            m = m * Gf.Matrix4d().SetRotate(Gf.Quatd(orient[k]))
        m = m * Gf.Matrix4d().SetTranslate(Gf.Vec3d(positions[k]))
        proto = protos[int(ids[k])]
        local = UsdGeom.Xformable(proto).GetLocalTransformation(t) if proto and UsdGeom.Xformable(proto) else Gf.Matrix4d(1.0)
        out.append(local * m)
    return out
