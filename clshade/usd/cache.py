"""What the frames of a range share: the opened stage, and the lights that do not vary.

A range renders one stage at many time codes. ``RangeCache`` opens it once (with its variants,
session layer and mask) and keeps each light whose attributes and transform, its ancestors'
included, USD says cannot vary over time (``ValueMightBeTimeVarying``,
``TransformMightBeTimeVarying``), so a later frame reads only what moves: transforms, points,
the lights that move, the camera. One cache serves one range in one thread.
"""

from __future__ import annotations

from pxr import UsdGeom


class RangeCache:
    def __init__(self):
        self.stages: dict = {}            # (path, session layer, mask, variants) -> (stage, composition warnings)
        self.lights: dict = {}            # light prim path -> its Light (static lights only)
        self._static: dict = {}           # prim path -> whether nothing of it varies

    def clear(self) -> None:
        """Let go of the stages: USD keeps a layer that is still open and would give its old
        contents to the next open of the same file, changed or not."""
        self.stages.clear()
        self.lights.clear()
        self._static.clear()

    def stage(self, key: tuple, open_stage):
        if key not in self.stages:
            self.stages[key] = open_stage()
        return self.stages[key]

    def static(self, prim) -> bool:
        """Whether no attribute of ``prim`` and no transform above it can vary over time."""
        path = prim.GetPath()
        if path not in self._static:
            own = not any(a.ValueMightBeTimeVarying() for a in prim.GetAttributes())
            p, xform = prim, True
            while xform and p and p.GetPath() != p.GetStage().GetPseudoRoot().GetPath():
                x = UsdGeom.Xformable(p)
                xform = not (x and x.TransformMightBeTimeVarying())
                p = p.GetParent()
            vis = UsdGeom.Imageable(prim)
            self._static[path] = own and xform and not (vis and vis.GetVisibilityAttr().ValueMightBeTimeVarying())
        return self._static[path]

    def light(self, prim, read):
        """The prim's Light, read once where it is static, else every frame."""
        if not self.static(prim):
            return read()
        key = prim.GetPath()
        if key not in self.lights:
            self.lights[key] = read()
        return self.lights[key]
