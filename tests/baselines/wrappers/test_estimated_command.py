"""The command wrappers closed on the sensor-only corner estimate, checked against the ground truth."""

from __future__ import annotations

import pickle
from typing import Any

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import OracleAccessError, SensorInfoView
from baselines.wrappers import (
    CornerEstimatedState,
    EstimatedPositionCommand,
    EstimatedVelocityCommand,
    OracleVelocityCommand,
)


def _fly(env: gymnasium.Env[Any, Any], north: float, steps: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """True positions and velocities: ``north`` m/s for one second, then a zero command (hold)."""
    _, info = env.reset(seed=3)
    p, v = [info["state"]["position"]], [info["state"]["velocity"]]
    for k in range(steps):
        a = np.array([north / env.scale[0] if k < 50 else 0.0, 0.0, 0.0, 0.0], np.float32)  # type: ignore[attr-defined]
        _, _, terminated, _, info = env.step(a)
        assert not terminated, info.get("crash_reason")
        p.append(info["state"]["position"])
        v.append(info["state"]["velocity"])
    return np.array(p), np.array(v)


@pytest.mark.parametrize(
    ("env_id", "north"), [("uav_envs/QuadHover-v0", 0.4), ("uav_envs/CoaxialHover-v0", -0.4)]
)
def test_sensor_only_velocity_command_flies_like_the_oracle(env_id: str, north: float) -> None:
    """Nominal noise: the sensor-closed loop moves by the commanded 0.4 m and holds, as the oracle does."""
    est = EstimatedVelocityCommand(gymnasium.make(env_id))
    ora = OracleVelocityCommand(gymnasium.make(env_id))
    pe, ve = _fly(est, north, 250)
    po, _ = _fly(ora, north, 250)
    est.close()
    ora.close()
    moved = pe[-1, :2] - pe[0, :2]
    assert moved[0] == pytest.approx(north, abs=0.15) and abs(moved[1]) < 0.15  # [m], the 0.4 m asked
    # Measured (seed 3, 5 s): end points 0.03 m (quadrotor) and 0.06 m (coaxial) apart horizontally,
    # 0.13 m and 0.11 m in height (the barometer's); both loops still drift at 0.08-0.14 m/s.
    assert np.linalg.norm(pe[-1, :2] - po[-1, :2]) < 0.1  # [m], the oracle's end point
    assert abs(pe[-1, 2] - po[-1, 2]) < 0.2  # [m]
    assert np.linalg.norm(ve[-50:, :2], axis=1).max() < 0.2  # holding [m/s]


def test_the_sensor_source_never_reads_the_state() -> None:
    """Hiding info['state'] behind a SensorInfoView below the wrapper still lets it fly."""

    class HideState(gymnasium.Wrapper[Any, Any, Any, Any]):
        def step(self, action: Any) -> Any:
            obs, r, term, trunc, info = self.env.step(action)
            return obs, r, term, trunc, SensorInfoView(info, "test")

    env = EstimatedPositionCommand(HideState(gymnasium.make("uav_envs/QuadHover-v0")))
    env.reset(seed=0)
    for _ in range(20):
        env.step(np.array([0.2, 0.0, 0.0, 0.0], np.float32))
    assert np.all(np.isfinite(env.last_sticks))
    env.close()
    oracle = OracleVelocityCommand(HideState(gymnasium.make("uav_envs/QuadHover-v0")))
    oracle.reset(seed=0)
    with pytest.raises((KeyError, OracleAccessError)):
        oracle.step(np.zeros(4, np.float32))
    oracle.close()


def test_composes_pickles_and_validates() -> None:
    env = CornerEstimatedState(EstimatedVelocityCommand(gymnasium.make("uav_envs/QuadHover-v0")))
    env.reset(seed=1)
    copy = pickle.loads(pickle.dumps(env))
    a = np.array([0.3, 0.0, 0.0, 0.0], np.float32)
    copy.reset(seed=1)
    env.reset(seed=1)
    for _ in range(10):
        o1, *_ = env.step(a)
        o2, *_ = copy.step(a)
    assert np.array_equal(o1["estimate"], o2["estimate"])
    env.close()
    copy.close()
    with pytest.raises(ValueError, match="corner task"):
        EstimatedVelocityCommand(gymnasium.make("uav_envs/QuadWallFollow-v0"))
    with pytest.raises(ValueError, match="'laser'"):
        EstimatedVelocityCommand(gymnasium.make("uav_envs/QuadHover-v0", laser=None))
    with pytest.raises(ValueError, match="state='corner'"):
        EstimatedVelocityCommand(gymnasium.make("uav_envs/QuadHover-v0"), state="oracle")
    with pytest.raises(ValueError, match="state must be one of"):
        OracleVelocityCommand(gymnasium.make("uav_envs/QuadHover-v0"), state="kalman")  # type: ignore[arg-type]


@pytest.mark.parametrize("env_id", ["uav_envs/QuadNavigate-v0", "uav_envs/CoaxialNavigate-v0"])
def test_map_source_flies_like_the_oracle_without_the_state(env_id: str) -> None:
    """state='map' (known-map localization on the episode's plan) under a view that hides info['state']:
    0.3 m/s forward for 1 s, then hold for 0.5 s; it moves the 0.3 m asked, ending near the oracle loop."""

    class HideState(gymnasium.Wrapper[Any, Any, Any, Any]):
        def reset(self, **kwargs: Any) -> Any:
            obs, info = self.env.reset(**kwargs)
            self.truth = info["state"]
            return obs, SensorInfoView(info, "test")

        def step(self, action: Any) -> Any:
            obs, r, term, trunc, info = self.env.step(action)
            self.truth = info["state"]
            return obs, r, term, trunc, SensorInfoView(info, "test")

    hidden = HideState(gymnasium.make(env_id, plan_size=(8.0, 6.0)))
    est = EstimatedVelocityCommand(hidden, state="map", frame="heading")
    ora = OracleVelocityCommand(gymnasium.make(env_id, plan_size=(8.0, 6.0)), frame="heading")
    ends, starts = [], []
    for env in (est, ora):
        _, info = env.reset(seed=1)
        starts.append(np.array(hidden.truth["position"] if env is est else info["state"]["position"]))
        for k in range(75):
            a = np.array([0.3 if k < 50 else 0.0, 0.0, 0.0, 0.0], np.float32)
            _, _, terminated, _, info = env.step(a)
            assert not terminated
        ends.append(np.array(hidden.truth["position"] if env is est else info["state"]["position"]))
        env.close()
    assert est.state_source == "map"
    moved = np.linalg.norm(ends[0][:2] - starts[0][:2])
    # Measured (seed 1): the quadrotor moved 0.294 m (the oracle loop 0.284 m), end points 0.012 m
    # apart; the coaxial 0.220 m (0.232 m), 0.037 m apart (0.234 m and 0.038 m on the estimator
    # settings the wrapper had before it took the Navigate agent's).
    assert moved == pytest.approx(0.3, abs=0.1)  # [m]
    assert np.linalg.norm(ends[0][:2] - ends[1][:2]) < 0.15  # [m]
    with pytest.raises(ValueError, match="'laser'"):
        EstimatedVelocityCommand(gymnasium.make("uav_envs/QuadNavigate-v0", laser=None), state="map")
