"""Wall-following environments: ``uav_envs/QuadWallFollow-v0`` and ``uav_envs/CoaxialWallFollow-v0``."""

from __future__ import annotations

from pathlib import Path

from uav_envs.envs import config, spec
from uav_envs.envs.base import UavEnv
from uav_envs.maps import FloorPlan, load_floor_plan
from uav_envs.maps.routes import RouteError, with_wall_loop
from uav_envs.tasks.wall_follow import WallFollowTask, WallFollowWeights

#: Time limit of the registered ids [steps at 50 Hz].
MAX_EPISODE_STEPS = 12000


class WallFollowEnv(UavEnv):
    __doc__ = f"""Fly along the wall on the left at 1.4 m and a set speed (thesis sections 4.7 and 7).

    ## Description

    The wall-following flight of section 4.7 (1.4 m from the left wall, tracked within about
    +-0.5 m) and the planner of chapter 7 (Figs. 7.7-7.14: avoid a pillar, turn at a frontal
    wall, go round a protruding corner). The default plan ``hall_pillars`` is a 30 m x 20 m hall
    with two rows of pillars, a steel column 3 m out from the west wall and a block with a
    protruding corner; the reference is its ``wall_loop`` path, 1.4 m from the walls at 1 m, all
    the way round with the wall on the left. There is no goal observation: the vehicle has to
    find the wall with its laser.

    ## Action Space

{spec.ACTION_SPACE}

    ## Observation Space

{spec.OBSERVATION_SPACE}

    ## Rewards

    A sum of named terms (each also ``info["reward_<term>"]``), per step of ``dt`` seconds, with
    ``s`` the arc length along the path and ``d`` the offset from it:
    ``alive = alive_bonus dt``; ``progress = progress_weight (s - s_prev)``;
    ``speed = -speed_weight |v_path - target_speed| dt``; ``offset = -offset_weight |d| dt``;
    ``height = -height_weight |h - h_path| dt``; ``heading = -heading_weight (1 - cos(psi -
    psi_path)) dt``; ``action = -action_weight |a - a_prev|^2``; ``crash = -crash_penalty``
    (see :mod:`uav_envs.tasks.wall_follow`).

    ## Starting State

    The plan's ``wall_follow`` pose (1.4 m from the west wall, facing north along it), perturbed
    uniformly by up to 0.2 m and 0.2 rad; level, at rest, at the airframe's hover trim. A
    ``floor_plan`` with neither a ``wall_loop`` path nor a ``wall_follow`` start (a generated plan,
    a plan of your own) gets both from :func:`uav_envs.maps.routes.with_wall_loop`: the boundary of
    its free space at 1 m eroded by 1.4 m, the structure on the left, the start on its longest
    straight piece.

    ## Episode End

{spec.episode_end(", and when the loop is completed", MAX_EPISODE_STEPS)}

    ``info["is_success"]``: the loop has been completed.

{spec.INFO.format(success=", ``is_success`` (False on a step that crashed or left the bounds)")}

    ## Arguments

    ``gymnasium.make("uav_envs/QuadWallFollow-v0", **kwargs)`` forwards these keywords:

{spec.common_arguments("hall_pillars")}
    target_speed: Speed to hold along the wall [m/s] (default 0.5).

    ``uav_envs/CoaxialWallFollow-v0`` is registered with ``laser="UTM-30LX"`` (1081 beams,
    mounted upside down) instead of the coaxial's own URG-04LX: in the 30 m hall the 4 m scanner
    sees only the wall beside it and leaves the motion along the wall unobserved (thesis section
    6.2.1). Pass ``laser="URG-04LX"`` for the coaxial's own scanner.
{spec.weight_arguments(WallFollowWeights)}

{spec.ERRORS}

    ## Version History

{spec.VERSION_HISTORY}
    """

    weights_type = WallFollowWeights
    default_floor_plan = "hall_pillars"

    def initial_plan(self, floor_plan: str | Path | FloorPlan | None) -> str | Path | FloorPlan:
        """The ``floor_plan`` keyword's plan, with a route laid where it has none (class docstring).

        A plan with only one of the ``wall_loop`` path and the ``wall_follow`` start is kept as it
        is (the task refuses it, naming the part it lacks).

        Raises:
            EnvConfigError: For ``None``, or a plan in which no route can be laid.
        """
        given = super().initial_plan(floor_plan)
        plan = given if isinstance(given, FloorPlan) else load_floor_plan(given)
        if "wall_loop" in plan.waypoints or "wall_follow" in plan.starts:
            return plan
        try:
            return with_wall_loop(plan, height=1.0)
        except RouteError as exc:
            raise config.EnvConfigError(
                f"floor plan {plan.source}: no wall_loop path and wall_follow start, "
                f"and none can be laid ({exc})"
            ) from None

    def make_task(self, weights: WallFollowWeights, *, target_speed: float = 0.5) -> WallFollowTask:
        """The wall-following task (:class:`~uav_envs.tasks.wall_follow.WallFollowTask`)."""
        return WallFollowTask(weights, target_speed=target_speed)
