"""NED/FRD <-> PyBullet conversions of uav_envs.frames, against scipy and against PyBullet itself."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient
from scipy.spatial.transform import Rotation

from uav_envs.frames import (
    C_FLIP,
    bullet_quaternion_to_ned_rotation,
    bullet_to_ned,
    euler_rate_matrix,
    euler_to_bullet_quaternion,
    euler_to_rotation,
    matrix_to_quaternion,
    ned_rotation_to_bullet_quaternion,
    ned_to_bullet,
    quaternion_to_matrix,
    rotation_to_euler,
)
from uav_envs.state import read_state


def _random_euler(rng: np.random.Generator, n: int) -> np.ndarray:
    """Roll and yaw in (-pi, pi), pitch in (-pi/2, pi/2) away from the singularity."""
    return np.column_stack(
        [
            rng.uniform(-math.pi, math.pi, n),
            rng.uniform(-0.49 * math.pi, 0.49 * math.pi, n),
            rng.uniform(-math.pi, math.pi, n),
        ]
    )


@pytest.fixture
def client():
    c = BulletClient(connection_mode=pybullet.DIRECT)
    yield c
    c.disconnect()


def test_vector_flip_is_an_involution_and_maps_down_to_minus_up() -> None:
    v = np.random.default_rng(0).normal(size=(20, 3))
    np.testing.assert_array_equal(bullet_to_ned(ned_to_bullet(v)), v)
    # NED down (+z) is PyBullet's -z (up is +z); east (+y) is PyBullet's -y (west).
    np.testing.assert_array_equal(ned_to_bullet([0.0, 1.0, 1.0]), [0.0, -1.0, -1.0])
    assert np.linalg.det(C_FLIP) == pytest.approx(1.0)


def test_rotation_matches_scipy_zyx() -> None:
    """Eq. (4.1) is the z-y-x (yaw, pitch, roll) intrinsic rotation, body to NED."""
    for roll, pitch, yaw in _random_euler(np.random.default_rng(1), 50):
        expected = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
        np.testing.assert_allclose(euler_to_rotation(roll, pitch, yaw), expected, atol=1e-12)


def test_euler_round_trip() -> None:
    for e in _random_euler(np.random.default_rng(2), 50):
        np.testing.assert_allclose(rotation_to_euler(euler_to_rotation(*e)), e, atol=1e-10)


def test_quaternion_path_matches_scipy_and_round_trips() -> None:
    rng = np.random.default_rng(3)
    for q in Rotation.random(50, random_state=4).as_quat():  # scipy order (x, y, z, w)
        np.testing.assert_allclose(quaternion_to_matrix(q), Rotation.from_quat(q).as_matrix(), atol=1e-12)
        q2 = matrix_to_quaternion(quaternion_to_matrix(q))
        assert q2[3] >= 0.0
        np.testing.assert_allclose(q2, q if q[3] >= 0 else -q, atol=1e-10)
    for e in _random_euler(rng, 50):
        r = euler_to_rotation(*e)
        back = bullet_quaternion_to_ned_rotation(ned_rotation_to_bullet_quaternion(r))
        np.testing.assert_allclose(back, r, atol=1e-10)


def test_euler_rate_matrix_matches_finite_differences() -> None:
    """Eq. (4.2): d(euler)/dt = W(phi, theta) (p, q, r), checked by integrating R' = R [w]x."""
    e = np.array([0.3, -0.4, 1.1])
    pqr = np.array([0.2, -0.5, 0.7])
    dt = 1e-6
    w = np.array([[0, -pqr[2], pqr[1]], [pqr[2], 0, -pqr[0]], [-pqr[1], pqr[0], 0]])
    r1 = euler_to_rotation(*e) @ (np.eye(3) + dt * w)
    u, _, vt = np.linalg.svd(r1)
    de = (rotation_to_euler(u @ vt) - e) / dt
    np.testing.assert_allclose(euler_rate_matrix(e[0], e[1]) @ pqr, de, atol=1e-5)


