"""Drift per metre travelled and cost per update of every estimator of the project, on simulated flights.

Run from the repository root: ``python docs/make_estimator_table.py [--quick] [--seed 0]
[--out docs/estimators_table.md]``. It prints a markdown table (and writes it to ``--out`` if
given); ``docs/estimators.md`` explains it.

Three flights are recorded first (sensor noise on, the vehicle flown on the true state, so that
every estimator sees the same sensors and none of them steers):

* ``lab lap``: ``uav_envs/QuadWaypoints-v0`` in ``lab_room`` (the 5.5 m x 4.6 m rectangle,
  20.2 m a lap) flown by ``quadrotor-waypoints-oracle``, camera ``"down"``, the UTM-30LX (40 Hz);
* ``corridor``: ``uav_envs/QuadNavigate-v0`` in ``corridor``, camera ``"forward"`` and the vertical
  height scanner (section 9.2.2) beside the UTM-30LX, flown north at 0.5 m/s by
  :class:`~baselines.wrappers.velocity_command.OracleVelocityCommand` (as
  ``docs/vo_method1_corridor.py``);
* ``corner square``: ``uav_envs/QuadHover-v0`` in ``corner``, a 1 m square from the hover point
  at 0.3 m/s, facing the corner as the corner-hover agents do, by the same command wrapper.

Each estimator is then run on the recorded observations as an agent would run it, one call per
new sample of its sensor, and scored against ``info["state"]``:

* laser odometry, :class:`baselines.odometry.icp.Icp` (point-to-line, IMU yaw increment), and the
  older :func:`baselines.odometry.scan_matching.match_scans` (heading from the IMU), both on the
  levelled scan (:meth:`baselines.geometry.LaserGeometry.level_points`), started at the true pose;
* visual odometry method 2 (:class:`~baselines.odometry.visual.DownwardVisualOdometry` with the
  optical flow and the barometer's height (6.22)) and method 1
  (:class:`~baselines.odometry.visual.ForwardVisualOdometry`, the beams of both scanners), their
  velocities integrated over each frame pair (a pair without an estimate keeps the last one;
  method 1 also with a plain speed gate, estimates over 1.5 m/s counted as none);
* the NED Kalman filter with method 2: the estimator of ``quadrotor-hover-vo``
  (:class:`baselines.agents.visual_hover.VisualHoverAgent`, run on every step, its sticks unused);
* FastSLAM (:class:`baselines.slam.fastslam.FastSlam` on
  :func:`baselines.slam.pipeline.scan_features`, no odometry);
* planar known-map localization (:class:`baselines.localization.planar.PlanarLocalizer` on the
  plan's corners and walls, started at the true pose, IMU yaw), with the chapter-8 line
  extraction;
* the wall-state filter of the corner-hover agents
  (:class:`baselines.estimation.wall_state.WallStateEstimator` as ``quadrotor-hover-sensors``
  builds it), on the corner square.

Figures: the final horizontal position error over the true horizontal distance flown (the drift
per metre; for the map-based estimators it does not grow with distance and is shown for
comparison only), the RMS position error over the run, ``evo``'s mean translational RPE over 1 m
spans (:func:`baselines.odometry.scoring.score`), and the median and mean processor time of one
update (``time.process_time_ns`` around the call; the feature extraction is part of the FastSLAM
and localization updates, the optical flow part of the visual ones). A reference
(:data:`REFERENCE_OP`, a 320 x 240 ``cv2.GaussianBlur``) is timed in the same run so that costs can
be compared across machine loads.
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import gymnasium
import numpy as np

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents.envinfo import baro_p0, laser_geometry, plan, sensor
from baselines.agents.registry import make_agent
from baselines.agents.visual_hover import VisualHoverAgent
from baselines.geometry import LaserGeometry, wrap_angle
from baselines.localization.planar import PlanarLocalizer, PlanarLocalizerConfig, known_map_from_plan
from baselines.odometry.icp import Icp, compose
from baselines.odometry.optical_flow import OpticalFlowTracker
from baselines.odometry.scan_matching import match_scans
from baselines.odometry.scoring import score
from baselines.odometry.visual import DownwardVisualOdometry, ForwardVisualOdometry
from baselines.slam.fastslam import FastSlam
from baselines.slam.pipeline import scan_features
from baselines.wrappers.velocity_command import OracleVelocityCommand
from uav_envs.sensors.barometer import pressure_to_height

try:
    from tqdm import tqdm
except ImportError:  # pragma: no cover - tqdm is a dependency of the training extra
    tqdm = None

#: Control rate of the environments [Hz].
RATE = 50.0


# ----------------------------------------------------------------------------------- recording
@dataclass
class Recording:
    """One simulated flight: the observations and the truth at every control step.

    Attributes:
        name: Short name of the flight.
        note: What was flown.
        obs: The observation of each step (sensor entries, copied).
        sample_time: ``info["sample_time"]`` of each step.
        position: True NED position of each step [m], ``(n, 3)``.
        euler: True attitude of each step [rad], ``(n, 3)``.
        geometry: Laser geometries by observation key.
        p0: Barometer floor pressure (6.22) [Pa].
        plan: The floor plan flown.
        agents: Estimators built from the environment before it was closed, by name.
    """

    name: str
    note: str
    obs: list[dict[str, np.ndarray]] = field(default_factory=list)
    sample_time: list[dict[str, float]] = field(default_factory=list)
    position: list[np.ndarray] = field(default_factory=list)
    euler: list[np.ndarray] = field(default_factory=list)
    geometry: dict[str, LaserGeometry] = field(default_factory=dict)
    p0: float = 0.0
    plan: Any = None
    agents: dict[str, Any] = field(default_factory=dict)

    def add(self, obs: dict[str, Any], info: dict[str, Any]) -> None:
        """Keep one step."""
        self.obs.append({k: np.array(v) for k, v in obs.items() if k != "goal"})
        self.sample_time.append(dict(info["sample_time"]))
        self.position.append(np.asarray(info["state"]["position"], dtype=np.float64).copy())
        self.euler.append(np.asarray(info["state"]["euler"], dtype=np.float64).copy())

    def __len__(self) -> int:
        return len(self.obs)

    def true_pose(self, k: int) -> np.ndarray:
        """True ``(x, y, yaw)`` at step ``k``."""
        return np.array([self.position[k][0], self.position[k][1], self.euler[k][2]])

    def distance(self) -> float:
        """True horizontal distance flown [m]."""
        p = np.array(self.position)[:, :2]
        return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def _geometry(env: Any, key: str) -> LaserGeometry:
    s = sensor(env, key)
    return LaserGeometry(
        np.asarray(s.angles, dtype=np.float64),
        np.asarray(s.mount.rotation, dtype=np.float64),
        np.asarray(s.mount.position, dtype=np.float64),
        float(s.max_range),
    )


def _progress(it: Iterable[int], total: int, desc: str) -> Iterable[int]:
    return tqdm(it, total=total, desc=desc, leave=False, mininterval=2.0) if tqdm is not None else it


def record_lab_lap(seed: int, seconds: float) -> Recording:
    """The waypoint lap of ``lab_room`` with the downward camera."""
    steps = round(seconds * RATE)
    env = gymnasium.make("uav_envs/QuadWaypoints-v0", camera="down", max_episode_steps=steps + 1)
    agent = make_agent("quadrotor-waypoints-oracle", env)
    rec = Recording("lab lap", f"QuadWaypoints-v0, lab_room rectangle, camera down, {seconds:g} s")
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    rec.geometry["laser"] = laser_geometry(env)
    rec.p0 = baro_p0(env)
    rec.plan = plan(env)
    rec.agents["vo_filter"] = VisualHoverAgent(1.0 / RATE, rec.p0, 1.0)
    rec.add(obs, info)
    for _ in _progress(range(steps), steps, "fly lab lap"):
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        rec.add(obs, info)
        if terminated or truncated:
            break
    env.close()
    return rec


def _velocity_flight(
    env: gymnasium.Env[Any, Any],
    rec: Recording,
    seed: int,
    steps: int,
    command: Callable[[float, Any], np.ndarray],
) -> None:
    wrapped = OracleVelocityCommand(env, max_speed=1.0, max_yaw_rate=1.0)
    obs, info = wrapped.reset(seed=seed)
    rec.add(obs, info)
    for k in _progress(range(steps), steps, f"fly {rec.name}"):
        obs, _, terminated, truncated, info = wrapped.step(command(k / RATE, info["state"]))
        rec.add(obs, info)
        if terminated or truncated:
            break
    wrapped.close()


def record_corridor(seed: int, seconds: float, speed: float = 0.5) -> Recording:
    """North down the corridor at ``speed`` after 4 s of turning to face north."""
    settle = 4.0
    steps = round((settle + seconds) * RATE)
    env = gymnasium.make(
        "uav_envs/QuadNavigate-v0",
        floor_plan="corridor",
        camera="forward",
        height_laser=True,
        max_episode_steps=steps + 1,
    )
    rec = Recording("corridor", f"QuadNavigate-v0, corridor, camera forward + height laser, {speed:g} m/s")
    rec.geometry["laser"] = laser_geometry(env)
    rec.geometry["height_laser"] = _geometry(env, "height_laser")
    rec.p0 = baro_p0(env)
    rec.plan = plan(env)

    def command(t: float, st: Any) -> np.ndarray:
        r = float(np.clip(-2.0 * wrap_angle(float(st["euler"][2])), -1.0, 1.0))
        vy = float(np.clip(-0.5 * (float(st["position"][1]) - 1.25), -0.3, 0.3)) if t >= settle else 0.0
        vx = speed * float(np.clip((t - settle) / 2.0, 0.0, 1.0))
        return np.array([vx, vy, 0.0, r], dtype=np.float32)

    _velocity_flight(env, rec, seed, steps, command)
    rec.agents["start_step"] = round(settle * RATE)
    return rec


def record_corner_square(seed: int, seconds: float, speed: float = 0.3, side: float = 1.0) -> Recording:
    """A square of ``side`` about the corner's hover point, repeated for ``seconds``."""
    steps = round(seconds * RATE)
    env = gymnasium.make("uav_envs/QuadHover-v0", max_episode_steps=steps + 1)
    rec = Recording("corner square", f"QuadHover-v0, corner, {side:g} m square at {speed:g} m/s")
    rec.geometry["laser"] = laser_geometry(env)
    rec.p0 = baro_p0(env)
    rec.plan = plan(env)
    rec.agents["wall_state"] = make_agent("quadrotor-hover-sensors", env)
    gx, gy, _ = rec.plan.goals["hover_point"]
    corners = np.array([[gx, gy], [gx + side, gy], [gx + side, gy + side], [gx, gy + side]])
    state = {"leg": 0}
    # The heading the corner-hover agent holds (facing the corner, both walls in the scan).
    yaw_ref = float(rec.agents["wall_state"].yaw_ref)

    def command(t: float, st: Any) -> np.ndarray:
        p = np.asarray(st["position"], dtype=np.float64)[:2]
        target = corners[state["leg"] % 4]
        d = target - p
        if float(np.linalg.norm(d)) < 0.1:
            state["leg"] += 1
            d = corners[state["leg"] % 4] - p
        v = d / max(float(np.linalg.norm(d)), 1e-9) * min(speed, float(np.linalg.norm(d)))
        r = float(np.clip(-2.0 * wrap_angle(float(st["euler"][2]) - yaw_ref), -1.0, 1.0))
        return np.array([v[0], v[1], 0.0, r], dtype=np.float32)

    _velocity_flight(env, rec, seed, steps, command)
    return rec


