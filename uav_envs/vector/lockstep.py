"""Several vehicles' control steps with the physics arithmetic and the sensor work shared.

:func:`step_together` is :meth:`uav_envs.envs.base.UavEnv.step` of several environments at
once. Each vehicle keeps its own PyBullet world, airframe, sensors and generators:

* the sticks of all vehicles are checked and clipped in one call;
* the physics sub-steps run interleaved, sub-step by sub-step, with one read of each body per
  sub-step, the airframes' wrenches computed in one compiled call and the states the sensors
  see in ``numpy`` across the vehicles (:func:`uav_envs.vector.physics.advance_together`, for
  groups of at least :data:`MIN_BATCHED_PHYSICS` vehicles);
* the sensors' scheduling runs once per vehicle and step, after the sub-steps, from their
  recorded reads (:func:`uav_envs.vector.schedule.schedule_step`, where the suite allows it),
  instead of once per sub-step;
* the samples of the IMUs, the lasers and the barometers due during the sub-steps are only
  counted on their sensors' grids there, with their context kept (the sub-step's state; a
  sweep's pose track), and taken afterwards: the ``j``-th sample of every vehicle in one call
  per kind of sensor (:func:`uav_envs.sensors.imu.sample_imus` and
  :func:`uav_envs.sensors.barometer.sample_barometers`: stacked ``numpy`` calls instead of one
  chain per vehicle; :func:`uav_envs.sensors.laser.sample_lasers`: the scans of vehicles on the
  same static scene in one Embree call), the ``j + 1``-th after it, each sensor's samples in
  their own order.

Nothing in the physics or the other sensors reads these sensors, so every vehicle's numbers are
those of its own ``step``, to the bit; only the order of work *across* vehicles changes, and
they share nothing.

It applies to environments with the physics-grid sensor timing that keep the base class's
``step`` (:func:`can_step_together`); the vector environment steps the others one by one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uav_envs.envs.base import UavEnv
from uav_envs.envs.suite import SensorSuite
from uav_envs.sensors.barometer import MIN_GROUP, Barometer, sample_barometers
from uav_envs.sensors.base import Sensor, SensorContext
from uav_envs.sensors.imu import Imu, sample_imus
from uav_envs.sensors.laser import Laser, sample_lasers
from uav_envs.state import VehicleState
from uav_envs.vector.ends import StepEnds, StepOutput, can_end_together, end_steps
from uav_envs.vector.physics import SubstepReads, advance_together, can_advance_together
from uav_envs.vector.schedule import TrackRequests, can_schedule_after, schedule_step, substep_times
from uav_envs.vehicles.base import validate_sticks
from uav_envs.world.world import PoseRecord, StepResult

#: The fewest vehicles whose sub-steps are run together (:func:`~uav_envs.vector.physics.
#: advance_together`): with one vehicle the batched arithmetic costs more than the single
#: environment's (CPU per vehicle step, one process: 1678 against 1447 us at one vehicle, about
#: even at two, 877 against 1041 us at four; load 7.5).
MIN_BATCHED_PHYSICS = 3

#: The fewest vehicles whose steps' ends are built as columns (:func:`step_together_ends`): with
#: one vehicle the array calls cost more than the single environment's end (in-process A/B, one
#: vehicle: 1671 against 1533 us of CPU per step, load 8.8).
MIN_BATCHED_ENDS = 3


def can_step_together(env: UavEnv) -> bool:
    """Whether :func:`step_together` reproduces ``env.step``: the base class's step, the
    physics-grid sensor timing and no GUI (which draws after each step)."""
    return (
        type(env).step is UavEnv.step and env.sensor_model.timing == "physics" and env.render_mode != "human"
    )


def batched_keys(env: UavEnv, vehicles: int = MIN_GROUP) -> frozenset[str]:
    """The sensor keys of ``env`` whose samples :func:`step_together` takes for all vehicles at
    once, with ``vehicles`` stepping together: the IMUs and the lasers, and the barometers for
    :data:`~uav_envs.sensors.barometer.MIN_GROUP` vehicles or more (fewer sample in place, as a
    single environment does)."""
    kinds = _BATCHED if vehicles >= MIN_GROUP else _BATCHED_FEW
    return frozenset(key for key, sensor in env.suite.sensors.items() if type(sensor) in kinds)


def step_together(
    envs: Sequence[UavEnv],
    actions: Sequence[NDArray[np.float32]] | NDArray[Any],
    cache: dict[str, Any] | None = None,
) -> list[StepOutput]:
    """One control step of each environment (all :func:`can_step_together`).

    Args:
        envs: The environments, each reset.
        actions: One action each (a sequence, or an array ``(N, 4)``).
        cache: A dict kept by the caller from step to step: what the batched physics builds
            once for a set of airframes (:class:`~uav_envs.vector.physics.AirframeBatch`).

    Returns:
        Each environment's ``step`` result, in order; the same as ``[e.step(a) for e, a in
        zip(envs, actions)]`` to the bit.

    Raises:
        StickInputError: For a bad action, before any vehicle's step has started.
        RuntimeError: For an environment that was not reset.
    """
    begun = _physics_and_sensors(envs, actions, cache)
    return [env._end_step(sticks, result) for env, (sticks, result) in zip(envs, begun, strict=True)]


def step_together_ends(
    envs: Sequence[UavEnv],
    actions: Sequence[NDArray[np.float32]] | NDArray[Any],
    cache: dict[str, Any] | None = None,
) -> StepEnds | list[StepOutput]:
    """:func:`step_together` with the steps' ends as columns (:func:`uav_envs.vector.ends.
    end_steps`) where the environments allow it (:func:`~uav_envs.vector.ends.can_end_together`,
    at least :data:`MIN_BATCHED_ENDS` of them), else each environment's own end, as
    :func:`step_together` returns them."""
    begun = _physics_and_sensors(envs, actions, cache)
    if len(envs) >= MIN_BATCHED_ENDS and can_end_together(envs):
        return end_steps(envs, [s for s, _ in begun], [r for _, r in begun])
    return [env._end_step(sticks, result) for env, (sticks, result) in zip(envs, begun, strict=True)]


def _physics_and_sensors(
    envs: Sequence[UavEnv],
    actions: Sequence[NDArray[np.float32]] | NDArray[Any],
    cache: dict[str, Any] | None,
) -> list[tuple[Any, StepResult]]:
    """Everything of :func:`step_together` but the steps' ends: ``(sticks, result)`` of each
    environment, its sensors delivered."""
    checked = _check_sticks(actions)
    for env in envs:
        env._world()
        if env._state is None:
            raise RuntimeError(f"{type(env).__name__}: call reset() before step()")
    begun: list[tuple[Any, StepResult]] = []
    suites = [env.suite for env in envs]
    try:
        starts = _begin_steps(envs, actions, checked)
        for env in envs:
            env.suite.defer = batched_keys(env, len(envs))
        results = _advance(envs, [wind for _, wind in starts], {} if cache is None else cache)
        begun = [(sticks, result) for (sticks, _), result in zip(starts, results, strict=True)]
        _take_deferred(envs)
    finally:
        # The deferral lasts one call: a plain step() samples every sensor itself again.
        for suite in suites:
            suite.defer = frozenset()
            suite.deferred.clear()
    for env in envs:
        env.suite.deliver(env._world().t)
    return begun


def _begin_steps(
    envs: Sequence[UavEnv], actions: Any, checked: NDArray[np.float64] | None
) -> list[tuple[Any, Any]]:
    """Every vehicle's :meth:`UavEnv._begin_step`: ``(sticks, wind)`` each. With the actions
    checked as one array, the sticks are clipped in one call (what
    :func:`~uav_envs.vehicles.base.validate_sticks` does row by row) and held by each airframe
    as :meth:`~uav_envs.vehicles.base.Airframe.set_sticks` holds them."""
    if checked is None:
        return [env._begin_step(action) for env, action in zip(envs, actions, strict=True)]
    clipped = np.clip(checked, -1.0, 1.0)
    counts = np.count_nonzero(clipped != checked, axis=1).tolist()
    out = []
    for env, sticks, count in zip(envs, clipped, counts, strict=True):
        airframe = env.airframe
        airframe.clipped_count += count
        airframe.sticks = sticks
        assert env._state is not None
        out.append((sticks, env._draw_wind(env._state)))
    return out


def _advance(envs: Sequence[UavEnv], winds: Sequence[Any], cache: dict[str, Any]) -> list[StepResult]:
    """Every vehicle's ``world.advance`` of its step: the single-vehicle worlds of a common
    sub-step count together (:func:`~uav_envs.vector.physics.advance_together`), any other one
    by itself."""
    results: list[StepResult | None] = [None] * len(envs)
    group = [i for i, env in enumerate(envs) if can_advance_together(env._world(), env.body)]
    if (
        len(group) < MIN_BATCHED_PHYSICS
        or len({(envs[i].substeps, envs[i]._world().timestep) for i in group}) > 1
    ):
        group = []
    if group:
        # The vehicles whose sensors are scheduled once after the sub-steps (vector.schedule)
        # get no per-sub-step hook; the others keep the single environment's.
        after = [can_schedule_after(envs[i].suite, envs[i].suite.defer) for i in group]
        record: list[SubstepReads] = []
        worlds = [envs[i]._world() for i in group]
        outs, batch = advance_together(
            worlds,
            [envs[i].body for i in group],
            [envs[i].substeps for i in group],
            [winds[i] for i in group],
            [envs[i].control_hz for i in group],
            [None if a else envs[i]._sample_substep for i, a in zip(group, after, strict=True)],
            cache.get("airframes"),
            record if any(after) else None,
        )
        # The group's airframe batch, kept for the next step (rebuilt when the airframes change).
        cache["airframes"] = batch
        # The deferred sweeps' pose tracks of all the vehicles, built together after them.
        tracks = TrackRequests()
        for j, (i, world) in enumerate(zip(group, worlds, strict=True)):
            results[i] = outs[j]
            if after[j]:
                schedule_step(
                    envs[i].suite,
                    world,
                    substep_times(world.step_count, world.timestep, len(record)),
                    partial(_recorded_state, record, j),
                    partial(_recorded_pose, record, j),
                    tracks,
                )
        tracks.build()
    out: list[StepResult] = []
    for env, wind, result in zip(envs, winds, results, strict=True):
        out.append(
            result
            if result is not None
            else env._world().advance(env.body, env.substeps, wind, env.control_hz, env._sample_substep)
        )
    return out


def _recorded_state(record: list[SubstepReads], i: int, k: int) -> VehicleState:
    """Vehicle ``i``'s state after sub-step ``k`` of the recorded reads."""
    return record[k].converted(i)


def _recorded_pose(record: list[SubstepReads], i: int, k: int) -> PoseRecord:
    """Vehicle ``i``'s raw pose after sub-step ``k`` of the recorded reads."""
    return record[k].pose(i)


def _check_sticks(actions: Sequence[NDArray[np.float32]] | NDArray[Any]) -> NDArray[np.float64] | None:
    """Fail on a bad action before any vehicle has moved: one ``isfinite`` over all of them, and
    :func:`~uav_envs.vehicles.base.validate_sticks` (which names what is wrong) only if that fails.

    Returns:
        The actions as one float64 array ``(N, 4)`` when they are one finite real array (what
        ``validate_sticks`` converts each row to), else ``None`` (each row passed the check).
    """
    arr: NDArray[Any]
    try:
        arr = np.asarray(actions)
    except ValueError:
        arr = np.zeros(0)
    if arr.dtype.kind in "fiu" and arr.ndim == 2 and arr.shape[1] == 4 and bool(np.isfinite(arr).all()):
        return np.asarray(arr, dtype=np.float64)
    for action in actions:
        validate_sticks(action)
    return None


def _take_deferred(envs: Sequence[UavEnv]) -> None:
    """Take every deferred sample, kind of sensor by kind, round by round: the ``j``-th of that
    kind of every vehicle in one call (a vehicle's samples of one kind, those of one sensor
    among them, keep their order; samples of different sensors are independent)."""
    by_kind: dict[type[Sensor], list[list[tuple[SensorSuite, str, Sensor, SensorContext, float]]]] = {}
    for env in envs:
        suite = env.suite
        queue = suite.deferred
        if not queue:
            continue
        sensors = suite.sensors
        mine: dict[type[Sensor], list[tuple[SensorSuite, str, Sensor, SensorContext, float]]] = {}
        for key, ctx, observe_at in queue:
            sensor = sensors[key]
            mine.setdefault(type(sensor), []).append((suite, key, sensor, ctx, observe_at))
        for kind, entries in mine.items():
            by_kind.setdefault(kind, []).append(entries)
        queue.clear()
    for kind, lists in by_kind.items():
        sample = _BATCHED[kind]
        j = 0
        while True:
            batch = [entries[j] for entries in lists if len(entries) > j]
            if not batch:
                break
            values = sample([e[2] for e in batch], [e[3] for e in batch])
            for (suite, key, _, ctx, observe_at), value in zip(batch, values, strict=True):
                suite.complete(key, ctx, observe_at, value)
            j += 1


#: The sensor classes whose samples are taken for several vehicles at once, and how.
_BATCHED: dict[type[Sensor], Callable[[Any, list[SensorContext]], list[NDArray[np.float32]]]] = {
    Imu: sample_imus,
    Laser: sample_lasers,
    Barometer: sample_barometers,
}
#: Those of :data:`_BATCHED` deferred when fewer vehicles step together than
#: :data:`~uav_envs.sensors.barometer.MIN_GROUP`.
_BATCHED_FEW = {kind: f for kind, f in _BATCHED.items() if kind is not Barometer}
