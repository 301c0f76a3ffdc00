"""The step-wide sensor scheduling of the vector step against the suite's per-sub-step calls.

:func:`uav_envs.vector.schedule.schedule_step` is checked against
:meth:`uav_envs.envs.suite.SensorSuite.substep` called after every sub-step (what a single
environment does): the same deferred samples in the same order with the same contexts, the same
queued and held barometer readings, the same sensor grids, pending sweeps and pose track, over
steps of different lengths and phases, with two sweeping lasers whose sweeps span several steps,
and with the two ways of scheduling taking turns on one suite. The vector environment is then
checked against single environments with the vehicles' sensors at different rates, so that the
vehicles' samples fall on different sub-steps, across autoresets and a staggered reset.
"""

from __future__ import annotations

from functools import partial

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401
from tests.vector.bits import assert_bit_equal
from uav_envs.envs.suite import SensorSuite
from uav_envs.sensors.barometer import Barometer
from uav_envs.sensors.base import SensorContext
from uav_envs.sensors.camera import Camera
from uav_envs.sensors.imu import Imu
from uav_envs.sensors.laser import Laser
from uav_envs.state import VehicleState
from uav_envs.vector.schedule import (
    TrackRequests,
    can_schedule_after,
    context,
    plain_grid,
    pose_rows,
    schedule_at,
    schedule_step,
    substep_times,
)
from uav_envs.world import World


def _suite() -> SensorSuite:
    # Two sweeping lasers (one slower than the steps: its sweeps span several of them), a fast
    # and a slow instantaneous sensor, one of them with a latency that is not a sub-step multiple.
    suite = SensorSuite(
        {
            "laser": Laser("UTM-30LX"),
            "imu": Imu("IG-500N", rate_hz=130.0),
            "baro": Barometer(rate_hz=35.0),
            "slow_laser": Laser("URG-04LX", rate_hz=7.0),
        }
    )
    suite.reset(np.random.default_rng(5))
    suite.defer = frozenset({"laser", "imu", "slow_laser"})
    return suite


def _state(rng: np.random.Generator) -> VehicleState:
    return VehicleState.from_euler(
        position=rng.uniform(-2.0, 2.0, 3), euler=rng.uniform(-0.3, 0.3, 3), velocity=rng.normal(0.0, 1.0, 3)
    )


def _pose(rng: np.random.Generator) -> tuple[tuple[float, ...], tuple[float, ...]]:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return tuple(rng.uniform(-2.0, 2.0, 3).tolist()), tuple(q.tolist())


def _summary(suite: SensorSuite) -> dict[str, object]:
    """Everything the scheduling leaves in a suite and its sensors, as comparable values."""
    deferred = []
    for key, ctx, observe_at in suite.deferred:
        entry: dict[str, object] = {"key": key, "t": np.array([ctx.t, observe_at])}
        entry["state"] = np.concatenate([ctx.state.position, ctx.state.velocity, ctx.state.rotation.ravel()])
        if ctx.track is not None:
            entry["track"] = (ctx.track.t, ctx.track.position, ctx.track.rotation)
        deferred.append(entry)
    sensors = {
        key: (np.array([s._due_from, s._count, s._t0, s.last_time]), s.last)
        for key, s in suite.sensors.items()
    }
    queues = {key: [(np.array([a, b]), v) for a, v, b in q] for key, q in suite._queue.items()}
    return {
        "deferred": deferred,
        "sensors": sensors,
        "queues": queues,
        "pending": [(key, np.array(t0)) for key, t0 in suite._pending.items()],
        "track": [np.array((t, *p[0], *p[1])) for t, p in suite._track],
        "values": dict(suite.values),
    }


def _take(suite: SensorSuite, t: float) -> None:
    """Hold every deferred sample as zeros (the same on both sides) and deliver."""
    for key, ctx, observe_at in suite.deferred:
        sensor = suite.sensors[key]
        suite.complete(key, ctx, observe_at, np.zeros(sensor.observation_space.shape, np.float32))
    suite.deferred.clear()
    suite.deliver(t)


@pytest.mark.parametrize(
    ("timestep", "start", "batched_tracks"),
    [(1.0 / 250.0, 0, False), (1.0 / 250.0, 0, True), (1.0 / 400.0, 13, True), (0.01875 / 3, 2, False)],
)
def test_schedule_step_equals_a_substep_call_after_each_substep(
    timestep: float, start: int, batched_tracks: bool
) -> None:
    # batched_tracks: the deferred sweeps' tracks asked of a TrackRequests and built after the
    # step (as the vector step does for all its vehicles), not by world.pose_track at once.
    world = World("corner")
    try:
        reference, batched = _suite(), _suite()
        rng = np.random.default_rng(int(start))
        step_count = start
        for step in range(100):
            count = int(rng.choice([1, 3, 5, 8]))
            states = [_state(rng) for _ in range(count)]
            poses = [_pose(rng) for _ in range(count)]
            times = substep_times(step_count + count, timestep, count)
            state, pose = states.__getitem__, poses.__getitem__
            for k, t in enumerate(times):
                assert t == (step_count + k + 1) * timestep  # World.t of each sub-step
                reference.substep(t, world, partial(state, k), partial(pose, k))
            if step % 7 == 3:
                # The per-sub-step calls on both: a plain step between vector steps.
                for k, t in enumerate(times):
                    batched.substep(t, world, partial(state, k), partial(pose, k))
            elif batched_tracks:
                tracks = TrackRequests()
                schedule_step(batched, world, times, state, pose, tracks)
                tracks.build()
            else:
                schedule_step(batched, world, times, state, pose)
            assert_bit_equal(_summary(batched), _summary(reference), f"step {step}")
            step_count += count
            _take(reference, times[-1])
            _take(batched, times[-1])
        # The run saw every kind of event: samples, sweeps that ended, a sweep left in progress.
        assert all(s._count > 5 for s in reference.sensors.values())
    finally:
        world.close()


