"""A control step's sensor scheduling of one vehicle, done once after its physics sub-steps.

A single environment calls :meth:`uav_envs.envs.suite.SensorSuite.substep` after every physics
sub-step: a Python call per sub-step that asks every sensor whether it is due, records the body's
pose while a sweep is in progress and checks whether the sweep has ended. Most sub-steps find
nothing to do (a 100 Hz IMU, a 50 Hz barometer and a 40 Hz laser on a 250 Hz grid sample on
fewer than half of them), and the pose is recorded on nearly all of them.

:func:`schedule_step` does the same work for the sub-steps of a whole control step at once,
from the sub-steps' times and reads kept by the batched physics
(:func:`uav_envs.vector.physics.advance_together`): for each sensor it finds its due sub-steps
by bisection on the sub-step times (the comparison :meth:`~uav_envs.sensors.base.Sensor.due`
makes, ``t >= next - eps``), takes or defers the samples there, starts and ends the sweeps at
the sub-steps where ``substep`` would, and leaves the suite's pending sweeps and pose track as
``substep`` leaves them, so that a later plain ``step`` carries on from them. The deferred
samples come out in ``substep``'s order (sub-step, then the due sensors in the suite's order,
then the sweeps ended). Every sensor draws only from its own generator and the samples of each
sensor keep their order, which is what makes every value equal to the bit.

It applies where every sensor the suite samples at its sub-step (not deferred to the caller)
reads only its context's time and state and its own state (:func:`can_schedule_after`): the
barometer. A camera renders the world as it stands, so a suite with one keeps the per-sub-step
calls.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from collections.abc import Callable, Sequence
from operator import itemgetter
from typing import Any

import numba
import numpy as np

from uav_envs.envs.suite import _EPS, SensorSuite
from uav_envs.frames import FloatArray
from uav_envs.sensors.barometer import Barometer
from uav_envs.sensors.base import _TIME_EPS, PoseTrack, Sensor, SensorContext
from uav_envs.state import VehicleState
from uav_envs.world.world import PoseRecord, World

#: Sensor classes whose samples depend only on the context's time and state and on the sensor's
#: own state and generator, so that they may be taken after the sub-steps (in their order).
STATE_ONLY: tuple[type[Any], ...] = (Barometer,)


def context(t: float, world: Any, state: VehicleState, track: PoseTrack | None = None) -> SensorContext:
    """``SensorContext(t, world, state, None, track)``: the same fields, set without the frozen
    dataclass's ``__init__`` (one ``object.__setattr__`` call per field, about half the cost of
    a context on a vehicle's step)."""
    ctx = _new(SensorContext)
    ctx.__dict__.update(t=t, world=world, state=state, specific_force=None, track=track)
    return ctx


_new = object.__new__


def plain_grid(sensor: Sensor) -> bool:
    """Whether ``sensor`` keeps :class:`~uav_envs.sensors.base.Sensor`'s sampling grid
    (:meth:`~uav_envs.sensors.base.Sensor.schedule` and what it calls, not overridden), which
    :func:`schedule_at` writes out."""
    kind = type(sensor)
    plain = _PLAIN.get(kind)
    if plain is None:
        plain = _PLAIN[kind] = all(
            getattr(kind, name) is getattr(Sensor, name)
            for name in ("schedule", "_refresh_due", "next_time", "period", "rate_hz")
        )
    return plain


_PLAIN: dict[type[Any], bool] = {}


def schedule_at(sensor: Sensor, t: float) -> None:
    """``sensor.schedule(t)`` for a sensor of :func:`plain_grid`, its arithmetic written out
    without the property and method calls: the same operations on the same floats, so the same
    grid (``_t0``, ``_count``, ``_due_from``) to the bit."""
    t0 = sensor._t0
    if math.isnan(t0):
        t0 = sensor._t0 = float(t)
    rate = sensor._rate_hz
    count = sensor._count = math.floor((t - t0) * rate + _TIME_EPS) + 1
    nt = t0 + count * (1.0 / rate)
    sensor._due_from = nt - _TIME_EPS * max(1.0, abs(nt))


def can_schedule_after(suite: SensorSuite, deferred: frozenset[str]) -> bool:
    """Whether :func:`schedule_step` may replace ``suite``'s per-sub-step calls: every sensor
    is deferred to the caller (``deferred``: the keys the vector step samples itself) or of a
    :data:`STATE_ONLY` class."""
    return all(key in deferred or type(s) in STATE_ONLY for key, s in suite.sensors.items())


def substep_times(step_count: int, timestep: float, count: int) -> list[float]:
    """The times [s] a world reports after each of its last ``count`` sub-steps, ending at
    ``step_count``: ``World.t = step_count * timestep`` of each (the same products)."""
    first = step_count - count + 1
    return [(first + k) * timestep for k in range(count)]


