"""Training through a command wrapper (``command`` setting, ``--command``), replayed by ``sb3:``.

A 64-decision PPO is trained by ``python -m train.train`` (its ``main``) on ``QuadHover-v0``
through :class:`~baselines.wrappers.EstimatedVelocityCommand` closed on the corner estimator, with
a key filter, the goal's change and an action repeat of 2. The run folder is loaded as
``uav-evaluate``'s ``sb3:`` agent on the raw environment; beside it the training stack (the
wrappers built from ``config.yaml``) is stepped with the loaded model's ``predict`` on the
observations normalised by the saved statistics. The two flights must stay identical.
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
from baselines.agents import make_agent, run_agent_step
from baselines.wrappers import EstimatedVelocityCommand
from train.config import DEFAULT_HYPERPARAMS, check_command, load_hyperparams, resolve
from train.envs import EnvSettings, load_vecnormalize
from train.train import main

ENV = "uav_envs/QuadHover-v0"
REPEAT = 2


def _hyperparams(tmp: Path, command: Any = None) -> Path:
    """The packaged file with a tiny QuadHover PPO entry (64 decisions, 60-step episodes)."""
    hp = load_hyperparams(DEFAULT_HYPERPARAMS)
    entry = {
        "n_timesteps": 64,
        "n_envs": 1,
        "n_steps": 32,
        "batch_size": 16,
        "n_epochs": 1,
        "obs_keys": ["goal", "imu"],
        "delta_keys": ["goal"],
        "action_repeat": REPEAT,
        "env_kwargs": {"max_episode_steps": 60},
        "eval_freq": 0,
        "checkpoint_freq": 0,
    }
    if command is not None:
        entry["command"] = command
    hp[ENV] = {"ppo": entry}
    path = tmp / "hp.yaml"
    path.write_text(yaml.safe_dump(hp))
    return path


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("command_train")
    code = main(
        ["--env", ENV, "--algo", "ppo", "--hyperparams", str(_hyperparams(tmp)), "--out", str(tmp / "run"),
         "--command", "EstimatedVelocityCommand", "--command-kwargs", '{"state": "corner", "max_speed": 0.5}',
         "--no-progress", "-v", "0"]
    )  # fmt: skip
    assert code == 0
    return tmp / "run"


def test_config_names_the_wrapper(run: Path) -> None:
    recorded = yaml.safe_load((run / "config.yaml").read_text())
    assert recorded["command"] == {
        "wrapper": "EstimatedVelocityCommand",
        "kwargs": {"state": "corner", "max_speed": 0.5},
    }
    assert "--command EstimatedVelocityCommand" in recorded["command_line"]


def test_sb3_agent_flies_as_the_training_stack(run: Path) -> None:
    from stable_baselines3 import PPO

    recorded = yaml.safe_load((run / "config.yaml").read_text())
    settings = EnvSettings.from_mapping(recorded)
    raw = gymnasium.make(ENV, **settings.env_kwargs)
    agent = make_agent(f"sb3:{run / 'final_model.zip'}", raw, algo="ppo")
    assert isinstance(agent.command, EstimatedVelocityCommand)  # type: ignore[attr-defined]
    assert agent.command.state_source == "corner"  # type: ignore[attr-defined]

    stack = settings.make()
    model = PPO.load(run / "final_model.zip", device="cpu")
    stats = load_vecnormalize(run / "final_model_vecnormalize.pkl", stack.observation_space)
    obs, info = raw.reset(seed=11)
    agent.reset(seed=11)
    s_obs, _ = stack.reset(seed=11)
    commands = []
    for _ in range(20):
        command, _ = model.predict(stats.normalize_obs(s_obs), deterministic=True)
        commands.append(command)
        s_obs, _, s_term, s_trunc, s_info = stack.step(command)
        for _ in range(REPEAT):
            obs, _, term, trunc, info = raw.step(run_agent_step(agent, obs, info))
            if term or trunc:
                break
        assert np.array_equal(agent._action, np.asarray(command, np.float64))  # type: ignore[attr-defined]
        assert np.array_equal(info["state"]["position"], s_info["state"]["position"])
        assert (term, trunc) == (s_term, s_trunc)
        if term or trunc:
            break
    assert np.ptp(np.array(commands), axis=0).max() > 0.0  # the policy does act
    raw.close()
    stack.close()


def test_bad_wrapper_names_are_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["--env", ENV, "--algo", "ppo", "--out", str(tmp_path / "r")]
    assert main([*argv, "--hyperparams", str(_hyperparams(tmp_path)), "--command", "StickCommand"]) == 2
    err = capsys.readouterr().err
    assert "unknown command wrapper 'StickCommand'" in err and "EstimatedVelocityCommand" in err
    bad_file = _hyperparams(tmp_path, {"wrapper": "Bogus"})
    assert main([*argv, "--hyperparams", str(bad_file)]) == 2
    assert "unknown command wrapper 'Bogus'" in capsys.readouterr().err
    hp = str(_hyperparams(tmp_path))
    assert main([*argv, "--hyperparams", hp, "--command", "OracleVelocityCommand",
                 "--command-kwargs", '{"max_speed": -1}']) == 2  # fmt: skip
    assert "max_speed" in capsys.readouterr().err
    assert main([*argv, "--hyperparams", hp, "--command-kwargs", "{}"]) == 2
    assert "--command-kwargs needs a command wrapper" in capsys.readouterr().err
    assert not (tmp_path / "r" / "config.yaml").exists()


def test_command_settings_forms() -> None:
    assert check_command(None) is None
    assert check_command("OracleVelocityCommand") == {"wrapper": "OracleVelocityCommand", "kwargs": {}}
    with pytest.raises(ValueError, match="wrapper: NAME"):
        check_command({"wrapper": "OracleVelocityCommand", "kwarg": {}})
    with pytest.raises(ValueError, match="kwargs must be a mapping"):
        check_command({"wrapper": "OracleVelocityCommand", "kwargs": [1]})
    hp = {"defaults": {"ppo": {"n_timesteps": 1, "n_envs": 1, "command": {"wrapper": "Nope"}}}}
    with pytest.raises(ValueError, match="QuadHover-v0/ppo: command: unknown command wrapper 'Nope'"):
        resolve(ENV, "ppo", hp)
