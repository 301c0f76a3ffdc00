"""A saved stable-baselines3 policy as an agent, so that learned and classical agents are scored alike.

``uav-evaluate --agent sb3:PATH.zip [--algo ppo]`` flies :class:`SB3Agent` through the same
episode loop, metrics, JSON and plots as the classical agents (:mod:`baselines.evaluate`), on the
same seeds. The policy acts on the raw environment, so the agent rebuilds what the policy saw in
training from the raw observations, in the order in which ``train.envs.EnvSettings.make`` stacks
the wrappers (innermost first: the command wrapper, the ``observation`` wrappers, the action
repeat, the key filter, the deltas, the frame stack, then ``VecNormalize``):

0. ``observation``: the observation wrappers of :mod:`baselines.wrappers` the run names
   (:data:`OBSERVATION_WRAPPERS`: :class:`~baselines.wrappers.CornerEstimatedState`,
   :class:`~baselines.wrappers.MapEstimatedState`, :class:`~baselines.wrappers.OdometryEstimatedState`,
   :class:`~baselines.wrappers.LaserFeatures`), in the run's order, with its arguments
   (:func:`observation_wrappers`). In training they sit under the action repeat, so they see every
   control step (the estimator must fuse every step's sensors); the agent builds them around a
   :class:`ReplayEnv` of the raw environment and steps them at every control step, the raw
   observation and ``info`` in. In ``config.yaml``::

       observation:
       - {wrapper: CornerEstimatedState, kwargs: {}}
       - {wrapper: LaserFeatures, kwargs: {n_sectors: 18, k_lines: 2}}

1. the observation wrappers of the run (``obs_keys``: :class:`gymnasium.wrappers.FilterObservation`;
   ``delta_keys``: ``train.wrappers.ObservationDelta``; ``frame_stack``:
   :class:`gymnasium.wrappers.FrameStackObservation`), the same wrapper classes run around a
   :class:`ReplayEnv` that hands each raw observation on;
2. ``action_repeat``: one decision every ``k`` control steps, the sticks held in between (as
   ``train.wrappers.ActionRepeat`` does; the observation wrappers see only the decision steps);
3. the ``VecNormalize`` statistics saved beside the model (``NAME_vecnormalize.pkl``, frozen);
4. ``command``: for a policy trained through a command wrapper of :mod:`baselines.wrappers`
   (its actions are velocity or position commands, not sticks), the same wrapper class with the
   same arguments is built on the raw environment and flies each command as it did in training:
   its state source sees every control step's observation and ``info``
   (:meth:`~baselines.wrappers.OracleVelocityCommand.begin`,
   :meth:`~baselines.wrappers.OracleVelocityCommand.observe`) and turns the held command into
   sticks at every control step (:meth:`~baselines.wrappers.OracleVelocityCommand.sticks`), also
   between the decisions of ``action_repeat`` (the repeat goes outside the command wrapper). In
   ``config.yaml``::

       command:
         wrapper: EstimatedVelocityCommand   # one of COMMAND_WRAPPERS
         kwargs: {state: map, frame: heading}

The settings are read from the run's ``config.yaml`` (beside the model or one folder up, where
``python -m train.train`` writes it); a model without one is taken to see the raw observation.

What it measures: a policy whose observation keys are all sensors (``obs_keys`` within
:data:`~baselines.agents.base.SENSOR_OBS_KEYS`, or entries that the ``observation`` wrappers
compute from them: ``estimate``, ``laser_sectors``, ...) is a ``"sensors"`` agent and gets only
those entries; one that sees ``goal`` (computed from the true position) or all keys, or that flies
through a command wrapper closed on ``info["state"]`` (``state: oracle``, the ``Oracle`` wrappers'
default), is an ``"oracle"`` agent.

Security: loading a model or statistics file unpickles it, which can run arbitrary code. Load only
files you trust (your own runs).

Needs the ``train`` extra (stable-baselines3). Runs with ``delta_keys`` also need the repository's
``train/`` folder importable (run from the repository root, as training did).
"""

