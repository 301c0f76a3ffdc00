"""Bad settings of ``train.train`` and ``train.evaluate_policy``: one line, exit status 2, checked early.

A failed training run must leave the files of a previous run in its output folder as they were
(``config.yaml`` is what the ``sb3:`` agent rebuilds the saved model's wrappers from); settings an
environment refuses are found in this process before any worker process starts; the evaluation
refuses a model file, an algorithm, environment keywords or a run configuration it cannot use
before any episode runs.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import train.evaluate_policy as ep
import train.train as tt
import uav_envs  # noqa: F401  (registers the ids)
from train.config import resolve
from train.envs import EnvSettings, make_vec_env, open_monitor_log

ENV = "uav_envs/QuadHover-v0"
TRAIN = ["--env", ENV, "--algo", "ppo", "--no-progress", "-v", "0"]


def _unreachable(*args: Any, **kwargs: Any) -> Any:
    raise AssertionError("the work started before the input was checked")


def _one_line_error(capsys: pytest.CaptureFixture[str], prog: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"{prog}: error: "), err
    return err


def _previous_run(folder: Path) -> dict[str, bytes]:
    """A folder holding a previous run's files; returns their contents by name."""
    folder.mkdir()
    files = {
        "config.yaml": b"env_id: uav_envs/QuadHover-v0\nobs_keys: [goal, imu]\nframe_stack: 2\n",
        "final_model.zip": b"the previous model",
        "train.monitor.csv": b'#{"t_start": 0.0, "env_id": "None"}\nr,l,t\n1.0,10,0.5\n',
    }
    for name, data in files.items():
        (folder / name).write_bytes(data)
    return files


