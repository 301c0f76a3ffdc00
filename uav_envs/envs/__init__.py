"""The task environments (``gymnasium.Env`` classes) and the parts they share.

Importing this package imports the simulator; ``import uav_envs`` alone only registers the ids.
"""

from uav_envs.envs.base import UavEnv
from uav_envs.envs.config import EnvConfigError
from uav_envs.envs.hover import HoverEnv
from uav_envs.envs.navigate import NavigateEnv
from uav_envs.envs.safmc import PayloadReleaseAction, SAFMCEnv
from uav_envs.envs.wall_follow import WallFollowEnv
from uav_envs.envs.waypoints import WaypointsEnv

__all__ = [
    "EnvConfigError",
    "HoverEnv",
    "NavigateEnv",
    "PayloadReleaseAction",
    "SAFMCEnv",
    "UavEnv",
    "WallFollowEnv",
    "WaypointsEnv",
]
