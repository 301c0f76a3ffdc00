"""The vector step's shared sensor work against the single environment's, to the bit.

:func:`uav_envs.sensors.imu.sample_imus` is checked against each IMU's own ``sample`` (readings
and the state it leaves: biases, attitude error, generator), :func:`uav_envs.sensors.laser.
sample_lasers` (several worlds' swept scans in one Embree call) against each laser's own scan,
and the vector environment against
Gymnasium's ``SyncVectorEnv`` of single environments when the vehicles' episodes end at
different steps, so that some vehicles step while others reset.
"""

from __future__ import annotations

import copy

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401
from tests.vector.bits import assert_bit_equal
from uav_envs.frames import euler_to_rotation
from uav_envs.sensors.barometer import Barometer, sample_barometers
from uav_envs.sensors.base import Mount, PoseTrack, SensorContext
from uav_envs.sensors.imu import Imu, sample_imus
from uav_envs.sensors.laser import LASER_PRESETS, Laser, _measure_many, sample_lasers
from uav_envs.state import VehicleState
from uav_envs.vector.lockstep import can_step_together
from uav_envs.world import World


def _imus() -> list[Imu]:
    """IMUs that are batched together, and some that are not (another attitude model, a lever
    arm, a different noise scale), each reset with its own seed."""

    def yaw(x: float, y: float) -> float:
        return 0.01 * x - 0.02 * y

    imus = [Imu("IG-500N") for _ in range(5)]
    imus += [Imu("IG-500N", magnetic_yaw_error=yaw), Imu("IG-500N", noise_scale=0.5)]
    imus += [Imu("ArduIMU"), Imu("IG-500N", mount=Mount(np.array([0.05, 0.0, -0.02]), np.eye(3)))]
    for k, imu in enumerate(imus):
        imu.reset(np.random.default_rng(100 + k))
    return imus


def _state(rng: np.random.Generator) -> VehicleState:
    return VehicleState.from_euler(
        position=rng.uniform(-3.0, 3.0, 3),
        euler=rng.uniform(-1.0, 1.0, 3),
        body_rates=rng.normal(0.0, 2.0, 3),
        velocity=rng.normal(0.0, 1.0, 3),
    )


def test_sample_imus_equals_each_imus_own_samples() -> None:
    batched, single = _imus(), _imus()
    rng = np.random.default_rng(0)
    for k in range(25):
        # Every IMU at its own times (some late, some repeated), from its first sample on.
        ctxs = [SensorContext(0.01 * k + 0.003 * (i % 3), None, _state(rng)) for i in range(len(batched))]
        expected = [imu.sample(ctx) for imu, ctx in zip(single, ctxs, strict=True)]
        got = sample_imus(batched, ctxs)
        for i, (imu_a, imu_b, ctx) in enumerate(zip(single, batched, ctxs, strict=True)):
            assert got[i].dtype == np.float32 and got[i].shape == (9,)
            assert got[i].tobytes() == expected[i].tobytes(), (k, i, got[i], expected[i])
            imu_a.record(ctx.t, expected[i])
            imu_b.record(ctx.t, got[i])
            assert imu_a.accelerometer.bias.tobytes() == imu_b.accelerometer.bias.tobytes()
            assert imu_a.gyroscope.bias.tobytes() == imu_b.gyroscope.bias.tobytes()
            assert copy.deepcopy(imu_a.rng).standard_normal() == copy.deepcopy(imu_b.rng).standard_normal()
    with pytest.raises(ValueError, match="2 IMUs for 1 contexts"):
        sample_imus(batched[:2], ctxs[:1])


def _barometers() -> list[Barometer]:
    """Barometers sampled together (default figures; half the noise; no quantisation) and some
    that are sampled alone (indoor disturbances, a port off the CG, a group too small), each
    with its own seed."""
    baros = [Barometer() for _ in range(4)] + [Barometer(noise_scale=0.5) for _ in range(3)]
    baros += [Barometer(resolution=0.0) for _ in range(3)] + [Barometer(disturbance=True)]
    baros += [Barometer(mount=Mount(np.array([0.0, 0.1, -0.05]), np.eye(3)))]
    baros += [Barometer(noise_scale=2.0), Barometer(noise_scale=2.0)]
    for k, baro in enumerate(baros):
        baro.reset(np.random.default_rng(200 + k))
    return baros


