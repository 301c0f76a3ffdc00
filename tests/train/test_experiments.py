"""The experiment runner on a tiny grid: runs trained and skipped, the table and curves from their folders.

Two PPO runs of 64 decisions (seeds 0 and 1) on ``QuadHover-v0`` without the laser, trained in
process by ``python -m train.experiments run``; the table flies each run's best model and the
classical ``quadrotor-hover-oracle`` with ``uav-evaluate`` on one seed. The table's pooled figures
are checked against ``uav-evaluate``'s own summaries and the curves against the runs'
``evaluations.npz``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from train.config import DEFAULT_HYPERPARAMS, load_hyperparams
from train.experiments import (
    GridError,
    Row,
    combine_seeds,
    grid_curves,
    load_grid,
    main,
    pooled_errors,
    run_grid,
    run_status,
    stop_deadline,
    table_rows,
)

ENV = "uav_envs/QuadHover-v0"


@pytest.fixture(scope="module")
def grid_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("grid")
    hp = load_hyperparams(DEFAULT_HYPERPARAMS)
    hp[ENV] = {
        "ppo": {"n_timesteps": 64, "n_envs": 1, "n_steps": 32, "batch_size": 16, "n_epochs": 1,
                "obs_keys": ["goal", "imu"], "action_repeat": 2}
    }  # fmt: skip
    (tmp / "hp.yaml").write_text(yaml.safe_dump(hp))
    grid = {
        "root": str(tmp / "runs"),
        "hyperparams": str(tmp / "hp.yaml"),
        "training": {"eval_freq": 64, "eval_episodes": 1, "eval_seed": 2000, "checkpoint_freq": 0},
        "evaluation": {"episodes": 1, "seed": 1000},
        "experiments": [
            {"env": ENV, "algos": ["ppo"], "seeds": [0, 1], "timesteps": 64,
             "env_kwargs": {"laser": None, "max_episode_steps": 270},
             "classical": ["quadrotor-hover-oracle"]}
        ],
    }  # fmt: skip
    path = tmp / "grid.yaml"
    path.write_text(yaml.safe_dump(grid))
    assert main(["run", "--grid", str(path), "--in-process"]) == 0
    return path


def test_runs_are_trained_once(grid_file: Path) -> None:
    grid = load_grid(grid_file)
    specs = grid.runs()
    assert [s.folder.name for s in specs] == ["ppo_s0", "ppo_s1"]
    for spec in specs:
        assert run_status(spec.folder) == "done"
        record = json.loads((spec.folder / "run.json").read_text())
        assert record["returncode"] == 0 and record["wall_s"] > 0 and record["timesteps"] == 64
        config = yaml.safe_load((spec.folder / "config.yaml").read_text())
        assert config["n_timesteps"] == 64 and config["eval_seed"] == 2000 and config["seed"] == spec.seed
        assert config["env_kwargs"] == {"laser": None, "max_episode_steps": 270}
    assert run_grid(grid, in_process=True, say=lambda s: None) == []  # finished runs are skipped


def test_table_pools_the_runs_uav_evaluate_scored(grid_file: Path) -> None:
    grid = load_grid(grid_file)
    rows = table_rows(grid, say=lambda s: None)
    learned, classical = rows
    assert (learned.agent, learned.variant, learned.runs, learned.budget) == ("PPO", "raw", 2, 64)
    assert classical.agent == "quadrotor-hover-oracle" and classical.measures == "oracle"
    reports = []
    for spec in grid.runs():
        report = json.loads((spec.folder / "table_default.json").read_text())
        assert report["agent"] == f"sb3:{spec.folder / 'eval' / 'best_model.zip'}"
        assert [e["seed"] for e in report["episodes"]] == [1000]
        reports.append(report)
    # Pooling one report gives uav-evaluate's own summary; two are pooled over all episodes.
    for report in [*reports, classical.reports[0]]:
        rms, peak = pooled_errors(report["episodes"])
        assert rms == pytest.approx(report["summary"]["rms_position_error_m"], rel=1e-12)
        assert peak == pytest.approx(report["summary"]["max_position_error_m"], rel=1e-12)
    line = learned.markdown()
    n_ok = sum(bool(r["episodes"][0]["success"]) for r in reports)
    assert f"| {n_ok}/2 |" in line and "| 64 |" in line and "| 2 |" in line
    # A second table flies nothing again: the kept evaluations are reused.
    stamp = (grid.runs()[0].folder / "table_default.json").stat().st_mtime_ns
    table_rows(grid, say=lambda s: None)
    assert (grid.runs()[0].folder / "table_default.json").stat().st_mtime_ns == stamp


def test_a_classical_agent_of_two_experiments_is_one_row(grid_file: Path, tmp_path: Path) -> None:
    data = yaml.safe_load(grid_file.read_text())
    data["experiments"].append({**data["experiments"][0], "seeds": [0]})
    path = tmp_path / "grid.yaml"
    path.write_text(yaml.safe_dump(data))
    rows = table_rows(load_grid(path), say=lambda s: None)
    assert [r.agent for r in rows] == ["PPO", "quadrotor-hover-oracle", "PPO"]


def test_curves_are_the_runs_evaluations(grid_file: Path, tmp_path: Path) -> None:
    grid = load_grid(grid_file)
    curves = grid_curves(grid)["QuadHover-v0"][("ppo", "raw")]
    per_seed = []
    for spec in grid.runs():
        with np.load(spec.folder / "eval" / "evaluations.npz") as data:
            per_seed.append((data["timesteps"], data["results"].mean(axis=1)))
    np.testing.assert_array_equal(curves.timesteps, per_seed[0][0])
    np.testing.assert_allclose(curves.mean, (per_seed[0][1] + per_seed[1][1]) / 2)
    np.testing.assert_allclose(curves.high, np.maximum(per_seed[0][1], per_seed[1][1]))
    assert main(["curves", "--grid", str(grid_file), "--out-dir", str(tmp_path)]) == 0
    assert (tmp_path / "learning_QuadHover-v0.png").stat().st_size > 0


def test_combine_seeds_keeps_the_shared_points() -> None:
    c = combine_seeds(
        [(np.array([0, 10, 20]), np.array([1.0, 2.0, 3.0])), (np.array([0, 20]), np.array([3.0, 7.0]))]
    )
    np.testing.assert_array_equal(c.timesteps, [0, 20])
    np.testing.assert_allclose(c.mean, [2.0, 5.0])
    np.testing.assert_allclose((c.low, c.high), ([1.0, 3.0], [3.0, 7.0]))


def test_bad_grids_are_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cases = {
        "colour: 1\nexperiments: []": "unknown keys ['colour']",
        "experiments: [{env: uav_envs/QuadHover-v0, algos: [ppo], timesteps: 10, variants: [fancy]}]":
            "unknown ['fancy']",
        "experiments: [{env: uav_envs/QuadHover-v0, algos: [ppo], timesteps: 0}]": "timesteps",
        "experiments: [{env: e, algos: [ppo, sac], timesteps: {ppo: 3}}]":
            "timesteps: expected a positive integer for raw/sac, got None",
        "variants: {v: {command: {wrapper: Sticks}}}\nexperiments: [{env: x, algos: [ppo], timesteps: 1}]":
            "unknown command wrapper 'Sticks'",
    }  # fmt: skip
    for text, message in cases.items():
        path = tmp_path / "g.yaml"
        path.write_text(text)
        assert main(["status", "--grid", str(path)]) == 2
        assert message in capsys.readouterr().err
    assert main(["status", "--grid", str(tmp_path / "none.yaml")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_rms_range_is_over_runs_not_over_plans() -> None:
    """A cell of 2 runs scored on 2 plans each: the range in brackets is over the 2 runs."""

    def report(rms: float, n: int) -> dict[str, object]:
        return {"episodes": [{"n_settled": n, "rms_position_error_m": rms, "seed": 1000}]}

    # run 0: 0.1 m over 100 samples and 0.3 m over 300; run 1: 0.2 m on both plans
    row = Row("E", "set", "PPO", "v", "oracle", [report(0.1, 100), report(0.3, 300), report(0.2, 50),
              report(0.2, 50)], runs=2, report_runs=[0, 0, 1, 1])  # fmt: skip
    run0 = np.sqrt((100 * 0.1**2 + 300 * 0.3**2) / 400)
    np.testing.assert_allclose(sorted(row.per_run_rms()), sorted([run0, 0.2]))
    assert f"({0.2:.3f}-{run0:.3f})" in row.markdown()
    # one report per run (no plans): the reports are the runs
    plain = Row("E", "set", "PPO", "v", "oracle", [report(0.1, 10), report(0.4, 10)], runs=2)
    np.testing.assert_allclose(plain.per_run_rms(), [0.1, 0.4])


def test_stop_at_is_the_next_occurrence_of_the_time() -> None:
    from datetime import UTC, datetime, timedelta, timezone

    evening = datetime(2026, 12, 20, 22, 58, 30, tzinfo=UTC)
    assert stop_deadline("00:55", evening) == datetime(2026, 12, 21, 0, 55, tzinfo=UTC)
    assert stop_deadline("23:10", evening) == datetime(2026, 12, 20, 23, 10, tzinfo=UTC)
    assert stop_deadline("22:58", evening) == datetime(2026, 12, 20, 22, 58, tzinfo=UTC)  # now: stop
    assert stop_deadline("22:57", evening) == datetime(2026, 12, 21, 22, 57, tzinfo=UTC)
    # the clock is UTC whatever the caller's time zone
    local = evening.astimezone(timezone(timedelta(hours=8)))
    assert stop_deadline("00:55", local) == datetime(2026, 12, 21, 0, 55, tzinfo=UTC)
    for bad in ("24:00", "12:60", "1:30", "12-30", "ab:cd", ""):
        with pytest.raises(GridError, match="--stop-at"):
            stop_deadline(bad, evening)


def test_plans_writes_the_generated_corners(tmp_path: Path) -> None:
    from uav_envs.maps import save_floor_plan
    from uav_envs.maps.generator import generate_furnished_corner

    grid = tmp_path / "g.yaml"
    grid.write_text(
        f"furnished_corners: {{dir: {tmp_path / 'plans'}, seeds: [3]}}\n"
        "experiments: [{env: uav_envs/QuadHover-v0, algos: [ppo], timesteps: 1}]"
    )
    assert main(["plans", "--grid", str(grid)]) == 0
    reference = save_floor_plan(generate_furnished_corner(3), tmp_path / "reference.yaml")
    assert (tmp_path / "plans" / "furnished_corner_3.yaml").read_text() == reference.read_text()
