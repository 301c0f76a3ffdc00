"""Waypoint flight environments: ``uav_envs/QuadWaypoints-v0`` and ``uav_envs/CoaxialWaypoints-v0``."""

from __future__ import annotations

from uav_envs.envs import spec
from uav_envs.envs.base import UavEnv
from uav_envs.tasks.waypoints import WaypointTask, WaypointWeights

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

{spec.INFO.format(success=", ``is_success`` (False on a step that crashed or left the bounds)")}

    ## Arguments

    ``gymnasium.make("uav_envs/QuadWaypoints-v0", **kwargs)`` (and the coaxial id) forwards these
    keywords:

{spec.common_arguments("lab_room")}
    path: Name of the plan's waypoint path (default ``"rectangle"``).
    reach_radius: Distance at which a waypoint is reached [m].
{spec.weight_arguments(WaypointWeights)}

{spec.ERRORS}

    ## Version History

{spec.VERSION_HISTORY}
    """

    weights_type = WaypointWeights
    default_floor_plan = "lab_room"

    def make_task(
        self, weights: WaypointWeights, *, path: str = "rectangle", reach_radius: float = 0.3
    ) -> WaypointTask:
        """The waypoint task (:class:`~uav_envs.tasks.waypoints.WaypointTask`)."""
        return WaypointTask(weights, path=path, reach_radius=reach_radius)
