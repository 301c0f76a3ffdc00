"""Plots of evaluated episodes: a top-down view of the floor plan with the flown paths and the reference.

Only drawing here; the numbers come from :mod:`baselines.metrics`. The view is a map: east (NED
``y``) to the right, north (NED ``x``) up, metres, as :func:`uav_envs.maps.plot.plot_floor_plan`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from uav_envs.maps.plot import plot_floor_plan


def plot_trajectories(
    plan: Any,
    paths: Sequence[ArrayLike],
    path: str | Path,
    *,
    reference: ArrayLike | None = None,
    goal: ArrayLike | None = None,
    title: str = "",
    height: float = 1.0,
) -> Path:
    """Write a top-down PNG of the plan with the flown paths, the reference path and the goal.

    Args:
        plan: The :class:`~uav_envs.maps.FloorPlan`.
        paths: One NED path per episode, each shape ``(n, 2)`` or ``(n, 3)`` [m].
        path: Output file (PNG).
        reference: Reference path, NED ``(k, 2)`` or ``(k, 3)`` [m], drawn dashed.
        goal: Hover point NED ``(x, y[, z])`` [m], drawn as a star.
        title: Figure title.
        height: Height of the plan's cross-section [m].

    Returns:
        The written path.
    """
    ax = plot_floor_plan(plan, height=height, annotate=False, legend=False)
    fig = ax.get_figure(root=True)
    assert isinstance(fig, Figure)
    if reference is not None:
        r = np.asarray(reference, dtype=np.float64)
        ax.plot(r[:, 1], r[:, 0], "--", color="#e377c2", lw=2.0, label="task reference", zorder=5)
    colours = plt.get_cmap("tab10")
    for i, p in enumerate(paths):
        q = np.asarray(p, dtype=np.float64)
        if q.size == 0:
            continue
        label = "flown" if len(paths) == 1 else f"episode {i}"
        ax.plot(q[:, 1], q[:, 0], "-", color=colours(i % 10), lw=1.0, label=label, zorder=6)
        ax.plot(q[0, 1], q[0, 0], "o", color=colours(i % 10), ms=4, zorder=7)
    if goal is not None:
        g = np.asarray(goal, dtype=np.float64).reshape(-1)
        ax.plot(g[1], g[0], "*", color="#ff7f0e", ms=12, label="goal", zorder=8)
    ax.legend(loc="best", fontsize=8)
    if title:
        ax.set_title(title)
    return save_figure(fig, path)


def plot_hover_zoom(
    paths: Sequence[ArrayLike], goal: ArrayLike, path: str | Path, *, radius: float = 0.5, title: str = ""
) -> Path:
    """Write a close-up PNG of hover paths around the goal with the thesis's 0.5 m circle (section 4.7).

    Args:
        paths: NED paths, each ``(n, 2)`` or ``(n, 3)`` [m].
        goal: Hover point NED ``(x, y[, z])`` [m].
        path: Output file.
        radius: Radius of the drawn circle [m].
        title: Figure title.
    """
    g = np.asarray(goal, dtype=np.float64).reshape(-1)
    fig, ax = plt.subplots(figsize=(5, 5))
    for i, p in enumerate(paths):
        q = np.asarray(p, dtype=np.float64)
        ax.plot(q[:, 1] - g[1], q[:, 0] - g[0], lw=0.8, label=f"episode {i}")
    circle = plt.Circle((0.0, 0.0), radius, fill=False, ls="--", color="k")
    ax.add_patch(circle)
    ax.set_aspect("equal")
    ax.set_xlim(-1.5 * radius, 1.5 * radius)
    ax.set_ylim(-1.5 * radius, 1.5 * radius)
    ax.set_xlabel("y - y_goal (east) [m]")
    ax.set_ylabel("x - x_goal (north) [m]")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    return save_figure(fig, path)


def save_figure(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write ``fig`` to ``path`` (its folder created if missing), close it, and return the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return out
