"""The coaxial helicopter of chapter 4."""

from uav_envs.vehicles.coaxial.model import (
    COLLISION_CENTRE_ABOVE_CG,
    COLLISION_HEIGHT,
    DEFAULT_PARAMS_FILE,
    DEFAULT_PHYSICS_HZ,
    CoaxialHelicopter,
    CoaxialParams,
    load_coaxial_params,
)

__all__ = [
    "COLLISION_CENTRE_ABOVE_CG",
    "COLLISION_HEIGHT",
    "DEFAULT_PARAMS_FILE",
    "DEFAULT_PHYSICS_HZ",
    "CoaxialHelicopter",
    "CoaxialParams",
    "load_coaxial_params",
]
