"""What the frames of a range share: the opened stage, and what does not vary over it.

A range renders one stage at many time codes. ``RangeCache`` opens it once (with its variants,
session layer and mask) and keeps what USD says cannot vary over time
(``ValueMightBeTimeVarying``, ``TransformMightBeTimeVarying``), so that a later frame reads only
what moves (transforms, points, the lights and materials that vary, the camera):

- a light whose attributes and transform, its ancestors' included, are static;
- a material whose network is static: its record (its inputs read, its textures' means);
- a gprim whose own attributes, subsets and materials are static: its triangles in its own
  space (usd/mesh.py LocalMesh), placed again each frame by that frame's transforms;
- the textures of the same texture slots (the same images, bindings and materials' count):
  their texels, which the renderer then keeps on the device from frame to frame.

A kept read is ``Recorded``: its value with the warnings it gave and the images it read (or
failed to), said and noted again each frame it serves, so every frame's scene is the one a
fresh load gives. One cache serves one range in one thread.
"""

from __future__ import annotations

from dataclasses import dataclass

from pxr import Usd, UsdGeom


NOTED = ("images", "failed_images")     # what usd/images.py notes on the Reader: read, and said to fail


@dataclass(frozen=True)
class Recorded:
    value: object
    warnings: tuple             # (kind, prim, detail) of each Reader.warn while it was read
    noted: tuple                # (the Reader's set of NOTED, what reading it added), each


def record(rd, compute) -> Recorded:
    """compute(), with what it said and noted."""
    said: list = []
    rd.recordings.append(said)
    before = [set(rd.__dict__.get(name, ())) for name in NOTED]
    try:
        value = compute()
    finally:
        rd.recordings.pop()                   # (nested: the innermost is the last)
    added = ((name, frozenset(set(rd.__dict__.get(name, ())) - b)) for name, b in zip(NOTED, before))
    return Recorded(value, tuple(said), tuple((name, a) for name, a in added if a))


def replay(rd, kept: Recorded):
    """The kept value, its warnings said and its notes noted again in this frame."""
    for call in kept.warnings:
        rd.warn(*call)
    for name, added in kept.noted:
        rd.__dict__.setdefault(name, set()).update(added)
    return kept.value


def remembered(rd, store: dict, key, compute):
    """compute(), read once a range: recorded into ``store`` under ``key`` the first time, replayed
    from it after."""
    if key in store:
        return replay(rd, store[key])
    kept = store[key] = record(rd, compute)
    return kept.value


class RangeCache:
    def __init__(self, meshes: bool = True):
        self.stages: dict = {}            # (path, session layer, mask, variants) -> (stage, composition warnings)
        self.lights: dict = {}            # light prim path -> its Light (static lights only)
        self.materials: dict = {}         # material prim path -> Recorded MaterialRecord (static ones)
        self.keep_meshes = meshes         # False for one frame: nothing to share, memory kept low
        self.meshes: dict = {}            # (gprim key, default shading) -> Recorded usd.mesh.Flattened
        self.textures: dict = {}          # (the materials' texture slots, their count) -> Recorded Textures
        self._static: dict = {}           # prim path -> whether nothing of it varies
        self._own: dict = {}              # prim path -> the names of its own attributes that may vary

    def clear(self) -> None:
        """Let go of the stages: USD keeps a layer that is still open and would give its old
        contents to the next open of the same file, changed or not."""
        for d in (self.stages, self.lights, self.materials, self.meshes, self.textures, self._static, self._own):
            d.clear()

    def stage(self, key: tuple, open_stage):
        if key not in self.stages:
            self.stages[key] = open_stage()
        return self.stages[key]

    def _varying(self, prim) -> frozenset:
        """The names of ``prim``'s own attributes that can vary over time."""
        path = prim.GetPath()
        if path not in self._own:
            self._own[path] = frozenset(a.GetName() for a in prim.GetAttributes() if a.ValueMightBeTimeVarying())
        return self._own[path]

    def own_static(self, prim) -> bool:
        """Whether no attribute of ``prim`` itself can vary over time."""
        return not self._varying(prim)

    def static(self, prim) -> bool:
        """Whether no attribute of ``prim``, its visibility and no transform above it can vary."""
        path = prim.GetPath()
        if path not in self._static:
            p, xform = prim, True
            while xform and p and p.GetPath() != p.GetStage().GetPseudoRoot().GetPath():
                x = UsdGeom.Xformable(p)
                xform = not (x and x.TransformMightBeTimeVarying())
                p = p.GetParent()
            self._static[path] = self.own_static(prim) and xform
        return self._static[path]

    def gprim_static(self, prim) -> bool:
        """Whether a gprim's triangles in its own space are fixed: its attributes (but its
        visibility, which the walk reads each frame) and its children's (GeomSubsets) static.
        Its transform may move; its materials are checked apart."""
        return self._varying(prim) <= {"visibility"} and all(self.own_static(c) for c in prim.GetAllChildren())

    def network_static(self, prim) -> bool:
        """Whether no attribute of a material's prims, nor of the prims they connect to outside
        it, can vary over time."""
        seen, todo = set(), [prim]
        while todo:
            root = todo.pop()
            for p in Usd.PrimRange(root):
                if p.GetPath() in seen:
                    continue
                seen.add(p.GetPath())
                if not self.own_static(p):
                    return False
                for a in p.GetAttributes():
                    for source in (a.GetConnections() if a.HasAuthoredConnections() else ()):
                        target = prim.GetStage().GetPrimAtPath(source.GetPrimPath())
                        if target and not target.GetPath().HasPrefix(root.GetPath()):
                            todo.append(target)
        return True

    def light(self, prim, read):
        """The prim's Light, read once where it is static, else every frame."""
        if not self.static(prim):
            return read()
        key = prim.GetPath()
        if key not in self.lights:
            self.lights[key] = read()
        return self.lights[key]


