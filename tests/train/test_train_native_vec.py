"""``train.train`` on the native vector environment (``--vec native``).

A tiny PPO run on the vehicles of one :class:`uav_envs.vector.UavVectorEnv` must end with the
same policy parameters as the same run on SB3's ``DummyVecEnv``: the
native vector environment is N separate environments to the bit, so every rollout, update and
saved parameter is identical.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import gymnasium

import uav_envs  # noqa: F401
from train.config import RunConfig, resolve
from train.train import main, train

ENV_ID = "uav_envs/QuadHover-v0"
# One copy: the reference is then SB3's DummyVecEnv in this process (no worker start-up cost);
# tests/vector/test_sb3_adapter.py compares several vehicles with DummyVecEnv.
TINY = {"n_timesteps": 64, "n_envs": 1, "n_steps": 32, "batch_size": 32, "n_epochs": 2}


def _tiny_config() -> RunConfig:
    overrides = {**TINY, "eval_freq": 0, "checkpoint_freq": 0}
    config = resolve(ENV_ID, "ppo", overrides=overrides)
    # The native vector environment takes the environment as registered: no observation wrappers.
    return dataclasses.replace(config, obs_keys=None, delta_keys=None, frame_stack=1, action_repeat=1)


@pytest.mark.skipif(ENV_ID not in gymnasium.registry, reason=f"{ENV_ID} is not registered")
def test_native_training_equals_dummy_vec_env_training(tmp_path: Path) -> None:
    config = _tiny_config()
    native = train(config, tmp_path / "native", seed=3, progress=False, vectorization="native")
    subproc = train(config, tmp_path / "subproc", seed=3, progress=False, vectorization="subproc")
    assert native.num_timesteps == subproc.num_timesteps >= config.n_timesteps
    a, b = native.policy.state_dict(), subproc.policy.state_dict()
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key].numpy(), b[key].numpy()), key
    assert (tmp_path / "native" / "final_model.zip").is_file()
    assert "vectorization: native" in (tmp_path / "native" / "config.yaml").read_text()


@pytest.mark.skipif(ENV_ID not in gymnasium.registry, reason=f"{ENV_ID} is not registered")
def test_native_training_with_the_tuned_wrappers_equals_dummy_vec_env(tmp_path: Path) -> None:
    # QuadHover's tuned PPO entry: obs_keys, delta_keys and an action repeat, which the native
    # path computes across the vehicles (uav_envs.vector.make_training_vector_env; several
    # vehicles against DummyVecEnv: tests/vector/test_training.py).
    config = resolve(ENV_ID, "ppo", overrides={**TINY, "eval_freq": 0, "checkpoint_freq": 0})
    assert config.obs_keys is not None and config.delta_keys is not None and config.action_repeat > 1
    native = train(config, tmp_path / "native", seed=5, progress=False, vectorization="native")
    subproc = train(config, tmp_path / "subproc", seed=5, progress=False, vectorization="subproc")
    assert native.num_timesteps == subproc.num_timesteps >= config.n_timesteps
    a, b = native.policy.state_dict(), subproc.policy.state_dict()
    for key in a:
        assert np.array_equal(a[key].numpy(), b[key].numpy()), key


def test_native_option_rejects_a_frame_stack(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Stacked frames are not computed across the vehicles: native refuses them with exit 2.
    code = main(
        [
            "--env", ENV_ID, "--algo", "ppo", "--vec", "native", "--set", '{"frame_stack": 3}',
            "--out", str(tmp_path / "run"),
        ]
    )  # fmt: skip
    assert code == 2
    err = capsys.readouterr().err
    assert "--vec native" in err and "frame_stack 3" in err
    assert not (tmp_path / "run" / "config.yaml").exists()
