"""The observation wrappers and action repeat of a training configuration, across N vehicles.

A training run often flies the environment through wrappers: an action held for several control
steps (``ActionRepeat``), a subset of the observation's entries (``gymnasium.wrappers.
FilterObservation``) and the change of some entries since the previous decision
(``ObservationDelta``), applied to each single environment in that order. :class:`TrainingVectorEnv`
does the same to the N vehicles of a :class:`~uav_envs.vector.UavVectorEnv` with one ``numpy``
call per entry, so that a native vector environment can run such a configuration:

* action repeat: each vehicle holds its action for ``action_repeat`` control steps, or until its
  episode ends; the rewards are summed in the order of the steps (each as ``float``), the
  observation and flags are those of its last step, and its ``info`` is its last step's with
  ``info["env_steps"]`` the steps taken. Vehicles that ended wait
  (:meth:`UavVectorEnv.step_some`) while the others finish their repeat;
* ``obs_keys``: the entries kept, in that order; the observation space is
  ``Dict({key: space[key]})``, as ``FilterObservation`` builds it;
* ``delta_keys``: ``obs[key + "_delta"] = clip(obs[key] - previous, -width, width)`` in the
  entry's dtype, ``width = high - low``, zero after a reset, as ``ObservationDelta`` gives it.

For the same seeds and actions each vehicle's observations, rewards, flags and ``info`` equal
those of the single environment with those wrappers, to the bit (``tests/vector/test_training.py``
checks it against stable-baselines3's ``DummyVecEnv`` of such environments). The vehicles'
episodes are reset by the caller (``reset(options={"reset_mask": mask})``): the vector
environment must have ``autoreset_mode`` ``DISABLED``, as
``train.vec_env.NativeVecEnv`` wants it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from uav_envs.envs.base import Obs
from uav_envs.vector.env import UavVectorEnv


class TrainingVectorEnv:
    """A :class:`~uav_envs.vector.UavVectorEnv` seen through a training run's wrappers.

    It has what ``train.vec_env.NativeVecEnv`` uses of a vector environment: ``reset`` (with
    ``options={"reset_mask": mask}``), ``step``, ``env_infos``, ``envs``, the spaces,
    ``autoreset_mode``, ``render`` and ``close``.

    Args:
        venv: The vector environment (``autoreset_mode`` ``DISABLED``).
        obs_keys: Observation entries to keep, in order; ``None`` keeps all.
        delta_keys: Entries (after the filter) whose change is added as ``<key>_delta``.
        action_repeat: Control steps per action, at least 1.

    Raises:
        ValueError: For another autoreset mode, ``action_repeat < 1``, no ``obs_keys``, a key the
            observation lacks, a delta of a non-``Box`` entry or of one whose ``_delta`` exists.
    """

    def __init__(
        self,
        venv: UavVectorEnv,
        obs_keys: Sequence[str] | None = None,
        delta_keys: Sequence[str] | None = None,
        action_repeat: int = 1,
    ) -> None:
        if venv.autoreset_mode is not AutoresetMode.DISABLED:
            raise ValueError(f"TrainingVectorEnv needs autoreset_mode DISABLED, got {venv.autoreset_mode}")
        if isinstance(action_repeat, bool) or int(action_repeat) != action_repeat or action_repeat < 1:
            raise ValueError(f"action_repeat must be an integer of at least 1, got {action_repeat!r}")
        self.venv = venv
        self.action_repeat = int(action_repeat)
        space = venv.single_observation_space
        assert isinstance(space, gymnasium.spaces.Dict)
        have = list(space.spaces)
        if obs_keys is not None:
            if len(obs_keys) == 0:
                raise ValueError("obs_keys must name at least one key, or be None for all")
            missing = sorted(set(obs_keys) - set(have))
            if missing:
                raise ValueError(f"obs_keys {missing} not in the observation keys {have}")
            space = gymnasium.spaces.Dict({key: space[key] for key in obs_keys})
        self.obs_keys: tuple[str, ...] = tuple(have if obs_keys is None else obs_keys)
        spaces = dict(space.spaces)
        self._bounds: dict[str, tuple[NDArray[Any], NDArray[Any], Any]] = {}
        for key in delta_keys or ():
            sub = spaces.get(key)
            if not isinstance(sub, gymnasium.spaces.Box):
                raise ValueError(f"delta_keys: {key!r} is not a Box entry of {sorted(spaces)}")
            if f"{key}_delta" in spaces:
                raise ValueError(f"delta_keys: the observation already has {key}_delta")
            width = np.asarray(sub.high, dtype=np.float64) - np.asarray(sub.low, dtype=np.float64)
            box = gymnasium.spaces.Box(
                (-width).astype(sub.dtype), width.astype(sub.dtype), sub.shape, sub.dtype
            )
            spaces[f"{key}_delta"] = box
            self._bounds[key] = (box.low, box.high, box.dtype)
        self.delta_keys: tuple[str, ...] = tuple(self._bounds)
        self.single_observation_space = gymnasium.spaces.Dict(spaces) if self.delta_keys else space
        self.single_action_space = venv.single_action_space
        self.observation_space = batch_space(self.single_observation_space, venv.num_envs)
        self.action_space = venv.action_space
        self.num_envs = venv.num_envs
        self.autoreset_mode = venv.autoreset_mode
        self.render_mode = venv.render_mode
        self.metadata = venv.metadata
        self.envs = venv.envs
        self.env_infos: tuple[dict[str, Any], ...] = ()
        self._previous: dict[str, NDArray[Any]] = {}
        self._delta: dict[str, NDArray[Any]] = {}

    # ------------------------------------------------------------------------------- API
    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Reset the vehicles (all, or those of ``options["reset_mask"]``), as the vector
        environment does; the reset vehicles' deltas are zero."""
        obs, info = self.venv.reset(seed=seed, options=options)
        mask = np.ones(self.num_envs, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
        self.env_infos = self.venv.env_infos
        return self._observe(obs, mask), info

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[Obs, NDArray[Any], NDArray[Any], NDArray[Any], dict[str, Any]]:
        """One decision of every vehicle: its action held for up to ``action_repeat`` steps.

        Returns:
            ``obs``, the summed ``rewards (N,)``, ``terminations``, ``truncations`` (of each
            vehicle's last step) and the vector ``info`` of the last call underneath; the
            per-vehicle dicts, each with ``"env_steps"``, are in :attr:`env_infos`.
        """
        n = self.num_envs
        total = np.zeros(n, dtype=np.float64)
        steps = np.zeros(n, dtype=np.int64)
        terminated = np.zeros(n, dtype=np.bool_)
        truncated = np.zeros(n, dtype=np.bool_)
        infos: list[dict[str, Any] | None] = [None] * n
        active = np.ones(n, dtype=np.bool_)
        obs: Obs = {}
        info: dict[str, Any] = {}
        while active.any():
            every = bool(active.all())
            obs, rewards, term, trunc, info = (
                self.venv.step(actions) if every else self.venv.step_some(actions, active)
            )
            ids = np.flatnonzero(active)
            # ActionRepeat's ``total += float(reward)``, one step after the other.
            total[ids] += rewards[ids]
            steps[ids] += 1
            terminated[ids] = term[ids]
            truncated[ids] = trunc[ids]
            for i, info_i in zip(ids.tolist(), self.venv.env_infos, strict=True):
                infos[i] = info_i
            active &= ~(term | trunc) & (steps < self.action_repeat)
        out: list[dict[str, Any]] = []
        for last, count in zip(infos, steps.tolist(), strict=True):
            assert last is not None
            out.append({**last, "env_steps": count})
        self.env_infos = tuple(out)
        return self._observe(obs, None), total, terminated, truncated, info

    def render(self) -> tuple[Any, ...] | None:
        """Each vehicle's frame (see :meth:`UavVectorEnv.render`)."""
        return self.venv.render()

    def close(self) -> None:
        """Close every vehicle's world."""
        self.venv.close()

    @property
    def unwrapped(self) -> UavVectorEnv:
        """The vector environment underneath."""
        return self.venv

    # -------------------------------------------------------------------------- internals
    def _observe(self, obs: Obs, reset: NDArray[np.bool_] | None) -> Obs:
        """The filtered observation with the deltas: after a decision (``reset`` ``None``) the
        change since the previous one; after a reset zero for the vehicles of ``reset`` and the
        last decision's for the others (whose observation the reset leaves as it was)."""
        out = {key: obs[key] for key in self.obs_keys}
        for key in self.delta_keys:
            value = obs[key]
            low, high, dtype = self._bounds[key]
            previous = self._previous.get(key)
            last = self._delta.get(key)
            if reset is None and previous is not None:
                delta = np.clip(value - previous, low, high).astype(dtype)
            elif reset is not None and not reset.all() and previous is not None and last is not None:
                delta = last.copy()
                delta[reset] = np.clip(value[reset] - value[reset], low, high).astype(dtype)
            else:
                delta = np.clip(value - value, low, high).astype(dtype)
            out[f"{key}_delta"] = delta
            self._previous[key] = value.copy()
            self._delta[key] = delta
        return out


def make_training_vector_env(
    env_id: str,
    num_envs: int,
    env_kwargs: dict[str, Any] | None = None,
    *,
    obs_keys: Sequence[str] | None = None,
    delta_keys: Sequence[str] | None = None,
    action_repeat: int = 1,
) -> TrainingVectorEnv:
    """``num_envs`` vehicles of ``env_id`` with a training run's wrappers (see the module).

    Args:
        env_id: A registered ``uav_envs`` id.
        num_envs: Number of vehicles, at least 1.
        env_kwargs: The environment's keywords (as for ``gymnasium.make``).
        obs_keys: Observation entries to keep; ``None`` for all.
        delta_keys: Entries whose change since the previous decision is added.
        action_repeat: Control steps per action.

    Raises:
        ValueError: For an id without a native vector environment, or bad wrapper settings.
    """
    vec = gymnasium.make_vec(
        env_id,
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.DISABLED,
        **dict(env_kwargs or {}),
    )
    if not isinstance(vec.unwrapped, UavVectorEnv):
        vec.close()
        raise ValueError(f"{env_id} has no native vector environment (got {type(vec.unwrapped).__name__})")
    try:
        return TrainingVectorEnv(vec.unwrapped, obs_keys, delta_keys, action_repeat)
    except ValueError:
        vec.close()
        raise


__all__ = ["TrainingVectorEnv", "make_training_vector_env"]
