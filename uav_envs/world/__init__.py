"""The simulated world: one PyBullet client, static map geometry, ray casting, contacts.

The world runs the physics (:meth:`World.advance`: the airframes' wrenches, PyBullet's
sub-steps, contacts, the specific force); :mod:`uav_envs.world.body` is its boundary with the
airframe models and :mod:`uav_envs.world.camera` renders camera images. PyBullet's z-up frame
stays inside this package (and the conversions of :mod:`uav_envs.frames`).
"""

from uav_envs.world.body import AirframeModel, CollisionCylinder
from uav_envs.world.raycast import BulletCaster, EmbreeCaster, MovingBoxes, RayCaster
from uav_envs.world.world import DEFAULT_PHYSICS_HZ, Contact, StepResult, World, WorldError

__all__ = [
    "DEFAULT_PHYSICS_HZ",
    "AirframeModel",
    "BulletCaster",
    "CollisionCylinder",
    "Contact",
    "EmbreeCaster",
    "MovingBoxes",
    "RayCaster",
    "StepResult",
    "World",
    "WorldError",
]
