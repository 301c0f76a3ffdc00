"""Hyperparameter resolution: defaults, per-environment overrides, command-line overrides, errors."""

from __future__ import annotations

from typing import Any

import pytest

pytest.importorskip("stable_baselines3")

import torch

from train.config import (
    DEFAULT_HYPERPARAMS,
    algorithm_classes,
    build_algo_kwargs,
    load_hyperparams,
    resolve,
)

HP: dict[str, Any] = {
    "defaults": {
        "ppo": {
            "n_timesteps": 1000,
            "n_envs": 2,
            "normalize": True,
            "learning_rate": 3e-4,
            "n_steps": 64,
            "policy_kwargs": {"net_arch": [8], "activation_fn": "tanh"},
        },
        "sac": {"n_timesteps": 500, "n_envs": 1, "normalize": False, "batch_size": 32},
    },
    "Pendulum-v1": {"ppo": {"n_steps": 128, "gamma": 0.9, "env_kwargs": {"g": 9.81}}},
}


def test_environment_entry_overrides_defaults_key_by_key() -> None:
    config = resolve("Pendulum-v1", "ppo", HP)
    assert config.algo_kwargs == {
        "learning_rate": 3e-4,
        "n_steps": 128,
        "gamma": 0.9,
        "policy_kwargs": {"net_arch": [8], "activation_fn": "tanh"},
    }
    assert (config.n_timesteps, config.n_envs) == (1000, 2)
    assert config.env_kwargs == {"g": 9.81}
    assert config.normalize == {}


def test_command_line_overrides_win_and_none_is_ignored() -> None:
    config = resolve("Pendulum-v1", "ppo", HP, {"n_timesteps": 77, "n_envs": None})
    assert (config.n_timesteps, config.n_envs) == (77, 2)


def test_registered_id_without_entry_uses_defaults() -> None:
    config = resolve("MountainCarContinuous-v0", "sac", HP)
    assert config.algo_kwargs == {"batch_size": 32}
    assert config.normalize is None


def test_unknown_environment_is_named() -> None:
    with pytest.raises(ValueError, match="unknown environment id 'uav_envs/NoSuchTask-v0'"):
        resolve("uav_envs/NoSuchTask-v0", "ppo", HP)


def test_unknown_algorithm_is_named() -> None:
    with pytest.raises(ValueError, match="unknown algorithm 'dqn'"):
        resolve("Pendulum-v1", "dqn", HP)


def test_algorithm_without_defaults_is_an_error() -> None:
    with pytest.raises(ValueError, match="no defaults for algorithm 'td3'"):
        resolve("Pendulum-v1", "td3", HP)


def test_unknown_setting_is_named() -> None:
    bad = {"defaults": {"ppo": {**HP["defaults"]["ppo"], "n_step": 10}}}
    with pytest.raises(ValueError, match=r"unknown settings \['n_step'\]"):
        resolve("Pendulum-v1", "ppo", bad)


def test_settings_of_another_algorithm_are_rejected() -> None:
    bad = {"defaults": {"sac": {**HP["defaults"]["sac"], "n_epochs": 5}}}  # a PPO argument
    with pytest.raises(ValueError, match="n_epochs"):
        resolve("Pendulum-v1", "sac", bad)


def test_linear_schedule_and_activation_are_built() -> None:
    kwargs = build_algo_kwargs({"learning_rate": "lin_1e-3", "policy_kwargs": {"activation_fn": "relu"}})
    schedule = kwargs["learning_rate"]
    assert schedule(1.0) == pytest.approx(1e-3)
    assert schedule(0.25) == pytest.approx(2.5e-4)
    assert kwargs["policy_kwargs"]["activation_fn"] is torch.nn.ReLU
    with pytest.raises(ValueError, match="activation_fn: unknown 'swish'"):
        build_algo_kwargs({"policy_kwargs": {"activation_fn": "swish"}})
    with pytest.raises(ValueError, match="learning_rate"):
        build_algo_kwargs({"learning_rate": "cosine_1e-3"})


def test_packaged_file_resolves_for_every_entry() -> None:
    """Every (environment, algorithm) pair in the shipped file names a registered id and valid settings."""
    import gymnasium

    hp = load_hyperparams(DEFAULT_HYPERPARAMS)
    assert set(hp["defaults"]) == set(algorithm_classes())
    have_uav = any(k.startswith("uav_envs/") for k in gymnasium.registry)
    ids = [
        env_id for env_id in hp if env_id != "defaults" and (have_uav or not env_id.startswith("uav_envs/"))
    ]
    assert [env_id for env_id in ids if env_id not in gymnasium.registry] == []
    for env_id in ids:
        for algo in hp[env_id]:
            config = resolve(env_id, algo, hp)
            assert config.n_timesteps > 0 and config.n_envs > 0
            build_algo_kwargs(config.algo_kwargs)


@pytest.mark.parametrize("key", ["action_repeat", "frame_stack", "eval_freq", "n_timesteps"])
def test_an_integer_setting_with_a_fraction_is_refused_not_cut(key: str) -> None:
    with pytest.raises(ValueError, match=rf"Pendulum-v1/ppo: {key} must be a whole number, got 1\.5"):
        resolve("Pendulum-v1", "ppo", HP, {key: 1.5})
    assert getattr(resolve("Pendulum-v1", "ppo", HP, {key: 2.0}), key) == 2  # 2.0 is a whole number


def test_run_settings_from_a_file_refuse_a_fractional_repeat() -> None:
    from train.envs import EnvSettings

    with pytest.raises(ValueError, match=r"action_repeat must be a whole number, got 1\.5"):
        EnvSettings.from_mapping({"env_id": "uav_envs/QuadHover-v0", "action_repeat": 1.5})
