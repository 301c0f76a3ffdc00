"""The real experiment grid (``train/experiments.yaml``) against the hyperparameter file and the registries.

Every run the grid would start is resolved exactly as ``python -m train.train`` resolves its
command line (its ``--set``, ``--env-kwargs`` and ``--command`` options over
``train/hyperparams.yaml``), and every distinct environment stack (environment, command wrapper,
observation filter) is built once, without training: a cell whose settings the trainer or a
wrapper would refuse fails here, not hours into a chain of runs.
"""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from baselines.agents.registry import agent_spec
from train.config import DEFAULT_HYPERPARAMS, load_hyperparams, resolve
from train.experiments import DEFAULT_GRID, env_name, load_grid
from train.train import apply_command_options, build_parser, json_object

GRID = load_grid(DEFAULT_GRID)
HYPERPARAMS = load_hyperparams(DEFAULT_HYPERPARAMS)
RUNS = GRID.runs()


def _config(argv: tuple[str, ...]):  # type: ignore[no-untyped-def]
    """The run's configuration as ``train.train.main`` resolves it (no training)."""
    args = build_parser().parse_args(list(argv))
    overrides = {"n_timesteps": args.timesteps, "n_envs": args.n_envs, "eval_freq": args.eval_freq,
                 "n_eval_episodes": args.eval_episodes, "eval_seed": args.eval_seed,
                 "checkpoint_freq": args.checkpoint_freq}  # fmt: skip
    if args.settings is not None:
        given = json_object(args.settings, "--set")
        overrides = {**given, **{k: v for k, v in overrides.items() if v is not None}}
    if args.env_kwargs is not None:
        overrides["env_kwargs"] = json_object(args.env_kwargs, "--env-kwargs")
    assert args.hyperparams is None or Path(args.hyperparams) == DEFAULT_HYPERPARAMS
    config = resolve(args.env, args.algo, HYPERPARAMS, overrides)
    return apply_command_options(config, args.command, args.command_kwargs)


def test_every_experiment_env_and_algo_has_its_own_entry() -> None:
    # Not only the defaults: every task of the grid has settings written for it.
    missing = [
        (ex.env_id, a) for ex in GRID.experiments for a in ex.algos if a not in HYPERPARAMS.get(ex.env_id, {})
    ]
    assert missing == []


def test_the_grid_covers_both_airframes_on_every_task() -> None:
    cells = {(env_name(s.env_id), s.variant, s.algo) for s in RUNS}
    for task in ("Hover", "Waypoints", "WallFollow", "Navigate"):
        for airframe in ("Quad", "Coaxial"):
            env = f"{airframe}{task}-v0"
            variants = {v for e, v, a in cells if e == env}
            assert "raw" in variants and len(variants) >= 2, (env, variants)
            for v in variants:
                assert {a for e, vv, a in cells if (e, vv) == (env, v)} >= {"ppo"}, (env, v)


def test_run_folders_are_distinct() -> None:
    folders = [s.folder for s in RUNS]
    assert len(folders) == len(set(folders))


@pytest.mark.parametrize("spec", RUNS, ids=lambda s: f"{env_name(s.env_id)}/{s.variant}/{s.algo}_s{s.seed}")
def test_every_run_resolves_to_its_budget(spec) -> None:  # type: ignore[no-untyped-def]
    config = _config(spec.argv)
    assert config.n_timesteps == spec.timesteps
    variant = GRID.variants[spec.variant]
    command = variant.command
    expected = None if command is None else {"wrapper": command["wrapper"], "kwargs": command["kwargs"]}
    assert config.command == expected
    for key, value in variant.settings.items():
        got = config.plans if key == "plans" else getattr(config, key, config.algo_kwargs.get(key))
        assert got == value, key
    # Generated plans a run trains on are among those `run` writes first.
    written = {str(path) for _, path in GRID.corner_files()}
    assert set(config.plans or []) <= written


def test_classical_agents_fly_the_experiments_env() -> None:
    for ex in GRID.experiments:
        for agent in ex.classical:
            assert agent_spec(agent).env_id == ex.env_id, (agent, ex.env_id)
        for es in ex.eval_sets:
            assert set(es.plans) <= {str(path) for _, path in GRID.corner_files()}


def test_every_environment_stack_builds() -> None:
    # One build per distinct (environment, variant, algorithm settings) stack, on the packaged plan:
    # the command wrapper accepts the task (the corner estimator refuses non-corner tasks) and the
    # observation filter finds its keys.
    seen = set()
    for spec in RUNS:
        config = _config(spec.argv)
        settings = config.env_settings()
        key = repr(settings)
        if key in seen:
            continue
        seen.add(key)
        env = settings.make()
        try:
            obs, _ = env.reset(seed=0)
            assert env.observation_space.contains(obs), spec.folder
            assert env.action_space.shape == (4,)
        finally:
            env.close()
