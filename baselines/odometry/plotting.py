"""Plot of an odometry trajectory over the reference poses of a log (top-down, metres)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import ArrayLike

from baselines.plotting import save_figure


def plot_odometry(
    path: str | Path,
    estimate: ArrayLike,
    reference: ArrayLike | None = None,
    title: str = "",
    label: str = "ICP odometry",
) -> Path:
    """Write a PNG of the estimated path over the reference path.

    Args:
        path: Output file (PNG; its folder is created).
        estimate: Estimated poses ``(x, y, theta)`` or positions, shape ``(n, 3)`` or ``(n, 2)`` [m].
        reference: Reference poses, same layout, or ``None``.
        title: Figure title.
        label: Legend entry of the estimate.

    Returns:
        The path written.
    """
    est = np.asarray(estimate, dtype=np.float64)
    fig, ax = plt.subplots(figsize=(7, 6))
    if reference is not None:
        ref = np.asarray(reference, dtype=np.float64)
        ax.plot(ref[:, 0], ref[:, 1], color="0.5", lw=1.2, ls="--", label="reference (GMapping)")
    ax.plot(est[:, 0], est[:, 1], color="C0", lw=1.0, label=label)
    ax.plot(est[0, 0], est[0, 1], "ko", ms=4, label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=8)
    if title:
        ax.set_title(title)
    return save_figure(fig, path)