def test_pose_rows_equal_pybullets_matrix_and_the_worlds_track() -> None:
    # Against PyBullet's own getMatrixFromQuaternion (through World.pose_track): unit and
    # non-unit quaternions, exact and signed zeros, and one track built for several requests.
    world = World("corner")
    try:
        rng = np.random.default_rng(11)
        q = rng.normal(size=(20000, 4))
        q[:15000] /= np.linalg.norm(q[:15000], axis=1)[:, None]
        q[15000:15500, 0] = 0.0
        q[15500:16000, 1:3] = -0.0
        q[16000:16100] = (0.0, 0.0, 0.0, 1.0)
        q[16100:16200] = (-0.0, 0.0, -0.0, -1.0)
        p = rng.uniform(-5.0, 5.0, (len(q), 3))
        p[::7] = -0.0
        records = [(tuple(a), tuple(b)) for a, b in zip(p.tolist(), q.tolist(), strict=True)]
        times = np.arange(len(q)) * 0.004
        reference = world.pose_track(times, records)
        position, rotation = pose_rows(np.hstack([p, q]))
        assert_bit_equal((position, rotation), (reference.position, reference.rotation))
        tracks = TrackRequests()
        contexts = [context(0.0, world, None, None) for _ in range(3)]  # type: ignore[arg-type]
        spans = ((0, 8), (8, 9), (9, 30))
        pieces = [list(zip(times[a:b].tolist(), records[a:b], strict=True)) for a, b in spans]
        for ctx, rows in zip(contexts, pieces, strict=True):
            tracks.add(ctx, rows)
        tracks.build()
        assert len(tracks) == 0
        for ctx, rows in zip(contexts, pieces, strict=True):
            alone = world.pose_track([r[0] for r in rows], [r[1] for r in rows])
            assert_bit_equal(
                (ctx.track.t, ctx.track.position, ctx.track.rotation, ctx.state.position, ctx.state.rotation),
                (alone.t, alone.position, alone.rotation, alone.position[-1], alone.rotation[-1]),
            )
            assert not ctx.state.velocity.any() and not ctx.state.body_rates.any()
    finally:
        world.close()


def test_fast_context_and_grid_equal_the_classes_own() -> None:
    world = World("corner")
    try:
        state = _state(np.random.default_rng(0))
        for track in (
            None,
            world.pose_track([0.0, 0.004], [_pose(np.random.default_rng(k)) for k in range(2)]),
        ):
            fast, own = context(0.25, world, state, track), SensorContext(0.25, world, state, None, track)
            assert type(fast) is SensorContext and list(vars(fast)) == list(vars(own))
            assert all(getattr(fast, f) is getattr(own, f) for f in vars(own))
    finally:
        world.close()
    # schedule_at against Sensor.schedule over grids that skip points, start late, rates off
    # the sub-step grid and times far from zero.
    rng = np.random.default_rng(3)
    for rate in (100.0, 35.0, 7.0, 130.0, 1.0 / 0.0123):
        fast, own = Barometer(rate_hz=rate), Barometer(rate_hz=rate)
        fast.reset(np.random.default_rng(0))
        own.reset(np.random.default_rng(0))
        assert plain_grid(fast)
        t = float(rng.uniform(0.0, 1e4))
        for _ in range(300):
            t += float(rng.choice([0.004, 1.0 / rate, 2.5 / rate, 1e-10]))
            schedule_at(fast, t)
            own.schedule(t)
            assert_bit_equal(
                np.array([fast._t0, fast._count, fast._due_from]),
                np.array([own._t0, own._count, own._due_from]),
            )


def test_a_camera_keeps_the_per_substep_calls() -> None:
    suite = _suite()
    assert can_schedule_after(suite, suite.defer)
    assert not can_schedule_after(suite, frozenset({"laser", "imu"}))  # a laser sampled in place
    with_camera = SensorSuite({**suite.sensors, "camera": Camera(mount="down")})
    assert not can_schedule_after(with_camera, suite.defer)


def _retime(env: gymnasium.Env, i: int) -> None:
    # Vehicle i's sensors at rates of their own: its samples fall on other sub-steps than the
    # other vehicles' (rates on and off the 250 Hz grid).
    sensors = env.unwrapped.suite.sensors
    sensors["imu"].rate_hz = (100.0, 90.0, 60.0)[i]
    sensors["baro"].rate_hz = (50.0, 35.0, 80.0)[i]
    sensors["laser"].rate_hz = (40.0, 30.0, 22.0)[i]


def test_vehicles_sampling_at_different_times_equal_single_envs() -> None:
    env_id, n = "uav_envs/QuadHover-v0", 3
    kwargs = {"max_episode_steps": 6, "height_laser": True}
    vec = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    ref = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kwargs)
    try:
        for i in range(n):
            _retime(vec.unwrapped.envs[i], i)
            _retime(ref.envs[i], i)
        assert_bit_equal(vec.reset(seed=21), ref.reset(seed=21), "reset")
        rng = np.random.default_rng(9)
        for k in range(14):
            a = rng.uniform(-0.4, 0.4, size=(n, 4)).astype(np.float32)
            assert_bit_equal(vec.step(a), ref.step(a), f"step {k}")
            if k == 2:
                mask = np.array([False, True, False])
                assert_bit_equal(
                    vec.reset(options={"reset_mask": mask}), ref.reset(options={"reset_mask": mask}), "mask"
                )
    finally:
        vec.close()
        ref.close()
