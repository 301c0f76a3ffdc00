"""Floor plans: the YAML format, loading, validation, generation and ground truth.

>>> from uav_envs.maps import load_floor_plan
>>> plan = load_floor_plan("corner")
>>> plan.wall_lines(height=1.0).shape[1:]
(2, 2)
"""

from uav_envs.maps.generator import generate_floor_plan
from uav_envs.maps.geometry import Box, Cylinder, Solid
from uav_envs.maps.loader import dump_floor_plan, load_floor_plan, packaged_floor_plans, save_floor_plan
from uav_envs.maps.model import FloorPlan, MagneticZone, Opening, Pose, Wall
from uav_envs.maps.schema import MapError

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
    "dump_floor_plan",
    "generate_floor_plan",
    "load_floor_plan",
    "packaged_floor_plans",
    "save_floor_plan",
]
