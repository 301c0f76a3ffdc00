"""Tasks: the start, the named reward terms, the task's own ending and success, per task.

:mod:`~uav_envs.tasks.hover` (corner hover, thesis 4.7 and 5.6), :mod:`~uav_envs.tasks.wall_follow`
(sections 4.7 and 7), :mod:`~uav_envs.tasks.waypoints` (section 5.6) and
:mod:`~uav_envs.tasks.navigate`; crashes are judged alike for all by :mod:`~uav_envs.tasks.crash`.
"""

from uav_envs.tasks.base import StartState, StepContext, Task, TaskError
from uav_envs.tasks.hover import HoverTask
from uav_envs.tasks.navigate import NavigateTask
from uav_envs.tasks.wall_follow import WallFollowTask
from uav_envs.tasks.waypoints import WaypointTask

__all__ = [
    "HoverTask",
    "NavigateTask",
    "StartState",
    "StepContext",
    "Task",
    "TaskError",
    "WallFollowTask",
    "WaypointTask",
]