# ---------------------------------------------------------------------------------- estimators
@dataclass
class Track:
    """An estimator's run: its poses at the steps it updated, and the processor time of each update."""

    steps: list[int] = field(default_factory=list)
    poses: list[np.ndarray] = field(default_factory=list)
    cost_ns: list[int] = field(default_factory=list)
    note: str = ""


def _new(rec: Recording, k: int, key: str) -> bool:
    return k > 0 and rec.sample_time[k][key] != rec.sample_time[k - 1][key]


def _imu(rec: Recording, k: int) -> np.ndarray:
    return np.asarray(rec.obs[k]["imu"], dtype=np.float64)


def _timed(fn: Callable[[], Any]) -> tuple[Any, int]:
    t0 = time.process_time_ns()
    out = fn()
    return out, time.process_time_ns() - t0


def run_icp(rec: Recording, start: int = 0) -> Track:
    """:class:`Icp` on every new scan, the IMU yaw increment as the heading guess."""
    geo = rec.geometry["laser"]
    icp = Icp()
    tr = Track()
    pose0 = rec.true_pose(start)
    yaw_prev: float | None = None
    for k in _progress(range(start, len(rec)), len(rec) - start, "ICP"):
        if k != start and not _new(rec, k, "laser"):
            continue
        imu = _imu(rec, k)
        pts = geo.level_points(rec.obs[k]["laser"], float(imu[6]), float(imu[7]))
        dyaw = None if yaw_prev is None else wrap_angle(float(imu[8]) - yaw_prev)
        _, ns = _timed(lambda pts=pts, dyaw=dyaw: icp.register_frame(pts, None, dyaw))
        yaw_prev = float(imu[8])
        tr.steps.append(k)
        tr.poses.append(compose(pose0, icp.pose))
        tr.cost_ns.append(ns)
    return tr


