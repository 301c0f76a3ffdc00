"""Run a policy on seeded episodes and report return, success rate, episode length and, for hover
tasks, the horizontal RMS distance to the hover point after the 5 s settling time.

Episode ``i`` starts with ``env.reset(seed=seed + i)``, so a trained policy and the baselines (random
sticks, zero sticks) meet the same start states::

    python -m train.evaluate_policy --env uav_envs/QuadHover-v0 --model runs/x/final_model.zip \
        --episodes 10 --seed 1000 --json result.json
    python -m train.evaluate_policy --env uav_envs/QuadHover-v0 --policy random --episodes 10 --seed 1000

A saved model is flown by :func:`run_model_episodes`, the loop of ``uav-evaluate --agent
sb3:MODEL`` (:class:`baselines.agents.sb3.SB3Agent` on the raw environment), so both tools give the
same episodes. The baselines and the training-time evaluation (:mod:`train.callbacks`) use
:func:`run_episodes` on the wrapped environment; :func:`load_policy`, :func:`random_policy` and
:func:`zero_policy` build the policies it takes. Loading a model unpickles it: only load files you
trust.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from baselines.cli import check_output_path

if TYPE_CHECKING:
    from train.envs import EnvSettings

#: Samples from this time on count in the horizontal RMS [s] (``baselines.metrics.SETTLE_TIME``).
SETTLE_TIME = 5.0

# A policy maps one (unbatched) observation to one action.
Policy = Callable[[Any], np.ndarray]
# Builds the policy for one episode from its seed (so that random baselines are reproducible).
PolicyFactory = Callable[[int], Policy]


class EvaluationInputError(ValueError):
    """Input the evaluation cannot use, found before any episode runs: an environment keyword
    the environment refuses, a model file that does not load; the message names it."""


def make_checked_env(settings: EnvSettings, wrapped: bool = True) -> gym.Env:
    """Build the environment to evaluate in, its refusals as :class:`EvaluationInputError`.

    Args:
        settings: the environment and its observation wrappers.
        wrapped: build the wrappers too (:meth:`train.envs.EnvSettings.make`); ``False`` builds
            ``gymnasium.make(env_id, **env_kwargs)`` alone.

    Returns:
        The environment.

    Raises:
        EvaluationInputError: naming the environment keywords and what the environment refused
            (an ``EnvConfigError`` names the keyword), or the wrapper that refused.
    """
    from train.envs import ENV_KWARGS_ERRORS, env_kwargs_message

    try:
        env = gym.make(settings.env_id, **settings.env_kwargs)
    except ENV_KWARGS_ERRORS as exc:
        raise EvaluationInputError(env_kwargs_message(settings.env_id, settings.env_kwargs, exc)) from None
    if not wrapped:
        return env
    env.close()
    try:
        return settings.make()
    except ValueError as exc:
        raise EvaluationInputError(str(exc)) from None


@dataclass(frozen=True)
class EpisodeResult:
    """One evaluated episode.

    Attributes:
        seed: the seed passed to ``env.reset``.
        episode_return: sum of the rewards (undiscounted, unnormalised).
        length: number of environment steps (underlying steps where ``train.wrappers.ActionRepeat``
            holds each action for several).
        success: ``info["is_success"]`` at the last step, ``None`` when the task reports none.
        terminated: whether the episode ended by termination (crash, leaving the map, success)
            rather than truncation.
        decisions: number of policy decisions (``env.step`` calls; ``length`` divided by the
            action repeat), the unit of SB3's timesteps; ``None`` where not counted.
        horizontal_rms_m: hover tasks: RMS of the horizontal distance to the hover point over
            the samples from :data:`SETTLE_TIME` on [m]; ``None`` for other tasks or too short.
        n_settled: number of those samples.
    """

    seed: int
    episode_return: float
    length: int
    success: bool | None
    terminated: bool
    decisions: int | None = None
    horizontal_rms_m: float | None = None
    n_settled: int = 0


def hover_point(env: gym.Env) -> tuple[float, float] | None:
    """The hover point's ``(x, y)`` NED [m] of a hover environment after its reset, else ``None``."""
    task = getattr(env.unwrapped, "task", None)
    if getattr(task, "name", None) != "hover" or task is None:
        return None
    goal = task.goal_point()
    return None if goal is None else (float(goal[0]), float(goal[1]))