from __future__ import annotations

import pickle
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from baselines.agents import envinfo
from baselines.agents.base import SENSOR_OBS_KEYS, Agent, AgentError, Measures
from uav_envs.frames import FloatArray

#: The prefix of an agent name that names a saved policy: ``sb3:PATH.zip``.
SB3_PREFIX = "sb3:"
#: Algorithms by the name ``--algo`` takes.
ALGORITHMS: tuple[str, ...] = ("ppo", "sac", "a2c", "td3")
#: Name of the settings file a training run writes (``train.envs.RUN_CONFIG_NAME``).
RUN_CONFIG_NAME = "config.yaml"
#: Suffix of the normalisation statistics beside a model (``train.envs.VECNORMALIZE_SUFFIX``).
VECNORMALIZE_SUFFIX = "_vecnormalize.pkl"

#: The command wrappers (:mod:`baselines.wrappers`) a run's ``command`` setting may name.
COMMAND_WRAPPERS: tuple[str, ...] = (
    "OracleVelocityCommand",
    "OraclePositionCommand",
    "EstimatedVelocityCommand",
    "EstimatedPositionCommand",
)

#: The observation wrappers (:mod:`baselines.wrappers`) a run's ``observation`` setting may name.
#: Each computes its entries from the sensor entries alone (never from ``info["state"]``).
#: ``ObservationDelta`` is the ``delta_keys`` setting, not one of these.
OBSERVATION_WRAPPERS: tuple[str, ...] = (
    "CornerEstimatedState",
    "MapEstimatedState",
    "OdometryEstimatedState",
    "LaserFeatures",
)

#: Wraps an environment in a run's observation wrappers.
ObservationWrap = Callable[[gymnasium.Env[Any, Any]], gymnasium.Env[Any, Any]]


class ReplayEnv(gymnasium.Env[Any, Any]):
    """An environment that returns the observation last handed to it, for replaying wrappers.

    Observation wrappers (frame stacks, deltas, key filters, the estimated state) are stateful
    functions of the observation stream; wrapping this environment in them and calling
    :meth:`push` then ``reset``/``step`` on the wrapper applies exactly the code training ran.

    Args:
        observation_space: The raw environment's observation space.
        action_space: The raw environment's action space.
        source: The environment whose observations are replayed: ``unwrapped`` is its
            ``unwrapped``, so that wrappers configured from the mission (the plan, the task's goal,
            the sensors' geometry: :mod:`baselines.agents.envinfo`) read it there. ``None``:
            ``unwrapped`` is this environment.

    >>> import numpy as np
    >>> from gymnasium import spaces
    >>> env = ReplayEnv(spaces.Box(-1.0, 1.0, (2,)), spaces.Box(-1.0, 1.0, (1,)))
    >>> env.push(np.array([0.5, -0.5], np.float32), {"t": 0.0})
    >>> obs, info = env.reset()
    >>> obs.tolist(), info
    ([0.5, -0.5], {'t': 0.0})
    """

    def __init__(
        self,
        observation_space: spaces.Space[Any],
        action_space: spaces.Space[Any],
        source: gymnasium.Env[Any, Any] | None = None,
    ) -> None:
        self.observation_space = observation_space
        self.action_space = action_space
        self._source = source
        self._obs: Any = None
        self._info: Mapping[str, Any] = {}

    @property
    def unwrapped(self) -> gymnasium.Env[Any, Any]:
        """The source environment's ``unwrapped`` (this environment without a source)."""
        return self if self._source is None else self._source.unwrapped

    def push(self, obs: Any, info: Mapping[str, Any] | None = None) -> None:
        """The observation (and ``info``, default ``{}``) the next ``reset`` or ``step`` returns."""
        self._obs = obs
        self._info = {} if info is None else info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Return the pushed observation and ``info``."""
        super().reset(seed=seed)
        return self._obs, self._info  # type: ignore[return-value]

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Return the pushed observation and ``info`` (no reward, never done)."""
        return self._obs, 0.0, False, False, self._info  # type: ignore[return-value]


