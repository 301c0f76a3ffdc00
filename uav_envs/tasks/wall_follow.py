"""Wall following: fly along the wall on the left at 1.4 m and a set speed (sections 4.7 and 7).

The thesis's coaxial helicopter flew along its left wall holding 1.4 m "within about +-0.5 m"
(section 4.7); the planner of chapter 7 keeps to the left wall of a hall, avoids a pillar, turns
at frontal walls and goes round protruding corners (Figs. 7.7-7.14). Here the reference is the
plan's waypoint path ``wall_loop`` (in ``hall_pillars``: 1.4 m from the walls, at 1 m, round the
whole hall with the wall on the left). The task tracks the vehicle's arc length ``s`` along the
path (the nearest point within a window ahead of the last one, so that the closed loop's end is not
mistaken for its start) and its signed offset ``d`` from it.

Reward terms per control step of ``dt`` seconds:

* ``alive``: ``+alive_bonus * dt``;
* ``progress``: ``+progress_weight * (s - s_prev)`` [m];
* ``speed``: ``-speed_weight * |v_path - target_speed| * dt``, ``v_path`` the ground speed along
  the path direction [m/s];
* ``offset``: ``-offset_weight * |d| * dt`` [m] (``d`` is the distance error to the 1.4 m line);
* ``height``: ``-height_weight * |h - h_path| * dt`` [m];
* ``heading``: ``-heading_weight * (1 - cos(psi - psi_path)) * dt``;
* ``action``: ``-action_weight * |a - a_prev|^2``;
* ``crash``: ``-crash_penalty`` on a crash or leaving the bounds.

Success: the loop is completed (``s`` within ``finish_margin`` of its length), which also ends the
episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from uav_envs.frames import FloatArray
from uav_envs.maps import FloorPlan
from uav_envs.state import VehicleState
from uav_envs.tasks.base import (
    PlanUse,
    RewardWeights,
    StartState,
    StepContext,
    Task,
    TaskError,
    check_weight,
    missing_part,
)
from uav_envs.tasks.path import Polyline

#: Largest ``target_speed`` accepted [m/s], far above any indoor flight speed of the airframes.
MAX_TARGET_SPEED = 10.0
#: How far behind / ahead of the last arc length the projection looks [m].
WINDOW_BACK = 1.0
WINDOW_AHEAD = 3.0


@dataclass(frozen=True)
class WallFollowWeights(RewardWeights):
    """The reward weights of :class:`WallFollowTask` (each a finite number >= 0, checked on construction).

    Attributes:
        progress_weight: Reward per metre of progress [1/m].
        speed_weight: Weight of the speed error [s/m per s].
        offset_weight: Weight of the distance error [1/(m s)].
        height_weight: Weight of the height error [1/(m s)].
        heading_weight: Weight of the heading error [1/s].
        action_weight: Weight of the stick change [1].
        alive_bonus: Reward per second in the air [1/s].
        crash_penalty: Reward lost on a crash [1].
    """

    owner: ClassVar[str] = "WallFollowTask"

    progress_weight: float = 1.0
    speed_weight: float = 0.5
    offset_weight: float = 1.0
    height_weight: float = 1.0
    heading_weight: float = 0.5
    action_weight: float = 0.01
    alive_bonus: float = 1.0
    crash_penalty: float = 50.0


class WallFollowTask(Task):
    """Follow the plan's wall-following path (see the module docstring).

    Args:
        weights: The reward weights (:class:`WallFollowWeights`; default: its defaults).
        path: Name of the plan's waypoint path.
        start: Name of the plan's start pose.
        target_speed: Speed along the wall to hold [m/s].
        finish_margin: The loop counts as done this close to its end [m].
        start_position_noise: Half-width of the uniform start offset across and along the wall [m].
        start_yaw_noise: Half-width of the uniform start heading offset [rad].

    Raises:
        TaskError: For invalid weights, or a ``target_speed`` above :data:`MAX_TARGET_SPEED`.
    """

    name = "wall_follow"
    terms = ("alive", "progress", "speed", "offset", "height", "heading", "action", "crash")
    has_goal = False
    has_success = True

    def __init__(
        self,
        weights: WallFollowWeights | None = None,
        *,
        path: str = "wall_loop",
        start: str = "wall_follow",
        target_speed: float = 0.5,
        finish_margin: float = 1.0,
        start_position_noise: float = 0.2,
        start_yaw_noise: float = 0.2,
    ) -> None:
        own = "WallFollowTask"
        self.weights = WallFollowWeights() if weights is None else weights
        self.path_name = path
        self.start_name = start
        self.target_speed = check_weight(target_speed, "target_speed", own)
        if self.target_speed > MAX_TARGET_SPEED:
            raise TaskError(
                f"{own}: target_speed must be at most {MAX_TARGET_SPEED:g} m/s (faster than either "
                f"airframe flies indoors), got {self.target_speed:g}"
            )
        self.finish_margin = check_weight(finish_margin, "finish_margin", own)
        self.start_position_noise = check_weight(start_position_noise, "start_position_noise", own)
        self.start_yaw_noise = check_weight(start_yaw_noise, "start_yaw_noise", own)
        self._path: Polyline | None = None
        self._plan_key: int | None = None
        self.s = 0.0
        self.offset = 0.0

    @property
    def polyline(self) -> Polyline:
        """The reference path (after :meth:`reset`)."""
        if self._path is None:
            raise RuntimeError("WallFollowTask: call reset first")
        return self._path

    def plan_use(self, plan: FloorPlan) -> PlanUse:
        """The waypoint path it follows and its start pose (``wall_loop`` and ``wall_follow``).

        Raises:
            TaskError: If the plan lacks either (the message names the plan's file).
        """
        if self.path_name not in plan.waypoints:
            raise missing_part(plan, "wall-following", "waypoint path", self.path_name, plan.waypoints)
        if self.start_name not in plan.starts:
            raise missing_part(plan, "wall-following", "start", self.start_name, plan.starts)
        return PlanUse(starts=(self.start_name,), paths=(self.path_name,))

    def reset(self, plan: FloorPlan, rng: np.random.Generator) -> StartState:
        """Start at the plan's start pose, perturbed; the path is the plan's waypoint path.

        Raises:
            TaskError: If the plan lacks the path or the start.
        """
        if self._plan_key != id(plan):
            self.plan_use(plan)
            self._path = Polyline(plan.waypoints[self.path_name])
            self._plan_key = id(plan)
        try:
            pose = plan.start(self.start_name)
        except KeyError as exc:
            raise TaskError(str(exc.args[0])) from None
        u = rng.uniform(-1.0, 1.0, size=3)
        n = self.start_position_noise
        position = pose.ned + np.array([n * u[0], n * u[1], 0.0])
        euler = np.array([0.0, 0.0, pose.yaw + self.start_yaw_noise * u[2]])
        self.s, self.offset = self.polyline.project(position[:2], 0.0, WINDOW_AHEAD)
        return StartState(position, euler, np.zeros(3), np.zeros(3))

    def rewards(self, ctx: StepContext) -> dict[str, float]:
        """The terms of the module docstring (also advances the arc length)."""
        st, dt = ctx.state, ctx.dt
        path = self.polyline
        s_prev = self.s
        self.s, self.offset = path.project(st.position[:2], s_prev - WINDOW_BACK, s_prev + WINDOW_AHEAD)
        point, direction = path.at(self.s)
        v_path = float(direction[0] * st.velocity[0] + direction[1] * st.velocity[1])
        height_error = -float(st.position[2]) - float(point[2])
        heading_error = float(st.euler[2]) - math.atan2(float(direction[1]), float(direction[0]))
        da = ctx.action - ctx.previous_action
        return {
            "alive": self.weights.alive_bonus * dt,
            "progress": self.weights.progress_weight * (self.s - s_prev),
            "speed": -self.weights.speed_weight * abs(v_path - self.target_speed) * dt,
            "offset": -self.weights.offset_weight * abs(self.offset) * dt,
            "height": -self.weights.height_weight * abs(height_error) * dt,
            "heading": -self.weights.heading_weight * (1.0 - math.cos(heading_error)) * dt,
            "action": -self.weights.action_weight * float(da @ da),
            "crash": -self.weights.crash_penalty if (ctx.crashed or ctx.out_of_bounds) else 0.0,
        }

    def done(self, state: VehicleState) -> bool:
        """The loop is complete."""
        return self.s >= self.polyline.length - self.finish_margin

    def success(self, state: VehicleState) -> bool:
        """The loop is complete."""
        return self.done(state)

    def path(self) -> FloatArray | None:
        """The reference path, NED rows ``(x, y, z)`` [m]."""
        if self._path is None:
            return None
        p = self._path.points
        return np.column_stack([p[:, 0], p[:, 1], -p[:, 2]])
