"""Where a short-range laser fixes the position on a known plan: the cells two crossing walls reach.

The known-map localizer (section 9.2.1, :mod:`baselines.localization.planar`) fixes both
position directions only where the scan holds two walls that cross (or a corner, where two meet);
one wall, or parallel walls, fix the position across them alone, and nothing in range fixes
nothing. With the coaxial's 4 m URG-04LX the middle of a large room or hall sees no wall at all,
and the estimate then runs on an IMU whose tilt error grows with time (section 3.6): on the
plans of ``bench/navigate_variety.py`` every flight the coaxial lost had seconds without a fix
there. :func:`fix_coverage` marks the cells of a grid from which faces of two directions lie
within a reach, and :func:`blind_cost` turns the rest into an extra step cost of
:func:`baselines.planning.grid.astar`, so that a route keeps to where the laser localizes when
that costs a moderate detour.

The test casts rays over the laser's field of view about the heading the vehicle holds (the
Navigate agents keep their start heading), so that a face behind another, or in the blind sector
behind the vehicle, does not count. Pure numpy.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.planning.grid import ClearanceGrid, PlanningError
from uav_envs.frames import FloatArray

#: Width of the bins of the faces' directions [rad]; faces two bins apart or more count as crossing.
DIRECTION_BIN = math.pi / 8.0


def _check_arguments(
    walls: FloatArray, resolution: float, reach: float, ray_step: float, min_angle: float
) -> None:
    """The checks :func:`fix_coverage` and :func:`points_coverage` share (their ``Raises``)."""
    if walls.ndim != 3 or walls.shape[1:] != (2, 2):
        raise PlanningError(f"walls must have shape (k, 2, 2), got {walls.shape}")
    if not (resolution > 0.0 and reach > 0.0 and ray_step > 0.0 and 0.0 < min_angle <= math.pi / 2.0):
        raise PlanningError(
            "resolution, reach and ray_step must be positive and min_angle in (0, pi/2], got "
            f"{resolution}, {reach}, {ray_step}, {min_angle}"
        )


def fix_coverage(
    walls: ArrayLike,
    origin: tuple[float, float],
    shape: tuple[int, int],
    resolution: float,
    reach: float,
    heading: float | None = None,
    field_of_view: tuple[float, float] = (-math.pi, math.pi),
    min_angle: float = math.pi / 4.0,
    ray_step: float = math.radians(5.0),
    stride: int = 3,
) -> NDArray[np.bool_]:
    """Cells from which a scan sees wall faces of two directions at least ``min_angle`` apart.

    From the centre of every ``stride``-th cell (each value then fills its ``stride x stride``
    block) rays ``ray_step`` apart over ``field_of_view`` about ``heading`` are marched at half a
    cell through a grid of the faces rasterised with their direction bins (:data:`DIRECTION_BIN`);
    the first face a ray meets within ``reach`` counts, so a face behind another does not.

    Args:
        walls: Wall segments' end points ``(x, y)`` [m], shape ``(k, 2, 2)``.
        origin: ``(x0, y0)`` of the grid [m]; cell ``(i, j)`` is centred at
            ``(x0 + (i + 0.5) resolution, y0 + (j + 0.5) resolution)``.
        shape: ``(nx, ny)`` cells.
        resolution: Cell size [m].
        reach: Longest ray [m].
        heading: Direction the field of view is centred on [rad] (``None``: all round).
        field_of_view: ``(lo, hi)`` beam angles about the heading [rad], positive to the right
            (the laser's first and last beam).
        min_angle: Least angle between the two faces' directions [rad], rounded to bins, in
            ``(0, pi/2]``.
        ray_step: Angle between rays [rad].
        stride: Cells per sample along each axis (``>= 1``).

    Returns:
        Shape ``(nx, ny)``, ``True`` where two such faces are seen.

    Raises:
        PlanningError: For a non-positive ``resolution``, ``reach`` or ``ray_step``, a
            ``min_angle`` out of range, a ``stride`` below 1 or walls of another shape.
    """
    w = np.asarray(walls, dtype=np.float64)
    nx, ny = shape
    if w.size == 0:
        return np.zeros(shape, dtype=bool)
    _check_arguments(w, resolution, reach, ray_step, min_angle)
    if stride < 1:
        raise PlanningError(f"stride must be >= 1, got {stride}")
    ci = np.arange(0, nx, stride)
    cj = np.arange(0, ny, stride)
    gi, gj = np.meshgrid(ci, cj, indexing="ij")
    # The centres as the padded grid of _two_directions_seen places them (bit for bit).
    pad = math.ceil(reach / resolution) + 1
    x0, y0 = float(origin[0]) - pad * resolution, float(origin[1]) - pad * resolution
    px = np.asarray(x0 + (gi.ravel() + pad + 0.5) * resolution, dtype=np.float64)
    py = np.asarray(y0 + (gj.ravel() + pad + 0.5) * resolution, dtype=np.float64)
    box = (float(origin[0]), float(origin[1]), nx, ny)
    covered = _two_directions_seen(
        w, box, resolution, px, py, reach, heading, field_of_view, min_angle, ray_step
    )
    coarse = covered.reshape(ci.size, cj.size)
    return np.repeat(np.repeat(coarse, stride, axis=0), stride, axis=1)[:nx, :ny]


def _two_directions_seen(
    w: FloatArray,
    box: tuple[float, float, int, int],
    resolution: float,
    px: FloatArray,
    py: FloatArray,
    reach: float,
    heading: float | None,
    field_of_view: tuple[float, float],
    min_angle: float,
    ray_step: float,
    min_hits: int = 1,
) -> NDArray[np.bool_]:
    """Whether faces of two directions are seen from each point ``(px, py)`` [m], shape ``(n,)``.

    The faces are rasterised at half a cell, labelled with their direction bin, on the grid
    ``box = (x0, y0, nx, ny)`` (cell size ``resolution``) grown by the reach; rays over the field
    of view about ``heading`` are marched at half a cell and the first face within ``reach``
    counts. A direction counts where at least ``min_hits`` rays meet its faces first. The points
    must lie inside ``box``.
    """
    x0b, y0b, nx, ny = box
    nbins = round(math.pi / DIRECTION_BIN)
    pad = math.ceil(reach / resolution) + 1
    mx, my = nx + 2 * pad, ny + 2 * pad
    label = np.full((mx, my), -1, dtype=np.int64)
    x0, y0 = x0b - pad * resolution, y0b - pad * resolution
    for (ax, ay), (bx, by) in w:
        length = math.hypot(bx - ax, by - ay)
        if length < 1e-9:
            continue
        b = round((math.atan2(by - ay, bx - ax) % math.pi) / DIRECTION_BIN) % nbins
        t = np.linspace(0.0, 1.0, max(2, math.ceil(length / (0.5 * resolution)) + 1))
        i = np.floor((ax + t * (bx - ax) - x0) / resolution).astype(int)
        j = np.floor((ay + t * (by - ay) - y0) / resolution).astype(int)
        ok = (i >= 0) & (i < mx) & (j >= 0) & (j < my)
        label[i[ok], j[ok]] = b
    lo, hi = field_of_view
    angles = np.arange(lo, hi + 1e-9, ray_step) + (0.0 if heading is None else float(heading))
    dx, dy = np.cos(angles), np.sin(angles)
    hit = np.full((px.size, angles.size), -1, dtype=np.int64)
    for r in np.arange(0.5 * resolution, reach + 1e-9, 0.5 * resolution):
        qi = np.floor((px[:, None] + r * dx[None, :] - x0) / resolution).astype(int)
        qj = np.floor((py[:, None] + r * dy[None, :] - y0) / resolution).astype(int)
        inside = (qi >= 0) & (qi < mx) & (qj >= 0) & (qj < my)
        seen = np.where(inside, label[np.clip(qi, 0, mx - 1), np.clip(qj, 0, my - 1)], -1)
        hit = np.where(hit < 0, seen, hit)
    counts = np.zeros((px.size, nbins), dtype=np.int64)
    rows = np.repeat(np.arange(px.size), angles.size)
    flat = hit.ravel()
    ok = flat >= 0
    np.add.at(counts, (rows[ok], flat[ok]), 1)
    near = counts >= min_hits
    apart = max(1, round(min_angle / DIRECTION_BIN))
    covered = np.zeros(px.size, dtype=bool)
    for b0 in range(nbins):
        for b1 in range(b0 + 1, nbins):
            if min(b1 - b0, nbins - (b1 - b0)) >= apart:
                covered |= near[:, b0] & near[:, b1]
    return covered


def points_coverage(
    walls: ArrayLike,
    points: ArrayLike,
    reach: float,
    heading: float | None = None,
    field_of_view: tuple[float, float] = (-math.pi, math.pi),
    resolution: float = 0.1,
    min_angle: float = math.pi / 4.0,
    ray_step: float = math.radians(5.0),
    min_hits: int = 1,
) -> NDArray[np.bool_]:
    """:func:`fix_coverage`'s test at given points (e.g. along a route) instead of a grid's cells.

    Args:
        walls: Wall segments' end points ``(x, y)`` [m], shape ``(k, 2, 2)``.
        points: ``(x, y)`` [m], shape ``(n, 2)``.
        reach: Longest ray [m].
        heading: Direction the field of view is centred on [rad] (``None``: all round).
        field_of_view: ``(lo, hi)`` beam angles about the heading [rad].
        resolution: Cell of the faces' raster the rays march through [m].
        min_angle: Least angle between the two faces' directions [rad].
        ray_step: Angle between rays [rad].
        min_hits: Least number of rays that must meet a direction's faces first for it to count
            (``1``: any; more leaves out faces too short for the localizer to extract a line
            from, such as a wall's end seen edge on).

    Returns:
        Shape ``(n,)``, ``True`` where faces of two directions are seen.

    Raises:
        PlanningError: For points or walls of another shape, or arguments out of range as
            :func:`fix_coverage`.
    """
    w = np.asarray(walls, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or not np.all(np.isfinite(p)):
        raise PlanningError(f"points must be a finite (n, 2) array, got shape {p.shape}")
    if w.size == 0 or len(p) == 0:
        return np.zeros(len(p), dtype=bool)
    _check_arguments(w, resolution, reach, ray_step, min_angle)
    lo = np.floor(p.min(axis=0) / resolution) * resolution - resolution
    n = np.ceil((p.max(axis=0) - lo) / resolution).astype(int) + 2
    box = (float(lo[0]), float(lo[1]), int(n[0]), int(n[1]))
    if min_hits < 1:
        raise PlanningError(f"min_hits must be >= 1, got {min_hits!r}")
    return _two_directions_seen(
        w, box, resolution, p[:, 0], p[:, 1], reach, heading, field_of_view, min_angle, ray_step, min_hits
    )


def blind_cost(
    grid: ClearanceGrid,
    walls: ArrayLike,
    reach: float,
    weight: float,
    heading: float | None = None,
    field_of_view: tuple[float, float] = (-math.pi, math.pi),
) -> FloatArray:
    """The per-cell cost factor of :func:`~baselines.planning.grid.astar`: ``1 + weight`` where
    :func:`fix_coverage` sees no two crossing faces within ``reach`` [m] over the field of view
    about ``heading`` [rad], else ``1``.

    Raises:
        PlanningError: For a negative or non-finite ``weight`` (and as :func:`fix_coverage`).
    """
    if not (math.isfinite(weight) and weight >= 0.0):
        raise PlanningError(f"weight must be >= 0, got {weight!r}")
    covered = fix_coverage(
        walls, grid.origin, grid.distance.shape, grid.resolution, reach, heading, field_of_view
    )
    return np.where(covered, 1.0, 1.0 + weight)


__all__ = ["DIRECTION_BIN", "blind_cost", "fix_coverage", "points_coverage"]
