"""Conversions between the thesis frames and PyBullet's frames.

The thesis (section 4.2, Fig. 4.2) works in a North-East-Down (NED) world frame and a
forward-right-down (FRD) body frame. PyBullet's world is z-up. This module is the only place
where the two meet.

The PyBullet world frame used throughout the project is NED rotated by 180 deg about north:

    x_bullet = x_ned (north),  y_bullet = -y_ned (west),  z_bullet = -z_ned (up).

The PyBullet body frame is FRD rotated the same way, forward-left-up (FLU). With
``C = diag(1, -1, -1)`` (a proper rotation, ``C @ C = I``) every conversion is a
multiplication by ``C``: vectors map as ``v_b = C v_n`` and rotation matrices as
``R_bullet = C R_ned C``. Heights above the floor are ``-z_ned``.

Euler angles are the thesis's roll, pitch, yaw (phi, theta, psi), z-y-x order, with the
body-to-NED rotation matrix of eq. (4.1).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: The 180-degree rotation about x that maps NED to PyBullet's world and FRD to FLU.
C_FLIP: FloatArray = np.diag([1.0, -1.0, -1.0])

#: Standard gravity used for the NED gravity vector [m/s^2] (Table 4.2 gives g = 9.781).
GRAVITY: float = 9.781


def ned_to_bullet(v: ArrayLike) -> FloatArray:
    """Map NED (or FRD) vectors to PyBullet world (or FLU body) vectors.

    Args:
        v: Vectors, shape ``(..., 3)``.

    Returns:
        The converted vectors, shape ``(..., 3)``.
    """
    a = np.asarray(v, dtype=np.float64)
    return a * np.array([1.0, -1.0, -1.0])


#: The flip is its own inverse.
bullet_to_ned = ned_to_bullet
frd_to_flu = ned_to_bullet
flu_to_frd = ned_to_bullet


def euler_to_rotation(roll: float, pitch: float, yaw: float) -> FloatArray:
    """Body-to-NED rotation matrix of eq. (4.1).

    Args:
        roll: phi [rad].
        pitch: theta [rad].
        yaw: psi [rad].

    Returns:
        ``R`` with ``v_ned = R @ v_body``, shape ``(3, 3)``.
    """
    sf, cf = math.sin(roll), math.cos(roll)
    st, ct = math.sin(pitch), math.cos(pitch)
    sp, cp = math.sin(yaw), math.cos(yaw)
    return np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    )


def rotation_to_euler(rotation: ArrayLike) -> FloatArray:
    """Inverse of :func:`euler_to_rotation`.

    Args:
        rotation: Body-to-NED rotation matrix, shape ``(3, 3)``.

    Returns:
        ``(roll, pitch, yaw)`` [rad], shape ``(3,)``, yaw in ``(-pi, pi]``.
    """
    r = np.asarray(rotation, dtype=np.float64)
    pitch = -math.asin(max(-1.0, min(1.0, r[2, 0])))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return np.array([roll, pitch, yaw])


def euler_rate_matrix(roll: float, pitch: float) -> FloatArray:
    """Matrix of eq. (4.2) mapping body rates (p, q, r) to Euler-angle rates.

    Args:
        roll: phi [rad].
        pitch: theta [rad]; singular at +-90 deg.

    Returns:
        Shape ``(3, 3)``.
    """
    sf, cf = math.sin(roll), math.cos(roll)
    tt, ct = math.tan(pitch), math.cos(pitch)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def quaternion_to_matrix(q: ArrayLike) -> FloatArray:
    """Rotation matrix of a unit quaternion in PyBullet order ``(x, y, z, w)``.

    Args:
        q: Quaternion, shape ``(4,)``.

    Returns:
        Shape ``(3, 3)``.
    """
    x, y, z, w = (float(c) for c in np.asarray(q, dtype=np.float64))
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(rotation: ArrayLike) -> FloatArray:
    """Unit quaternion ``(x, y, z, w)`` of a rotation matrix (Shepperd's method).

    Args:
        rotation: Shape ``(3, 3)``.

    Returns:
        Shape ``(4,)`` with ``w >= 0``.
    """
    m = np.asarray(rotation, dtype=np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s
    q = np.array([x, y, z, w])
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def bullet_quaternion_to_ned_rotation(q: ArrayLike) -> FloatArray:
    """Body(FRD)-to-NED rotation from a PyBullet base orientation (FLU-to-world).

    Args:
        q: PyBullet quaternion ``(x, y, z, w)``, shape ``(4,)``.

    Returns:
        Shape ``(3, 3)``.
    """
    return C_FLIP @ quaternion_to_matrix(q) @ C_FLIP


def ned_rotation_to_bullet_quaternion(rotation: ArrayLike) -> FloatArray:
    """PyBullet base orientation for a body(FRD)-to-NED rotation.

    Args:
        rotation: Shape ``(3, 3)``.

    Returns:
        Quaternion ``(x, y, z, w)``, shape ``(4,)``.
    """
    return matrix_to_quaternion(C_FLIP @ np.asarray(rotation, dtype=np.float64) @ C_FLIP)


def euler_to_bullet_quaternion(roll: float, pitch: float, yaw: float) -> FloatArray:
    """PyBullet base orientation for thesis Euler angles.

    Args:
        roll: phi [rad].
        pitch: theta [rad].
        yaw: psi [rad].

    Returns:
        Quaternion ``(x, y, z, w)``, shape ``(4,)``.
    """
    return ned_rotation_to_bullet_quaternion(euler_to_rotation(roll, pitch, yaw))


class BodyKinematics(NamedTuple):
    """A PyBullet base's state in the thesis frames, as plain floats (the physics hot path).

    :func:`bullet_to_ned_kinematics` builds it once per physics sub-step; the airframes compute
    their wrench from it without NumPy (:meth:`uav_envs.vehicles.base.Airframe.substep`).

    Attributes:
        position: NED position of the CG ``(n, e, d)`` [m].
        velocity: NED velocity ``(v_n, v_e, v_d)`` [m/s].
        rotation: Body(FRD)-to-NED rotation ``R`` of eq. (4.1), row-major, 9 entries.
        euler: Roll, pitch, yaw ``(phi, theta, psi)`` [rad].
        body_rates: Body rates ``(p, q, r)`` [rad/s].
    """

    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    rotation: tuple[float, float, float, float, float, float, float, float, float]
    euler: tuple[float, float, float]
    body_rates: tuple[float, float, float]


def bullet_to_ned_kinematics(
    position: Sequence[float], quaternion: Sequence[float], linear: Sequence[float], angular: Sequence[float]
) -> BodyKinematics:
    """Convert PyBullet's base pose and velocity tuples to NED/FRD, in scalar arithmetic.

    The same numbers as :func:`uav_envs.state.read_state`, without NumPy: PyBullet's
    FLU-to-world rotation ``B`` (from the quaternion) gives ``R = C B C``, the body rates are
    ``R^T omega_ned`` and the Euler angles follow :func:`rotation_to_euler`.

    Args:
        position: PyBullet base position (z-up world) [m], 3 entries.
        quaternion: PyBullet base orientation ``(x, y, z, w)``.
        linear: PyBullet linear velocity (z-up world) [m/s], 3 entries.
        angular: PyBullet angular velocity (z-up world) [rad/s], 3 entries.
    """
    qx, qy, qz, qw = quaternion
    b00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    b01 = 2.0 * (qx * qy - qz * qw)
    b02 = 2.0 * (qx * qz + qy * qw)
    b10 = 2.0 * (qx * qy + qz * qw)
    b11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    b12 = 2.0 * (qy * qz - qx * qw)
    b20 = 2.0 * (qx * qz - qy * qw)
    b21 = 2.0 * (qy * qz + qx * qw)
    b22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    # R = C B C with C = diag(1, -1, -1): the entries off the first row and column change sign.
    r10, r20, r01, r02 = -b10, -b20, -b01, -b02
    on, oe, od = angular[0], -angular[1], -angular[2]
    p_rate = b00 * on + r10 * oe + r20 * od
    q_rate = r01 * on + b11 * oe + b21 * od
    r_rate = r02 * on + b12 * oe + b22 * od
    theta = -math.asin(1.0 if r20 > 1.0 else -1.0 if r20 < -1.0 else r20)
    return BodyKinematics(
        (position[0], -position[1], -position[2]),
        (linear[0], -linear[1], -linear[2]),
        (b00, r01, r02, r10, b11, b12, r20, b21, b22),
        (math.atan2(b21, b22), theta, math.atan2(r10, b00)),
        (p_rate, q_rate, r_rate),
    )


def frd_to_bullet_world(
    rotation: Sequence[float], x: float, y: float, z: float
) -> tuple[float, float, float]:
    """A body (FRD) vector in PyBullet's z-up world frame, ``C R v``, in scalar arithmetic.

    Args:
        rotation: Body-to-NED rotation ``R`` of eq. (4.1), row-major, 9 entries.
        x: Forward component.
        y: Right component.
        z: Down component.

    Returns:
        The vector in PyBullet's world frame (the force or torque that ``applyExternalForce``
        takes with ``WORLD_FRAME``).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation
    return (
        r00 * x + r01 * y + r02 * z,
        -r10 * x - r11 * y - r12 * z,
        -r20 * x - r21 * y - r22 * z,
    )