def run_scan_matcher(rec: Recording, start: int = 0) -> Track:
    """:func:`match_scans` against the previous scan, the heading change from the IMU."""
    geo = rec.geometry["laser"]
    tr = Track()
    pose = rec.true_pose(start)
    prev: tuple[np.ndarray, float] | None = None
    guess = np.zeros(2)
    fails = 0
    for k in _progress(range(start, len(rec)), len(rec) - start, "scan matcher"):
        if k != start and not _new(rec, k, "laser"):
            continue
        imu = _imu(rec, k)
        pts = geo.level_points(rec.obs[k]["laser"], float(imu[6]), float(imu[7]))
        yaw = float(imu[8])
        if prev is not None:
            dyaw = wrap_angle(yaw - prev[1])
            m, ns = _timed(lambda p=prev[0], pts=pts, dyaw=dyaw, g=guess: match_scans(p, pts, dyaw, g))
            if m is None:
                fails += 1
                t = guess
            else:
                t = np.asarray(m.translation, dtype=np.float64)
            guess = t.copy()
            pose = compose(pose, np.array([t[0], t[1], dyaw]))
            tr.cost_ns.append(ns)
        prev = (pts, yaw)
        tr.steps.append(k)
        tr.poses.append(pose.copy())
    tr.note = f"{fails} failed matches" if fails else ""
    return tr


