"""Velocity and position commands: the vehicle does what it is told (outcomes against the command)."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.wrappers import OraclePositionCommand, OracleVelocityCommand


def _fly(env: gymnasium.Env, action: np.ndarray, steps: int) -> tuple[dict, np.ndarray]:
    """Hold one action; return the first info and the true NED velocities, shape ``(steps, 3)``."""
    _, first = env.reset(seed=0)
    velocities = []
    for _ in range(steps):
        _, _, terminated, _, info = env.step(action.astype(np.float32))
        assert not terminated, info.get("crash_reason")
        velocities.append(info["state"]["velocity"])
    env.last_info = info  # type: ignore[attr-defined]
    return first, np.array(velocities)


@pytest.mark.parametrize("env_id", ["uav_envs/QuadHover-v0", "uav_envs/CoaxialHover-v0"])
def test_half_metre_per_second_north_is_flown(env_id: str) -> None:
    env = OracleVelocityCommand(gymnasium.make(env_id, laser=None, noise=False))
    try:
        _, v = _fly(env, np.array([0.5, 0.0, 0.0, 0.0]), 250)  # 5 s at 50 Hz
        last = v[-50:].mean(axis=0)  # the fifth second
        assert last[0] == pytest.approx(0.5, abs=0.1)
        assert abs(last[1]) < 0.1 and abs(last[2]) < 0.05
    finally:
        env.close()


def test_heading_frame_command_flies_along_the_heading() -> None:
    base = gymnasium.make("uav_envs/QuadHover-v0", laser=None, noise=False)
    env = OracleVelocityCommand(base, frame="heading")
    try:
        first, v = _fly(env, np.array([0.0, 0.5, 0.0, 0.0]), 200)  # 0.5 m/s to the right
        yaw = float(first["state"]["euler"][2])
        right = np.array([-np.sin(yaw), np.cos(yaw)])  # the heading frame's y axis in NED
        last = v[-50:, :2].mean(axis=0)
        assert last @ right == pytest.approx(0.5, abs=0.1)
        assert abs(last @ np.array([np.cos(yaw), np.sin(yaw)])) < 0.1
    finally:
        env.close()


def test_yaw_rate_command_turns_at_that_rate() -> None:
    env = OracleVelocityCommand(gymnasium.make("uav_envs/QuadHover-v0", laser=None, noise=False))
    try:
        env.reset(seed=0)
        yaws = []
        for _ in range(150):
            _, _, _, _, info = env.step(np.array([0, 0, 0, 0.4], np.float32))  # 0.4 rad/s
            yaws.append(info["state"]["euler"][2])
        rate = np.diff(np.unwrap(yaws))[-50:].mean() / env.dt
        assert rate == pytest.approx(0.4, abs=0.05)
    finally:
        env.close()


@pytest.mark.parametrize(
    ("env_id", "bound"), [("uav_envs/QuadHover-v0", 0.05), ("uav_envs/CoaxialHover-v0", 0.1)]
)
def test_zero_command_holds_position(env_id: str, bound: float) -> None:
    env = OracleVelocityCommand(gymnasium.make(env_id, laser=None, noise=False))
    try:
        first, _ = _fly(env, np.zeros(4), 150)
        drift = env.last_info["state"]["position"] - first["state"]["position"]  # type: ignore[attr-defined]
        assert np.linalg.norm(drift) < bound
    finally:
        env.close()


def test_position_offset_reaches_the_waypoint() -> None:
    env = OraclePositionCommand(gymnasium.make("uav_envs/QuadHover-v0", laser=None, noise=False))
    try:
        _, info = env.reset(seed=0)
        goal = info["state"]["position"] + np.array([0.8, -0.4, -0.2])  # north, west and up
        for _ in range(300):
            a = np.clip((goal - info["state"]["position"]) / env.scale[:3], -1.0, 1.0)
            _, _, _, _, info = env.step(np.append(a, 0.0).astype(np.float32))
        assert np.linalg.norm(goal - info["state"]["position"]) < 0.1
    finally:
        env.close()


def test_arguments_are_validated() -> None:
    base = gymnasium.make("uav_envs/QuadHover-v0", laser=None)
    with pytest.raises(ValueError, match=r"max_speed.*-1"):
        OracleVelocityCommand(base, max_speed=-1.0)
    with pytest.raises(ValueError, match="'body'"):
        OracleVelocityCommand(base, frame="body")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="'pid'"):
        OraclePositionCommand(base, controller="pid")
    env = OracleVelocityCommand(base)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(4, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="4 finite numbers"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="4 finite numbers, got 'x'"):
        env.step("x")  # type: ignore[arg-type]
    for speed in ("1", True):
        with pytest.raises(ValueError, match="max_speed must be a positive finite number"):
            OracleVelocityCommand(base, max_speed=speed)  # type: ignore[arg-type]
    base.close()
