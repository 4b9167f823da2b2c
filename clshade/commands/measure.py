"""What `clshade report` measures a configuration by, shared by its rows (report.py) and its
coverage and transparency rows (report_coverage.py): how long it is timed, and its 8-bit
image's error against the exact float image."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Timing:
    """How long each configuration is timed: warm frames until about ``seconds`` of them, at
    least ``min_frames`` and at most ``max_frames``; the median is reported."""
    min_frames: int = 5
    max_frames: int = 30
    seconds: float = 1.0

    def repeats(self, first_frame_s: float) -> int:
        """The warm frames to time, given how long a first one took."""
        return int(min(self.max_frames, max(self.min_frames, math.ceil(self.seconds / max(first_frame_s, 1e-6)))))


QUICK = Timing(3, 10, 0.1)


def image_error(image: np.ndarray, exact: np.ndarray, covered: np.ndarray) -> dict:
    """8-bit image against the exact float image, over the covered pixels, in 8-bit steps."""
    if not covered.any():
        return {"max": 0.0, "rms": 0.0, "psnr": math.inf, "over_one_step": 0.0}
    diff = np.abs(image[..., :3].astype(np.float64) - exact * 255.0)[covered]      # (N, 3)
    rms = float(np.sqrt(np.mean(diff ** 2)))
    return {"max": float(diff.max()), "rms": rms,
            "psnr": float(20 * math.log10(255.0 / rms)) if rms > 0 else math.inf,
            "over_one_step": float(np.mean(diff.max(axis=1) > 1.0))}