def schedule_step(
    suite: SensorSuite,
    world: Any,
    times: Sequence[float],
    state: Callable[[int], VehicleState],
    pose: Callable[[int], PoseRecord],
    tracks: TrackRequests | None = None,
) -> None:
    """``suite.substep(times[k], world, ...)`` for every sub-step ``k`` of a control step, to the bit.

    Args:
        suite: The vehicle's sensors (:func:`can_schedule_after`).
        world: Its world (the contexts' world; ``pose_track`` for the sweeps).
        times: The step's sub-step times [s], increasing (:func:`substep_times`).
        state: ``state(k)``: the vehicle's state after sub-step ``k``.
        pose: ``pose(k)``: its raw pose record after sub-step ``k``.
        tracks: Where the pose tracks of the deferred sweeps are asked for, to be built for
            several vehicles at once by :meth:`TrackRequests.build` before their samples are
            taken (their contexts hold no track and state until then); ``None``: each built
            at once by ``world.pose_track``.
    """
    count = len(times)
    defer = suite.defer
    queues = suite._queue
    # (sub-step, 0 for a sample of the due loop / 1 for an ended sweep, the sweep's start,
    # the sensor's place in the suite, the entry): substep's order when sorted.
    entries: list[tuple[int, int, float, int, tuple[str, SensorContext, float]]] = []
    for order, (key, sensor) in enumerate(suite._items):
        if sensor.acquisition_time > 0.0:
            continue
        k = bisect_left(times, sensor._due_from)
        while k < count:
            t = times[k]
            ctx = context(t, world, state(k))
            if key in defer:
                entries.append((k, 0, 0.0, order, (key, ctx, t + sensor.latency)))
                if plain_grid(sensor):
                    schedule_at(sensor, t)
                else:
                    sensor.schedule(t)
            else:
                sensor.update(ctx)
                queues[key].append((t + sensor.latency, sensor.last, sensor.last_time))
            k = bisect_left(times, sensor._due_from, k + 1)
    sweeps = [(order, key, s) for order, (key, s) in enumerate(suite._items) if s.acquisition_time > 0.0]
    if sweeps:
        _sweeps(suite, world, times, pose, sweeps, entries, tracks)
    if entries:
        if len(entries) > 1:
            entries.sort(key=_ORDER)
        suite.deferred.extend([e[4] for e in entries])


#: The sort key of :func:`schedule_step`'s entries: sub-step, kind, sweep start, place.
_ORDER = itemgetter(0, 1, 2, 3)


def _sweeps(
    suite: SensorSuite,
    world: Any,
    times: Sequence[float],
    pose: Callable[[int], PoseRecord],
    sweeps: list[tuple[int, str, Any]],
    entries: list[tuple[int, int, float, int, tuple[str, SensorContext, float]]],
    tracks: TrackRequests | None = None,
) -> None:
    """The sweeping sensors of :func:`schedule_step`: a sweep starts at its sensor's first due
    sub-step (not in a sweep), ends at the first sub-step at or after its start plus the
    acquisition time, and is measured from the poses of the sub-steps between, those of earlier
    steps included (the suite's track). The sweeps in progress are kept in the order of
    ``substep``'s dict, that of their starts (then of the suite), and those that end at the
    same sub-step are deferred in it. A deferred sweep's track is asked of ``tracks`` (when
    given and the world builds its tracks as :class:`~uav_envs.world.World` does)."""
    count = len(times)
    pending = suite._pending
    defer = suite.defer
    queues = suite._queue
    old = suite._track
    rows: list[tuple[float, PoseRecord] | None] = [None] * count
    if tracks is not None and type(world).pose_track is not World.pose_track:
        tracks = None

    def row(m: int) -> tuple[float, PoseRecord]:
        r = rows[m]
        if r is None:
            r = rows[m] = (times[m], pose(m))
        return r

    for order, key, sensor in sweeps:
        t0 = pending.get(key)
        k = 0
        while k < count:
            if t0 is None:
                k = bisect_left(times, sensor._due_from, k)
                if k == count:
                    break
                t0 = times[k]
                pending[key] = t0
            j = bisect_left(times, t0 + sensor.acquisition_time - _EPS, k)
            if j == count:
                break
            lo = t0 - _EPS
            track = [r for r in old if r[0] >= lo] + [row(m) for m in range(j + 1) if times[m] >= lo]
            deferred = key in defer and sensor.due(t0)
            if deferred and tracks is not None:
                # The state and track are set by TrackRequests.build, before the sample.
                ctx = context(t0, world, None, None)  # type: ignore[arg-type]
                tracks.add(ctx, track)
            else:
                poses = world.pose_track([r[0] for r in track], [r[1] for r in track])
                zero = np.zeros(3)
                end = VehicleState(poses.position[-1], zero, zero, zero, poses.rotation[-1])
                ctx = context(t0, world, end, poses)
            if deferred:
                entries.append((j, 1, t0, order, (key, ctx, times[j] + sensor.latency)))
                if plain_grid(sensor):
                    schedule_at(sensor, t0)
                else:
                    sensor.schedule(t0)
            else:
                sensor.update(ctx)
                queues[key].append((times[j] + sensor.latency, sensor.last, sensor.last_time))
            del pending[key]
            t0 = None
            k = j + 1
    if pending:
        place = {key: order for order, key, _ in sweeps}
        ordered = sorted(pending.items(), key=lambda item: (item[1], place[item[0]]))
        pending.clear()
        pending.update(ordered)
        first = min(pending.values()) - _EPS
        suite._track = [r for r in old if r[0] >= first] + [row(m) for m in range(count) if times[m] >= first]
    else:
        suite._track = []


