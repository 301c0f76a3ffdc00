"""Shortest collision-free paths on an occupancy grid of a known floor plan: A* and line-of-sight pruning.

The planner of the Navigate baseline (:mod:`baselines.agents.navigate`). The thesis plans
locally (the wall-following field of chapter 7); for point-to-point flight through a known plan
this module plans globally on the plan's geometry instead:

1. a clearance grid: the distance [m] from each cell centre to the nearest occupied cell
   (:func:`uav_envs.maps.generator.free_grid`, the check every generated plan passes);
2. :func:`astar`: 8-connected A* over the cells with at least ``clearance`` (the vehicle's
   radius plus a margin: the walls inflated by it), each step costing its length times
   ``1 + wall_weight * max(0, 1 - d / preferred)`` so that the path keeps to the middle of doors
   and corridors where it can; the Euclidean heuristic is admissible for that cost (the factor
   is at least 1);
3. :func:`prune`: the fewest corners whose straight connections stay on cells with at least the
   line-of-sight clearance (string pulling);
4. in a passage narrower than that clearance (a door the vehicle fits with centimetres to spare),
   :func:`centre_passages`: the corners on either side of each leg through it moved onto the
   passage's middle line on the exact distance to the solids (the grid's distance is between cell
   centres, so its ridge can be half a cell off the true one), and the corners between them dropped
   where one straight leg is no tighter than the legs it replaces.

Pure numpy: no plan object is needed beyond the grid (and, for step 4, a function giving the
exact distance of points to the solids).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uav_envs.frames import FloatArray


class PlanningError(ValueError):
    """No path: bad input, a start or goal outside the free cells, or none connects them."""


@dataclass(frozen=True)
class ClearanceGrid:
    """Distance to the nearest obstacle on a regular grid.

    Attributes:
        distance: Shape ``(nx, ny)`` [m]; cell ``(i, j)`` is centred at
            ``(x0 + (i + 0.5) resolution, y0 + (j + 0.5) resolution)``.
        origin: ``(x0, y0)`` [m].
        resolution: Cell size [m].
    """

    distance: FloatArray
    origin: tuple[float, float]
    resolution: float

    def cell(self, xy: ArrayLike) -> tuple[int, int]:
        """The cell containing a point ``(x, y)`` [m] (clipped to the grid)."""
        p = np.asarray(xy, dtype=np.float64)
        i = int(np.floor((p[0] - self.origin[0]) / self.resolution))
        j = int(np.floor((p[1] - self.origin[1]) / self.resolution))
        nx, ny = self.distance.shape
        return min(max(i, 0), nx - 1), min(max(j, 0), ny - 1)

    def centre(self, cell: tuple[int, int]) -> FloatArray:
        """Centre ``(x, y)`` [m] of a cell."""
        return np.array(
            [
                self.origin[0] + (cell[0] + 0.5) * self.resolution,
                self.origin[1] + (cell[1] + 0.5) * self.resolution,
            ]
        )

    def clearance_along(self, a: ArrayLike, b: ArrayLike) -> float:
        """Smallest clearance [m] of the cells a segment from ``a`` to ``b`` crosses (sampled at res / 2)."""
        pa, pb = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        n = max(2, math.ceil(float(np.linalg.norm(pb - pa)) / (0.5 * self.resolution)) + 1)
        pts = pa + np.linspace(0.0, 1.0, n)[:, None] * (pb - pa)
        idx = np.floor((pts - np.asarray(self.origin)) / self.resolution).astype(int)
        nx, ny = self.distance.shape
        if np.any(idx < 0) or np.any(idx[:, 0] >= nx) or np.any(idx[:, 1] >= ny):
            return 0.0
        return float(np.min(self.distance[idx[:, 0], idx[:, 1]]))

    def nearest_clear(self, xy: ArrayLike, clearance: float, reach: float) -> FloatArray | None:
        """Centre ``(x, y)`` [m] of the cell nearest to a point among those with at least ``clearance``.

        Args:
            xy: The point ``(x, y)`` [m].
            clearance: Least clearance of the cell [m].
            reach: Largest distance from the point to the cell's centre [m].

        Returns:
            Shape ``(2,)``, the nearest such centre (the lowest index among equals), or ``None``
            when no cell within ``reach`` has the clearance.
        """
        p = np.asarray(xy, dtype=np.float64)[:2]
        ci, cj = self.cell(p)
        k = math.ceil(reach / self.resolution) + 1
        nx, ny = self.distance.shape
        i0, i1, j0, j1 = max(ci - k, 0), min(ci + k + 1, nx), max(cj - k, 0), min(cj + k + 1, ny)
        ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
        cx = self.origin[0] + (ii + 0.5) * self.resolution
        cy = self.origin[1] + (jj + 0.5) * self.resolution
        gap = np.hypot(cx - p[0], cy - p[1])
        ok = (self.distance[i0:i1, j0:j1] >= clearance) & (gap <= reach)
        if not np.any(ok):
            return None
        flat = int(np.argmin(np.where(ok, gap, np.inf)))
        return np.array([cx.flat[flat], cy.flat[flat]])


_STEPS = [(di, dj, math.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di, dj) != (0, 0)]


def astar(
    grid: ClearanceGrid,
    start: ArrayLike,
    goal: ArrayLike,
    clearance: float,
    preferred: float = 1.0,
    wall_weight: float = 2.0,
    cell_cost: FloatArray | None = None,
) -> FloatArray:
    """The cheapest 8-connected path of cells with at least ``clearance`` from ``start`` to ``goal``.

    Args:
        grid: The clearance grid.
        start: ``(x, y)`` [m].
        goal: ``(x, y)`` [m].
        clearance: Least distance of a cell centre to an obstacle [m] (the inflation radius).
        preferred: Clearance from which a step costs only its length [m].
        wall_weight: Extra cost factor of a step at zero clearance (linear in between).
        cell_cost: A further cost factor per cell, ``>= 1``, shape of ``grid.distance`` (``None``:
            none), multiplying the clearance factor (e.g. :func:`baselines.planning.coverage.blind_cost`).

    Returns:
        Points ``(x, y)`` [m], shape ``(k, 2)``: ``start``, the cell centres, ``goal``.

    Raises:
        PlanningError: For a non-positive ``preferred``, a negative weight, a start or goal cell
            with less than ``clearance``, or no connecting path.
    """
    if not (preferred > 0.0 and wall_weight >= 0.0 and clearance >= 0.0):
        raise PlanningError(
            "preferred must be positive and clearance, wall_weight >= 0, "
            f"got {preferred}, {clearance}, {wall_weight}"
        )
    d = grid.distance
    s, g = grid.cell(start), grid.cell(goal)
    for name, c in (("start", s), ("goal", g)):
        if d[c] < clearance:
            raise PlanningError(
                f"the {name} cell {c} has {d[c]:.2f} m clearance, less than the {clearance:.2f} m asked"
            )
    free = d >= clearance
    factor = 1.0 + wall_weight * np.clip(1.0 - d / preferred, 0.0, 1.0)
    if cell_cost is not None:
        extra = np.asarray(cell_cost, dtype=np.float64)
        if extra.shape != d.shape or not np.all(extra >= 1.0):
            raise PlanningError(
                f"cell_cost must be >= 1 with the grid's shape {d.shape}, got shape {extra.shape}"
            )
        factor = factor * extra
    nx, ny = d.shape
    best = np.full((nx, ny), np.inf)
    parent = -np.ones((nx, ny), dtype=np.int64)
    best[s] = 0.0
    heap: list[tuple[float, float, int, int]] = [(0.0, 0.0, s[0], s[1])]
    gx, gy = g
    while heap:
        _, cost, i, j = heapq.heappop(heap)
        if (i, j) == g:
            break
        if cost > best[i, j]:
            continue
        for di, dj, length in _STEPS:
            a, b = i + di, j + dj
            if not (0 <= a < nx and 0 <= b < ny) or not free[a, b]:
                continue
            if di and dj and not (free[i + di, j] and free[i, j + dj]):  # no corner cutting
                continue
            c = cost + length * 0.5 * (factor[i, j] + factor[a, b])
            if c < best[a, b]:
                best[a, b] = c
                parent[a, b] = i * ny + j
                heapq.heappush(heap, (c + math.hypot(a - gx, b - gy), c, a, b))
    if not np.isfinite(best[g]):
        a, b = np.asarray(start, dtype=float)[:2].tolist(), np.asarray(goal, dtype=float)[:2].tolist()
        raise PlanningError(f"no path with {clearance:.2f} m clearance from {a} to {b}")
    cells = [g]
    while cells[-1] != s:
        k = int(parent[cells[-1]])
        cells.append((k // ny, k % ny))
    cells.reverse()
    inner = [grid.centre(c) for c in cells[1:-1]]
    return np.vstack(
        [np.asarray(start, dtype=np.float64)[:2], *inner, np.asarray(goal, dtype=np.float64)[:2]]
    )


def cost_along(grid: ClearanceGrid, cost: FloatArray, a: ArrayLike, b: ArrayLike) -> float:
    """Integral of a per-cell cost along the segment from ``a`` to ``b`` [m times cost], sampled
    at half a cell (points off the grid take the cost of the nearest cell)."""
    pa, pb = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    length = float(np.linalg.norm(pb - pa))
    n = max(1, math.ceil(length / (0.5 * grid.resolution)))
    pts = pa + ((np.arange(n) + 0.5) / n)[:, None] * (pb - pa)
    idx = np.floor((pts - np.asarray(grid.origin)) / grid.resolution).astype(int)
    nx, ny = grid.distance.shape
    i, j = np.clip(idx[:, 0], 0, nx - 1), np.clip(idx[:, 1], 0, ny - 1)
    return float(np.mean(np.asarray(cost)[i, j])) * length


def prune(
    grid: ClearanceGrid, path: ArrayLike, clearance: float, cost: FloatArray | None = None
) -> FloatArray:
    """Drop the corners of a path that a straight line with ``clearance`` can skip (string pulling).

    From each kept point, the next kept point is the furthest later one that a straight segment
    with at least ``clearance`` along it reaches (the next point always qualifies). With ``cost``
    a shortcut must also cost no more than the stretch of the path it replaces (the integral of
    the per-cell cost along it, :func:`cost_along`), so that it does not cut through the cells
    the path went round.

    Args:
        grid: The clearance grid.
        path: Points ``(x, y)`` [m], shape ``(k, 2)``, ``k >= 2``.
        clearance: Least clearance along a shortcut [m].
        cost: Per-cell cost, shape of ``grid.distance`` (``None``, or all ones: clearance only).

    Returns:
        A sub-sequence of ``path`` with its first and last points, shape ``(m, 2)``.

    Raises:
        PlanningError: For fewer than two points.
    """
    p = np.asarray(path, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise PlanningError(f"path must have shape (k, 2) with k >= 2, got {p.shape}")
    if cost is not None and np.all(np.asarray(cost) == 1.0):
        cost = None
    along = None
    if cost is not None:
        steps = [cost_along(grid, cost, p[m], p[m + 1]) for m in range(len(p) - 1)]
        along = np.concatenate([[0.0], np.cumsum(steps)])
    keep = [0]
    while keep[-1] < len(p) - 1:
        i = keep[-1]
        nxt = i + 1
        for k in range(len(p) - 1, i + 1, -1):
            if grid.clearance_along(p[i], p[k]) < clearance:
                continue
            if (
                along is not None
                and cost is not None
                and cost_along(grid, cost, p[i], p[k]) > along[k] - along[i] + 1e-9
            ):
                continue
            nxt = k
            break
        keep.append(nxt)
    return p[keep]


#: Exact distance of points ``(n, 2)`` [m] to the nearest solid [m], shape ``(n,)``.
DistanceFunction = Callable[[FloatArray], FloatArray]


def min_distance_along(
    distance: DistanceFunction, a: ArrayLike, b: ArrayLike, spacing: float = 0.01
) -> float:
    """Least of ``distance`` over the segment from ``a`` to ``b``, sampled every ``spacing`` [m].

    A distance function changes by at most the distance moved, so the sampled least exceeds the
    true one by at most ``spacing / 2``.
    """
    pa, pb = np.asarray(a, dtype=np.float64)[:2], np.asarray(b, dtype=np.float64)[:2]
    n = max(2, math.ceil(float(np.linalg.norm(pb - pa)) / spacing) + 1)
    return float(np.min(distance(pa + np.linspace(0.0, 1.0, n)[:, None] * (pb - pa))))


def centre_passages(
    grid: ClearanceGrid,
    distance: DistanceFunction,
    corners: ArrayLike,
    clearance: float,
    narrow: float,
    reach: float | None = None,
    samples: int = 41,
) -> FloatArray:
    """Move a pruned route's corners at its narrow passages onto their middle, then straighten.

    A leg is tight where the grid's clearance along it is below ``clearance`` (the pruning's
    line-of-sight clearance): :func:`prune` keeps every cell of such a stretch as a corner, at
    cell centres. A passage is a run of tight legs of which one has less than ``narrow`` (the
    planner's inflation: a door it could not plan with its margin), not counting the first and
    the last leg (a route's ends may lie inside the inflation by design). On a door the vehicle
    passes with a few centimetres either side the grid's ridge (distances between cell centres)
    can be half a cell off the true middle.

    1. Every interior corner at a passage's leg is moved across the route (along the normal of the
       line from its predecessor to its successor) by at most ``reach`` to where the exact
       ``distance`` to the solids is largest (``samples`` offsets; of equal ones the smallest
       move). In a straight passage between two faces that is the middle line.
    2. An interior corner both of whose legs are in a passage is dropped where the straight leg that
       replaces it has an exact least distance no smaller than the smaller of the two legs'
       (minus 1 mm, sampled every 1 cm by :func:`min_distance_along`): a passage's chain of
       corners becomes one leg through its middle, kept between the corners before and after it.

    Legs outside a passage and their corners are left as they are.

    Args:
        grid: The clearance grid the route was planned on.
        distance: Exact distance of points to the solids [m] (``(n, 2) -> (n,)``).
        corners: The pruned route ``(x, y)`` [m], shape ``(k, 2)``, ``k >= 2``; the ends stay.
        clearance: The line-of-sight clearance of the pruning [m].
        narrow: Clearance below which a tight leg makes its run a passage [m].
        reach: Largest move of a corner [m] (default one grid cell).
        samples: Offsets tried across ``[-reach, reach]`` (odd, so that no move is one).

    Returns:
        The route, shape ``(m, 2)``, ``m <= k``.

    Raises:
        PlanningError: For fewer than two corners or fewer than three samples.
    """
    p = np.array(corners, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise PlanningError(f"corners must have shape (k, 2) with k >= 2, got {p.shape}")
    if samples < 3:
        raise PlanningError(f"samples must be >= 3, got {samples!r}")
    h = grid.resolution if reach is None else float(reach)
    along = [grid.clearance_along(p[i], p[i + 1]) for i in range(len(p) - 1)]
    legs = [False] * len(along)
    k = 0
    while k < len(along):  # each run of tight legs, kept where an inner leg of it is narrow
        if along[k] >= clearance:
            k += 1
            continue
        end = k
        while end < len(along) and along[end] < clearance:
            end += 1
        if any(along[m] < narrow for m in range(max(k, 1), min(end, len(along) - 1))):
            legs[k:end] = [True] * (end - k)
        k = end
    offsets = np.linspace(-h, h, samples)
    order = np.argsort(np.abs(offsets), kind="stable")
    moved = p.copy()
    for i in range(1, len(p) - 1):
        if not (legs[i - 1] or legs[i]):
            continue
        t = p[i + 1] - p[i - 1]
        norm = float(np.hypot(t[0], t[1]))
        if norm <= 0.0:
            continue
        n = np.array([-t[1], t[0]]) / norm
        d = distance(p[i] + offsets[order, None] * n)
        moved[i] = p[i] + offsets[order[int(np.argmax(d))]] * n  # the first (smallest move) of equals
    out = [moved[0]]
    into = [False]  # whether the leg into each kept corner is (or was merged from) a tight one
    for i in range(1, len(moved)):
        q, leg = moved[i], legs[i - 1]
        while len(out) >= 2 and into[-1] and leg:
            a, b = out[-2], out[-1]
            worst = min(min_distance_along(distance, a, b), min_distance_along(distance, b, q))
            if min_distance_along(distance, a, q) < worst - 1e-3:
                break
            out.pop()
            into.pop()
        out.append(q)
        into.append(leg)
    return np.array(out)


__all__ = [
    "ClearanceGrid",
    "DistanceFunction",
    "PlanningError",
    "astar",
    "centre_passages",
    "cost_along",
    "min_distance_along",
    "prune",
]
