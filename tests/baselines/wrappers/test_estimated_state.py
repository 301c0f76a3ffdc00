"""The sensor-only estimate observation against the ground truth it never reads."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.wrappers import CornerEstimatedState, OracleVelocityCommand


def _errors(env_id: str, north: float, steps: int = 200) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and yaw errors of the estimate per step, flying north for one second."""
    env = CornerEstimatedState(OracleVelocityCommand(gymnasium.make(env_id)))  # nominal noise
    try:
        env.reset(seed=3)
        ep, ev, ey = [], [], []
        for k in range(steps):
            a = np.array([north if k < 50 else 0.0, 0.0, 0.0, 0.0], np.float32)
            obs, _, terminated, _, info = env.step(a)
            assert not terminated
            est, st = obs["estimate"].astype(np.float64), info["state"]
            ep.append(np.linalg.norm(est[:3] - st["position"]))
            ev.append(np.linalg.norm(est[3:6] - st["velocity"]))
            ey.append(abs(est[8] - st["euler"][2]))
        return np.array(ep), np.array(ev), np.array(ey)
    finally:
        env.close()


def test_quadrotor_estimate_tracks_the_truth_while_moving() -> None:
    ep, ev, ey = _errors("uav_envs/QuadHover-v0", north=0.4)
    assert ep[25:].max() < 0.1  # [m], after the first half second
    assert np.median(ev) < 0.1 and ev[25:].max() < 0.2  # [m/s]
    assert ey.max() < 0.02  # [rad]


def test_coaxial_estimate_tracks_the_truth_in_the_corner() -> None:
    ep, ev, ey = _errors("uav_envs/CoaxialHover-v0", north=-0.4)
    assert ep[25:].max() < 0.1
    assert np.median(ev) < 0.1 and ev[25:].max() < 0.3
    assert ey.max() < 0.02


def test_arguments_are_validated() -> None:
    no_laser = gymnasium.make("uav_envs/QuadHover-v0", laser=None)
    with pytest.raises(ValueError, match="'laser'"):
        CornerEstimatedState(no_laser)
    no_laser.close()
    wall = gymnasium.make("uav_envs/QuadWallFollow-v0")
    with pytest.raises(ValueError, match="corner task"):
        CornerEstimatedState(wall)
    wall.close()
    hover = gymnasium.make("uav_envs/CoaxialHover-v0")
    with pytest.raises(ValueError, match="thrust_tilt must be True, False or None, got 'no'"):
        CornerEstimatedState(hover, thrust_tilt="no")  # type: ignore[arg-type]
    hover.close()
