"""Force and torque frames of ``Airframe.apply`` against PyBullet's own link-frame application.

``apply`` rotates the FRD body wrench into PyBullet's z-up world frame itself and applies it with
``WORLD_FRAME``. A second implementation hands the same body wrench, only converted from FRD to
PyBullet's forward-left-up body axes, to PyBullet with ``LINK_FRAME`` and lets PyBullet do the
rotation. Both must give the same motion, for a rolled, pitched and yawed vehicle that moves and
rotates, with wind and with internal states away from trim.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from uav_envs.frames import C_FLIP, GRAVITY, euler_to_bullet_quaternion
from uav_envs.state import read_state
from uav_envs.vehicles.base import Airframe
from uav_envs.vehicles.coaxial import CoaxialHelicopter
from uav_envs.vehicles.quadrotor import Quadrotor

HZ = 500.0
EULER = (0.35, -0.25, 2.2)
POSITION = (1.0, -2.0, -3.0)
LIN_NED = np.array([0.8, -0.4, 0.3])  # [m/s]
ANG_NED = np.array([0.5, -0.3, 0.4])  # world-frame angular velocity, NED [rad/s]
WIND = np.array([0.6, 0.3, -0.2])  # [m/s]


def airframes() -> list[tuple[str, Airframe, np.ndarray, np.ndarray]]:
    """Each airframe with internal states off trim and sticks off centre."""
    coax = CoaxialHelicopter()
    sticks, internal = coax.trim()
    internal = internal + np.array([5.0, -4.0, 0.05, -0.04, 0.01])
    quad = Quadrotor()
    q_internal = np.array([0.1, -0.05, 0.3, -0.2, 0.1, 0.2, 0.01, 0.5, -0.3])
    return [
        ("coaxial", coax, internal, sticks + np.array([0.3, -0.2, 0.1, 0.2])),
        ("quadrotor", quad, q_internal, np.array([0.2, -0.1, 0.3, 0.4])),
    ]


IDS = ["coaxial", "quadrotor"]


def start(frame: Airframe) -> tuple[Any, int]:
    client = BulletClient(connection_mode=pybullet.DIRECT)
    client.setGravity(0.0, 0.0, -GRAVITY)
    client.setTimeStep(1.0 / HZ)
    body = frame.spawn(client, POSITION, EULER)
    client.resetBaseVelocity(body, (C_FLIP @ LIN_NED).tolist(), (C_FLIP @ ANG_NED).tolist())
    return client, body


def after_step(client: Any, body: int) -> np.ndarray:
    pos, quat = client.getBasePositionAndOrientation(body)
    lin, ang = client.getBaseVelocity(body)
    return np.concatenate([pos, quat, lin, ang])


@pytest.mark.parametrize(("name", "frame", "internal", "sticks"), airframes(), ids=IDS)
def test_apply_matches_pybullet_link_frame_application(
    name: str, frame: Airframe, internal: np.ndarray, sticks: np.ndarray
) -> None:
    # Implementation under test: Airframe.apply (the subclass's scalar override).
    ours = copy.deepcopy(frame)
    client, body = start(ours)
    ours.reset(internal)
    ours.set_sticks(sticks)
    ours.apply(client, body, 1.0 / HZ, WIND)
    client.stepSimulation()
    moved = after_step(client, body)
    client.disconnect()

    # Reference: the model's body wrench, FRD -> FLU, applied by PyBullet in the link frame.
    ref = copy.deepcopy(frame)
    client, body = start(ref)
    state = read_state(client, body)
    force, torque = ref.wrench(internal, state, sticks, WIND)
    client.applyExternalForce(body, -1, (C_FLIP @ force).tolist(), [0.0, 0.0, 0.0], client.LINK_FRAME)
    client.applyExternalTorque(body, -1, (C_FLIP @ torque).tolist(), client.LINK_FRAME)
    client.stepSimulation()
    expected = after_step(client, body)

    # The same body with no wrench: the wrench must change the motion noticeably.
    client.resetBasePositionAndOrientation(
        body, (C_FLIP @ np.asarray(POSITION)).tolist(), euler_to_bullet_quaternion(*EULER).tolist()
    )
    client.resetBaseVelocity(body, (C_FLIP @ LIN_NED).tolist(), (C_FLIP @ ANG_NED).tolist())
    client.stepSimulation()
    free = after_step(client, body)
    client.disconnect()

    assert np.abs(force).max() > 1.0 and np.abs(torque).max() > 1e-3, name
    assert np.abs(expected[7:] - free[7:]).max() * HZ > 1.0  # > 1 m/s^2 or rad/s^2 of difference
    np.testing.assert_allclose(moved, expected, rtol=0.0, atol=1e-10)


@pytest.mark.parametrize(("name", "frame", "internal", "sticks"), airframes(), ids=IDS)
def test_apply_euler_steps_the_internal_states(
    name: str, frame: Airframe, internal: np.ndarray, sticks: np.ndarray
) -> None:
    """One ``apply`` advances the internal states by ``dt`` times ``internal_derivative``."""
    f = copy.deepcopy(frame)
    client, body = start(f)
    f.reset(internal)
    f.set_sticks(sticks)
    state = read_state(client, body)
    rate = f.internal_derivative(internal, state, f.sticks)
    f.apply(client, body, 1.0 / HZ, WIND)
    client.disconnect()
    assert np.abs(rate).max() > 0.1, name
    np.testing.assert_allclose(f.internal, internal + rate / HZ, rtol=1e-12, atol=1e-12)
