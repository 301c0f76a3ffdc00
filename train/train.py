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
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict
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
from train.envs import RUN_CONFIG_NAME, VECNORMALIZE_SUFFIX, make_vec_env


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
        command: the command line, recorded in ``config.yaml``.

    Returns:
        The trained model.
    """
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from train.callbacks import SeededEvalCallback, TqdmCallback

    if torch_threads is not None:
        torch.set_num_threads(torch_threads)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    record: dict[str, Any] = {"command": command, "seed": seed, **asdict(config)}
    (out / RUN_CONFIG_NAME).write_text(yaml.safe_dump(record, sort_keys=False))
    algo_class = algorithm_classes()[config.algo]
    algo_kwargs = build_algo_kwargs(config.algo_kwargs)
    gamma = float(algo_kwargs.get("gamma", 0.99))

    settings = config.env_settings()
    venv = make_vec_env(
        settings,
        config.n_envs,
        seed,
        monitor_path=out / "train",
        normalize=config.normalize,
        gamma=gamma,
    )
    eval_env = settings.make() if config.eval_freq > 0 else None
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


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", required=True, help="Gymnasium id, e.g. uav_envs/QuadHover-v0")
    parser.add_argument("--algo", required=True, help=f"one of {sorted(algorithm_classes())}")
    parser.add_argument(
        "--timesteps", type=int, help="total policy steps over all copies (default: from the file)"
    )
    parser.add_argument("--n-envs", type=int, help="parallel environments (default: from the file)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="output folder (default: runs/<env>_<algo>_s<seed>)")
    parser.add_argument("--hyperparams", default=str(DEFAULT_HYPERPARAMS), help="YAML hyperparameter file")
    parser.add_argument("--eval-freq", type=int, help="steps between seeded evaluations, 0 for none")
    parser.add_argument("--eval-episodes", type=int, help="episodes per evaluation")
    parser.add_argument("--checkpoint-freq", type=int, help="steps between checkpoints, 0 for none")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("-v", "--verbose", type=int, default=1)
    args = parser.parse_args(argv)

    overrides = {
        "n_timesteps": args.timesteps,
        "n_envs": args.n_envs,
        "eval_freq": args.eval_freq,
        "n_eval_episodes": args.eval_episodes,
        "checkpoint_freq": args.checkpoint_freq,
    }
    try:
        config = resolve_config(args.env, args.algo, load_hyperparams(args.hyperparams), overrides)
    except ValueError as exc:
        parser.error(str(exc))
    out = Path(args.out or Path("runs") / f"{args.env.replace('/', '_')}_{args.algo}_s{args.seed}")
    command = " ".join(["python -m train.train", *(sys.argv[1:] if argv is None else argv)])
    train(
        config,
        out,
        seed=args.seed,
        progress=not args.no_progress,
        verbose=args.verbose,
        torch_threads=args.threads,
        command=command,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
