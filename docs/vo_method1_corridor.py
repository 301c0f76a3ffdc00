"""Visual odometry method 1 on a simulated corridor flight (thesis section 6.1.2, Fig. 6.6).

Run from the repository root: ``python docs/vo_method1_corridor.py [--seconds 40] [--seeds 0 1 2]``.

The flight: ``uav_envs/QuadNavigate-v0`` on the ``corridor`` plan (30 m x 2.5 m, start ``default``
2 m from the south end; the navigation task starts at a random heading), with the camera on its
``"forward"`` mount, the quadrotor's UTM-30LX laser and sensor noise on. The vehicle is flown by
:class:`baselines.wrappers.velocity_command.OracleVelocityCommand` on the true state: it turns to
face north (down the corridor) and holds for :data:`SETTLE` seconds, then flies north at
``--speed`` (0.5 m/s) with a proportional pull back to the centre line.

Method 1 (:class:`baselines.odometry.visual.ForwardVisualOdometry`) runs on the observations
alone: on each new camera frame (10 Hz) the optical flow
(:class:`baselines.odometry.optical_flow.OpticalFlowTracker`), the IMU's attitude at the two frame
times, and the latest laser scan turned into body-frame beam end points
(:meth:`baselines.geometry.LaserGeometry.body_points`) for the feature depths. The truth is
``info["state"]``: the mean CG velocity over the frame pair, ``(p(t2) - p(t1)) / dt`` in NED,
rotated into the body axes at ``t2`` with the true attitude (``R_nb(t2)^T``), which is what
method 1 estimates; the RMS against the instantaneous true body velocity at ``t2`` is printed too.

Printed per seed and over all seeds: the per-axis RMS of the body-velocity error of the scaled
(valid) estimates, the fraction of frame pairs with at least ``min_depth_features`` laser depths,
and, for the pairs without (``scaled = False``: unit direction, NaN velocity), the angle between
the direction ``t`` (sign taken as the one closer to the truth, since it is arbitrary) and the true
direction of motion of the camera, over the pairs where the camera moved at least 2 cm.

Only the flight phase (after the settle) is scored.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents.envinfo import laser_geometry, sensor
from baselines.geometry import LaserGeometry, wrap_angle
from baselines.odometry.optical_flow import OpticalFlowTracker
from baselines.odometry.visual import ForwardVisualOdometry
from baselines.wrappers.velocity_command import OracleVelocityCommand
from uav_envs.frames import euler_to_rotation

#: Seconds at the start spent turning to face north and holding, not scored.
SETTLE = 4.0
#: Seconds over which the speed command ramps up from 0 (the carrot of the command wrapper
#: otherwise runs ahead and the vehicle overshoots the speed).
RAMP = 2.0
#: Centre line of the corridor plan, east [m], and the pull towards it [1/s].
CENTRE_Y = 1.25
CENTRE_GAIN = 0.5
#: Camera displacement below which a pair's direction is not scored [m].
MIN_MOVE = 0.02


@dataclass
class CorridorRun:
    """What one corridor flight gave (arrays over the scored frame pairs).

    Attributes:
        err: Body-velocity error of the valid estimates against the true mean velocity, ``(k, 3)`` [m/s].
        err_inst: The same against the true body velocity at ``t2``, ``(k, 3)`` [m/s].
        true_mean: True mean body velocity of the valid pairs, ``(k, 3)`` [m/s].
        n_depth: Features with laser depth that method 1 kept (after its outlier rejection),
            one per scored pair, ``(n,)``.
        n_depth_all: Features with a projected beam within the depth gate, before any
            rejection, ``(n,)``.
        scaled: Whether each scored pair was scaled, ``(n,)`` bool.
        dir_err: Direction error of the unscaled pairs that moved [rad], ``(m,)``.
        n_pairs: Scored frame pairs.
        distance: True horizontal distance flown in the scored phase [m].
        crash: Crash reason ("" for none).
    """

    err: np.ndarray
    err_inst: np.ndarray
    true_mean: np.ndarray
    n_depth: np.ndarray
    n_depth_all: np.ndarray
    scaled: np.ndarray
    dir_err: np.ndarray
    n_pairs: int
    distance: float
    crash: str


def _body(state: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """True position (NED), body velocity and body-to-NED rotation."""
    r = euler_to_rotation(*np.asarray(state["euler"], dtype=np.float64))
    return (
        np.asarray(state["position"], dtype=np.float64).copy(),
        r.T @ np.asarray(state["velocity"], dtype=np.float64),
        r,
    )


def _geometry(env: Any, key: str) -> LaserGeometry:
    """Beam angles and mount of the environment's sensor ``key`` (``"laser"`` or ``"height_laser"``)."""
    laser = sensor(env, key)
    return LaserGeometry(
        angles=np.asarray(laser.angles, dtype=np.float64),
        mount_rotation=np.asarray(laser.mount.rotation, dtype=np.float64),
        mount_position=np.asarray(laser.mount.position, dtype=np.float64),
        max_range=float(laser.max_range),
    )