def _integrate(tr: Track, k: int, pos: np.ndarray, v_ned: np.ndarray, dt: float, yaw: float) -> np.ndarray:
    pos = pos + v_ned[:2] * dt
    tr.steps.append(k)
    tr.poses.append(np.array([pos[0], pos[1], yaw]))
    return pos


def run_method2(rec: Recording, start: int = 0) -> Track:
    """Flow + method 2 on every new frame, the barometer height (6.22); velocities integrated."""
    tracker = OpticalFlowTracker()
    vo = DownwardVisualOdometry()
    tr = Track()
    pos = rec.true_pose(start)[:2].copy()
    prev: tuple[np.ndarray, float] | None = None
    v_last = np.zeros(3)
    invalid = 0
    for k in _progress(range(start, len(rec)), len(rec) - start, "method 2"):
        if k != start and not _new(rec, k, "camera"):
            continue
        imu = _imu(rec, k)
        euler = imu[6:9].copy()
        height = float(pressure_to_height(float(rec.obs[k]["baro"][0]), rec.p0))
        t_cam = rec.sample_time[k]["camera"]

        t0 = time.process_time_ns()
        m = tracker.track(rec.obs[k]["camera"], t_cam)
        est = None if m is None or prev is None else vo.estimate(m.prev, m.cur, prev[0], euler, prev[1], m.dt)
        ns = time.process_time_ns() - t0
        if est is not None:
            tr.cost_ns.append(ns)
            if est.valid:
                v_last = est.velocity_ned
            else:
                invalid += 1
            pos = _integrate(tr, k, pos, v_last, m.dt, float(euler[2]))
        prev = (euler, height)
    tr.note = f"{invalid} pairs without an estimate" if invalid else ""
    return tr


