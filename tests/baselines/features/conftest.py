"""Analytic laser scans of line-segment scenes for the feature tests (no simulator)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def cast(segments: ArrayLike, origin: ArrayLike, angles: ArrayLike, max_range: float = 30.0) -> FloatArray:
    """Exact ranges of rays from ``origin`` at ``angles`` to the nearest segment, 0 for no hit.

    Solves ``o + s u = a + v (b - a)`` for every ray and segment; ``s > 0``, ``0 <= v <= 1``.
    """
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)
    o = np.asarray(origin, dtype=np.float64)
    phi = np.asarray(angles, dtype=np.float64)
    u = np.stack([np.cos(phi), np.sin(phi)], -1)[:, None, :]  # (n, 1, 2)
    a = seg[None, :, 0, :] - o
    e = seg[None, :, 1, :] - seg[None, :, 0, :]
    den = u[..., 0] * e[..., 1] - u[..., 1] * e[..., 0]  # cross(u, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (a[..., 0] * e[..., 1] - a[..., 1] * e[..., 0]) / den
        v = (a[..., 0] * u[..., 1] - a[..., 1] * u[..., 0]) / den
    hit = (np.abs(den) > 1e-12) & (s > 1e-9) & (v >= 0.0) & (v <= 1.0)
    s = np.where(hit, s, np.inf).min(axis=1)
    return np.where(s <= max_range, s, 0.0)


def rectangle(x0: float, y0: float, x1: float, y1: float) -> FloatArray:
    """The four sides of an axis-aligned rectangle as segments, shape ``(4, 2, 2)``."""
    c = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return np.stack([c, np.roll(c, -1, axis=0)], axis=1)


@pytest.fixture
def render() -> Callable[..., FloatArray]:
    """The analytic caster :func:`cast`."""
    return cast


@pytest.fixture
def room() -> Callable[..., FloatArray]:
    """The rectangle builder :func:`rectangle`."""
    return rectangle