def test_pybullet_body_reads_back_its_euler_angles_position_and_rates(client) -> None:
    shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=[0.2, 0.1, 0.05])
    for e in _random_euler(np.random.default_rng(5), 10):
        position = np.array([1.0, 2.0, -3.0])
        velocity = np.array([0.5, -0.2, 0.1])
        pqr = np.array([0.3, -0.1, 0.4])
        body = client.createMultiBody(
            baseMass=1.0,
            baseCollisionShapeIndex=shape,
            basePosition=ned_to_bullet(position).tolist(),
            baseOrientation=euler_to_bullet_quaternion(*e).tolist(),
        )
        r = euler_to_rotation(*e)
        client.resetBaseVelocity(body, ned_to_bullet(velocity).tolist(), (C_FLIP @ (r @ pqr)).tolist())
        s = read_state(client, body)
        np.testing.assert_allclose(s.position, position, atol=1e-12)
        np.testing.assert_allclose(s.euler, e, atol=1e-9)
        np.testing.assert_allclose(s.velocity, velocity, atol=1e-12)
        np.testing.assert_allclose(s.body_rates, pqr, atol=1e-9)
        client.removeBody(body)


def test_pybullet_axes_agree_with_thesis_meaning(client) -> None:
    """Independent of our matrices: PyBullet's own rotation of the body axes.

    Nose up (pitch > 0) lifts the forward axis (PyBullet +z); right wing down (roll > 0) drops
    the right (FRD +y = PyBullet body -y) axis; yaw 90 deg points the nose east (PyBullet -y).
    """

    def axis(e: tuple[float, float, float], flu_axis: list[float]) -> np.ndarray:
        m = np.array(client.getMatrixFromQuaternion(euler_to_bullet_quaternion(*e).tolist())).reshape(3, 3)
        return m @ np.array(flu_axis)

    assert axis((0.0, 0.3, 0.0), [1, 0, 0])[2] > 0.25
    assert (-axis((0.3, 0.0, 0.0), [0, 1, 0]))[2] < -0.25
    np.testing.assert_allclose(axis((0.0, 0.0, math.pi / 2), [1, 0, 0]), [0, -1, 0], atol=1e-12)


def test_gravity_in_pybullet_is_ned_down(client) -> None:
    from uav_envs.frames import GRAVITY

    client.setGravity(0.0, 0.0, -GRAVITY)
    shape = client.createCollisionShape(client.GEOM_SPHERE, radius=0.1)
    body = client.createMultiBody(baseMass=1.0, baseCollisionShapeIndex=shape, basePosition=[0, 0, 10])
    client.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0)
    dt = 1.0 / 240.0
    client.setTimeStep(dt)
    for _ in range(24):
        client.stepSimulation()
    s = read_state(client, body)
    assert s.velocity[2] == pytest.approx(24 * dt * GRAVITY, rel=1e-9)


def _thesis_rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """The rotation matrix of eqs. (9.13) and (9.15), element by element as printed."""
    c, s = math.cos, math.sin
    return np.array(
        [
            [
                c(psi) * c(theta),
                c(psi) * s(theta) * s(phi) - s(psi) * c(phi),
                c(psi) * s(theta) * c(phi) + s(psi) * s(phi),
            ],
            [
                s(psi) * c(theta),
                s(psi) * s(theta) * s(phi) + c(psi) * c(phi),
                s(psi) * s(theta) * c(phi) - c(psi) * s(phi),
            ],
            [-s(theta), c(theta) * s(phi), c(theta) * c(phi)],
        ]
    )


def test_scanner_body_world_chain_is_eqs_9_13_to_9_16() -> None:
    """A scanner point goes to the world by R_g/b (R_b/s p_s + T_b/s) + T_g/b, with the printed R."""
    from uav_envs.sensors.base import Mount
    from uav_envs.state import VehicleState

    rng = np.random.default_rng(21)
    for e_mount, e_body in zip(_random_euler(rng, 20), _random_euler(rng, 20), strict=True):
        np.testing.assert_allclose(euler_to_rotation(*e_mount), _thesis_rotation(*e_mount), atol=1e-12)
        t_bs = rng.normal(size=3)
        t_gb = rng.normal(size=3)
        mount = Mount.from_euler(t_bs, *e_mount)
        state = VehicleState.from_euler(position=t_gb, euler=e_body)
        p_s = rng.normal(size=(5, 3))
        expected = (_thesis_rotation(*e_body) @ (_thesis_rotation(*e_mount) @ p_s.T + t_bs[:, None])).T + t_gb
        origin, r_ns = mount.world_pose(state)
        np.testing.assert_allclose(origin + p_s @ r_ns.T, expected, atol=1e-12)
        np.testing.assert_allclose(
            state.position + mount.to_body(p_s) @ state.rotation.T, expected, atol=1e-12
        )
