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


#: A 12 m x 8 m hall: four walls (as (alpha, r) world lines with their segments) and two
#: rectangular pillars, whose outer corners and faces are features too.
def hall_world() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments ``(s, 2, 2)``, their world lines ``(s, 2)`` and the corners ``(c, 2)``."""
    rects = [((-2.0, -2.0), (10.0, 6.0)), ((2.0, 1.5), (2.6, 2.1)), ((6.0, 2.0), (6.6, 2.6))]
    segs, corners = [], []
    for (x0, y0), (x1, y1) in rects:
        pts = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        corners.extend(pts)
        for a in range(4):
            segs.append([pts[a], pts[(a + 1) % 4]])
    seg = np.array(segs)
    d = seg[:, 1] - seg[:, 0]
    n = np.stack([d[:, 1], -d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
    r = np.einsum("ij,ij->i", n, seg[:, 0])
    n = np.where((r < 0)[:, None], -n, n)
    lines = np.stack([np.arctan2(n[:, 1], n[:, 0]), np.abs(r)], axis=1)
    return seg, lines, np.array(corners)


@dataclass
class FeatureRun:
    poses: np.ndarray  # (T, 3) true poses at each scan
    odometry: np.ndarray  # (T - 1, 3) noisy increments between scans
    frames: list[tuple[np.ndarray, np.ndarray]]  # per scan: robot-frame lines (k, 2), corners (c, 2)
    line_ids: list[np.ndarray]
    corner_ids: list[np.ndarray]


def simulate_features(
    rng: np.random.Generator,
    scans: int,
    odometry_std: tuple[float, float, float],
    line_std: tuple[float, float],
    corner_std: float,
    max_range: float = 6.0,
) -> FeatureRun:
    """Drive a lap of the hall (0.1 m a scan) and observe walls and corners within ``max_range``."""
    seg, lines, corners = hall_world()
    centre, radii = np.array([4.0, 2.0]), np.array([4.5, 2.8])
    phase = np.linspace(0.0, 2.0 * np.pi * 0.9, scans)
    pos = centre + radii * np.stack([np.sin(phase), -np.cos(phase)], axis=1)
    vel = np.gradient(pos, axis=0)
    poses = np.column_stack([pos, np.arctan2(vel[:, 1], vel[:, 0])])
    poses[:, 2] = np.unwrap(poses[:, 2])
    from baselines.geometry import wrap_angles
    from baselines.slam.geometry import relative

    poses[:, 2] = wrap_angles(poses[:, 2])
    inc = relative(poses[:-1], poses[1:])
    odo = inc + rng.normal(0.0, odometry_std, size=inc.shape)
    frames, lids, cids = [], [], []
    for p in poses:
        # Walls whose nearest point lies within range.
        t = np.clip(
            np.einsum("sj,sj->s", p[:2] - seg[:, 0], seg[:, 1] - seg[:, 0])
            / np.einsum("sj,sj->s", seg[:, 1] - seg[:, 0], seg[:, 1] - seg[:, 0]),
            0.0,
            1.0,
        )
        near = seg[:, 0] + t[:, None] * (seg[:, 1] - seg[:, 0])
        vis_l = np.flatnonzero(np.linalg.norm(near - p[:2], axis=1) < max_range)
        a = lines[vis_l, 0] - p[2]
        r = lines[vis_l, 1] - (p[0] * np.cos(lines[vis_l, 0]) + p[1] * np.sin(lines[vis_l, 0]))
        a = np.where(r < 0, a + np.pi, a)
        obs_l = np.stack([wrap_angles(a), np.abs(r)], axis=1) + rng.normal(0.0, line_std, (len(vis_l), 2))
        zc = to_robot_frame(p, corners)
        vis_c = np.flatnonzero(np.linalg.norm(zc, axis=1) < max_range)
        obs_c = zc[vis_c] + rng.normal(0.0, corner_std, (len(vis_c), 2))
        frames.append((obs_l, obs_c))
        lids.append(vis_l)
        cids.append(vis_c)
    return FeatureRun(poses, odo, frames, lids, cids)


def cast_hall(pose: np.ndarray, angles: np.ndarray, max_range: float = 30.0) -> np.ndarray:
    """Exact ranges of beams from ``pose`` against the hall's segments (``max_range``: no return)."""
    seg, _, _ = hall_world()
    th = angles + pose[2]
    d = np.stack([np.cos(th), np.sin(th)], axis=1)  # (n, 2)
    a, e = seg[:, 0], seg[:, 1] - seg[:, 0]  # (s, 2)
    w = a - pose[:2]
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / den
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / den
    ok = (t > 1e-9) & (u >= 0.0) & (u <= 1.0) & np.isfinite(t)
    r = np.where(ok, t, np.inf).min(axis=1)
    return np.where(np.isfinite(r) & (r < max_range), r, max_range)


@dataclass
class ScanLogStub:
    """The fields of a LaserLog that the SLAM pipeline reads."""

    timestamps: np.ndarray
    ranges: np.ndarray
    angles: np.ndarray
    max_range: float
    odometry: np.ndarray | None
    reference: np.ndarray | None


def simulate_scans(
    rng: np.random.Generator, scans: int, odometry_std: tuple[float, float, float], range_std: float
) -> ScanLogStub:
    """A 180-beam log of a lap of the hall: noisy ranges, noisy cumulative odometry, true poses."""
    from baselines.slam.geometry import compose

    run = simulate_features(rng, scans, odometry_std, (1e-3, 1e-3), 1e-3)
    angles = np.deg2rad(np.arange(-90.0, 90.0, 1.0))
    ranges = np.array([cast_hall(p, angles) for p in run.poses])
    hit = ranges < 30.0
    ranges = np.where(hit, ranges + rng.normal(0.0, range_std, ranges.shape), ranges)
    odo = [run.poses[0]]
    for u in run.odometry:
        odo.append(compose(odo[-1], u))
    return ScanLogStub(np.arange(scans) * 0.1, ranges, angles, 30.0, np.array(odo), run.poses.copy())
