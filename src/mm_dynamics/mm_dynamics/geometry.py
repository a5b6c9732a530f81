"""Small vector helpers shared by every package (np.cross costs ~10 µs of overhead per call on tiny arrays)."""

from __future__ import annotations

import numpy as np


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for two 3-vectors."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a × b of (n, 3) arrays (either may broadcast against the other)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def skew(r: np.ndarray) -> np.ndarray:
    """[r]× with [r]× w = r × w."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def block_rotation(R: np.ndarray, n: int) -> np.ndarray:
    """diag(R, …, R) (3n, 3n): one rotation acting on every 3-block of a stacked vector (np.kron costs ~30 µs)."""
    out = np.zeros((3 * n, 3 * n))
    for k in range(n):
        out[3 * k:3 * k + 3, 3 * k:3 * k + 3] = R
    return out
