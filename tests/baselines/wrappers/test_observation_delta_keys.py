"""ObservationDelta refuses keys given as one string, not a list, or twice."""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from baselines.wrappers import ObservationDelta


class _Fixed(gym.Env[Any, Any]):
    observation_space = gym.spaces.Dict(
        {
            "imu": gym.spaces.Box(-1.0, 1.0, (2,), np.float32),
            "goal": gym.spaces.Box(-1.0, 1.0, (3,), np.float32),
        }
    )
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)


def test_a_bare_string_is_not_taken_letter_by_letter() -> None:
    with pytest.raises(TypeError, match=r"keys must be a list of entry names, e.g. \['imu'\], got 'imu'"):
        ObservationDelta(_Fixed(), "imu")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="got None"):
        ObservationDelta(_Fixed(), None)  # type: ignore[arg-type]


def test_a_key_given_twice_is_refused_and_a_tuple_is_taken() -> None:
    with pytest.raises(ValueError, match=r"a key is given twice in \['imu', 'imu'\]"):
        ObservationDelta(_Fixed(), ["imu", "imu"])
    wrapped = ObservationDelta(_Fixed(), ("imu", "goal"))
    assert wrapped.keys == ("imu", "goal")
    assert set(wrapped.observation_space.spaces) == {"imu", "goal", "imu_delta", "goal_delta"}  # type: ignore[attr-defined]


def test_the_wrapped_environment_passes_gymnasiums_checker() -> None:
    from gymnasium.utils.env_checker import check_env

    import uav_envs  # noqa: F401

    # The checker re-creates the environment from its spec: the wrapper records its arguments.
    env = ObservationDelta(gym.make("uav_envs/QuadHover-v0"), ["imu"])
    with warnings.catch_warnings():
        # The checker's note that it is given a wrapped environment: here that is the point.
        warnings.filterwarnings("ignore", message=".*different from the unwrapped version")
        check_env(env, skip_render_check=True)
    assert env.spec is not None and env.spec.additional_wrappers[-1].kwargs == {"keys": ["imu"]}
    env.close()
