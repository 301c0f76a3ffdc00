"""Waypoint flight environments: ``uav_envs/QuadWaypoints-v0`` and ``uav_envs/CoaxialWaypoints-v0``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from uav_envs.envs import spec
from uav_envs.envs.base import UavEnv, common_keywords, constructor_keywords
from uav_envs.maps import FloorPlan
from uav_envs.tasks.waypoints import WaypointTask

#: Time limit of the registered id [steps at 50 Hz].
MAX_EPISODE_STEPS = 4500


class WaypointsEnv(UavEnv):
    __doc__ = f"""Fly a rectangular waypoint path at constant height (thesis section 5.6).

    ## Description

    The quadrotor's waypoint test of section 5.6 (Figs. 5.12-5.13): a rectangle in the
    horizontal plane with the height held constant. The default plan ``lab_room`` is a 9 m x
    7 m classroom; its ``rectangle`` path runs round the tables at 1 m (20.2 m in all). The
    vehicle starts at the first waypoint; the goal is the next waypoint not yet reached; a
    waypoint counts within ``reach_radius`` (0.3 m).

    ## Action Space

{spec.ACTION_SPACE}

    ## Observation Space

{spec.OBSERVATION_SPACE}
{spec.GOAL_ENTRY.format(what="the current waypoint")}

    ## Rewards

    A sum of named terms (each also ``info["reward_<term>"]``), per step of ``dt`` seconds, with
    ``D`` the distance to the current waypoint: ``alive = alive_bonus dt``;
    ``progress = progress_weight (D_prev - D)``; ``height = -height_weight |h - h_ref| dt``;
    ``waypoint = waypoint_bonus`` when one is reached; ``action = -action_weight |a - a_prev|^2``;
    ``crash = -crash_penalty`` (see :mod:`uav_envs.tasks.waypoints`).

    ## Starting State

    The first waypoint, facing the second, perturbed uniformly by up to 0.2 m horizontally and
    0.2 rad in heading; level, at rest, at the airframe's hover trim.

    ## Episode End

{spec.episode_end(", and when the last waypoint is reached", MAX_EPISODE_STEPS)}

    ``info["is_success"]``: every waypoint reached, in order.

{spec.INFO.format(success=", ``is_success``")}

    ## Arguments

    ``gymnasium.make("uav_envs/QuadWaypoints-v0", **kwargs)`` (and the coaxial id) forwards these
    keywords:

{spec.COMMON_ARGUMENTS.format(plan="lab_room")}
    path: Name of the plan's waypoint path (default ``"rectangle"``).
    reach_radius: Distance at which a waypoint is reached [m].
    progress_weight, height_weight, waypoint_bonus, action_weight, alive_bonus, crash_penalty:
        The reward weights above (>= 0).

{spec.ERRORS}

    ## Version History

{spec.VERSION_HISTORY}
    """

    def __init__(
        self,
        airframe: str = "quadrotor",
        floor_plan: str | Path | FloorPlan = "lab_room",
        laser: str | None = "default",
        camera: str | None = None,
        imu: str = "default",
        height_laser: bool = False,
        noise: bool | float = True,
        wind: float = 0.0,
        domain_randomization: Any = False,
        control_hz: float = 50.0,
        physics_hz: float | None = None,
        render_mode: str | None = None,
        path: str = "rectangle",
        reach_radius: float = 0.3,
        progress_weight: float = 1.0,
        height_weight: float = 1.0,
        waypoint_bonus: float = 10.0,
        action_weight: float = 0.01,
        alive_bonus: float = 0.5,
        crash_penalty: float = 50.0,
    ) -> None:
        kwargs = constructor_keywords(locals())
        task = WaypointTask(
            path=path,
            reach_radius=reach_radius,
            progress_weight=progress_weight,
            height_weight=height_weight,
            waypoint_bonus=waypoint_bonus,
            action_weight=action_weight,
            alive_bonus=alive_bonus,
            crash_penalty=crash_penalty,
        )
        super().__init__(task, kwargs, **common_keywords(kwargs))
