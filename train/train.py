"""Train a stable-baselines3 agent on a registered environment.

::

    python -m train.train --env uav_envs/QuadHover-v0 --algo ppo --timesteps 200000 --n-envs 2 \
        --seed 0 --out runs/quadhover_ppo

Hyperparameters come from ``train/hyperparams.yaml`` (defaults per algorithm, overrides per
environment id); the command-line options override the file. The output folder receives:

* ``final_model.zip`` and ``final_model_vecnormalize.pkl`` (observation/reward statistics);
* ``best_model.zip`` (and its statistics), the best policy of the seeded evaluations;
* ``checkpoints/rl_model_<steps>_steps.zip`` with ``rl_model_vecnormalize_<steps>_steps.pkl``;
* ``train.monitor.csv``, the training episodes (``VecMonitor``);
* ``eval/evaluations.npz``, the seeded evaluations (see :class:`train.callbacks.SeededEvalCallback`);
* ``tb/``, TensorBoard logs (``tensorboard --logdir DIR/tb``);
* ``config.yaml``, the resolved settings and the command line.

Bad input (a missing hyperparameter file, an output folder that cannot be written, a negative
seed or frequency, no ``train`` extra installed, environment keywords or wrapper arguments the
environment refuses, a NaN or negative learning rate) is one line on stderr and exit status 2,
before anything is built: the environment is built once in this process before the worker
processes start. Arguments the algorithm itself refuses are reported the same way once the
model has failed to build; nothing is written into the output folder before the environments
and the model are built, so a run that fails on its settings leaves a previous run's files there
as they were. Once training starts, the folder is the new run's (its ``config.yaml`` and episode
log at once, its models as they are saved): an interrupted run leaves its own partial files.

Steps are SB3 timesteps, policy decisions (``action_repeat`` control steps each), in the
options, the progress bar and the printed evaluations alike.

The policy can act through a command wrapper of :mod:`baselines.wrappers` (``--command``, the
file's ``command``) and see through its observation wrappers (``--observation
CornerEstimatedState,LaserFeatures``, ``--observation-kwargs``, the file's ``observation``). The
stack, innermost first: the registered environment, the command wrapper, the observation wrappers
in their order, the action repeat, ``obs_keys``, ``delta_keys``, the frame stack, ``VecNormalize``
(:class:`train.envs.EnvSettings`); ``config.yaml`` records both settings and the ``sb3:`` agent of
``uav-evaluate`` replays them in that order.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml

from train.config import (
    DEFAULT_HYPERPARAMS,
    RunConfig,
    algorithm_classes,
    build_algo_kwargs,
    load_hyperparams,
)
from train.config import resolve as resolve_config

#: The modules of the ``train`` extra (``pip install -e ".[train]"``).
TRAIN_EXTRA = ("stable_baselines3", "torch", "tensorboard")
#: Largest seed: numpy seeds are below 2**32 and copy ``k`` of the environment gets ``seed + k``.
MAX_SEED = 2**32 - 1


class TrainInputError(ValueError):
    """Bad command-line input of ``python -m train.train``; the message names the option."""


def require_train_extra() -> None:
    """Check that the ``train`` extra is installed.

    Raises:
        TrainInputError: Naming the extra and the first missing module.
    """
    for name in TRAIN_EXTRA:
        try:
            importlib.import_module(name)
        except ImportError:
            raise TrainInputError(
                f"training needs the 'train' extra ({', '.join(TRAIN_EXTRA)}); {name} is not installed: "
                'pip install torch==2.13.0 && pip install -e ".[train]"'
            ) from None


def check_output_folder(out: Path) -> None:
    """Check that ``out`` can be created and written before training starts.

    Raises:
        TrainInputError: Naming the folder and why not.
    """
    if out.exists() and not out.is_dir():
        raise TrainInputError(f"--out {out}: is a file, not a folder")
    probe = out / ".write_test"
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise TrainInputError(f"--out {out}: cannot write there ({exc.strerror or exc})") from None


def choose_policy(config: RunConfig, observation_space: gym.Space) -> str:
    """The SB3 policy name: the configured one, or by the observation space for ``"auto"``.

    Args:
        config: the run's configuration.
        observation_space: the environment's observation space.

    Returns:
        ``MultiInputPolicy`` for a ``Dict`` space, ``CnnPolicy`` for an image ``Box``, else ``MlpPolicy``
        (when ``config.policy`` is ``"auto"``); otherwise ``config.policy``.
    """
    if config.policy != "auto":
        return config.policy
    if isinstance(observation_space, gym.spaces.Dict):
        return "MultiInputPolicy"
    from stable_baselines3.common.preprocessing import is_image_space

    return "CnnPolicy" if is_image_space(observation_space) else "MlpPolicy"


def train(
    config: RunConfig,
    out: str | Path,
    seed: int = 0,
    progress: bool = True,
    verbose: int = 0,
    torch_threads: int | None = 1,
    command: str | None = None,
    vectorization: str = "subproc",
) -> Any:
    """Train one agent and save it with its statistics, logs and checkpoints under ``out``.

    Args:
        config: resolved configuration (:func:`train.config.resolve`).
        out: output folder (created).
        seed: seed of the algorithm and of the training environments (copy ``k`` gets ``seed + k``).
        progress: show a tqdm progress bar.
        verbose: SB3 verbosity (0: quiet, 1: training statistics); 1 also prints each evaluation.
        torch_threads: CPU threads for torch; ``None`` keeps torch's default. One thread is fastest
            for the small networks here.
        command: the command line, recorded in ``config.yaml`` as ``command_line`` (the key
            ``command`` names a command wrapper, :mod:`baselines.agents.sb3`).
        vectorization: how the training copies run (:func:`train.envs.make_vec_env`):
            ``"subproc"`` (worker processes, the default) or ``"native"`` (the vehicles of one
            :class:`uav_envs.vector.UavVectorEnv` in this process, with ``obs_keys``,
            ``delta_keys`` and the action repeat computed across the vehicles; no frame stack,
            command wrapper, ``observation`` wrappers or per-copy plans).

    Returns:
        The trained model.

    Raises:
        TrainInputError: if the algorithm refuses its settings (naming them and what it said);
            nothing has been written into ``out`` then.
    """
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from train.callbacks import SeededEvalCallback, TqdmCallback
    from train.envs import RUN_CONFIG_NAME, VECNORMALIZE_SUFFIX, make_vec_env, open_monitor_log

    if torch_threads is not None:
        torch.set_num_threads(torch_threads)
    out = Path(out)
    record: dict[str, Any] = {
        "command_line": command,
        "seed": seed,
        "vectorization": vectorization,
        **asdict(config),
    }
    algo_class = algorithm_classes()[config.algo]
    algo_kwargs = build_algo_kwargs(config.algo_kwargs)
    gamma = float(algo_kwargs.get("gamma", 0.99))

    # Nothing is written into ``out`` until the environments and the model are built: a run that
    # fails there leaves the files of a previous run in that folder (its config.yaml, which the
    # sb3: agent reads to rebuild the saved model's wrappers, and its episode log) as they were.
    settings = config.env_settings()
    venv = make_vec_env(
        settings,
        config.n_envs,
        seed,
        monitor_path=None,
        normalize=config.normalize,
        gamma=gamma,
        vectorization=vectorization,
        copies=config.copy_settings() if config.plans else None,
    )
    eval_env = None
    try:
        eval_env = config.eval_settings().make() if config.eval_freq > 0 else None
        try:
            model = algo_class(
                choose_policy(config, venv.observation_space),
                venv,
                seed=seed,
                verbose=verbose,
                tensorboard_log=str(out / "tb"),
                device="cpu",
                **algo_kwargs,
            )
        except (ValueError, TypeError, AssertionError) as exc:  # SB3 asserts some of its arguments
            raise TrainInputError(
                f"{config.env_id}/{config.algo}: {algo_class.__name__} refused its settings "
                f"({type(exc).__name__}: {exc})"
            ) from exc
        out.mkdir(parents=True, exist_ok=True)
        (out / RUN_CONFIG_NAME).write_text(yaml.safe_dump(record, sort_keys=False))
        open_monitor_log(venv, out / "train")
        callbacks: list[Any] = []
        if config.checkpoint_freq > 0:
            callbacks.append(
                CheckpointCallback(
                    save_freq=max(config.checkpoint_freq // config.n_envs, 1),
                    save_path=str(out / "checkpoints"),
                    save_vecnormalize=config.normalize is not None,
                )
            )
        if eval_env is not None:
            seeds = [config.eval_seed + i for i in range(config.n_eval_episodes)]
            callbacks.append(
                SeededEvalCallback(eval_env, seeds, config.eval_freq, log_dir=out / "eval", verbose=verbose)
            )
        if progress:
            callbacks.append(TqdmCallback(config.n_timesteps))
        start = time.perf_counter()
        model.learn(
            total_timesteps=config.n_timesteps,
            callback=CallbackList(callbacks),
            tb_log_name=f"{config.algo}",
        )
        elapsed = time.perf_counter() - start
        model.save(out / "final_model.zip")
        stats = model.get_vec_normalize_env()
        if stats is not None:
            stats.save(str(out / ("final_model" + VECNORMALIZE_SUFFIX)))
        if verbose:
            print(f"trained {model.num_timesteps} steps in {elapsed:.0f} s; saved {out / 'final_model.zip'}")
    finally:
        venv.close()
        if eval_env is not None:
            eval_env.close()
    return model


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m train.train``."""
    parser = argparse.ArgumentParser(prog="python -m train.train", description=__doc__.split("\n")[0])
    parser.add_argument("--env", required=True, help="registered Gymnasium id, e.g. uav_envs/QuadHover-v0")
    parser.add_argument("--algo", required=True, help="algorithm: ppo, sac, a2c or td3")
    parser.add_argument(
        "--timesteps", type=int, help="total policy decisions over all copies, >= 1 (default: from the file)"
    )
    parser.add_argument(
        "--n-envs", type=int, help="parallel environment copies, >= 1 (default: from the file)"
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the algorithm and of the training copies (copy k gets seed + k), >= 0 (default 0)",
    )
    parser.add_argument(
        "--out", default=None, help="output folder, created (default: runs/<env>_<algo>_s<seed>)"
    )
    parser.add_argument(
        "--hyperparams",
        default=str(DEFAULT_HYPERPARAMS),
        help="YAML hyperparameter file (default: train/hyperparams.yaml)",
    )
    parser.add_argument(
        "--eval-freq",
        type=int,
        help="policy decisions between seeded evaluations, >= 0; 0 for none (default: from the file)",
    )
    parser.add_argument(
        "--eval-episodes", type=int, help="episodes per seeded evaluation, >= 1 (default: from the file)"
    )
    parser.add_argument(
        "--eval-seed",
        type=int,
        help="seed of the first seeded evaluation episode, >= 0; keep it apart from the seeds a "
        "policy is scored on afterwards if the best model is chosen by these evaluations (default: "
        "from the file)",
    )
    parser.add_argument(
        "--checkpoint-freq",
        type=int,
        help="policy decisions between checkpoints, >= 0; 0 for none (default: from the file)",
    )
    parser.add_argument(
        "--set",
        dest="settings",
        help="JSON object of settings that replace the file's (run settings or the algorithm's "
        'arguments), e.g. \'{"obs_keys": ["goal", "imu", "laser"], "plans": [...]}\'; '
        "the other options apply after it",
    )
    parser.add_argument(
        "--env-kwargs",
        help="JSON object of gymnasium.make keywords, e.g. '{\"wind\": 0.3}'; replaces the file's "
        "env_kwargs (default: the file's)",
    )
    parser.add_argument(
        "--command",
        help="fly the policy's actions through a command wrapper of baselines.wrappers: one of "
        "OracleVelocityCommand, OraclePositionCommand, EstimatedVelocityCommand, "
        "EstimatedPositionCommand, or 'none' for raw sticks (default: from the file, else raw sticks)",
    )
    parser.add_argument(
        "--command-kwargs",
        help='JSON object of the command wrapper\'s arguments, e.g. \'{"state": "corner"}\' '
        "(default: the file's, else none)",
    )
    parser.add_argument(
        "--observation",
        help="observation wrappers of baselines.wrappers the policy sees through, in this order "
        "(on the command wrapper, under the action repeat): CornerEstimatedState, "
        "MapEstimatedState, OdometryEstimatedState and/or LaserFeatures, comma-separated, "
        "or 'none' (default: from the file, else none)",
    )
    parser.add_argument(
        "--observation-kwargs",
        help="JSON object of the observation wrappers' arguments by wrapper name, e.g. "
        '\'{"LaserFeatures": {"n_sectors": 18, "k_lines": 2}}\' (default: the file\'s, else none)',
    )
    parser.add_argument(
        "--vec",
        choices=("subproc", "native"),
        default="subproc",
        help="how the copies run: 'subproc' (worker processes) or 'native' (the vehicles of one "
        "uav_envs vector environment in this process; takes obs_keys, delta_keys and action_repeat, "
        "but no frame stack, command or observation wrappers, or plans) (default subproc)",
    )
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads, >= 1 (default 1)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "-v",
        "--verbose",
        type=int,
        choices=(0, 1, 2),
        default=1,
        help="0: quiet; 1: SB3's training statistics and one line per evaluation; 2: also SB3's debug "
        "output (default 1)",
    )
    return parser