def test_sample_barometers_equals_each_barometers_own_samples() -> None:
    batched, single = _barometers(), _barometers()
    rng = np.random.default_rng(6)
    for k in range(30):
        # Heights from the floor (a zero of either sign) to a few metres; every barometer at its
        # own times, some repeated (the single path's dt is then the period).
        ctxs = []
        for i in range(len(batched)):
            st = _state(rng)
            z = (0.0, -0.0, -rng.uniform(0.0, 4.0))[(k + i) % 3]
            st = VehicleState(
                np.array([st.position[0], st.position[1], z]),
                *(st.velocity, st.euler),
                st.body_rates,
                st.rotation,
            )
            ctxs.append(SensorContext(0.02 * (k - k % 4) + 0.003 * (i % 3), None, st))
        expected = [baro.sample(ctx) for baro, ctx in zip(single, ctxs, strict=True)]
        got = sample_barometers(batched, ctxs)
        for i, (a, b, ctx) in enumerate(zip(single, batched, ctxs, strict=True)):
            assert got[i].dtype == np.float32 and got[i].shape == (1,)
            assert got[i].tobytes() == expected[i].tobytes(), (k, i, got[i], expected[i])
            assert type(b.drift) is type(a.drift) and b.drift == a.drift
            a.record(ctx.t, expected[i])
            b.record(ctx.t, got[i])
            assert copy.deepcopy(a.rng).standard_normal() == copy.deepcopy(b.rng).standard_normal()
    with pytest.raises(ValueError, match="2 barometers for 1 contexts"):
        sample_barometers(batched[:2], ctxs[:1])


@pytest.mark.parametrize("env_id", ["uav_envs/QuadHover-v0", "uav_envs/CoaxialWallFollow-v0"])
def test_staggered_episodes_equal_sync_vector(env_id: str) -> None:
    n, limit = 3, 3
    vec = gymnasium.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=limit
    )
    ref = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="sync", max_episode_steps=limit)
    try:
        assert all(can_step_together(e) for e in vec.unwrapped.envs)
        assert_bit_equal(vec.reset(seed=11), ref.reset(seed=11), "reset")
        rng = np.random.default_rng(4)
        a = rng.uniform(-0.3, 0.3, size=(n, 4)).astype(np.float32)
        assert_bit_equal(vec.step(a), ref.step(a), "step 0")
        # Vehicle 1 starts a new episode one step later than the others: from now on the
        # vehicles' episodes end (and autoreset) at different steps.
        mask = np.array([False, True, False])
        assert_bit_equal(
            vec.reset(options={"reset_mask": mask}), ref.reset(options={"reset_mask": mask}), "masked reset"
        )
        for k in range(8):
            a = rng.uniform(-0.3, 0.3, size=(n, 4)).astype(np.float32)
            out, expected = vec.step(a), ref.step(a)
            assert_bit_equal(out, expected, f"step {k + 1}")
        # The deferral of the IMU samples does not outlive a vector step.
        assert all(not e.suite.defer and not e.suite.deferred for e in vec.unwrapped.envs)
    finally:
        vec.close()
        ref.close()


def _track(rng: np.random.Generator, t0: float) -> PoseTrack:
    """Six sub-steps of a vehicle moving through the middle of the corner plan."""
    times = t0 + np.arange(6) * 0.004
    start = np.array([rng.uniform(1.0, 3.0), rng.uniform(1.0, 3.0), -1.0])
    position = start + np.outer(np.arange(6), rng.normal(0.0, 0.01, 3))
    rotation = np.stack([euler_to_rotation(0.02 * j, -0.01 * j, rng.uniform(-3, 3)) for j in range(6)])
    return PoseTrack(times, position, rotation)


def test_sample_lasers_equals_each_lasers_own_scan() -> None:
    worlds = [World("corner"), World("corner"), World("corner"), World("lab_room")]
    worlds[2].add_moving_box("door", (0.5, 0.5, 2.0), (4.0, 4.0, -1.0))  # cast alone
    try:
        rng = np.random.default_rng(3)
        batched = [Laser("UTM-30LX") for _ in worlds]
        single = [Laser("UTM-30LX") for _ in worlds]
        for k, (a, b) in enumerate(zip(batched, single, strict=True)):
            a.reset(np.random.default_rng(k))
            b.reset(np.random.default_rng(k))
        assert worlds[0].caster().scene_key == worlds[1].caster().scene_key != worlds[3].caster().scene_key
        for step in range(3):
            ctxs = []
            for world in worlds:
                track = _track(rng, 0.025 * step)
                zero = np.zeros(3)
                end = VehicleState(track.position[-1], zero, zero, zero, track.rotation[-1])
                ctxs.append(SensorContext(float(track.t[0]), world, end, None, track))
            expected = [laser.sample(ctx) for laser, ctx in zip(single, ctxs, strict=True)]
            got = sample_lasers(batched, ctxs)
            for k in range(len(worlds)):
                assert got[k].tobytes() == expected[k].tobytes(), (step, k)
                assert np.count_nonzero(got[k] > 0) > 100, (step, k)  # the scans see walls
    finally:
        for world in worlds:
            world.close()


