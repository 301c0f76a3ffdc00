"""Hyperparameters per environment id and algorithm, read from ``train/hyperparams.yaml``.

The file holds ``defaults.<algo>`` and, per Gymnasium id, ``<id>.<algo>`` overrides. The keys that
configure the run rather than the algorithm (``n_timesteps``, ``n_envs``, ``policy``, ``normalize``,
``env_kwargs``, the evaluation and checkpoint settings) are split off into :class:`RunConfig`; the rest
are checked against the algorithm's constructor and passed to it.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

if TYPE_CHECKING:
    from train.envs import EnvSettings

DEFAULT_HYPERPARAMS = Path(__file__).with_name("hyperparams.yaml")

# Run settings: not passed to the algorithm's constructor.
RUN_KEYS = (
    "n_timesteps",
    "n_envs",
    "policy",
    "normalize",
    "env_kwargs",
    "obs_keys",
    "delta_keys",
    "frame_stack",
    "action_repeat",
    "command",
    "observation",
    "plans",
    "eval_freq",
    "n_eval_episodes",
    "eval_seed",
    "checkpoint_freq",
)

# Arguments set by the training script itself, never from the file.
RESERVED_KEYS = ("env", "seed", "tensorboard_log", "verbose", "device", "_init_setup_model")

ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")

#: Algorithm arguments that must be positive: a number, or ``"lin_<value>"`` with a positive value.
POSITIVE_KEYS = ("learning_rate", "clip_range")
#: Algorithm arguments that must lie in ``[0, 1]`` (discount, GAE weight, soft-update rate).
UNIT_KEYS = ("gamma", "gae_lambda", "tau")


def algorithm_classes() -> dict[str, type[Any]]:
    """The supported algorithms by the name used on the command line and in the YAML file."""
    from stable_baselines3 import A2C, PPO, SAC, TD3

    return {"ppo": PPO, "sac": SAC, "a2c": A2C, "td3": TD3}


@dataclass(frozen=True)
class RunConfig:
    """Everything that configures one training run, resolved for one environment id and algorithm.

    Attributes:
        env_id: Gymnasium id.
        algo: algorithm name, a key of :func:`algorithm_classes`.
        n_timesteps: total policy steps (SB3 timesteps) over all parallel copies.
        n_envs: parallel environment copies.
        policy: SB3 policy name, or ``"auto"`` (``MultiInputPolicy`` for Dict observations).
        normalize: ``VecNormalize`` keyword arguments, or ``None`` for no normalisation.
        env_kwargs: keyword arguments of ``gymnasium.make``.
        obs_keys: Dict observation keys the policy sees, ``None`` for all.
        delta_keys: Dict observation keys whose per-step change the policy also sees.
        frame_stack: consecutive observations stacked for the policy (1: none).
        action_repeat: environment steps per policy action (1: the environment's control rate).
        command: the command wrapper the policy acts through, ``{"wrapper": NAME, "kwargs": {...}}``
            with ``NAME`` one of :data:`baselines.agents.sb3.COMMAND_WRAPPERS` (its actions are then
            velocity or position commands flown by the thesis's outer loops, not sticks); ``None``
            for raw sticks. Written to ``config.yaml`` under ``command``, where the ``sb3:`` agent
            of ``uav-evaluate`` reads it.
        observation: the observation wrappers of :mod:`baselines.wrappers` the policy sees through,
            ``[{"wrapper": NAME, "kwargs": {...}}, ...]`` with ``NAME`` in
            :data:`baselines.agents.sb3.OBSERVATION_WRAPPERS` (``CornerEstimatedState``,
            ``MapEstimatedState``, ``OdometryEstimatedState``, ``LaserFeatures``), applied in this
            order on the command wrapper (or the registered environment), under the action repeat
            (:class:`train.envs.EnvSettings`); ``None`` for none. Written to ``config.yaml`` under
            ``observation`` for the ``sb3:`` agent.
        plans: floor plans of the training copies (``floor_plan`` values: a plan file or a packaged
            name): copy ``k`` flies ``plans[k % len(plans)]`` and the seeded evaluations fly
            ``plans[0]``; ``None`` for the environment's ``env_kwargs`` alone. The environment's own
            plan stays fixed within a copy (a hover task cannot change its plan at a reset), so
            the policy meets ``min(n_envs, len(plans))`` plans in training.
        eval_freq: policy steps (all copies together) between evaluations; 0 disables them.
        n_eval_episodes: episodes per evaluation.
        eval_seed: seed of the first evaluation episode; episode ``i`` is reset with ``eval_seed + i``.
        checkpoint_freq: policy steps (all copies together) between checkpoints; 0 disables them.
        algo_kwargs: constructor arguments of the algorithm, as written in the file.
    """

    env_id: str
    algo: str
    n_timesteps: int
    n_envs: int
    policy: str
    normalize: dict[str, Any] | None
    env_kwargs: dict[str, Any]
    obs_keys: list[str] | None
    delta_keys: list[str] | None
    frame_stack: int
    action_repeat: int
    eval_freq: int
    n_eval_episodes: int
    eval_seed: int
    checkpoint_freq: int
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    command: dict[str, Any] | None = None
    plans: list[str] | None = None
    observation: list[dict[str, Any]] | None = None

    def env_settings(self) -> EnvSettings:
        """The environment and observation wrappers of this run."""
        from train.envs import EnvSettings

        keys = None if self.obs_keys is None else tuple(self.obs_keys)
        deltas = None if self.delta_keys is None else tuple(self.delta_keys)
        return EnvSettings(
            self.env_id,
            dict(self.env_kwargs),
            keys,
            deltas,
            self.frame_stack,
            self.action_repeat,
            command=None if self.command is None else dict(self.command),
            observation=None if self.observation is None else tuple(dict(e) for e in self.observation),
        )

    def copy_settings(self) -> list[EnvSettings]:
        """The environment of each training copy: :meth:`env_settings` with copy ``k``'s plan."""
        from dataclasses import replace

        base = self.env_settings()
        if not self.plans:
            return [base] * self.n_envs
        return [
            replace(base, env_kwargs={**base.env_kwargs, "floor_plan": self.plans[k % len(self.plans)]})
            for k in range(self.n_envs)
        ]

    def eval_settings(self) -> EnvSettings:
        """The environment of the seeded evaluations (the first plan of ``plans``, if any)."""
        return self.copy_settings()[0]


def check_command(setting: Any, where: str = "command") -> dict[str, Any] | None:
    """Check a ``command`` setting and return it in its canonical form.

    Args:
        setting: ``None`` (raw sticks), a wrapper name, or ``{"wrapper": NAME, "kwargs": {...}}``
            with ``NAME`` one of :data:`baselines.agents.sb3.COMMAND_WRAPPERS`.
        where: what to call the setting in the error message.

    Returns:
        ``None``, or ``{"wrapper": NAME, "kwargs": dict}``.

    Raises:
        ValueError: for an unknown wrapper name (the message names it and the choices) or a setting
            of the wrong form. The wrapper's own arguments are checked when it is built.
    """
    from baselines.agents.sb3 import COMMAND_WRAPPERS

    if setting is None:
        return None
    if isinstance(setting, str):
        setting = {"wrapper": setting}
    if not isinstance(setting, Mapping) or "wrapper" not in setting or set(setting) - {"wrapper", "kwargs"}:
        raise ValueError(
            f"{where} must be a wrapper name or {{wrapper: NAME, kwargs: {{...}}}}, got {setting!r}"
        )
    name = setting["wrapper"]
    if name not in COMMAND_WRAPPERS:
        raise ValueError(
            f"{where}: unknown command wrapper {name!r}; choose one of {', '.join(COMMAND_WRAPPERS)}"
        )
    kwargs = setting.get("kwargs") or {}
    if not isinstance(kwargs, Mapping) or not all(isinstance(k, str) for k in kwargs):
        raise ValueError(f"{where}: kwargs must be a mapping of argument names, got {kwargs!r}")
    return {"wrapper": str(name), "kwargs": dict(kwargs)}


def check_observation(setting: Any, where: str = "observation") -> list[dict[str, Any]] | None:
    """Check an ``observation`` setting and return it in its canonical form.

    Args:
        setting: ``None``, a wrapper name or comma-separated names, ``{"wrapper": NAME, "kwargs":
            {...}}``, or a list of names and such mappings, with ``NAME`` in
            :data:`baselines.agents.sb3.OBSERVATION_WRAPPERS`
            (:func:`baselines.agents.sb3.observation_setting`).
        where: what to call the setting in the error message.

    Returns:
        ``None``, or ``[{"wrapper": NAME, "kwargs": dict}, ...]`` in the order they are applied.

    Raises:
        ValueError: for an unknown or repeated name (the message names it and the choices) or a
            setting of the wrong form. The wrappers' own arguments are checked when they are built.
    """
    from baselines.agents.sb3 import observation_setting

    return observation_setting(setting, where)


def load_hyperparams(path: str | Path = DEFAULT_HYPERPARAMS) -> dict[str, Any]:
    """Read the hyperparameter file.

    Args:
        path: YAML file with a ``defaults`` mapping and one mapping per environment id.

    Returns:
        The parsed mapping.

    Raises:
        ValueError: if the file is not a mapping with a ``defaults`` mapping of algorithms.
    """
    data = yaml.safe_load(Path(path).read_text())
    if not isinstance(data, dict) or not isinstance(data.get("defaults"), dict):
        raise ValueError(f"{path}: expected a mapping with a 'defaults' mapping of algorithms")
    for env_id, per_algo in data.items():
        if not isinstance(per_algo, dict) or not all(isinstance(v, dict) for v in per_algo.values()):
            raise ValueError(f"{path}: entry {env_id!r} must map algorithm names to mappings of settings")
    return data


def resolve(
    env_id: str,
    algo: str,
    hyperparams: Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> RunConfig:
    """Merge the defaults, the environment's entry and command-line overrides for one run.

    Args:
        env_id: Gymnasium id; it must be registered (``uav_envs`` ids are registered on import).
        algo: algorithm name (``ppo``, ``sac``, ``a2c``, ``td3``).
        hyperparams: parsed file (:func:`load_hyperparams`); the packaged file when ``None``.
        overrides: settings that replace the file's, e.g. ``{"n_timesteps": 1000}``; ``None`` values
            are ignored.

    Returns:
        The resolved configuration.

    Raises:
        ValueError: for an unregistered environment id, an unknown algorithm, a setting that is
            neither a run setting nor an argument of the algorithm, or an argument of the
            algorithm out of its range (:func:`check_algo_kwargs`).
    """
    import gymnasium

    import uav_envs  # noqa: F401  (registers the uav_envs ids)

    if env_id not in gymnasium.registry:
        ours = sorted(k for k in gymnasium.registry if k.startswith("uav_envs/"))
        raise ValueError(f"unknown environment id {env_id!r}; registered uav_envs ids: {ours}")
    classes = algorithm_classes()
    if algo not in classes:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {sorted(classes)}")
    hp = load_hyperparams() if hyperparams is None else hyperparams
    if algo not in hp["defaults"]:
        raise ValueError(f"no defaults for algorithm {algo!r} in the hyperparameter file")
    merged: dict[str, Any] = dict(hp["defaults"][algo])
    merged.update(hp.get(env_id, {}).get(algo, {}))
    merged.update({k: v for k, v in (overrides or {}).items() if v is not None})

    allowed = set(inspect.signature(classes[algo].__init__).parameters) - {"self", "policy", *RESERVED_KEYS}
    unknown = sorted(set(merged) - allowed - set(RUN_KEYS))
    if unknown:
        raise ValueError(
            f"{env_id}/{algo}: unknown settings {unknown}; run settings are {list(RUN_KEYS)}, "
            f"{classes[algo].__name__} takes {sorted(allowed)}"
        )
    normalize = merged.pop("normalize", True)
    if normalize is True:
        normalize = {}
    elif normalize is False or normalize is None:
        normalize = None
    elif not isinstance(normalize, dict):
        raise ValueError(f"{env_id}/{algo}: normalize must be true, false or a mapping, got {normalize!r}")
    run = {k: merged.pop(k) for k in RUN_KEYS if k in merged}
    check_algo_kwargs(merged, f"{env_id}/{algo}")
    for key in ("n_timesteps", "n_envs"):
        if key not in run or whole_number(run[key], key, f"{env_id}/{algo}") < 1:
            raise ValueError(f"{env_id}/{algo}: {key} must be a positive integer, got {run.get(key)!r}")
    for key in (
        "frame_stack",
        "action_repeat",
        "eval_freq",
        "n_eval_episodes",
        "eval_seed",
        "checkpoint_freq",
    ):
        if key in run:
            run[key] = whole_number(run[key], key, f"{env_id}/{algo}")
    return RunConfig(
        env_id=env_id,
        algo=algo,
        n_timesteps=int(run["n_timesteps"]),
        n_envs=int(run["n_envs"]),
        policy=str(run.get("policy", "auto")),
        normalize=normalize,
        env_kwargs=dict(run.get("env_kwargs") or {}),
        obs_keys=None if run.get("obs_keys") is None else [str(k) for k in run["obs_keys"]],
        delta_keys=None if run.get("delta_keys") is None else [str(k) for k in run["delta_keys"]],
        frame_stack=int(run.get("frame_stack", 1)),
        action_repeat=int(run.get("action_repeat", 1)),
        eval_freq=int(run.get("eval_freq", 10000)),
        n_eval_episodes=int(run.get("n_eval_episodes", 10)),
        eval_seed=int(run.get("eval_seed", 1000)),
        checkpoint_freq=int(run.get("checkpoint_freq", 0)),
        algo_kwargs=merged,
        command=check_command(run.get("command"), f"{env_id}/{algo}: command"),
        plans=_check_plans(run.get("plans"), f"{env_id}/{algo}: plans"),
        observation=check_observation(run.get("observation"), f"{env_id}/{algo}: observation"),
    )


def whole_number(value: Any, key: str, where: str) -> int:
    """``value`` as an ``int`` where it is a whole number (an ``int``, or a float such as ``2.0``).

    Raises:
        ValueError: Naming ``where`` and ``key``, for a bool, text, or a number with a fraction
            (``1.5`` would otherwise be cut to 1 without a word).
    """
    if isinstance(value, bool) or not isinstance(value, int | float) or value != value or value % 1 != 0:
        raise ValueError(f"{where}: {key} must be a whole number, got {value!r}")
    return int(value)


def _check_plans(value: Any, where: str) -> list[str] | None:
    if value is None:
        return None
    if not isinstance(value, list) or not value or not all(isinstance(p, str) and p for p in value):
        raise ValueError(f"{where} must be a non-empty list of plan files or names, got {value!r}")
    return [str(p) for p in value]


def _numbers(value: Any, key: str) -> list[tuple[str, float]]:
    """The numbers (not booleans) in ``value`` and its nested mappings and lists, by dotted key."""
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [(key, float(value))]
    if isinstance(value, Mapping):
        return [n for k, v in value.items() for n in _numbers(v, f"{key}.{k}")]
    if isinstance(value, list | tuple):
        return [n for i, v in enumerate(value) for n in _numbers(v, f"{key}[{i}]")]
    return []


def schedule_value(key: str, value: str) -> float:
    """The initial value of a ``"lin_<value>"`` schedule.

    Raises:
        ValueError: naming ``key`` when ``value`` is not ``lin_`` and a number.
    """
    try:
        if not value.startswith("lin_"):
            raise ValueError
        return float(value[4:])
    except ValueError:
        raise ValueError(f"{key}: expected a number or 'lin_<value>', got {value!r}") from None


def check_algo_kwargs(algo_kwargs: Mapping[str, Any], where: str = "settings") -> None:
    """Check the algorithm's arguments that the algorithm (or torch) would refuse late or not at all.

    Every number, also inside ``policy_kwargs``, must be finite (a NaN learning rate or discount
    trains nothing); :data:`POSITIVE_KEYS` must be positive and :data:`UNIT_KEYS` in ``[0, 1]``.
    The algorithm's constructor checks the rest when the model is built.

    Args:
        algo_kwargs: :attr:`RunConfig.algo_kwargs`, as written in the file.
        where: what to call the settings in the error message (e.g. ``ENV_ID/ALGO``).

    Raises:
        ValueError: naming the argument and the value it got.
    """
    for key, value in algo_kwargs.items():
        for name, number in _numbers(value, key):
            if not math.isfinite(number):
                raise ValueError(f"{where}: {name} must be a finite number, got {number!r}")
    for key in POSITIVE_KEYS:
        value = algo_kwargs.get(key)
        if value is None:
            continue
        try:
            number = schedule_value(key, value) if isinstance(value, str) else value
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        if isinstance(number, bool) or not isinstance(number, int | float) or not 0 < number < math.inf:
            raise ValueError(
                f"{where}: {key} must be a positive number or 'lin_<value>' with a positive value, "
                f"got {value!r}"
            )
    for key in UNIT_KEYS:
        value = algo_kwargs.get(key)
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int | float) or not 0 <= value <= 1:
            raise ValueError(f"{where}: {key} must be a number in [0, 1], got {value!r}")


def linear_schedule(initial: float) -> Callable[[float], float]:
    """A learning-rate or clip-range schedule falling linearly from ``initial`` to 0.

    Args:
        initial: value at the start of training.

    Returns:
        A function of SB3's remaining progress (1 at the start, 0 at the end).
    """

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def build_algo_kwargs(algo_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Turn the file's values into constructor arguments (schedules, activation classes).

    Args:
        algo_kwargs: :attr:`RunConfig.algo_kwargs`.

    Returns:
        Keyword arguments for the algorithm's constructor.

    Raises:
        ValueError: for a malformed schedule string or an unknown activation name.
    """
    import torch.nn

    out = dict(algo_kwargs)
    for key in ("learning_rate", "clip_range"):
        value = out.get(key)
        if isinstance(value, str):
            out[key] = linear_schedule(schedule_value(key, value))
    policy_kwargs = dict(out.get("policy_kwargs") or {})
    activation = policy_kwargs.get("activation_fn")
    if isinstance(activation, str):
        classes = {
            "tanh": torch.nn.Tanh,
            "relu": torch.nn.ReLU,
            "elu": torch.nn.ELU,
            "leaky_relu": torch.nn.LeakyReLU,
        }
        if activation not in classes:
            raise ValueError(
                f"policy_kwargs.activation_fn: unknown {activation!r}, choose one of {ACTIVATIONS}"
            )
        policy_kwargs["activation_fn"] = classes[activation]
    if policy_kwargs:
        out["policy_kwargs"] = policy_kwargs
    return out
