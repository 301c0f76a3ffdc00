"""Every SLAM method of chapter 8 on simulated flights, scored against the exact truth.

Run from the repository root: ``python docs/make_slam_sim_table.py [--quick] [--seed 0]
[--particles 100] [--out table.md]``. It prints a markdown table (and writes it to ``--out`` if
given); ``docs/slam.md`` ("Simulated flights") explains it.

Flights (``uav_envs/QuadNavigate-v0`` with ``floor_plan=``, sensor noise on, flown on the true
state by :class:`~baselines.wrappers.velocity_command.OracleVelocityCommand` along a route, facing
along it, at ``--speed``):

* ``hall_pillars``: the plan's ``wall_loop`` waypoints (89 m round the hall, 1.4 m off the walls);
* ``lab_room``: its ``rectangle`` waypoints (20 m round the tables), twice;
* ``generated <seed>``: :func:`uav_envs.maps.generate_floor_plan`, flown from the start to the
  goal by the ``quadrotor-navigate-oracle`` agent (its A* route), then (``generated <seed> loop``)
  back to the start along the path it flew (:func:`back_route`, followed by :func:`route_command`;
  the A* route itself, :func:`flight_route`, passes too close to the door posts for that
  follower). One recording gives both rows: the way to the goal alone, as a one-way flight, and
  the whole loop (``--no-loops``: one way only).

Kept per scan (every ``--scan-every``-th laser sample, 10 Hz by default): the ranges and beam
angles, the IMU's yaw (``obs["imu"][8]``) and the true pose ``(x, y, yaw)`` from
``info["state"]``. The SLAM methods see the laser and the IMU only:

* ``ICP odometry`` (the dead-reckoning baseline): :func:`baselines.odometry.laser_run.run_icp` on
  the scans, each registration seeded with the IMU's yaw increment (the recording becomes a
  :class:`~baselines.datasets.LaserLog` whose ``odometry`` is the IMU heading with zero
  translation), with the command line's motion guard;
* ``FastSLAM``: :func:`baselines.slam.__main__.run_on_log` on that log, the settings of
  ``python -m baselines.slam --particles N`` (ICP as the proposal mean);
* ``EKF SLAM``, ``UKF SLAM`` (:class:`~baselines.slam.ekf.EkfSlam`, :class:`~baselines.slam.ekf.UkfSlam`)
  with the scans' corners as point landmarks, the ICP increments as odometry, JCBB association;
* ``KF SLAM`` (:class:`~baselines.slam.ekf.KfSlam`): the same with the heading given by the IMU.

Figures. ATE: ``evo``'s translational APE (:func:`baselines.odometry.scoring.score`, RMS and
maximum) of the estimate against the true poses. Every method's map and trajectory are in the
frame of the first scan; they are moved to the plan's frame with the **known true start pose**
(not with a fitted alignment), and ``evo`` aligns the first poses, which then coincide. Map error
(:mod:`baselines.slam.evaluation`): FastSLAM's lines cut to their extent on the occupancy grid of
its own trajectory (:func:`baselines.slam.plotting.line_extents`), the mean distance of their end
points to the nearest true wall (:meth:`uav_envs.maps.FloorPlan.wall_lines` at the scan height);
the fraction of the true walls longer than 1 m with at least 1 m seen (returns at the true poses
within 5 cm) that the map recovers (parallel within 5 deg, within 0.15 m, covering half the wall);
the mean distance of the map corners to the nearest true corner, and the fraction of the seen true
corners (at least 3 returns within 0.1 m) with a map corner within 0.2 m. The second table gives
the means and medians of the end point and corner errors, and the same over the features within
:data:`GATE` of a true wall only, with the share of those farther away (off-map) and why
(:func:`baselines.slam.evaluation.off_map_causes`: on a round pillar, on a wall's line past its
end, other).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import gymnasium
import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents.envinfo import laser_geometry, plan
from baselines.agents.navigate import NavigateConfig, plan_route
from baselines.datasets import LaserLog
from baselines.geometry import wrap_angle
from baselines.odometry.scoring import score
from baselines.slam.__main__ import icp_prior, run_on_log
from baselines.slam.ekf import SlamNoise
from baselines.slam.evaluation import MapScore, observed_corners, observed_length, score_map, transform_points
from baselines.slam.geometry import relative
from baselines.slam.occupancy import render_occupancy
from baselines.slam.pipeline import PointMethod, run_point_slam, scan_features
from baselines.slam.plotting import line_extents
from baselines.wrappers.velocity_command import OracleVelocityCommand
from uav_envs.maps import FloorPlan, generate_floor_plan

FloatArray = NDArray[np.float64]

#: Control rate of the environments [Hz].
RATE = 50.0
#: Walls shorter than this are not counted in "walls recovered" [m].
MIN_WALL = 1.0
#: A wall counts as seen with at least this much of it under returns [m].
MIN_SEEN = 1.0
#: A map corner within this of a true corner recovers it [m].
CORNER_RADIUS = 0.2
#: Clearance radius of the planned routes in generated plans [m] (more than the airframe's, so
#: that the turns at doorways stay clear of the door posts).
ROUTE_RADIUS = 0.5
#: Map features farther than this from every true wall are off-map [m].
GATE = 0.3
#: Noise of the ICP increments as the point filters' odometry, per scan [m, m, rad].
ODOMETRY_STD = (0.02, 0.02, float(np.deg2rad(0.5)))
#: Model error added to each extracted corner's covariance in the point filters [m].
CORNER_SIGMA = 0.05

Method = Literal["KF", "EKF", "UKF"]


# ----------------------------------------------------------------------------------- recording
@dataclass(frozen=True)
class Flight:
    """One simulated flight, per kept scan.

    Attributes:
        name: Short name.
        plan: The floor plan flown.
        timestamps: ``(n,)`` scan times [s].
        ranges: ``(n, beams)`` ranges [m].
        angles: ``(beams,)`` beam angles [rad].
        max_range: The scanner's no-return range [m].
        imu_yaw: ``(n,)`` the IMU's yaw [rad].
        truth: ``(n, 3)`` true ``(x, y, yaw)`` [m, m, rad].
        scan_height: Height of the scan plane above the floor [m].
    """

    name: str
    plan: FloorPlan
    timestamps: FloatArray
    ranges: FloatArray
    angles: FloatArray
    max_range: float
    imu_yaw: FloatArray
    truth: FloatArray
    scan_height: float

    @property
    def distance(self) -> float:
        """True horizontal distance between the kept scans [m]."""
        return float(np.sum(np.linalg.norm(np.diff(self.truth[:, :2], axis=0), axis=1)))


def _progress(it: Iterable[int], total: int, desc: str) -> Iterable[int]:
    return tqdm(it, total=total, desc=desc, leave=False, mininterval=2.0)


def route_command(
    position: FloatArray, yaw: float, route: FloatArray, index: int, speed: float, reach: float = 0.15
) -> tuple[FloatArray, int, bool]:
    """The velocity command ``(v_x, v_y, v_z, yaw rate)`` that follows a polyline, facing along it.

    The vehicle heads for ``route[index]`` and moves on to the next point within ``reach``; it
    turns first (no translation with the heading 0.8 rad or more off the direction to the point).

    Args:
        position: ``(2,)`` true horizontal position [m].
        yaw: True heading [rad].
        route: ``(k, 2)`` route points [m].
        index: The point headed for.
        speed: Cruise speed [m/s].
        reach: Distance at which a point counts as reached [m].

    Returns:
        ``(command (4,), index, done)``; ``done`` once the last point is reached.
    """
    while index < len(route) - 1 and float(np.linalg.norm(route[index] - position)) < reach:
        index += 1
    d = route[index] - position
    dist = float(np.linalg.norm(d))
    if index == len(route) - 1 and dist < reach:
        return np.zeros(4), index, True
    err = wrap_angle(math.atan2(float(d[1]), float(d[0])) - yaw)
    v = d / max(dist, 1e-9) * min(speed, 0.8 * dist) * float(np.clip(1.0 - abs(err) / 0.8, 0.0, 1.0))
    rate = float(np.clip(2.0 * err, -1.0, 1.0))
    return np.array([v[0], v[1], 0.0, rate]), index, False


def flight_route(floor_plan: FloorPlan, name: str, laps: int = 1) -> FloatArray:
    """The route flown in a plan: its waypoints ``name``, or for ``""`` the A* route to the goal and back.

    Args:
        floor_plan: The plan.
        name: Waypoint path name, or ``""``.
        laps: Repetitions of a waypoint path.

    Returns:
        ``(k, 2)`` route points [m].
    """
    if name:
        path = np.asarray(floor_plan.waypoints[name], dtype=np.float64)[:, :2]
        return np.vstack([path] + [path[1:]] * (laps - 1))
    start = next(iter(floor_plan.starts.values()))
    goal = np.asarray(next(iter(floor_plan.goals.values())), dtype=np.float64)
    s3 = np.array([start.position[0], start.position[1], -start.height])
    g3 = np.array([goal[0], goal[1], -goal[2]])
    out = plan_route(floor_plan, s3, g3, ROUTE_RADIUS, NavigateConfig())[:, :2]
    # Stop 0.5 m short of the goal (the episode ends there), then fly back.
    last = out[-1] - out[-2]
    out[-1] = out[-1] - last / max(float(np.linalg.norm(last)), 1e-9) * min(
        0.5, 0.5 * float(np.linalg.norm(last))
    )
    return np.vstack([out, out[-2::-1]])


def back_route(path: FloatArray, spacing: float = 0.25) -> FloatArray:
    """A flown path reversed, thinned to points ``spacing`` apart [m]: the way back to its start.

    Args:
        path: ``(n, 2)`` true positions along the flight, in order [m].
        spacing: Least distance between kept points [m].

    Returns:
        ``(k, 2)`` points from the path's end back to its start (both kept).
    """
    rev = np.asarray(path, dtype=np.float64)[::-1]
    keep = [rev[0]]
    for q in rev[1:]:
        if float(np.linalg.norm(q - keep[-1])) >= spacing:
            keep.append(q)
    if float(np.linalg.norm(rev[-1] - keep[-1])) > 1e-9:
        keep.append(rev[-1])
    return np.array(keep)


def record_flight(
    name: str,
    floor_plan: FloorPlan,
    route: FloatArray | None,
    seed: int,
    speed: float,
    scan_every: int,
    max_seconds: float,
    loop: bool = False,
) -> tuple[Flight, int]:
    """Fly a plan in ``QuadNavigate-v0`` on the true state and keep every ``scan_every``-th scan.

    With a ``route`` the vehicle follows it (:func:`route_command`); without one the
    ``quadrotor-navigate-oracle`` agent flies from the start to the goal (the episode ends there,
    within 0.5 m), and with ``loop`` the vehicle then flies back along its own path
    (:func:`back_route`, :func:`route_command`) to the start.

    Returns:
        ``(flight, turn)``: the flight and the number of scans kept up to the goal (``turn`` is
        the whole flight's length without ``loop``).
    """
    from baselines.agents.registry import make_agent

    steps = round(max_seconds * RATE)
    env = gymnasium.make(
        "uav_envs/QuadNavigate-v0",
        floor_plan=floor_plan,
        goal_radius=0.05 if route is not None else (0.01 if loop else 0.5),
        max_episode_steps=steps + 1,
    )
    agent = make_agent("quadrotor-navigate-oracle", env) if route is None else None
    wrapped = OracleVelocityCommand(env, max_speed=1.0, max_yaw_rate=1.0)
    if agent is None:
        obs, info = wrapped.reset(seed=seed)
    else:
        obs, info = env.reset(seed=seed)
        agent.reset(seed=seed)
    geo = laser_geometry(env)
    fp = plan(env)
    scan_height = -float(info["state"]["position"][2]) - float(geo.mount_position[2])
    t_list: list[float] = []
    r_list: list[FloatArray] = []
    yaw_list: list[float] = []
    truth: list[FloatArray] = []
    last_t = -1.0
    n_new = 0
    index = 0
    goal = np.asarray(next(iter(fp.goals.values())), dtype=np.float64)[:2]
    flown: list[FloatArray] = []
    turn = -1

    def keep(o: dict[str, Any], i: dict[str, Any]) -> None:
        nonlocal last_t, n_new
        t = float(i["sample_time"]["laser"])
        if t == last_t:
            return
        last_t = t
        n_new += 1
        if (n_new - 1) % scan_every:
            return
        st = i["state"]
        t_list.append(t)
        r_list.append(np.asarray(o["laser"], dtype=np.float64).copy())
        yaw_list.append(float(np.asarray(o["imu"])[8]))
        truth.append(np.array([st["position"][0], st["position"][1], st["euler"][2]], dtype=np.float64))

    keep(obs, info)
    for _ in _progress(range(steps), steps, f"fly {name}"):
        here = np.asarray(info["state"]["position"], dtype=np.float64)[:2]
        if agent is not None and loop and float(np.linalg.norm(here - goal)) < 0.5:
            # At the goal: fly back along the path flown, with the route follower.
            route, index, agent, turn = back_route(np.array(flown)), 0, None, len(t_list)
            wrapped.begin(obs, info)
        if agent is not None:
            flown.append(here)
            obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        else:
            assert route is not None
            st = info["state"]
            cmd, index, done = route_command(
                np.asarray(st["position"], dtype=np.float64)[:2], float(st["euler"][2]), route, index, speed
            )
            if done:
                break
            obs, _, terminated, truncated, info = wrapped.step(cmd.astype(np.float32))
        keep(obs, info)
        if terminated or truncated:
            if info.get("collision"):
                raise RuntimeError(f"{name}: the flight collided ({info.get('crash_reason')})")
            break
    wrapped.close()
    if loop and turn < 0:
        raise RuntimeError(f"{name}: the goal was not reached in {max_seconds:.0f} s")
    flight = Flight(
        name,
        fp,
        np.array(t_list),
        np.array(r_list),
        np.asarray(geo.angles, dtype=np.float64),
        float(geo.max_range),
        np.array(yaw_list),
        np.array(truth),
        scan_height,
    )
    return flight, (turn if turn >= 0 else len(t_list))


def head(flight: Flight, n: int, name: str) -> Flight:
    """The first ``n`` scans of a flight, renamed."""
    return dataclasses.replace(
        flight,
        name=name,
        timestamps=flight.timestamps[:n],
        ranges=flight.ranges[:n],
        imu_yaw=flight.imu_yaw[:n],
        truth=flight.truth[:n],
    )


def to_laser_log(flight: Flight) -> LaserLog:
    """The flight as a :class:`LaserLog`: its ``odometry`` is the IMU heading with zero translation."""
    yaw = np.unwrap(flight.imu_yaw - flight.imu_yaw[0])
    odo = np.column_stack([np.zeros_like(yaw), np.zeros_like(yaw), yaw])
    # The no-return reading is the scanner's maximum range; just under it counts as no return.
    return LaserLog(
        flight.name, flight.timestamps, flight.ranges, flight.angles, flight.max_range * 0.999, odo
    )


# ----------------------------------------------------------------------------------- methods
@dataclass(frozen=True)
class MethodRun:
    """One method's result in the frame of the first scan.

    Attributes:
        poses: ``(n, 3)`` estimated poses [m, m, rad].
        lines: ``(k, 2, 2)`` map segments [m], or ``None`` for a method without lines.
        corners: ``(c, 2)`` map corners [m], or ``None`` for a method without a map.
        seconds: Wall time of the run [s].
    """

    poses: FloatArray
    lines: FloatArray | None
    corners: FloatArray | None
    seconds: float


def run_point_filter(
    kind: Method,
    flight: Flight,
    corner_frames: Sequence[tuple[FloatArray, FloatArray]],
    increments: FloatArray,
    headings: FloatArray,
    progress: Callable[[int, int], object] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """KF, EKF or UKF SLAM with corner landmarks over a flight (``pipeline.run_point_slam``).

    Args:
        kind: ``"KF"`` (heading from ``headings``), ``"EKF"`` or ``"UKF"``.
        flight: The flight (its scan times).
        corner_frames: Per scan ``(corners (c, 2), covariances (c, 2, 2))`` in the scanner frame.
        increments: ``(n - 1, 3)`` odometry increments between scans [m, m, rad].
        headings: ``(n,)`` the IMU heading in the first scan's frame [rad] (KF only).
        progress: Called as ``progress(done, total)``.

    Returns:
        ``(poses (n, 3), landmarks (N, 2))`` in the first scan's frame.
    """
    noise = SlamNoise(odometry_std=ODOMETRY_STD, observation_std=CORNER_SIGMA)
    method: PointMethod = "kf" if kind == "KF" else ("ekf" if kind == "EKF" else "ukf")
    run = run_point_slam(
        method, flight.timestamps, corner_frames, increments, noise, CORNER_SIGMA, headings, progress
    )
    return run.trajectory[:, 1:], run.landmarks


def fastslam_segments(
    run_poses: FloatArray, lines: FloatArray, log: LaserLog, scan_step: int = 4, beam_step: int = 2
) -> FloatArray:
    """FastSLAM's infinite lines cut to their extent on the occupancy grid of its trajectory.

    The grid integrates every ``scan_step``-th scan with every ``beam_step``-th beam, free space
    out to 12 m (enough for a grid that only cuts lines; the full scans cost minutes on a long flight).
    """
    k = slice(None, None, scan_step)
    b = slice(None, None, beam_step)
    grid = render_occupancy(run_poses[k], log.ranges[k][:, b], log.angles[b], log.max_range, free_range=12.0)
    seg = line_extents(lines, grid)
    return np.asarray(seg[np.all(np.isfinite(seg), axis=(1, 2))], dtype=np.float64)


def run_methods(flight: Flight, particles: int, seed: int, only: Sequence[str]) -> dict[str, MethodRun]:
    """Every method on one flight (see the module docstring)."""
    log = to_laser_log(flight)
    out: dict[str, MethodRun] = {}
    if "FastSLAM" in only:
        with tqdm(total=len(log), desc=f"FastSLAM {flight.name}", leave=False, mininterval=2.0) as bar:

            def tick(done: int, total: int) -> None:
                bar.update(done - bar.n)

            t0 = time.perf_counter()
            run, priors = run_on_log(log, particles=particles, prior="icp", seed=seed, progress=tick)
            seconds = time.perf_counter() - t0
        icp = priors["icp"]
        fmap = run.slam.feature_map()
        segs = fastslam_segments(run.trajectory[:, 1:], fmap["lines"][0], log)
        out["ICP odometry"] = MethodRun(icp, None, None, float("nan"))
        out["FastSLAM"] = MethodRun(run.trajectory[:, 1:], segs, fmap["corners"][0], seconds)
    else:
        icp = icp_prior(log)
        out["ICP odometry"] = MethodRun(icp, None, None, float("nan"))

    frames = []
    for k in range(len(log)):
        f = scan_features(log.ranges[k], log.angles, log.max_range)
        frames.append((f.corners, f.corner_cov))
    increments = relative(icp[:-1], icp[1:])
    headings = log.odometry[:, 2] if log.odometry is not None else np.zeros(len(log))
    kinds: tuple[Method, ...] = ("KF", "EKF", "UKF")
    for kind in kinds:
        if kind not in only:
            continue
        t0 = time.perf_counter()
        with tqdm(total=len(log), desc=f"{kind} {flight.name}", leave=False, mininterval=2.0) as pbar:

            def ptick(done: int, total: int, pbar: Any = pbar) -> None:
                pbar.update(done - pbar.n)

            poses, lms = run_point_filter(kind, flight, frames, increments, headings, ptick)
        out[f"{kind} SLAM"] = MethodRun(poses, None, lms, time.perf_counter() - t0)
    return out


# ----------------------------------------------------------------------------------- scoring
@dataclass(frozen=True)
class Row:
    """One table row."""

    flight: str
    method: str
    scans: int
    distance: float
    ate_rmse: float
    ate_max: float
    map: MapScore
    seconds: float


def world_returns(flight: Flight, every: int = 1) -> FloatArray:
    """The returns of every ``every``-th scan at the true poses, ``(m, 2)`` [m]."""
    pts = []
    for k in range(0, len(flight.timestamps), every):
        r = flight.ranges[k]
        ok = np.isfinite(r) & (r > 0.0) & (r < flight.max_range * 0.999)
        x, y, th = flight.truth[k]
        a = flight.angles[ok] + th
        pts.append(np.column_stack([x + r[ok] * np.cos(a), y + r[ok] * np.sin(a)]))
    return np.vstack(pts) if pts else np.zeros((0, 2))


def round_solids(floor_plan: FloorPlan, height: float) -> FloatArray:
    """``(k, 3)`` rows ``(x, y, radius)`` [m] of the plan's cylinders that the scan plane cuts."""
    from uav_envs.maps.geometry import Cylinder

    rows = [
        (c.center[0], c.center[1], c.radius)
        for c in floor_plan.solids
        if isinstance(c, Cylinder) and c.z_min <= height <= c.z_max
    ]
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def score_flight(flight: Flight, runs: dict[str, MethodRun]) -> list[Row]:
    """ATE and map error of every method's run on one flight."""
    walls = flight.plan.wall_lines(height=flight.scan_height)
    circles = round_solids(flight.plan, flight.scan_height)
    corners = flight.plan.corners(height=flight.scan_height)[:, :2]
    pts = world_returns(flight)
    length = np.linalg.norm(walls[:, 1] - walls[:, 0], axis=1)
    wall_mask = (length > MIN_WALL) & (observed_length(walls, pts) >= MIN_SEEN)
    corner_mask = observed_corners(corners, pts)
    start = flight.truth[0]
    rows = []
    for method, run in runs.items():
        world = np.column_stack(
            [transform_points(run.poses[:, :2], start), np.unwrap(run.poses[:, 2]) + start[2]]
        )
        s = score(flight.timestamps, world, flight.truth)
        lines = None if run.lines is None else transform_points(run.lines, start)
        cs = None if run.corners is None else transform_points(run.corners, start)
        m = score_map(
            lines,
            cs,
            walls,
            corners,
            wall_mask,
            corner_mask,
            corner_radius=CORNER_RADIUS,
            gate=GATE,
            circles=circles,
        )
        rows.append(
            Row(
                flight.name,
                method,
                len(flight.timestamps),
                flight.distance,
                s.ape_rmse,
                s.ape_max,
                m,
                run.seconds,
            )
        )
    return rows


def _f(x: float, fmt: str) -> str:
    return "-" if not math.isfinite(x) else format(x, fmt)


def markdown(rows: Sequence[Row]) -> str:
    """The two tables: trajectories and recovered features, then the map errors."""
    head = (
        "| flight | scans / m | method | ATE RMSE [m] | ATE max [m] | map lines | walls recovered "
        "| map corners | corners recovered | run [s] |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n"
    )
    body = []
    for r in rows:
        m = r.map
        n_lines = "-" if not math.isfinite(m.walls_recovered) else str(m.lines)
        n_corners = "-" if not math.isfinite(m.corners_recovered) else str(m.corners)
        walls = "-" if not math.isfinite(m.walls_recovered) else f"{m.walls_recovered:.0%} of {m.walls}"
        cors = (
            "-"
            if not math.isfinite(m.corners_recovered)
            else f"{m.corners_recovered:.0%} of {m.true_corners}"
        )
        body.append(
            f"| {r.flight} | {r.scans} / {r.distance:.0f} | {r.method} | {r.ate_rmse:.3f} | {r.ate_max:.3f} "
            f"| {n_lines} | {walls} | {n_corners} | {cors} | {_f(r.seconds, '.0f')} |"
        )
    gate = rows[0].map.gate if rows else GATE
    head2 = (
        f"\n| flight | method | end point error mean / median [m] | within {gate:g} m: mean / median [m] "
        "| end points off-map (round / past end / other) "
        f"| corner error mean / median [m] | within {gate:g} m: mean / median [m] "
        "| corners off-map (round / past end / other) |\n"
        "|---|---|---|---|---|---|---|---|\n"
    )
    body2 = []
    for r in rows:
        m = r.map
        if m.lines == 0 and m.corners == 0:
            continue

        def pair(a: float, b: float) -> str:
            return "-" if not math.isfinite(a) else f"{a:.3f} / {b:.3f}"

        def off(frac: float, causes: tuple[int, int, int]) -> str:
            return "-" if not math.isfinite(frac) else f"{frac:.0%} ({causes[0]} / {causes[1]} / {causes[2]})"

        body2.append(
            f"| {r.flight} | {r.method} | {pair(m.endpoint_mean, m.endpoint_median)} "
            f"| {pair(m.endpoint_gated_mean, m.endpoint_gated_median)} "
            f"| {off(m.endpoint_off_map, m.endpoint_off_causes)} "
            f"| {pair(m.corner_mean, m.corner_median)} | {pair(m.corner_gated_mean, m.corner_gated_median)} "
            f"| {off(m.corner_off_map, m.corner_off_causes)} |"
        )
    return head + "\n".join(body) + "\n" + head2 + "\n".join(body2) + "\n"


def _commit() -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv: Sequence[str] | None = None) -> int:
    """Record the flights, run every method, print the table."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="lab_room once and one generated plan, 20 particles")
    p.add_argument("--seed", type=int, default=0, help="seed of the flights' sensor noise and of FastSLAM")
    p.add_argument("--particles", type=int, default=None, help="FastSLAM particles (default 100, quick 20)")
    p.add_argument("--speed", type=float, default=0.6, help="cruise speed [m/s]")
    p.add_argument("--scan-every", type=int, default=4, help="keep every n-th laser sample (40 Hz)")
    p.add_argument(
        "--generated", type=int, nargs="*", default=None, help="seeds of generated plans (default 1 2 3)"
    )
    p.add_argument(
        "--methods",
        nargs="*",
        default=["FastSLAM", "KF", "EKF", "UKF"],
        choices=["FastSLAM", "KF", "EKF", "UKF"],
        help="methods to run (ICP odometry always)",
    )
    p.add_argument(
        "--flights",
        nargs="*",
        default=None,
        help="run only the flights whose names are given (lab_room, generated, hall_pillars)",
    )
    p.add_argument("--no-loops", action="store_true", help="generated plans one way only (no flight back)")
    p.add_argument("--out", type=Path, default=None, help="also write the table here")
    args = p.parse_args(argv)
    commit = _commit()
    began = datetime.datetime.now(datetime.UTC)
    wall0 = time.perf_counter()
    particles = args.particles or (20 if args.quick else 100)
    gen = args.generated if args.generated is not None else ([1] if args.quick else [1, 2, 3])
    specs: list[tuple[str, FloorPlan, FloatArray | None, bool]] = []
    from uav_envs.maps import load_floor_plan

    lab = load_floor_plan("lab_room")
    specs.append(("lab_room", lab, flight_route(lab, "rectangle", laps=1 if args.quick else 2), False))
    for s in gen:
        g = generate_floor_plan(s)
        specs.append((f"generated {s}", g, None, not args.no_loops))
    if not args.quick:
        hall = load_floor_plan("hall_pillars")
        specs.append(("hall_pillars", hall, flight_route(hall, "wall_loop"), False))
    if args.flights is not None:
        specs = [sp for sp in specs if sp[0].split()[0] in args.flights]
    rows: list[Row] = []
    for name, fp, route, loop in specs:
        length = 60.0 if route is None else float(np.sum(np.linalg.norm(np.diff(route, axis=0), axis=1)))
        seconds = 3.0 * length / args.speed + 30.0
        whole, turn = record_flight(name, fp, route, args.seed, args.speed, args.scan_every, seconds, loop)
        # A loop flight is scored twice: its way to the goal alone (as the one-way flight), then whole.
        flights = (
            [head(whole, turn, name), dataclasses.replace(whole, name=f"{name} loop")] if loop else [whole]
        )
        for flight in flights:
            runs = run_methods(flight, particles, args.seed, args.methods)
            rows.extend(score_flight(flight, runs))
            print(f"{flight.name}: {len(flight.timestamps)} scans, {flight.distance:.1f} m", file=sys.stderr)
        load = os.getloadavg()
        footer = (
            f"\n{began:%Y-%m-%d %H:%M} UTC, commit {commit}, {particles} particles, seed {args.seed}, "
            f"scans at {40.0 / args.scan_every:g} Hz, load average {load[0]:.1f} / {load[1]:.1f} / "
            f"{load[2]:.1f} (1 / 5 / 15 min) after {time.perf_counter() - wall0:.0f} s\n"
        )
        # The table so far after every flight (a long run can be stopped and still leave one).
        if args.out is not None:
            args.out.write_text(markdown(rows) + footer)
    print(markdown(rows) + footer)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
