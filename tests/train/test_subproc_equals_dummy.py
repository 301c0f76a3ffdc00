"""Training copies in worker processes against the same copies in this process.

``train.envs.make_vec_env`` runs two or more copies in ``SubprocVecEnv`` workers. The reference
is SB3's ``DummyVecEnv`` over the same seeded copies (put in place of the worker class): the
copies compute the same numbers in either, so the vectorised environment must hand out the same
arrays, dtypes included, and a tiny PPO run must end with the same parameters to the bit. The
plain ``SubprocVecEnv`` fails both: it passes the copies' ``float64`` rewards on unrounded, where
``DummyVecEnv`` stores them as ``float32``, and ``VecNormalize``'s return statistics then differ.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

import train.envs as train_envs
from train.config import resolve
from train.envs import EnvSettings, make_vec_env
from train.train import train

# A cheap environment (no compiled kernels in the workers) whose rewards are numpy float64 and
# whose episodes end by the time limit after 200 steps.
ENV_ID = "Pendulum-v1"
NORMALIZE = {"norm_obs": True, "norm_reward": True, "clip_obs": 10.0}


def _rollout(venv: VecEnv, steps: int) -> list[tuple[object, ...]]:
    rng = np.random.default_rng(0)
    out: list[tuple[object, ...]] = [(venv.reset(),)]
    for _ in range(steps):
        actions = rng.uniform(-2.0, 2.0, size=(venv.num_envs, 1)).astype(np.float32)
        obs, rewards, dones, infos = venv.step(actions)
        ends = [info.get("terminal_observation") for info in infos]
        out.append((obs, rewards, dones, ends))
    venv.close()
    return out


def test_subproc_copies_hand_out_the_arrays_of_dummy_vec_env(monkeypatch: pytest.MonkeyPatch) -> None:
    settings = EnvSettings(ENV_ID)
    # 210 steps: past the time limit, so the automatic reset and its terminal observation are compared.
    workers = make_vec_env(settings, 2, seed=7, normalize=NORMALIZE, gamma=0.9)
    assert isinstance(workers.unwrapped, train_envs.Float32SubprocVecEnv)
    got = _rollout(workers, 210)
    monkeypatch.setattr(train_envs, "Float32SubprocVecEnv", DummyVecEnv)
    reference = make_vec_env(settings, 2, seed=7, normalize=NORMALIZE, gamma=0.9)
    assert isinstance(reference.unwrapped, DummyVecEnv)
    want = _rollout(reference, 210)
    assert sum(bool(np.any(step[2])) for step in want[1:]) == 1  # one time-limit end of both copies
    for t, (a, b) in enumerate(zip(got, want, strict=True)):
        for x, y in zip(a, b, strict=True):
            if isinstance(x, list):  # terminal observations
                assert [e is None for e in x] == [e is None for e in y], t
                for ex, ey in zip(x, y, strict=True):
                    assert ex is None or np.array_equal(ex, ey), t
            else:
                assert isinstance(x, np.ndarray) and isinstance(y, np.ndarray)
                assert x.dtype == y.dtype, (t, x.dtype, y.dtype)
                assert np.array_equal(x, y), t


def test_tiny_ppo_with_two_worker_copies_equals_dummy_vec_env(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    overrides = {
        "n_timesteps": 128, "n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 2,
        "eval_freq": 0, "checkpoint_freq": 0,
    }  # fmt: skip
    config = resolve(ENV_ID, "ppo", overrides=overrides)
    assert config.normalize is not None and config.normalize["norm_reward"]
    workers = train(config, tmp_path / "subproc", seed=11, progress=False)
    monkeypatch.setattr(train_envs, "Float32SubprocVecEnv", DummyVecEnv)
    reference = train(config, tmp_path / "dummy", seed=11, progress=False)
    assert workers.num_timesteps == reference.num_timesteps == 128  # two rollouts, two updates
    a, b = workers.policy.state_dict(), reference.policy.state_dict()
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key].numpy(), b[key].numpy()), key
    stats_a, stats_b = workers.get_vec_normalize_env(), reference.get_vec_normalize_env()
    assert stats_a is not None and stats_b is not None
    assert np.array_equal(stats_a.ret_rms.var, stats_b.ret_rms.var)
    assert np.array_equal(stats_a.obs_rms.mean, stats_b.obs_rms.mean)
