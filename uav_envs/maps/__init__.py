"""Floor plans: the YAML format, loading, validation, generation and ground truth.

>>> from uav_envs.maps import load_floor_plan
>>> plan = load_floor_plan("corner")
>>> plan.wall_lines(height=1.0).shape[1:]
(2, 2)
"""

from uav_envs.maps.geometry import Box, Cylinder, Solid
from uav_envs.maps.loader import load_floor_plan, packaged_floor_plans
from uav_envs.maps.plan import FloorPlan, MagneticZone, MapError, Opening, Pose, Wall

__all__ = [
    "Box",
    "Cylinder",
    "FloorPlan",
    "MagneticZone",
    "MapError",
    "Opening",
    "Pose",
    "Solid",
    "Wall",
    "load_floor_plan",
    "packaged_floor_plans",
]
