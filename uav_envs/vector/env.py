"""N vehicles in one process behind Gymnasium's native vector API.

:class:`UavVectorEnv` is the ``vector_entry_point`` of every registered id:

>>> import gymnasium, uav_envs
>>> envs = gymnasium.make_vec("uav_envs/QuadHover-v0", num_envs=4, vectorization_mode="vector_entry_point")
>>> obs, info = envs.reset(seed=0)
>>> obs["laser"].shape, info["state"]["position"].shape
((4, 1081), (4, 3))
>>> envs.close()

Semantics: N separate environments. Vehicle ``i`` is a task environment of its own (its own
PyBullet world, airframe, sensors, task and generators: the vehicles neither see nor touch each
other), built from the same keywords as ``gymnasium.make(id, **kwargs)``. ``reset(seed=s)``
seeds vehicle ``i`` with ``s + i`` (a list gives one seed each), as
:class:`gymnasium.vector.SyncVectorEnv` does, so vehicle ``i``'s observations, rewards, flags
and ``info`` equal to the bit those of ``gymnasium.make(id)`` reset with seed ``s + i`` and
given the same actions, across the episode ends too. The time limit of the registration
(``max_episode_steps``) truncates as :class:`gymnasium.wrappers.TimeLimit` does.

Autoreset follows :class:`gymnasium.vector.AutoresetMode` (``metadata["autoreset_mode"]``):
``NEXT_STEP`` (the default) resets a vehicle on the step after its episode ended, ignoring that
step's action and returning the first observation with reward 0 and both flags ``False``;
``SAME_STEP`` resets at once and returns the last observation and ``info`` in
``info["final_obs"]`` / ``info["final_info"]``; ``DISABLED`` leaves it to ``reset(options=
{"reset_mask": mask})``.

What is shared across the vehicles: the vector's own loop (one time limit, one action check, the
sticks clipped in one call, no wrapper chain per vehicle), the physics sub-steps (interleaved,
one read per body and sub-step, the airframes' wrenches in one compiled call, the sensors'
states converted together; :mod:`uav_envs.vector.physics`), the sensors' scheduling (once per
vehicle and step instead of once per sub-step; :mod:`uav_envs.vector.schedule`), the IMU and
barometer samples (taken for all vehicles at once with the same floats), the laser scans (the
vehicles' swept scans on one static scene in one Embree call, their noise in one set of array
calls), see :mod:`uav_envs.vector.lockstep`, and the steps' ends (:mod:`uav_envs.vector.ends`:
the tilt and bounds checks in one comparison each, the observation one stacked array per key,
the goal clipped in arrays, the vector ``info`` built from each entry's values over the
vehicles, the per-vehicle dicts of :attr:`UavVectorEnv.env_infos` only when asked for).
PyBullet's engine step, the contacts, the crash rules and the task's terms still run per
vehicle, with the single environment's code; every batched part reproduces the single code's
floats, which is what keeps the numbers identical. :meth:`UavVectorEnv.step_some` steps only
some of the vehicles (an action repeat, :mod:`uav_envs.vector.training`).
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from uav_envs.envs.base import Obs, UavEnv
from uav_envs.vector.ends import StepEnds, StepOutput
from uav_envs.vector.info import InfoBatcher, merge_infos
from uav_envs.vector.lockstep import can_step_together, step_together_ends


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    if isinstance(mode, AutoresetMode):
        return mode
    try:
        return AutoresetMode(mode)
    except ValueError:
        known = [m.value for m in AutoresetMode]
        raise ValueError(f"autoreset_mode must be one of {known}, got {mode!r}") from None


class UavVectorEnv(VectorEnv[Obs, NDArray[np.float32], NDArray[Any]]):
    """N vehicles of one task environment class, stepped together.

    Args:
        num_envs: Number of vehicles N (at least 1).
        max_episode_steps: Steps after which an episode is truncated (the registration's; ``None``
            for none).
        autoreset_mode: :class:`gymnasium.vector.AutoresetMode` or its value.
        env_class: The task environment class, or ``"module:Class"`` (subclasses fix it).
        **kwargs: The environment's keywords, as for ``gymnasium.make`` (every vehicle gets them).

    Attributes:
        envs: The N task environments (unwrapped), vehicle ``i`` at index ``i``.
        env_infos: The per-vehicle ``info`` dicts behind the last call's vector ``info``, in
            vehicle order (:meth:`step`: every vehicle's; a ``reset_mask`` reset: the reset
            vehicles'); what an adapter to a list-of-dicts API (stable-baselines3) hands on
            (built on the first read after a step of every vehicle).
        single_observation_space: One vehicle's observation space.
        single_action_space: One vehicle's sticks, ``Box(-1, 1, (4,), float32)``.

    Raises:
        ValueError: For ``num_envs < 1``, an unknown ``autoreset_mode``, ``render_mode="human"``
            with more than one vehicle (PyBullet opens one GUI per process) or a negative
            ``max_episode_steps``.
    """

    #: The task environment class (``"module:Class"``) of a subclass.
    env_class: ClassVar[str | type[UavEnv] | None] = None
    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        env_class: str | type[UavEnv] | None = None,
        **kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, int | np.integer)
            or max_episode_steps < 1
        ):
            raise ValueError(f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}")
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        render_mode = kwargs.get("render_mode")
        if render_mode == "human" and num_envs > 1:
            raise ValueError(
                'render_mode="human" opens PyBullet\'s GUI, of which a process has one: use num_envs=1 '
                'or render_mode="rgb_array"'
            )
        cls = self._env_type(env_class if env_class is not None else type(self).env_class)
        self.num_envs = int(num_envs)
        self.max_episode_steps = max_episode_steps
        self.envs: list[UavEnv] = []
        try:
            for _ in range(self.num_envs):
                self.envs.append(cls(**kwargs))
        except BaseException:
            for env in self.envs:
                env.close()
            raise
        first = self.envs[0]
        self.render_mode = render_mode
        self.metadata = {
            **first.metadata,
            "render_modes": ["rgb_array"] if self.num_envs > 1 else list(first.metadata["render_modes"]),
            "autoreset_mode": self.autoreset_mode,
        }
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._keys = tuple(self.single_observation_space.spaces)
        self._info = InfoBatcher(self.num_envs)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._started = np.zeros(self.num_envs, dtype=np.bool_)
        self._ends: StepEnds | None = None
        self._env_infos: tuple[dict[str, Any], ...] = ()
        # The vehicles' steps with their IMU and laser samples taken together (vector.lockstep),
        # where that gives the single environment's numbers (base-class step, physics timing).
        self._together = all(can_step_together(env) for env in self.envs)
        self._lockstep_cache: dict[str, Any] = {}

    @staticmethod
    def _env_type(env_class: str | type[UavEnv] | None) -> type[UavEnv]:
        if env_class is None:
            raise ValueError("UavVectorEnv needs env_class (a UavEnv subclass or 'module:Class')")
        if isinstance(env_class, str):
            module, _, name = env_class.partition(":")
            env_class = getattr(importlib.import_module(module), name)
        if not (isinstance(env_class, type) and issubclass(env_class, UavEnv)):
            raise ValueError(f"env_class must be a UavEnv subclass, got {env_class!r}")
        return env_class

    # ------------------------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Reset the vehicles (all, or those of ``options["reset_mask"]``).

        Args:
            seed: ``None`` (fresh entropy), an int ``s`` (vehicle ``i`` gets ``s + i``) or one
                seed per vehicle.
            options: Passed to each vehicle's reset; ``"reset_mask"``, a bool array ``(N,)``,
                resets only those vehicles (the others keep their episodes).

        Returns:
            The observations (every vehicle's, the reset ones new) and the reset vehicles' ``info``.
        """
        n = self.num_envs
        seeds: list[int | None]
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"reset: {len(seeds)} seeds given for num_envs={n}")
        options = dict(options) if options else None
        mask = np.ones(n, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            mask = options.pop("reset_mask")
            if not isinstance(mask, np.ndarray) or mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},), got {mask!r}")
            if not mask.any():
                raise ValueError("options['reset_mask'] must select at least one vehicle")
        infos: list[dict[str, Any]] = []
        for i in map(int, np.flatnonzero(mask)):
            env = self.envs[i]
            obs_i, info_i = env.reset(seed=seeds[i], options=options)
            self._last_obs(i, obs_i)
            infos.append(info_i)
            self._elapsed[i] = 0
            self._autoreset[i] = False
            self._started[i] = True
        self.env_infos = tuple(infos)
        info = self._info.batch(infos) if mask.all() else merge_infos(infos, n, np.flatnonzero(mask))
        return self._observation(), info

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[Obs, NDArray[Any], NDArray[Any], NDArray[Any], dict[str, Any]]:
        """One control step of every vehicle.

        Args:
            actions: Sticks, shape ``(N, 4)``; row ``i`` goes to vehicle ``i`` (see the single
                environment's ``step``).

        Returns:
            ``obs`` (each entry ``(N, ...)``), ``rewards (N,)``, ``terminations (N,)``,
            ``truncations (N,)`` and the vector ``info``.

        Raises:
            ValueError: For actions of another shape than ``(N, 4)``.
            RuntimeError: Before :meth:`reset`.
            StickInputError: For a NaN or infinite stick (from the vehicle it was meant for).
        """
        return self._step(actions, None)

    def step_some(
        self, actions: NDArray[np.float32], active: NDArray[np.bool_]
    ) -> tuple[Obs, NDArray[Any], NDArray[Any], NDArray[Any], dict[str, Any]]:
        """One control step of the vehicles of ``active`` only (an action repeat whose vehicles
        end at different steps, :class:`uav_envs.vector.training.TrainingVectorEnv`).

        The other vehicles are left as they are: their observation rows are unchanged, their
        reward is 0 and their flags ``False``, and the vector ``info`` masks them out;
        :attr:`env_infos` holds the stepped vehicles' dicts, in vehicle order.

        Args:
            actions: Sticks, shape ``(N, 4)`` (the rows of inactive vehicles are not looked at).
            active: Which vehicles step, bool ``(N,)``.

        Raises:
            ValueError: For actions of another shape than ``(N, 4)`` or a bad ``active``.
        """
        active = np.asarray(active)
        if active.shape != (self.num_envs,) or active.dtype != np.bool_:
            raise ValueError(f"active must be a bool array of shape ({self.num_envs},), got {active!r}")
        return self._step(actions, active)

    def _step(
        self, actions: NDArray[np.float32], active: NDArray[np.bool_] | None
    ) -> tuple[Obs, NDArray[Any], NDArray[Any], NDArray[Any], dict[str, Any]]:
        a = np.asarray(actions)
        if a.shape != (self.num_envs, 4):
            raise ValueError(f"actions must have shape ({self.num_envs}, 4), got {a.shape}")
        if not self._started.all():
            raise RuntimeError("UavVectorEnv: call reset() before step()")
        n = self.num_envs
        moving = np.ones(n, dtype=np.bool_) if active is None else active
        rewards = np.zeros(n, dtype=np.float64)
        terminated = np.zeros(n, dtype=np.bool_)
        truncated = np.zeros(n, dtype=np.bool_)
        infos: list[dict[str, Any]] = []
        finals: list[dict[str, Any]] = []
        final_ids: list[int] = []
        mode = self.autoreset_mode
        limit = self.max_episode_steps
        if mode is AutoresetMode.DISABLED and (self._autoreset & moving).any():
            i = int(np.flatnonzero(self._autoreset & moving)[0])
            raise RuntimeError(
                f"vehicle {i}'s episode has ended: with autoreset_mode DISABLED, reset it "
                "with reset(options={'reset_mask': mask}) first"
            )
        stepping = [i for i in range(n) if moving[i] and not self._autoreset[i]]
        together: dict[int, StepOutput] = {}
        if self._together and stepping:
            done = step_together_ends([self.envs[i] for i in stepping], a[stepping], self._lockstep_cache)
            if isinstance(done, StepEnds):
                if len(stepping) == n and self._all_step(done):
                    return self._all_stepped(done)
                done = [done.output(j) for j in range(len(done))]
            together = dict(zip(stepping, done, strict=True))
        for i, env in enumerate(self.envs):
            if not moving[i]:
                continue
            if self._autoreset[i]:
                obs_i, info_i = env.reset()
                self._elapsed[i] = 0
            else:
                obs_i, r, term, _, info_i = together[i] if together else env.step(a[i])
                self._elapsed[i] += 1
                rewards[i] = r
                terminated[i] = term
                truncated[i] = limit is not None and self._elapsed[i] >= limit
                if mode is AutoresetMode.SAME_STEP and (terminated[i] or truncated[i]):
                    finals.append({"final_obs": obs_i, "final_info": info_i})
                    final_ids.append(i)
                    obs_i, info_i = env.reset()
                    self._elapsed[i] = 0
            self._last_obs(i, obs_i)
            infos.append(info_i)
        if mode is not AutoresetMode.SAME_STEP:
            self._autoreset = np.where(moving, terminated | truncated, self._autoreset)
        self.env_infos = tuple(infos)
        info = self._info.batch(infos) if active is None else merge_infos(infos, n, np.flatnonzero(moving))
        if finals:
            info = {**merge_infos(finals, n, final_ids), **info}
        return self._observation(), rewards, terminated, truncated, info

    def _all_step(self, ends: StepEnds) -> bool:
        """Whether a step in which every vehicle stepped can be finished from the columns: no
        vehicle is reset at once (``SAME_STEP`` with an episode's end)."""
        if self.autoreset_mode is not AutoresetMode.SAME_STEP:
            return True
        limit = self.max_episode_steps
        ended = np.asarray(ends.terminated, dtype=np.bool_)
        if limit is not None:
            ended |= self._elapsed + 1 >= limit
        return not bool(ended.any())

    def _all_stepped(
        self, ends: StepEnds
    ) -> tuple[Obs, NDArray[Any], NDArray[Any], NDArray[Any], dict[str, Any]]:
        """The end of a step in which every vehicle stepped (:meth:`_step`'s loop, in arrays)."""
        self._elapsed += 1
        rewards = np.array(ends.rewards, dtype=np.float64)
        terminated = np.array(ends.terminated, dtype=np.bool_)
        limit = self.max_episode_steps
        truncated = self._elapsed >= limit if limit is not None else np.zeros(self.num_envs, dtype=np.bool_)
        if not hasattr(self, "_obs"):
            self._last_obs(0, ends.output(0)[0])
        for key in self._keys:
            self._obs[key] = ends.obs[key]
        if self.autoreset_mode is not AutoresetMode.SAME_STEP:
            self._autoreset = terminated | truncated
        self._ends = ends
        info = self._info.batch_columns(ends.columns(), lambda: self.env_infos)
        return self._observation(), rewards, terminated, truncated, info

    @property
    def env_infos(self) -> tuple[dict[str, Any], ...]:
        """The per-vehicle ``info`` dicts behind the last call's vector ``info`` (see the class)."""
        if self._ends is not None:
            ends, self._ends = self._ends, None
            self._env_infos = tuple(ends.info(j) for j in range(len(ends)))
        return self._env_infos

    @env_infos.setter
    def env_infos(self, value: tuple[dict[str, Any], ...]) -> None:
        self._ends = None
        self._env_infos = value

    def render(self) -> tuple[Any, ...] | None:
        """Each vehicle's frame (``rgb_array``: ``uint8 (H, W, 3)``), or ``None`` without a render mode."""
        if self.render_mode is None:
            return None
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        """Release every vehicle's PyBullet world (safe to call more than once)."""
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ per-vehicle access
    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` of every vehicle's environment (or read the attribute)."""
        out = []
        for env in self.envs:
            attr = getattr(env, name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(out)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name`` of every vehicle's environment."""
        return tuple(getattr(env, name) for env in self.envs)

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of each vehicle's environment (one value, or one per vehicle)."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"set_attr: {len(values)} values for num_envs={self.num_envs}")
        for env, value in zip(self.envs, values, strict=True):
            setattr(env, name, value)

    # -------------------------------------------------------------------------- internals
    def _last_obs(self, i: int, obs: Obs) -> None:
        if not hasattr(self, "_obs"):
            self._obs: dict[str, NDArray[Any]] = {
                key: np.zeros((self.num_envs, *value.shape), dtype=value.dtype) for key, value in obs.items()
            }
        for key in self._keys:
            self._obs[key][i] = obs[key]

    def _observation(self) -> Obs:
        # Copies: the caller may keep them across steps.
        return {key: self._obs[key].copy() for key in self._keys}


def _vector_class(name: str, env_class: str) -> type[UavVectorEnv]:
    target = env_class.replace(":", ".")
    doc = f"""N vehicles of :class:`{target}` in one process (see :class:`UavVectorEnv`)."""
    return type(name, (UavVectorEnv,), {"env_class": env_class, "__doc__": doc, "__module__": __name__})


#: The vector classes, the ``vector_entry_point`` of the ids (one per task environment class).
HoverVectorEnv = _vector_class("HoverVectorEnv", "uav_envs.envs.hover:HoverEnv")
WallFollowVectorEnv = _vector_class("WallFollowVectorEnv", "uav_envs.envs.wall_follow:WallFollowEnv")
WaypointsVectorEnv = _vector_class("WaypointsVectorEnv", "uav_envs.envs.waypoints:WaypointsEnv")
NavigateVectorEnv = _vector_class("NavigateVectorEnv", "uav_envs.envs.navigate:NavigateEnv")
SAFMCVectorEnv = _vector_class("SAFMCVectorEnv", "uav_envs.envs.safmc:SAFMCEnv")


__all__ = [
    "HoverVectorEnv",
    "NavigateVectorEnv",
    "SAFMCVectorEnv",
    "UavVectorEnv",
    "WallFollowVectorEnv",
    "WaypointsVectorEnv",
]
