"""The rigid-body state of a vehicle in the thesis frames, and reading it from PyBullet."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_envs.frames import C_FLIP, FloatArray, bullet_quaternion_to_ned_rotation, rotation_to_euler


@dataclass(frozen=True)
class VehicleState:
    """Ground-truth kinematic state, NED world and FRD body frames, SI units.

    Attributes:
        position: NED position of the centre of gravity [m], shape ``(3,)``.
        velocity: NED velocity [m/s], shape ``(3,)``.
        euler: Roll, pitch, yaw [rad], shape ``(3,)``.
        body_rates: Body angular rates ``(p, q, r)`` [rad/s], shape ``(3,)``.
        rotation: Body-to-NED rotation matrix of eq. (4.1), shape ``(3, 3)``.
    """

    position: FloatArray
    velocity: FloatArray
    euler: FloatArray
    body_rates: FloatArray
    rotation: FloatArray

    @property
    def body_velocity(self) -> FloatArray:
        """Body-frame velocity ``(u, v, w)`` [m/s], shape ``(3,)``."""
        return self.rotation.T @ self.velocity

    @property
    def height(self) -> float:
        """Height of the centre of gravity above the floor (``-z``) [m]."""
        return float(-self.position[2])

    def as_info(self) -> dict[str, FloatArray]:
        """The ``info["state"]`` dictionary of the environments (docs/environments.md; copies)."""
        return {
            "position": self.position.copy(),
            "velocity": self.velocity.copy(),
            "euler": self.euler.copy(),
            "body_rates": self.body_rates.copy(),
        }

    @staticmethod
    def from_euler(
        position: Any = (0.0, 0.0, 0.0),
        euler: Any = (0.0, 0.0, 0.0),
        velocity: Any = (0.0, 0.0, 0.0),
        body_rates: Any = (0.0, 0.0, 0.0),
    ) -> VehicleState:
        """Build a state from Euler angles (the rotation matrix follows eq. (4.1))."""
        from uav_envs.frames import euler_to_rotation

        e = np.asarray(euler, dtype=np.float64)
        return VehicleState(
            position=np.asarray(position, dtype=np.float64).copy(),
            velocity=np.asarray(velocity, dtype=np.float64).copy(),
            euler=e.copy(),
            body_rates=np.asarray(body_rates, dtype=np.float64).copy(),
            rotation=euler_to_rotation(float(e[0]), float(e[1]), float(e[2])),
        )


def read_state(client: Any, body_id: int) -> VehicleState:
    """Read a PyBullet base's state and convert it to the thesis frames.

    Args:
        client: A ``pybullet_utils.bullet_client.BulletClient``.
        body_id: The body whose base is the vehicle (base frame at the CG).

    Returns:
        The state in NED/FRD.
    """
    pos, quat = client.getBasePositionAndOrientation(body_id)
    lin, ang = client.getBaseVelocity(body_id)
    rotation = bullet_quaternion_to_ned_rotation(quat)
    omega_ned = C_FLIP @ np.asarray(ang, dtype=np.float64)
    return VehicleState(
        position=C_FLIP @ np.asarray(pos, dtype=np.float64),
        velocity=C_FLIP @ np.asarray(lin, dtype=np.float64),
        euler=rotation_to_euler(rotation),
        body_rates=rotation.T @ omega_ned,
        rotation=rotation,
    )