@dataclass(frozen=True)
class Flattened:
    """A gprim's triangles kept over a range, with the materials they use as the frame that read
    them had them."""
    local: object               # usd/mesh.py LocalMesh, or None: nothing to draw
    keys: tuple                 # Materials.keys of the indices it was handed, in the order handed out
    indices: tuple              # those indices, in the frame that read it
    missing_st: tuple           # ((index, (mesh, primvar name)), ...) that reading it noted
    paths: tuple                # ((material path, index or None), ...) that reading it bound first


def flattened(cache, rd, mats, prim, shading, flatten):
    """The gprim's LocalMesh (or None), by ``flatten()`` or as kept from an earlier frame of the
    range where the gprim and its materials are static."""
    if cache is None or not cache.keep_meshes or not cache.gprim_static(prim):
        return flatten()
    key = (prim.GetPath(), shading)
    if key in cache.meshes:
        return _again(rd, mats, replay(rd, cache.meshes[key]))
    trail, noted, bound = [], set(mats.missing_st), set(mats.by_path)
    mats.trails.append(trail)
    try:
        kept = record(rd, flatten)
    finally:
        mats.trails.pop()
    used = tuple(dict.fromkeys(trail))
    if not any(i in mats.varying for i in used):
        cache.meshes[key] = Recorded(
            Flattened(kept.value, tuple(mats.keys[i] for i in used), used,
                      tuple((i, v) for i, v in mats.missing_st.items() if i not in noted),
                      tuple((p, i) for p, i in mats.by_path.items() if p not in bound)),
            kept.warnings, kept.noted)
    return kept.value


def _again(rd, mats, f: Flattened):
    """A kept LocalMesh in this frame: its materials added as a fresh read would add them, in the
    order it was handed them, and its material indices mapped onto this frame's."""
    import dataclasses
    import numpy as np
    new = {old: mats.again(key) for old, key in zip(f.indices, f.keys)}
    for old, where in f.missing_st:
        mats.missing_st.setdefault(new[old], where)
    for path, old in f.paths:                     # a later gprim bound to one of them finds it read
        mats.by_path.setdefault(path, None if old is None else new[old])
    local = f.local
    if local is None or all(old == n for old, n in new.items()):
        return local
    lookup = np.arange(max(new) + 1, dtype=np.int64)
    lookup[list(new)] = list(new.values())

    def mapped(m):
        return int(lookup[m]) if isinstance(m, (int, np.integer)) else lookup[m].astype(m.dtype)
    return dataclasses.replace(local, vmat=mapped(local.vmat), tmat=mapped(local.tmat))


def textures(cache, rd, slots: dict, n_materials: int, build):
    """build() (texture_slots.build_textures of ``slots``), or the Textures an earlier frame of
    the range built from the same slots."""
    if cache is None or not cache.keep_meshes:
        return build()
    key = (tuple(sorted((m, tuple(sorted(s.items()))) for m, s in slots.items())), n_materials)
    return remembered(rd, cache.textures, key, build)