def check_arguments(args: argparse.Namespace) -> None:
    """Check the numeric options (before the hyperparameter file is read).

    Raises:
        TrainInputError: Naming the option and the accepted range.
    """
    if args.threads < 1:
        raise TrainInputError(f"--threads must be at least 1, got {args.threads}")
    if not 0 <= args.seed <= MAX_SEED - max(1, args.n_envs or 1):
        raise TrainInputError(f"--seed must be in [0, 2**32 - 1 - n_envs], got {args.seed}")
    for option, value, low in (
        ("--timesteps", args.timesteps, 1),
        ("--n-envs", args.n_envs, 1),
        ("--eval-freq", args.eval_freq, 0),
        ("--eval-episodes", args.eval_episodes, 1),
        ("--eval-seed", args.eval_seed, 0),
        ("--checkpoint-freq", args.checkpoint_freq, 0),
    ):
        if value is not None and value < low:
            raise TrainInputError(f"{option} must be at least {low}, got {value}")


def json_object(text: str, option: str) -> dict[str, Any]:
    """A JSON object given on the command line.

    Raises:
        TrainInputError: naming ``option`` when ``text`` is not JSON or not an object.
    """
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TrainInputError(f"{option}: not JSON ({exc.msg})") from None
    if not isinstance(value, dict):
        raise TrainInputError(f"{option}: expected a JSON object, got {text!r}")
    return value


