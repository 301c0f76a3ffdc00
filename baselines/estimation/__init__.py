"""State estimation (thesis sections 3.6, 4.6 and 6.1): Kalman filter, tilt filter, wall-based estimate."""

from baselines.estimation.position_velocity import PositionVelocityFilter, baro_height
from baselines.estimation.samples import new_sample
from baselines.estimation.tilt import TiltFilter
from baselines.estimation.wall_state import Estimate, WallStateEstimator

__all__ = [
    "Estimate",
    "PositionVelocityFilter",
    "TiltFilter",
    "WallStateEstimator",
    "baro_height",
    "new_sample",
]