def horizontal_rms(t: ArrayLike, xy: ArrayLike, goal: tuple[float, float]) -> tuple[float | None, int]:
    """RMS horizontal distance to ``goal`` over the samples at ``t >= SETTLE_TIME``.

    Args:
        t: Sample times [s], shape ``(n,)``.
        xy: NED positions [m], shape ``(n, 2)`` or ``(n, 3)`` (only ``x, y`` are used).
        goal: Hover point ``(x, y)`` NED [m].

    Returns:
        ``(rms [m], number of samples)``; ``(None, 0)`` if no sample is that late.
    """
    times = np.asarray(t, dtype=np.float64)
    p = np.asarray(xy, dtype=np.float64).reshape(len(times), -1)[:, :2]
    keep = times >= SETTLE_TIME - 1e-9
    n = int(np.count_nonzero(keep))
    if n == 0:
        return None, 0
    d2 = np.sum((p[keep] - np.asarray(goal)) ** 2, axis=1)
    return float(np.sqrt(np.mean(d2))), n


@dataclass(frozen=True)
class Summary:
    """Statistics over episodes.

    Attributes:
        n_episodes: number of episodes.
        mean_return: mean episode return.
        std_return: population standard deviation of the episode return.
        success_rate: fraction of successful episodes, ``None`` when the task reports no success.
        mean_length: mean episode length [steps].
        seeds: the reset seeds, in order.
        returns: the episode returns, in order.
        horizontal_rms_m: hover tasks: the mean over the episodes of each episode's RMS
            horizontal distance to the hover point after :data:`SETTLE_TIME` [m] (episodes that
            end before it do not count); ``None`` otherwise.
    """

    n_episodes: int
    mean_return: float
    std_return: float
    success_rate: float | None
    mean_length: float
    seeds: list[int]
    returns: list[float]
    horizontal_rms_m: float | None = None


def run_episode(env: gym.Env, policy: Policy, seed: int, max_steps: int | None = None) -> EpisodeResult:
    """Run one episode from ``env.reset(seed=seed)`` until termination or truncation.

    Args:
        env: the environment (not vectorised).
        policy: maps an observation to an action.
        seed: reset seed.
        max_steps: stop after this many environment steps even without truncation (``None``:
            the environment's own time limit ends the episode).

    Returns:
        The episode's result.

    Raises:
        ValueError: if ``max_steps`` is given and not positive.
    """
    if max_steps is not None and max_steps < 1:
        raise ValueError(f"max_steps must be positive, got {max_steps}")
    obs, info = env.reset(seed=seed)
    goal = hover_point(env)
    times: list[float] = []
    xy: list[Any] = []

    def sample(info: dict[str, Any]) -> None:
        if goal is not None and "t" in info and "state" in info:
            times.append(float(info["t"]))
            xy.append(np.asarray(info["state"]["position"], dtype=np.float64)[:2])

    sample(info)
    total, length, decisions = 0.0, 0, 0
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        length += int(info.get("env_steps", 1))  # ActionRepeat reports its underlying steps
        decisions += 1
        sample(info)
        if max_steps is not None and length >= max_steps:
            break
    success = info.get("is_success")
    rms, n = (None, 0) if goal is None or not times else horizontal_rms(times, xy, goal)
    return EpisodeResult(
        seed=seed,
        episode_return=total,
        length=length,
        success=None if success is None else bool(success),
        terminated=bool(terminated),
        decisions=decisions,
        horizontal_rms_m=rms,
        n_settled=n,
    )


def run_episodes(
    env: gym.Env,
    policy: Policy | PolicyFactory,
    seeds: Sequence[int],
    *,
    per_episode: bool = False,
    max_steps: int | None = None,
) -> list[EpisodeResult]:
    """Run one episode per seed, episode ``i`` from ``env.reset(seed=seeds[i])``.

    Args:
        env: the environment (not vectorised).
        policy: maps an observation to an action; with ``per_episode=True``, a function of the
            episode's seed returning such a policy.
        seeds: reset seeds.
        per_episode: whether ``policy`` is a factory called once per episode.
        max_steps: optional step cap per episode (see :func:`run_episode`).

    Returns:
        The results, in the order of ``seeds``.

    Raises:
        ValueError: if ``seeds`` is empty.
    """
    if len(seeds) == 0:
        raise ValueError("seeds must not be empty")
    results = []
    for seed in seeds:
        act: Policy = policy(int(seed)) if per_episode else policy  # type: ignore[assignment]
        results.append(run_episode(env, act, int(seed), max_steps=max_steps))
    return results


