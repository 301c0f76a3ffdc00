"""Synthetic SLAM worlds with exact ground truth, shared by the SLAM tests."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.slam.geometry import compose, to_robot_frame


@dataclass
class PointRun:
    """A simulated run: true poses, noisy odometry and per-step noisy landmark observations."""

    landmarks: np.ndarray  # (N, 2)
    poses: np.ndarray  # (T + 1, 3) true poses, poses[0] = origin
    odometry: np.ndarray  # (T, 3) noisy increments
    observations: list[tuple[np.ndarray, np.ndarray]]  # per step: (z (k, 2), landmark ids (k,))


def corner_world() -> np.ndarray:
    """Landmarks on both sides of a loop of radius 4 m around (0, 4)."""
    ang = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)
    inner = np.stack([2.5 * np.sin(ang), 4.0 - 2.5 * np.cos(ang)], axis=1)
    outer = np.stack([5.5 * np.sin(ang + 0.2), 4.0 - 5.5 * np.cos(ang + 0.2)], axis=1)
    return np.vstack([inner, outer])


def simulate_points(
    rng: np.random.Generator,
    steps: int,
    odometry_std: tuple[float, float, float],
    observation_std: float,
    max_range: float = 4.0,
    landmarks: np.ndarray | None = None,
) -> PointRun:
    """Drive a circle of radius 4 m (0.2 m a step) observing landmarks within ``max_range``."""
    lm = corner_world() if landmarks is None else landmarks
    u = np.array([0.2, 0.0, 0.05])
    poses = [np.zeros(3)]
    odo, obs = [], []
    for _ in range(steps):
        poses.append(compose(poses[-1], u))
        odo.append(u + rng.normal(0.0, odometry_std, size=3))
        z = to_robot_frame(poses[-1], lm)
        ids = np.flatnonzero(np.linalg.norm(z, axis=1) < max_range)
        obs.append((z[ids] + rng.normal(0.0, observation_std, size=(len(ids), 2)), ids))
    return PointRun(lm, np.array(poses), np.array(odo), obs)