def run_method1(rec: Recording, start: int = 0, max_speed: float = math.inf) -> Track:
    """Flow + method 1 on every new frame with the beams of both scanners; velocities integrated.

    Args:
        rec: The flight.
        start: First step.
        max_speed: Estimates faster than this [m/s] are treated as no estimate (the last one is
            kept), the plainest gate a filter would apply.
    """
    tracker = OpticalFlowTracker()
    vo = ForwardVisualOdometry()
    geos = [(key, g) for key, g in rec.geometry.items()]
    tr = Track()
    pos = rec.true_pose(start)[:2].copy()
    prev: np.ndarray | None = None
    v_last = np.zeros(3)
    invalid = 0
    for k in _progress(range(start, len(rec)), len(rec) - start, "method 1"):
        if k != start and not _new(rec, k, "camera"):
            continue
        euler = _imu(rec, k)[6:9].copy()
        t_cam = rec.sample_time[k]["camera"]
        obs = rec.obs[k]

        t0 = time.process_time_ns()
        m = tracker.track(obs["camera"], t_cam)
        est = None
        if m is not None and prev is not None:
            beams = np.vstack([g.body_points(obs[key]) for key, g in geos])
            est = vo.estimate(m.prev, m.cur, prev, euler, m.dt, beams)
        ns = time.process_time_ns() - t0
        if est is not None:
            tr.cost_ns.append(ns)
            if est.valid and float(np.linalg.norm(est.velocity_ned)) <= max_speed:
                v_last = est.velocity_ned
            else:
                invalid += 1
            pos = _integrate(tr, k, pos, v_last, m.dt, float(euler[2]))
        prev = euler
    n = len(tr.cost_ns)
    gate = f" and under {max_speed:g} m/s" if math.isfinite(max_speed) else ""
    tr.note = f"{n - invalid} of {n} pairs scaled{gate}" if n else ""
    return tr


def run_vo_filter(rec: Recording, start: int = 0) -> Track:
    """The ``quadrotor-hover-vo`` estimator on every step (its sticks unused)."""
    agent: VisualHoverAgent = rec.agents["vo_filter"]
    agent.reset()
    tr = Track()
    p0 = rec.true_pose(start)[:2]
    for k in _progress(range(start, len(rec)), len(rec) - start, "KF + method 2"):
        info = {"sample_time": rec.sample_time[k]}
        _, ns = _timed(lambda k=k, info=info: agent.act(rec.obs[k], info))
        tr.cost_ns.append(ns)
        p = agent.position
        tr.steps.append(k)
        tr.poses.append(np.array([p0[0] + p[0], p0[1] + p[1], float(_imu(rec, k)[8])]))
    tr.note = f"method 2 valid on {agent.n_valid} of {agent.n_frames} pairs"
    return tr


def run_fastslam(rec: Recording, start: int = 0, every: int = 1) -> Track:
    """:class:`FastSlam` (features only, no odometry) on every ``every``-th new scan."""
    geo = rec.geometry["laser"]
    slam = FastSlam()
    tr = Track()
    pose0 = rec.true_pose(start)
    n_scan = 0
    for k in _progress(range(start, len(rec)), len(rec) - start, "FastSLAM"):
        if k != start and not _new(rec, k, "laser"):
            continue
        n_scan += 1
        if (n_scan - 1) % every:
            continue
        ranges = np.asarray(rec.obs[k]["laser"], dtype=np.float64)

        def update(ranges: np.ndarray = ranges) -> Any:
            return slam.update(scan_features(ranges, geo.angles, geo.max_range * 0.999))

        _, ns = _timed(update)
        tr.cost_ns.append(ns)
        tr.steps.append(k)
        tr.poses.append(compose(pose0, slam.pose))
    tr.note = f"every {every} scans" if every > 1 else ""
    return tr


