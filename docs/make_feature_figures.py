"""Draw the laser line and corner features of one simulated and one real scan for ``docs/features.md``.

Writes ``docs/figures/features_sim_lab_room.png`` (a noisy UTM-30LX scan of ``lab_room`` from
``QuadWaypoints-v0`` at reset, with the plan's walls moved into the scanner frame by the true
pose) and ``docs/figures/features_intel.png`` (one scan of the Intel Research Lab log, read
from ``../shared/datasets``). Run from the repository root: ``python docs/make_feature_figures.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import gymnasium
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Ellipse

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents.envinfo import laser_geometry
from baselines.features import Corner, LineExtractionConfig, LineSegment, extract_features, range_sigma
from uav_envs.frames import euler_to_rotation

OUT = Path(__file__).resolve().parent / "figures"
INTEL = Path(__file__).resolve().parents[1] / ".." / "shared" / "datasets" / "intel" / "intel_gfs.json"
#: The Intel scan drawn (its index in time order).
INTEL_SCAN = 287


def draw(
    ax: Axes,
    ranges: np.ndarray,
    angles: np.ndarray,
    lines: list[LineSegment],
    corners: list[Corner],
    walls: np.ndarray | None = None,
) -> None:
    """Returns (red), true walls (grey), lines (blue) and corners with 3-sigma ellipses ×10."""
    ok = ranges > 0
    if walls is not None:
        for w in walls:
            ax.plot(w[:, 0], w[:, 1], color="0.6", lw=3, alpha=0.5, zorder=1)
    ax.plot(
        ranges[ok] * np.cos(angles[ok]), ranges[ok] * np.sin(angles[ok]), ".", ms=2, color="tab:red", zorder=2
    )
    for line in lines:
        ax.plot(line.end_points[:, 0], line.end_points[:, 1], "-", color="tab:blue", lw=1.8, zorder=3)
        ax.plot(line.end_points[:, 0], line.end_points[:, 1], "|", color="tab:blue", ms=6, zorder=3)
    for c in corners:
        vals, vecs = np.linalg.eigh(c.covariance)
        width, height = 2 * 3 * 10 * np.sqrt(np.maximum(vals, 0.0))
        ang = np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1]))
        color = "tab:purple" if c.convex else "tab:green"
        ax.add_patch(
            Ellipse(tuple(c.position), width, height, angle=ang, fc="none", ec=color, lw=1.2, zorder=4)
        )
        ax.plot(*c.position, "o", color=color, ms=4, zorder=4)
    ax.plot(0, 0, "k^", ms=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)


def simulated() -> Path:
    env = gymnasium.make("uav_envs/QuadWaypoints-v0", noise=True, floor_plan="lab_room")
    obs, info = env.reset(seed=0)
    geo = laser_geometry(env)
    plan = env.unwrapped.plan
    env.close()
    state = info["state"]
    r_nb = euler_to_rotation(*state["euler"])
    r_ns = r_nb @ geo.mount_rotation
    origin = state["position"] + r_nb @ geo.mount_position
    walls = plan.wall_lines(height=-float(origin[2]))
    q = np.column_stack([walls.reshape(-1, 2), np.full(walls.size // 2, origin[2])]) - origin
    walls_s = (q @ r_ns)[:, :2].reshape(-1, 2, 2)
    ranges = np.asarray(obs["laser"], dtype=np.float64)
    sigma = range_sigma(np.where(ranges > 0, ranges, 1.0))
    lines, corners = extract_features(
        ranges, geo.angles, sigma, LineExtractionConfig(max_range=geo.max_range)
    )
    fig, ax = plt.subplots(figsize=(7, 6))
    draw(ax, ranges, geo.angles, lines, corners, walls_s)
    ax.set_title(f"lab_room, UTM-30LX (scanner frame, y right): {len(lines)} lines, {len(corners)} corners")
    ax.invert_yaxis()  # y to the right of x when seen from above: draw it as a map seen from above
    path = OUT / "features_sim_lab_room.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"{path.name}: {len(lines)} lines, {len(corners)} corners")
    return path


def intel() -> Path | None:
    if not INTEL.is_file():
        print(f"no Intel log at {INTEL}; skipped")
        return None
    data = json.loads(INTEL.read_text())["map"]
    key = sorted(data, key=float)[INTEL_SCAN]
    ranges = np.asarray(data[key]["range"], dtype=np.float64)
    angles = np.radians(np.arange(-90.0, 90.0, 1.0))
    ranges = np.where(ranges < 80.0, ranges, 0.0)
    sigma = range_sigma(np.where(ranges > 0, ranges, 1.0), 0.01, 0.01)
    lines, corners = extract_features(ranges, angles, sigma, LineExtractionConfig(max_range=80.0))
    fig, ax = plt.subplots(figsize=(7, 6))
    draw(ax, ranges, angles, lines, corners)
    ax.set_title(
        f"Intel Research Lab, scan {INTEL_SCAN} (y left): {len(lines)} lines, {len(corners)} corners"
    )
    path = OUT / "features_intel.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"{path.name}: {len(lines)} lines, {len(corners)} corners")
    return path


if __name__ == "__main__":
    OUT.mkdir(exist_ok=True)
    simulated()
    intel()
