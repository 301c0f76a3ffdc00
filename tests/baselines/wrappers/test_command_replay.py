"""A policy trained through a command wrapper, replayed by the ``sb3:`` agent on the raw environment.

A tiny PPO is trained for 64 steps (seed 0) on ``QuadHover-v0`` through
:class:`~baselines.wrappers.OracleVelocityCommand` and a key filter, and saved with a
``config.yaml`` naming the wrapper. The agent loaded by name (``sb3:PATH``, as ``uav-evaluate``
does) flies the raw environment; beside it the training stack is stepped with ``model.predict``.
Each step the agent's command must equal the model's on the training stack's observation, its
sticks the wrapper's, and the two flights must stay identical.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import AgentError, make_agent, run_agent_step
from baselines.agents.sb3 import command_wrapper
from baselines.wrappers import OracleVelocityCommand

ENV = "uav_envs/QuadHover-v0"
KWARGS: dict[str, Any] = {"laser": None, "max_episode_steps": 60}
COMMAND = {"wrapper": "OracleVelocityCommand", "kwargs": {"frame": "heading", "max_speed": 0.5}}
KEYS = ["goal", "imu"]


def _training_stack() -> gymnasium.Env[Any, Any]:
    from gymnasium.wrappers import FilterObservation

    return FilterObservation(OracleVelocityCommand(gymnasium.make(ENV, **KWARGS), **COMMAND["kwargs"]), KEYS)


@pytest.fixture(scope="module")
def model_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from stable_baselines3 import PPO

    folder = tmp_path_factory.mktemp("command_run")
    env = _training_stack()
    model = PPO("MultiInputPolicy", env, n_steps=32, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    model.save(folder / "model.zip")
    env.close()
    config = {"env_id": ENV, "env_kwargs": KWARGS, "obs_keys": KEYS, "command": COMMAND}
    (folder / "config.yaml").write_text(yaml.safe_dump(config))
    return folder / "model.zip"


def test_replay_gives_the_models_commands_and_the_wrappers_sticks(model_file: Path) -> None:
    raw = gymnasium.make(ENV, **KWARGS)
    agent = make_agent(f"sb3:{model_file}", raw)
    assert agent.measures == "oracle"  # the command wrapper flies on info["state"]
    train = _training_stack()
    model = agent.model  # type: ignore[attr-defined]
    wrapper = train.env
    assert isinstance(wrapper, OracleVelocityCommand)
    obs, info = raw.reset(seed=7)
    t_obs, _ = train.reset(seed=7)
    agent.reset(seed=7)
    commands = []
    for _ in range(40):
        sticks = run_agent_step(agent, obs, info)
        expected, _ = model.predict(t_obs, deterministic=True)
        assert np.array_equal(agent._action, np.asarray(expected, np.float64))  # type: ignore[attr-defined]
        commands.append(expected)
        t_obs, _, t_term, t_trunc, t_info = train.step(expected)
        assert np.array_equal(sticks, wrapper.last_sticks.astype(np.float32))
        obs, _, term, trunc, info = raw.step(sticks)
        assert np.array_equal(info["state"]["position"], t_info["state"]["position"])
        assert (term, trunc) == (t_term, t_trunc)
        if term or trunc:
            break
    # The policy does act: its commands are not all the same.
    assert np.ptp(np.array(commands), axis=0).max() > 0.0
    raw.close()
    train.close()


def test_command_settings_are_checked() -> None:
    env = gymnasium.make(ENV, laser=None)
    assert command_wrapper(env, None) is None
    with pytest.raises(AgentError, match="unknown command wrapper"):
        command_wrapper(env, {"wrapper": "Sticks"})
    with pytest.raises(AgentError, match="wrapper: NAME"):
        command_wrapper(env, {"kwargs": {}})
    with pytest.raises(AgentError, match="cannot build"):
        command_wrapper(env, {"wrapper": "OracleVelocityCommand", "kwargs": {"max_speed": -1}})
    env.close()
