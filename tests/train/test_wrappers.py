"""Training wrappers and environment settings, checked against the unwrapped environments."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import uav_envs  # noqa: F401
from train.envs import EnvSettings, normalized_obs_keys
from train.evaluate_policy import run_episodes, zero_policy
from train.wrappers import ActionRepeat, ObservationDelta

HOVER = "uav_envs/QuadHover-v0"
needs_hover = pytest.mark.skipif(HOVER not in gym.registry, reason=f"{HOVER} is not registered")


def test_action_repeat_sums_the_rewards_of_the_held_action() -> None:
    rng = np.random.default_rng(0)
    actions = rng.uniform(-2.0, 2.0, size=(70, 1)).astype(np.float32)
    wrapped = ActionRepeat(gym.make("Pendulum-v1"), 3)
    wrapped.reset(seed=11)
    plain = gym.make("Pendulum-v1")
    plain.reset(seed=11)
    steps = 0
    for action in actions:
        _, reward, terminated, truncated, info = wrapped.step(action)
        expected = 0.0
        for _ in range(info["env_steps"]):
            _, r, term, trunc, _ = plain.step(action)
            expected += float(r)
        steps += info["env_steps"]
        assert reward == pytest.approx(expected, rel=1e-12)
        assert (terminated, truncated) == (term, trunc)
        if truncated:
            break
    # Pendulum's 200-step limit: 66 full repeats and a last one cut to 2 steps.
    assert steps == 200 and info["env_steps"] == 2


def test_action_repeat_rejects_zero_and_fractions() -> None:
    for repeat in (0, 1.5, True, "2"):
        with pytest.raises(ValueError, match="repeat must be an integer of at least 1"):
            ActionRepeat(gym.make("Pendulum-v1"), repeat)  # type: ignore[arg-type]


@needs_hover
def test_zero_sticks_give_the_same_return_with_and_without_repeat() -> None:
    """Holding zero sticks for five steps is zero sticks: returns and lengths must agree exactly."""
    # 203 steps: the time limit cuts the last held action to 3 steps.
    limit = {"max_episode_steps": 203}
    plain = EnvSettings(HOVER, env_kwargs=limit).make()
    held = EnvSettings(HOVER, env_kwargs=limit, action_repeat=5).make()
    seeds = [1000, 1001]
    a = run_episodes(plain, zero_policy(plain.action_space), seeds)
    b = run_episodes(held, zero_policy(held.action_space), seeds)
    assert [r.episode_return for r in b] == pytest.approx([r.episode_return for r in a], rel=1e-12)
    assert [r.length for r in b] == [r.length for r in a]


@needs_hover
def test_goal_delta_is_the_velocity_in_the_heading_frame() -> None:
    """The change of the goal vector per decision is minus the displacement, heading frame."""
    env = EnvSettings(HOVER, obs_keys=("goal", "imu"), delta_keys=("goal",), action_repeat=5).make()
    assert isinstance(env.observation_space, gym.spaces.Dict)
    assert sorted(env.observation_space.spaces) == ["goal", "goal_delta", "imu"]
    obs, info = env.reset(seed=3)
    np.testing.assert_array_equal(obs["goal_delta"], np.zeros(3))
    for _ in range(10):
        p0, yaw0 = info["state"]["position"], float(info["state"]["euler"][2])
        obs, _, _, _, info = env.step(np.zeros(4, np.float32))
        p1, yaw1 = info["state"]["position"], float(info["state"]["euler"][2])
        # Zero sticks: the yaw hardly moves, so the heading frame is (nearly) fixed over a step.
        assert abs(yaw1 - yaw0) < 1e-2
        c, s = np.cos(yaw0), np.sin(yaw0)
        d = p1 - p0
        expected = -np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
        np.testing.assert_allclose(obs["goal_delta"], expected, atol=2e-3)


def test_observation_delta_checks_its_keys() -> None:
    space = gym.spaces.Dict({"x": gym.spaces.Box(-1.0, 1.0, (2,), np.float32)})

    class Fixed(gym.Env[Any, Any]):
        observation_space = space
        action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    with pytest.raises(ValueError, match="key 'y' is not a Box entry"):
        ObservationDelta(Fixed(), ["y"])
    with pytest.raises(ValueError, match="needs a Dict observation space"):
        ObservationDelta(gym.make("Pendulum-v1"), ["x"])
    wrapped = ObservationDelta(Fixed(), ["x"])
    assert isinstance(wrapped.observation_space, gym.spaces.Dict)
    delta_space = wrapped.observation_space["x_delta"]
    assert isinstance(delta_space, gym.spaces.Box)
    np.testing.assert_array_equal(delta_space.high, [2.0, 2.0])  # the largest possible change


def test_settings_round_trip_and_errors() -> None:
    settings = EnvSettings("Pendulum-v1", {"g": 9.81}, None, None, 2, 3)
    record = {
        "env_id": "Pendulum-v1",
        "env_kwargs": {"g": 9.81},
        "obs_keys": None,
        "frame_stack": 2,
        "action_repeat": 3,
    }
    assert EnvSettings.from_mapping(record) == settings
    env = settings.make()
    assert env.observation_space.shape == (2, 3)
    with pytest.raises(ValueError, match="frame_stack"):
        EnvSettings("Pendulum-v1", frame_stack=0)
    with pytest.raises(ValueError, match="not in the observation keys"):
        EnvSettings("Pendulum-v1", obs_keys=("laser",)).make()


def test_only_floating_point_entries_are_normalised() -> None:
    space = gym.spaces.Dict(
        {
            "laser": gym.spaces.Box(0.0, 30.0, (5,), np.float32),
            "camera": gym.spaces.Box(0, 255, (8, 8, 1), np.uint8),
            "mode": gym.spaces.Discrete(3),
        }
    )
    assert normalized_obs_keys(space) == ["laser"]
    assert normalized_obs_keys(gym.spaces.Box(-1.0, 1.0, (2,))) is None
