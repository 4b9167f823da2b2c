"""The coverage samples of anti-aliasing (docs/spec.md §8): where in its square a pixel is
sampled, the same on every device, vector width and in the float64 reference.

Each pattern of N samples is an N-rooks arrangement (every sample in its own column and row of
an N x N grid, at the cells' centres), the permutation picked by a search that minimises the
worst coverage error of a straight edge at every angle (RMS over the edge's offsets, plus a
quarter of the largest error): at 4 samples it is the rotated grid. Where N is a square, the
samples are also stratified in the sqrt(N) x sqrt(N) cells. The figures of that search, for a
half-plane's edge (the covered fraction's error, 0..1):

| N | RMS at 3 deg | largest at 3 deg | RMS at 20 deg | largest at 20 deg | worst RMS, any angle |
|---|---|---|---|---|---|
| 4 | 0.072 | 0.144 | 0.110 | 0.259 | 0.132 |
| 8 | 0.038 | 0.085 | 0.058 | 0.118 | 0.076 |
| 16 | 0.023 | 0.053 | 0.036 | 0.116 | 0.046 |

(a regular 2 x 2 or 4 x 4 grid is off by 1/2 or 1/4 at a shallow edge: each of its rows of
samples flips at once.)

    sample_offsets(4)    # (4, 2) int: offsets from the pixel centre in 1/SUBPIXEL pixels
"""

from __future__ import annotations

import numpy as np

SAMPLE_COUNTS = (1, 4, 8, 16)
SUBPIXEL = 256                  # the rasterizer's fixed point (clshade/opencl/cl/raster.h SUBPIXEL)

# sample i lies in column i and row ROWS[N][i] of the N x N grid
ROWS = {
    1: (0,),
    4: (2, 0, 3, 1),
    8: (7, 2, 4, 1, 6, 3, 5, 0),
    16: (8, 3, 13, 5, 15, 0, 9, 4, 7, 12, 11, 1, 10, 2, 14, 6),
}


def check_samples(n: int) -> int:
    """n, where it is a sample count clshade has a pattern for; else ValueError."""
    if int(n) not in SAMPLE_COUNTS:
        raise ValueError(f"must be one of {', '.join(map(str, SAMPLE_COUNTS))}, got {n}")
    return int(n)


def sample_positions(n: int) -> np.ndarray:
    """(n, 2) float64: the samples' (x, y) in the pixel's square [0, 1)^2, y down."""
    rows = np.asarray(ROWS[check_samples(n)], np.float64)
    return np.stack([(np.arange(n) + 0.5) / n, (rows + 0.5) / n], axis=1)


def sample_offsets(n: int) -> np.ndarray:
    """(n, 2) int32: the samples' offsets from the pixel centre in 1/SUBPIXEL pixels (exact:
    every position is a multiple of 1/(2n) and SUBPIXEL / (2n) is an integer)."""
    return np.rint((sample_positions(n) - 0.5) * SUBPIXEL).astype(np.int32)
