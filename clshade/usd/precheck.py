"""What USD cannot be asked, refused before USD reads a scene (usd/reader.py open_stage calls
check_layer): text layers nested deeper than USD's parser can go, and value-clip templates of
more clip times than USD can list. Pure byte scanning, and Sdf for the layers that need a walk."""

from __future__ import annotations

import math
import os
import re

import numpy as np
from pxr import Sdf

from ..errors import SceneError


MAX_CLIP_TIMES = 1_000_000      # clip times a value-clip template may span (USD lists each one)


MAX_DEPTH = 10_000              # nested blocks of a text layer (USD's parser recurses: 10^5 crash it)


def check_layer(path: str) -> None:
    """What USD cannot be asked, in a text layer, refused before USD reads it: blocks nested
    deeper than MAX_DEPTH (USD's parser overflows its stack, SIGSEGV, at 10^5; 3*10^4 parse)
    and value-clip templates of more than MAX_CLIP_TIMES times (USD expands the template into
    every clip time while it composes the stage: 10^9 of them grow the process by 8 MB/s, inside
    one call that no signal handler can interrupt). The bytes are scanned as numbers (3 ms per
    MB); only a layer with a template's keys is walked. The text layers it names (sublayers,
    references, payloads: any ``@asset@`` that is a file beginning ``#usda``) are checked too,
    MAX_LAYERS at most; binary layers (.usdc) are not read."""
    _check_text_layer(path, set())


MAX_LAYERS = 1000
_ASSET = re.compile(rb"@([^@\n]+)@")


def _check_text_layer(path: str, seen: set) -> None:
    seen.add(os.path.realpath(path))
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError:
        return
    if not data.startswith(b"#usda"):
        return
    a = np.frombuffer(data, np.uint8)
    depth = np.cumsum((a == ord("{")).astype(np.int32) - (a == ord("}")))
    if len(depth) and depth.max() > MAX_DEPTH:
        line = data.count(b"\n", 0, int(np.argmax(depth > MAX_DEPTH))) + 1
        raise SceneError(path, "", "", f"line {line}: blocks nested more than {MAX_DEPTH} deep (prims within prims)")
    if b"templateEndTime" in data:
        _check_clip_templates(path)
    for m in _ASSET.finditer(data):
        name = os.fsdecode(m.group(1)).strip()
        if "://" in name or name.startswith("{") or len(seen) >= MAX_LAYERS:
            continue
        child = os.path.realpath(os.path.join(os.path.dirname(os.path.abspath(path)), name))
        if child in seen or not os.path.isfile(child):
            continue
        try:
            with open(child, "rb") as f:
                text = f.read(5) == b"#usda"
        except OSError:
            continue
        if text:
            _check_text_layer(child, seen)


def _check_clip_templates(path: str) -> None:
    layer = Sdf.Layer.FindOrOpen(str(path))
    stack = list(layer.pseudoRoot.nameChildren) if layer else []
    while stack:
        spec = stack.pop()
        stack.extend(spec.nameChildren)
        if "clips" not in spec.ListInfoKeys():
            continue
        for clip_set in dict(spec.GetInfo("clips")).values():
            t = dict(clip_set) if hasattr(clip_set, "keys") else {}
            if "templateEndTime" not in t:
                continue
            start, end = float(t.get("templateStartTime", 0)), float(t["templateEndTime"])
            stride = float(t.get("templateStride", 1))
            count = (end - start) / stride + 1 if stride > 0 else math.inf
            if not math.isfinite(count) or count > MAX_CLIP_TIMES:
                raise SceneError(path, str(spec.path), "clips",
                                 f"the value-clip template spans {count:.3g} clip times (at most {MAX_CLIP_TIMES:.0e})")
