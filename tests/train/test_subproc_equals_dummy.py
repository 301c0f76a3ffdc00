"""Training copies in worker processes against the same copies in this process.

``train.envs.make_vec_env`` runs two or more copies in ``SubprocVecEnv`` workers. The reference
is SB3's ``DummyVecEnv`` over the same seeded copies (put in place of the worker class): the
copies compute the same numbers in either, so a tiny PPO run must collect the same rollouts and
end with the same parameters and normalisation statistics, to the bit. SB3's plain
``SubprocVecEnv`` fails this: it passes the copies' ``float64`` rewards on unrounded, where
``DummyVecEnv`` stores them as ``float32``, and ``VecNormalize``'s return statistics then differ.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv

import train.envs as train_envs
from train.config import resolve
from train.train import train

# A cheap environment (no compiled kernels in the workers) whose rewards are numpy float64 and
# whose episodes end by the time limit after 200 steps.
ENV_ID = "Pendulum-v1"


@pytest.mark.slow  # two worker processes start, each importing SB3, torch and uav_envs
def test_tiny_ppo_with_two_worker_copies_equals_dummy_vec_env(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Two rollouts of 128 steps a copy: past Pendulum's 200-step limit, so the automatic reset
    # and the bootstrap from its terminal observation are in the comparison.
    overrides = {
        "n_timesteps": 512, "n_envs": 2, "n_steps": 128, "batch_size": 64, "n_epochs": 2,
        "eval_freq": 0, "checkpoint_freq": 0,
    }  # fmt: skip
    config = resolve(ENV_ID, "ppo", overrides=overrides)
    assert config.normalize is not None and config.normalize["norm_reward"]
    workers = train(config, tmp_path / "subproc", seed=11, progress=False)
    assert isinstance(workers.get_env().unwrapped, train_envs.Float32SubprocVecEnv)
    monkeypatch.setattr(train_envs, "Float32SubprocVecEnv", DummyVecEnv)
    reference = train(config, tmp_path / "dummy", seed=11, progress=False)
    assert isinstance(reference.get_env().unwrapped, DummyVecEnv)
    assert workers.num_timesteps == reference.num_timesteps == 512
    # The last rollout: steps 129-256 of each copy, with the time-limit reset after step 200.
    got, want = workers.rollout_buffer, reference.rollout_buffer
    assert np.any(got.episode_starts[1:] == 1.0)
    for name in ("observations", "actions", "rewards", "returns", "advantages", "episode_starts"):
        assert np.array_equal(getattr(got, name), getattr(want, name)), name
    a, b = workers.policy.state_dict(), reference.policy.state_dict()
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key].numpy(), b[key].numpy()), key
    stats_a, stats_b = workers.get_vec_normalize_env(), reference.get_vec_normalize_env()
    assert stats_a is not None and stats_b is not None
    assert np.array_equal(stats_a.ret_rms.var, stats_b.ret_rms.var)
    assert np.array_equal(stats_a.obs_rms.mean, stats_b.obs_rms.mean)
    assert np.array_equal(stats_a.obs_rms.var, stats_b.obs_rms.var)
