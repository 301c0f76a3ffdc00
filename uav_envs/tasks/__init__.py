"""Tasks: the start, the named reward terms, the task's own ending and success, per task.

:mod:`~uav_envs.tasks.hover` (corner hover, thesis 4.7 and 5.6), :mod:`~uav_envs.tasks.wall_follow`
(sections 4.7 and 7), :mod:`~uav_envs.tasks.waypoints` (section 5.6),
:mod:`~uav_envs.tasks.navigate` and :mod:`~uav_envs.tasks.safmc` (the SAFMC 2013 mission,
section 9.4); crashes are judged alike for all by :mod:`~uav_envs.tasks.crash`.
"""

from uav_envs.tasks.base import PlanUse, RewardWeights, StartState, StepContext, Task, TaskError
from uav_envs.tasks.hover import HoverTask, HoverWeights
from uav_envs.tasks.navigate import NavigateTask, NavigateWeights
from uav_envs.tasks.safmc import SAFMCTask, SAFMCWeights
from uav_envs.tasks.wall_follow import WallFollowTask, WallFollowWeights
from uav_envs.tasks.waypoints import WaypointTask, WaypointWeights

__all__ = [
    "HoverTask",
    "HoverWeights",
    "NavigateTask",
    "NavigateWeights",
    "PlanUse",
    "RewardWeights",
    "SAFMCTask",
    "SAFMCWeights",
    "StartState",
    "StepContext",
    "Task",
    "TaskError",
    "WallFollowTask",
    "WallFollowWeights",
    "WaypointTask",
    "WaypointWeights",
]
