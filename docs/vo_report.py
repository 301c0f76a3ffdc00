"""Visual odometry method 2 and the Kalman filter in the loop of a simulated hover (thesis section 6.1).

Run from the repository root: ``python docs/vo_report.py [--seconds 20] [--seed 0]``. It flies
``uav_envs/QuadHover-v0`` with the downward camera and sensor noise on, under the
``quadrotor-hover-oracle`` agent (the controller sees the true state; the estimator below does not),
and runs on the observations alone:

* the optical flow and method 2 on each new camera frame (10 Hz), with the IMU's attitude at the
  two frame times and the filter's height;
* the Kalman filter of (6.23)-(6.31): a predict with the IMU's NED acceleration at every step
  (50 Hz), the barometer's height (6.22) (the floor pressure is the preset's reference), and the
  method-2 velocity on the two horizontal axes (the thesis's ``y = (z_g, u_g, v_g)``).

It prints the RMS error of the body-frame velocity against ``info["state"]``: of the raw method-2
velocities (against the true mean velocity over each frame interval) and of the filter (against
the true velocity at every step), and the RMS of the true velocity itself for scale.

``--hold`` flies the optical-flow position hold instead (``quadrotor-hover-vo``, no laser, wind
0.3 m/s, Figs. 6.22-6.29): the agent flies on its own estimate through
:func:`baselines.agents.base.run_agent_step` and holds the point where it starts; the script
prints, per seed, the RMS over the episode of the true horizontal distance from the true start
position, its maximum, and the agent's final position error (estimate against the true
displacement from the start).

``--out-and-back`` flies the test of Fig. 6.19 in the ``corridor`` plan: the same agent flies
15 m along the corridor and back on its estimate (the held point moves at 0.5 m/s, then the
agent holds the start for 10 s), and the script prints the true end-point distance from the
start as a percentage of the 30 m flown.

``--hold --furnished 3 4 5`` flies the hold in generated furnished corners instead
(:func:`uav_envs.maps.generator.generate_furnished_corner` of each number, the plan drawn once and
the same for every ``--seeds``), as ``docs/hover_furnished.py`` does for the laser agents.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from typing import Any

import gymnasium
import numpy as np

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents.base import run_agent_step
from baselines.agents.registry import make_agent
from baselines.agents.visual_hover import VisualHoverAgent, start_offset
from baselines.estimation.kalman import KalmanConfig, NedKalmanFilter, ned_acceleration
from baselines.odometry.optical_flow import OpticalFlowTracker
from baselines.odometry.visual import DownwardVisualOdometry
from uav_envs.frames import euler_to_rotation
from uav_envs.maps import FloorPlan, load_floor_plan
from uav_envs.maps.generator import generate_furnished_corner
from uav_envs.sensors.barometer import SEA_LEVEL_PRESSURE, pressure_to_height

#: Measurement figures given to the filter: barometer height [m], method-2 velocity [m/s].
HEIGHT_SIGMA = 0.15
VO_SIGMA = 0.05


def rms(a: np.ndarray) -> np.ndarray:
    """Root mean square over the rows."""
    return np.sqrt(np.mean(np.square(a), axis=0))


def fly(seconds: float, seed: int) -> dict[str, np.ndarray]:
    """Fly the hover and collect the estimated and true body velocities."""
    env = gymnasium.make("uav_envs/QuadHover-v0", camera="down", noise=True)
    agent = make_agent("quadrotor-hover-oracle", env)
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    base: Any = env.unwrapped
    dt = 1.0 / float(base.control_hz)
    tracker = OpticalFlowTracker()
    vo = DownwardVisualOdometry()
    height0 = float(pressure_to_height(obs["baro"][0], SEA_LEVEL_PRESSURE))
    kf = NedKalmanFilter(
        KalmanConfig(accel_sigma=0.3, position_sigma=0.5, velocity_sigma=0.2), x0=[0, 0, -height0, 0, 0, 0]
    )
    last = dict(info["sample_time"])
    cam_prev: tuple[float, np.ndarray, np.ndarray, float] | None = None  # t, euler, true position, height
    vo_err, vo_true, kf_err, true_v = [], [], [], []
    n_valid = n_frames = 0
    steps = round(seconds / dt)
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        st, state = info["sample_time"], info["state"]
        imu = np.asarray(obs["imu"], dtype=np.float64)
        euler_imu = imu[6:9]
        kf.predict(ned_acceleration(imu[0:3], euler_imu), dt)  # (6.24)-(6.25)
        if st["baro"] != last["baro"]:
            kf.update_height(float(pressure_to_height(obs["baro"][0], SEA_LEVEL_PRESSURE)), HEIGHT_SIGMA)
        if st["camera"] != last["camera"]:
            t_cam = float(st["camera"])
            matches = tracker.track(obs["camera"], t_cam)
            height = -float(kf.x[2])
            pos_true = np.asarray(state["position"], dtype=np.float64)
            if matches is not None and cam_prev is not None:
                n_frames += 1
                est = vo.estimate(matches.prev, matches.cur, cam_prev[1], euler_imu, cam_prev[3], matches.dt)
                if est.valid:
                    n_valid += 1
                    kf.update_velocity(est.velocity_ned[:2], VO_SIGMA, axes=(0, 1))
                    r_true = euler_to_rotation(*np.asarray(state["euler"], dtype=np.float64))
                    mean_v = r_true.T @ ((pos_true - cam_prev[2]) / matches.dt)
                    vo_err.append(est.velocity_body - mean_v)
                    vo_true.append(mean_v)
            cam_prev = (t_cam, euler_imu.copy(), pos_true, height)
        last = dict(st)
        r_true = euler_to_rotation(*np.asarray(state["euler"], dtype=np.float64))
        v_true_body = r_true.T @ np.asarray(state["velocity"], dtype=np.float64)
        kf_err.append(r_true.T @ kf.velocity - v_true_body)
        true_v.append(v_true_body)
        if terminated or truncated:
            break
    env.close()
    return {
        "vo_err": np.array(vo_err).reshape(-1, 3),
        "vo_true": np.array(vo_true).reshape(-1, 3),
        "kf_err": np.array(kf_err),
        "true_v": np.array(true_v),
        "counts": np.array([n_valid, n_frames]),
    }


def _true_position(info: dict[str, Any]) -> np.ndarray:
    return np.asarray(info["state"]["position"], dtype=np.float64)


def hold(seconds: float, seed: int, floor_plan: FloorPlan | None = None) -> dict[str, Any]:
    """Fly the optical-flow position hold and measure the true drift from the start.

    Args:
        seconds: Flight time [s].
        seed: Environment seed.
        floor_plan: The plan (``None``: ``QuadHover-v0``'s ``corner``).
    """
    steps = round(seconds * 50)
    kwargs: dict[str, Any] = {} if floor_plan is None else {"floor_plan": floor_plan}
    env = gymnasium.make(
        "uav_envs/QuadHover-v0", camera="down", laser=None, wind=0.3, max_episode_steps=steps + 1, **kwargs
    )
    agent = make_agent("quadrotor-hover-vo", env)
    assert isinstance(agent, VisualHoverAgent)
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    start = _true_position(info)
    drift: list[np.ndarray] = []
    crashed = ""
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(run_agent_step(agent, obs, info))
        drift.append(_true_position(info)[:2] - start[:2])
        if terminated or truncated:
            crashed = str(info.get("crash_reason") or "") if terminated else ""
            break
    env.close()
    d = np.linalg.norm(np.array(drift), axis=1)
    return {
        "seconds": len(drift) / 50.0,
        "rms": float(np.sqrt(np.mean(d**2))),
        "max": float(d.max()),
        "final_est_err": float(np.linalg.norm(agent.position[:2] - drift[-1])),
        "valid": agent.n_valid,
        "frames": agent.n_frames,
        "crash": crashed,
    }


def corridor_hover_plan() -> FloorPlan:
    """The ``corridor`` plan with the hover task's start and goal names added.

    The hover task checks for a ``hover`` start and a ``hover_point`` goal when the environment
    is built; they are the corridor's ``default`` start and its ``far_end`` goal.
    """
    plan = load_floor_plan("corridor")
    return dataclasses.replace(
        plan,
        starts={**plan.starts, "hover": plan.starts["default"]},
        goals={**plan.goals, "hover_point": plan.goals["far_end"]},
    )


def out_and_back(
    seed: int, distance: float = 15.0, speed: float = 0.5, rest: float = 10.0
) -> dict[str, float]:
    """Fly ``distance`` along the corridor and back on the estimate (Fig. 6.19); the true end-point error."""
    leg = distance / speed
    seconds = 2.0 + 2.0 * leg + rest
    steps = round(seconds * 50)
    env = gymnasium.make(
        "uav_envs/QuadHover-v0",
        camera="down",
        laser=None,
        floor_plan=corridor_hover_plan(),
        max_episode_steps=steps + 1,
    )
    agent = make_agent("quadrotor-hover-vo", env)
    assert isinstance(agent, VisualHoverAgent)
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    start = _true_position(info)
    furthest = 0.0
    for k in range(steps):
        t = k / 50.0 - 2.0  # 2 s of hover first
        s = min(max(t, 0.0), leg) * speed - min(max(t - leg, 0.0), leg) * speed
        start_offset(agent, [s, 0.0])
        obs, _, terminated, truncated, info = env.step(run_agent_step(agent, obs, info))
        furthest = max(furthest, float(np.linalg.norm(_true_position(info)[:2] - start[:2])))
        if terminated or truncated:
            break
    env.close()
    end = float(np.linalg.norm(_true_position(info)[:2] - start[:2]))
    return {
        "furthest": furthest,
        "end": end,
        "percent": 100.0 * end / (2.0 * distance),
        "terminated": float(terminated),
        "seconds": (k + 1) / 50.0,
    }


def main(argv: list[str] | None = None) -> int:
    """Fly, then print the RMS figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated flight time [s]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--seeds", type=int, nargs="*", default=None, help="several seeds (--hold)")
    parser.add_argument("--hold", action="store_true", help="fly the optical-flow position hold")
    parser.add_argument("--out-and-back", action="store_true", help="fly 15 m out and back (Fig. 6.19)")
    parser.add_argument(
        "--furnished", type=int, nargs="*", default=None, help="--hold in these generated furnished corners"
    )
    args = parser.parse_args(argv)
    seeds = args.seeds if args.seeds else [args.seed]
    if args.hold:
        print(f"quadrotor-hover-vo, QuadHover-v0, camera down, no laser, wind 0.3 m/s, {args.seconds:g} s")
        plans: list[tuple[str, FloorPlan | None]] = [("corner", None)]
        if args.furnished:
            plans = [(f"furnished corner {p}", generate_furnished_corner(p)) for p in args.furnished]
        for (label, fp), seed in [(pl, s) for pl in plans for s in seeds]:
            res = hold(args.seconds, seed, fp)
            crash = f"; crash {res['crash']}" if res["crash"] else ""
            print(
                f"{label}, seed {seed}: {res['seconds']:.1f} s, horizontal drift from the start "
                f"RMS {res['rms']:.3f} m, max {res['max']:.3f} m; final estimate error "
                f"{res['final_est_err']:.3f} m; method 2 valid {res['valid']} of {res['frames']}{crash}"
            )
        return 0
    if args.out_and_back:
        for seed in seeds:
            ob = out_and_back(seed)
            print(
                f"seed {seed}: corridor out and back 2 x 15 m, {ob['seconds']:.1f} s"
                f"{' (terminated)' if ob['terminated'] else ''}: furthest {ob['furthest']:.2f} m, "
                f"end point {ob['end']:.3f} m from the start = {ob['percent']:.2f} % of the distance flown"
            )
        return 0
    r = fly(args.seconds, args.seed)
    n_valid, n_frames = (int(x) for x in r["counts"])
    fmt = "({:.3f}, {:.3f}, {:.3f}) m/s"
    print(f"QuadHover-v0, downward camera, noise on, seed {args.seed}, {args.seconds:g} s")
    print(f"method 2: {n_valid} valid of {n_frames} frame pairs")
    if n_valid:
        print("raw method 2, body velocity RMS error (x, y, z):", fmt.format(*rms(r["vo_err"])))
        print("  true mean velocity over the frame pairs, RMS:   ", fmt.format(*rms(r["vo_true"])))
    print("Kalman filter, body velocity RMS error (x, y, z):", fmt.format(*rms(r["kf_err"])))
    print("  true body velocity, RMS:                        ", fmt.format(*rms(r["true_v"])))
    h = math.hypot(*rms(r["kf_err"])[:2])
    print(f"Kalman filter, horizontal body velocity RMS error: {h:.3f} m/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
