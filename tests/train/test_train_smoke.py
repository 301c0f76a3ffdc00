"""A short PPO and SAC run on QuadHover: outputs written, the saved policy equals the trained one."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

import gymnasium

import uav_envs  # noqa: F401
from train.config import resolve
from train.evaluate_policy import evaluate, load_policy, settings_for
from train.train import train

ENV_ID = "uav_envs/QuadHover-v0"

# A few hundred steps: enough for one PPO update per copy and some SAC gradient steps.
SHORT = {
    "ppo": {"n_timesteps": 256, "n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 2},
    "sac": {"n_timesteps": 300, "n_envs": 1, "learning_starts": 100, "batch_size": 64, "buffer_size": 1000},
}


@pytest.mark.skipif(ENV_ID not in gymnasium.registry, reason=f"{ENV_ID} is not registered")
@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_train_save_reload_and_evaluate(algo: str, tmp_path: Path) -> None:
    # Episodes cut to 4 s (200 steps) keep the evaluations short.
    overrides = {
        **SHORT[algo],
        "eval_freq": 10_000,
        "n_eval_episodes": 1,
        "checkpoint_freq": 128,
        "env_kwargs": {"max_episode_steps": 200},
    }
    config = resolve(ENV_ID, algo, overrides=overrides)
    command_line = f"python -m train.train --env {ENV_ID} --algo {algo}"
    model = train(config, tmp_path, seed=0, progress=False, command=command_line)

    assert model.num_timesteps >= config.n_timesteps
    for name in ("final_model.zip", "config.yaml", "train.monitor.csv", "eval/evaluations.npz"):
        assert (tmp_path / name).is_file(), name
    assert list((tmp_path / "checkpoints").glob("rl_model_*_steps.zip"))
    assert list((tmp_path / "tb").rglob("events.out.tfevents.*"))
    stats = model.get_vec_normalize_env()
    assert (tmp_path / "final_model_vecnormalize.pkl").is_file() == (stats is not None)

    # The reloaded policy (model file + statistics file + the run's observation wrappers) acts as
    # the trained model does with its in-memory statistics.
    settings = settings_for(ENV_ID, tmp_path / "final_model.zip")
    assert settings == config.env_settings()
    env = settings.make()
    policy = load_policy(tmp_path / "final_model.zip", env)
    obs, _ = env.reset(seed=123)
    for _ in range(20):
        expected, _ = model.predict(obs if stats is None else stats.normalize_obs(obs), deterministic=True)
        action = policy(obs)
        np.testing.assert_allclose(action, expected, rtol=1e-6, atol=1e-6)
        assert env.action_space.contains(action.astype(np.float32))
        obs, *_ = env.step(action)
    env.close()

    # The folder loads as uav-evaluate's sb3: agent: the command line is kept apart from the key
    # that names a command wrapper, and a folder of the older layout (the command line under
    # "command") loads too.
    from baselines.agents import make_agent

    recorded = yaml.safe_load((tmp_path / "config.yaml").read_text())
    assert recorded["command_line"] == command_line and recorded["command"] is None
    raw = gymnasium.make(ENV_ID, **config.env_kwargs)
    assert make_agent(f"sb3:{tmp_path / 'final_model.zip'}", raw, algo=algo).command is None
    recorded["command"] = recorded.pop("command_line")
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(recorded))
    assert make_agent(f"sb3:{tmp_path / 'final_model.zip'}", raw, algo=algo).command is None
    raw.close()

    # One evaluation episode from the saved files reproduces the training run's last seeded
    # evaluation (same policy, same seed).
    summary = evaluate(
        settings, "model", episodes=1, seed=config.eval_seed, model=tmp_path / "final_model.zip"
    )
    logged = np.load(tmp_path / "eval" / "evaluations.npz")
    assert logged["timesteps"][-1] == model.num_timesteps
    assert summary.returns[0] == pytest.approx(float(logged["results"][-1, 0]), rel=1e-9, abs=1e-9)
    # The training log counts policy decisions, evaluate_policy control steps.
    assert logged["ep_lengths"][-1, 0] == math.ceil(summary.mean_length / config.action_repeat)
    assert np.isfinite(summary.mean_return)
