"""The seeded evaluation callback and the progress bar, on a short Pendulum run."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from train.callbacks import SeededEvalCallback, TqdmCallback


def _model() -> PPO:
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), gamma=0.9)
    return PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")


def _hand_return(model: PPO, seed: int) -> float:
    """One deterministic episode with a plain loop and the training statistics."""
    env = gym.make("Pendulum-v1")
    stats = model.get_vec_normalize_env()
    assert stats is not None
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        action, _ = model.predict(stats.normalize_obs(obs), deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action)
        total, done = total + float(reward), terminated or truncated
    return total


def test_seeded_evaluations_are_logged_and_reproducible(tmp_path: Path) -> None:
    model = _model()
    callback = SeededEvalCallback(gym.make("Pendulum-v1"), [5, 6], eval_freq=64, log_dir=tmp_path)
    model.learn(128, callback=callback)
    data = np.load(tmp_path / "evaluations.npz")
    np.testing.assert_array_equal(data["timesteps"], [0, 64, 128])
    assert data["results"].shape == (3, 2)
    np.testing.assert_array_equal(data["ep_lengths"], np.full((3, 2), 200))
    assert "successes" not in data  # Pendulum reports no success
    # The last evaluation ran the final policy: a plain loop gives the same returns.
    assert data["results"][-1] == pytest.approx([_hand_return(model, 5), _hand_return(model, 6)], rel=1e-9)
    assert (tmp_path / "best_model.zip").is_file()
    assert (tmp_path / "best_model_vecnormalize.pkl").is_file()
    assert callback.best_mean_reward == pytest.approx(data["results"].mean(axis=1).max())


def test_seeded_evaluation_rejects_bad_arguments() -> None:
    env = gym.make("Pendulum-v1")
    with pytest.raises(ValueError, match="seeds"):
        SeededEvalCallback(env, [], eval_freq=10)
    with pytest.raises(ValueError, match="eval_freq"):
        SeededEvalCallback(env, [1], eval_freq=0)


def test_progress_bar_counts_every_step(capsys: pytest.CaptureFixture[str]) -> None:
    model = _model()
    callback = TqdmCallback(128)
    model.learn(128, callback=callback)
    assert callback.bar is None  # closed at the end
    assert callback._last == model.num_timesteps == 128
    assert "128/128" in capsys.readouterr().err