def summarize(results: Sequence[EpisodeResult]) -> Summary:
    """Mean and spread of a list of episode results.

    Args:
        results: at least one episode.

    Returns:
        The summary; the success rate counts only episodes that report success.

    Raises:
        ValueError: if ``results`` is empty.
    """
    if not results:
        raise ValueError("results must not be empty")
    returns = np.array([r.episode_return for r in results], dtype=float)
    flags = [r.success for r in results if r.success is not None]
    settled = [r.horizontal_rms_m for r in results if r.horizontal_rms_m is not None]
    mean_rms = float(np.mean(settled)) if settled else None
    return Summary(
        n_episodes=len(results),
        mean_return=float(returns.mean()),
        std_return=float(returns.std()),
        success_rate=float(np.mean(flags)) if flags else None,
        mean_length=float(np.mean([r.length for r in results])),
        seeds=[r.seed for r in results],
        returns=[float(x) for x in returns],
        horizontal_rms_m=mean_rms,
    )


def zero_policy(action_space: gym.Space) -> Policy:
    """Zero sticks: the action at the centre of the box (all zeros for ``Box(-1, 1)``).

    Args:
        action_space: the environment's action space, a ``Box``.

    Returns:
        A policy that ignores its observation.

    Raises:
        ValueError: if the action space is not a ``Box``.
    """
    if not isinstance(action_space, gym.spaces.Box):
        raise ValueError(f"zero policy needs a Box action space, got {action_space}")
    centre = ((action_space.low + action_space.high) / 2).astype(action_space.dtype)
    return lambda obs: centre.copy()


def random_policy(action_space: gym.Space) -> PolicyFactory:
    """Uniformly random actions, reproducible per episode.

    Args:
        action_space: the environment's action space.

    Returns:
        A factory: for an episode seed ``s`` it returns a policy sampling from a copy of the action
        space seeded with ``s``.
    """
    import copy

    def factory(seed: int) -> Policy:
        space = copy.deepcopy(action_space)
        space.seed(seed)
        return lambda obs: space.sample()

    return factory


def detect_algo(model_path: str | Path) -> str:
    """The algorithm of a saved model, from the policy class stored in the file.

    Args:
        model_path: the ``.zip`` written by ``model.save``.

    Returns:
        The algorithm name (``ppo``, ``sac``, ``a2c``, ``td3``).

    Raises:
        ValueError: if the policy class belongs to none of them.
    """
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(model_path, load_data=True, device="cpu")
    data = data or {}
    module = getattr(data.get("policy_class"), "__module__", "")
    if module.endswith("sac.policies"):
        return "sac"
    if module.endswith("td3.policies"):
        return "td3"
    if module.endswith("common.policies"):  # actor-critic policies: PPO clips, A2C does not
        return "ppo" if "clip_range" in data else "a2c"
    raise ValueError(f"{model_path}: cannot tell the algorithm from policy module {module!r}; give --algo")


def load_policy(
    model_path: str | Path,
    env: gym.Env,
    algo: str | None = None,
    vecnormalize: str | Path | None = None,
    deterministic: bool = True,
) -> Policy:
    """A saved stable-baselines3 model as a policy, with its observation normalisation.

    Security: the model file and its ``*_vecnormalize.pkl`` are pickles, and loading them runs
    whatever code they were made to run. Only load model folders you trust (your own runs, or
    runs from someone you trust); see ``docs/training.md``.

    Args:
        model_path: the ``.zip`` written by ``model.save``.
        env: environment the policy will act in (for the observation space check).
        algo: algorithm name (``ppo``, ``sac``, ...); ``None`` reads it from the file (:func:`detect_algo`).
        vecnormalize: ``VecNormalize`` statistics; ``None`` looks beside the model
            (:func:`train.envs.vecnormalize_path`) and uses none if there is no file there.
        deterministic: act with the distribution's mode rather than sampling.

    Returns:
        A policy: normalise the observation, then ``model.predict``.

    Raises:
        FileNotFoundError: if the model or an explicitly given statistics file is missing.
        ValueError: if the algorithm is unknown or cannot be detected, or the model was trained on
            observations of other keys or shapes than ``env`` gives.
    """
    from baselines.agents.sb3 import space_shapes
    from train.config import algorithm_classes
    from train.envs import load_vecnormalize, vecnormalize_path

    path = Path(model_path)
    if not path.exists() and path.with_suffix(".zip").exists():
        path = path.with_suffix(".zip")
    if not path.exists():
        raise FileNotFoundError(f"no model at {path}")
    classes = algorithm_classes()
    name = detect_algo(path) if algo is None else algo
    if name not in classes:
        raise ValueError(f"unknown algorithm {name!r}; choose one of {sorted(classes)}")
    model = classes[name].load(path, device="cpu")
    if space_shapes(model.observation_space) != space_shapes(env.observation_space):
        raise ValueError(
            f"{path} was trained on observations {model.observation_space}, the environment gives "
            f"{env.observation_space}; build it with the run's settings (its config.yaml)"
        )

    stats_path = Path(vecnormalize) if vecnormalize is not None else vecnormalize_path(path)
    if vecnormalize is not None and not stats_path.exists():
        raise FileNotFoundError(f"no VecNormalize statistics at {stats_path}")
    stats = load_vecnormalize(stats_path, env.observation_space) if stats_path.exists() else None

    def policy(obs: Any) -> np.ndarray:
        if stats is not None:
            obs = stats.normalize_obs(obs)
        action, _ = model.predict(obs, deterministic=deterministic)
        return np.asarray(action)

    return policy