def fly_corridor(
    seed: int,
    seconds: float = 40.0,
    speed: float = 0.5,
    noise: bool = True,
    height_laser: bool = False,
    settle: float = SETTLE,
    true_attitude: bool = False,
) -> CorridorRun:
    """Fly ``seconds`` down the corridor at ``speed`` (after :data:`SETTLE`) and run method 1.

    Args:
        seed: Environment seed.
        seconds: Scored flight time [s] (the corridor allows about 50 s at 0.5 m/s).
        speed: Commanded speed along the corridor [m/s].
        noise: Sensor noise on.
        height_laser: Add the vertical height scanner of section 9.2.2 and give method 1 the end
            points of both scans (its beams sweep the floor ahead, down the image's middle).
        settle: Seconds to turn north and hold before the flight; the speed command then ramps
            up over :data:`RAMP` seconds. Scoring starts half a second after the settle.
        true_attitude: Give method 1 the true attitude instead of the IMU's (a diagnostic: how
            much of the error is the IMU's attitude noise in the derotation).

    Returns:
        The scored figures (:class:`CorridorRun`).
    """
    total = settle + seconds
    steps = round(total * 50)
    env = OracleVelocityCommand(
        gymnasium.make(
            "uav_envs/QuadNavigate-v0",
            floor_plan="corridor",
            camera="forward",
            noise=noise,
            height_laser=height_laser,
            max_episode_steps=steps + 1,
        ),
        max_speed=1.0,
        max_yaw_rate=1.0,
    )
    geometry = laser_geometry(env)
    vertical = _geometry(env, "height_laser") if height_laser else None
    tracker = OpticalFlowTracker()
    vo = ForwardVisualOdometry()
    obs, info = env.reset(seed=seed)
    last_cam = float(info["sample_time"]["camera"])
    prev: tuple[np.ndarray, np.ndarray] | None = None  # IMU euler, true position at the previous frame
    err, err_inst, true_mean, n_depth, n_depth_all, scaled, dir_err = [], [], [], [], [], [], []
    start_xy: np.ndarray | None = None
    crash = ""
    dt = 1.0 / 50.0
    for k in range(steps):
        st = info["state"]
        t = k * dt
        yaw = float(st["euler"][2])
        r_cmd = float(np.clip(-2.0 * wrap_angle(yaw), -1.0, 1.0))
        vy = float(np.clip(-CENTRE_GAIN * (float(st["position"][1]) - CENTRE_Y), -0.3, 0.3))
        vx = speed * float(np.clip((t - settle) / RAMP, 0.0, 1.0))
        action = np.array([vx, vy if t >= settle else 0.0, 0.0, r_cmd], dtype=np.float32)
        obs, _, terminated, truncated, info = env.step(action)
        t_cam = float(info["sample_time"]["camera"])
        if t_cam != last_cam:
            last_cam = t_cam
            euler = np.asarray(info["state"]["euler"] if true_attitude else obs["imu"][6:9], dtype=np.float64)
            pos, v_body, r2 = _body(info["state"])
            matches = tracker.track(obs["camera"], t_cam)
            scoring = (k + 1) * dt > settle + 0.5  # half a second into the flight phase
            if scoring and start_xy is None:
                start_xy = pos[:2].copy()
            if matches is not None and prev is not None and scoring:
                beams = geometry.body_points(obs["laser"])
                if vertical is not None:
                    beams = np.vstack([beams, vertical.body_points(obs["height_laser"])])
                est = vo.estimate(matches.prev, matches.cur, prev[0], euler, matches.dt, beams)
                mean_v = r2.T @ ((pos - prev[1]) / matches.dt)
                n_depth.append(est.n_depth)
                n_depth_all.append(int(np.isfinite(vo.feature_depths(matches.cur, beams)).sum()))
                scaled.append(bool(est.scaled and est.valid))
                if est.valid:
                    err.append(est.velocity_body - mean_v)
                    err_inst.append(est.velocity_body - v_body)
                    true_mean.append(mean_v)
                elif np.all(np.isfinite(est.direction)):
                    # Camera displacement in camera frame 2 (CG motion plus the lever arm).
                    m = vo.config.camera.rotation
                    r1 = euler_to_rotation(*prev[0])
                    disp_cam = (r2 @ m).T @ ((pos - prev[1]) + (r2 - r1) @ vo.config.camera.offset)
                    move = float(np.linalg.norm(disp_cam))
                    if move >= MIN_MOVE:
                        c = abs(float(np.dot(est.direction, disp_cam))) / move
                        dir_err.append(math.acos(min(1.0, c)))
            prev = (euler, pos)
        if terminated or truncated:
            if terminated:
                crash = str(info.get("crash_reason") or "terminated")
            break
    end_xy = np.asarray(info["state"]["position"], dtype=np.float64)[:2]
    env.close()
    return CorridorRun(
        err=np.array(err).reshape(-1, 3),
        err_inst=np.array(err_inst).reshape(-1, 3),
        true_mean=np.array(true_mean).reshape(-1, 3),
        n_depth=np.array(n_depth, dtype=int),
        n_depth_all=np.array(n_depth_all, dtype=int),
        scaled=np.array(scaled, dtype=bool),
        dir_err=np.array(dir_err),
        n_pairs=len(n_depth),
        distance=float(np.linalg.norm(end_xy - start_xy)) if start_xy is not None else 0.0,
        crash=crash,
    )


