"""Training, hyperparameter sweeps and evaluation fanned out on Ray (the ``ray`` extra).

::

    python -m train.distributed train --env uav_envs/QuadHover-v0 --algo ppo --seeds 0 1 2 \\
        --timesteps 100000 --out-root runs/ray_quadhover
    python -m train.distributed tune --env uav_envs/QuadHover-v0 --algo ppo --samples 8 \\
        --timesteps 20000 --out-root runs/ray_sweep
    python -m train.distributed evaluate --env uav_envs/QuadHover-v0 --agent quadrotor-hover-oracle \\
        --seeds 0 1 2 3 --duration 20 --json hover.json

Three fan-outs, each unit of work a Ray task of one CPU (``--cpus-per-task``):

* ``train``: one stable-baselines3 run per seed, each the in-process :func:`train.train.train` call
  (``progress=False``, ``torch_threads=1``) writing its usual folder ``<out-root>/s<seed>``;
  :func:`train_many` returns a :class:`RunResult` per seed (folder, timesteps, wall time, the last
  seeded evaluation's mean return read from ``eval/evaluations.npz``).
* ``tune``: a Ray Tune sweep (:func:`tune_sweep`) over a small search space (by default the
  learning rate, ``n_steps`` and ``gamma``, :data:`DEFAULT_SPACE`); one trial is one short training
  run, its metric the mean return of the seeded evaluation at the end of the run; the trial folders
  are under ``<out-root>/tune``, each with the run's folder ``run/``.
* ``evaluate``: one task per (plan, seed) running ``uav-evaluate``'s own episode code
  (:func:`baselines.evaluate.evaluate` with one episode: :func:`~baselines.evaluate.run_episode`,
  :func:`~baselines.evaluate.log_metrics`, the agent from
  :func:`baselines.agents.registry.make_agent`, ``sb3:PATH.zip`` included), the plan given as the
  environment keyword ``floor_plan``; :func:`evaluate_many` returns the per-episode metrics in plan
  then seed order, the same dictionaries ``uav-evaluate --json`` writes.

Connection (:func:`connect`): ``--address`` or the ``RAY_ADDRESS`` environment variable names a
running cluster (``ray start --head`` on one machine, ``ray start --address=HEAD:6379`` on the
others; every node needs this project installed with the ``train`` and ``ray`` extras, and the
``train`` folder is shipped to the cluster with the job). Without one, a local instance is started
with ``--num-cpus`` CPUs (default: all cores), without the dashboard and without the workers' logs.

Bad input (a missing ``ray`` or ``train`` extra, an unknown id, algorithm or agent, a bad option
value, an unwritable output folder) is one line on stderr and exit status 2, before Ray starts.
See ``docs/training.md`` (section "Ray").
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import socket
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from train.config import DEFAULT_HYPERPARAMS, RunConfig, load_hyperparams
from train.config import resolve as resolve_config

#: The modules of the ``ray`` extra (``pip install -e ".[ray]"``).
RAY_EXTRA = ("ray", "ray.tune")
#: The repository's ``train`` folder, shipped to a cluster's workers (:func:`connect`).
TRAIN_DIR = Path(__file__).resolve().parent
#: Metric of a sweep's trials: the mean return of the last seeded evaluation.
METRIC = "eval_return"
#: The default search space of :func:`tune_sweep`: ``[low, high]`` under ``"loguniform"`` /
#: ``"uniform"`` is a continuous range, a list is a choice.
DEFAULT_SPACE: dict[str, Any] = {
    "learning_rate": {"loguniform": [1.0e-4, 1.0e-3]},
    "n_steps": [64, 128],
    "gamma": [0.98, 0.99, 0.995],
}


class DistributedInputError(ValueError):
    """Bad input of ``python -m train.distributed``; the message names the option."""


def require_ray_extra() -> None:
    """Check that the ``ray`` extra (Ray with Tune) is installed.

    Raises:
        DistributedInputError: Naming the extra and the first missing module.
    """
    for name in RAY_EXTRA:
        try:
            importlib.import_module(name)
        except ImportError:
            raise DistributedInputError(
                f"the Ray path needs the 'ray' extra (ray[tune]); {name} is not installed: "
                'pip install -e ".[ray]"'
            ) from None


def connect(address: str | None = None, num_cpus: int | None = None) -> dict[str, Any]:
    """Connect to a Ray cluster, or start a local instance; an initialised Ray is reused as it is.

    Args:
        address: cluster address (``HEAD:6379`` or ``auto``); ``None`` takes ``RAY_ADDRESS`` from the
            environment, and without it a local instance is started.
        num_cpus: CPUs of a local instance (``None``: all cores); ignored for a cluster.

    Returns:
        ``{"address": ..., "cpus": ...}``: where the work runs and the CPUs Ray sees there.
    """
    import ray

    if not ray.is_initialized():
        address = address or os.environ.get("RAY_ADDRESS") or None
        if address:
            # The nodes have the packages installed; the train folder travels with the job.
            ray.init(address=address, log_to_driver=False, runtime_env={"py_modules": [str(TRAIN_DIR)]})
        else:
            ray.init(
                num_cpus=num_cpus,
                include_dashboard=False,
                log_to_driver=False,
                runtime_env={"env_vars": {"PYTHONPATH": str(TRAIN_DIR.parent)}},
            )
    context = ray.get_runtime_context()
    return {"address": context.gcs_address, "cpus": float(ray.cluster_resources().get("CPU", 0.0))}


@dataclass(frozen=True)
class RunResult:
    """One training run of :func:`train_many`.

    Attributes:
        seed: the run's seed.
        out: its output folder (as :func:`train.train.train` writes it).
        timesteps: SB3 timesteps trained (policy decisions).
        wall_s: wall time of the run on its worker [s].
        last_eval_return: mean return of the last seeded evaluation, ``None`` without evaluations.
        node: host name of the worker that ran it.
    """

    seed: int
    out: str
    timesteps: int
    wall_s: float
    last_eval_return: float | None
    node: str


def last_eval_return(out: str | Path) -> float | None:
    """Mean return of the last seeded evaluation of a run folder (``eval/evaluations.npz``).

    Returns:
        The mean over that evaluation's episodes, ``None`` when the run has no evaluations.
    """
    import numpy as np

    path = Path(out) / "eval" / "evaluations.npz"
    if not path.is_file():
        return None
    with np.load(path) as data:
        results = np.asarray(data["results"], dtype=np.float64)
    return float(results[-1].mean()) if results.size else None


def run_training(config: RunConfig, out: str | Path, seed: int, vectorization: str = "subproc") -> RunResult:
    """One training run as a Ray task runs it (usable in-process too).

    Args:
        config: resolved configuration (:func:`train.config.resolve`).
        out: output folder (created).
        seed: seed of the algorithm and the training copies.
        vectorization: ``"subproc"`` or ``"native"`` (:func:`train.train.train`).

    Returns:
        The :class:`RunResult`.
    """
    from train.train import train

    start = time.perf_counter()
    model = train(config, out, seed=seed, progress=False, torch_threads=1, vectorization=vectorization)
    return RunResult(
        seed=seed,
        out=str(out),
        timesteps=int(model.num_timesteps),
        wall_s=time.perf_counter() - start,
        last_eval_return=last_eval_return(out),
        node=socket.gethostname(),
    )


def _gather(
    refs: Sequence[Any],
    on_result: Callable[[int, Any], None] | None = None,
    desc: str = "",
    progress: bool = False,
) -> list[Any]:
    """Wait for Ray object references, calling ``on_result(index, value)`` as each arrives.

    Returns:
        The values in the order of ``refs``.
    """
    import ray

    index = {ref: i for i, ref in enumerate(refs)}
    values: list[Any] = [None] * len(refs)
    pending = list(refs)
    bar: Any = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(refs), desc=desc, unit="task", file=sys.stderr)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                i = index[ref]
                values[i] = ray.get(ref)
                if on_result is not None:
                    on_result(i, values[i])
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return values


def check_seeds(seeds: Sequence[int], option: str = "--seeds") -> list[int]:
    """Seeds as a list of distinct integers in ``[0, 2**32 - 1]``.

    Raises:
        DistributedInputError: For no seeds, a repeated one or one out of range.
    """
    out = [int(s) for s in seeds]
    if not out:
        raise DistributedInputError(f"{option}: give at least one seed")
    bad = [s for s in out if not 0 <= s < 2**32]
    if bad:
        raise DistributedInputError(f"{option}: seeds must be in [0, 2**32 - 1], got {bad}")
    if len(set(out)) != len(out):
        raise DistributedInputError(
            f"{option}: repeated seeds {sorted(s for s in set(out) if out.count(s) > 1)}"
        )
    return out


def train_many(
    env_id: str,
    algo: str,
    seeds: Sequence[int],
    overrides: Mapping[str, Any] | None = None,
    out_root: str | Path = "runs/ray",
    *,
    hyperparams: Mapping[str, Any] | None = None,
    cpus_per_task: float = 1.0,
    vectorization: str = "subproc",
    on_result: Callable[[int, RunResult], None] | None = None,
    progress: bool = False,
) -> list[RunResult]:
    """Train one run per seed, each a Ray task (Ray must be connected, :func:`connect`).

    Args:
        env_id: Gymnasium id.
        algo: ``ppo``, ``sac``, ``a2c`` or ``td3``.
        seeds: one run per seed; run ``k`` writes ``<out_root>/s<seeds[k]>``.
        overrides: settings that replace the hyperparameter file's (:func:`train.config.resolve`),
            e.g. ``{"n_timesteps": 128, "env_kwargs": {"max_episode_steps": 100}}``.
        out_root: parent of the run folders (made absolute: the workers may not share the driver's
            working folder).
        hyperparams: parsed hyperparameter file; the packaged one when ``None``.
        cpus_per_task: CPUs Ray reserves for each run (the training copies run in it).
        vectorization: how each run's copies run (:func:`train.train.train`).
        on_result: called with ``(index, result)`` as each run finishes.
        progress: a progress bar of finished runs on stderr.

    Returns:
        One :class:`RunResult` per seed, in the order of ``seeds``.

    Raises:
        ValueError: From :func:`train.config.resolve` for a bad id, algorithm or setting, and
            :class:`DistributedInputError` for bad seeds.
    """
    import ray

    seeds = check_seeds(seeds)
    config = resolve_config(env_id, algo, hyperparams, overrides)
    root = Path(out_root).resolve()
    task: Any = ray.remote(num_cpus=cpus_per_task)(run_training)
    refs = [task.remote(config, str(root / f"s{seed}"), seed, vectorization) for seed in seeds]
    return _gather(refs, on_result, f"{algo} on {env_id}", progress)


def _search_space(space: Mapping[str, Any]) -> dict[str, Any]:
    """Ray Tune domains of a search space written as data (:data:`DEFAULT_SPACE`).

    Raises:
        DistributedInputError: For an entry that is neither a non-empty list nor a
            ``{"loguniform" | "uniform": [low, high]}`` mapping with ``0 < low < high`` (``low``
            may be 0 for ``uniform``).
    """
    from ray import tune

    out: dict[str, Any] = {}
    for key, value in space.items():
        if isinstance(value, list) and value:
            out[key] = tune.choice(value)
            continue
        if isinstance(value, Mapping) and len(value) == 1:
            ((kind, bounds),) = value.items()
            if kind in ("loguniform", "uniform") and isinstance(bounds, list) and len(bounds) == 2:
                low, high = (float(b) for b in bounds)
                if (low > 0.0 or (kind == "uniform" and low == 0.0)) and high > low and math.isfinite(high):
                    out[key] = (tune.loguniform if kind == "loguniform" else tune.uniform)(low, high)
                    continue
        raise DistributedInputError(
            f"--space: {key!r} must be a non-empty list of values or "
            f'{{"loguniform" or "uniform": [low, high]}} with 0 < low < high, got {value!r}'
        )
    if not out:
        raise DistributedInputError("--space: give at least one hyperparameter")
    return out


def in_space(config: Mapping[str, Any], space: Mapping[str, Any]) -> bool:
    """Whether every value of ``config`` is one the search space can give (and no key is missing)."""
    if set(config) != set(space):
        return False
    for key, domain in space.items():
        value = config[key]
        if isinstance(domain, list):
            if value not in domain:
                return False
        else:
            ((_, (low, high)),) = domain.items()
            if not low <= float(value) <= high:
                return False
    return True


@dataclass(frozen=True)
class SweepResult:
    """The outcome of :func:`tune_sweep`.

    Attributes:
        best_config: the best trial's sampled hyperparameters.
        best_return: its metric, the mean return of its last seeded evaluation.
        best_dir: its run folder.
        trials: every trial as ``{"config", "eval_return", "run_dir"}``, in Tune's order.
        experiment_dir: the Tune experiment folder (``<out_root>/tune``).
    """

    best_config: dict[str, Any]
    best_return: float
    best_dir: str
    trials: list[dict[str, Any]]
    experiment_dir: str


def tune_sweep(
    env_id: str,
    algo: str,
    space: Mapping[str, Any] | None = None,
    num_samples: int = 4,
    overrides: Mapping[str, Any] | None = None,
    out_root: str | Path = "runs/ray_tune",
    *,
    seed: int = 0,
    hyperparams: Mapping[str, Any] | None = None,
    cpus_per_trial: float = 1.0,
    on_trial: Callable[[dict[str, Any]], None] | None = None,
) -> SweepResult:
    """A Ray Tune sweep: ``num_samples`` short training runs with sampled hyperparameters.

    Every trial trains with the same ``seed`` and evaluates at its end (``eval_freq`` defaults to
    the run's ``n_timesteps`` unless ``overrides`` give one); its metric is :data:`METRIC`, the mean
    return of its last seeded evaluation, maximised. Ray must be connected (:func:`connect`).

    Args:
        env_id: Gymnasium id.
        algo: algorithm name.
        space: search space as data (:data:`DEFAULT_SPACE` when ``None``); keys are hyperparameters
            of the algorithm (checked by :func:`train.config.resolve` before Tune starts).
        num_samples: trials, at least 1.
        overrides: fixed settings of every trial (:func:`train.config.resolve`).
        out_root: the experiment goes to ``<out_root>/tune`` (made absolute).
        seed: training seed of every trial, and of the sampling of the space.
        hyperparams: parsed hyperparameter file; the packaged one when ``None``.
        cpus_per_trial: CPUs Ray reserves for each trial.
        on_trial: called with ``{"config", "eval_return", "run_dir"}`` as each trial completes.

    Returns:
        The :class:`SweepResult`.

    Raises:
        ValueError: For bad settings (:func:`train.config.resolve`), a bad space or ``num_samples``.
    """
    from ray import tune
    from ray.tune.search.basic_variant import BasicVariantGenerator

    if num_samples < 1:
        raise DistributedInputError(f"--samples must be at least 1, got {num_samples}")
    space = dict(DEFAULT_SPACE if space is None else space)
    domains = _search_space(space)
    fixed = dict(overrides or {})
    probe = resolve_config(env_id, algo, hyperparams, fixed)  # bad fixed settings fail here
    if probe.eval_freq <= 0 or fixed.get("eval_freq") is None:
        fixed["eval_freq"] = probe.n_timesteps
    # A sample of the space is a valid setting too (an unknown key fails before any trial).
    example = {k: (v[0] if isinstance(v, list) else next(iter(v.values()))[0]) for k, v in space.items()}
    resolve_config(env_id, algo, hyperparams, {**fixed, **example})
    hp = dict(load_hyperparams() if hyperparams is None else hyperparams)
    root = Path(out_root).resolve()

    def trial(sampled: dict[str, Any]) -> None:
        config = resolve_config(env_id, algo, hp, {**fixed, **sampled})
        run_dir = Path(tune.get_context().get_trial_dir()) / "run"
        result = run_training(config, run_dir, seed)
        value = result.last_eval_return
        tune.report({METRIC: float("nan") if value is None else value})

    class TrialLines(tune.Callback):
        def on_trial_complete(self, iteration: int, trials: list[Any], trial: Any, **info: Any) -> None:
            if on_trial is not None and trial.last_result:
                on_trial(
                    {
                        "config": dict(trial.config),
                        METRIC: trial.last_result.get(METRIC),
                        "run_dir": str(Path(trial.path or "") / "run"),
                    }
                )

    tuner = tune.Tuner(
        tune.with_resources(trial, {"cpu": cpus_per_trial}),
        param_space=domains,
        tune_config=tune.TuneConfig(
            num_samples=num_samples,
            metric=METRIC,
            mode="max",
            search_alg=BasicVariantGenerator(random_state=seed),
        ),
        run_config=tune.RunConfig(name="tune", storage_path=str(root), verbose=0, callbacks=[TrialLines()]),
    )
    grid = tuner.fit()
    results = [grid[i] for i in range(len(grid))]
    errors = [str(r.error) for r in results if r.error is not None]
    if errors:
        raise RuntimeError(f"{len(errors)} of {len(grid)} trials failed; first: {errors[0].splitlines()[0]}")
    best = grid.get_best_result(metric=METRIC, mode="max")
    # The run folders as stored under the output folder (a trial runs in a staging folder that
    # Tune copies there when the trial reports).
    trials = [
        {
            "config": dict(r.config or {}),
            METRIC: (r.metrics or {}).get(METRIC),
            "run_dir": str(Path(r.path) / "run"),
        }
        for r in results
    ]
    best_metrics = best.metrics or {}
    return SweepResult(
        best_config=dict(best.config or {}),
        best_return=float(best_metrics[METRIC]),
        best_dir=str(Path(best.path) / "run"),
        trials=trials,
        experiment_dir=str(root / "tune"),
    )


def evaluate_episode(
    env_id: str,
    agent: str,
    seed: int,
    env_kwargs: Mapping[str, Any] | None = None,
    duration: float | None = None,
    settle_time: float | None = None,
    algo: str = "ppo",
) -> dict[str, Any]:
    """One episode of ``uav-evaluate``'s path (:func:`baselines.evaluate.evaluate`, one episode).

    Returns:
        The episode's metrics dictionary, as in ``uav-evaluate --json``'s ``episodes``.
    """
    from baselines import metrics
    from baselines.evaluate import evaluate

    report, *_ = evaluate(
        env_id,
        agent,
        episodes=1,
        seed=seed,
        duration=duration,
        env_kwargs=dict(env_kwargs or {}),
        settle_time=metrics.SETTLE_TIME if settle_time is None else settle_time,
        algo=algo,
    )
    return dict(report["episodes"][0])


@dataclass(frozen=True)
class EpisodeResult:
    """One fanned-out evaluation episode.

    Attributes:
        floor_plan: the plan given as ``floor_plan`` (``None``: the environment's own).
        seed: the reset seed.
        metrics: the per-episode metrics of ``uav-evaluate``.
    """

    floor_plan: str | None
    seed: int
    metrics: dict[str, Any]


def evaluate_many(
    env_id: str,
    agent: str,
    seeds: Sequence[int],
    plans: Sequence[str | None] = (None,),
    env_kwargs: Mapping[str, Any] | None = None,
    *,
    duration: float | None = None,
    settle_time: float | None = None,
    algo: str = "ppo",
    cpus_per_task: float = 1.0,
    on_result: Callable[[int, EpisodeResult], None] | None = None,
    progress: bool = False,
) -> list[EpisodeResult]:
    """Evaluate an agent on every (plan, seed), one Ray task each (Ray must be connected).

    Args:
        env_id: registered id.
        agent: a registered classical agent or ``sb3:PATH.zip`` (:func:`baselines.agents.make_agent`).
        seeds: reset seeds.
        plans: packaged plan names or YAML paths, passed as ``floor_plan``; ``None`` keeps the
            environment's plan.
        env_kwargs: further keywords of ``gymnasium.make`` (not ``floor_plan`` when ``plans`` name one).
        duration: episode time limit [s], ``None`` for the environment's.
        settle_time: errors count from this time on [s]; ``None`` for the metrics' default.
        algo: algorithm of an ``sb3:`` agent.
        cpus_per_task: CPUs Ray reserves for each episode.
        on_result: called with ``(index, result)`` as each episode finishes.
        progress: a progress bar of finished episodes on stderr.

    Returns:
        The :class:`EpisodeResult` of every plan and seed, plan by plan, each plan's in seed order.
    """
    import ray

    seeds = check_seeds(seeds)
    if not plans:
        raise DistributedInputError("--plans: give at least one plan")
    task: Any = ray.remote(num_cpus=cpus_per_task)(evaluate_episode)
    keys: list[tuple[str | None, int]] = [(plan, seed) for plan in plans for seed in seeds]
    refs = []
    for plan, seed in keys:
        kwargs = dict(env_kwargs or {})
        if plan is not None:
            kwargs["floor_plan"] = plan
        refs.append(task.remote(env_id, agent, seed, kwargs, duration, settle_time, algo))

    def wrap(i: int, value: dict[str, Any]) -> None:
        if on_result is not None:
            on_result(i, EpisodeResult(keys[i][0], keys[i][1], value))

    values = _gather(refs, wrap, f"{agent} on {env_id}", progress)
    return [EpisodeResult(plan, seed, value) for (plan, seed), value in zip(keys, values, strict=True)]


# --- command line ------------------------------------------------------------------------------


def _json_mapping(text: str | None, option: str) -> dict[str, Any]:
    if not text:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DistributedInputError(f"{option}: not JSON ({exc.msg} at character {exc.pos})") from None
    if not isinstance(value, dict):
        raise DistributedInputError(f"{option}: expected a JSON object, got {type(value).__name__}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m train.distributed``."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--address",
        default=None,
        help="Ray cluster address (HEAD:6379 of 'ray start --head', or 'auto'); default: the RAY_ADDRESS "
        "environment variable, and without it a local Ray instance",
    )
    common.add_argument(
        "--num-cpus", type=int, default=None, help="CPUs of a local Ray instance, >= 1 (default: all cores)"
    )
    common.add_argument(
        "--cpus-per-task",
        type=float,
        default=1.0,
        help="CPUs Ray reserves for each task or trial (default 1)",
    )
    common.add_argument("--json", default=None, metavar="PATH", help="also write the results as JSON to PATH")
    common.add_argument("--no-progress", action="store_true", help="no progress bar and no per-task lines")

    training = argparse.ArgumentParser(add_help=False)
    training.add_argument("--env", required=True, help="registered Gymnasium id, e.g. uav_envs/QuadHover-v0")
    training.add_argument("--algo", required=True, help="algorithm: ppo, sac, a2c or td3")
    training.add_argument(
        "--timesteps", type=int, help="policy decisions per run, >= 1 (default: from the file)"
    )
    training.add_argument(
        "--n-envs", type=int, help="environment copies per run, >= 1 (default: from the file)"
    )
    training.add_argument(
        "--eval-freq",
        type=int,
        help="policy decisions between seeded evaluations, >= 1 (default: from the file)",
    )
    training.add_argument(
        "--eval-episodes", type=int, help="episodes per seeded evaluation, >= 1 (default: from the file)"
    )
    training.add_argument(
        "--env-kwargs",
        default=None,
        help="keywords of gymnasium.make as JSON, e.g. '{\"max_episode_steps\": 500}'",
    )
    training.add_argument(
        "--set",
        default=None,
        metavar="JSON",
        help='further settings replacing the file\'s, as JSON, e.g. \'{"n_steps": 128, "batch_size": 64}\'',
    )
    training.add_argument(
        "--hyperparams",
        default=str(DEFAULT_HYPERPARAMS),
        help="YAML hyperparameter file (default: train/hyperparams.yaml)",
    )

    parser = argparse.ArgumentParser(prog="python -m train.distributed", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="{train,tune,evaluate}")
    p = sub.add_parser("train", parents=[common, training], help="one training run per seed, each a Ray task")
    p.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds, one run each (default 0)")
    p.add_argument(
        "--out-root", default="runs/ray", help="parent of the run folders s<seed> (default runs/ray)"
    )
    p = sub.add_parser("tune", parents=[common, training], help="a Ray Tune hyperparameter sweep")
    p.add_argument("--samples", type=int, default=4, help="trials, >= 1 (default 4)")
    p.add_argument(
        "--seed", type=int, default=0, help="training seed of every trial and sampling seed (default 0)"
    )
    p.add_argument(
        "--space",
        default=None,
        metavar="JSON",
        help='search space as JSON: a list is a choice, {"loguniform": [lo, hi]} or {"uniform": [lo, hi]} '
        f"a range (default {json.dumps(DEFAULT_SPACE)})",
    )
    p.add_argument(
        "--out-root", default="runs/ray_tune", help="the sweep goes to OUT_ROOT/tune (default runs/ray_tune)"
    )
    p = sub.add_parser(
        "evaluate", parents=[common], help="evaluation episodes across seeds and plans, each a Ray task"
    )
    p.add_argument("--env", required=True, help="registered Gymnasium id")
    p.add_argument(
        "--agent", required=True, help="registered agent (uav-evaluate --list-agents) or sb3:PATH.zip"
    )
    p.add_argument("--algo", default="ppo", help="algorithm of an sb3: agent (default ppo)")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="reset seeds (default 0 1 2)")
    p.add_argument(
        "--plans",
        nargs="+",
        default=None,
        help="floor plans (packaged names or YAML paths), each passed as floor_plan (default: the env's)",
    )
    p.add_argument("--duration", type=float, default=None, help="episode time limit [s] (default: the env's)")
    p.add_argument(
        "--env-kwargs", default=None, help="keywords of gymnasium.make as JSON, e.g. '{\"wind\": 0.3}'"
    )
    return parser


def _training_overrides(args: argparse.Namespace) -> dict[str, Any]:
    for option, value in (
        ("--timesteps", args.timesteps),
        ("--n-envs", args.n_envs),
        ("--eval-freq", args.eval_freq),
        ("--eval-episodes", args.eval_episodes),
    ):
        if value is not None and value < 1:
            raise DistributedInputError(f"{option} must be at least 1, got {value}")
    overrides = _json_mapping(args.set, "--set")
    env_kwargs = _json_mapping(args.env_kwargs, "--env-kwargs")
    if env_kwargs:
        overrides["env_kwargs"] = env_kwargs
    overrides.update(
        {
            k: v
            for k, v in {
                "n_timesteps": args.timesteps,
                "n_envs": args.n_envs,
                "eval_freq": args.eval_freq,
                "n_eval_episodes": args.eval_episodes,
            }.items()
            if v is not None
        }
    )
    return overrides


def _hyperparams(path_text: str) -> dict[str, Any]:
    import yaml

    path = Path(path_text)
    if not path.is_file():
        raise DistributedInputError(f"--hyperparams {path}: no such file")
    try:
        return load_hyperparams(path)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise DistributedInputError(
            f"--hyperparams {path}: cannot read it ({(str(exc).splitlines() or [type(exc).__name__])[0]})"
        ) from None


def _check_common(args: argparse.Namespace) -> None:
    from baselines.cli import check_output_path

    if args.num_cpus is not None and args.num_cpus < 1:
        raise DistributedInputError(f"--num-cpus must be at least 1, got {args.num_cpus}")
    if not (math.isfinite(args.cpus_per_task) and args.cpus_per_task > 0):
        raise DistributedInputError(f"--cpus-per-task must be > 0, got {args.cpus_per_task}")
    if args.json:
        check_output_path("--json", args.json)


def _write_json(path: str | None, document: dict[str, Any]) -> None:
    if not path:
        return
    from baselines.evaluate import _jsonable

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(_jsonable(document), indent=2))
    print(f"results written to {out}")


def _say(enabled: bool) -> Callable[[str], None]:
    def say(line: str) -> None:
        if enabled:
            print(line, file=sys.stderr, flush=True)

    return say


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point.

    Returns:
        0 on success, 2 on bad input (one line on stderr, before Ray starts).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    say = _say(not args.no_progress)
    try:
        require_ray_extra()
        _check_common(args)
        if args.command in ("train", "tune"):
            from train.train import check_output_folder, require_train_extra

            require_train_extra()
            overrides = _training_overrides(args)
            hyperparams = _hyperparams(args.hyperparams)
            resolve_config(args.env, args.algo, hyperparams, overrides)
            check_output_folder(Path(args.out_root))
            if args.command == "train":
                check_seeds(args.seeds)
            else:
                space = DEFAULT_SPACE if args.space is None else _json_mapping(args.space, "--space")
                _search_space(space)
                if args.samples < 1:
                    raise DistributedInputError(f"--samples must be at least 1, got {args.samples}")
                check_seeds([args.seed], "--seed")
        else:
            from baselines.agents import AGENTS
            from baselines.evaluate import check_env_id, check_options

            env_kwargs = _json_mapping(args.env_kwargs, "--env-kwargs")
            check_env_id(args.env)
            check_seeds(args.seeds)
            check_options(1, min(args.seeds), args.duration, 0.0, env_kwargs)
            if args.plans and "floor_plan" in env_kwargs:
                raise DistributedInputError("give the plan either in --plans or in --env-kwargs, not both")
            if not args.agent.startswith("sb3:") and args.agent not in AGENTS:
                raise DistributedInputError(
                    f"--agent {args.agent!r}: unknown; see uav-evaluate --list-agents, or give sb3:PATH.zip"
                )
            if args.agent.startswith("sb3:") and not Path(args.agent[4:]).is_file():
                raise DistributedInputError(f"--agent {args.agent}: no such file {args.agent[4:]}")
    except ValueError as exc:  # ours, TrainInputError, EvaluationError, OutputPathError, resolve's
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2

    where = connect(args.address, args.num_cpus)
    say(f"Ray at {where['address']}, {where['cpus']:g} CPUs")
    if args.command == "train":
        runs = train_many(
            args.env,
            args.algo,
            args.seeds,
            overrides,
            args.out_root,
            hyperparams=hyperparams,
            cpus_per_task=args.cpus_per_task,
            on_result=lambda i, r: say(
                f"seed {r.seed}: {r.timesteps} steps in {r.wall_s:.0f} s on {r.node}, last evaluation "
                f"{None if r.last_eval_return is None else round(r.last_eval_return, 3)}, {r.out}"
            ),
        )
        for r in runs:
            print(f"{r.seed}\t{r.timesteps}\t{r.wall_s:.1f}\t{r.last_eval_return}\t{r.out}")
        _write_json(args.json, {"env_id": args.env, "algo": args.algo, "runs": [asdict(r) for r in runs]})
    elif args.command == "tune":
        sweep = tune_sweep(
            args.env,
            args.algo,
            space,
            args.samples,
            overrides,
            args.out_root,
            seed=args.seed,
            hyperparams=hyperparams,
            cpus_per_trial=args.cpus_per_task,
            on_trial=lambda t: say(f"trial {t['config']}: {METRIC} {t[METRIC]}"),
        )
        print(
            f"best {METRIC} {sweep.best_return:.4f} with {json.dumps(sweep.best_config)}; "
            f"run {sweep.best_dir}"
        )
        _write_json(args.json, {"env_id": args.env, "algo": args.algo, **asdict(sweep)})
    else:
        from baselines import metrics

        plans: list[str | None] = list(args.plans) if args.plans else [None]
        episodes = evaluate_many(
            args.env,
            args.agent,
            args.seeds,
            plans,
            env_kwargs,
            duration=args.duration,
            algo=args.algo,
            cpus_per_task=args.cpus_per_task,
            on_result=lambda i, e: say(
                f"plan {e.floor_plan or '(default)'} seed {e.seed}: "
                f"return {e.metrics.get('return', math.nan):.3f}"
            ),
        )
        summaries = {
            str(plan): metrics.summarize([e.metrics for e in episodes if e.floor_plan == plan])
            for plan in plans
        }
        for plan, summary in summaries.items():
            print(
                f"plan {plan}: {summary['n_episodes']:g} episodes, "
                f"mean return {summary.get('return', math.nan):.3f}, "
                f"success rate {summary.get('success_rate', math.nan):.2f}, "
                f"collision rate {summary.get('collision_rate', math.nan):.2f}"
            )
        _write_json(
            args.json,
            {
                "env_id": args.env,
                "agent": args.agent,
                "episodes": [{"floor_plan": e.floor_plan, **e.metrics} for e in episodes],
                "summary": summaries,
            },
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
