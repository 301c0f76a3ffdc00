"""The world-vehicle boundary: what the world needs of an airframe, and putting one on a body.

An airframe model is pure (it never sees PyBullet): the world spawns its body from its mass,
inertia and :class:`CollisionCylinder`, and each physics sub-step reads the body's state in the
thesis frames (:class:`~uav_envs.frames.BodyKinematics`), asks the model for its body wrench
(:meth:`AirframeModel.substep`) and applies it in PyBullet's z-up world. The helpers here are
what :class:`~uav_envs.world.World` runs; they also serve tests that drive a bare client.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from uav_envs.frames import (
    C_FLIP,
    BodyKinematics,
    FloatArray,
    bullet_to_ned_kinematics,
    euler_to_bullet_quaternion,
    frd_to_bullet_world,
)
from uav_envs.state import VehicleState

#: A body wrench: FRD force ``(f_x, f_y, f_z)`` [N] then torque ``(m_x, m_y, m_z)`` [N m].
Wrench = tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class CollisionCylinder:
    """A vehicle's collision shape: a cylinder along the body ``z`` axis.

    Attributes:
        radius: [m].
        height: Length along body ``z`` [m].
        centre_above_cg: Height of the cylinder's centre above the CG (against body ``z``) [m].
    """

    radius: float
    height: float
    centre_above_cg: float = 0.0


class AirframeModel(Protocol):
    """What the world needs of an airframe (:class:`uav_envs.vehicles.base.Airframe` has it)."""

    @property
    def mass(self) -> float:
        """Take-off mass [kg]."""
        ...

    @property
    def inertia(self) -> FloatArray:
        """Principal moments of inertia ``(J_xx, J_yy, J_zz)`` [kg m^2], shape ``(3,)``."""
        ...

    @property
    def collision(self) -> CollisionCylinder:
        """The body's collision shape."""
        ...

    def substep(self, kinematics: BodyKinematics, dt: float, wind_ned: FloatArray | None = None) -> Wrench:
        """This sub-step's body wrench; integrates the model's internal states by ``dt`` [s]."""
        ...


def spawn_body(client: Any, airframe: AirframeModel, position: ArrayLike, euler: ArrayLike) -> int:
    """Create a vehicle body with the airframe's real mass, inertia and collision shape.

    Args:
        client: A ``BulletClient`` (or the world's shape-caching wrapper of one).
        airframe: The model.
        position: NED position of the CG [m], shape ``(3,)``.
        euler: Roll, pitch, yaw [rad], shape ``(3,)``.

    Returns:
        The PyBullet body id.
    """
    c = airframe.collision
    extra: dict[str, Any] = {}
    if c.centre_above_cg != 0.0:
        # PyBullet's body frame is forward-left-up: +z is above the CG.
        extra["collisionFramePosition"] = [0.0, 0.0, c.centre_above_cg]
    shape = int(client.createCollisionShape(client.GEOM_CYLINDER, radius=c.radius, height=c.height, **extra))
    e = np.asarray(euler, dtype=np.float64)
    body = client.createMultiBody(
        baseMass=airframe.mass,
        baseCollisionShapeIndex=shape,
        basePosition=(C_FLIP @ np.asarray(position, dtype=np.float64)).tolist(),
        baseOrientation=euler_to_bullet_quaternion(*e).tolist(),
    )
    # FLU principal axes coincide with FRD ones up to sign, so the diagonal is unchanged. No
    # artificial damping: drag belongs to the vehicle models.
    client.changeDynamics(
        body,
        -1,
        localInertiaDiagonal=airframe.inertia.tolist(),
        linearDamping=0.0,
        angularDamping=0.0,
    )
    return int(body)


def push_wrench(
    client: Any, body: int, airframe: AirframeModel, dt: float, wind_ned: FloatArray | None = None
) -> BodyKinematics:
    """One sub-step of the airframe on its body: read the state, compute and apply the wrench.

    Call before ``stepSimulation``. The force and torque are applied at the CG in PyBullet's
    world frame; ``tests/vehicles/test_pybullet_frames.py`` checks the result against PyBullet's
    own ``LINK_FRAME`` application of the body wrench.

    Args:
        client: A ``BulletClient``.
        body: The vehicle's body.
        airframe: Its model.
        dt: Physics sub-step [s].
        wind_ned: Air velocity over the ground, NED [m/s], shape ``(3,)``.

    Returns:
        The kinematics the wrench was computed from.
    """
    pos, quat = client.getBasePositionAndOrientation(body)
    lin, ang = client.getBaseVelocity(body)
    kin = bullet_to_ned_kinematics(pos, quat, lin, ang)
    fx, fy, fz, mx, my, mz = airframe.substep(kin, dt, wind_ned)
    rot = kin.rotation
    frame = client.WORLD_FRAME
    client.applyExternalForce(body, -1, frd_to_bullet_world(rot, fx, fy, fz), pos, frame)
    client.applyExternalTorque(body, -1, frd_to_bullet_world(rot, mx, my, mz), frame)
    return kin


def kinematics_state(kin: BodyKinematics) -> VehicleState:
    """The :class:`~uav_envs.state.VehicleState` of :class:`~uav_envs.frames.BodyKinematics`."""
    return VehicleState(
        position=np.array(kin.position),
        velocity=np.array(kin.velocity),
        euler=np.array(kin.euler),
        body_rates=np.array(kin.body_rates),
        rotation=np.array(kin.rotation).reshape(3, 3),
    )


__all__ = ["AirframeModel", "CollisionCylinder", "Wrench", "kinematics_state", "push_wrench", "spawn_body"]
