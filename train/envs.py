"""Environment construction for training: seeded copies, vectorisation, monitoring and normalisation."""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import FilterObservation, FrameStackObservation
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecEnv,
    VecEnvWrapper,
    VecMonitor,
    VecNormalize,
)

import uav_envs  # noqa: F401  (registers the uav_envs ids, also in SubprocVecEnv workers)
from baselines.agents.sb3 import load_normalizer
from train.wrappers import ActionRepeat, ObservationDelta

VECNORMALIZE_SUFFIX = "_vecnormalize.pkl"


RUN_CONFIG_NAME = "config.yaml"


@dataclass(frozen=True)
class EnvSettings:
    """How to build the environment a policy sees: the registered id plus observation wrappers.

    Attributes:
        env_id: Gymnasium id.
        env_kwargs: keyword arguments of ``gymnasium.make``.
        obs_keys: Dict observation keys to keep (``FilterObservation``); ``None`` keeps all.
        delta_keys: Dict entries whose per-step change is added as ``<key>_delta``
            (:class:`train.wrappers.ObservationDelta`, after the key filter); ``None`` for none.
        frame_stack: number of consecutive observations stacked (``FrameStackObservation``, padded
            with the reset observation, applied last); 1 for none.
        action_repeat: environment steps per policy action (:class:`train.wrappers.ActionRepeat`,
            applied first, so the observation wrappers see the policy's steps); 1 for none.
        command: a command wrapper of :mod:`baselines.wrappers`, ``{"wrapper": NAME, "kwargs":
            {...}}`` (:func:`train.config.check_command`), built on the registered environment
            before everything else, so that the policy's actions are velocity or position commands
            and the action repeat holds a command (not sticks) for ``action_repeat`` control steps;
            the observation is the environment's own. This is the order in which the ``sb3:``
            agent (:mod:`baselines.agents.sb3`) replays a run. ``None`` for raw sticks.
        observation: observation wrappers of :mod:`baselines.wrappers`
            (``CornerEstimatedState``, ``MapEstimatedState``, ``OdometryEstimatedState``,
            ``LaserFeatures``), ``({"wrapper": NAME, "kwargs": {...}}, ...)``
            (:func:`train.config.check_observation`), built in this order on the command wrapper
            (or the registered environment) and under the action repeat, so that they see every
            control step (the estimator fuses every step's sensors) and ``obs_keys`` and
            ``delta_keys`` may name their entries (``estimate``, ``laser_sectors``, ...).
            ``None`` for none.

    The stack, innermost first: ``gymnasium.make``, ``command``, ``observation``,
    ``action_repeat``, ``obs_keys``, ``delta_keys``, ``frame_stack`` (then ``VecNormalize``, in
    :func:`make_vec_env`).
    """

    env_id: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    obs_keys: tuple[str, ...] | None = None
    delta_keys: tuple[str, ...] | None = None
    frame_stack: int = 1
    action_repeat: int = 1
    command: dict[str, Any] | None = None
    observation: tuple[dict[str, Any], ...] | None = None

    def __post_init__(self) -> None:
        if self.action_repeat < 1:
            raise ValueError(f"action_repeat must be at least 1, got {self.action_repeat}")
        if self.frame_stack < 1:
            raise ValueError(f"frame_stack must be at least 1, got {self.frame_stack}")
        if self.obs_keys is not None and len(self.obs_keys) == 0:
            raise ValueError("obs_keys must name at least one key, or be None for all")
        from train.config import check_command, check_observation

        object.__setattr__(self, "command", check_command(self.command))
        observed = check_observation(self.observation)
        object.__setattr__(self, "observation", None if observed is None else tuple(observed))

    def make(self) -> gym.Env:
        """Build one environment.

        Returns:
            ``gymnasium.make(env_id, **env_kwargs)`` with the observation wrappers.

        Raises:
            ValueError: if ``obs_keys`` names a key the observation space lacks, or the command
                wrapper or an observation wrapper refuses its arguments or the environment (the
                message names them).
        """
        env = gym.make(self.env_id, **self.env_kwargs)
        if self.command is not None:
            from baselines.agents.sb3 import command_wrapper

            try:
                env = command_wrapper(env, self.command)
            except ValueError:
                env.close()
                raise
        if self.observation is not None:
            from baselines.agents.sb3 import observation_wrappers

            try:
                env = observation_wrappers(env, list(self.observation))
            except ValueError:
                env.close()
                raise
        if self.action_repeat > 1:
            env = ActionRepeat(env, self.action_repeat)
        if self.obs_keys is not None:
            space = env.observation_space
            have = list(space.spaces) if isinstance(space, gym.spaces.Dict) else []
            missing = sorted(set(self.obs_keys) - set(have))
            if missing:
                env.close()
                raise ValueError(f"{self.env_id}: obs_keys {missing} not in the observation keys {have}")
            env = FilterObservation(env, list(self.obs_keys))
        if self.delta_keys:
            env = ObservationDelta(env, self.delta_keys)
        if self.frame_stack > 1:
            env = FrameStackObservation(env, self.frame_stack)
        return env

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> EnvSettings:
        """Settings from a mapping with ``env_id`` and the optional other fields.

        Args:
            data: e.g. a run's ``config.yaml``.

        Returns:
            The settings.

        Raises:
            ValueError: For a ``frame_stack`` or ``action_repeat`` that is not a whole number.
        """
        from train.config import whole_number

        keys, deltas = data.get("obs_keys"), data.get("delta_keys")
        command = data.get("command")
        if isinstance(command, str):  # run folders written before 2026-12-20 kept the command line here
            command = None
        return cls(
            env_id=str(data["env_id"]),
            env_kwargs=dict(data.get("env_kwargs") or {}),
            obs_keys=None if keys is None else tuple(str(k) for k in keys),
            delta_keys=None if deltas is None else tuple(str(k) for k in deltas),
            frame_stack=whole_number(data.get("frame_stack", 1), "frame_stack", "run settings"),
            action_repeat=whole_number(data.get("action_repeat", 1), "action_repeat", "run settings"),
            command=command,
            observation=data.get("observation"),
        )


