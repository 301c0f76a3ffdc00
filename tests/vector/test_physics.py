"""The batched physics of the vector step against the single environment's code, to the bit.

:func:`uav_envs.vector.physics.batched_states` against :func:`uav_envs.state.read_state`,
:class:`~uav_envs.vector.physics.AirframeBatch` against each quadrotor's and coaxial
helicopter's own :func:`~uav_envs.world.body.push_wrench` (randomised airframes, states that
reach every clamp), the compiled ``remainder`` against ``math.remainder``,
and whole vector episodes with wind and domain randomisation against single environments.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401
from tests.vector.bits import assert_bit_equal
from uav_envs.frames import rotation_to_euler
from uav_envs.state import VehicleState, read_state
from uav_envs.vector.physics import _euler_rows, _ieee_remainder, advance_together, batch_for, batched_states
from uav_envs.vehicles.base import RandomizationBounds
from uav_envs.vehicles.coaxial.model import CoaxialHelicopter
from uav_envs.vehicles.quadrotor.model import Quadrotor
from uav_envs.world import World
from uav_envs.world.body import push_wrench


class _Client:
    """A stand-in for a PyBullet client that returns given reads (``read_state``'s two calls)."""

    def __init__(self, reads: list[tuple[tuple[float, ...], ...]]) -> None:
        self.reads = reads

    def getBasePositionAndOrientation(self, body: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        pos, quat, _, _ = self.reads[body]
        return pos, quat

    def getBaseVelocity(self, body: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        _, _, lin, ang = self.reads[body]
        return lin, ang


def _reads(rng: np.random.Generator, n: int) -> list[tuple[tuple[float, ...], ...]]:
    """Raw reads: random unit quaternions, with exact zeros (level and upright bodies, a signed
    zero, a half turn) where a sign of zero could go astray."""
    out = []
    for k in range(n):
        q = rng.normal(size=4)
        if k % 4 == 1:
            q[:2] = 0.0  # level: yaw only
        elif k % 4 == 2:
            q = np.array([-0.0, 0.0, 0.0, 1.0]) if k % 8 == 2 else np.array([0.0, 0.0, 1.0, 0.0])
        q /= np.linalg.norm(q)
        lin, ang = rng.normal(size=3), rng.normal(size=3)
        if k % 3 == 0:
            ang[:] = 0.0
        out.append(
            (
                tuple(rng.uniform(-5, 5, 3).tolist()),
                tuple(q.tolist()),
                tuple(lin.tolist()),
                tuple(ang.tolist()),
            )
        )
    return out


@pytest.mark.parametrize("n", [1, 2, 7, 64])
def test_batched_states_equal_read_state(n: int) -> None:
    reads = _reads(np.random.default_rng(n), n)
    client = _Client(reads)
    raws = [((p, q), (v, w)) for p, q, v, w in reads]
    for k, state in enumerate(batched_states(raws)):
        expected = read_state(client, k)
        # Built without VehicleState's __init__: the same class and fields, none missing or extra.
        assert type(state) is VehicleState
        assert list(vars(state)) == [f.name for f in dataclasses.fields(VehicleState)]
        for field in vars(expected):
            assert_bit_equal(getattr(state, field), getattr(expected, field), f"vehicle {k} {field}")


def test_compiled_euler_angles_equal_rotation_to_euler() -> None:
    # Random matrices (not only rotations: the clamp of asin's argument is reached), with
    # r20 at, just inside and beyond +-1, and signed zeros in atan2's arguments.
    rng = np.random.default_rng(11)
    m = rng.uniform(-1.2, 1.2, size=(400, 3, 3))
    m[:40, 2, 0] = [1.0, -1.0, np.nextafter(1.0, 2.0), np.nextafter(-1.0, -2.0), np.nextafter(1.0, 0.0)] * 8
    for k, (a, b) in enumerate(
        [(0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), (-0.0, -0.0), (-0.0, -1.0), (0.0, -1.0)]
    ):
        m[40 + k, 2, 1], m[40 + k, 2, 2] = a, b
        m[50 + k, 1, 0], m[50 + k, 0, 0] = a, b
    got = _euler_rows(m)
    assert np.count_nonzero(np.abs(m[:, 2, 0]) > 1.0) > 40  # the clamp is reached
    for k in range(len(m)):
        assert_bit_equal(got[k], rotation_to_euler(m[k]), f"matrix {k}")


class _Recorder(_Client):
    """The stand-in client, recording what ``push_wrench`` applies."""

    WORLD_FRAME = 2

    def __init__(self, reads: list[tuple[tuple[float, ...], ...]]) -> None:
        super().__init__(reads)
        self.applied: list[float] = []

    def applyExternalForce(self, body: int, link: int, force: Any, pos: Any, frame: int) -> None:
        assert pos == self.reads[body][0] and frame == self.WORLD_FRAME
        self.applied.extend(force)

    def applyExternalTorque(self, body: int, link: int, torque: Any, frame: int) -> None:
        self.applied.extend(torque)


@pytest.mark.parametrize("airframe", [Quadrotor, CoaxialHelicopter])
def test_airframe_batch_equals_each_airframes_push_wrench(airframe: type) -> None:
    rng = np.random.default_rng(3)
    bounds = RandomizationBounds(mass=(0.8, 1.2), inertia=(0.7, 1.3), gains=(0.7, 1.3))
    nominal = airframe()
    n = 12
    batch_frames = [nominal.randomized(np.random.default_rng(k), bounds) for k in range(n)]
    single_frames = [nominal.randomized(np.random.default_rng(k), bounds) for k in range(n)]
    batch = batch_for(batch_frames)
    assert batch is not None and batch.matches(batch_frames) and not batch.matches(single_frames)
    assert batch_for(batch_frames, batch) is batch and batch_for([Quadrotor(), CoaxialHelicopter()]) is None
    dt = 1.0 / 250.0
    internal = np.array([a.internal for a in batch_frames])
    spread = np.abs(internal).max(axis=0) + 0.05
    for step in range(60):
        reads = _reads(rng, n)
        # Internal states and sticks from ordinary to beyond every limit: the quadrotor's thrust
        # below 0 and above its maximum, torques and integral at their clamps (both signs), the
        # anti-windup; the coaxial's ESC range, swashplate angles beyond +-pi.
        scale = 0.05 if step % 3 else 2.0
        internal = internal + scale * spread * rng.normal(size=internal.shape)
        sticks = np.clip(1.3 * rng.normal(size=(n, 4)), -1.0, 1.0)
        wind = rng.normal(size=(n, 3)) if step % 2 else np.zeros((n, 3))
        client = _Recorder(reads)
        for k, (a, row, s) in enumerate(zip(single_frames, internal, sticks, strict=True)):
            a.internal = row.copy()
            a.sticks = s.copy()
            push_wrench(client, k, a, dt, None if step % 2 == 0 else wind[k])
        got = batch.push([((p, q), (v, w)) for p, q, v, w in reads], internal, sticks, dt, wind)
        assert got.tobytes() == np.array(client.applied, dtype=np.float64).reshape(n, 6).tobytes(), step
        assert internal.tobytes() == np.array([a.internal for a in single_frames]).tobytes(), step


def test_compiled_remainder_equals_math_remainder() -> None:
    rng = np.random.default_rng(0)
    two_pi = 2.0 * math.pi
    xs = np.concatenate(
        [
            rng.uniform(-20.0, 20.0, 2000),
            np.arange(-6, 7) * two_pi,  # exact multiples
            (np.arange(-6, 7) + 0.5) * two_pi,  # half way
            np.nextafter(np.arange(-6, 7) * two_pi, np.inf),
            [0.0, -0.0, 1e-300, -1e-300, 3.0e5],
        ]
    )
    for x in xs.tolist():
        got, want = _ieee_remainder(x, two_pi), math.remainder(x, two_pi)
        assert np.float64(got).tobytes() == np.float64(want).tobytes(), x


@pytest.mark.parametrize("env_id", ["uav_envs/QuadHover-v0", "uav_envs/CoaxialHover-v0"])
def test_vector_with_wind_and_randomisation_equals_single_envs(env_id: str) -> None:
    # Wind (a gust per vehicle) and randomised airframes: every vehicle's own parameters in the
    # batch; large sticks reach the limits. 30 steps: 150 sub-steps of batched physics.
    kwargs = {"wind": 0.6, "domain_randomization": True}
    n, steps = 3, 30
    vec = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    singles = [gymnasium.make(env_id, **kwargs) for _ in range(n)]
    try:
        obs, _ = vec.reset(seed=40)
        for k, env in enumerate(singles):
            o, _ = env.reset(seed=40 + k)
            assert_bit_equal({key: v[k] for key, v in obs.items()}, o, "reset")
        rng = np.random.default_rng(1)
        for step in range(steps):
            actions = rng.uniform(-1.3, 1.3, size=(n, 4)).astype(np.float32)
            obs, rewards, terms, _, info = vec.step(actions)
            for k, env in enumerate(singles):
                o, r, term, trunc, inf = env.step(actions[k])
                assert_bit_equal({key: v[k] for key, v in obs.items()}, o, f"step {step} vehicle {k}")
                assert float(rewards[k]) == float(r) and bool(terms[k]) == term
                assert_bit_equal(info["state"]["position"][k], inf["state"]["position"], f"step {step}")
                if term or trunc:
                    pytest.fail(f"vehicle {k} ended at step {step}: the test wants full episodes")
    finally:
        vec.close()
        for env in singles:
            env.close()


@pytest.mark.parametrize("airframe", [Quadrotor, CoaxialHelicopter])
def test_advance_together_equals_each_worlds_advance_with_contacts(airframe: type) -> None:
    # Vehicles started on the floor and against the corner's walls, flown by strong random
    # sticks: every StepResult (state, contacts with their names, kinds, NED points, normals,
    # distances and forces, specific force) of the batched sub-steps against World.advance.
    edge = 0.45 if airframe is Quadrotor else 0.3  # the walls' faces are at x = 0 and y = 0
    starts = [
        ((1.0, 1.0, -0.12), 0.0),
        ((edge, 2.0, -1.0), 0.3),
        ((2.0, edge, -0.5), -0.2),
        ((3.0, 3.0, -1.5), 1.0),
    ]
    dt, substeps, rate = 1.0 / 250.0, 5, 50.0

    def build() -> tuple[list[World], list[int], list[Any]]:
        worlds, bodies, frames = [], [], []
        for position, yaw in starts:
            world = World("corner", timestep=dt, floor_texture=False)
            frame = airframe()
            bodies.append(world.add_vehicle(frame, position, (0.0, 0.0, yaw)))
            worlds.append(world)
            frames.append(frame)
        return worlds, bodies, frames

    batched, single = build(), build()
    rng = np.random.default_rng(8)
    kinds: set[str] = set()
    batch = None
    try:
        for step in range(40):
            sticks = np.clip(rng.normal(0.0, 0.8, (len(starts), 4)), -1.0, 1.0)
            for frames in (batched[2], single[2]):
                for frame, row in zip(frames, sticks, strict=True):
                    frame.set_sticks(row)
            winds = [None, rng.normal(size=3), None, rng.normal(size=3)]
            got, batch = advance_together(
                batched[0], batched[1], [substeps] * 4, winds, [rate] * 4, [None] * 4, batch
            )
            for k, (world, body) in enumerate(zip(single[0], single[1], strict=True)):
                want = world.advance(body, substeps, winds[k], rate)
                where = f"step {step} vehicle {k}"
                assert_bit_equal(
                    dataclasses.asdict(got[k].state), dataclasses.asdict(want.state), where + " state"
                )
                assert_bit_equal(got[k].specific_force, want.specific_force, where + " specific force")
                assert len(got[k].contacts) == len(want.contacts), where
                for a, b in zip(got[k].contacts, want.contacts, strict=True):
                    assert_bit_equal(dataclasses.asdict(a), dataclasses.asdict(b), where + " contact")
                    kinds.add(b.kind)
        assert {"floor", "wall"} <= kinds  # both kinds of contact were compared
    finally:
        for world in (*batched[0], *single[0]):
            world.close()
