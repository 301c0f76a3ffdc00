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

#: Registered ids -> (entry point, airframe, max_episode_steps at 50 Hz). A new airframe (its folder in
#: ``uav_envs/vehicles/`` and a line in ``uav_envs/vehicles/registry.py``) gets its ids here.
ENVIRONMENTS: dict[str, tuple[str, str, int]] = {
    "uav_envs/QuadHover-v0": ("uav_envs.envs.hover:HoverEnv", "quadrotor", 1500),
    "uav_envs/CoaxialHover-v0": ("uav_envs.envs.hover:HoverEnv", "coaxial", 1500),
    "uav_envs/QuadWallFollow-v0": ("uav_envs.envs.wall_follow:WallFollowEnv", "quadrotor", 12000),
    "uav_envs/CoaxialWallFollow-v0": ("uav_envs.envs.wall_follow:WallFollowEnv", "coaxial", 12000),
    "uav_envs/QuadWaypoints-v0": ("uav_envs.envs.waypoints:WaypointsEnv", "quadrotor", 4500),
    "uav_envs/CoaxialWaypoints-v0": ("uav_envs.envs.waypoints:WaypointsEnv", "coaxial", 4500),
    "uav_envs/QuadNavigate-v0": ("uav_envs.envs.navigate:NavigateEnv", "quadrotor", 3000),
    "uav_envs/CoaxialNavigate-v0": ("uav_envs.envs.navigate:NavigateEnv", "coaxial", 3000),
    "uav_envs/QuadSAFMC-v0": ("uav_envs.envs.safmc:SAFMCEnv", "quadrotor", 6000),
}


#: Defaults of a registered id beyond its airframe's own equipment. The coaxial flies the
#: 30 m hall with the 30 m scanner: with its own 4 m URG-04LX the hall leaves the motion along the
#: wall unobserved (thesis section 6.2.1: the 4 m laser suits classrooms, not large halls); pass
#: ``laser="URG-04LX"`` to fly it anyway.
EXTRA_KWARGS: dict[str, dict[str, object]] = {
    "uav_envs/CoaxialWallFollow-v0": {"laser": "UTM-30LX"},
    # The SAFMC 2013 mission flies with the second, vertical laser for height (section 9.2.2).
    "uav_envs/QuadSAFMC-v0": {"height_laser": True},
}


def _register() -> None:
    for env_id, (entry_point, airframe, steps) in ENVIRONMENTS.items():
        if env_id in gymnasium.registry:
            continue
        kwargs = {"airframe": airframe, **EXTRA_KWARGS.get(env_id, {})}
        # N vehicles in one process: gymnasium.make_vec(id, num_envs=N, vectorization_mode=
        # "vector_entry_point") builds uav_envs.vector's class of the same task (HoverEnv -> HoverVectorEnv).
        vector = f"uav_envs.vector.env:{entry_point.partition(':')[2].removesuffix('Env')}VectorEnv"
        gymnasium.register(
            id=env_id,
            entry_point=entry_point,
            vector_entry_point=vector,
            max_episode_steps=steps,
            kwargs=kwargs,
        )


_register()