@pytest.mark.parametrize(
    "settings", [{}, {"dropout": 0.2}, {"range_noise": "thesis", "noise_scale": 2.0}, {"noise_scale": 0.0}]
)
def test_lasers_measured_together_equal_each_lasers_own_scan(settings: dict[str, object]) -> None:
    # Three vehicles on one plan with the same measurement settings (measured in one call) and a
    # fourth with other settings (measured alone), against each laser's own scans.
    worlds = [World("corner") for _ in range(4)]
    try:
        rng = np.random.default_rng(8)
        kinds = [settings, settings, settings, {"dropout": 0.05}]
        batched = [Laser("UTM-30LX", **kind) for kind in kinds]  # type: ignore[arg-type]
        single = [Laser("UTM-30LX", **kind) for kind in kinds]  # type: ignore[arg-type]
        for k, (a, b) in enumerate(zip(batched, single, strict=True)):
            a.reset(np.random.default_rng(20 + k))
            b.reset(np.random.default_rng(20 + k))
        for step in range(3):
            ctxs = []
            for world in worlds:
                track = _track(rng, 0.025 * step)
                zero = np.zeros(3)
                end = VehicleState(track.position[-1], zero, zero, zero, track.rotation[-1])
                ctxs.append(SensorContext(float(track.t[0]), world, end, None, track))
            expected = [laser.sample(ctx) for laser, ctx in zip(single, ctxs, strict=True)]
            got = sample_lasers(batched, ctxs)
            for k in range(len(worlds)):
                assert got[k].tobytes() == expected[k].tobytes(), (step, k)
    finally:
        for world in worlds:
            world.close()


@pytest.mark.parametrize("preset", sorted(LASER_PRESETS))
@pytest.mark.parametrize(
    "settings",
    [
        {},
        {"dropout": 0.3},
        {"range_noise": "thesis", "noise_scale": 1.5},
        {"noise_scale": 0.0, "dropout": 0.1},
    ],
)
def test_compiled_measurement_equals_each_lasers_own(preset: str, settings: dict[str, object]) -> None:
    # True ranges at the window's and bands' edges, on and halfway between quantisation steps,
    # misses, and random ones, measured together against each laser's own measure().
    spec = LASER_PRESETS[preset]
    n, b = spec.n_beams, 5
    rng = np.random.default_rng(len(preset))
    edges = [
        spec.min_range,
        spec.max_range,
        np.inf,
        0.0,
        -0.0,
        1e-12,
        *(band[0] for band in spec.range_bands),
    ]
    edges += [np.nextafter(e, np.inf) for e in edges[:2]] + [np.nextafter(e, -np.inf) for e in edges[:2]]
    q = spec.range_resolution
    rows = rng.uniform(0.0, 1.1 * spec.max_range, size=(b, n))
    rows[:, : len(edges)] = edges
    rows[:, 30:60] = (np.arange(30)[None, :] + 0.5) * q + spec.min_range
    batched = [Laser(preset, **settings) for _ in range(b)]  # type: ignore[arg-type]
    single = [Laser(preset, **settings) for _ in range(b)]  # type: ignore[arg-type]
    for k, (x, y) in enumerate(zip(batched, single, strict=True)):
        x.reset(np.random.default_rng(k))
        y.reset(np.random.default_rng(k))
    for _ in range(2):  # the generators advance alike
        got = _measure_many(batched, rows)
        for k, laser in enumerate(single):
            assert got[k].tobytes() == laser.measure(rows[k]).tobytes(), k


def test_barometer_batch_keys_follow_changes() -> None:
    from uav_envs.sensors.barometer import _batch_key

    a, b = Barometer(), Barometer()
    assert _batch_key(a) == _batch_key(b) is not None
    b.noise_scale = 0.5  # a figure changed after the key was kept: another key
    assert _batch_key(b) != _batch_key(a)
    b.noise_scale = a.noise_scale
    assert _batch_key(b) == _batch_key(a)
    b.mount = Mount(position=np.array([0.0, 0.0, 0.1]))  # a port away from the CG: alone
    assert _batch_key(b) is None


def test_imu_batch_keys_are_shared_and_follow_changes() -> None:
    from uav_envs.sensors.imu import _batch_key

    a, b = Imu("IG-500N"), Imu("IG-500N")
    ctx = SensorContext(0.0, None, _state(np.random.default_rng(0)))
    assert _batch_key(a, ctx) is _batch_key(b, ctx) is not None  # one group, by identity
    b.noise_scale = 0.5  # a figure of the key changed after it was kept: a key of its own
    assert _batch_key(b, ctx) is not _batch_key(a, ctx)
    assert _batch_key(a, SensorContext(0.0, None, ctx.state, np.zeros(3))) is None
