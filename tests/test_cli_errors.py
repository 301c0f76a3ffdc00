"""Every command line: bad input is one line on stderr and exit status 2, before any work starts.

"Before any work" is checked by replacing the work (the episode loop, the benchmark suites, the
training) with a function that fails the test if it is reached.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import pytest

from baselines import evaluate


def _unreachable(*args: Any, **kwargs: Any) -> Any:
    raise AssertionError("the work started before the input was checked")


def _one_line_error(capsys: pytest.CaptureFixture[str], prog: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"{prog}: error: ")
    return err


# ------------------------------------------------------------------------------------ uav-evaluate
def _unwritable(tmp_path: Path) -> Path:
    """A folder nobody can create files in, whoever runs the test: one below a regular file."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    return blocker / "out"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "--seed must be >= 0"),
        (["--duration", "inf"], "--duration must be a finite number of seconds > 0, got inf"),
        (["--duration", "0"], "--duration must be a finite number"),
        (["--settle-time", "nan"], "--settle-time must be a finite number of seconds >= 0, got nan"),
        (["--settle-time", "-5"], "--settle-time must be a finite number of seconds >= 0, got -5.0"),
        (["--episodes", "0"], "--episodes must be at least 1"),
        (["--env-kwargs", '{"render_mode": "human"}'], "--env-kwargs: render_mode ('human') is set"),
        (["--env-kwargs", "{wind: 0.3}"], "--env-kwargs is not valid JSON"),
        (["--env-kwargs", "[1]"], "--env-kwargs must be a JSON object"),
        (["--env-kwargs", '{"control_hz": "fast"}', "--duration", "2"], "control_hz must be a number"),
        (["--plot", "x.txt"], "--plot x.txt: unsupported file type '.txt'"),
        (["--plot", "x"], "--plot x: unsupported file type '(none)'"),
        (["--video", "x.gif"], "--video x.gif: unsupported file type '.gif'"),
        (["--env", "uav_envs/Nope-v0"], "unknown environment 'uav_envs/Nope-v0'"),
    ],
)  # fmt: skip
def test_evaluate_rejects_bad_options_before_the_first_episode(
    args: list[str], message: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(evaluate, "run_episode", _unreachable)
    assert evaluate.main([*args, "--no-progress"]) == 2
    assert message in _one_line_error(capsys, "uav-evaluate")


@pytest.mark.parametrize("option", ["--json", "--plot", "--video"])
def test_evaluate_tries_every_output_path_before_the_first_episode(
    option: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(evaluate, "run_episode", _unreachable)
    suffix = {"--json": ".json", "--plot": ".png", "--video": ".mp4"}[option]
    target = _unwritable(tmp_path) / f"result{suffix}"
    assert evaluate.main([option, str(target), "--no-progress"]) == 2
    assert f"{option} {target}: cannot write there" in _one_line_error(capsys, "uav-evaluate")


def test_evaluate_refuses_a_folder_as_an_output_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(evaluate, "run_episode", _unreachable)
    folder = tmp_path / "plot.png"
    folder.mkdir()
    assert evaluate.main(["--plot", str(folder), "--no-progress"]) == 2
    assert "is a folder" in _one_line_error(capsys, "uav-evaluate")


def test_trying_an_output_path_leaves_no_file_and_keeps_an_existing_one(tmp_path: Path) -> None:
    new = tmp_path / "sub" / "m.json"
    evaluate.check_output_path("--json", new)
    assert not new.exists() and new.parent.is_dir()
    old = tmp_path / "old.json"
    old.write_text("[1]")
    evaluate.check_output_path("--json", old)
    assert old.read_text() == "[1]"


def test_evaluate_says_which_agents_fly_what_for_an_env_without_one(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Without the agents of the navigate task (the message is built from the registry).
    for name in [n for n, s in evaluate.AGENTS.items() if s.task == "navigate"]:
        monkeypatch.delitem(evaluate.AGENTS, name)
    monkeypatch.setattr(evaluate, "run_episode", _unreachable)
    assert evaluate.main(["--env", "uav_envs/QuadNavigate-v0", "--no-progress"]) == 2
    err = _one_line_error(capsys, "uav-evaluate")
    assert "no registered agent flies uav_envs/QuadNavigate-v0, task 'navigate' on the quadrotor" in err
    tasks = {s.task for s in evaluate.AGENTS.values()}
    assert all(f"{t} (" in err for t in tasks)
    assert "pass --agent" not in err


def test_evaluate_names_the_agents_of_the_task_when_none_is_registered_for_the_id(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # An agent that flies the task and airframe, registered with another environment id.
    hover = [n for n, s in evaluate.AGENTS.items() if s.env_id == "uav_envs/QuadHover-v0"]
    assert hover
    for name in hover:
        spec = evaluate.AGENTS[name]
        monkeypatch.setitem(evaluate.AGENTS, name, type(spec)(**{**spec.__dict__, "env_id": "elsewhere"}))
    monkeypatch.setattr(evaluate, "run_episode", _unreachable)
    assert evaluate.main(["--env", "uav_envs/QuadHover-v0", "--no-progress"]) == 2
    err = _one_line_error(capsys, "uav-evaluate")
    assert "agents that fly its task 'hover' on the quadrotor" in err
    assert all(name in err for name in hover)


def test_evaluate_writes_no_file_unless_asked(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    rc = evaluate.main(
        ["--env", "uav_envs/QuadHover-v0", "--agent", "quadrotor-hover-oracle", "--episodes", "1",
         "--duration", "0.5", "--no-progress"]
    )  # fmt: skip
    assert rc == 0
    assert list(tmp_path.iterdir()) == []


def test_video_frames_are_streamed_not_kept(tmp_path: Path) -> None:
    mp4 = tmp_path / "v.mp4"
    report, logs, frames, _, fps = evaluate.evaluate(
        "uav_envs/QuadHover-v0", "quadrotor-hover-oracle", 2, duration=1.0, video_path=mp4
    )
    assert frames == []  # nothing held in memory
    cap = cv2.VideoCapture(str(mp4))
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    cap.release()
    assert n == 25  # the first episode only: 50 steps rendered every second step
    assert fps == 25.0
    assert len(logs) == 2 and json.dumps(evaluate._jsonable(report))


@pytest.mark.parametrize("stop_at", [20, 120])  # in the first episode, in the second (after the video's)
def test_a_run_that_fails_mid_video_keeps_the_earlier_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], stop_at: int
) -> None:
    mp4 = tmp_path / "keep.mp4"
    mp4.write_bytes(b"an earlier video")
    calls = {"n": 0}
    real = evaluate.run_agent_step

    def interrupted(*args: object, **kwargs: object) -> object:
        calls["n"] += 1
        if calls["n"] == stop_at:  # Ctrl-C
            raise KeyboardInterrupt
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(evaluate, "run_agent_step", interrupted)
    rc = evaluate.main(
        ["--env", "uav_envs/QuadHover-v0", "--agent", "quadrotor-hover-oracle", "--episodes", "2",
         "--duration", "2", "--video", str(mp4), "--no-progress"]
    )  # fmt: skip
    assert rc == 130 and calls["n"] == stop_at
    assert (
        capsys.readouterr()
        .err.strip()
        .endswith("uav-evaluate: interrupted; no output file was written or replaced")
    )
    assert mp4.read_bytes() == b"an earlier video"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.mp4"]  # no partial file left


def test_evaluate_refuses_an_algorithm_for_a_classical_agent(capsys: pytest.CaptureFixture[str]) -> None:
    # --algo names the algorithm of a saved SB3 model; with a classical agent it would be ignored.
    assert evaluate.main(["--env", "uav_envs/QuadHover-v0", "--algo", "dqn", "--no-progress"]) == 2
    assert "--algo dqn: only an sb3:PATH.zip agent takes an algorithm" in _one_line_error(
        capsys, "uav-evaluate"
    )


def test_a_plan_without_a_route_ends_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.baselines.test_navigate_low_solids import _store_room
    from uav_envs.maps.loader import save_floor_plan

    plan = save_floor_plan(_store_room(0.75), tmp_path / "store.yaml")  # a cabinet beside the goal
    kwargs = json.dumps({"floor_plan": str(plan)})
    rc = evaluate.main(
        ["--env", "uav_envs/QuadNavigate-v0", "--agent", "quadrotor-navigate-oracle", "--episodes", "1",
         "--env-kwargs", kwargs, "--no-progress"]
    )  # fmt: skip
    assert rc == 2
    assert "quadrotor-navigate-oracle found no route on this plan: the goal" in _one_line_error(
        capsys, "uav-evaluate"
    )


def test_evaluate_refuses_an_environment_of_another_suite(capsys: pytest.CaptureFixture[str]) -> None:
    assert evaluate.main(["--env", "CartPole-v1", "--no-progress"]) == 2
    assert "CartPole-v1 is not an environment of this suite" in _one_line_error(capsys, "uav-evaluate")


# --------------------------------------------------------------------------------------- uav-bench
def test_bench_tries_the_json_path_before_the_suites(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from bench import run

    monkeypatch.setattr(run, "collect", _unreachable)
    target = _unwritable(tmp_path) / "b.json"
    assert run.main(["--suite", "maps", "--json", str(target)]) == 2
    assert f"--json {target}: cannot write there" in _one_line_error(capsys, "uav-bench")
    assert run.main(["--repeats", "0"]) == 2
    assert "--repeats must be at least 1" in _one_line_error(capsys, "uav-bench")


# ---------------------------------------------------------------------------------- train.train
TRAIN = ["--env", "uav_envs/QuadHover-v0", "--algo", "ppo"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "--seed must be in [0, 2**32 - 1 - n_envs], got -1"),
        (["--threads", "0"], "--threads must be at least 1, got 0"),
        (["--eval-freq", "-1"], "--eval-freq must be at least 0, got -1"),
        (["--checkpoint-freq", "-5"], "--checkpoint-freq must be at least 0, got -5"),
        (["--eval-episodes", "0"], "--eval-episodes must be at least 1, got 0"),
        (["--timesteps", "0"], "--timesteps must be at least 1, got 0"),
        (["--hyperparams", "no_such_file.yaml"], "--hyperparams no_such_file.yaml: no such file"),
    ],
)
def test_train_rejects_bad_options_before_training(
    args: list[str], message: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("stable_baselines3")
    import train.train as tt

    monkeypatch.setattr(tt, "train", _unreachable)
    assert tt.main([*TRAIN, *args, "--out", "unused"]) == 2
    assert message in _one_line_error(capsys, "python -m train.train")


def test_train_tries_the_output_folder_before_training(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("stable_baselines3")
    import train.train as tt

    monkeypatch.setattr(tt, "train", _unreachable)
    out = _unwritable(tmp_path)
    assert tt.main([*TRAIN, "--out", str(out)]) == 2
    assert f"--out {out}: cannot write there" in _one_line_error(capsys, "python -m train.train")
    fine = tmp_path / "run"
    monkeypatch.setattr(tt, "train", lambda *a, **k: None)
    assert tt.main([*TRAIN, "--out", str(fine)]) == 0
    assert fine.is_dir() and list(fine.iterdir()) == []  # the probe leaves nothing behind


def test_train_rejects_a_malformed_hyperparameter_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("stable_baselines3")
    import train.train as tt

    monkeypatch.setattr(tt, "train", _unreachable)
    bad = tmp_path / "hp.yaml"
    bad.write_text("defaults: [unclosed\n")
    assert tt.main([*TRAIN, "--hyperparams", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert f"--hyperparams {bad}: cannot read it" in _one_line_error(capsys, "python -m train.train")


def test_train_without_the_extra_names_it_in_one_line() -> None:
    import subprocess
    import sys

    # stable_baselines3 made unimportable, as in an install without the train extra.
    code = (
        "import sys, runpy; sys.modules['stable_baselines3'] = None; "
        "sys.argv = ['train.train', '--env', 'uav_envs/QuadHover-v0', '--algo', 'ppo']; "
        "runpy.run_module('train.train', run_name='__main__')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "the 'train' extra" in lines[0] and "stable_baselines3 is not installed" in lines[0]


def test_train_help_describes_every_option(capsys: pytest.CaptureFixture[str]) -> None:
    import train.train as tt

    parser = tt.build_parser()
    for action in parser._actions:
        assert action.help, f"{action.option_strings} has no help text"


# ------------------------------------------------------------------------- train.evaluate_policy
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--policy", "zero", "--episodes", "0"], "--episodes must be at least 1, got 0"),
        (["--policy", "zero", "--seed", "-1"], "--seed must be >= 0"),
        (["--policy", "zero", "--env-kwargs", "{wind"], "--env-kwargs is not valid JSON"),
        (["--policy", "zero", "--env-kwargs", "[1]"], "--env-kwargs must be a JSON object"),
        (["--model", "no_such_model.zip"], "--model no_such_model.zip: no such file"),
        (["--policy", "random", "--model", "m.zip"], "--model goes with --policy model only"),
        ([], "give --model PATH or --policy random|zero"),
    ],
)
def test_evaluate_policy_rejects_bad_options_before_any_episode(
    args: list[str], message: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("stable_baselines3")
    import train.evaluate_policy as ep

    monkeypatch.setattr(ep, "evaluate", _unreachable)
    assert ep.main(["--env", "uav_envs/QuadHover-v0", *args]) == 2
    assert message in _one_line_error(capsys, "python -m train.evaluate_policy")


def test_evaluate_policy_tries_the_json_path_before_any_episode(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("stable_baselines3")
    import train.evaluate_policy as ep

    monkeypatch.setattr(ep, "evaluate", _unreachable)
    target = _unwritable(tmp_path) / "e.json"
    assert ep.main(["--env", "uav_envs/QuadHover-v0", "--policy", "zero", "--json", str(target)]) == 2
    assert f"--json {target}: cannot write there" in _one_line_error(
        capsys, "python -m train.evaluate_policy"
    )


# ------------------------------------------------------------------------------ train.plot_curve
def test_plot_curve_rejects_bad_input_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("stable_baselines3")
    from train.plot_curve import main

    prog = "python -m train.plot_curve"
    assert main(["--run", str(tmp_path / "none"), "--out", str(tmp_path / "c.png")]) == 2
    assert "no such folder" in _one_line_error(capsys, prog)
    assert main(["--run", str(tmp_path), "--out", str(tmp_path / "c.png"), "--window", "0"]) == 2
    assert "--window must be >= 1" in _one_line_error(capsys, prog)
    assert main(["--run", str(tmp_path), "--out", str(_unwritable(tmp_path) / "c.png")]) == 2
    assert "cannot write there" in _one_line_error(capsys, prog)
    assert (
        main(["--run", str(tmp_path), "--out", str(tmp_path / "c.png"), "--reference", "zero=nope.json"]) == 2
    )
    assert "no such file nope.json" in _one_line_error(capsys, prog)


def test_evaluate_without_an_agent_reports_bad_env_kwargs_in_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in [n for n, s in evaluate.AGENTS.items() if s.task == "navigate"]:
        monkeypatch.delitem(evaluate.AGENTS, name)
    args = ["--env", "uav_envs/QuadNavigate-v0", "--env-kwargs", '{"lazer": 1}', "--no-progress"]
    assert evaluate.main(args) == 2
    assert "unexpected keyword argument 'lazer'" in _one_line_error(capsys, "uav-evaluate")
