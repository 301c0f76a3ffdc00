"""uav-envs: Gymnasium environments for indoor UAV navigation.

Importing the package registers the environments under the ``uav_envs`` namespace (entry points
are strings, so the simulator itself is imported only by ``gymnasium.make``):

>>> import gymnasium
>>> import uav_envs
>>> sorted(i for i in gymnasium.registry if i.startswith("uav_envs/"))[:2]
['uav_envs/CoaxialHover-v0', 'uav_envs/CoaxialNavigate-v0']
"""

from __future__ import annotations

import gymnasium

__version__ = "0.1.0"

#: Registered ids -> (entry point, airframe, max_episode_steps at 50 Hz).
ENVIRONMENTS: dict[str, tuple[str, str, int]] = {
    "uav_envs/QuadHover-v0": ("uav_envs.envs.hover:HoverEnv", "quadrotor", 1500),
    "uav_envs/CoaxialHover-v0": ("uav_envs.envs.hover:HoverEnv", "coaxial", 1500),
    "uav_envs/QuadWallFollow-v0": ("uav_envs.envs.wall_follow:WallFollowEnv", "quadrotor", 12000),
    "uav_envs/CoaxialWallFollow-v0": ("uav_envs.envs.wall_follow:WallFollowEnv", "coaxial", 12000),
    "uav_envs/QuadWaypoints-v0": ("uav_envs.envs.waypoints:WaypointsEnv", "quadrotor", 4500),
    "uav_envs/QuadNavigate-v0": ("uav_envs.envs.navigate:NavigateEnv", "quadrotor", 3000),
    "uav_envs/CoaxialNavigate-v0": ("uav_envs.envs.navigate:NavigateEnv", "coaxial", 3000),
}


def _register() -> None:
    for env_id, (entry_point, airframe, steps) in ENVIRONMENTS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id, entry_point=entry_point, max_episode_steps=steps, kwargs={"airframe": airframe}
        )


_register()
