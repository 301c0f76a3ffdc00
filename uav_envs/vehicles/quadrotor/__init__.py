"""The quadrotor with its stabilising inner loop, chapter 5."""

from uav_envs.vehicles.quadrotor.model import (
    DEFAULT_PARAMS_FILE,
    DEFAULT_PHYSICS_HZ,
    AttitudeLoop,
    Quadrotor,
    QuadrotorParams,
    Scales,
    design_attitude_loop,
    load_quadrotor_params,
)

__all__ = [
    "DEFAULT_PARAMS_FILE",
    "DEFAULT_PHYSICS_HZ",
    "AttitudeLoop",
    "Quadrotor",
    "QuadrotorParams",
    "Scales",
    "design_attitude_loop",
    "load_quadrotor_params",
]