def apply_command_options(config: RunConfig, name: str | None, kwargs_json: str | None) -> RunConfig:
    """The configuration with ``--command`` and ``--command-kwargs`` applied.

    Args:
        config: the resolved settings of the file.
        name: a command wrapper name, ``"none"`` for raw sticks, or ``None`` to keep the file's.
        kwargs_json: a JSON object of the wrapper's arguments, or ``None`` to keep the file's.

    Returns:
        The configuration, its ``command`` replaced.

    Raises:
        TrainInputError: for an unknown wrapper name (named with the choices), malformed JSON, or
            ``--command-kwargs`` without a command wrapper.
    """
    from train.config import check_command

    command = config.command
    if name == "none":
        command = None
    elif name is not None:  # the file's arguments are kept for the same wrapper only
        same = command is not None and command["wrapper"] == name
        command = {"wrapper": name, "kwargs": dict(command["kwargs"]) if same and command else {}}
    if kwargs_json is not None:
        kwargs = json_object(kwargs_json, "--command-kwargs")
        if command is None:
            raise TrainInputError("--command-kwargs needs a command wrapper (--command NAME)")
        command = {"wrapper": command["wrapper"], "kwargs": kwargs}
    try:
        return replace(config, command=check_command(command, "--command"))
    except ValueError as exc:
        raise TrainInputError(str(exc)) from None


