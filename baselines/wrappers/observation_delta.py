"""Per-step changes of Dict observation entries, for policies that should see rates of change.

The policies of ``train/`` and the ``sb3:`` agent that replays them (:mod:`baselines.agents.sb3`)
share this wrapper, so that a saved policy runs through the installed package alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np


class ObservationDelta(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Add the per-step change of chosen Dict entries as new entries ``<key>_delta``.

    ``obs[key + "_delta"] = obs[key] - previous obs[key]`` (zero after ``reset``). A feed-forward
    policy gets rates of change this way, e.g. the vehicle's velocity in the heading frame from the
    goal vector: ``-goal_delta / dt`` [m/s]. Stacking frames carries the same information, but as
    a small difference of two large, nearly equal inputs, which a network learns slowly.

    Args:
        env: environment with a ``Dict`` observation space.
        keys: entries to difference; each must be a ``Box``.

    Raises:
        TypeError: if ``keys`` is not a list or tuple of names (a bare string is refused: its
            letters are not keys).
        ValueError: if the space is not a ``Dict``, a key is missing, given twice or not a
            ``Box``, or a ``<key>_delta`` entry exists already.

    Example:
        >>> import gymnasium as gym, numpy as np
        >>> from gymnasium.wrappers import TransformObservation
        >>> space = gym.spaces.Dict({"x": gym.spaces.Box(-10.0, 10.0, (1,), np.float32)})
        >>> base = gym.make("Pendulum-v1")
        >>> env = TransformObservation(base, lambda o: {"x": o[:1].astype(np.float32)}, space)
        >>> env = ObservationDelta(env, ["x"])
        >>> obs, _ = env.reset(seed=0)
        >>> obs["x_delta"].tolist()
        [0.0]
        >>> nxt, *_ = env.step(np.zeros(1, np.float32))
        >>> bool(np.allclose(nxt["x_delta"], nxt["x"] - obs["x"]))
        True
    """

    def __init__(self, env: gym.Env, keys: Sequence[str]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, keys=keys)
        gym.ObservationWrapper.__init__(self, env)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Dict):
            raise ValueError(f"ObservationDelta needs a Dict observation space, got {space}")
        if isinstance(keys, str) or not isinstance(keys, Sequence):
            raise TypeError(
                f"ObservationDelta: keys must be a list of entry names, e.g. ['imu'], got {keys!r}"
            )
        keys = list(keys)
        if len(keys) == 0:
            raise ValueError("ObservationDelta needs at least one key")
        if len(set(keys)) != len(keys):
            raise ValueError(f"ObservationDelta: a key is given twice in {keys}")
        spaces = dict(space.spaces)
        delta_spaces: dict[str, gym.spaces.Box] = {}
        for key in keys:
            sub = spaces.get(key)
            if not isinstance(sub, gym.spaces.Box):
                raise ValueError(f"ObservationDelta: key {key!r} is not a Box entry of {sorted(spaces)}")
            if f"{key}_delta" in spaces:
                raise ValueError(f"ObservationDelta: the space already has {key}_delta")
            width = np.asarray(sub.high, dtype=np.float64) - np.asarray(sub.low, dtype=np.float64)
            delta_spaces[key] = gym.spaces.Box(
                (-width).astype(sub.dtype), width.astype(sub.dtype), sub.shape, sub.dtype
            )
            spaces[f"{key}_delta"] = delta_spaces[key]
        self.keys = tuple(keys)
        self._delta_spaces = delta_spaces
        self.observation_space = gym.spaces.Dict(spaces)
        self._previous: dict[str, np.ndarray] | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        """Reset; the deltas of the first observation are zero."""
        self._previous = None
        return super().reset(seed=seed, options=options)

    def observation(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The observation with the ``<key>_delta`` entries added."""
        out = dict(observation)
        for key in self.keys:
            value = np.asarray(observation[key])
            previous = value if self._previous is None else self._previous[key]
            space = self._delta_spaces[key]
            out[f"{key}_delta"] = np.clip(value - previous, space.low, space.high).astype(space.dtype)
        self._previous = {key: np.array(observation[key], copy=True) for key in self.keys}
        return out