def algorithm_class(algo: str) -> type[Any]:
    """The stable-baselines3 class of an algorithm name.

    Raises:
        AgentError: For an unknown name, or without stable-baselines3 installed.
    """
    if algo not in ALGORITHMS:
        raise AgentError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGORITHMS)} (--algo)")
    try:
        import stable_baselines3 as sb3
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise AgentError("sb3: agents need stable-baselines3: pip install -e '.[train]'") from exc
    return {"ppo": sb3.PPO, "sac": sb3.SAC, "a2c": sb3.A2C, "td3": sb3.TD3}[algo]


def model_path(path: str | Path) -> Path:
    """The model file: ``path``, or ``path`` with ``.zip`` appended.

    Raises:
        AgentError: If neither exists.
    """
    p = Path(path)
    if not p.exists() and p.with_suffix(".zip").exists():
        p = p.with_suffix(".zip")
    if not p.is_file():
        raise AgentError(f"no saved policy at {path!s} (give sb3:PATH.zip, the file model.save wrote)")
    return p


def vecnormalize_path(path: str | Path) -> Path:
    """Where ``train`` saves the normalisation statistics of a model (may not exist).

    ``DIR/name.zip`` has ``DIR/name_vecnormalize.pkl``; a checkpoint ``rl_model_<n>_steps.zip`` has
    ``rl_model_vecnormalize_<n>_steps.pkl``.
    """
    p = Path(path)
    stem = p.name[:-4] if p.name.endswith(".zip") else p.name
    match = re.fullmatch(r"(.*)_(\d+)_steps", stem)
    if match:
        return p.with_name(f"{match.group(1)}_vecnormalize_{match.group(2)}_steps.pkl")
    return p.with_name(stem + VECNORMALIZE_SUFFIX)


def find_run_config(path: str | Path) -> Path | None:
    """The run's ``config.yaml`` beside the model or one folder up, or ``None``."""
    folder = Path(path).resolve().parent
    for candidate in (folder / RUN_CONFIG_NAME, folder.parent / RUN_CONFIG_NAME):
        if candidate.is_file():
            return candidate
    return None


def observation_wrap(
    obs_keys: tuple[str, ...] | None = None, delta_keys: tuple[str, ...] | None = None, frame_stack: int = 1
) -> ObservationWrap:
    """The observation wrappers of a training run, in ``train.envs.EnvSettings.make``'s order.

    Args:
        obs_keys: ``Dict`` entries the policy sees, ``None`` for all.
        delta_keys: Entries whose per-step change is added as ``<key>_delta``.
        frame_stack: Consecutive observations stacked (1 for none).

    Raises:
        AgentError: For ``frame_stack < 1`` or, when applied, ``obs_keys`` the observation lacks.
    """
    if frame_stack < 1:
        raise AgentError(f"frame_stack must be at least 1, got {frame_stack}")

    def wrap(env: gymnasium.Env[Any, Any]) -> gymnasium.Env[Any, Any]:
        from gymnasium.wrappers import FilterObservation, FrameStackObservation

        if obs_keys is not None:
            space = env.observation_space
            have = sorted(space.spaces) if isinstance(space, spaces.Dict) else []
            missing = sorted(set(obs_keys) - set(have))
            if missing:
                raise AgentError(
                    f"the run's obs_keys {missing} are not in the observation keys {have} (entries such "
                    "as estimate or laser_sectors come from the run's observation wrappers)"
                )
            env = FilterObservation(env, list(obs_keys))
        if delta_keys:
            from baselines.wrappers.observation_delta import ObservationDelta

            env = ObservationDelta(env, delta_keys)
        if frame_stack > 1:
            env = FrameStackObservation(env, frame_stack)
        return env

    return wrap


