"""The Ray path (train/distributed.py) on a local 2-CPU Ray instance, against the in-process code.

Each fan-out is checked against the sequential computation it distributes: the evaluation episodes
against ``uav-evaluate``'s own loop on the same seeds, a training run against the same
``train.train.train`` call made here, the sweep's best trial against its own evaluation file.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("ray")
pytest.importorskip("ray.tune")
pytest.importorskip("stable_baselines3")

import ray
import torch

from baselines.evaluate import _jsonable, evaluate
from train import distributed as dist
from train.config import build_algo_kwargs, resolve
from train.train import train

# One local Ray instance for the module: under ``pytest -n`` every test here runs on the same
# worker (``--dist loadgroup`` in pyproject.toml), so the instance and its warm worker processes
# are started once, not once per pytest worker.
pytestmark = pytest.mark.xdist_group("ray")

HOVER = "uav_envs/QuadHover-v0"
AGENT = "quadrotor-hover-oracle"
# One PPO update of 64 decisions (5 control steps each), episodes cut to 2 s, one evaluation at the end.
TINY = {
    "n_timesteps": 64,
    "n_envs": 1,
    "n_steps": 64,
    "batch_size": 32,
    "n_epochs": 1,
    "eval_freq": 64,
    "n_eval_episodes": 1,
    "checkpoint_freq": 0,
    "env_kwargs": {"max_episode_steps": 100},
}


@pytest.fixture(scope="module")
def local_ray() -> Iterator[dict[str, object]]:
    if ray.is_initialized():  # another module's instance: start ours with 2 CPUs
        ray.shutdown()
    # Ray starts its workers at niceness 15; beside the other pytest worker and its subprocesses
    # they would wait for a free core, so this module's instance runs them at the suite's priority.
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("RAY_worker_niceness", "0")
        where = dist.connect(num_cpus=2)
    yield where
    ray.shutdown()


def _as_json(episodes: list[dict[str, object]]) -> str:
    """Exact comparison that also holds for NaN metrics."""
    return json.dumps(_jsonable(episodes), sort_keys=True)


def test_fanned_out_evaluation_equals_uav_evaluate(local_ray: dict[str, object]) -> None:
    assert local_ray["cpus"] == 2.0
    seeds = [3, 4]
    report, *_ = evaluate(HOVER, AGENT, episodes=2, seed=3, duration=1.0)
    results = dist.evaluate_many(HOVER, AGENT, seeds, duration=1.0)
    assert [(r.floor_plan, r.seed) for r in results] == [(None, 3), (None, 4)]
    assert [r.metrics["seed"] for r in results] == seeds
    assert _as_json([r.metrics for r in results]) == _as_json(report["episodes"])
    # The two seeds flew different episodes (the comparison is not between constants).
    assert results[0].metrics["return"] != results[1].metrics["return"]


def test_plans_are_passed_as_floor_plan(local_ray: dict[str, object]) -> None:
    results = dist.evaluate_many(HOVER, AGENT, [0], plans=["corner", "lab_room"], duration=0.5)
    assert [r.floor_plan for r in results] == ["corner", "lab_room"]
    report, *_ = evaluate(
        HOVER, AGENT, episodes=1, seed=0, duration=0.5, env_kwargs={"floor_plan": "lab_room"}
    )
    assert _as_json([results[1].metrics]) == _as_json(report["episodes"])


def test_fanned_out_training_equals_in_process_training(local_ray: dict[str, object], tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    config = resolve(HOVER, "ppo", overrides=TINY)
    here = train(config, tmp_path / "here", seed=5, progress=False, torch_threads=1)
    (run,) = dist.train_many(HOVER, "ppo", [5], TINY, tmp_path / "ray")
    assert run.out == str((tmp_path / "ray" / "s5").resolve())
    assert run.timesteps == here.num_timesteps >= 64
    assert run.last_eval_return == dist.last_eval_return(tmp_path / "here")
    assert run.last_eval_return is not None and run.wall_s > 0.0
    remote = PPO.load(Path(run.out) / "final_model.zip", device="cpu").policy.state_dict()
    local = here.policy.state_dict()
    assert remote.keys() == local.keys()
    for key in local:
        assert torch.equal(remote[key], local[key]), key
    # Training moved the parameters (the equality is not between two untrained networks).
    kwargs = build_algo_kwargs(config.algo_kwargs)
    fresh = PPO("MultiInputPolicy", here.get_env(), seed=5, device="cpu", **kwargs).policy.state_dict()
    assert not all(torch.equal(fresh[k], local[k]) for k in local)
    # The saved policy, fanned out as an sb3: agent, scores as uav-evaluate scores it.
    agent = f"sb3:{run.out}/final_model.zip"
    (episode,) = dist.evaluate_many(HOVER, agent, [7], duration=0.5)
    report, *_ = evaluate(HOVER, agent, episodes=1, seed=7, duration=0.5)
    assert _as_json([episode.metrics]) == _as_json(report["episodes"])


def test_two_trial_sweep_returns_a_best_config_from_the_space(
    local_ray: dict[str, object], tmp_path: Path
) -> None:
    space = {"learning_rate": {"loguniform": [1.0e-4, 1.0e-3]}, "gamma": [0.98, 0.99]}
    lines: list[dict[str, object]] = []
    sweep = dist.tune_sweep(HOVER, "ppo", space, 2, TINY, tmp_path, seed=0, on_trial=lines.append)
    assert len(sweep.trials) == len(lines) == 2
    assert dist.in_space(sweep.best_config, space)
    returns = [t[dist.METRIC] for t in sweep.trials]
    assert sweep.best_return == max(returns)
    # The best return is the one its run wrote, and the run lies under the output folder.
    assert sweep.best_return == dist.last_eval_return(sweep.best_dir)
    assert Path(sweep.best_dir).resolve().is_relative_to(tmp_path.resolve() / "tune")


def test_bad_input_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cases = [
        ["train", "--env", HOVER, "--algo", "ppo", "--seeds", "-1"],
        ["train", "--env", HOVER, "--algo", "nope"],
        ["train", "--env", HOVER, "--algo", "ppo", "--set", "{bad"],
        ["tune", "--env", HOVER, "--algo", "ppo", "--space", '{"gamma": []}'],
        ["tune", "--env", HOVER, "--algo", "ppo", "--samples", "0"],
        ["evaluate", "--env", HOVER, "--agent", "no-such-agent"],
        ["evaluate", "--env", HOVER, "--agent", AGENT, "--seeds", "1", "1"],
        ["evaluate", "--env", HOVER, "--agent", AGENT, "--json", str(tmp_path)],
    ]
    for argv in cases:
        assert dist.main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert err.startswith("python -m train.distributed: error:") and "\n" not in err, (argv, err)


def test_missing_ray_extra_names_the_install_command(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "ray.tune", None)  # importing it now raises ImportError
    assert dist.main(["evaluate", "--env", HOVER, "--agent", AGENT]) == 2
    err = capsys.readouterr().err.strip()
    assert 'pip install -e ".[ray]"' in err and "ray.tune" in err and "\n" not in err


def test_command_line_evaluate_writes_json(local_ray: dict[str, object], tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    argv = [
        "evaluate",
        "--env",
        HOVER,
        "--agent",
        AGENT,
        "--seeds",
        "3",
        "--duration",
        "1",
        "--json",
        str(out),
    ]
    assert dist.main([*argv, "--no-progress"]) == 0
    document = json.loads(out.read_text())
    report, *_ = evaluate(HOVER, AGENT, episodes=1, seed=3, duration=1.0)
    assert document["episodes"][0].pop("floor_plan") is None
    assert _as_json(document["episodes"]) == _as_json(json.loads(json.dumps(_jsonable(report["episodes"]))))
    assert document["summary"]["None"]["n_episodes"] == 1.0


def test_experiment_grid_on_ray_equals_in_process(local_ray: dict[str, object], tmp_path: Path) -> None:
    """``python -m train.experiments run --ray``: the grid's run as a Ray task, bit for bit the same."""
    import yaml
    from stable_baselines3 import PPO

    from train.config import DEFAULT_HYPERPARAMS, load_hyperparams
    from train.experiments import load_grid, run_grid_ray, run_status
    from train.train import main as train_main

    hp = load_hyperparams(DEFAULT_HYPERPARAMS)
    hp[HOVER] = {"ppo": {k: v for k, v in TINY.items() if k not in ("eval_freq", "n_eval_episodes")}}
    (tmp_path / "hp.yaml").write_text(yaml.safe_dump(hp))
    grid = {"root": str(tmp_path / "grid"), "hyperparams": str(tmp_path / "hp.yaml"),
            "training": {"eval_freq": 0, "checkpoint_freq": 0},
            "experiments": [{"env": HOVER, "algos": ["ppo"], "seeds": [3], "timesteps": 64}]}  # fmt: skip
    (tmp_path / "grid.yaml").write_text(yaml.safe_dump(grid))
    (spec,) = load_grid(tmp_path / "grid.yaml").runs()
    (record,) = run_grid_ray(load_grid(tmp_path / "grid.yaml"))
    assert record["returncode"] == 0 and run_status(spec.folder) == "done"
    assert run_grid_ray(load_grid(tmp_path / "grid.yaml")) == []  # done runs are skipped
    argv = list(spec.argv)
    argv[argv.index("--out") + 1] = str(tmp_path / "here")
    assert train_main([*argv, "--no-progress", "-v", "0"]) == 0
    remote = PPO.load(spec.folder / "final_model.zip", device="cpu").policy.state_dict()
    local = PPO.load(tmp_path / "here" / "final_model.zip", device="cpu").policy.state_dict()
    for key in local:
        assert torch.equal(remote[key], local[key]), key