def run_localization(rec: Recording, start: int = 0, every: int = 1) -> Track:
    """:class:`PlanarLocalizer` on the plan's corners and walls, on every ``every``-th new scan.

    Args:
        rec: The flight.
        start: First step.
        every: Use every ``every``-th scan.
    """
    geo = rec.geometry["laser"]
    mount_height = 1.0 - float(geo.mount_position[2])
    cfg = PlanarLocalizerConfig(
        mount_rotation=geo.mount_rotation,
        mount_position=geo.mount_position,
        max_range=geo.max_range * 0.999,
    )
    loc = PlanarLocalizer(known_map_from_plan(rec.plan, mount_height), cfg)
    loc.reset(rec.true_pose(start))
    tr = Track()
    n_scan = 0
    for k in _progress(range(start, len(rec)), len(rec) - start, "localization"):
        if k != start and not _new(rec, k, "laser"):
            continue
        n_scan += 1
        if (n_scan - 1) % every:
            continue
        imu = _imu(rec, k)
        ranges = rec.obs[k]["laser"]
        res, ns = _timed(
            lambda r=ranges, i=imu: loc.update(r, geo.angles, float(i[6]), float(i[7]), float(i[8]))
        )
        tr.cost_ns.append(ns)
        tr.steps.append(k)
        tr.poses.append(np.asarray(res.pose, dtype=np.float64).copy())
    tr.note = f"every {every} scans" if every > 1 else ""
    return tr


def run_wall_state(rec: Recording, start: int = 0) -> Track:
    """The corner-hover agents' :class:`WallStateEstimator` on every step."""
    est = rec.agents["wall_state"].estimator
    est.reset()
    tr = Track()
    for k in _progress(range(start, len(rec)), len(rec) - start, "wall-state filter"):
        info = {"sample_time": rec.sample_time[k]}
        out, ns = _timed(lambda k=k, info=info: est.update(rec.obs[k], info))
        tr.cost_ns.append(ns)
        tr.steps.append(k)
        tr.poses.append(np.array([out.position[0], out.position[1], out.euler[2]]))
    return tr


# ------------------------------------------------------------------------------------- scoring
@dataclass(frozen=True)
class Row:
    """One line of the table."""

    estimator: str
    flight: str
    distance: float
    final_error: float
    rms_error: float
    rpe_1m: float
    median_ms: float
    mean_ms: float
    updates: int
    note: str

    @property
    def drift(self) -> float:
        """Final error over distance flown [m/m]."""
        return self.final_error / self.distance if self.distance > 0 else math.nan


def score_track(name: str, rec: Recording, tr: Track, start: int = 0) -> Row:
    """The figures of one estimator run."""
    steps = np.array(tr.steps)
    est = np.array(tr.poses)
    ref = np.array([rec.true_pose(k) for k in steps])
    err = np.linalg.norm(est[:, :2] - ref[:, :2], axis=1)
    p = np.array(rec.position)[start : steps[-1] + 1, :2]
    dist = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    try:
        s = score(steps / RATE, est, ref)
        rpe = s.rpe_short_mean
    except Exception:  # evo needs enough poses 1 m apart; a short flight may have none
        rpe = math.nan
    cost = np.array(tr.cost_ns, dtype=np.float64) / 1e6
    return Row(
        name,
        rec.name,
        dist,
        float(err[-1]),
        float(np.sqrt(np.mean(err**2))),
        rpe,
        float(np.median(cost)) if cost.size else math.nan,
        float(np.mean(cost)) if cost.size else math.nan,
        int(cost.size),
        tr.note,
    )


