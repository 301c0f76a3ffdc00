"""Navigation environments: ``uav_envs/QuadNavigate-v0`` and ``uav_envs/CoaxialNavigate-v0``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from uav_envs.envs import spec
from uav_envs.envs.base import UavEnv, common_keywords, constructor_keywords
from uav_envs.envs.config import EnvConfigError
from uav_envs.maps import FloorPlan
from uav_envs.maps.generator import MAX_SIZE, generate_floor_plan
from uav_envs.tasks.navigate import NavigateTask
from uav_envs.world.scene import BoxShape

#: Time limit of the registered ids [steps at 50 Hz].
MAX_EPISODE_STEPS = 3000


class NavigateEnv(UavEnv):
    __doc__ = f"""Reach a goal through a floor plan that is new every episode.

    ## Description

    Point-to-point flight in an unknown building: at every reset a new plan is drawn by
    :func:`uav_envs.maps.generator.generate_floor_plan` (rooms off a corridor, doors, pillars,
    tables, shelves; 16 m x 12 m by default), seeded from the environment's generator, so a seed
    fixes the plan too. The goal lies in another room; it is observed relative to the vehicle,
    the way to it has to be found with the laser. Give ``floor_plan`` to fly a fixed plan
    instead (its first start and first goal).

    ## Action Space

{spec.ACTION_SPACE}

    ## Observation Space

{spec.OBSERVATION_SPACE}
{spec.GOAL_ENTRY.format(what="the goal point")}

    ## Rewards

    A sum of named terms (each also ``info["reward_<term>"]``), per step of ``dt`` seconds, with
    ``D`` the distance to the goal: ``alive = alive_bonus dt``;
    ``progress = progress_weight (D_prev - D)``; ``goal = goal_bonus`` when reached;
    ``action = -action_weight |a - a_prev|^2``; ``crash = -crash_penalty``
    (see :mod:`uav_envs.tasks.navigate`).

    ## Starting State

    The plan's start (free space, 1 m up) with a uniformly random heading; level, at rest, at
    the airframe's hover trim.

    ## Episode End

{spec.episode_end(", and when the goal is reached (within ``goal_radius``)", MAX_EPISODE_STEPS)}

    ``info["is_success"]``: the goal has been reached.

{spec.INFO.format(success=", ``is_success``")}

    A reset builds a new PyBullet world for the new plan (about a quarter of a second).

    ## Arguments

    ``gymnasium.make("uav_envs/QuadNavigate-v0", **kwargs)`` forwards these keywords:

{spec.COMMON_ARGUMENTS.format(plan=None)}
        ``None`` (the default here) draws a new plan every episode.
    plan_size: ``(north, east)`` extent of the generated plans [m] (default ``(16, 12)``).
    goal_radius: Distance at which the goal is reached [m].
    progress_weight, goal_bonus, action_weight, alive_bonus, crash_penalty: The reward weights
        above (>= 0).

{spec.ERRORS}

    ## Version History

{spec.VERSION_HISTORY}
    """

    # A new world is built every episode: GEOM_BOX shapes are freed with it, meshes are not.
    box_shape: BoxShape = "box"

    def __init__(
        self,
        airframe: str = "quadrotor",
        floor_plan: str | Path | FloorPlan | None = None,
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
        plan_size: tuple[float, float] = (16.0, 12.0),
        goal_radius: float = 0.5,
        progress_weight: float = 1.0,
        goal_bonus: float = 50.0,
        action_weight: float = 0.01,
        alive_bonus: float = 0.2,
        crash_penalty: float = 50.0,
    ) -> None:
        kwargs = constructor_keywords(locals())
        size = np.asarray(plan_size, dtype=np.float64)
        if (
            size.shape != (2,)
            or not np.all(np.isfinite(size))
            or not np.all((size >= 3.0) & (size <= MAX_SIZE))
        ):
            raise EnvConfigError(f"plan_size must be two sides in [3, {MAX_SIZE}] m, got {plan_size!r}")
        self.plan_size = (float(size[0]), float(size[1]))
        self.procedural = floor_plan is None
        task = NavigateTask(
            goal_radius=goal_radius,
            progress_weight=progress_weight,
            goal_bonus=goal_bonus,
            action_weight=action_weight,
            alive_bonus=alive_bonus,
            crash_penalty=crash_penalty,
        )
        first = generate_floor_plan(0, self.plan_size) if floor_plan is None else floor_plan
        super().__init__(task, kwargs, **common_keywords(kwargs, floor_plan=first))

    def _goal_bound(self, plan: FloorPlan) -> float:
        """Bound of the goal entry: the generated plans' diagonal (all episodes share one space)."""
        if not self.procedural:
            return super()._goal_bound(plan)
        (_, _), (_, _), (h0, h1) = plan.bounds
        x, y = self.plan_size
        return float(math.ceil(math.sqrt(x * x + y * y + (h1 - h0) ** 2) + 1.0))

    def _episode_plan(self, rng: np.random.Generator) -> FloorPlan:
        """A new generated plan, seeded from ``rng`` (the fixed plan when one was given)."""
        if not self.procedural:
            return self.plan
        return generate_floor_plan(int(rng.integers(0, 2**31 - 1)), self.plan_size)
