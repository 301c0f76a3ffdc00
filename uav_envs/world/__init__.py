"""The simulated world: one PyBullet client, static map geometry, ray casting, contacts."""

from uav_envs.world.raycast import BulletCaster, EmbreeCaster, MovingBoxes, RayCaster
from uav_envs.world.world import DEFAULT_PHYSICS_HZ, Contact, World, WorldError

__all__ = [
    "DEFAULT_PHYSICS_HZ",
    "BulletCaster",
    "Contact",
    "EmbreeCaster",
    "MovingBoxes",
    "RayCaster",
    "World",
    "WorldError",
]
