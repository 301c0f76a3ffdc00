"""The SAFMC 2013 mission, category D2 (thesis section 9.4, Figs. 9.10-9.12).

The quadrotor of the thesis won the 2013 Singapore Amazing Flying Machine Competition by flying
one autonomous mission: take off, fly through a window into the second half of the arena, drop
a payload on a target and land. The plan (``safmc2013``) carries the pieces: the ``takeoff``
start on the floor, the ``mission`` waypoint path (climb, line up with the window, through it,
round the baffle, over the target), the ``drop_target`` goal (the release point above the
target mat's centre) and the window, an opening of ``kind: window`` in a wall.

The payload itself is a body of the environment (:mod:`uav_envs.envs.safmc`); this task only
decides when it is released in the ``"auto_over_target"`` mode (:meth:`SAFMCTask.wants_release`),
reads the payload's state through :attr:`SAFMCTask.payload_state` and prices the mission.

Phases (``info["phase"]``, :data:`PHASES`), in order:

* ``take_off``: until the first waypoint (the climb above the start) is reached;
* ``to_window``: until the vehicle has passed through a window of the plan (its centre crossed
  the window's centre line between the jambs, between sill and lintel);
* ``to_target``: until the last waypoint (the release point) is reached;
* ``release``: waiting for the payload to be released;
* ``land``: the payload released, until the vehicle has landed;
* ``landed``: on the floor after the release (the episode ends once the payload rests too).

Reward terms per control step of ``dt`` seconds, ``D`` the distance to the current aim [m] (the
next waypoint; after the release, the point ``land_height`` above the floor at the plan's
``landing`` goal, or below the release point for a plan without one):

* ``alive``: ``+alive_bonus * dt``;
* ``progress``: ``+progress_weight * (D_prev - D)``;
* ``waypoint``: ``+waypoint_bonus`` on the step a waypoint is reached;
* ``window``: ``+window_bonus`` on the step the window is passed;
* ``drop``: ``+drop_bonus * max(0, 1 - e / success_radius)`` on the step the payload comes to
  rest, ``e`` the drop error (its horizontal distance from the target's centre) [m];
* ``land``: ``+land_bonus`` on the step the vehicle has landed after the release;
* ``action``: ``-action_weight * |a - a_prev|^2``;
* ``crash``: ``-crash_penalty`` on a crash or leaving the bounds.

Success: the payload at rest within ``success_radius`` of the target's centre (the mat's radius,
0.5 m, by default) and the vehicle landed after the release, without a crash. The target mat is an
obstacle like any other: landing on it is a crash, so the vehicle lands beside it (the plan's
``landing`` goal, when it has one, is the aim after the release).
"""

from __future__ import annotations

import math
from collections.abc import Callable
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
    heading_frame,
    missing_part,
)

#: The mission phases of ``info["phase"]``, in order.
PHASES: tuple[str, ...] = ("take_off", "to_window", "to_target", "release", "land", "landed")
#: The payload-release modes: automatic above the target, or on request
#: (:meth:`uav_envs.envs.safmc.SAFMCEnv.release_payload`, the :class:`PayloadReleaseAction` wrapper).
RELEASE_MODES: tuple[str, ...] = ("auto_over_target", "action")
#: Speed below which the payload counts as at rest [m/s].
PAYLOAD_REST_SPEED = 0.02
#: Time after the release before the payload can count as at rest [s] (it starts at the
#: vehicle's speed, which may be below :data:`PAYLOAD_REST_SPEED`).
PAYLOAD_REST_DELAY = 0.1

#: Reads the payload's NED position [m] and velocity [m/s], each ``(3,)``, or ``None`` before the release.
PayloadReader = Callable[[], tuple[FloatArray, FloatArray] | None]


@dataclass(frozen=True)
class SAFMCWeights(RewardWeights):
    """The reward weights of :class:`SAFMCTask` (each a finite number >= 0, checked on construction).

    Attributes:
        progress_weight: Reward per metre of approach to the current aim [1/m].
        waypoint_bonus: Reward per waypoint reached [1].
        window_bonus: Reward for passing the window [1].
        drop_bonus: Reward for a payload at rest on the target's centre [1].
        land_bonus: Reward for landing after the release [1].
        action_weight: Weight of the stick change [1].
        alive_bonus: Reward per second in the air [1/s].
        crash_penalty: Reward lost on a crash [1].
    """

    owner: ClassVar[str] = "SAFMCTask"

    progress_weight: float = 1.0
    waypoint_bonus: float = 5.0
    window_bonus: float = 20.0
    drop_bonus: float = 50.0
    land_bonus: float = 20.0
    action_weight: float = 0.01
    alive_bonus: float = 0.1
    crash_penalty: float = 50.0


