"""Wrappers for training (``ObservationDelta`` lives in :mod:`baselines.wrappers.observation_delta`)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from baselines.wrappers.observation_delta import ObservationDelta

__all__ = ["ActionRepeat", "ObservationDelta"]


class ActionRepeat(gym.Wrapper):
    """Hold each action for ``repeat`` environment steps and sum their rewards.

    The policy then decides at ``control_hz / repeat``; an episode's return is still the sum of
    every underlying step's reward, so it compares directly with a policy acting at the full rate
    on the same seed. The episode ends as soon as an underlying step terminates or truncates.
    ``info`` is the last underlying step's, with ``info["env_steps"]`` the number of underlying
    steps taken.

    Args:
        env: the environment.
        repeat: underlying steps per action, at least 1.

    Raises:
        ValueError: if ``repeat`` is not an integer of at least 1 (``1.5`` is refused, not cut to 1).

    Example:
        >>> import gymnasium as gym, numpy as np
        >>> env = ActionRepeat(gym.make("Pendulum-v1"), 4)
        >>> _ = env.reset(seed=0)
        >>> _, reward, terminated, truncated, info = env.step(np.zeros(1, np.float32))
        >>> info["env_steps"]
        4
    """

    def __init__(self, env: gym.Env, repeat: int) -> None:
        if isinstance(repeat, bool) or not isinstance(repeat, int | np.integer) or repeat < 1:
            raise ValueError(f"ActionRepeat: repeat must be an integer of at least 1, got {repeat!r}")
        super().__init__(env)
        self.repeat = int(repeat)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` up to ``repeat`` times; rewards are summed."""
        total, steps = 0.0, 0
        while True:
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            steps += 1
            if terminated or truncated or steps == self.repeat:
                break
        info = dict(info)
        info["env_steps"] = steps
        return obs, total, terminated, truncated, info
