"""Gymnasium wrappers that give learned policies the classical stack's outputs (see ``docs/wrappers.md``).

- :mod:`~baselines.wrappers.velocity_command`: actions as velocity references and yaw rate
  (:class:`OracleVelocityCommand`) or position offsets (:class:`OraclePositionCommand`), flown by
  the thesis's outer loops on the ground-truth state;
- :mod:`~baselines.wrappers.laser_features`: the laser scan as sector minima, lines and corners
  (:class:`LaserFeatures`).
"""

from baselines.wrappers.laser_features import LaserFeatures, sector_bounds, sector_minima
from baselines.wrappers.velocity_command import OraclePositionCommand, OracleVelocityCommand

__all__ = [
    "LaserFeatures",
    "OraclePositionCommand",
    "OracleVelocityCommand",
    "sector_bounds",
    "sector_minima",
]
