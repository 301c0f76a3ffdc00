"""A training run's wrappers across N vehicles against the same wrappers on single environments.

The reference is stable-baselines3's ``DummyVecEnv`` over ``train.envs.EnvSettings.make()``
copies (``ActionRepeat``, ``FilterObservation``, ``ObservationDelta`` on ``gymnasium.make``);
:class:`uav_envs.vector.training.TrainingVectorEnv` under ``train.vec_env.NativeVecEnv`` must give
the same observations, rewards, dones and ``info`` lists to the bit, with vehicles whose episodes
end in the middle of an action repeat at different decisions.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv

from tests.vector.bits import assert_bit_equal
from train.envs import EnvSettings
from train.vec_env import NativeVecEnv
from uav_envs.vector.training import make_training_vector_env

ENV_ID = "uav_envs/QuadHover-v0"


def test_quadhover_tuned_wrappers_equal_dummy_vec_env() -> None:
    # QuadHover-v0's PPO entry of train/hyperparams.yaml: goal and IMU, the goal's change, 5 steps
    # per decision. Vehicle 0 leaves the bounds (about 35 steps), vehicle 1 later (about 75), in
    # the middle of a repeat; a time limit of 57 steps ends the others' episodes mid-repeat too.
    n, limit, repeat = 3, 57, 5
    kwargs = {"max_episode_steps": limit}
    settings = EnvSettings(
        ENV_ID, kwargs, obs_keys=("goal", "imu"), delta_keys=("goal",), action_repeat=repeat
    )
    native = NativeVecEnv(
        make_training_vector_env(
            ENV_ID, n, kwargs, obs_keys=("goal", "imu"), delta_keys=("goal",), action_repeat=repeat
        )  # type: ignore[arg-type]
    )
    dummy = DummyVecEnv([settings.make] * n)
    try:
        assert native.observation_space == dummy.observation_space
        native.seed(5)
        dummy.seed(5)
        assert_bit_equal(native.reset(), dummy.reset(), "reset")
        assert_bit_equal(native.reset_infos, dummy.reset_infos, "reset infos")
        rng = np.random.default_rng(2)
        partial = staggered = 0
        for k in range(20):
            a = rng.uniform(-0.2, 0.2, size=(n, 4)).astype(np.float32)
            a[0] = (1.0, 1.0, 1.0, 0.0)
            a[1, 0] = 1.0
            out, expected = native.step(a), dummy.step(a)
            assert_bit_equal(out, expected, f"decision {k}")
            steps = [info["env_steps"] for info in out[3]]
            partial += any(s < repeat for s in steps)
            staggered += len(set(steps)) > 1
        # Some repeats were cut short, and at some decisions the vehicles took different numbers
        # of steps (step_some ran with some vehicles waiting).
        assert partial > 0 and staggered > 0, (partial, staggered)
    finally:
        native.close()
        dummy.close()


def test_bad_settings_are_named() -> None:
    with pytest.raises(ValueError, match=r"obs_keys \['nope'\]"):
        make_training_vector_env(ENV_ID, 2, obs_keys=("goal", "nope"))
    with pytest.raises(ValueError, match="action_repeat"):
        make_training_vector_env(ENV_ID, 2, action_repeat=0)
    with pytest.raises(ValueError, match="'laser' is not a Box entry"):
        make_training_vector_env(ENV_ID, 2, obs_keys=("goal",), delta_keys=("laser",))