def plan_windows(plan: FloorPlan) -> list[tuple[FloatArray, FloatArray, float, float]]:
    """The windows of a plan: the jambs' centre-line points ``a, b`` ``(2,)`` [m], sill and lintel [m].

    Args:
        plan: The floor plan.

    Returns:
        One tuple ``(a, b, bottom, top)`` per opening of ``kind: window``.
    """
    out: list[tuple[FloatArray, FloatArray, float, float]] = []
    for wall in plan.walls:
        for o in wall.openings:
            if o.kind != "window":
                continue
            p0 = np.asarray(wall.points[o.segment], dtype=np.float64)
            p1 = np.asarray(wall.points[o.segment + 1], dtype=np.float64)
            u = (p1 - p0) / float(np.hypot(*(p1 - p0)))
            out.append((p0 + u * o.offset, p0 + u * (o.offset + o.width), float(o.bottom), float(o.top)))
    return out


def crosses_window(p: FloatArray, q: FloatArray, window: tuple[FloatArray, FloatArray, float, float]) -> bool:
    """Whether the move from NED ``p`` to NED ``q`` crosses a window's centre line inside its frame.

    Args:
        p: Previous NED position [m], ``(3,)``.
        q: New NED position [m], ``(3,)``.
        window: ``(a, b, bottom, top)`` of :func:`plan_windows`.
    """
    a, b, bottom, top = window
    d = b - a
    side_p = d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0])
    side_q = d[0] * (q[1] - a[1]) - d[1] * (q[0] - a[0])
    if side_p == 0.0 or side_p * side_q > 0.0:
        return False
    s = side_p / (side_p - side_q)  # where the move meets the line
    x = p[:2] + s * (q[:2] - p[:2])
    along = float((x - a) @ d) / float(d @ d)
    height = -float(p[2] + s * (q[2] - p[2]))
    return 0.0 <= along <= 1.0 and bottom <= height <= top


