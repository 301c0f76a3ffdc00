"""Vector environments: N vehicles of one id in one process (``gymnasium.make_vec``).

Every registered id has a ``vector_entry_point`` here, so that
``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` builds a
:class:`UavVectorEnv` (see :mod:`uav_envs.vector.env` for the semantics).
"""

from uav_envs.vector.env import (
    HoverVectorEnv,
    NavigateVectorEnv,
    SAFMCVectorEnv,
    UavVectorEnv,
    WallFollowVectorEnv,
    WaypointsVectorEnv,
)
from uav_envs.vector.info import InfoBatcher, merge_infos
from uav_envs.vector.training import TrainingVectorEnv, make_training_vector_env

__all__ = [
    "HoverVectorEnv",
    "InfoBatcher",
    "NavigateVectorEnv",
    "SAFMCVectorEnv",
    "TrainingVectorEnv",
    "UavVectorEnv",
    "WallFollowVectorEnv",
    "WaypointsVectorEnv",
    "make_training_vector_env",
    "merge_infos",
]