def rms(a: np.ndarray) -> np.ndarray:
    """Root mean square over the rows; NaN for no rows."""
    if a.shape[0] == 0:
        return np.full(a.shape[1:] or (1,), np.nan)
    return np.sqrt(np.mean(np.square(a), axis=0))


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.3f}" for x in v) + ") m/s"


def report(runs: dict[int, CorridorRun], min_depth: int) -> None:
    """Print the per-seed and pooled figures."""
    for label, rs in [*[(f"seed {s}", [r]) for s, r in runs.items()], ("all seeds", list(runs.values()))]:
        err = np.vstack([r.err for r in rs])
        inst = np.vstack([r.err_inst for r in rs])
        tm = np.vstack([r.true_mean for r in rs])
        nd = np.concatenate([r.n_depth for r in rs])
        nda = np.concatenate([r.n_depth_all for r in rs])
        sc = np.concatenate([r.scaled for r in rs])
        de = np.concatenate([r.dir_err for r in rs])
        n = sum(r.n_pairs for r in rs)
        dist = sum(r.distance for r in rs)
        crash = "; ".join(f"crash {r.crash}" for r in rs if r.crash)
        print(f"{label}: {n} frame pairs over {dist:.1f} m{'; ' + crash if crash else ''}")
        if n:
            print(
                f"  laser depth: >= {min_depth} features on {int(sc.sum())} of {n} pairs "
                f"({100.0 * sc.mean():.1f} %); features with depth per pair: median "
                f"{float(np.median(nd)):.0f}, max {int(nd.max())}"
            )
            print(
                f"  before the outlier rejection: median {float(np.median(nda)):.0f} features with depth, "
                f">= {min_depth} on {100.0 * np.mean(nda >= min_depth):.1f} % of the pairs"
            )
        if err.shape[0]:
            print(f"  scaled pairs, body velocity RMS error (x, y, z) vs true mean: {_fmt(rms(err))}")
            print(f"                                      vs true at t2: {_fmt(rms(inst))}")
            med = np.median(np.abs(err), axis=0)
            p90 = np.percentile(np.abs(err), 90, axis=0)
            print(f"  the same error, median |e|: {_fmt(med)}; 90th percentile |e|: {_fmt(p90)}")
            print(f"  true mean body velocity of those pairs, RMS:          {_fmt(rms(tm))}")
        if de.size:
            print(
                f"  unscaled pairs (direction only, NaN velocity): {de.size} scored, direction error "
                f"median {math.degrees(float(np.median(de))):.1f} deg, "
                f"90th percentile {math.degrees(float(np.percentile(de, 90))):.1f} deg"
            )


def main(argv: list[str] | None = None) -> int:
    """Fly the seeds and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=40.0, help="scored flight time [s]")
    parser.add_argument("--speed", type=float, default=0.5, help="speed along the corridor [m/s]")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--no-noise", action="store_true", help="sensor noise off")
    parser.add_argument("--true-attitude", action="store_true", help="true attitude instead of the IMU's")
    parser.add_argument(
        "--height-laser", action="store_true", help="add the vertical scanner's beams (section 9.2.2)"
    )
    args = parser.parse_args(argv)
    print(
        f"QuadNavigate-v0, corridor, camera forward, UTM-30LX"
        f"{' + vertical scanner' if args.height_laser else ''}, noise {'off' if args.no_noise else 'on'}"
        f"{'; true attitude' if args.true_attitude else ''}; "
        f"{SETTLE:g} s to face north, then {args.seconds:g} s at {args.speed:g} m/s"
    )
    print(f"optical flow: {OpticalFlowTracker().config}")
    c = ForwardVisualOdometry().config
    print(
        f"method 1: depth_gate {c.depth_gate:g} px, min_features {c.min_features}, "
        f"min_depth_features {c.min_depth_features}, outlier_factor {c.outlier_factor:g}"
    )
    runs = {
        s: fly_corridor(
            s,
            args.seconds,
            args.speed,
            not args.no_noise,
            args.height_laser,
            true_attitude=args.true_attitude,
        )
        for s in args.seeds
    }
    report(runs, ForwardVisualOdometry().config.min_depth_features)
    return 0


if __name__ == "__main__":
    sys.exit(main())
