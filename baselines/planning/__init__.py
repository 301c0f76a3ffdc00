"""Path planning from local laser information (chapter 7): the wall-following potential field."""

from baselines.planning.wall_following import (
    ALPHA,
    SIGMA_1,
    SIGMA_2,
    TARGET_DISTANCE,
    WallFollowingCommand,
    WallFollowingPlanner,
    attractive_force,
    heading_reference,
    repulsive_force,
    side_points,
    virtual_target,
)

__all__ = [
    "ALPHA",
    "SIGMA_1",
    "SIGMA_2",
    "TARGET_DISTANCE",
    "WallFollowingCommand",
    "WallFollowingPlanner",
    "attractive_force",
    "heading_reference",
    "repulsive_force",
    "side_points",
    "virtual_target",
]
