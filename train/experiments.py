"""The experiment grid as data: train every run, score it beside the classical agents, plot the curves.

``train/experiments.yaml`` lists the experiments: per environment id the algorithms, seeds,
variants (raw sticks, or through a command wrapper of :mod:`baselines.wrappers`), the budget in
policy decisions, the classical agents of that task and the evaluation sets. Every run is one
``python -m train.train`` call writing ``<root>/<env>/<variant>/<algo>_s<seed>``; beside the
files ``train.train`` writes, ``run.json`` records its wall time, exit status and the load::

    python -m train.experiments status             # every run, done or not, with budget and wall time
    python -m train.experiments run                # train the runs not done yet, one at a time
    python -m train.experiments run --ray          # the same runs as Ray tasks (train.distributed)
    python -m train.experiments table --out docs/learned_table.md
    python -m train.experiments curves --out-dir docs/figures

``run`` skips runs whose ``run.json`` says they finished (exit status 0, ``final_model.zip``
present). ``table`` flies each finished run's best model (``eval/best_model.zip``, chosen by the
training's seeded evaluations, whose seeds ``training.eval_seed`` keeps apart from the table's;
else ``final_model.zip``) with ``uav-evaluate --agent sb3:...`` on the evaluation seeds of the
classical agents (``evaluation.seed`` on, ``evaluation.episodes`` episodes), and the classical
agents on the same, and writes one Markdown table: per environment, evaluation set, algorithm and
variant the success count, the RMS and largest position error after the settling time (pooled over
the episodes of all seeds), the collisions, the return, the budget and the wall time of a run.
Each evaluation is kept as JSON in the run folder (``table_<set>.json``) and flown again only when
the model is newer. ``curves`` plots the seeded evaluations' mean return against the training
steps (mean and range over the seeds) per environment, algorithm and variant.

Bad input (a missing or malformed grid file, an unknown key, variant or environment) is one line
on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np
import yaml

DEFAULT_GRID = Path(__file__).with_name("experiments.yaml")
RUN_RECORD = "run.json"
GRID_KEYS = {"root", "hyperparams", "training", "evaluation", "variants", "experiments", "furnished_corners"}
EXPERIMENT_KEYS = {"env", "algos", "seeds", "variants", "timesteps", "classical", "env_kwargs", "eval_sets"}
TRAINING_OPTIONS = {
    "eval_freq": "--eval-freq",
    "eval_episodes": "--eval-episodes",
    "eval_seed": "--eval-seed",
    "checkpoint_freq": "--checkpoint-freq",
    "n_envs": "--n-envs",
}


class GridError(ValueError):
    """A malformed grid file or bad option; the message names what was wrong."""


@dataclass(frozen=True)
class EvalSet:
    """Where a run is scored: one label, one or several plans, the same seeds for every agent.

    Attributes:
        label: name of the set in the table and in the JSON file names.
        env_kwargs: ``gymnasium.make`` keywords of every evaluation in the set (over the
            experiment's ``env_kwargs``).
        plans: floor plans (files or packaged names), each flown on the seeds; ``()`` for the
            environment's own plan.
        episodes: episodes per plan (from the evaluation seed); ``None`` for the grid's.
    """

    label: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    plans: tuple[str, ...] = ()
    episodes: int | None = None

    def kwargs_list(self, base: Mapping[str, Any]) -> list[dict[str, Any]]:
        """The ``gymnasium.make`` keywords of each evaluation of the set."""
        merged = {**base, **self.env_kwargs}
        if not self.plans:
            return [merged]
        return [{**merged, "floor_plan": plan} for plan in self.plans]


@dataclass(frozen=True)
class RunSpec:
    """One training run of the grid.

    Attributes:
        env_id: Gymnasium id.
        algo: algorithm name.
        seed: training seed.
        variant: variant name (a key of the grid's ``variants``).
        timesteps: budget in policy decisions.
        folder: run folder.
        argv: the ``python -m train.train`` arguments.
    """

    env_id: str
    algo: str
    seed: int
    variant: str
    timesteps: int
    folder: Path
    argv: tuple[str, ...]

    def command_line(self) -> str:
        """The shell command of the run."""
        return " ".join(["python -m train.train", *(_quote(a) for a in self.argv)])


@dataclass(frozen=True)
class Experiment:
    """One environment's runs and its classical agents (an entry of ``experiments``)."""

    env_id: str
    algos: tuple[str, ...]
    seeds: tuple[int, ...]
    variants: tuple[str, ...]
    timesteps: dict[tuple[str, str], int]
    classical: tuple[str, ...]
    env_kwargs: dict[str, Any]
    eval_sets: tuple[EvalSet, ...]


@dataclass(frozen=True)
class Grid:
    """The whole grid file (``train/experiments.yaml``)."""

    root: Path
    hyperparams: Path | None
    training: dict[str, int]
    episodes: int
    eval_seed: int
    duration: float | None
    variants: dict[str, Variant]
    experiments: tuple[Experiment, ...]
    corner_dir: Path | None = None
    corner_seeds: tuple[int, ...] = ()

    def corner_files(self) -> list[tuple[int, Path]]:
        """The generated corners of ``furnished_corners``: ``(p, dir/furnished_corner_<p>.yaml)``."""
        if self.corner_dir is None:
            return []
        return [(p, self.corner_dir / f"furnished_corner_{p}.yaml") for p in self.corner_seeds]

    def write_plans(self) -> list[Path]:
        """Write the generated corners that are not there yet (``generate_furnished_corner(p)``).

        Returns:
            The files written.
        """
        from uav_envs.maps import save_floor_plan
        from uav_envs.maps.generator import generate_furnished_corner

        written = []
        for p, path in self.corner_files():
            if not path.is_file():
                path.parent.mkdir(parents=True, exist_ok=True)
                save_floor_plan(generate_furnished_corner(p), path)
                written.append(path)
        return written

    def runs(self, only: Sequence[str] = ()) -> list[RunSpec]:
        """Every run of the grid in file order (seed, then variant, then algorithm per experiment).

        Args:
            only: environment ids (or their names without ``uav_envs/``) to keep; all when empty.
        """
        out = []
        for ex in self.experiments:
            if only and ex.env_id not in only and env_name(ex.env_id) not in only:
                continue
            for seed in ex.seeds:
                for variant in ex.variants:
                    for algo in ex.algos:
                        folder = self.root / env_name(ex.env_id) / variant / f"{algo}_s{seed}"
                        argv = [
                            "--env",
                            ex.env_id,
                            "--algo",
                            algo,
                            "--seed",
                            str(seed),
                            "--timesteps",
                            str(ex.timesteps[variant, algo]),
                        ]
                        for key, option in TRAINING_OPTIONS.items():
                            if key in self.training:
                                argv += [option, str(self.training[key])]
                        if self.hyperparams is not None:
                            argv += ["--hyperparams", str(self.hyperparams)]
                        if ex.env_kwargs:
                            argv += ["--env-kwargs", _json(ex.env_kwargs)]
                        spec = self.variants[variant]
                        if spec.settings:
                            argv += ["--set", _json(spec.settings)]
                        if spec.command is not None:
                            argv += ["--command", str(spec.command["wrapper"])]
                            argv += ["--command-kwargs", _json(spec.command.get("kwargs") or {})]
                        argv += ["--out", str(folder)]
                        out.append(
                            RunSpec(
                                ex.env_id,
                                algo,
                                seed,
                                variant,
                                ex.timesteps[variant, algo],
                                folder,
                                tuple(argv),
                            )
                        )
        return out


def _json(value: Any) -> str:
    """Compact JSON without spaces (one shell word)."""
    return json.dumps(value, separators=(",", ":"))


@dataclass(frozen=True)
class Variant:
    """How a variant's runs differ from the raw-stick runs.

    Attributes:
        command: the command wrapper (``train.train --command``), ``None`` for raw sticks.
        settings: settings that replace the hyperparameter file's (``train.train --set``), e.g.
            ``obs_keys`` or the training ``plans``.
    """

    command: dict[str, Any] | None = None
    settings: dict[str, Any] = field(default_factory=dict)


def env_name(env_id: str) -> str:
    """``uav_envs/QuadHover-v0`` -> ``QuadHover-v0``."""
    return env_id.split("/")[-1]


def _quote(arg: str) -> str:
    import shlex

    return shlex.quote(arg)


def _ints(value: Any, where: str) -> tuple[int, ...]:
    values = value if isinstance(value, list) else [value]
    if not values or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in values):
        raise GridError(f"{where}: expected non-negative integers, got {value!r}")
    return tuple(values)


def _strs(value: Any, where: str, allow_empty: bool = False) -> tuple[str, ...]:
    values = value if isinstance(value, list) else [value]
    if (not values and not allow_empty) or not all(isinstance(v, str) and v for v in values):
        raise GridError(f"{where}: expected names, got {value!r}")
    return tuple(values)


def _mapping(value: Any, where: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise GridError(f"{where}: expected a mapping, got {value!r}")
    return dict(value)


def _budget(value: Any, variant: str, algo: str, where: str) -> int:
    """The budget of one (variant, algorithm): an integer, or a mapping by variant or algorithm
    name (its values integers or such a mapping by the other name)."""
    for _ in range(2):
        if isinstance(value, dict):
            value = value.get(variant, value.get(algo))
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise GridError(f"{where}: expected a positive integer for {variant}/{algo}, got {value!r}")
    return value


def parse_grid(data: Any) -> Grid:
    """Check a parsed grid file (relative paths are taken from the repository root, where runs start).

    Args:
        data: the YAML document.

    Returns:
        The grid.

    Raises:
        GridError: naming the key for anything malformed or unknown.
    """
    from train.config import check_command

    if not isinstance(data, dict):
        raise GridError(
            f"the grid must be a mapping with keys {sorted(GRID_KEYS)}, got {type(data).__name__}"
        )
    unknown = sorted(set(data) - GRID_KEYS)
    if unknown:
        raise GridError(f"unknown keys {unknown}; the grid takes {sorted(GRID_KEYS)}")
    training = _mapping(data.get("training"), "training")
    bad = sorted(set(training) - set(TRAINING_OPTIONS))
    if bad:
        raise GridError(f"training: unknown keys {bad}; it takes {sorted(TRAINING_OPTIONS)}")
    for key, value in training.items():
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise GridError(f"training.{key}: expected a non-negative integer, got {value!r}")
    evaluation = _mapping(data.get("evaluation"), "evaluation")
    bad = sorted(set(evaluation) - {"episodes", "seed", "duration"})
    if bad:
        raise GridError(f"evaluation: unknown keys {bad}; it takes ['duration', 'episodes', 'seed']")
    episodes = evaluation.get("episodes", 10)
    seed = evaluation.get("seed", 1000)
    duration = evaluation.get("duration")
    if not isinstance(episodes, int) or episodes < 1:
        raise GridError(f"evaluation.episodes: expected a positive integer, got {episodes!r}")
    if not isinstance(seed, int) or seed < 0:
        raise GridError(f"evaluation.seed: expected a non-negative integer, got {seed!r}")
    if duration is not None and not (
        isinstance(duration, int | float) and math.isfinite(duration) and duration > 0
    ):
        raise GridError(f"evaluation.duration: expected a positive number of seconds, got {duration!r}")
    variants: dict[str, Variant] = {"raw": Variant()}
    for name, spec in _mapping(data.get("variants"), "variants").items():
        spec = _mapping(spec, f"variants.{name}")
        bad = sorted(set(spec) - {"command", "set"})
        if bad:
            raise GridError(f"variants.{name}: unknown keys {bad}; a variant takes 'command' and 'set'")
        try:
            command = check_command(spec.get("command"), f"variants.{name}.command")
        except ValueError as exc:
            raise GridError(str(exc)) from None
        variants[str(name)] = Variant(command, _mapping(spec.get("set"), f"variants.{name}.set"))
    entries = data.get("experiments")
    if not isinstance(entries, list) or not entries:
        raise GridError("experiments: expected a non-empty list of experiments")
    experiments = []
    for i, entry in enumerate(entries):
        where = f"experiments[{i}]"
        entry = _mapping(entry, where)
        bad = sorted(set(entry) - EXPERIMENT_KEYS)
        if bad:
            raise GridError(f"{where}: unknown keys {bad}; an experiment takes {sorted(EXPERIMENT_KEYS)}")
        if not isinstance(entry.get("env"), str):
            raise GridError(f"{where}.env: expected an environment id, got {entry.get('env')!r}")
        env_id = entry["env"]
        where = f"{where} ({env_id})"
        ex_variants = _strs(entry.get("variants", ["raw"]), f"{where}.variants")
        missing = sorted(set(ex_variants) - set(variants))
        if missing:
            raise GridError(f"{where}.variants: unknown {missing}; the grid defines {sorted(variants)}")
        ex_algos = _strs(entry.get("algos"), f"{where}.algos")
        budgets = {
            (v, a): _budget(entry.get("timesteps"), v, a, f"{where}.timesteps")
            for v in ex_variants
            for a in ex_algos
        }
        sets = []
        for j, item in enumerate(entry.get("eval_sets") or [{"label": "default"}]):
            item = _mapping(item, f"{where}.eval_sets[{j}]")
            bad = sorted(set(item) - {"label", "env_kwargs", "plans", "episodes"})
            if bad or not isinstance(item.get("label"), str):
                raise GridError(
                    f"{where}.eval_sets[{j}]: needs a label (and env_kwargs, plans, episodes), got {item!r}"
                )
            plans = _strs(item.get("plans") or [], f"{where}.eval_sets[{j}].plans", allow_empty=True)
            n = item.get("episodes")
            if n is not None and (not isinstance(n, int) or isinstance(n, bool) or n < 1):
                raise GridError(f"{where}.eval_sets[{j}].episodes: expected a positive integer, got {n!r}")
            kw = _mapping(item.get("env_kwargs"), f"{where}.eval_sets[{j}].env_kwargs")
            sets.append(EvalSet(item["label"], kw, plans, n))
        experiments.append(
            Experiment(
                env_id=env_id,
                algos=ex_algos,
                seeds=_ints(entry.get("seeds", [0]), f"{where}.seeds"),
                variants=ex_variants,
                timesteps=budgets,
                classical=_strs(entry.get("classical") or [], f"{where}.classical", allow_empty=True),
                env_kwargs=_mapping(entry.get("env_kwargs"), f"{where}.env_kwargs"),
                eval_sets=tuple(sets),
            )
        )
    corners = _mapping(data.get("furnished_corners"), "furnished_corners")
    bad = sorted(set(corners) - {"dir", "seeds"})
    if bad:
        raise GridError(f"furnished_corners: unknown keys {bad}; it takes 'dir' and 'seeds'")
    corner_seeds = _ints(corners.get("seeds", []), "furnished_corners.seeds") if corners else ()
    hp = data.get("hyperparams")
    return Grid(
        root=Path(str(data.get("root", "runs/grid"))),
        hyperparams=None if hp is None else Path(str(hp)),
        training={k: int(v) for k, v in training.items()},
        episodes=int(episodes),
        eval_seed=int(seed),
        duration=None if duration is None else float(duration),
        variants=variants,
        experiments=tuple(experiments),
        corner_dir=Path(str(corners["dir"])) if corners.get("dir") else None,
        corner_seeds=corner_seeds,
    )


def load_grid(path: str | Path = DEFAULT_GRID) -> Grid:
    """Read and check a grid file.

    Raises:
        GridError: for a missing, unreadable or malformed file, naming it.
    """
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise GridError(
            f"{p}: cannot read it ({(str(exc).splitlines() or [type(exc).__name__])[0]})"
        ) from None
    try:
        return parse_grid(data)
    except GridError as exc:
        raise GridError(f"{p}: {exc}") from None


# --- running ----------------------------------------------------------------------------------


def read_record(folder: str | Path) -> dict[str, Any] | None:
    """The ``run.json`` of a run folder, or ``None``."""
    path = Path(folder) / RUN_RECORD
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return record if isinstance(record, dict) else None


def run_status(folder: str | Path) -> str:
    """``"done"`` (exit status 0 and a final model), ``"failed"``, or ``"missing"``."""
    record = read_record(folder)
    if record is None:
        return "missing"
    ok = record.get("returncode") == 0 and (Path(folder) / "final_model.zip").is_file()
    return "done" if ok else "failed"


def _load() -> float:
    try:
        return float(os.getloadavg()[0])
    except OSError:  # pragma: no cover - platforms without a load average
        return float("nan")


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def train_run(spec: RunSpec, in_process: bool = False, nice: int = 0) -> dict[str, Any]:
    """Train one run and write its ``run.json``.

    Args:
        spec: the run.
        in_process: call ``train.train.main`` here instead of a ``python -m train.train`` process.
        nice: niceness added to the training process (not in process).

    Returns:
        The record written: ``started``, ``finished`` (UTC), ``wall_s``, ``returncode``,
        ``load_start``, ``load_end`` (one-minute load average), ``timesteps``, ``command``.
    """
    started, load0, t0 = _now(), _load(), time.perf_counter()
    spec.folder.mkdir(parents=True, exist_ok=True)
    if in_process:
        from train.train import main as train_main

        try:
            code = train_main([*spec.argv, "--no-progress", "-v", "0"])
        except Exception as exc:  # a crash of one run must not stop the grid; the record says so
            print(f"{spec.folder}: {type(exc).__name__}: {exc}", file=sys.stderr)
            code = 1
    else:
        prefix = ["nice", "-n", str(nice)] if nice else []
        with open(spec.folder.with_suffix(".log"), "w") as log:
            code = subprocess.call(
                [*prefix, sys.executable, "-m", "train.train", *spec.argv, "--no-progress", "-v", "1"],
                stdout=log,
                stderr=subprocess.STDOUT,
            )
    record = {
        "started": started,
        "finished": _now(),
        "wall_s": round(time.perf_counter() - t0, 1),
        "returncode": int(code),
        "load_start": load0,
        "load_end": _load(),
        "timesteps": spec.timesteps,
        "command": spec.command_line(),
    }
    (spec.folder / RUN_RECORD).write_text(json.dumps(record) + "\n")
    return record


def stop_deadline(stop_at: str, now: datetime) -> datetime:
    """The first time at or after ``now`` whose UTC clock reads ``stop_at``.

    A chain started at 22:58 with ``--stop-at 00:55`` stops launching runs at 00:55 the next day,
    not at once; a time already passed today means the same time tomorrow.

    Args:
        stop_at: ``HH:MM``, 00:00 to 23:59.
        now: a timezone-aware time, the chain's start.

    Returns:
        The deadline, timezone-aware (UTC), within 24 hours after ``now``.

    Raises:
        GridError: for anything but ``HH:MM`` with hours 0-23 and minutes 0-59.
    """
    hours, sep, minutes = stop_at.partition(":")
    if not (sep and len(hours) == 2 and len(minutes) == 2 and hours.isdigit() and minutes.isdigit()):
        raise GridError(f"--stop-at: expected HH:MM, got {stop_at!r}")
    if int(hours) > 23 or int(minutes) > 59:
        raise GridError(f"--stop-at: {stop_at!r} is not a time of day (00:00 to 23:59)")
    now = now.astimezone(UTC)
    deadline = now.replace(hour=int(hours), minute=int(minutes), second=0, microsecond=0)
    if deadline < now.replace(second=0, microsecond=0):
        deadline += timedelta(days=1)
    return deadline


def run_grid(
    grid: Grid,
    only: Sequence[str] = (),
    in_process: bool = False,
    nice: int = 0,
    stop_at: str | None = None,
    say: Callable[[str], None] = print,
) -> list[dict[str, Any]]:
    """Train the runs that are not done, one at a time, in file order.

    Args:
        grid: the grid.
        only: environment ids to keep (all when empty).
        in_process: see :func:`train_run`.
        nice: see :func:`train_run`.
        stop_at: ``HH:MM`` (UTC): launch no run at or after this time's next occurrence from the
            call (:func:`stop_deadline`; past midnight when the time is earlier than now).
        say: where the one line per run goes.

    Returns:
        The records of the runs trained now.
    """
    records = []
    deadline = None if stop_at is None else stop_deadline(stop_at, datetime.now(UTC))
    for spec in grid.runs(only):
        if run_status(spec.folder) == "done":
            continue
        if deadline is not None and datetime.now(UTC) >= deadline:
            say(f"stop: it is {deadline:%Y-%m-%d %H:%M} UTC or later")
            break
        record = train_run(spec, in_process=in_process, nice=nice)
        say(
            f"{spec.folder}: exit {record['returncode']}, {record['wall_s']:.0f} s, "
            f"load {record['load_start']:.1f}"
        )
        records.append(record)
    return records


def _train_in(cwd: str, spec: RunSpec) -> dict[str, Any]:
    """A Ray task: :func:`train_run` in process, from the driver's working folder (relative paths)."""
    os.chdir(cwd)
    return train_run(spec, in_process=True)


def run_grid_ray(grid: Grid, only: Sequence[str] = (), address: str | None = None) -> list[dict[str, Any]]:
    """Train the runs that are not done as Ray tasks of one CPU each (:mod:`train.distributed`).

    Each task is :func:`train_run` in process on the node that runs it, started in the driver's
    working folder, so the grid's relative paths (root, hyperparameter file, plans) mean the same
    on every node: on a cluster, run the driver from a checkout on storage all nodes share.

    Returns:
        The records of the runs trained, in grid order.
    """
    from train.distributed import connect, require_ray_extra

    require_ray_extra()
    import ray

    connect(address)
    pending = [s for s in grid.runs(only) if run_status(s.folder) != "done"]
    task: Any = ray.remote(num_cpus=1)(_train_in)
    return list(ray.get([task.remote(os.getcwd(), s) for s in pending]))


# --- the table ---------------------------------------------------------------------------------


def pooled_errors(episodes: Sequence[Mapping[str, Any]]) -> tuple[float | None, float | None]:
    """RMS and largest position error pooled over episodes of ``uav-evaluate`` reports.

    Each episode's RMS covers its ``n_settled`` samples from the settling time on; the pooled RMS
    is ``sqrt(sum n_i rms_i^2 / sum n_i)``. Episodes without settled samples are left out.

    Returns:
        ``(rms, max)`` in metres, ``None`` where no episode has settled samples.
    """
    num = den = 0.0
    peak: float | None = None
    for e in episodes:
        n, rms, mx = e.get("n_settled") or 0, e.get("rms_position_error_m"), e.get("max_position_error_m")
        if n and isinstance(rms, int | float) and math.isfinite(rms):
            num += n * float(rms) ** 2
            den += n
        if isinstance(mx, int | float) and math.isfinite(mx):
            peak = float(mx) if peak is None else max(peak, float(mx))
    return (math.sqrt(num / den) if den else None), peak


def _fmt(value: float | None, digits: int = 3) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _minutes(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    whole = round(seconds)
    return f"{whole // 60} min {whole % 60:02d} s"


@dataclass
class Row:
    """One table row: an agent (a learned cell pooled over its seeds, or a classical agent)."""

    env: str
    eval_set: str
    agent: str
    variant: str
    measures: str
    reports: list[dict[str, Any]]
    runs: int = 0
    budget: int | None = None
    wall_s: list[float] = field(default_factory=list)
    #: For each of ``reports``, the run it scores (its index among the cell's runs); a run scored
    #: on several plans has one report per plan. Empty: one report per run.
    report_runs: list[int] = field(default_factory=list)

    def per_run_rms(self) -> list[float]:
        """The pooled RMS position error of each run over all its reports (plans) [m]."""
        if self.runs <= 1:
            return []
        owners = self.report_runs or list(range(len(self.reports)))
        by_run: dict[int, list[dict[str, Any]]] = {}
        for owner, report in zip(owners, self.reports, strict=True):
            by_run.setdefault(owner, []).extend(report["episodes"])
        found = (pooled_errors(episodes)[0] for episodes in by_run.values())
        return [x for x in found if x is not None]

    def markdown(self) -> str:
        """The row in the table's column order."""
        eps = [e for r in self.reports for e in r["episodes"]]
        n = len(eps)
        success = sum(bool(e.get("success")) for e in eps)
        collisions = sum(bool(e.get("collision")) for e in eps)
        rms, peak = pooled_errors(eps)
        returns = [float(e["return"]) for e in eps if isinstance(e.get("return"), int | float)]
        seeds = sorted({int(e["seed"]) for e in eps})
        seed_text = f"{min(seeds)}-{max(seeds)}" if seeds else "-"
        spread = self.per_run_rms()
        rms_text = _fmt(rms) + (f" ({_fmt(min(spread))}-{_fmt(max(spread))})" if len(spread) > 1 else "")
        wall = float(np.median(self.wall_s)) if self.wall_s else None
        return (
            f"| {self.env} | {self.eval_set} | {self.agent} | {self.variant} | {self.measures} | "
            f"{self.runs or '-'} | {self.budget if self.budget is not None else '-'} | {_minutes(wall)} | "
            f"{n} ({seed_text}) | {success}/{n} | {rms_text} | {_fmt(peak)} | {collisions}/{n} | "
            f"{_fmt(float(np.mean(returns)) if returns else None, 2)} |"
        )


TABLE_HEADER = (
    "| environment | evaluated on | agent | variant | measures | runs (seeds) | budget [decisions] "
    "| wall time per run (median) | episodes (seeds) | success | RMS error [m] (range over runs) "
    "| max error [m] | collisions | return (mean) |"
)


def _evaluate(argv: list[str], out: Path) -> dict[str, Any]:
    import contextlib

    from baselines.evaluate import main as uav_evaluate

    with contextlib.redirect_stdout(sys.stderr):  # its episode table; the Markdown table is ours
        code = uav_evaluate([*argv, "--json", str(out), "--no-progress"])
    if code != 0:
        raise GridError(f"uav-evaluate {' '.join(argv)} exited with {code}")
    report: dict[str, Any] = json.loads(out.read_text())
    return report


def _fresh(json_path: Path, source: Path | None, argv: list[str]) -> dict[str, Any] | None:
    """A kept evaluation, if it was made with the same arguments and after ``source`` changed."""
    if not json_path.is_file():
        return None
    if source is not None and json_path.stat().st_mtime < source.stat().st_mtime:
        return None
    try:
        report = json.loads(json_path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return report if report.get("uav_evaluate_argv") == argv else None


def evaluate_cached(argv: list[str], out: Path, source: Path | None = None) -> dict[str, Any]:
    """``uav-evaluate`` with ``argv``, kept as JSON at ``out`` (flown again when stale)."""
    kept = _fresh(out, source, argv)
    if kept is not None:
        return kept
    out.parent.mkdir(parents=True, exist_ok=True)
    report = _evaluate(argv, out)
    report["uav_evaluate_argv"] = argv
    out.write_text(json.dumps(report, indent=1) + "\n")
    return report


def best_model(folder: Path) -> Path:
    """The run's best model by its seeded evaluations, else its final model."""
    best = folder / "eval" / "best_model.zip"
    return best if best.is_file() else folder / "final_model.zip"


def _eval_argv(
    grid: Grid, env_id: str, agent: str, kwargs: Mapping[str, Any], episodes: int | None = None
) -> list[str]:
    argv = [
        "--env",
        env_id,
        "--agent",
        agent,
        "--episodes",
        str(episodes or grid.episodes),
        "--seed",
        str(grid.eval_seed),
    ]
    if kwargs:
        argv += ["--env-kwargs", json.dumps(dict(kwargs), sort_keys=True)]
    if grid.duration is not None:
        argv += ["--duration", str(grid.duration)]
    return argv


def table_rows(grid: Grid, only: Sequence[str] = (), say: Callable[[str], None] = print) -> list[Row]:
    """Evaluate every finished run and the classical agents; one :class:`Row` per agent and set."""
    rows: list[Row] = []
    specs = [s for s in grid.runs(only) if run_status(s.folder) == "done"]
    # A classical agent listed by several experiments of one environment (one per variant group)
    # is one row per evaluation set, not one per experiment.
    scored: set[tuple[str, str, str, str, int | None]] = set()
    for ex in grid.experiments:
        if only and ex.env_id not in only and env_name(ex.env_id) not in only:
            continue
        for es in ex.eval_sets:
            kwargs_list = es.kwargs_list(ex.env_kwargs)
            for variant in ex.variants:
                for algo in ex.algos:
                    cell = [s for s in specs if (s.env_id, s.variant, s.algo) == (ex.env_id, variant, algo)]
                    if not cell:
                        continue
                    row = Row(env_name(ex.env_id), es.label, algo.upper(), variant, "-", [], runs=len(cell))
                    row.budget = cell[0].timesteps
                    for index, spec in enumerate(cell):
                        model = best_model(spec.folder)
                        record = read_record(spec.folder) or {}
                        if isinstance(record.get("wall_s"), int | float):
                            row.wall_s.append(float(record["wall_s"]))
                        for k, kw in enumerate(kwargs_list):
                            argv = [
                                *_eval_argv(grid, ex.env_id, f"sb3:{model}", kw, es.episodes),
                                "--algo",
                                algo,
                            ]
                            name = f"table_{es.label}" + (f"_{k}" if len(kwargs_list) > 1 else "") + ".json"
                            report = evaluate_cached(argv, spec.folder / name, model)
                            row.measures = str(report.get("measures", "-"))
                            row.reports.append(report)
                            row.report_runs.append(index)
                        say(f"{spec.folder}: scored on {es.label}")
                    rows.append(row)
            for agent in ex.classical:
                key = (ex.env_id, es.label, agent, json.dumps(kwargs_list, sort_keys=True), es.episodes)
                if key in scored:
                    continue
                scored.add(key)
                row = Row(env_name(ex.env_id), es.label, agent, "classical", "-", [])
                for k, kw in enumerate(kwargs_list):
                    argv = _eval_argv(grid, ex.env_id, agent, kw, es.episodes)
                    name = f"{agent}_{es.label}" + (f"_{k}" if len(kwargs_list) > 1 else "") + ".json"
                    report = evaluate_cached(argv, grid.root / "classical" / env_name(ex.env_id) / name)
                    row.measures = str(report.get("measures", "-"))
                    row.reports.append(report)
                say(f"{agent}: scored on {env_name(ex.env_id)} {es.label}")
                rows.append(row)
    return rows


def format_table(rows: Sequence[Row], grid: Grid) -> str:
    """The Markdown table of the rows, with a line on the evaluation seeds."""
    lines = [
        f"Evaluation: `uav-evaluate`, {grid.episodes} episodes per run and plan from seed {grid.eval_seed}; "
        "learned runs with their best model (by the training's seeded evaluations).",
        "",
        TABLE_HEADER,
        "|" + "---|" * (TABLE_HEADER.count(" | ") + 1),
    ]
    lines += [r.markdown() for r in rows]
    return "\n".join(lines) + "\n"


def status_table(grid: Grid, only: Sequence[str] = ()) -> str:
    """One Markdown row per run: status, budget, wall time, start and load."""
    lines = [
        "| run folder | status | budget [decisions] | wall time | started (UTC) | load at start |",
        "|---|---|---|---|---|---|",
    ]
    for spec in grid.runs(only):
        record = read_record(spec.folder) or {}
        wall = record.get("wall_s")
        load = record.get("load_start")
        lines.append(
            f"| {spec.folder} | {run_status(spec.folder)} | {spec.timesteps} | "
            f"{_minutes(float(wall)) if isinstance(wall, int | float) else '-'} | "
            f"{record.get('started', '-')} | "
            f"{_fmt(float(load), 1) if isinstance(load, int | float) else '-'} |"
        )
    return "\n".join(lines) + "\n"


# --- the curves --------------------------------------------------------------------------------


@dataclass(frozen=True)
class SeedCurves:
    """Evaluation return against training steps over the seeds of one cell.

    Attributes:
        timesteps: the evaluation points every seed has, shape ``(n,)`` [policy decisions].
        mean, low, high: mean, minimum and maximum over the seeds of each seed's mean evaluation
            return, shape ``(n,)``.
        seeds: number of seeds.
    """

    timesteps: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    seeds: int


def combine_seeds(curves: Sequence[tuple[np.ndarray, np.ndarray]]) -> SeedCurves:
    """Combine per-seed curves ``(timesteps, mean return)`` on the evaluation points all share.

    Raises:
        ValueError: for no curves, or curves without a common point.
    """
    if not curves:
        raise ValueError("no curves to combine")
    common = set(np.asarray(curves[0][0]).tolist())
    for t, _ in curves[1:]:
        common &= set(np.asarray(t).tolist())
    if not common:
        raise ValueError("the seeds' evaluations share no training step")
    steps = np.array(sorted(common))
    table = np.array(
        [
            [dict(zip(np.asarray(t).tolist(), np.asarray(r).tolist(), strict=True))[s] for s in steps]
            for t, r in curves
        ]
    )
    return SeedCurves(steps, table.mean(axis=0), table.min(axis=0), table.max(axis=0), len(curves))


def read_eval_curve(folder: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """``(timesteps, mean return over the episodes)`` of a run's ``eval/evaluations.npz``, or ``None``."""
    path = folder / "eval" / "evaluations.npz"
    if not path.is_file():
        return None
    with np.load(path) as data:
        return np.asarray(data["timesteps"]), np.asarray(data["results"], dtype=float).mean(axis=1)


def grid_curves(grid: Grid, only: Sequence[str] = ()) -> dict[str, dict[tuple[str, str], SeedCurves]]:
    """Per environment name, per ``(algo, variant)``: the seeds' curves of the finished runs."""
    out: dict[str, dict[tuple[str, str], SeedCurves]] = {}
    cells: dict[tuple[str, str, str], list[tuple[np.ndarray, np.ndarray]]] = {}
    for spec in grid.runs(only):
        if run_status(spec.folder) != "done":
            continue
        curve = read_eval_curve(spec.folder)
        if curve is not None:
            cells.setdefault((env_name(spec.env_id), spec.algo, spec.variant), []).append(curve)
    for (env, algo, variant), curves in cells.items():
        out.setdefault(env, {})[(algo, variant)] = combine_seeds(curves)
    return out


def plot_curves(curves: Mapping[tuple[str, str], SeedCurves], out: Path, title: str) -> None:
    """One figure: a line (mean over seeds) and a band (range over seeds) per algorithm and variant."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for (algo, variant), c in sorted(curves.items()):
        (line,) = ax.plot(
            c.timesteps,
            c.mean,
            marker="o",
            ms=3,
            label=f"{algo.upper()} {variant} ({c.seeds} seed{'s' if c.seeds > 1 else ''})",
        )
        if c.seeds > 1:
            ax.fill_between(c.timesteps, c.low, c.high, color=line.get_color(), alpha=0.2)
    ax.set_xlabel("training steps (policy decisions)")
    ax.set_ylabel("evaluation return (mean over episodes)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)


# --- command line ------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m train.experiments``."""
    parser = argparse.ArgumentParser(prog="python -m train.experiments", description=__doc__.split("\n")[0])
    parser.add_argument("action", choices=("status", "plans", "run", "table", "curves"), help="what to do")
    parser.add_argument(
        "--grid", default=str(DEFAULT_GRID), help="grid file (default train/experiments.yaml)"
    )
    parser.add_argument("--only", action="append", default=[], metavar="ENV", help="only this environment")
    parser.add_argument("--out", help="table: Markdown file to write (also printed)")
    parser.add_argument("--out-dir", default="docs/figures", help="curves: folder of the PNGs")
    parser.add_argument("--in-process", action="store_true", help="run: train in this process")
    parser.add_argument("--nice", type=int, default=0, help="run: niceness of each training process")
    parser.add_argument("--stop-at", help="run: launch no run at or after this UTC time, HH:MM")
    parser.add_argument("--ray", action="store_true", help="run: the runs as Ray tasks (train.distributed)")
    parser.add_argument("--address", help="run --ray: Ray address (else RAY_ADDRESS, else a local instance)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; 0 on success, 2 on bad input."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        grid = load_grid(args.grid)
        known = {e.env_id for e in grid.experiments} | {env_name(e.env_id) for e in grid.experiments}
        bad = sorted(set(args.only) - known)
        if bad:
            raise GridError(
                f"--only {bad}: not in the grid; it has {sorted(e.env_id for e in grid.experiments)}"
            )
        if args.stop_at is not None:
            stop_deadline(args.stop_at, datetime.now(UTC))  # refuses a malformed time up front
        if args.action in ("plans", "run", "table"):
            for path in grid.write_plans():
                print(f"wrote {path}", file=sys.stderr)
        if args.action == "status":
            print(status_table(grid, args.only), end="")
        elif args.action == "plans":
            pass
        elif args.action == "run":
            if args.ray:
                try:
                    records = run_grid_ray(grid, args.only, args.address)
                except ValueError as exc:  # the missing extra, a bad address
                    raise GridError(str(exc)) from None
                for record in records:
                    print(json.dumps(record))
            else:
                run_grid(grid, args.only, args.in_process, args.nice, args.stop_at)
        elif args.action == "table":
            text = format_table(table_rows(grid, args.only, say=lambda s: print(s, file=sys.stderr)), grid)
            if args.out:
                Path(args.out).parent.mkdir(parents=True, exist_ok=True)
                Path(args.out).write_text(text)
            print(text, end="")
        else:
            found = grid_curves(grid, args.only)
            if not found:
                raise GridError("curves: no finished run with seeded evaluations")
            for env, curves in sorted(found.items()):
                out = Path(args.out_dir) / f"learning_{env}.png"
                plot_curves(curves, out, env)
                print(out)
    except GridError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