def run_model_episodes(
    settings: EnvSettings,
    model: str | Path,
    seeds: Sequence[int],
    algo: str | None = None,
    vecnormalize: str | Path | None = None,
) -> list[EpisodeResult]:
    """A saved model on seeded episodes, flown by ``uav-evaluate``'s loop (the ``sb3:`` agent).

    The model acts on the raw environment through :class:`baselines.agents.sb3.SB3Agent`, which
    replays the run's command wrapper, ``observation`` wrappers (at every control step), action
    repeat, key filter, deltas, frame stack and ``VecNormalize`` statistics, and
    :func:`baselines.evaluate.run_episode` flies it: the same episodes, returns and metrics as
    ``uav-evaluate --agent sb3:MODEL``. Loading unpickles the model: only load files you trust.

    Args:
        settings: the environment and the observation wrappers the model was trained with.
        model: model path (``.zip``).
        seeds: reset seeds, one episode each.
        algo: algorithm of the model; ``None`` reads it from the file (:func:`detect_algo`).
        vecnormalize: ``VecNormalize`` statistics; ``None`` uses those beside the model if any.

    Returns:
        The results, in the order of ``seeds`` (``length`` in environment steps).

    Raises:
        ValueError: if ``seeds`` is empty.
        EvaluationInputError: if the environment refuses its keywords, or the model does not
            load (not a saved model, another algorithm than ``algo``) or does not fit the
            environment; before the first episode.
        FileNotFoundError: if the model is missing.
    """
    from baselines.agents.sb3 import load_sb3_agent
    from baselines.evaluate import run_episode as fly_episode

    if len(seeds) == 0:
        raise ValueError("seeds must not be empty")
    path = Path(model)
    if not path.exists() and not path.with_suffix(".zip").exists():
        raise FileNotFoundError(f"no model at {path}")
    env = make_checked_env(settings, wrapped=False)
    try:
        config = {
            "env_id": settings.env_id,
            "obs_keys": settings.obs_keys,
            "delta_keys": settings.delta_keys,
            "frame_stack": settings.frame_stack,
            "action_repeat": settings.action_repeat,
            "command": settings.command,
            "observation": None if settings.observation is None else list(settings.observation),
        }
        try:
            name = detect_algo(path if path.exists() else path.with_suffix(".zip")) if algo is None else algo
            agent = load_sb3_agent(path, env, name, run_config=config, vecnormalize=vecnormalize)
        except ValueError as exc:  # an AgentError, or SB3's for a file that is no saved model
            raise EvaluationInputError(str(exc)) from exc
        has_success = bool(getattr(env.unwrapped.task, "has_success", False))  # type: ignore[attr-defined]
        results = []
        for s in seeds:
            log = fly_episode(env, agent, int(s))
            rms, n = None, 0
            if getattr(env.unwrapped.task, "name", None) == "hover" and log.goal is not None:  # type: ignore[attr-defined]
                t, p, _ = log.arrays()
                rms, n = horizontal_rms(t, p, (float(log.goal[0]), float(log.goal[1])))
            results.append(
                EpisodeResult(
                    seed=int(s),
                    episode_return=log.episode_return,
                    length=len(log.t) - 1,
                    success=log.success if has_success else None,
                    terminated=log.terminated,
                    horizontal_rms_m=rms,
                    n_settled=n,
                )
            )
    finally:
        env.close()
    return results


