"""Figures of a SLAM run: occupancy grid, feature map and trajectory over the reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from baselines.plotting import save_figure
from baselines.slam.occupancy import OccupancyGrid


def plot_slam(
    path: str | Path,
    grid: OccupancyGrid,
    trajectory: ArrayLike,
    reference: ArrayLike | None = None,
    lines: ArrayLike | None = None,
    corners: ArrayLike | None = None,
    title: str = "",
) -> Path:
    """Write a PNG: the grid in grey, the estimated path (red), the reference (blue, aligned at
    the first pose), the map's line features (green, clipped to the grid) and corners (black).

    Args:
        path: Output file.
        grid: The occupancy grid of the run.
        trajectory: ``(T, 3)`` estimated poses [m, m, rad].
        reference: ``(T, 3)`` reference poses expressed in the estimate's frame, or ``None``.
        lines: ``(n, 2)`` world lines ``(alpha, r)`` of the feature map, or ``None``.
        corners: ``(c, 2)`` world corners [m], or ``None``.
        title: Figure title.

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
    fig, ax = plt.subplots(figsize=(9, 9))
    ax.imshow(1.0 - grid.probability, cmap="gray", origin="lower", extent=extent, vmin=0.0, vmax=1.0)
    if lines is not None:
        for a, r in np.asarray(lines, dtype=float).reshape(-1, 2):
            n, d = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
            t = np.linspace(-200.0, 200.0, 2)
            seg = r * n + t[:, None] * d
            ax.plot(seg[:, 0], seg[:, 1], color="tab:green", lw=0.3, alpha=0.4)
    if reference is not None:
        ref = np.asarray(reference, dtype=float)
        ax.plot(ref[:, 0], ref[:, 1], color="tab:blue", lw=1.0, label="reference")
    ax.plot(traj[:, 0], traj[:, 1], color="tab:red", lw=1.0, label="estimate")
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
    return save_figure(fig, path, dpi=150)
