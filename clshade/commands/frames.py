"""Frame ranges' output names, as usdrecord writes them.

The output name of a range holds exactly one frame placeholder: a run of ``#`` (integer
frames), or two runs around a dot, ``###.###``, whose second run gives the decimals. The
frame number is written with at least the placeholder's width, zero-padded:
``f.###.###.png`` at frame 1.5 is ``f.001.500.png`` (usdAppUtils' framesArgs). A single image
has no placeholder. Names that two frames would share are refused before anything renders.
"""

from __future__ import annotations

import re

PLACEHOLDER = re.compile(r"^[^#]*(?P<placeholder>#+(\.#+)?)[^#]*$")


def placeholder(pattern: str) -> str | None:
    """The frame placeholder of an output name, or None where it has not exactly one."""
    m = PLACEHOLDER.search(str(pattern))
    return m.group("placeholder") if m else None


def has_pattern(pattern: str) -> bool:
    return "#" in str(pattern)


def precision(pattern: str) -> int:
    p = placeholder(pattern) or ""
    return len(p.split(".", 1)[1]) if "." in p else 0


def frame_path(pattern: str, time: float) -> str:
    """The output name of one frame: the placeholder replaced by the frame number."""
    p = placeholder(pattern)
    if p is None:
        raise ValueError(f"{pattern!r} must contain exactly one frame placeholder, ### or ###.###")
    digits = precision(pattern)
    return pattern.replace(p, f"{float(time):0{len(p)}.{digits}f}", 1)


def check_names(pattern: str, times: list, spec_precision: int) -> list:
    """The output name of every frame; ValueError where the name has no placeholder, fewer
    decimals than the FrameSpec's strides need, or two frames would share a name."""
    if placeholder(pattern) is None:
        raise ValueError(f"the output name {pattern!r} must contain exactly one frame number placeholder "
                         "of the form ### or ###.### for a frame range")
    if precision(pattern) < spec_precision:
        raise ValueError(f"the frames need {spec_precision} decimals, but the placeholder "
                         f"{placeholder(pattern)} of {pattern!r} has {precision(pattern)}")
    names = [frame_path(pattern, t) for t in times]
    seen: dict = {}
    for t, name in zip(times, names):
        if name in seen and seen[name] != t:
            raise ValueError(f"frames {seen[name]:g} and {t:g} would both be written to {name} "
                             f"(give the placeholder more decimals)")
        seen[name] = t
    return names