def command_wrapper(env: gymnasium.Env[Any, Any], setting: Mapping[str, Any] | None) -> Any:
    """The command wrapper of a run's ``command`` setting, built on ``env`` (``None`` for none).

    Args:
        env: The raw environment the policy will fly.
        setting: ``{"wrapper": NAME, "kwargs": {...}}`` with ``NAME`` in :data:`COMMAND_WRAPPERS`.

    Raises:
        AgentError: For an unknown wrapper, a setting of the wrong form, or arguments the wrapper
            refuses (the message names them).
    """
    if setting is None:
        return None
    if not isinstance(setting, Mapping) or "wrapper" not in setting:
        raise AgentError(
            f"the run's command setting must be {{wrapper: NAME, kwargs: {{...}}}}, got {setting!r}"
        )
    name = setting["wrapper"]
    if name not in COMMAND_WRAPPERS:
        raise AgentError(f"unknown command wrapper {name!r}; choose one of {', '.join(COMMAND_WRAPPERS)}")
    kwargs = setting.get("kwargs") or {}
    if not isinstance(kwargs, Mapping):
        raise AgentError(f"the command setting's kwargs must be a mapping, got {kwargs!r}")
    import baselines.wrappers as wrappers

    try:
        return getattr(wrappers, name)(env, **dict(kwargs))
    except (TypeError, ValueError) as exc:
        raise AgentError(f"cannot build the run's {name} on this environment: {exc}") from exc


def observation_setting(setting: Any, where: str = "observation") -> list[dict[str, Any]] | None:
    """Check a run's ``observation`` setting and return it in its canonical form.

    Args:
        setting: ``None`` or ``[]`` (no observation wrappers); a wrapper name, or names joined by
            commas (``"CornerEstimatedState,LaserFeatures"``); ``{"wrapper": NAME, "kwargs":
            {...}}``; or a list of names and such mappings. ``NAME`` is one of
            :data:`OBSERVATION_WRAPPERS`, each at most once; they are applied in the given order.
        where: What to call the setting in the error message.

    Returns:
        ``None``, or the list of ``{"wrapper": NAME, "kwargs": dict}``, innermost first.

    Raises:
        AgentError: For an unknown or repeated wrapper name (the message names it and the
            choices), or a setting of the wrong form. The wrappers' own arguments are checked
            when they are built (:func:`observation_wrappers`).

    >>> observation_setting("CornerEstimatedState,LaserFeatures")[1]
    {'wrapper': 'LaserFeatures', 'kwargs': {}}
    """
    if setting is None:
        return None
    if isinstance(setting, str):
        setting = [name.strip() for name in setting.split(",") if name.strip()]
    elif isinstance(setting, Mapping):
        setting = [setting]
    if not isinstance(setting, list | tuple):
        raise AgentError(
            f"{where} must be a wrapper name, a list of names or of {{wrapper: NAME, kwargs: {{...}}}}, "
            f"got {setting!r}"
        )
    out: list[dict[str, Any]] = []
    for item in setting:
        entry: Any = {"wrapper": item} if isinstance(item, str) else item
        if not isinstance(entry, Mapping) or "wrapper" not in entry or set(entry) - {"wrapper", "kwargs"}:
            raise AgentError(
                f"{where}: each entry must be a wrapper name or {{wrapper: NAME, kwargs: {{...}}}}, "
                f"got {item!r}"
            )
        name = entry["wrapper"]
        if name not in OBSERVATION_WRAPPERS:
            hint = ""
            if name in COMMAND_WRAPPERS:
                hint = f" ({name} is a command wrapper: the command setting, --command)"
            elif name == "ObservationDelta":
                hint = " (the per-step changes are the delta_keys setting)"
            raise AgentError(
                f"{where}: unknown observation wrapper {name!r}; choose from "
                f"{', '.join(OBSERVATION_WRAPPERS)}{hint}"
            )
        if any(e["wrapper"] == name for e in out):
            raise AgentError(f"{where}: {name} is named twice; each observation wrapper goes in once")
        kwargs = entry.get("kwargs") or {}
        if not isinstance(kwargs, Mapping) or not all(isinstance(k, str) for k in kwargs):
            raise AgentError(f"{where}: {name}'s kwargs must be a mapping of argument names, got {kwargs!r}")
        out.append({"wrapper": str(name), "kwargs": dict(kwargs)})
    return out or None