def _contents(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


# ---------------------------------------------------------------------------------- train.train
@pytest.mark.parametrize(
    ("settings", "named"),
    [
        (["--env-kwargs", '{"wind": -1}'], "wind must be a gust intensity"),  # refused by the check
        (["--set", '{"learning_rate": -1}'], "learning_rate must be a positive number"),
        (["--set", '{"batch_size": 0}'], "PPO refused its settings"),  # refused by PPO inside train()
    ],
)
def test_a_failed_run_leaves_the_previous_run_as_it_was(
    settings: list[str], named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    before = _previous_run(out)
    argv = [*TRAIN, "--out", str(out), "--n-envs", "1", "--eval-freq", "0", "--checkpoint-freq", "0"]
    assert tt.main([*argv, *settings]) == 2
    assert named in _one_line_error(capsys, "python -m train.train")
    assert _contents(out) == before  # byte-identical, nothing added


def test_the_model_is_built_before_anything_is_written(tmp_path: Path) -> None:
    """``train`` itself: the algorithm's refusal is a ``TrainInputError`` and ``out`` stays absent."""
    config = resolve(ENV, "ppo", overrides={"n_envs": 1, "batch_size": 0, "eval_freq": 0})
    with pytest.raises(tt.TrainInputError, match=r"uav_envs/QuadHover-v0/ppo: PPO refused .*batch_size"):
        tt.train(config, tmp_path / "run", progress=False)
    assert not (tmp_path / "run").exists()


WIND = "env_kwargs {'wind': -1}: wind must be a gust intensity in [0, 20] m/s (0 for none), got -1"
LAZER = "env_kwargs {'lazer': 1}: HoverEnv() got an unexpected keyword argument 'lazer'"


@pytest.mark.parametrize(
    ("settings", "named"),
    [
        (["--env-kwargs", '{"wind": -1}'], WIND),
        (["--env-kwargs", '{"lazer": 1}'], LAZER),
        (["--set", '{"obs_keys": ["nope"]}'], "obs_keys ['nope'] not in the observation keys"),
        (["--set", '{"learning_rate": -1}'], "ppo: learning_rate must be a positive number"),
        (["--set", '{"learning_rate": NaN}'], "ppo: learning_rate must be a finite number, got nan"),
        (
            ["--set", '{"policy_kwargs": {"log_std_init": Infinity}}'],
            "ppo: policy_kwargs.log_std_init must be a finite number, got inf",
        ),
        (["--set", '{"gamma": 1.5}'], "ppo: gamma must be a number in [0, 1], got 1.5"),
        (["--set", '{"clip_range": "lin_x"}'], "clip_range: expected a number or 'lin_<value>', got 'lin_x'"),
    ],
)
def test_bad_settings_are_found_before_any_worker_starts(
    settings: list[str],
    named: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    # Two copies would run in worker processes; the check happens here, before train() is called.
    monkeypatch.setattr(tt, "train", _unreachable)
    assert tt.main([*TRAIN, "--n-envs", "2", "--out", str(tmp_path / "run"), *settings]) == 2
    assert named in _one_line_error(capsys, "python -m train.train")
    assert not (tmp_path / "run").exists() or not any((tmp_path / "run").iterdir())


def test_every_plan_is_built_before_training(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The second copy's plan is refused although the first copy (and the evaluations) build."""
    monkeypatch.setattr(tt, "train", _unreachable)
    missing = tmp_path / "no_such_plan.yaml"
    plans = f'{{"plans": ["corner", "{missing}"]}}'
    assert tt.main([*TRAIN, "--n-envs", "2", "--out", str(tmp_path / "run"), "--set", plans]) == 2
    err = _one_line_error(capsys, "python -m train.train")
    assert f"'floor_plan': '{missing}'}}: {missing}: floor plan file not found" in err


def test_the_episode_log_opened_late_is_the_one_vecmonitor_writes(tmp_path: Path) -> None:
    """``make_vec_env(monitor_path=None)`` then ``open_monitor_log`` gives VecMonitor's own file."""
    settings = EnvSettings("Pendulum-v1")
    ours = make_vec_env(settings, 1, seed=3, monitor_path=None, normalize={})
    open_monitor_log(ours, tmp_path / "late")
    theirs = make_vec_env(settings, 1, seed=3, monitor_path=tmp_path / "early", normalize={})
    for venv in (ours, theirs):
        venv.reset()
        for _ in range(400):  # two Pendulum episodes
            venv.step(np.zeros((1, 1), np.float32))
        venv.close()
    late = (tmp_path / "late.monitor.csv").read_text().splitlines()
    early = (tmp_path / "early.monitor.csv").read_text().splitlines()
    assert late[0].split('"env_id"')[1] == early[0].split('"env_id"')[1]  # the header but t_start
    assert [row.rsplit(",", 1)[0] for row in late[1:]] == [row.rsplit(",", 1)[0] for row in early[1:]]
    assert len(late) == 4  # the header lines and two episodes
    with pytest.raises(ValueError, match="already writes"):
        open_monitor_log(theirs, tmp_path / "again")


# ------------------------------------------------------------------------- train.evaluate_policy
def _fill(text: str, files: dict[str, Path]) -> str:
    """``text`` with ``{name}`` replaced by the path of file ``name`` (other braces kept)."""
    for name, path in files.items():
        text = text.replace(f"{{{name}}}", str(path))
    return text


def _files(tmp_path: Path) -> dict[str, Path]:
    garbage = tmp_path / "garbage.zip"
    garbage.write_text("garbage\n")
    other = tmp_path / "other.zip"  # a zip file, but no saved model
    with zipfile.ZipFile(other, "w") as archive:
        archive.writestr("notes.txt", "hello")
    run_config = tmp_path / "elsewhere" / "config.yaml"  # not beside the models
    run_config.parent.mkdir()
    run_config.write_text("env_id: uav_envs/QuadHover-v0\nobs_keys: [goal, imu\nframe_stack: 2\n")
    return {"garbage": garbage, "other": other, "run_config": run_config}


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--model", "{garbage}"], "--model {garbage}: not a zip file"),
        (["--policy", "model"], "--policy model needs --model PATH"),
        (["--model", "{garbage}", "--algo", "dqn"], "--algo 'dqn': unknown algorithm; choose one of ppo"),
        (["--policy", "zero", "--algo", "ppo"], "--algo goes with --policy model only"),
        (
            ["--policy", "zero", "--run-config", "{run_config}"],
            "{run_config}: cannot read the run's settings (expected ',' or ']', but got ':' at line 3, "
            "column 12)",
        ),
    ],
)
def test_evaluate_policy_refuses_bad_input_before_anything_is_loaded(
    args: list[str],
    named: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    files = _files(tmp_path)
    monkeypatch.setattr(ep, "evaluate", _unreachable)
    assert ep.main(["--env", ENV, "--episodes", "1", *(_fill(a, files) for a in args)]) == 2
    assert _fill(named, files) in _one_line_error(capsys, "python -m train.evaluate_policy")


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--policy", "zero", "--env-kwargs", '{"wind": -1}'], f"uav_envs/QuadHover-v0: {WIND}"),
        (["--policy", "random", "--env-kwargs", '{"lazer": 1}'], LAZER),
        (["--model", "{other}", "--env-kwargs", '{"wind": -1}'], WIND),
        (["--model", "{other}"], "{other}: cannot tell the algorithm"),
        (["--model", "{other}", "--algo", "ppo"], "cannot load {other} as a ppo model"),
    ],
)
def test_evaluate_policy_refuses_what_does_not_build_before_any_episode(
    args: list[str],
    named: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    import baselines.evaluate

    files = _files(tmp_path)
    monkeypatch.setattr(ep, "run_episodes", _unreachable)  # the baselines' loop
    monkeypatch.setattr(baselines.evaluate, "run_episode", _unreachable)  # the model's loop
    assert ep.main(["--env", ENV, "--episodes", "1", *(_fill(a, files) for a in args)]) == 2
    assert _fill(named, files) in _one_line_error(capsys, "python -m train.evaluate_policy")


def test_evaluate_raises_the_input_error_for_the_library_too() -> None:
    settings = EnvSettings(ENV, {"wind": -1})
    with pytest.raises(ep.EvaluationInputError, match="wind must be a gust intensity"):
        ep.evaluate(settings, "zero", episodes=1, seed=0)
