"""Training copies on several floor plans (``plans``) and settings given on the command line (``--set``)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")

import uav_envs  # noqa: F401
from train.config import resolve
from train.envs import make_vec_env
from train.train import main

ENV = "uav_envs/QuadHover-v0"


def test_each_copy_flies_its_plan() -> None:
    config = resolve(
        ENV, "ppo", overrides={"n_envs": 3, "plans": ["corner", "lab_room"], "env_kwargs": {"laser": None}}
    )
    assert [s.env_kwargs["floor_plan"] for s in config.copy_settings()] == ["corner", "lab_room", "corner"]
    assert config.eval_settings().env_kwargs == {"laser": None, "floor_plan": "corner"}
    venv = make_vec_env(config.env_settings(), 3, seed=0, copies=config.copy_settings())
    try:
        assert [p.name for p in venv.get_attr("plan")] == ["corner", "lab_room", "corner"]
    finally:
        venv.close()
    with pytest.raises(ValueError, match="plans must be a non-empty list"):
        resolve(ENV, "ppo", overrides={"plans": []})


def test_set_reaches_the_run_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    settings = '{"n_steps": 32, "batch_size": 16, "n_epochs": 1, "n_envs": 4, "plans": ["lab_room"]}'
    argv = ["--env", ENV, "--algo", "ppo", "--out", str(tmp_path / "run"), "--timesteps", "32",
            "--n-envs", "1", "--eval-freq", "0", "--checkpoint-freq", "0", "--no-progress", "-v", "0",
            "--env-kwargs", '{"laser": null, "max_episode_steps": 50}', "--set", settings]  # fmt: skip
    assert main(argv) == 0
    recorded = yaml.safe_load((tmp_path / "run" / "config.yaml").read_text())
    # --set applies first, the options after it (--n-envs 1 wins over its n_envs 4).
    assert recorded["plans"] == ["lab_room"] and recorded["n_envs"] == 1
    assert recorded["algo_kwargs"]["n_steps"] == 32
    assert recorded["env_kwargs"] == {"laser": None, "max_episode_steps": 50}
    assert main([*argv[:-2], "--set", '{"n_stepz": 3}']) == 2
    assert "unknown settings ['n_stepz']" in capsys.readouterr().err
