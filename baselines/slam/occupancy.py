"""Occupancy grid from a trajectory and its laser scans, by log-odds ray casting in numpy.

The dense map a feature-based SLAM front end does not give by itself (thesis section 8.3: the
features are for localisation; a "meaningful map" for people comes from the scans placed at the
estimated poses). Each beam marks the cells it crosses as free and the cell of its return as
occupied, in log-odds, clamped; a cell crossed several times by one scan is counted once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass
class OccupancyGrid:
    """A 2-D log-odds occupancy grid.

    Args:
        origin: World coordinates of the lower-left corner of cell ``(0, 0)`` [m], ``(2,)``.
        shape: ``(rows, cols)``: rows along world y, columns along world x.
        resolution: Cell side [m].
        hit: Log-odds added to the cell of a return.
        miss: Log-odds added (negative) to a cell a beam crosses.
        clamp: Log-odds are kept in ``[-clamp, clamp]``.

    Attributes:
        log_odds: ``(rows, cols)`` log-odds, 0 where unknown.
    """

    origin: tuple[float, float]
    shape: tuple[int, int]
    resolution: float = 0.05
    hit: float = 0.85
    miss: float = -0.4
    clamp: float = 5.0
    log_odds: FloatArray = field(init=False)

    def __post_init__(self) -> None:
        if self.resolution <= 0.0:
            raise ValueError(f"OccupancyGrid: resolution must be positive, got {self.resolution}")
        if len(self.shape) != 2 or min(self.shape) < 1:
            raise ValueError(f"OccupancyGrid: shape must be two positive ints, got {self.shape}")
        if self.hit <= 0.0 or self.miss >= 0.0:
            raise ValueError(f"OccupancyGrid: need hit > 0 and miss < 0, got {self.hit}, {self.miss}")
        self.log_odds = np.zeros(self.shape)

    @classmethod
    def covering(cls, points: ArrayLike, resolution: float = 0.05, margin: float = 1.0) -> OccupancyGrid:
        """A grid just large enough for the given world points plus a margin.

        Args:
            points: ``(n, 2)`` world points [m] (poses and scan end points).
            resolution: Cell side [m].
            margin: Extra border on every side [m].
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        lo = p.min(axis=0) - margin
        hi = p.max(axis=0) + margin
        cols, rows = np.ceil((hi - lo) / resolution).astype(int) + 1
        return cls((float(lo[0]), float(lo[1])), (int(rows), int(cols)), resolution)

    @property
    def probability(self) -> FloatArray:
        """``(rows, cols)`` occupancy probability, 0.5 where unknown."""
        return 1.0 / (1.0 + np.exp(-self.log_odds))

    def cell(self, points: ArrayLike) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """Row and column indices of world points [m], shape ``(n,)`` each (may be off the grid)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        ij = np.floor((p - np.asarray(self.origin)) / self.resolution).astype(np.intp)
        return ij[:, 1], ij[:, 0]

    def integrate(
        self,
        pose: ArrayLike,
        ranges: ArrayLike,
        angles: ArrayLike,
        max_range: float,
        free_range: float = 30.0,
    ) -> None:
        """Add one scan taken at ``pose``.

        Args:
            pose: ``(3,)`` sensor pose ``(x, y, theta)`` [m, m, rad].
            ranges: ``(n,)`` ranges [m]; ``<= 0``, non-finite or ``>= max_range`` means no return.
            angles: ``(n,)`` beam angles in the sensor frame [rad].
            max_range: No-return threshold of the sensor [m].
            free_range: Returns beyond this distance are not used [m] (long beams at a grazing
                angle blur the map). Beams without a return are not used either.
        """
        p = np.asarray(pose, dtype=float).reshape(3)
        r = np.asarray(ranges, dtype=float).reshape(-1)
        a = np.asarray(angles, dtype=float).reshape(-1)
        if r.shape != a.shape:
            raise ValueError(f"ranges {r.shape} and angles {a.shape} must have the same shape")
        hit = np.isfinite(r) & (r > 0.0) & (r < max_range) & (r <= free_range)
        reach = np.where(hit, r, 0.0)  # beams without a usable return clear nothing
        world = a + p[2]
        step = 0.5 * self.resolution
        n_max = int(np.ceil(reach.max(initial=0.0) / step))
        rows, cols = self.shape
        if n_max > 0:
            s = (np.arange(n_max) + 0.5) * step  # sample points along every ray
            inside = s[None, :] < reach[:, None] - 0.5 * self.resolution
            xs = p[0] + s[None, :] * np.cos(world)[:, None]
            ys = p[1] + s[None, :] * np.sin(world)[:, None]
            i, j = self.cell(np.stack([xs[inside], ys[inside]], axis=1))
            ok = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
            free = np.unique(i[ok] * cols + j[ok])
        else:
            free = np.zeros(0, dtype=np.intp)
        end = np.stack([p[0] + r[hit] * np.cos(world[hit]), p[1] + r[hit] * np.sin(world[hit])], axis=1)
        i, j = self.cell(end)
        ok = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
        occ = np.unique(i[ok] * cols + j[ok])
        free = np.setdiff1d(free, occ, assume_unique=True)
        flat = self.log_odds.reshape(-1)
        flat[free] += self.miss
        flat[occ] += self.hit
        np.clip(flat, -self.clamp, self.clamp, out=flat)


def render_occupancy(
    poses: ArrayLike,
    ranges: ArrayLike,
    angles: ArrayLike,
    max_range: float,
    resolution: float = 0.05,
    free_range: float = 30.0,
) -> OccupancyGrid:
    """The occupancy grid of a whole run: every scan integrated at its pose.

    Args:
        poses: ``(T, 3)`` sensor poses [m, m, rad].
        ranges: ``(T, n)`` ranges [m].
        angles: ``(n,)`` beam angles [rad].
        max_range: No-return threshold [m].
        resolution: Cell side [m].
        free_range: See :meth:`OccupancyGrid.integrate`.

    Returns:
        The grid, sized to cover the poses and the returns.
    """
    ps = np.asarray(poses, dtype=float).reshape(-1, 3)
    rs = np.asarray(ranges, dtype=float)
    a = np.asarray(angles, dtype=float)
    if rs.shape != (len(ps), len(a)):
        raise ValueError(f"ranges must be ({len(ps)}, {len(a)}), got {rs.shape}")
    ok = np.isfinite(rs) & (rs > 0) & (rs < min(max_range, free_range))
    world = a[None, :] + ps[:, 2:3]
    ex = ps[:, 0:1] + rs * np.cos(world)
    ey = ps[:, 1:2] + rs * np.sin(world)
    grid = OccupancyGrid.covering(
        np.vstack([ps[:, :2], np.stack([ex[ok], ey[ok]], axis=1)]), resolution=resolution
    )
    for k in range(len(ps)):
        grid.integrate(ps[k], rs[k], a, max_range, free_range)
    return grid
