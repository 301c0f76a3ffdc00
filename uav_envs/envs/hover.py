"""Corner hover environments: ``uav_envs/QuadHover-v0`` and ``uav_envs/CoaxialHover-v0``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from uav_envs.envs import spec
from uav_envs.envs.base import UavEnv, common_keywords, constructor_keywords
from uav_envs.maps import FloorPlan
from uav_envs.tasks.hover import HoverTask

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

{spec.INFO.format(success=", ``is_success``")}

    ## Arguments

    ``gymnasium.make("uav_envs/QuadHover-v0", **kwargs)`` forwards these keywords:

{spec.COMMON_ARGUMENTS.format(plan="corner")}
    position_weight, velocity_weight, attitude_weight, action_weight, alive_bonus,
        crash_penalty: The reward weights above (>= 0).
    success_radius: Radius of success [m].

{spec.ERRORS}

    ## Version History

{spec.VERSION_HISTORY}
    """

    def __init__(
        self,
        airframe: str = "quadrotor",
        floor_plan: str | Path | FloorPlan = "corner",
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
        position_weight: float = 1.0,
        velocity_weight: float = 0.2,
        attitude_weight: float = 0.5,
        action_weight: float = 0.01,
        alive_bonus: float = 2.0,
        crash_penalty: float = 50.0,
        success_radius: float = 0.5,
    ) -> None:
        kwargs = constructor_keywords(locals())
        task = HoverTask(
            position_weight=position_weight,
            velocity_weight=velocity_weight,
            attitude_weight=attitude_weight,
            action_weight=action_weight,
            alive_bonus=alive_bonus,
            crash_penalty=crash_penalty,
            success_radius=success_radius,
        )
        super().__init__(task, kwargs, **common_keywords(kwargs))
