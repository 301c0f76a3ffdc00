"""Gymnasium wrappers that give learned policies the classical stack's outputs (see ``docs/wrappers.md``).

- :mod:`~baselines.wrappers.velocity_command`: actions as velocity references and yaw rate
  (:class:`OracleVelocityCommand`) or position offsets (:class:`OraclePositionCommand`), flown by
  the thesis's outer loops on the ground-truth state, or on the corner-hover agents' sensor-only
  estimate (:class:`EstimatedVelocityCommand`, :class:`EstimatedPositionCommand`);
- :mod:`~baselines.wrappers.laser_features`: the laser scan as sector minima, lines and corners
  (:class:`LaserFeatures`);
- :mod:`~baselines.wrappers.observation_delta`: per-step changes of Dict entries
  (:class:`ObservationDelta`), as the policies of ``train/`` see them;
- :mod:`~baselines.wrappers.estimated_state`: the sensor-only state estimates as observations: the
  corner-hover agent's (:class:`CornerEstimatedState`) and, with its standard deviations, the
  known-map estimate the sensor-only Navigate agents fly on (:class:`MapEstimatedState`, for the
  Waypoints, WallFollow and Navigate tasks) and the laser-odometry estimate of the sensor-only
  wall followers, in the episode's odometry frame (:class:`OdometryEstimatedState`, any task).
"""

from baselines.wrappers.estimated_state import CornerEstimatedState, MapEstimatedState, OdometryEstimatedState
from baselines.wrappers.laser_features import LaserFeatures, sector_bounds, sector_minima
from baselines.wrappers.observation_delta import ObservationDelta
from baselines.wrappers.velocity_command import (
    EstimatedPositionCommand,
    EstimatedVelocityCommand,
    OraclePositionCommand,
    OracleVelocityCommand,
)

__all__ = [
    "CornerEstimatedState",
    "EstimatedPositionCommand",
    "EstimatedVelocityCommand",
    "LaserFeatures",
    "MapEstimatedState",
    "ObservationDelta",
    "OdometryEstimatedState",
    "OraclePositionCommand",
    "OracleVelocityCommand",
    "sector_bounds",
    "sector_minima",
]
