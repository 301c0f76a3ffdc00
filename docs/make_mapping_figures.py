"""Draw the figures of ``docs/localization.md``: height from the vertical laser and the 3-D map.

Writes, under ``docs/figures/``:

- ``height_lab_room.png``: a flight at 1.2 m across three of ``lab_room``'s tables
  (``QuadWaypoints-v0`` with ``height_laser=True``, flown by the waypoint agent): the height of
  section 9.2.2 from each vertical scan with the IMU's roll and pitch, the true height, the
  barometer's (6.22) and what the scan's single downward beam reads, against the distance
  flown north;
- ``height_safmc2013.png``: the same through the window of ``safmc2013`` at 1.5 m (over its
  0.9 m sill);
- ``map_lab_room.png``: the occupied voxels of ``lab_room`` scanned by the servo-yawed laser
  of section 9.3 from five hover poses, beside the plan's own surface voxels (Fig. 9.3.3),
  coloured by height (grey, green, blue).

Prints the errors, the IoU and the cost per scan. ``--ply PATH`` also writes the map as PLY.
Run from the repository root: ``python docs/make_mapping_figures.py``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import gymnasium
import matplotlib.pyplot as plt
import numpy as np
from scipy import ndimage

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents import envinfo
from baselines.agents.waypoints import WaypointAgent
from baselines.estimation import baro_height
from baselines.features.lines import LineExtractionConfig
from baselines.localization.height import HeightConfig, HeightEstimator
from baselines.mapping import (
    OrientedBox,
    VoxelGrid,
    VoxelGridConfig,
    boxes_to_voxels,
    height_colors,
    iou,
    scan_to_world,
    surface_voxels,
    write_ply,
)
from uav_envs.frames import euler_to_rotation
from uav_envs.maps import load_floor_plan
from uav_envs.sensors.laser import Laser
from uav_envs.state import VehicleState

OUT = Path(__file__).resolve().parent / "figures"
FIELDS = ("t", "x", "y", "truth", "laser", "sigma", "valid", "baro", "beam")


def fly(plan_name: str, path: np.ndarray, seed: int = 1, min_line: float = 0.3) -> dict[str, np.ndarray]:
    """Fly ``path`` (rows ``(x, y, height)``) and estimate the height from every vertical scan.

    ``min_line`` is the line extractor's shortest line [m] (the 0.2 m deep window sill needs less
    than the default 0.3 m to show up as a line at all).
    """
    plan = load_floor_plan(plan_name)
    plan = dataclasses.replace(plan, waypoints={**plan.waypoints, "probe": path})
    env = gymnasium.make("uav_envs/QuadWaypoints-v0", height_laser=True, floor_plan=plan, path="probe")
    obs, info = env.reset(seed=seed)
    laser = envinfo.sensor(env, "height_laser")
    cfg = HeightConfig(lines=LineExtractionConfig(min_length=min_line))
    est = HeightEstimator(laser.angles, laser.mount.rotation, laser.mount.position, cfg)
    agent = WaypointAgent("quadrotor", envinfo.control_dt(env), path, speed=0.5)
    agent.reset()
    p0 = envinfo.baro_p0(env)
    rows, levels, cost = [], [], []
    last_scan = -1.0
    for _ in range(3000):
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        if terminated or truncated:
            break
        t_scan = float(info.get("sample_time", {}).get("height_laser", info["t"]))
        if t_scan == last_scan:
            continue
        last_scan = t_scan
        roll, pitch = (float(v) for v in obs["imu"][6:8])
        t0 = time.perf_counter()
        e = est.estimate(obs["height_laser"], roll, pitch)
        cost.append(time.perf_counter() - t0)
        pos = info["state"]["position"]
        baro = baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), p0)
        # What a one-beam range finder pointing down would give: the middle beam, tilt-compensated.
        down = float(obs["height_laser"][laser.n_beams // 2])
        beam = down * math.cos(roll) * math.cos(pitch) + float(laser.mount.position[2])
        rows.append((info["t"], pos[0], pos[1], -pos[2], e.height, e.sigma, e.valid, baro, beam))
        # Level lines at least 0.1 m above the floor found (table tops, sills).
        levels.append([v.depth for v in e.levels if e.valid and v.depth < e.height - 0.1])
    env.close()
    out = {k: np.array([r[i] for r in rows]) for i, k in enumerate(FIELDS)}
    out["cost"] = np.array(cost)
    out["nearer"] = np.array([min(d) if d else np.nan for d in levels])
    return out


def plot_height(
    data: dict[str, np.ndarray], title: str, spans: list[tuple[float, float]], file: Path
) -> None:
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for i, (a, b) in enumerate(spans):
        ax.axvspan(a, b, color="0.9", label="under the vehicle: table / sill" if i == 0 else None)
    x = data["x"]
    ax.plot(x, data["baro"], ".", ms=3, color="tab:orange", label="barometer (6.22)")
    ax.plot(x, data["beam"], "-", lw=1, color="tab:red", label="one beam straight down")
    ax.plot(x, data["truth"], "-", color="k", lw=1.5, label="true height")
    ax.plot(x, data["laser"], ".", ms=3, color="tab:blue", label="vertical laser (9.8)-(9.9)")
    ax.plot(
        x,
        data["truth"] - data["nearer"],
        "x",
        ms=3,
        color="tab:green",
        label="highest level line 0.1 m or more above the floor",
    )
    ax.set_xlabel("north x [m]")
    ax.set_ylabel("height above the floor [m]")
    ax.set_title(title)
    ax.set_ylim(0.0, 2.0)
    ax.legend(loc="lower right", fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(file, dpi=130)
    plt.close(fig)


def summarise(name: str, d: dict[str, np.ndarray]) -> None:
    err = d["laser"] - d["truth"]
    berr = d["baro"] - d["truth"]
    print(
        f"{name}: {len(err)} scans, valid {d['valid'].mean():.3f}; "
        f"laser rms {np.sqrt(np.nanmean(err**2)):.4f} m, "
        f"max {np.nanmax(np.abs(err)):.4f} m, mean sigma {np.nanmean(d['sigma']):.4f} m; barometer rms "
        f"{np.sqrt(np.mean(berr**2)):.4f} m, max {np.max(np.abs(berr)):.4f} m; "
        f"one beam down: max error {np.max(np.abs(d['beam'] - d['truth'])):.3f} m; "
        f"{1e3 * np.median(d['cost']):.1f} ms a scan (median); scans with a level line 0.1 m above the floor "
        f"{np.isfinite(d['nearer']).sum()}"
    )


def scan_map(ply: Path | None) -> None:
    env = gymnasium.make("uav_envs/QuadWaypoints-v0", floor_plan="lab_room")
    env.reset(seed=0)
    base: Any = env.unwrapped
    world, plan = base.world, base.plan
    laser = Laser.rotating_scanner(servo_rate=math.pi / 2)
    laser.reset(np.random.default_rng(0))
    cfg = VoxelGridConfig.covering((-0.2, -0.2, -3.2), (9.2, 7.2, 0.2), 0.1, align=0.05)
    grid = VoxelGrid(cfg)
    poses = [(2.0, 1.5, 1.2), (6.5, 1.5, 1.2), (6.5, 5.5, 1.2), (2.0, 5.5, 1.2), (4.9, 3.5, 1.6)]
    cost = []
    for x, y, h in poses:
        euler = np.array([0.02, -0.03, 0.5])
        pos = np.array([x, y, -h])
        state = VehicleState(pos, np.zeros(3), euler, np.zeros(3), euler_to_rotation(*euler))
        for t in np.arange(0.0, 2.0, 1.0 / 40.0):  # half a servo turn at the UTM-30LX's 40 Hz
            ranges = laser.measure(laser.true_ranges(world, state, t))
            mount = laser.mount_at(t)
            t0 = time.perf_counter()
            pts, origin, _ = scan_to_world(
                ranges,
                laser.angles,
                mount.rotation,
                mount.position,
                pos,
                euler,
                laser.min_range,
                laser.max_range,
            )
            grid.update(origin, pts)
            cost.append(time.perf_counter() - t0)
    env.close()
    boxes = [OrientedBox(s.center, s.length, s.width, s.yaw, -s.z_max, -s.z_min) for s in plan.solids]
    truth = surface_voxels(boxes_to_voxels(boxes, cfg))
    occ = grid.occupied()
    near = ndimage.binary_dilation(truth, structure=np.ones((3, 3, 3), dtype=bool))
    print(
        f"lab_room map: {grid.scans} scans, {occ.sum()} occupied voxels of 0.1 m, {truth.sum()} true surface "
        f"voxels; IoU {iou(occ, truth):.3f}, precision {(occ & truth).sum() / occ.sum():.3f} "
        f"({(occ & near).sum() / occ.sum():.3f} within one voxel), "
        f"recall {(occ & truth).sum() / truth.sum():.3f}; "
        f"{1e3 * np.median(cost):.1f} ms a scan (median, transform + update)"
    )
    fig = plt.figure(figsize=(11, 5))
    for k, (cells, title) in enumerate(
        [(truth, "(a) the plan's surface voxels"), (occ, "(b) the scanned map")]
    ):
        c = grid.centers(np.argwhere(cells))
        c = c[-c[:, 2] < 2.9]  # hide the ceiling to see inside
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.scatter(c[:, 1], c[:, 0], -c[:, 2], c=height_colors(-c[:, 2], 0.0, 2.9) / 255.0, s=1.0, marker="s")
        ax.set_xlabel("east y [m]")
        ax.set_ylabel("north x [m]")
        ax.set_zlabel("height [m]")
        ax.set_box_aspect((7.4, 9.4, 3.2))
        ax.view_init(elev=35, azim=-120)
        ax.set_title(title)
    fig.suptitle("lab_room, 0.1 m voxels, ceiling hidden; 5 poses x half a servo turn (section 9.3)")
    fig.tight_layout()
    fig.savefig(OUT / "map_lab_room.png", dpi=130)
    plt.close(fig)
    if ply is not None:
        pts = grid.occupied_points()
        write_ply(
            ply,
            pts,
            height_colors(-pts[:, 2]),
            up=True,
            comment="lab_room occupied voxels, x north y west z up",
        )
        print(f"wrote {ply}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ply", type=Path, default=None, help="also write the lab_room map as PLY")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    lab = fly("lab_room", np.array([[1.6, 2.6, 1.2], [6.6, 2.6, 1.2]]))
    summarise("lab_room tables", lab)
    plot_height(
        lab,
        "lab_room: across table_1, table_3 and table_5 (tops at 0.75 m) at 1.2 m",
        [(2.5, 3.1), (3.9, 4.5), (5.3, 5.9)],
        OUT / "height_lab_room.png",
    )
    saf = fly("safmc2013", np.array([[3.5, 3.0, 1.5], [6.5, 3.0, 1.5]]), min_line=0.15)
    summarise("safmc2013 window", saf)
    plot_height(
        saf,
        "safmc2013: through the window (sill at 0.9 m, x 4.9-5.1) at 1.5 m",
        [(4.9, 5.1)],
        OUT / "height_safmc2013.png",
    )
    scan_map(args.ply)


if __name__ == "__main__":
    main()
