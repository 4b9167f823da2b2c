"""usdrecord's FrameSpecs (``--frames``), through usd-core's own parser.

A FrameSpec is a time code (``3``), a range ``A:B`` (reversed where B < A), or a range with a
stride ``A:BxS``; several are separated by commas (``1:2,5:6``). clshade also takes its older
``A:B:S`` for ``A:BxS``. ``frame_spec`` returns the time codes and the decimals that the strides
need to keep the frames' names apart (usdAppUtils' FrameSpecIterator.minFloatPrecision).
"""

from __future__ import annotations

import math
import re

from pxr import Tf, UsdUtils

MAX_FRAMES = 100000


def frame_spec(text: str) -> tuple[list, int]:
    """(time codes, the least number of decimals that tells them apart); ValueError on a bad
    spec, or on more than MAX_FRAMES frames."""
    times, precision = [], 0
    for part in str(text).split(","):
        part = part.strip()
        old = re.fullmatch(r"([^:x]+):([^:x]+):([^:x]+)", part)
        if old:                                                # clshade's A:B:STEP
            part = f"{old.group(1)}:{old.group(2)}x{old.group(3)}"
        try:
            r = UsdUtils.TimeCodeRange.CreateFromFrameSpec(part)
        except Tf.ErrorException:
            r = None
        if r is None or not r.IsValid():
            raise ValueError(f"{part!r} is not a FrameSpec (T, A:B or A:BxSTRIDE, comma-separated)")
        start, end, stride = (r.startTimeCode.GetValue(), r.endTimeCode.GetValue(), r.stride)
        if not all(math.isfinite(x) for x in (start, end, stride)) or stride == 0:
            raise ValueError(f"{part!r}: needs finite times and a stride other than 0")
        count = math.floor(abs((end - start) / stride) * (1 + 1e-12)) + 1 if start != end else 1
        if not math.isfinite(count) or len(times) + count > MAX_FRAMES:
            raise ValueError(f"{text!r} is more than {MAX_FRAMES} frames")
        times += [t.GetValue() for t in r]
        if "x" in part:
            stride_text = part.split("x", 1)[1]
            precision = max(precision, len(stride_text.split(".", 1)[1]) if "." in stride_text else 0)
    return times, precision
