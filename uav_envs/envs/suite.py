"""The sensors an environment carries, sampled at their own rates and held between samples.

:class:`SensorSuite` owns named :class:`~uav_envs.sensors.base.Sensor` objects. Once per control
step the environment gives it the time, world, state and specific force; each sensor that is due
takes a sample (:meth:`Sensor.update`), the others keep their last one (sample and
hold). A sensor faster than the control rate therefore delivers one sample per step. The
suite keeps the held values and their sample times for the observation and ``info``.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray

from uav_envs.sensors.base import Sensor, SensorContext


class SensorSuite:
    """Named sensors with sample-and-hold values.

    Args:
        sensors: ``{observation key: sensor}``.

    Attributes:
        sensors: The sensors, by key.
        spaces: ``{key: observation space}``.
        sample_time: ``{key: time of the held sample [s]}`` (0 after :meth:`reset`'s first sample).
    """

    def __init__(self, sensors: dict[str, Sensor]) -> None:
        self.sensors: dict[str, Sensor] = dict(sensors)
        self.spaces: dict[str, gymnasium.spaces.Box] = {k: s.observation_space for k, s in sensors.items()}
        self._items = tuple(self.sensors.items())
        self.values: dict[str, NDArray[Any]] = {k: s.default_value() for k, s in self._items}
        self.sample_time: dict[str, float] = dict.fromkeys(self.sensors, 0.0)

    def reset(self, rng: np.random.Generator) -> None:
        """Give each sensor its own generator, drawn from ``rng`` in a fixed order."""
        seeds = rng.integers(0, 2**63 - 1, size=max(1, len(self._items)))
        for (key, sensor), seed in zip(self._items, seeds, strict=False):
            sensor.reset(np.random.default_rng(int(seed)))
            self.values[key] = sensor.default_value()
            self.sample_time[key] = 0.0

    def update(self, ctx: SensorContext) -> None:
        """Sample every sensor that is due at ``ctx.t``; the others hold."""
        t = ctx.t
        for key, sensor in self._items:
            if sensor.due(t) and sensor.update(ctx):  # due() first: most steps hold
                self.values[key] = sensor.last
                self.sample_time[key] = sensor.last_time

    def observation(self, out: dict[str, NDArray[Any]]) -> None:
        """Copy the held values into ``out`` (copies, so that callers may keep or change them)."""
        for key, value in self.values.items():
            out[key] = value.copy()
