"""The map-closed command wrappers fly the estimator of the sensor-only Navigate agent of their airframe.

The agent is built by the registry (``make_agent``) and builds its estimator itself when it first
acts; the wrapper builds its own at reset. Fed the same observations, the two must give the same
estimates, bit for bit: the same settings (``NAVIGATE_RATE_STATE_CONFIG`` for the coaxial's ArduIMU), the
same known map, laser, barometer floor pressure and tilt filter.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import SensorInfoView, make_agent
from baselines.agents.navigate_sensors import (
    NAVIGATE_RATE_STATE_CONFIG,
    MapEstimatorConfig,
    SensorNavigateAgent,
)
from baselines.wrappers import EstimatedPositionCommand, EstimatedVelocityCommand

KEYS = ("position", "velocity", "euler", "body_rates")


def _same(a: Any, b: Any) -> bool:
    """Field by field, nested dataclasses and arrays included (their ``==`` is elementwise)."""
    if dataclasses.is_dataclass(a) and type(a) is type(b):
        return all(_same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(a, b))
    return bool(a == b)


@pytest.mark.parametrize(
    ("env_id", "agent_name"),
    [
        ("uav_envs/CoaxialNavigate-v0", "coaxial-navigate-sensors"),
        ("uav_envs/QuadNavigate-v0", "quadrotor-navigate-sensors"),
    ],
)
def test_wrapper_estimate_is_the_navigate_agents_estimate(env_id: str, agent_name: str) -> None:
    """Zero command for 60 control steps (1.2 s): the wrapper's state equals the agent's estimate on
    the same observations at every step, bit for bit."""
    env = EstimatedVelocityCommand(gymnasium.make(env_id, plan_size=(8.0, 6.0)), state="map", frame="heading")
    agent = make_agent(agent_name, env.env)
    assert isinstance(agent, SensorNavigateAgent)
    agent.reset(seed=1)
    obs, info = env.reset(seed=1)
    source = env._source.estimator  # type: ignore[union-attr]
    assert _same(source.config, agent.estimator_config)
    if agent_name.startswith("coaxial"):
        assert source.config is NAVIGATE_RATE_STATE_CONFIG and source.tilt is not None
    else:
        assert _same(source.config, MapEstimatorConfig()) and source.tilt is None
    fixes = 0
    for k in range(60):
        agent.act(obs, SensorInfoView(info, "test"))  # builds its estimator at k == 0 and fuses
        est, mine = agent.last_estimate, env._state
        assert est is not None and mine is not None
        for key in KEYS:
            assert np.array_equal(getattr(est, key), mine[key]), (k, key, getattr(est, key), mine[key])
        fixes += bool(est.fix)
        obs, _, terminated, _, info = env.step(np.zeros(4, np.float32))
        assert not terminated, info.get("crash_reason")
    assert fixes >= 10  # localizer positions fused (measured: coaxial 12, quadrotor 48): the maps took part
    env.close()


def test_position_command_builds_the_same_estimator() -> None:
    """``EstimatedPositionCommand(state="map")`` takes the same construction (settings and known map)."""
    inner = gymnasium.make("uav_envs/CoaxialNavigate-v0", plan_size=(8.0, 6.0))
    env = EstimatedPositionCommand(inner, state="map")
    agent = make_agent("coaxial-navigate-sensors", env.env)
    assert isinstance(agent, SensorNavigateAgent)
    env.reset(seed=2)
    plan, goal, start = agent.sensor_mission()
    theirs = agent.estimator_setup.build(plan, start, -float(goal[2]))
    mine = env._source.estimator  # type: ignore[union-attr]
    assert mine.config is NAVIGATE_RATE_STATE_CONFIG
    assert np.array_equal(mine.localizer.known.corners, theirs.localizer.known.corners)
    assert np.array_equal(mine.localizer.known.walls, theirs.localizer.known.walls)
    assert (mine.dt, mine.p0, mine.tilt is None) == (theirs.dt, theirs.p0, theirs.tilt is None)
    env.close()
