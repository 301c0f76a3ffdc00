"""Figures of a SLAM run: occupancy grid, feature map and trajectory over the reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.plotting import save_figure
from baselines.slam.occupancy import OccupancyGrid

FloatArray = NDArray[np.float64]


def line_extents(
    lines: ArrayLike,
    grid: OccupancyGrid,
    tolerance: float = 0.1,
    occupied: float = 0.65,
    max_gap: float = 0.3,
) -> FloatArray:
    """End points of infinite map lines ``(alpha, r)``: the longest run of occupied cells along each.

    The feature map's lines carry no end points; for a figure each is cut to the longest run,
    along its direction, of the grid's occupied cells within ``tolerance`` of it with no gap
    longer than ``max_gap`` (a line also crosses the walls across it, a cell wide each).

    Args:
        lines: ``(n, 2)`` world lines ``(alpha, r)`` [rad, m].
        grid: The occupancy grid.
        tolerance: Largest distance of a supporting cell's centre from the line [m].
        occupied: Occupancy probability above which a cell supports a line.
        max_gap: Largest gap within one run [m].

    Returns:
        ``(n, 2, 2)`` end points [m]; NaN for a line with no supporting cell.
    """
    ln = np.asarray(lines, dtype=float).reshape(-1, 2)
    rows, cols = np.nonzero(grid.probability > occupied)
    pts = np.asarray(grid.origin) + (np.stack([cols, rows], axis=1) + 0.5) * grid.resolution
    out = np.full((len(ln), 2, 2), np.nan)
    for i, (a, r) in enumerate(ln):
        n, d = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        near = np.abs(pts @ n - r) < tolerance
        if near.any():
            t = np.sort(pts[near] @ d)
            cut = np.flatnonzero(np.diff(t) > max_gap)
            starts, ends = np.r_[0, cut + 1], np.r_[cut, len(t) - 1]
            k = int(np.argmax(t[ends] - t[starts]))
            out[i] = r * n + np.array([t[starts[k]], t[ends[k]]])[:, None] * d
    return out


def plot_slam(
    path: str | Path,
    grid: OccupancyGrid,
    trajectory: ArrayLike,
    reference: ArrayLike | None = None,
    lines: ArrayLike | None = None,
    corners: ArrayLike | None = None,
    title: str = "",
    size: float = 9.0,
    dpi: int = 150,
    levels: bool = False,
    reference_label: str = "reference",
) -> Path:
    """Write a PNG: the grid in grey, the estimated path (red), the reference (blue), the map's
    line features (green, cut to the occupied cells along them, :func:`line_extents`) and
    corners (black).

    Args:
        path: Output file.
        grid: The occupancy grid of the run.
        trajectory: ``(T, 3)`` estimated poses [m, m, rad].
        reference: ``(T, 3)`` reference poses expressed in the estimate's frame, or ``None``.
        lines: ``(n, 2)`` world lines ``(alpha, r)`` of the feature map, or ``None``.
        corners: ``(c, 2)`` world corners [m], or ``None``.
        title: Figure title.
        size: Figure side [inch].
        dpi: Resolution of the PNG.
        levels: Draw the grid in three levels (free, unknown, occupied) instead of its
            probability (a much smaller PNG).
        reference_label: Legend entry of the reference.

    Returns:
        The path written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    traj = np.asarray(trajectory, dtype=float)
    rows, cols = grid.shape
    x0, y0 = grid.origin
    extent = (x0, x0 + cols * grid.resolution, y0, y0 + rows * grid.resolution)
    fig, ax = plt.subplots(figsize=(size, size))
    prob = grid.probability
    if levels:
        prob = np.where(prob > 0.65, 1.0, np.where(prob < 0.35, 0.0, 0.4))
    ax.imshow(1.0 - prob, cmap="gray", origin="lower", extent=extent, vmin=0.0, vmax=1.0)
    if lines is not None:
        for seg in line_extents(lines, grid):
            if np.all(np.isfinite(seg)):
                ax.plot(seg[:, 0], seg[:, 1], color="tab:green", lw=0.8, alpha=0.8)
    if reference is not None:
        ref = np.asarray(reference, dtype=float)
        ax.plot(ref[:, 0], ref[:, 1], color="tab:blue", lw=0.8, label=reference_label)
    ax.plot(traj[:, 0], traj[:, 1], color="tab:red", lw=0.8, label="estimate")
    if corners is not None:
        c = np.asarray(corners, dtype=float).reshape(-1, 2)
        ax.plot(c[:, 0], c[:, 1], "k+", ms=4, label="corners")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(loc="upper right")
    return save_figure(fig, path, dpi=dpi)