def apply_observation_options(config: RunConfig, names: str | None, kwargs_json: str | None) -> RunConfig:
    """The configuration with ``--observation`` and ``--observation-kwargs`` applied.

    Args:
        config: the resolved settings of the file.
        names: wrapper names joined by commas (applied in that order), ``"none"`` for none, or
            ``None`` to keep the file's list. A wrapper the file names keeps the file's arguments.
        kwargs_json: a JSON object mapping wrapper names of the list to their arguments (which
            replace those of the file), or ``None`` to keep them.

    Returns:
        The configuration, its ``observation`` replaced.

    Raises:
        TrainInputError: for an unknown or repeated wrapper name (named with the choices),
            malformed JSON, or ``--observation-kwargs`` naming a wrapper not in the list.
    """
    from train.config import check_observation

    try:
        entries = config.observation
        if names is not None and names.strip() == "none":
            entries = None
        elif names is not None:
            given = check_observation(names, "--observation") or []
            before = {e["wrapper"]: e["kwargs"] for e in config.observation or []}
            entries = [{"wrapper": e["wrapper"], "kwargs": dict(before.get(e["wrapper"], {}))} for e in given]
        if kwargs_json is not None:
            by_name = json_object(kwargs_json, "--observation-kwargs")
            listed = [e["wrapper"] for e in entries or []]
            unknown = sorted(set(by_name) - set(listed))
            if unknown:
                raise TrainInputError(
                    f"--observation-kwargs names {unknown}, not among the observation wrappers {listed} "
                    "(give them with --observation NAME[,NAME])"
                )
            for name, kwargs in by_name.items():
                if not isinstance(kwargs, dict):
                    raise TrainInputError(f"--observation-kwargs: {name} needs a JSON object, got {kwargs!r}")
            entries = [
                {"wrapper": e["wrapper"], "kwargs": by_name.get(e["wrapper"], e["kwargs"])}
                for e in entries or []
            ]
        return replace(config, observation=check_observation(entries, "--observation"))
    except TrainInputError:
        raise
    except ValueError as exc:
        raise TrainInputError(str(exc)) from None


