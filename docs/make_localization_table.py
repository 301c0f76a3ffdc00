"""Table 9.1 in simulation: planar known-map localization at stationary points, a window pass, furniture.

For each point the quadrotor of ``uav_envs/QuadHover-v0`` (``noise=True``) is held at the point
with ``world.set_pose`` and jittered as a hovering vehicle would be (2 cm per axis, 0.5 deg of
yaw, 1 deg of roll and pitch, drawn anew for every scan); the simulator's UTM-30LX takes a noisy
scan there (its own range noise and quantisation), and :class:`PlanarLocalizer`, started at the
point's true pose, tracks ``(x, y, yaw)`` from the scans and the true roll and pitch (the IMU's).
The RMS error per axis is over ``--scans`` scans per point.

Also reported: ``safmc2013`` (walls at 45 deg) at the four stations of Table 9.1's positions; a
pass through the window of its middle wall at 0.5 m/s; ``lab_room`` with the cabinet missing
from the known map (furniture not in the map).

Run: ``python docs/make_localization_table.py [--scans 50] [--seed 0]``; prints Markdown.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np

import uav_envs  # noqa: F401
from baselines.localization.planar import (
    KnownMap,
    LocalizationResult,
    PlanarLocalizer,
    PlanarLocalizerConfig,
    known_map_from_plan,
)
from uav_envs.maps import load_floor_plan
from uav_envs.maps.model import FloorPlan, Pose

POINTS: dict[str, list[tuple[float, float]]] = {
    "lab_room": [(1.5, 1.2), (4.0, 1.5), (7.0, 5.8), (2.0, 4.0)],
    "hall_pillars": [(10.0, 10.0), (2.0, 1.4), (27.0, 10.0), (19.0, 17.5)],
    "safmc2013": [(-2.0, -4.0), (2.0, -5.0), (11.0, -3.0), (1.0, 6.0)],
}
HEIGHT = 1.0  # hover height [m]


def with_hover(plan: FloorPlan, x: float, y: float) -> FloorPlan:
    """The plan with the ``hover`` start and ``hover_point`` goal QuadHover needs."""
    return dataclasses.replace(
        plan,
        starts={**plan.starts, "hover": Pose((x, y), HEIGHT, 0.0)},
        goals={**plan.goals, "hover_point": (x, y, HEIGHT)},
    )


class Scanner:
    """Noisy scans of the environment's laser at poses set with ``world.set_pose``."""

    def __init__(self, plan: FloorPlan, seed: int) -> None:
        x, y = POINTS.get(plan.name, [(0.0, 0.0)])[0]
        self.env = gymnasium.make("uav_envs/QuadHover-v0", floor_plan=with_hover(plan, x, y), noise=True)
        self.env.reset(seed=seed)
        base: Any = self.env.unwrapped
        self.world, self.body = base.world, base.body
        self.laser = base.suite.sensors["laser"]
        self.angles = np.asarray(self.laser.angles, dtype=np.float64)
        self.scan_height = HEIGHT - float(self.laser.mount.position[2])  # FRD z up is negative

    def config(self) -> PlanarLocalizerConfig:
        return PlanarLocalizerConfig(
            mount_rotation=np.asarray(self.laser.mount.rotation, dtype=np.float64),
            mount_position=np.asarray(self.laser.mount.position, dtype=np.float64),
            max_range=float(self.laser.max_range),
        )

    def scan(self, pose: Sequence[float], roll: float, pitch: float) -> np.ndarray:
        self.world.set_pose(self.body, [pose[0], pose[1], -HEIGHT], (roll, pitch, pose[2]))
        state = self.world.state(self.body)
        return np.asarray(self.laser.measure(self.laser.true_ranges(self.world, state)), dtype=np.float64)

    def close(self) -> None:
        self.env.close()


def track(
    scanner: Scanner, known: KnownMap, truths: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, list[LocalizationResult], float]:
    """Errors ``(n, 3)`` of the localizer over the true poses ``(n, 3)``, its results and ms per scan."""
    loc = PlanarLocalizer(known, scanner.config())
    loc.reset(truths[0])
    errors, results, cost = [], [], 0.0
    for truth in truths:
        roll, pitch = rng.normal(0.0, math.radians(1.0), 2)
        ranges = scanner.scan(truth, roll, pitch)
        t0 = time.perf_counter()
        res = loc.update(ranges, scanner.angles, roll, pitch)
        cost += time.perf_counter() - t0
        results.append(res)
        errors.append([*(res.pose[:2] - truth[:2]), math.remainder(res.pose[2] - truth[2], 2 * math.pi)])
    return np.array(errors), results, 1e3 * cost / len(truths)


def hover_truths(x: float, y: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` poses of a vehicle hovering at ``(x, y)``, yaw 0, jittered."""
    jitter = rng.normal(0.0, [0.02, 0.02, math.radians(0.5)], (n, 3))
    jitter[0] = 0.0
    return np.array([x, y, 0.0]) + jitter


def row(label: str, err: np.ndarray, results: list[LocalizationResult], ms: float) -> str:
    rms = np.sqrt(np.mean(err**2, axis=0))
    worst = float(np.max(np.hypot(err[:, 0], err[:, 1])))
    bad = sum(not r.position_valid for r in results)
    amb = sum(r.heading_ambiguous for r in results)
    corners = np.mean([r.n_corners_matched for r in results])
    return (
        f"| {label} | ({rms[0]:.3f}, {rms[1]:.3f}) | {math.degrees(rms[2]):.2f} | {worst:.3f} | "
        f"{corners:.1f} | {bad} | {amb} | {ms:.1f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scans", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    print(
        "| Case | RMS error (x, y) [m] | RMS yaw [deg] | worst [m] | corners paired | "
        "no position fix | ambiguous | ms/scan |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, points in POINTS.items():
        plan = load_floor_plan(name)
        scanner = Scanner(plan, args.seed)
        known = known_map_from_plan(plan, scanner.scan_height)
        for x, y in points:
            err, res, ms = track(scanner, known, hover_truths(x, y, args.scans, rng), rng)
            print(row(f"{name} ({x:g}, {y:g})", err, res, ms))
        if name == "safmc2013":
            # Through the window of the middle wall (x = 5, y 2.25-3.75) at 0.5 m/s, 10 Hz.
            xs = np.arange(2.0, 8.0 + 1e-9, 0.05)
            truths = np.column_stack([xs, np.full_like(xs, 3.0), np.zeros_like(xs)])
            err, res, ms = track(scanner, known, truths, rng)
            print(row("safmc2013 window pass x 2 -> 8, y 3", err, res, ms))
        if name == "lab_room":
            # The cabinet (0.5 x 2.0 m, 1.9 m tall, at x 0.2, y 5.5) not in the known map.
            kept = tuple(o for o in plan.obstacles if o.name != "cabinet")
            bare = dataclasses.replace(plan, obstacles=kept)
            known_bare = known_map_from_plan(bare, scanner.scan_height)
            for x, y in [(2.0, 4.0), (1.2, 5.5)]:
                err, res, ms = track(scanner, known_bare, hover_truths(x, y, args.scans, rng), rng)
                print(row(f"lab_room ({x:g}, {y:g}), cabinet not in map", err, res, ms))
        scanner.close()


if __name__ == "__main__":
    main()
