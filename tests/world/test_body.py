"""The world-vehicle boundary: the scalar frame conversion of the physics sub-step and spawning."""

from __future__ import annotations

import numpy as np
import pytest

from uav_envs.frames import C_FLIP, bullet_to_ned_kinematics, euler_to_rotation, frd_to_bullet_world
from uav_envs.state import read_state
from uav_envs.vehicles.coaxial import COLLISION_HEIGHT, CoaxialHelicopter
from uav_envs.vehicles.quadrotor import Quadrotor
from uav_envs.world import World
from uav_envs.world.body import kinematics_state


@pytest.fixture(scope="module")
def world():
    w = World("corner")
    yield w
    w.close()


def test_scalar_kinematics_equal_read_state(world) -> None:
    """``bullet_to_ned_kinematics`` (scalars) against ``read_state`` (NumPy matrices)."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        euler = rng.uniform([-1.0, -1.2, -3.1], [1.0, 1.2, 3.1])
        body = world.add_vehicle(Quadrotor(), (1.0, 1.0, -1.5), euler)
        world.set_velocity(body, rng.normal(size=3), rng.normal(size=3))
        pos, quat = world.client.getBasePositionAndOrientation(body)
        lin, ang = world.client.getBaseVelocity(body)
        got = kinematics_state(bullet_to_ned_kinematics(pos, quat, lin, ang))
        expected = read_state(world.client, body)
        for name in ("position", "velocity", "euler", "body_rates", "rotation"):
            np.testing.assert_allclose(getattr(got, name), getattr(expected, name), atol=1e-12)
        world.remove_body(body)


def test_frd_to_bullet_world_is_c_r_v() -> None:
    rng = np.random.default_rng(4)
    for _ in range(20):
        r = euler_to_rotation(*rng.uniform(-3.0, 3.0, size=3))
        v = rng.normal(size=3)
        got = frd_to_bullet_world(tuple(r.ravel()), *v)
        np.testing.assert_allclose(got, C_FLIP @ r @ v, atol=1e-14)


def test_world_spawns_the_airframes_collision_cylinder(world) -> None:
    heli = CoaxialHelicopter()
    body = world.add_vehicle(heli, (1.0, 1.0, -2.0))
    try:
        (shape,) = world.client.getCollisionShapeData(body, -1)
        assert shape[2] == world.client.GEOM_CYLINDER
        assert shape[3][0] == pytest.approx(COLLISION_HEIGHT)  # (height, radius, ...)
        assert shape[3][1] == pytest.approx(heli.params.rotor_radius)
        assert world.client.getDynamicsInfo(body, -1)[0] == pytest.approx(heli.mass)
    finally:
        world.remove_body(body)