class TrackRequests:
    """The pose tracks of several vehicles' deferred sweeps (:func:`schedule_step`), built in
    one pass: :meth:`uav_envs.world.World.pose_track` of each, to the bit.

    ``World.pose_track`` turns each raw record into a NED pose with PyBullet's
    ``getMatrixFromQuaternion``, a call per record (some 8 a sweep). :func:`pose_rows` does
    that arithmetic for the records of all the sweeps at once, compiled: the operations of
    Bullet's ``btMatrix3x3::setRotation``, which that function evaluates in double precision,
    in its order (equal to its floats, signed zeros included, on every quaternion tried; tested
    against it), and the same sign flips to NED.
    """

    __slots__ = ("_contexts", "_tracks")

    def __init__(self) -> None:
        self._contexts: list[SensorContext] = []
        self._tracks: list[list[tuple[float, PoseRecord]]] = []

    def __len__(self) -> int:
        return len(self._contexts)

    def add(self, ctx: SensorContext, track: list[tuple[float, PoseRecord]]) -> None:
        """Ask for the track of the rows ``(t, record)`` of ``track`` for the context ``ctx``."""
        self._contexts.append(ctx)
        self._tracks.append(track)

    def build(self) -> None:
        """Set each context's ``track`` (``world.pose_track`` of its rows) and ``state`` (the
        track's last pose, zero velocities, as the single code's sweep context), then forget
        the requests."""
        if not self._contexts:
            return
        rows = [row for track in self._tracks for row in track]
        times = np.array([r[0] for r in rows], dtype=np.float64)
        flat = np.empty((len(rows), 7))
        flat[:, 0:3] = [r[1][0] for r in rows]
        flat[:, 3:7] = [r[1][1] for r in rows]
        position, rotation = pose_rows(flat)
        start = 0
        new = object.__new__
        for ctx, track in zip(self._contexts, self._tracks, strict=True):
            end = start + len(track)
            # PoseTrack(...) and VehicleState(...) of World.pose_track and the single code's sweep
            # context: the same fields, without the frozen dataclasses' __init__.
            poses = new(PoseTrack)
            poses.__dict__.update(
                t=times[start:end].copy(),
                position=position[start:end].copy(),
                rotation=rotation[start:end].copy(),
            )
            zero = np.zeros(3)
            state = new(VehicleState)
            state.__dict__.update(
                position=poses.position[-1],
                velocity=zero,
                euler=zero,
                body_rates=zero,
                rotation=poses.rotation[-1],
            )
            ctx.__dict__.update(state=state, track=poses)
            start = end
        self._contexts.clear()
        self._tracks.clear()


@numba.njit(cache=True, nogil=True)
def pose_rows(flat: FloatArray) -> tuple[FloatArray, FloatArray]:
    """NED positions ``(M, 3)`` and body-to-NED rotations ``(M, 3, 3)`` of raw pose records as
    rows ``(M, 7)`` (z-up position, quaternion ``x, y, z, w``): ``World.pose_track``'s, to the
    bit (``getMatrixFromQuaternion``'s arithmetic, then the flips of the y and z axes)."""
    m = flat.shape[0]
    position = np.empty((m, 3))
    rotation = np.empty((m, 3, 3))
    for k in range(m):
        position[k, 0] = flat[k, 0] * 1.0
        position[k, 1] = flat[k, 1] * -1.0
        position[k, 2] = flat[k, 2] * -1.0
        x, y, z, w = flat[k, 3], flat[k, 4], flat[k, 5], flat[k, 6]
        d = x * x + y * y + z * z + w * w
        s = 2.0 / d
        xs, ys, zs = x * s, y * s, z * s
        wx, wy, wz = w * xs, w * ys, w * zs
        xx, xy, xz = x * xs, x * ys, x * zs
        yy, yz, zz = y * ys, y * zs, z * zs
        # The matrix times the signs of C_FLIP on both sides (World.pose_track's _FLIP_SIGNS).
        rotation[k, 0, 0] = (1.0 - (yy + zz)) * 1.0
        rotation[k, 0, 1] = (xy - wz) * -1.0
        rotation[k, 0, 2] = (xz + wy) * -1.0
        rotation[k, 1, 0] = (xy + wz) * -1.0
        rotation[k, 1, 1] = (1.0 - (xx + zz)) * 1.0
        rotation[k, 1, 2] = (yz - wx) * 1.0
        rotation[k, 2, 0] = (xz - wy) * -1.0
        rotation[k, 2, 1] = (yz + wx) * 1.0
        rotation[k, 2, 2] = (1.0 - (xx + yy)) * 1.0
    return position, rotation


__all__ = [
    "STATE_ONLY",
    "TrackRequests",
    "can_schedule_after",
    "context",
    "plain_grid",
    "pose_rows",
    "schedule_at",
    "schedule_step",
    "substep_times",
]
