"""The sensors an environment carries, sampled at their own rates and held between samples.

:class:`SensorSuite` owns named :class:`~uav_envs.sensors.base.Sensor` objects and samples them
in one of two ways (the ``timing`` of :class:`~uav_envs.sensors.fidelity.SensorModel`):

* ``"control"``: once per control step the environment gives it the time, world, state and
  specific force (:meth:`SensorSuite.update`); each sensor that is due takes a sample
  (:meth:`Sensor.update`), the others keep their last one (sample and hold). A sensor faster
  than the control rate therefore delivers one sample per step, stamped with the step's time.
* ``"physics"``: after every physics sub-step (:meth:`SensorSuite.substep`) each sensor that is
  due samples at that sub-step's time and state, so a 40 Hz laser on a 250 Hz grid samples at
  0, 0.028, 0.052, 0.076, 0.1 s. A sensor with an acquisition time (a sweeping laser) starts
  at its due sub-step and is taken when its sweep has ended, from the poses recorded at the
  sub-steps in between (:class:`~uav_envs.sensors.base.PoseTrack`). Each sample waits for its
  sensor's :attr:`~Sensor.latency` after its end before the observation shows it
  (:meth:`SensorSuite.deliver`, at the end of the control step); the sample time reported is
  its stamp (for a sweep, the time of its first beam). The IMU differences the velocity between
  its own samples for the specific force.

The suite keeps the observed values and their sample times for the observation and ``info``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray

from uav_envs.sensors.base import Sensor, SensorContext
from uav_envs.state import VehicleState

#: Tolerance on times compared on the physics grid [s].
_EPS = 1e-9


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
        # Physics timing: samples waiting for their latency, sweeps in progress, recorded poses.
        self._queue: dict[str, deque[tuple[float, NDArray[Any], float]]] = {k: deque() for k in self.sensors}
        self._pending: dict[str, float] = {}
        self._track: list[tuple[float, Any]] = []
        #: Keys of sensors whose due samples :meth:`substep` leaves to the caller: it counts
        #: them on the sensor's grid and appends ``(key, context, observe_at)`` to
        #: :attr:`deferred` (a sweep: when its last beam is in); the caller samples them in that
        #: order (several suites' at once), hands each value to :meth:`complete`, and then calls
        #: :meth:`deliver`.
        self.defer: frozenset[str] = frozenset()
        self.deferred: list[tuple[str, SensorContext, float]] = []

    def reset(self, rng: np.random.Generator) -> None:
        """Give each sensor its own generator, drawn from ``rng`` in a fixed order."""
        seeds = rng.integers(0, 2**63 - 1, size=max(1, len(self._items)))
        for (key, sensor), seed in zip(self._items, seeds, strict=False):
            sensor.reset(np.random.default_rng(int(seed)))
            self.values[key] = sensor.default_value()
            self.sample_time[key] = 0.0
            self._queue[key].clear()
        self._pending.clear()
        self._track.clear()
        self.deferred.clear()

    def update(self, ctx: SensorContext) -> None:
        """Sample every sensor that is due at ``ctx.t``; the others hold."""
        t = ctx.t
        for key, sensor in self._items:
            if sensor.due(t) and sensor.update(ctx):  # due() first: most steps hold
                self.values[key] = sensor.last
                self.sample_time[key] = sensor.last_time

    # ------------------------------------------------------------------- physics timing
    def start(self, ctx: SensorContext) -> None:
        """The first samples of an episode, at ``ctx.t``, observed at once.

        Before the episode the vehicle rests at its start, so every sensor's reading (a sweep or
        a delayed one included) is the one it takes there now.
        """
        for key, sensor in self._items:
            if sensor.update(ctx):
                self.values[key] = sensor.last
                self.sample_time[key] = sensor.last_time

    def substep(
        self,
        t: float,
        world: Any,
        state: Callable[[], VehicleState],
        pose: Callable[[], Any],
    ) -> None:
        """Sample the sensors due after the physics sub-step that ends at ``t`` [s].

        Args:
            t: Time of the sub-step [s].
            world: The world (its ``pose_track`` turns the recorded poses into a track).
            state: Reads the body's state (called only when a sensor samples).
            pose: Reads a raw pose record of the body (called while a sweep is in progress).
        """
        pending = self._pending
        for key, sensor in self._items:
            if key in pending or not sensor.due(t):
                continue
            if sensor.acquisition_time > 0.0:
                pending[key] = t
            elif key in self.defer:
                self.deferred.append((key, SensorContext(t, world, state()), t + sensor.latency))
                sensor.schedule(t)
            else:
                sensor.update(SensorContext(t, world, state()))
                self._queue[key].append((t + sensor.latency, sensor.last, sensor.last_time))
        if not pending:
            return
        track = self._track
        track.append((t, pose()))
        for key, t0 in list(pending.items()):
            sensor = self.sensors[key]
            if t < t0 + sensor.acquisition_time - _EPS:
                continue
            rows = [row for row in track if row[0] >= t0 - _EPS]
            poses = world.pose_track([r[0] for r in rows], [r[1] for r in rows])
            # The sweep reads only the track; the context's state is its last pose (no rates).
            zero = np.zeros(3)
            end = VehicleState(poses.position[-1], zero, zero, zero, poses.rotation[-1])
            ctx = SensorContext(t0, world, end, None, poses)
            if key in self.defer and sensor.due(t0):
                self.deferred.append((key, ctx, t + sensor.latency))
                sensor.schedule(t0)
            else:
                sensor.update(ctx)
                self._queue[key].append((t + sensor.latency, sensor.last, sensor.last_time))
            del pending[key]
        if pending:
            first = min(pending.values()) - _EPS
            self._track = [row for row in track if row[0] >= first]
        else:
            track.clear()

    def complete(self, key: str, ctx: SensorContext, observe_at: float, value: NDArray[Any]) -> None:
        """Take the sample of a deferred ``(key, ctx, observe_at)`` of :attr:`deferred`, sampled
        by the caller as the sensor's :meth:`~uav_envs.sensors.base.Sensor.sample` would have
        (held, and queued to be observed at ``observe_at`` [s], as :meth:`substep` queues the
        others)."""
        sensor = self.sensors[key]
        sensor.hold(ctx.t, value)
        self._queue[key].append((observe_at, sensor.last, sensor.last_time))

    def deliver(self, t: float) -> None:
        """Observe every sample whose latency has passed by ``t`` [s] (the latest of them)."""
        for key, queue in self._queue.items():
            while queue and queue[0][0] <= t + _EPS:
                _, value, stamp = queue.popleft()
                self.values[key] = value
                self.sample_time[key] = stamp

    def observation(self, out: dict[str, NDArray[Any]]) -> None:
        """Copy the held values into ``out`` (copies, so that callers may keep or change them)."""
        for key, value in self.values.items():
            out[key] = value.copy()
