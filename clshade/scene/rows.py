"""Rows of arrays: the distinct rows of a table, fast (the loader splits a mesh's vertices by
them), and the lengths of rows of vectors without overflow (the reference and the packing of
far lights)."""

from __future__ import annotations

import numpy as np


def unique_rows(a: np.ndarray) -> tuple:
    """np.unique(a, axis=0, return_inverse=True), the same rows in the same order, 8-20x faster
    (numpy sorts rows as structured records: 8 s for 3*10^6 rows of the OpenChessSet): rows of
    non-negative integers as one mixed-radix int64 each, rows of two float64 as one complex128
    (compared by real part, then imaginary: the rows' order); anything else as numpy does it."""
    a = np.asarray(a)
    if a.ndim == 2 and a.dtype.kind in "iu" and len(a) and a.min() >= 0:
        radix = a.max(axis=0).astype(object) + 1
        if np.prod(radix) < 2 ** 63:
            key = np.zeros(len(a), np.int64)
            for c in range(a.shape[1]):
                key = key * np.int64(radix[c]) + a[:, c]
            uniq, inverse = np.unique(key, return_inverse=True)
            rows = np.empty((len(uniq), a.shape[1]), a.dtype)
            for c in reversed(range(a.shape[1])):
                uniq, rows[:, c] = np.divmod(uniq, np.int64(radix[c]))
            return rows, inverse.ravel()
    if a.ndim == 2 and a.shape[1] == 2 and a.dtype == np.float64 and np.all(np.isfinite(a)):
        uniq, inverse = np.unique(np.ascontiguousarray(a).view(np.complex128).ravel(), return_inverse=True)
        return uniq.view(np.float64).reshape(-1, 2), inverse.ravel()
    uniq, inverse = np.unique(a, axis=0, return_inverse=True)
    return uniq, inverse.ravel()


def row_lengths(x: np.ndarray, keepdims: bool = False) -> np.ndarray:
    """|x| of each row, scaled by its largest component first, so that a row of 1e200 does not
    overflow in its squares (a light 10^200 away is still in a direction)."""
    big = np.abs(x).max(axis=-1, keepdims=True)
    safe = np.where(big > 0, big, 1.0)
    length = big * np.linalg.norm(x / safe, axis=-1, keepdims=True)
    return length if keepdims else length[..., 0]
