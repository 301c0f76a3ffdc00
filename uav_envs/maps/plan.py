"""The floor-plan names under their former import path.

The code lives in :mod:`uav_envs.maps.model` (:class:`FloorPlan` and its parts),
:mod:`uav_envs.maps.schema` (the YAML format and :class:`MapError`) and
:mod:`uav_envs.maps.compile` (the solids a plan compiles to); new code imports from
:mod:`uav_envs.maps` or from those modules.
"""

from uav_envs.maps.compile import FLOOR_MARGIN, FLOOR_THICKNESS
from uav_envs.maps.model import FloorPlan, MagneticZone, Opening, Pose, Wall
from uav_envs.maps.schema import WALL_ANGLE_TOL_DEG, MapError

__all__ = [
    "FLOOR_MARGIN",
    "FLOOR_THICKNESS",
    "WALL_ANGLE_TOL_DEG",
    "FloorPlan",
    "MagneticZone",
    "MapError",
    "Opening",
    "Pose",
    "Wall",
]
