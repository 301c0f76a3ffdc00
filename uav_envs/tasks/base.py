"""What every task shares: the start state it draws, its named reward terms and its ending.

A task is the part of an environment that knows what the vehicle is asked to do. The
environment (:mod:`uav_envs.envs`) owns the world, the airframe and the sensors; once per control
step it hands the task a :class:`StepContext` and gets back the reward terms
(``{term: value}``, summed into the reward and reported as ``info["reward_<term>"]``), whether
the task itself has ended the episode (a goal reached) and whether it counts as a success.

Crashes and leaving the bounds are judged by :mod:`uav_envs.tasks.crash`, the same for every
task; the task only prices them (its ``crash`` term).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from uav_envs.frames import FloatArray
from uav_envs.maps import FloorPlan
from uav_envs.state import VehicleState


class TaskError(ValueError):
    """A task is configured with an invalid value; the message names it."""


def check_weight(value: float, name: str, owner: str) -> float:
    """Validate a reward weight (a finite, non-negative number).

    Args:
        value: The weight.
        name: Its keyword name, for the message.
        owner: The task, for the message.

    Raises:
        TaskError: If it is not a finite number >= 0.
    """
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise TaskError(f"{owner}: {name} must be a number, got {value!r}")
    try:
        v = float(value)
    except OverflowError:  # an integer past the float range
        digits = int(abs(int(value)).bit_length() * math.log10(2)) + 1  # str() refuses 4300 and more
        raise TaskError(
            f"{owner}: {name} must be finite and >= 0, got an integer of about {digits} digits"
        ) from None
    if not math.isfinite(v) or v < 0.0:
        raise TaskError(f"{owner}: {name} must be finite and >= 0, got {v}")
    return v


@dataclass(frozen=True)
class RewardWeights:
    """Base of the tasks' reward weights: a frozen dataclass of finite numbers >= 0.

    A task's weights are declared once, as the fields of a subclass (``HoverWeights`` ...);
    each is checked by :func:`check_weight` on construction and stored as a float. The
    environments take each field as a keyword of the same name, with the same default.

    Raises:
        TaskError: For a weight that is not a finite number >= 0 (the message names it).
    """

    #: The task named in the messages.
    owner: ClassVar[str] = "task"

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, check_weight(getattr(self, f.name), f.name, self.owner))


@dataclass(frozen=True)
class StartState:
    """Where an episode begins.

    Attributes:
        position: NED position of the CG [m], shape ``(3,)``.
        euler: Roll, pitch, yaw [rad], shape ``(3,)``.
        velocity: NED velocity [m/s], shape ``(3,)``.
        body_rates: Body rates ``(p, q, r)`` [rad/s], shape ``(3,)``.
    """

    position: FloatArray
    euler: FloatArray
    velocity: FloatArray
    body_rates: FloatArray


@dataclass(frozen=True)
class StepContext:
    """What a task sees after one control step.

    Attributes:
        state: Ground-truth vehicle state at the end of the step.
        action: The (clipped) sticks of this step, shape ``(4,)``.
        previous_action: The sticks of the step before (the trim sticks after a reset), ``(4,)``.
        dt: Control period [s].
        crashed: Whether the vehicle crashed in this step.
        out_of_bounds: Whether it left the flight volume in this step.
    """

    state: VehicleState
    action: FloatArray
    previous_action: FloatArray
    dt: float
    crashed: bool
    out_of_bounds: bool


def heading_frame(vector_ned: FloatArray, yaw: float) -> FloatArray:
    """An NED vector in the vehicle's heading frame (NED turned by ``yaw`` about down).

    ``x`` points along the heading, ``y`` to its right, ``z`` down: the body frame without roll
    and pitch, so that a goal does not swing with the attitude.

    Args:
        vector_ned: Shape ``(3,)``.
        yaw: Heading [rad].

    Returns:
        Shape ``(3,)``.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    x, y, z = float(vector_ned[0]), float(vector_ned[1]), float(vector_ned[2])
    return np.array([c * x + s * y, -s * x + c * y, z])


@dataclass(frozen=True)
class PlanUse:
    """The named parts of a floor plan that a task flies (:meth:`Task.plan_use`).

    Attributes:
        starts: Names of the start poses it uses.
        goals: Names of the goal points it uses.
        paths: Names of the waypoint paths it uses.
    """

    starts: tuple[str, ...] = ()
    goals: tuple[str, ...] = ()
    paths: tuple[str, ...] = ()


def missing_part(plan: FloorPlan, task: str, kind: str, name: str, have: Iterable[str]) -> TaskError:
    """The error for a plan that lacks a part a task needs, naming the plan's file.

    Args:
        plan: The floor plan.
        task: The task's name, for the message.
        kind: ``"start"``, ``"goal"`` or ``"waypoint path"``.
        name: The missing part's name.
        have: What the plan has of that kind (its names), for the message.

    Returns:
        The :class:`TaskError` to raise.
    """
    return TaskError(
        f"{plan.source}: floor plan {plan.name!r} has no {kind} {name!r}, which the {task} task "
        f"needs; it has {sorted(have)} (see docs/floor_plans.md, What each task needs)"
    )


class Task(ABC):
    """Base class of the tasks: start, reward terms, task ending and success.

    Subclasses set :attr:`terms` (the reward term names, fixed for the task) and
    :attr:`has_goal` / :attr:`has_success`.
    """

    #: Short name.
    name: str = "task"
    #: Names of the reward terms, in the order they are reported.
    terms: tuple[str, ...] = ()
    #: Whether the observation carries a ``goal`` entry.
    has_goal: bool = False
    #: Whether ``info["is_success"]`` is reported.
    has_success: bool = False

    def plan_use(self, plan: FloorPlan) -> PlanUse:
        """The starts, goals and paths of ``plan`` this task flies; checks that the plan has them.

        The environments call it on construction, so that a plan lacking a part fails in
        ``gymnasium.make`` rather than at the first ``reset``. Default: the task uses none.

        Raises:
            TaskError: If the plan lacks a part the task needs (the message names the plan's
                file and the part).
        """
        return PlanUse()

    @abstractmethod
    def reset(self, plan: FloorPlan, rng: np.random.Generator) -> StartState:
        """Start an episode in ``plan``; all randomness from ``rng``.

        Returns:
            The start state.
        """

    @abstractmethod
    def rewards(self, ctx: StepContext) -> dict[str, float]:
        """The reward terms of one step, ``{term: value}`` with exactly :attr:`terms` as keys."""

    def goal(self, state: VehicleState) -> FloatArray:
        """Goal relative to the vehicle in its heading frame [m], shape ``(3,)`` (tasks with a goal)."""
        raise NotImplementedError(f"task {self.name!r} has no goal")

    def done(self, state: VehicleState) -> bool:
        """Whether the task itself ends the episode (a final goal reached). Default: never."""
        return False

    def success(self, state: VehicleState) -> bool:
        """Whether the episode counts as a success so far (tasks with success)."""
        return False

    def goal_point(self) -> FloatArray | None:
        """The current goal as an NED point [m] for rendering, or ``None``."""
        return None

    def path(self) -> FloatArray | None:
        """A reference path to draw, NED ``(n, 3)`` [m], or ``None``."""
        return None
