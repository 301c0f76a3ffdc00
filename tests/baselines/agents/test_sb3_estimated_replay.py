"""The map and odometry estimated states as training observation wrappers, replayed as ``sb3:`` replays them.

A run that trains through ``observation: [MapEstimatedState]`` (or ``OdometryEstimatedState``)
is flown by the ``sb3:`` agent with the wrapper rebuilt around a :class:`ReplayEnv` of the raw
environment, fed each raw observation and a :class:`SensorInfoView` of ``info`` (no ground
truth). That replay must give the estimate of the wrapper stepped directly on the environment,
at every step, to the bit: otherwise the policy would fly on other inputs than it learnt on.
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import AgentError
from baselines.agents.base import SensorInfoView
from baselines.agents.sb3 import OBSERVATION_WRAPPERS, ReplayEnv, observation_setting, observation_wrappers
from baselines.wrappers import MapEstimatedState, OdometryEstimatedState

STEPS = 40


def _sticks(env: gymnasium.Env, rng: np.random.Generator) -> np.ndarray:
    """The task's hover trim (the action space's centre) plus small seeded noise."""
    low, high = env.action_space.low, env.action_space.high
    centre = 0.5 * (low + high)
    noise = 0.05 * (high - low) * rng.uniform(-1.0, 1.0, low.shape)
    return np.clip(centre + noise, low, high).astype(np.float32)


@pytest.mark.parametrize(
    ("name", "env_id", "cls"),
    [
        ("MapEstimatedState", "uav_envs/QuadWaypoints-v0", MapEstimatedState),
        ("OdometryEstimatedState", "uav_envs/CoaxialWallFollow-v0", OdometryEstimatedState),
    ],
)
def test_replayed_wrapper_gives_the_direct_estimate(name: str, env_id: str, cls: type) -> None:
    assert name in OBSERVATION_WRAPPERS
    direct = cls(gymnasium.make(env_id))
    raw = gymnasium.make(env_id)
    replay_env = ReplayEnv(raw.observation_space, raw.action_space, source=raw)
    replayed = observation_wrappers(replay_env, observation_setting(name))
    assert isinstance(replayed, cls) and replayed.env is replay_env

    d_obs, _ = direct.reset(seed=3)
    r_raw, r_info = raw.reset(seed=3)
    replay_env.push(r_raw, SensorInfoView(r_info, agent="replay"))
    r_obs, _ = replayed.reset(seed=3)
    rng = np.random.default_rng(0)
    moved = 0.0
    for step in range(STEPS):
        for key in ("estimate", "estimate_std"):
            assert np.array_equal(d_obs[key], r_obs[key]), f"{key} differs at step {step}"
        action = _sticks(raw, rng)
        d_obs, _, d_term, d_trunc, d_info = direct.step(action)
        r_raw, _, term, trunc, r_info = raw.step(action)
        replay_env.push(r_raw, SensorInfoView(r_info, agent="replay"))
        r_obs, *_ = replayed.step(action)
        assert (d_term, d_trunc) == (term, trunc)
        moved = max(moved, float(np.linalg.norm(d_info["state"]["position"] - r_info["state"]["position"])))
        if term or trunc:
            break
    assert moved == 0.0  # both flights are one flight
    assert step >= 20, "the episode ended too early to compare the estimates"
    direct.close()
    raw.close()


def test_observation_setting_names_the_estimated_states() -> None:
    setting = observation_setting("MapEstimatedState,LaserFeatures")
    assert setting == [
        {"wrapper": "MapEstimatedState", "kwargs": {}},
        {"wrapper": "LaserFeatures", "kwargs": {}},
    ]
    with pytest.raises(AgentError, match="MapEstimatedState is named twice"):
        observation_setting("MapEstimatedState,MapEstimatedState")


def test_map_estimated_state_refusal_names_the_wrapper() -> None:
    """Hover starts beyond the localizer's gates: building the run's wrapper says so."""
    raw = gymnasium.make("uav_envs/QuadHover-v0")
    with pytest.raises(AgentError, match="cannot build MapEstimatedState"):
        observation_wrappers(raw, "MapEstimatedState")
    raw.close()