class SAFMCTask(Task):
    """Take off, pass the window, drop the payload on the target, land (see the module docstring).

    Args:
        weights: The reward weights (:class:`SAFMCWeights`; default: its defaults).
        start: Name of the plan's start pose (on the floor for a take-off).
        path: Name of the plan's waypoint path; its last point is the release point.
        target: Name of the plan's goal whose ``(x, y)`` is the target's centre.
        landing: Name of the plan's goal whose ``(x, y)`` is the aim after the release (used when
            the plan has it; otherwise the aim is below the release point).
        payload_release: ``"auto_over_target"`` (released when the vehicle is slow within
            ``release_radius`` of the point above the target, after the last waypoint) or
            ``"action"`` (only on request).
        reach_radius: Distance at which a waypoint counts as reached [m].
        release_radius: Horizontal distance from the target's centre within which the automatic
            release fires [m].
        release_speed: Highest speed of the vehicle for the automatic release [m/s].
        success_radius: Largest drop error of a success [m].
        land_height: Height of the CG above the floor below which the vehicle, slower than
            ``land_speed``, has landed [m].
        land_speed: Highest speed of a landed vehicle [m/s].
        start_position_noise: Half-width of the uniform horizontal start offset [m].
        start_yaw_noise: Half-width of the uniform start heading offset [rad].

    Raises:
        TaskError: For invalid weights, radii or an unknown release mode.
    """

    name = "safmc"
    terms = ("alive", "progress", "waypoint", "window", "drop", "land", "action", "crash")
    has_goal = True
    has_success = True

    def __init__(
        self,
        weights: SAFMCWeights | None = None,
        *,
        start: str = "takeoff",
        path: str = "mission",
        target: str = "drop_target",
        landing: str = "landing",
        payload_release: str = "auto_over_target",
        reach_radius: float = 0.3,
        release_radius: float = 0.15,
        release_speed: float = 0.1,
        success_radius: float = 0.5,
        land_height: float = 0.3,
        land_speed: float = 0.1,
        start_position_noise: float = 0.1,
        start_yaw_noise: float = 0.1,
    ) -> None:
        own = "SAFMCTask"
        self.weights = SAFMCWeights() if weights is None else weights
        if payload_release not in RELEASE_MODES:
            raise TaskError(
                f"{own}: payload_release must be one of {list(RELEASE_MODES)}, got {payload_release!r}"
            )
        self.payload_release = payload_release
        positive = {
            "reach_radius": reach_radius,
            "release_radius": release_radius,
            "release_speed": release_speed,
            "success_radius": success_radius,
            "land_height": land_height,
            "land_speed": land_speed,
        }
        for key, value in positive.items():
            if check_weight(value, key, own) <= 0.0:
                raise TaskError(f"{own}: {key} must be positive, got {value}")
        self.reach_radius = float(reach_radius)
        self.release_radius = float(release_radius)
        self.release_speed = float(release_speed)
        self.success_radius = float(success_radius)
        self.land_height = float(land_height)
        self.land_speed = float(land_speed)
        self.start_position_noise = check_weight(start_position_noise, "start_position_noise", own)
        self.start_yaw_noise = check_weight(start_yaw_noise, "start_yaw_noise", own)
        self.start_name = start
        self.path_name = path
        self.target_name = target
        self.landing_name = landing
        self._landing: FloatArray | None = None
        #: Set by the environment: reads the payload's state (``None`` before the release).
        self.payload_state: PayloadReader = lambda: None
        self._waypoints = np.zeros((1, 3))
        self._windows: list[tuple[FloatArray, FloatArray, float, float]] = []
        self.target = np.zeros(2)
        self._clear()

    def _clear(self) -> None:
        self.index = 0
        self.window_passed = False
        self.released = False
        self.release_point = np.full(3, math.nan)
        self.payload_landed = False
        self.drop_error = math.nan
        self.landed = False
        self.crashed = False
        self._since_release = 0.0
        self._previous = np.zeros(3)
        self._distance = 0.0

    # ------------------------------------------------------------------------------ plan
    def plan_use(self, plan: FloorPlan) -> PlanUse:
        """The start, the target goal and the mission path; the plan must have a window.

        Raises:
            TaskError: If the plan lacks one of them (the message names the plan's file).
        """
        if self.start_name not in plan.starts:
            raise missing_part(plan, "SAFMC", "start", self.start_name, plan.starts)
        if self.target_name not in plan.goals:
            raise missing_part(plan, "SAFMC", "goal", self.target_name, plan.goals)
        if self.path_name not in plan.waypoints:
            raise missing_part(plan, "SAFMC", "waypoint path", self.path_name, plan.waypoints)
        if not plan_windows(plan):
            raise TaskError(
                f"{plan.source}: floor plan {plan.name!r} has no window (an opening of kind 'window'), "
                "which the SAFMC task flies through (see docs/floor_plans.md, What each task needs)"
            )
        goals = (
            (self.target_name, self.landing_name) if self.landing_name in plan.goals else (self.target_name,)
        )
        return PlanUse(starts=(self.start_name,), goals=goals, paths=(self.path_name,))

    def reset(self, plan: FloorPlan, rng: np.random.Generator) -> StartState:
        """The named start, perturbed horizontally and in heading; the mission from the plan.

        Raises:
            TaskError: If the plan lacks a part (:meth:`plan_use`).
        """
        self.plan_use(plan)
        pose = plan.starts[self.start_name]
        w = np.asarray(plan.waypoints[self.path_name], dtype=np.float64)
        self._waypoints = np.column_stack([w[:, 0], w[:, 1], -w[:, 2]])
        self._windows = plan_windows(plan)
        gx, gy, _ = plan.goals[self.target_name]
        self.target = np.array([gx, gy], dtype=np.float64)
        landing = plan.goals.get(self.landing_name)
        self._landing = None if landing is None else np.array(landing[:2], dtype=np.float64)
        self._clear()
        noise = rng.uniform(-1.0, 1.0, size=3)
        position = pose.ned + np.array([noise[0], noise[1], 0.0]) * self.start_position_noise
        yaw = pose.yaw + self.start_yaw_noise * float(noise[2])
        self._previous = position.copy()
        self._distance = float(np.linalg.norm(self._aim() - position))
        return StartState(position, np.array([0.0, 0.0, yaw]), np.zeros(3), np.zeros(3))

    # ------------------------------------------------------------------------------ state
    def _aim(self) -> FloatArray:
        if self.released:
            x, y = self.release_point[:2] if self._landing is None else self._landing
            return np.array([x, y, -self.land_height])
        return self._waypoints[min(self.index, len(self._waypoints) - 1)]

    @property
    def phase(self) -> str:
        """The mission phase (one of :data:`PHASES`)."""
        if self.landed:
            return "landed"
        if self.released:
            return "land"
        if self.index == 0:
            return "take_off"
        if not self.window_passed:
            return "to_window"
        if self.index < len(self._waypoints):
            return "to_target"
        return "release"

    def wants_release(self, state: VehicleState) -> bool:
        """Whether the automatic release fires now: mode ``"auto_over_target"``, not yet released,
        the last waypoint reached, within ``release_radius`` of the target's centre horizontally
        and slower than ``release_speed``."""
        if self.payload_release != "auto_over_target" or self.released:
            return False
        if self.index < len(self._waypoints):
            return False
        p, v = state.position, state.velocity
        near = math.hypot(float(p[0] - self.target[0]), float(p[1] - self.target[1])) <= self.release_radius
        return near and math.sqrt(float(v @ v)) <= self.release_speed

    def mark_released(self, position: FloatArray) -> None:
        """Record the release at an NED point [m] (called by the environment)."""
        self.released = True
        self.release_point = np.asarray(position, dtype=np.float64).copy()
        self._since_release = 0.0
        self._distance = float(np.linalg.norm(self._aim() - position))

    # --------------------------------------------------------------------------- rewards
    def rewards(self, ctx: StepContext) -> dict[str, float]:
        """The terms of the module docstring."""
        state = ctx.state
        p = state.position
        w = self.weights
        self.crashed = self.crashed or ctx.crashed or ctx.out_of_bounds
        window = 0.0
        if not self.window_passed and any(crosses_window(self._previous, p, win) for win in self._windows):
            self.window_passed = True
            window = w.window_bonus
        self._previous = p.copy()
        waypoint = 0.0
        if (
            not self.released
            and self.index < len(self._waypoints)
            and float(np.linalg.norm(self._waypoints[self.index] - p)) <= self.reach_radius
        ):
            self.index += 1
            waypoint = w.waypoint_bonus
            self._distance = float(np.linalg.norm(self._aim() - p))
        d = float(np.linalg.norm(self._aim() - p))
        progress = self._distance - d
        self._distance = d
        drop = 0.0
        if self.released and not self.payload_landed:
            self._since_release += ctx.dt
            payload = self.payload_state()
            if payload is not None and self._since_release >= PAYLOAD_REST_DELAY:
                pos, vel = payload
                if math.sqrt(float(vel @ vel)) < PAYLOAD_REST_SPEED:
                    self.payload_landed = True
                    self.drop_error = math.hypot(
                        float(pos[0] - self.target[0]), float(pos[1] - self.target[1])
                    )
                    drop = w.drop_bonus * max(0.0, 1.0 - self.drop_error / self.success_radius)
        land = 0.0
        if self.released and not self.landed:
            v = state.velocity
            if -float(p[2]) <= self.land_height and math.sqrt(float(v @ v)) <= self.land_speed:
                self.landed = True
                land = w.land_bonus
        da = ctx.action - ctx.previous_action
        return {
            "alive": w.alive_bonus * ctx.dt,
            "progress": w.progress_weight * progress,
            "waypoint": waypoint,
            "window": window,
            "drop": drop,
            "land": land,
            "action": -w.action_weight * float(da @ da),
            "crash": -w.crash_penalty if (ctx.crashed or ctx.out_of_bounds) else 0.0,
        }

    def goal(self, state: VehicleState) -> FloatArray:
        """The current aim relative to the vehicle, heading frame [m], shape ``(3,)``."""
        return heading_frame(self._aim() - state.position, float(state.euler[2]))

    def done(self, state: VehicleState) -> bool:
        """Landed after the release, with the payload at rest."""
        return self.landed and self.payload_landed

    def success(self, state: VehicleState) -> bool:
        """The payload at rest within ``success_radius`` of the target's centre, and landed
        (without a crash)."""
        return (
            self.landed
            and self.payload_landed
            and not self.crashed
            and self.drop_error <= self.success_radius
        )

    def goal_point(self) -> FloatArray | None:
        """The current aim, NED [m]."""
        return self._aim().copy()

    def path(self) -> FloatArray | None:
        """The mission path, NED ``(n, 3)`` [m]."""
        return self._waypoints.copy()