def observation_wrappers(env: gymnasium.Env[Any, Any], setting: Any) -> gymnasium.Env[Any, Any]:
    """``env`` wrapped in the observation wrappers of a run's ``observation`` setting, in its order.

    Args:
        env: The environment below them (in training the command wrapper or the registered
            environment; in a replay a :class:`ReplayEnv` of the raw environment).
        setting: The run's ``observation`` setting (:func:`observation_setting`'s forms).

    Returns:
        The wrapped environment (``env`` itself for no wrappers).

    Raises:
        AgentError: For a malformed setting, or arguments or an environment that a wrapper
            refuses (the message names the wrapper, its arguments and why).
    """
    import baselines.wrappers as wrappers

    for entry in observation_setting(setting) or []:
        name, kwargs = entry["wrapper"], entry["kwargs"]
        try:
            env = getattr(wrappers, name)(env, **kwargs)
        except (TypeError, ValueError) as exc:
            on = getattr(getattr(env.unwrapped, "spec", None), "id", None) or type(env.unwrapped).__name__
            raise AgentError(f"cannot build {name} with kwargs {kwargs} on {on}: {exc}") from exc
    return env


def space_shapes(space: spaces.Space[Any]) -> dict[str, tuple[int, ...]] | tuple[int, ...] | None:
    """Keys and shapes of an observation space (bounds left out: ``VecNormalize`` rewrites some)."""
    if isinstance(space, spaces.Dict):
        return {k: tuple(sub.shape or ()) for k, sub in space.spaces.items()}
    return None if space.shape is None else tuple(space.shape)


