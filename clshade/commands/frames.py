"""`clshade render --frames A:B[:STEP] -o out_####.png`: a time range in one process, as
usdrecord writes it (each `#` run in the output name is the frame number, zero-padded to its
length; a fractional frame keeps its decimals, `0012.50`)."""

from __future__ import annotations

import math
import re

MAX_FRAMES = 100000


def parse_frames(text: str) -> list:
    """'1:10' -> [1.0 .. 10.0]; '0:2:0.5' -> [0, 0.5, 1, 1.5, 2]; ValueError on a bad range."""
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise ValueError(f"expected A:B or A:B:STEP, got {text!r}")
    try:
        a, b = float(parts[0]), float(parts[1])
        step = float(parts[2]) if len(parts) == 3 else 1.0
    except ValueError:
        raise ValueError(f"expected numbers in A:B[:STEP], got {text!r}") from None
    if not all(math.isfinite(x) for x in (a, b, step)) or step <= 0 or b < a:
        raise ValueError(f"needs finite A <= B and STEP > 0, got {text!r}")
    n = int(math.floor((b - a) / step + 1e-9)) + 1
    if n > MAX_FRAMES:
        raise ValueError(f"{n} frames is more than {MAX_FRAMES}")
    return [a + k * step for k in range(n)]


def has_pattern(path: str) -> bool:
    return "#" in path


def frame_path(pattern: str, time: float) -> str:
    """The output name of one frame: every run of `#` replaced by the zero-padded frame number."""
    def number(match):
        width = len(match.group(0))
        if float(time).is_integer():
            return f"{int(time):0{width}d}"
        whole, frac = f"{time:.6f}".rstrip("0").split(".")
        return f"{int(whole):0{width}d}.{frac}"
    return re.sub(r"#+", number, pattern)
