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
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import gymnasium
import numpy as np

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents.registry import make_agent
from baselines.estimation.kalman import KalmanConfig, NedKalmanFilter, ned_acceleration
from baselines.odometry.optical_flow import OpticalFlowTracker
from baselines.odometry.visual import DownwardVisualOdometry
from uav_envs.frames import euler_to_rotation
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


def main(argv: list[str] | None = None) -> int:
    """Fly, then print the RMS figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated flight time [s]")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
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
