"""Navigation environments: ``uav_envs/QuadNavigate-v0`` and ``uav_envs/CoaxialNavigate-v0``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from uav_envs.envs import spec
from uav_envs.envs.base import UavEnv
from uav_envs.envs.config import EnvConfigError
from uav_envs.maps import FloorPlan
from uav_envs.maps.generator import MAX_SIZE, generate_floor_plan
from uav_envs.tasks.navigate import NavigateTask, NavigateWeights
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

{spec.INFO.format(success=", ``is_success`` (False on a step that crashed or left the bounds)")}

    A reset builds a new PyBullet world for the new plan (about a quarter of a second).

    ## Arguments

    ``gymnasium.make("uav_envs/QuadNavigate-v0", **kwargs)`` forwards these keywords:

{spec.common_arguments(None)}
        ``None`` (the default here) draws a new plan every episode.
    plan_size: ``(north, east)`` extent of the generated plans [m] (default ``(16, 12)``).
    goal_radius: Distance at which the goal is reached [m].
{spec.weight_arguments(NavigateWeights)}

{spec.ERRORS}

    ## Version History

{spec.VERSION_HISTORY}
    """

    # A new world is built every episode: GEOM_BOX shapes are freed with it, meshes are not.
    box_shape: BoxShape = "box"

    weights_type = NavigateWeights
    default_floor_plan = None

    def make_task(
        self,
        weights: NavigateWeights,
        *,
        plan_size: tuple[float, float] = (16.0, 12.0),
        goal_radius: float = 0.5,
    ) -> NavigateTask:
        """The navigation task (:class:`~uav_envs.tasks.navigate.NavigateTask`); checks
        ``plan_size``.

        Raises:
            EnvConfigError: For a ``plan_size`` that is not two sides in ``[3, MAX_SIZE]`` m.
        """
        try:
            if isinstance(plan_size, str | bytes):
                raise TypeError("text")
            size = np.asarray(plan_size, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            raise EnvConfigError(
                f"plan_size must be two sides in [3, {MAX_SIZE}] m, got {plan_size!r}"
            ) from None
        if (
            size.shape != (2,)
            or not np.all(np.isfinite(size))
            or not np.all((size >= 3.0) & (size <= MAX_SIZE))
        ):
            raise EnvConfigError(f"plan_size must be two sides in [3, {MAX_SIZE}] m, got {plan_size!r}")
        self.plan_size = (float(size[0]), float(size[1]))
        return NavigateTask(weights, goal_radius=goal_radius)

    def initial_plan(self, floor_plan: str | Path | FloorPlan | None) -> str | Path | FloorPlan:
        """The given plan, or (``None``) the first generated one; episodes then draw new ones."""
        self.procedural = floor_plan is None
        return generate_floor_plan(0, self.plan_size) if floor_plan is None else floor_plan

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