class SB3Agent(Agent):
    """A stable-baselines3 policy flying the raw environment with its training's observation pipeline.

    Args:
        model: The loaded model (anything with ``predict(obs, deterministic=...)`` and
            ``observation_space``).
        env: The environment it flies (for its airframe and spaces).
        wrap: The run's observation wrappers (:func:`observation_wrap`); ``None`` for none.
        action_repeat: Control steps per decision, the sticks held in between.
        normalizer: Frozen ``VecNormalize`` statistics, or ``None``.
        deterministic: Act with the distribution's mode rather than sampling.
        measures: ``"sensors"`` or ``"oracle"``; ``None`` derives it from the keys the policy sees
            and the command wrapper's state source.
        command: The run's command wrapper built on ``env`` (:func:`command_wrapper`), or
            ``None`` for a policy whose actions are the sticks.
        step_wrap: The run's ``observation`` wrappers (e.g. ``lambda e: observation_wrappers(e,
            setting)``), built around a :class:`ReplayEnv` of ``env`` and stepped at every
            control step, below ``action_repeat`` and ``wrap`` (as in training); ``None`` for none.

    Raises:
        AgentError: If the policy was trained on observations of other keys or shapes than the
            pipeline gives, or for ``action_repeat < 1``.
    """

    measures: ClassVar[Measures] = "oracle"  # the class default; instances set their own

    def __init__(
        self,
        model: Any,
        env: gymnasium.Env[Any, Any],
        *,
        wrap: ObservationWrap | None = None,
        action_repeat: int = 1,
        normalizer: Any = None,
        deterministic: bool = True,
        measures: Measures | None = None,
        command: Any = None,
        step_wrap: ObservationWrap | None = None,
    ) -> None:
        if action_repeat < 1:
            raise AgentError(f"action_repeat must be at least 1, got {action_repeat}")
        self.airframe = envinfo.airframe_name(env)  # type: ignore[assignment]
        self.model = model
        self.normalizer = normalizer
        self.deterministic = bool(deterministic)
        self.action_repeat = int(action_repeat)
        self.command = command
        actions = env.action_space if command is None else command.action_space
        #: The per-control-step wrappers (``observation`` setting) around the raw observations.
        self.step_replay = ReplayEnv(env.observation_space, actions, source=env)
        self.step_pipeline: gymnasium.Env[Any, Any] | None = None
        stepped = env.observation_space
        if step_wrap is not None:
            self.step_pipeline = step_wrap(self.step_replay)
            stepped = self.step_pipeline.observation_space
        self.replay = ReplayEnv(stepped, actions, source=env)
        self.pipeline: gymnasium.Env[Any, Any] = self.replay if wrap is None else wrap(self.replay)
        seen = self.pipeline.observation_space
        if space_shapes(model.observation_space) != space_shapes(seen):
            raise AgentError(
                f"the policy was trained on observations {model.observation_space}, but this environment "
                f"through the run's wrappers gives {seen}; evaluate it on the run's environment and "
                "env_kwargs (its config.yaml)"
            )
        if measures is None:
            keys = set(seen.spaces) if isinstance(seen, spaces.Dict) else {"?"}
            raw = {k[: -len("_delta")] if k.endswith("_delta") else k for k in keys}
            if isinstance(stepped, spaces.Dict) and isinstance(env.observation_space, spaces.Dict):
                # entries the observation wrappers compute from the sensors (estimate, laser_sectors, ...)
                raw -= set(stepped.spaces) - set(env.observation_space.spaces)
            measures = "sensors" if raw <= SENSOR_OBS_KEYS else "oracle"
            if command is not None and command.state_source == "oracle":
                measures = "oracle"
        self.measures = measures  # type: ignore[misc]
        self._count = 0
        self._action: FloatArray = np.zeros(4)

    def reset(self, seed: int | None = None) -> None:
        """Start an episode: the next observation restarts the wrappers (deltas, frame stack)."""
        self._count = 0

    def step_observation(self, obs: Mapping[str, Any] | Any, info: Mapping[str, Any]) -> Any:
        """One control step's observation through the ``observation`` wrappers (every step)."""
        raw = dict(obs) if isinstance(obs, Mapping) else obs
        if self.step_pipeline is None:
            return raw
        self.step_replay.push(raw, info)
        first = self._count == 0
        return self.step_pipeline.reset()[0] if first else self.step_pipeline.step(self._action)[0]

    def policy_observation(self, obs: Mapping[str, Any] | Any) -> Any:
        """The observation the policy sees at a decision step (wrapped, then normalised).

        Args:
            obs: The step's observation after the ``observation`` wrappers
                (:meth:`step_observation`; the raw observation for a run without them).
        """
        raw = dict(obs) if isinstance(obs, Mapping) else obs
        self.replay.push(raw)
        seen = self.pipeline.reset()[0] if self._count == 0 else self.pipeline.step(self._action)[0]
        if self.normalizer is not None:
            seen = self.normalizer.normalize_obs(seen)
        return seen

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """A new decision every ``action_repeat`` steps, else the held one; through the command wrapper.

        Every step feeds the command wrapper's state source and the ``observation`` wrappers
        (as under the action repeat in training); the decision steps also the decision pipeline.
        """
        if self.command is not None:
            if self._count == 0:
                self.command.begin(obs, info)
            else:
                self.command.observe(obs, info)
        stepped = self.step_observation(obs, info)
        if self._count % self.action_repeat == 0:
            action, _ = self.model.predict(self.policy_observation(stepped), deterministic=self.deterministic)
            self._action = np.asarray(action, dtype=np.float64).reshape(-1)
        self._count += 1
        if self.command is not None:
            return np.asarray(self.command.sticks(self._action), dtype=np.float64)
        return self._action.copy()