#: Reference operation timed in the same run: a 5 x 5 Gaussian blur of a 320 x 240 image.
REFERENCE_OP = "cv2.GaussianBlur 320x240 5x5"


def reference_ms(repeats: int = 200) -> float:
    """Median processor time of :data:`REFERENCE_OP` [ms]."""
    img = np.random.default_rng(0).integers(0, 255, (240, 320), dtype=np.uint8)
    ts = []
    for _ in range(repeats):
        _, ns = _timed(lambda: cv2.GaussianBlur(img, (5, 5), 1.0))
        ts.append(ns)
    return float(np.median(ts)) / 1e6


def _fmt(x: float, digits: int = 3) -> str:
    return "–" if not math.isfinite(x) else f"{x:.{digits}f}"


def table(rows: list[Row]) -> str:
    """The markdown table of the rows."""
    lines = [
        "| estimator | flight | flown [m] | final error [m] | drift [m/m] | RMS error [m] | evo RPE 1 m [m] "
        "| updates | median [ms] | mean [ms] | note |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.estimator} | {r.flight} | {r.distance:.1f} | {_fmt(r.final_error)} | {_fmt(r.drift, 4)} "
            f"| {_fmt(r.rms_error)} | {_fmt(r.rpe_1m)} | {r.updates} | {_fmt(r.median_ms, 2)} "
            f"| {_fmt(r.mean_ms, 2)} | {r.note} |"
        )
    return "\n".join(lines)


def _commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        )
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    """Record the flights, run the estimators, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short flights, every 2nd scan for SLAM")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="also write the table (markdown) here")
    args = parser.parse_args(argv)
    lap_s, corridor_s, square_s, every = (30.0, 16.0, 20.0, 2) if args.quick else (60.0, 40.0, 40.0, 1)
    load0 = os.getloadavg()
    commit = _commit()  # at the start: the code imported is the code run
    wall0 = time.perf_counter()
    ref_before = reference_ms()
    rows: list[Row] = []

    lab = record_lab_lap(args.seed, lap_s)
    for name, fn in [
        ("ICP laser odometry", lambda r: run_icp(r)),
        ("scan matcher (old)", lambda r: run_scan_matcher(r)),
        ("VO method 2 (downward)", lambda r: run_method2(r)),
        ("Kalman filter + method 2", lambda r: run_vo_filter(r)),
        ("FastSLAM", lambda r: run_fastslam(r, every=every)),
        ("planar localization", lambda r: run_localization(r, every=every)),
    ]:
        rows.append(score_track(name, lab, fn(lab)))
        print(table(rows[-1:]).splitlines()[-1], flush=True)
    del lab
    corridor = record_corridor(args.seed, corridor_s)
    start = int(corridor.agents["start_step"])
    for name, fn in [
        ("VO method 1 (forward)", run_method1),
        ("VO method 1, speed gate 1.5 m/s", lambda r, s: run_method1(r, s, max_speed=1.5)),
        ("ICP laser odometry", run_icp),
    ]:
        rows.append(score_track(name, corridor, fn(corridor, start), start))
        print(table(rows[-1:]).splitlines()[-1], flush=True)
    del corridor
    square = record_corner_square(args.seed, square_s)
    rows.append(score_track("wall-state filter", square, run_wall_state(square)))
    print(table(rows[-1:]).splitlines()[-1], flush=True)
    ref_after = reference_ms()
    load1 = os.getloadavg()
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    head = (
        f"{stamp}, commit {commit}, seed {args.seed}{', --quick' if args.quick else ''}; "
        f"load average {load0[0]:.1f} at the start, {load1[0]:.1f} at the end; "
        f"{time.perf_counter() - wall0:.0f} s of wall time; reference ({REFERENCE_OP}) "
        f"{ref_before:.3f} ms before, {ref_after:.3f} ms after"
    )
    text = head + "\n\n" + table(rows) + "\n"
    print()
    print(text)
    if args.out is not None:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