def evaluate(
    settings: EnvSettings,
    policy_name: str,
    episodes: int,
    seed: int,
    model: str | Path | None = None,
    algo: str | None = None,
) -> Summary:
    """Evaluate a saved model or a baseline policy on seeds ``seed, ..., seed + episodes - 1``.

    Args:
        settings: the environment and the observation wrappers the model was trained with
            (:class:`train.envs.EnvSettings`; baselines ignore the wrappers' effect).
        policy_name: ``model``, ``random`` or ``zero``.
        episodes: number of episodes.
        seed: first reset seed.
        model: model path, required for ``policy_name == "model"``.
        algo: algorithm of the model (optional).

    Returns:
        The summary.

    Raises:
        ValueError: for an unknown policy name, a missing model path or ``episodes < 1``.
        EvaluationInputError: if the environment or the model cannot be built (before the first
            episode).
    """
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    if policy_name not in ("model", "random", "zero"):
        raise ValueError(f"unknown policy {policy_name!r}; choose model, random or zero")
    if policy_name == "model" and model is None:
        raise ValueError("the model policy needs a model path")
    seeds = [seed + i for i in range(episodes)]
    if policy_name == "model":
        assert model is not None
        return summarize(run_model_episodes(settings, model, seeds, algo=algo))
    env = make_checked_env(settings)
    try:
        if policy_name == "random":
            results = run_episodes(env, random_policy(env.action_space), seeds, per_episode=True)
        else:
            results = run_episodes(env, zero_policy(env.action_space), seeds)
    finally:
        env.close()
    return summarize(results)


def settings_for(env_id: str, model: str | Path | None, run_config: str | Path | None = None) -> EnvSettings:
    """The environment settings to evaluate with: those of the model's run, else the bare id.

    Args:
        env_id: Gymnasium id given by the user.
        model: model path (its run's ``config.yaml`` is looked up, :func:`train.envs.find_run_config`).
        run_config: explicit ``config.yaml``; overrides the lookup.

    Returns:
        The settings.

    Raises:
        ValueError: if the run was trained on another environment id, or its ``config.yaml``
            cannot be read or is not a run's settings (the message names the file).
    """
    from train.envs import EnvSettings, find_run_config

    path = Path(run_config) if run_config is not None else (find_run_config(model) if model else None)
    if path is None:
        return EnvSettings(env_id)
    import yaml

    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        mark = exc.problem_mark if isinstance(exc, yaml.MarkedYAMLError) else None
        if isinstance(exc, yaml.MarkedYAMLError) and exc.problem and mark is not None:
            reason = (
                f"{exc.problem} at line {mark.line + 1}, column {mark.column + 1}"  # where PyYAML stopped
            )
        else:
            reason = (str(exc).splitlines() or [type(exc).__name__])[0]
        raise ValueError(f"{path}: cannot read the run's settings ({reason})") from None
    if not isinstance(data, dict) or "env_id" not in data:
        raise ValueError(f"{path}: not the config.yaml of a training run (no env_id mapping)")
    try:
        settings = EnvSettings.from_mapping(data)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from None
    if settings.env_id != env_id:
        raise ValueError(f"{path}: the model was trained on {settings.env_id!r}, not {env_id!r}")
    return settings