def load_normalizer(path: str | Path, observation_space: spaces.Space[Any]) -> Any:
    """Frozen ``VecNormalize`` statistics from a file (unpickled: trusted files only).

    Raises:
        AgentError: If the file holds no ``VecNormalize`` or one for other observations.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    with open(path, "rb") as f:
        stats = pickle.load(f)  # trusted files only (module docstring)
    if not isinstance(stats, VecNormalize):
        raise AgentError(f"{path}: not VecNormalize statistics (got {type(stats).__name__})")
    if space_shapes(stats.observation_space) != space_shapes(observation_space):
        raise AgentError(
            f"{path}: statistics for observations {stats.observation_space}, "
            f"the policy sees {observation_space}"
        )
    stats.training = False
    stats.norm_reward = False
    return stats


def run_settings(config: Mapping[str, Any]) -> tuple[ObservationWrap, int]:
    """The observation wrappers and action repeat of a run's settings (its ``config.yaml``)."""
    keys, deltas = config.get("obs_keys"), config.get("delta_keys")
    wrap = observation_wrap(
        None if keys is None else tuple(str(k) for k in keys),
        None if deltas is None else tuple(str(k) for k in deltas),
        int(config.get("frame_stack", 1)),
    )
    return wrap, int(config.get("action_repeat", 1))


def load_sb3_agent(
    path: str | Path,
    env: gymnasium.Env[Any, Any],
    algo: str = "ppo",
    *,
    run_config: str | Path | Mapping[str, Any] | None = None,
    vecnormalize: str | Path | None = None,
    deterministic: bool = True,
) -> SB3Agent:
    """Load a saved policy as an agent for ``env``.

    Loading unpickles the model (and its statistics): only load files you trust.

    Args:
        path: The ``.zip`` that ``model.save`` wrote.
        env: The raw environment it will fly.
        algo: ``ppo``, ``sac``, ``a2c`` or ``td3``.
        run_config: The run's settings (a mapping or its ``config.yaml``); ``None`` looks beside
            the model (:func:`find_run_config`) and takes the raw observation if there is none.
        vecnormalize: Normalisation statistics; ``None`` uses those beside the model if any.
        deterministic: Act with the distribution's mode.

    Raises:
        AgentError: For a missing file, an unknown algorithm, a run of another environment id,
            or a policy whose observations do not fit.
    """
    file = model_path(path)
    cls = algorithm_class(algo)
    config: Mapping[str, Any] = {}
    if isinstance(run_config, Mapping):
        config = run_config
    else:
        cfg_path = Path(run_config) if run_config is not None else find_run_config(file)
        if cfg_path is not None:
            import yaml

            config = yaml.safe_load(cfg_path.read_text()) or {}
    env_id = getattr(getattr(env, "spec", None), "id", None)
    if config.get("env_id") not in (None, env_id):
        raise AgentError(
            f"{file} was trained on {config['env_id']!r}, not {env_id!r}; pass --env {config['env_id']}"
        )
    try:
        model = cls.load(file, device="cpu")
    except Exception as exc:  # a zip of another algorithm or no model at all
        raise AgentError(
            f"cannot load {file} as a {algo} model ({type(exc).__name__}: {exc}); check --algo"
        ) from exc
    wrap, repeat = run_settings(config)
    stats_path = Path(vecnormalize) if vecnormalize is not None else vecnormalize_path(file)
    if vecnormalize is not None and not stats_path.is_file():
        raise AgentError(f"no VecNormalize statistics at {stats_path}")
    setting = config.get("command")
    if isinstance(setting, str):  # run folders written before 2026-12-20 kept the command line here
        setting = None
    command = command_wrapper(env, setting)
    observed = observation_setting(config.get("observation"), "the run's observation setting")
    agent = SB3Agent(
        model,
        env,
        wrap=wrap,
        action_repeat=repeat,
        deterministic=deterministic,
        command=command,
        step_wrap=None if observed is None else (lambda e: observation_wrappers(e, observed)),
    )
    if stats_path.is_file():
        agent.normalizer = load_normalizer(stats_path, agent.pipeline.observation_space)
    agent.name = f"{SB3_PREFIX}{path}"
    return agent


__all__ = [
    "ALGORITHMS",
    "COMMAND_WRAPPERS",
    "OBSERVATION_WRAPPERS",
    "SB3_PREFIX",
    "ReplayEnv",
    "SB3Agent",
    "algorithm_class",
    "command_wrapper",
    "load_sb3_agent",
    "observation_setting",
    "observation_wrap",
    "observation_wrappers",
    "run_settings",
]
