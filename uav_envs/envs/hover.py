"""Corner hover environments: ``uav_envs/QuadHover-v0`` and ``uav_envs/CoaxialHover-v0``."""

from __future__ import annotations

from uav_envs.envs import spec
from uav_envs.envs.base import UavEnv
from uav_envs.tasks.hover import HoverTask, HoverWeights

#: Time limit of the registered ids [steps at 50 Hz].
MAX_EPISODE_STEPS = 1500


class HoverEnv(UavEnv):
    __doc__ = f"""Hold a point 2 m from two perpendicular walls (thesis sections 4.7 and 5.6).

    ## Description

    The thesis's first indoor flight test: the vehicle hovers in the corner of two walls, 2 m
    from each, the coaxial helicopter "more or less within a 0.5 m circle" with its largest
    excursion from a gust reflected off a wall (4.7), the quadrotor more tightly (5.6). The
    default plan is ``corner`` (walls along ``x = 0`` and ``y = 0``), start ``hover``, goal
    ``hover_point`` at ``(2, 2)``, 1 m up.

    ## Action Space

{spec.ACTION_SPACE}

    ## Observation Space

{spec.OBSERVATION_SPACE}
{spec.GOAL_ENTRY.format(what="the hover point")}

    ## Rewards

    A sum of named terms (each also ``info["reward_<term>"]``), per step of ``dt`` seconds:
    ``alive = alive_bonus dt``; ``position = -position_weight |p - p_goal| dt``;
    ``velocity = -velocity_weight |v| dt``; ``attitude = -attitude_weight (roll^2 + pitch^2) dt``;
    ``action = -action_weight |a - a_prev|^2``; ``crash = -crash_penalty`` on the terminating
    crash or exit (see :mod:`uav_envs.tasks.hover`).

    ## Starting State

    The plan's ``hover`` pose, perturbed uniformly by up to 0.5 m horizontally, 0.25 m in height,
    0.3 rad in heading and 0.2 m/s in velocity per axis; level, at the airframe's hover trim.

    ## Episode End

{spec.episode_end("", MAX_EPISODE_STEPS)}

    ``info["is_success"]``: within ``success_radius`` (0.5 m) of the point horizontally and
    half of it in height.

{spec.INFO.format(success=", ``is_success`` (False on a step that crashed or left the bounds)")}

    ## Arguments

    ``gymnasium.make("uav_envs/QuadHover-v0", **kwargs)`` forwards these keywords:

{spec.common_arguments("corner")}
{spec.weight_arguments(HoverWeights)}
    success_radius: Radius of success [m].

{spec.ERRORS}

    ## Version History

{spec.VERSION_HISTORY}
    """

    weights_type = HoverWeights
    default_floor_plan = "corner"

    def make_task(self, weights: HoverWeights, *, success_radius: float = 0.5) -> HoverTask:
        """The corner hover task (:class:`~uav_envs.tasks.hover.HoverTask`)."""
        return HoverTask(weights, success_radius=success_radius)