def find_run_config(model_path: str | Path) -> Path | None:
    """The ``config.yaml`` of the run a saved model belongs to.

    ``train.train`` writes it in the run folder; models lie there or one level down (``eval/``,
    ``checkpoints/``).

    Args:
        model_path: path of the model file.

    Returns:
        The file, or ``None`` if neither the model's folder nor its parent has one.
    """
    folder = Path(model_path).resolve().parent
    for candidate in (folder / RUN_CONFIG_NAME, folder.parent / RUN_CONFIG_NAME):
        if candidate.exists():
            return candidate
    return None


#: What ``gymnasium.make`` raises for keywords the environment refuses: ``EnvConfigError`` (a
#: ``ValueError`` naming the keyword), ``TypeError`` for an unknown keyword, ``OSError`` for a file.
ENV_KWARGS_ERRORS = (ValueError, TypeError, OSError)


def env_kwargs_message(env_id: str, env_kwargs: Mapping[str, Any], exc: Exception) -> str:
    """One line for an environment that refused its keywords.

    Args:
        env_id: Gymnasium id.
        env_kwargs: the keywords of ``gymnasium.make``.
        exc: what ``gymnasium.make`` raised (one of :data:`ENV_KWARGS_ERRORS`).

    Returns:
        ``"ENV_ID: env_kwargs {...}: REASON"``, without the keywords Gymnasium appends to a
        ``TypeError``.
    """
    reason = str(exc).split(" was raised from the environment creator")[0]
    return f"{env_id}: env_kwargs {dict(env_kwargs)}: {reason}"


def make_env(env_id: str, env_kwargs: Mapping[str, Any] | None = None) -> gym.Env:
    """One environment without observation wrappers, as ``gymnasium.make(env_id, **env_kwargs)``.

    Args:
        env_id: Gymnasium id.
        env_kwargs: keyword arguments of the environment's constructor.

    Returns:
        The environment (with Gymnasium's default wrappers, such as the time limit).
    """
    return EnvSettings(env_id, dict(env_kwargs or {})).make()


def _env_factory(settings: EnvSettings, seed: int) -> Callable[[], gym.Env]:
    def factory() -> gym.Env:
        env = settings.make()
        # The first reset is seeded by the VecEnv (seed + rank); the spaces are seeded here.
        env.action_space.seed(seed)
        env.observation_space.seed(seed)
        return env

    return factory


class Float32SubprocVecEnv(SubprocVecEnv):
    """``SubprocVecEnv`` that hands out the same arrays as ``DummyVecEnv``, to the bit.

    ``DummyVecEnv`` writes each copy's reward into a ``float32`` buffer and each observation into
    a buffer of the observation space's dtype; ``SubprocVecEnv`` stacks what the workers return,
    so a Python ``float`` reward stays ``float64``. The copies' numbers are the same either way,
    but ``VecNormalize`` accumulates the discounted return from the rewards it is given, so the
    unrounded rewards give other reward statistics, another scaled reward and, after the first
    update, other parameters. Rounding here as ``DummyVecEnv`` does makes a run with worker
    processes equal to the same run in one process (``tests/train/test_subproc_equals_dummy.py``).
    """

    def _as_dummy(self, obs: Any) -> Any:
        space = self.observation_space
        if isinstance(space, gym.spaces.Dict):
            return {key: np.asarray(value, dtype=space[key].dtype) for key, value in obs.items()}
        if isinstance(space, gym.spaces.Box):
            return np.asarray(obs, dtype=space.dtype)
        return obs

    def reset(self) -> Any:
        """Reset every copy; the observations in the observation space's dtype."""
        return self._as_dummy(super().reset())

    def step_wait(self) -> Any:
        """Wait for the copies' steps; the rewards ``float32`` and the observations in the
        observation space's dtype, as ``DummyVecEnv`` gives them."""
        obs, rewards, dones, infos = super().step_wait()
        return self._as_dummy(obs), rewards.astype(np.float32), dones, infos