def check_env_builds(config: RunConfig) -> None:
    """Build the training environments once in this process, before any worker process starts.

    A setting an environment refuses would otherwise end in the workers of the subprocess vector
    environment, the parent seeing only a lost connection. Each copy's registered environment
    is built with its keywords (once per distinct ``env_kwargs``: one per plan the copies fly,
    the first ``n_envs`` plans of the list), then the whole stack of the first copy (the command
    wrapper, the observation wrappers and the key filter, as in training).

    Args:
        config: the run's configuration.

    Raises:
        TrainInputError: naming the environment keywords and what the environment refused (an
            ``EnvConfigError`` names the keyword), or the wrapper (command or observation), its
            arguments and what it refused, or the ``obs_keys`` the stack does not give.
    """
    from train.envs import ENV_KWARGS_ERRORS, env_kwargs_message

    tried: list[dict[str, Any]] = []
    for settings in config.copy_settings():
        if settings.env_kwargs in tried:
            continue
        tried.append(settings.env_kwargs)
        try:
            env = gym.make(settings.env_id, **settings.env_kwargs)
        except ENV_KWARGS_ERRORS as exc:
            raise TrainInputError(env_kwargs_message(settings.env_id, settings.env_kwargs, exc)) from None
        env.close()
    try:
        env = config.eval_settings().make()
    except ValueError as exc:
        if config.command is not None and config.observation is None:
            raise TrainInputError(f"--command {config.command}: {exc}") from None
        raise TrainInputError(str(exc)) from None
    env.close()


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point.

    Returns:
        0 on success, 2 on bad input (one line on stderr, before anything is built; for
        arguments only the algorithm refuses, once its model failed to build, with nothing
        written into the output folder).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    overrides = {
        "n_timesteps": args.timesteps,
        "n_envs": args.n_envs,
        "eval_freq": args.eval_freq,
        "n_eval_episodes": args.eval_episodes,
        "eval_seed": args.eval_seed,
        "checkpoint_freq": args.checkpoint_freq,
    }
    try:
        check_arguments(args)
        if args.settings is not None:
            given = json_object(args.settings, "--set")
            overrides = {**given, **{k: v for k, v in overrides.items() if v is not None}}
        if args.env_kwargs is not None:
            overrides["env_kwargs"] = json_object(args.env_kwargs, "--env-kwargs")
        require_train_extra()
        path = Path(args.hyperparams)
        if not path.is_file():
            raise TrainInputError(f"--hyperparams {path}: no such file")
        try:
            hyperparams = load_hyperparams(path)
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
            raise TrainInputError(
                f"--hyperparams {path}: cannot read it ({(str(exc).splitlines() or [type(exc).__name__])[0]})"
            ) from None
        config = resolve_config(args.env, args.algo, hyperparams, overrides)
        config = apply_command_options(config, args.command, args.command_kwargs)
        config = apply_observation_options(config, args.observation, args.observation_kwargs)
        if args.seed > MAX_SEED - config.n_envs:
            raise TrainInputError(f"--seed must be in [0, 2**32 - 1 - n_envs], got {args.seed}")
        if config.eval_freq < 0 or config.checkpoint_freq < 0 or config.n_eval_episodes < 1:
            raise TrainInputError(
                f"{path}: eval_freq and checkpoint_freq must be >= 0 and n_eval_episodes >= 1, got "
                f"{config.eval_freq}, {config.checkpoint_freq} and {config.n_eval_episodes}"
            )
        if args.vec == "native" and config.observation is not None:
            raise TrainInputError(
                f"--vec native cannot run the observation wrappers "
                f"{[e['wrapper'] for e in config.observation]} (the vector environment computes "
                "obs_keys, delta_keys and action_repeat only): use --vec subproc, or no observation setting"
            )
        if args.vec == "native":
            wrapped = (config.frame_stack, config.command, config.plans)
            if wrapped != (1, None, None):
                raise TrainInputError(
                    f"--vec native takes obs_keys, delta_keys and action_repeat, but {path} gives "
                    f"{args.env} frame_stack {config.frame_stack}, command {config.command} and plans "
                    f"{config.plans}: use --vec subproc or a file without them"
                )
        build_algo_kwargs(config.algo_kwargs)  # schedules and activation names
        check_env_builds(config)
        out = Path(args.out or Path("runs") / f"{args.env.replace('/', '_')}_{args.algo}_s{args.seed}")
        check_output_folder(out)
    except ValueError as exc:  # TrainInputError, and resolve's errors for the file's settings
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    command = " ".join(["python -m train.train", *(sys.argv[1:] if argv is None else argv)])
    try:
        train(
            config,
            out,
            seed=args.seed,
            progress=not args.no_progress,
            verbose=args.verbose,
            torch_threads=args.threads,
            command=command,
            vectorization=args.vec,
        )
    except TrainInputError as exc:  # the algorithm refused its settings, before anything was written
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
