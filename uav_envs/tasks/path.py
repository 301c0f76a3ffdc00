"""A horizontal reference path (a polyline) with arc length, projection and progress tracking."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from uav_envs.frames import FloatArray
from uav_envs.tasks.base import TaskError


class Polyline:
    """A path of straight segments in the horizontal plane, with a height per vertex.

    Args:
        points: Vertices ``(x, y, height)`` [m], shape ``(n, 3)``, ``n >= 2``; consecutive
            vertices must differ horizontally.

    Raises:
        TaskError: For fewer than two vertices, a wrong shape, a non-finite value or a
            zero-length segment.

    Attributes:
        points: The vertices, shape ``(n, 3)``.
        length: Total horizontal length [m].
        cumulative: Arc length at each vertex [m], shape ``(n,)``.
    """

    def __init__(self, points: ArrayLike) -> None:
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2 or not np.all(np.isfinite(p)):
            raise TaskError(f"a path needs at least 2 finite (x, y, height) rows, got shape {p.shape}")
        d = np.diff(p[:, :2], axis=0)
        seg = np.hypot(d[:, 0], d[:, 1])
        if np.any(seg <= 1e-9):
            raise TaskError(f"path segment {int(np.argmin(seg))} has zero length")
        self.points: FloatArray = p
        self._a = p[:-1, :2].copy()
        self._d = d
        self._seg = seg
        self._unit = d / seg[:, None]
        self.cumulative: FloatArray = np.concatenate([[0.0], np.cumsum(seg)])
        self.length: float = float(self.cumulative[-1])

    def project(
        self, xy: ArrayLike, s_min: float = -math.inf, s_max: float = math.inf
    ) -> tuple[float, float]:
        """The nearest point of the path to ``xy`` among arc lengths in ``[s_min, s_max]``.

        Args:
            xy: Horizontal position ``(x, y)`` [m].
            s_min: Lowest arc length considered [m].
            s_max: Highest arc length considered [m].

        Returns:
            ``(s, offset)``: arc length of the nearest point [m] and the signed horizontal
            distance to it [m], positive when ``xy`` lies to the right of the direction of travel.
        """
        q = np.asarray(xy, dtype=np.float64)[:2]
        c = self.cumulative[:-1]
        lo = np.maximum(0.0, s_min - c)
        hi = np.minimum(self._seg, s_max - c)
        valid = lo <= hi
        if not np.any(valid):
            raise TaskError(f"no part of the path lies between arc lengths {s_min} and {s_max}")
        t = np.einsum("ij,ij->i", q - self._a, self._unit)
        t = np.minimum(np.maximum(t, lo), np.maximum(lo, hi))
        foot = self._a + self._unit * t[:, None]
        dist = np.where(valid, np.hypot(q[0] - foot[:, 0], q[1] - foot[:, 1]), np.inf)
        i = int(np.argmin(dist))
        u = self._unit[i]
        r = q - self._a[i]
        cross = float(u[0] * r[1] - u[1] * r[0])  # > 0: to the right (NED: x north, y east)
        return float(c[i] + t[i]), math.copysign(float(dist[i]), cross)

    def at(self, s: float) -> tuple[FloatArray, FloatArray]:
        """Point ``(x, y, height)`` [m] and unit horizontal direction ``(x, y)`` at arc length ``s``."""
        s = min(max(float(s), 0.0), self.length)
        i = int(np.searchsorted(self.cumulative, s, side="right") - 1)
        i = min(max(i, 0), len(self._seg) - 1)
        f = (s - self.cumulative[i]) / self._seg[i]
        point = self.points[i] + f * (self.points[i + 1] - self.points[i])
        return point, self._unit[i].copy()