def normalized_obs_keys(space: gym.Space) -> list[str] | None:
    """The Dict observation keys that ``VecNormalize`` should normalise.

    Floating-point ``Box`` entries are normalised; images (``uint8``) and discrete entries are not.

    Args:
        space: the environment's observation space.

    Returns:
        The keys, sorted; ``None`` when the space is not a ``Dict``.
    """
    if not isinstance(space, gym.spaces.Dict):
        return None
    return sorted(
        key
        for key, sub in space.spaces.items()
        if isinstance(sub, gym.spaces.Box) and np.issubdtype(sub.dtype, np.floating)
    )


def make_vec_env(
    settings: EnvSettings,
    n_envs: int,
    seed: int,
    monitor_path: str | Path | None = None,
    normalize: Mapping[str, Any] | None = None,
    gamma: float = 0.99,
    vectorization: str = "subproc",
    copies: Sequence[EnvSettings] | None = None,
) -> VecEnv:
    """Parallel, monitored and optionally normalised copies of one environment.

    Copy ``k`` is first reset with seed ``seed + k``. ``SubprocVecEnv`` runs the copies in worker
    processes when ``n_envs > 1``; ``DummyVecEnv`` runs a single copy in this process. With
    ``vectorization="native"`` the copies are the vehicles of one native vector environment in
    this process (:class:`train.vec_env.NativeVecEnv`; the same numbers as ``DummyVecEnv``).

    Args:
        settings: the environment and its observation wrappers.
        n_envs: number of copies, at least 1.
        seed: seed of the first copy.
        monitor_path: where ``VecMonitor`` writes its episode log (``.monitor.csv`` is appended);
            ``None`` keeps the episode statistics in memory only.
        normalize: ``VecNormalize`` keyword arguments, or ``None`` for raw observations and rewards.
        gamma: discount of the algorithm, used by ``VecNormalize`` to scale rewards.
        vectorization: ``"subproc"`` (worker processes) or ``"native"`` (one process; a
            ``uav_envs`` id, with ``obs_keys``, ``delta_keys`` and an action repeat computed
            across the vehicles by :func:`uav_envs.vector.make_training_vector_env`).
        copies: each copy's own settings (e.g. another floor plan,
            :meth:`train.config.RunConfig.copy_settings`), ``n_envs`` of them with the same spaces;
            ``None`` builds every copy from ``settings``.

    Returns:
        The vectorised environment.

    Raises:
        ValueError: if ``n_envs < 1``, for an unknown ``vectorization``, or for ``"native"``
            with a frame stack, a command wrapper or observation wrappers in ``settings``.
    """
    if n_envs < 1:
        raise ValueError(f"n_envs must be at least 1, got {n_envs}")
    if copies is not None and len(copies) != n_envs:
        raise ValueError(f"copies must give {n_envs} settings, got {len(copies)}")
    if copies is not None and vectorization == "native" and any(c != settings for c in copies):
        raise ValueError("vectorization='native' runs copies of one environment: no per-copy settings")
    venv: VecEnv
    if vectorization == "native":
        if settings.observation is not None:
            names = [e["wrapper"] for e in settings.observation]
            raise ValueError(
                f"vectorization='native' cannot run the observation wrappers {names} (the vector "
                "environment computes obs_keys, delta_keys and the action repeat only); use 'subproc'"
            )
        if settings.frame_stack != 1 or settings.command is not None:
            raise ValueError(
                "vectorization='native' takes obs_keys, delta_keys and an action repeat, but no "
                f"frame_stack or command (got {settings})"
            )
        from train.vec_env import NativeVecEnv, make_native_vec_env

        if (settings.obs_keys, settings.delta_keys, settings.action_repeat) == (None, None, 1):
            native = make_native_vec_env(settings.env_id, n_envs, settings.env_kwargs)
        else:
            from uav_envs.vector import make_training_vector_env

            native = NativeVecEnv(
                make_training_vector_env(  # type: ignore[arg-type]
                    settings.env_id,
                    n_envs,
                    settings.env_kwargs,
                    obs_keys=settings.obs_keys,
                    delta_keys=settings.delta_keys,
                    action_repeat=settings.action_repeat,
                )
            )
        for k, env in enumerate(native.venv.envs):
            env.action_space.seed(seed + k)
            env.observation_space.seed(seed + k)
        venv = native
    elif vectorization == "subproc":
        each = list(copies) if copies is not None else [settings] * n_envs
        factories = [_env_factory(each[k], seed + k) for k in range(n_envs)]
        venv = Float32SubprocVecEnv(factories) if n_envs > 1 else DummyVecEnv(factories)
    else:
        raise ValueError(f"vectorization must be 'subproc' or 'native', got {vectorization!r}")
    venv.seed(seed)
    venv = VecMonitor(venv, filename=None if monitor_path is None else str(monitor_path))
    if normalize is not None:
        kwargs = {"norm_obs_keys": normalized_obs_keys(venv.observation_space), **normalize, "gamma": gamma}
        if isinstance(venv.observation_space, gym.spaces.Box) and not np.issubdtype(
            venv.observation_space.dtype, np.floating
        ):
            kwargs["norm_obs"] = False
        venv = VecNormalize(venv, **kwargs)
    return venv