def format_summary(name: str, summary: Summary) -> str:
    """One line of text for a summary.

    Args:
        name: label of the policy.
        summary: its statistics.

    Returns:
        ``name: return mean +- std, success rate, mean length`` [control steps], and for hover
        tasks the horizontal RMS after the settling time [m].
    """
    success = "n/a" if summary.success_rate is None else f"{summary.success_rate:.2f}"
    rms = (
        ""
        if summary.horizontal_rms_m is None
        else f", horizontal RMS after 5 s {summary.horizontal_rms_m:.3f} m"
    )
    return (
        f"{name}: return {summary.mean_return:.2f} +- {summary.std_return:.2f}, "
        f"success rate {success}, length {summary.mean_length:.1f} control steps{rms} "
        f"({summary.n_episodes} episodes, seeds {summary.seeds[0]}..{summary.seeds[-1]})"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point.

    Returns:
        0 on success, 1 for a non-finite mean return, 2 for bad input (one line on stderr,
        before any episode runs).
    """
    prog = "python -m train.evaluate_policy"
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n")[0])
    parser.add_argument("--env", required=True, help="registered Gymnasium id, e.g. uav_envs/QuadHover-v0")
    parser.add_argument(
        "--model",
        help="saved model (.zip); its _vecnormalize.pkl is used if present. Loading unpickles the "
        "files: only load models you trust",
    )
    parser.add_argument("--algo", help="algorithm of the model: ppo, sac, a2c or td3 (default: detected)")
    parser.add_argument(
        "--policy",
        choices=("model", "random", "zero"),
        default=None,
        help="what to run (default: model when --model is given)",
    )
    parser.add_argument("--episodes", type=int, default=10, help="number of episodes, >= 1 (default 10)")
    parser.add_argument(
        "--seed", type=int, default=1000, help="episode i is reset with seed + i, >= 0 (default 1000)"
    )
    parser.add_argument("--json", help="also write the summary to this JSON file")
    parser.add_argument(
        "--env-kwargs",
        default=None,
        metavar="JSON",
        help="JSON object of extra gymnasium.make keywords over the run's, e.g. '{\"wind\": 0.5}'",
    )
    parser.add_argument(
        "--run-config",
        help="config.yaml of the training run (default: found beside the model or one folder up)",
    )
    args = parser.parse_args(argv)

    import uav_envs  # noqa: F401  (registers the ids)
    from baselines.agents.sb3 import ALGORITHMS

    try:
        policy_name = args.policy or ("model" if args.model else None)
        if policy_name is None:
            raise ValueError("give --model PATH or --policy random|zero")
        if policy_name != "model" and args.model:
            raise ValueError("--model goes with --policy model only")
        if args.episodes < 1:
            raise ValueError(f"--episodes must be at least 1, got {args.episodes}")
        if args.seed < 0:
            raise ValueError(f"--seed must be >= 0 (episode i is reset with seed + i), got {args.seed}")
        if args.env not in gym.registry:
            ours = sorted(k for k in gym.registry if k.startswith("uav_envs/"))
            raise ValueError(f"unknown environment id {args.env!r}; registered uav_envs ids: {ours}")
        if policy_name == "model" and not args.model:
            raise ValueError("--policy model needs --model PATH")
        if args.algo is not None and policy_name != "model":
            raise ValueError(f"--algo goes with --policy model only (--policy {policy_name} has no model)")
        if args.algo is not None and args.algo not in ALGORITHMS:
            raise ValueError(
                f"--algo {args.algo!r}: unknown algorithm; choose one of {', '.join(ALGORITHMS)}"
            )
        if args.model:
            model = Path(args.model)
            if not (model.is_file() or model.with_suffix(".zip").is_file()):
                raise ValueError(f"--model {args.model}: no such file")
            model = model if model.is_file() else model.with_suffix(".zip")
            if not zipfile.is_zipfile(model):
                raise ValueError(
                    f"--model {args.model}: not a zip file (give the .zip that model.save wrote)"
                )
        if args.run_config and not Path(args.run_config).is_file():
            raise ValueError(f"--run-config {args.run_config}: no such file")
        extra: Any = None
        if args.env_kwargs is not None:
            try:
                extra = json.loads(args.env_kwargs)
            except json.JSONDecodeError as exc:
                raise ValueError(f"--env-kwargs is not valid JSON ({exc}): {args.env_kwargs!r}") from None
            if not isinstance(extra, dict):
                raise ValueError(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
        if args.json:
            check_output_path("--json", args.json)
        settings = settings_for(args.env, args.model, args.run_config)
        if extra:
            settings = replace(settings, env_kwargs={**settings.env_kwargs, **extra})
    except ValueError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    try:
        summary = evaluate(settings, policy_name, args.episodes, args.seed, model=args.model, algo=args.algo)
    except EvaluationInputError as exc:  # the environment or the model, before the first episode
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    print(format_summary(policy_name if policy_name != "model" else str(args.model), summary))
    if args.json:
        record = {
            "env": args.env,
            "policy": policy_name,
            "model": args.model,
            "env_kwargs": settings.env_kwargs,
            **asdict(summary),
        }
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(record, indent=2) + "\n")
    return 0 if math.isfinite(summary.mean_return) else 1


if __name__ == "__main__":
    sys.exit(main())