def open_monitor_log(venv: VecEnv, monitor_path: str | Path) -> None:
    """Start the episode log of the ``VecMonitor`` in ``venv`` that was built without one.

    :func:`make_vec_env` with ``monitor_path=None`` and then this function write the same file
    as :func:`make_vec_env` with the path (the header carries the monitor's start time), but
    only once the caller has built what may still fail: the file is opened for writing, which
    empties a previous run's log of that name.

    Args:
        venv: a vectorised environment of :func:`make_vec_env` (a ``VecMonitor``, possibly under
            ``VecNormalize``).
        monitor_path: where to write the log (``.monitor.csv`` is appended).

    Raises:
        ValueError: if ``venv`` holds no ``VecMonitor``, or one that already writes a log.
    """
    from stable_baselines3.common.monitor import ResultsWriter

    monitor: Any = venv
    while not isinstance(monitor, VecMonitor):
        if not isinstance(monitor, VecEnvWrapper):
            raise ValueError(f"{type(venv).__name__} holds no VecMonitor")
        monitor = monitor.venv
    if monitor.results_writer is not None:
        raise ValueError("the VecMonitor already writes an episode log")
    spec = getattr(monitor.venv, "spec", None)  # as VecMonitor names the environment
    env_id = None if spec is None else spec.id
    monitor.results_writer = ResultsWriter(
        str(monitor_path),
        header={"t_start": monitor.t_start, "env_id": str(env_id)},
        extra_keys=monitor.info_keywords,
    )


def vecnormalize_path(model_path: str | Path) -> Path:
    """Where the normalisation statistics of a saved model lie.

    ``DIR/name.zip`` has ``DIR/name_vecnormalize.pkl``; a checkpoint ``DIR/rl_model_<n>_steps.zip``
    has ``DIR/rl_model_vecnormalize_<n>_steps.pkl`` (the names ``CheckpointCallback`` writes).

    Args:
        model_path: path of the model file, with or without ``.zip``.

    Returns:
        The statistics path (which may not exist: a model trained without normalisation has none).
    """
    path = Path(model_path)
    stem = path.name[:-4] if path.name.endswith(".zip") else path.name
    match = re.fullmatch(r"(.*)_(\d+)_steps", stem)
    if match:
        return path.with_name(f"{match.group(1)}_vecnormalize_{match.group(2)}_steps.pkl")
    return path.with_name(stem + VECNORMALIZE_SUFFIX)


def load_vecnormalize(path: str | Path, observation_space: gym.Space) -> VecNormalize:
    """Load saved ``VecNormalize`` statistics for normalising single observations.

    The statistics are frozen (``training = False``) and reward normalisation is off; this is
    :func:`baselines.agents.sb3.load_normalizer`, the loader of the ``sb3:`` agent.

    Security: the file is a pickle, and loading it runs whatever code it was made to run. Only
    load statistics from model folders you trust; see ``docs/training.md``.

    Args:
        path: the ``.pkl`` file written by ``VecNormalize.save``.
        observation_space: observation space of the environment the policy will act in.

    Returns:
        The statistics, detached from any environment; use ``normalize_obs``.

    Raises:
        ValueError: if the file holds no statistics, or statistics saved for observations of
            other keys or shapes (an ``AgentError``, a ``ValueError``).
    """
    stats: VecNormalize = load_normalizer(path, observation_space)
    return stats
