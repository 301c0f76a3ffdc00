"""The task classes on their own: crash pricing, success flags, and whole episodes by hand.

Built from the public constructors, :class:`~uav_envs.tasks.base.StepContext` and
:meth:`VehicleState.from_euler`, with non-default weights; the expected values are the module
docstrings' formulas evaluated on the packaged plans' geometry (copied from their YAML files).
The weights reach a task through :func:`task_with`, which hands them over as the task's weights
dataclass (``HoverWeights`` for ``HoverTask`` ...) where :mod:`uav_envs.tasks` has one, else as
constructor keywords.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest

import uav_envs.tasks
from uav_envs.maps import load_floor_plan
from uav_envs.state import VehicleState
from uav_envs.tasks import HoverTask, NavigateTask, StepContext, Task, WallFollowTask, WaypointTask

DT = 0.04


def task_with(cls: type[Task], weights: dict[str, float], **options: Any) -> Task:
    """``cls`` with the reward ``weights`` (keyword: value) and its other constructor ``options``."""
    weights_cls = getattr(uav_envs.tasks, cls.__name__.removesuffix("Task") + "Weights", None)
    build: Any = cls
    if weights_cls is None:
        return build(**weights, **options)
    return build(weights=weights_cls(**weights), **options)


def assert_point(actual: Any, expected: Any) -> None:
    assert actual is not None
    np.testing.assert_allclose(np.asarray(actual, dtype=np.float64), np.asarray(expected, dtype=np.float64))


def close(value: float) -> Any:
    return pytest.approx(value, rel=1e-9, abs=1e-12)


def context(state: VehicleState, crashed: bool = False, out_of_bounds: bool = False) -> StepContext:
    return StepContext(state, np.zeros(4), np.zeros(4), DT, crashed, out_of_bounds)


def at(x: float, y: float, height: float, yaw: float = 0.0, velocity: Any = (0.0, 0.0, 0.0)) -> VehicleState:
    return VehicleState.from_euler(position=(x, y, -height), euler=(0.0, 0.0, yaw), velocity=velocity)


# ------------------------------------------------------------------------------ crash pricing
@pytest.mark.parametrize(
    ("task", "plan"),
    [
        (task_with(HoverTask, {"crash_penalty": 23.0}), "corner"),
        (task_with(WallFollowTask, {"crash_penalty": 23.0}), "hall_pillars"),
        (task_with(WaypointTask, {"crash_penalty": 23.0}), "lab_room"),
        (task_with(NavigateTask, {"crash_penalty": 23.0}), "corridor"),
    ],
    ids=["hover", "wall_follow", "waypoints", "navigate"],
)
def test_every_task_prices_a_crash_or_an_exit_once(task: Task, plan: str) -> None:
    start = task.reset(load_floor_plan(plan), np.random.default_rng(0))
    state = VehicleState.from_euler(position=start.position, euler=start.euler)
    for crashed, out in ((True, False), (False, True), (True, True)):
        terms = task.rewards(context(state, crashed, out))
        assert set(terms) == set(task.terms)
        assert terms["crash"] == -23.0, (crashed, out)  # not doubled when both
    assert task.rewards(context(state))["crash"] == 0.0


# ------------------------------------------------------------------------------------- hover
def test_hover_success_radius_and_half_height() -> None:
    # corner.yaml: hover_point at (2, 2), 1 m up. Radius 0.8 m horizontally, 0.4 m in height.
    task = task_with(HoverTask, {}, success_radius=0.8)
    task.reset(load_floor_plan("corner"), np.random.default_rng(0))
    c = 0.79 / math.sqrt(2.0)
    assert task.success(at(2.0 + c, 2.0 - c, 1.0))
    assert not task.success(at(2.0 + 0.81, 2.0, 1.0))
    assert task.success(at(2.0, 2.0, 1.39))
    assert not task.success(at(2.0, 2.0, 1.0 - 0.41))
    # Horizontal and vertical limits are separate: 0.7 m off and 0.35 m up is inside both.
    assert task.success(at(2.7, 2.0, 1.35))


def test_hover_terms_with_weights_off_their_defaults() -> None:
    w = dict(
        position_weight=1.3, velocity_weight=0.7, attitude_weight=2.9, action_weight=0.15, alive_bonus=4.5
    )
    task = task_with(HoverTask, w)
    task.reset(load_floor_plan("corner"), np.random.default_rng(1))
    # 1.2 m north, 1.6 m west and 0.0 m off the point: 2 m; 0.3, 0.4, 1.2 m/s: 1.3 m/s.
    state = VehicleState.from_euler(
        position=(3.2, 0.4, -1.0), euler=(0.3, -0.4, 2.0), velocity=(0.3, 0.4, 1.2)
    )
    a, a_prev = np.array([0.5, -0.5, 0.25, 1.0]), np.array([0.0, 0.5, 0.25, 0.0])
    terms = task.rewards(StepContext(state, a, a_prev, DT, False, False))
    assert terms["alive"] == close(4.5 * DT)
    assert terms["position"] == close(-1.3 * 2.0 * DT)
    assert terms["velocity"] == close(-0.7 * 1.3 * DT)
    assert terms["attitude"] == close(-2.9 * 0.25 * DT)
    assert terms["action"] == close(-0.15 * (0.25 + 1.0 + 0.0 + 1.0))


# --------------------------------------------------------------------------- wall following
#: hall_pillars.yaml ``wall_loop`` (x, y) at 1 m, clockwise seen from above.
WALL_LOOP = [
    (2.0, 1.4),
    (28.6, 1.4),
    (28.6, 12.6),
    (20.6, 12.6),
    (20.6, 18.6),
    (1.4, 18.6),
    (1.4, 1.4),
    (2.0, 1.4),
]
#: Its legs: 26.6 + 11.2 + 8.0 + 6.0 + 19.2 + 17.2 + 0.6 m.
LOOP_LENGTH = 88.8


def test_wall_follow_flies_the_whole_loop_by_hand() -> None:
    """Samples 0.3 m to the left of every leg, away from its corners, all round the loop: the
    progress is the arc length gained, the offset 0.3 m, the heading error the set 0.4 rad, the
    speed along the path 0.9 m/s; the loop ends (and succeeds) within ``finish_margin`` of its end."""
    w = dict(progress_weight=1.7, speed_weight=0.6, offset_weight=2.1, height_weight=1.1, heading_weight=0.9)
    task = task_with(
        WallFollowTask,
        {**w, "alive_bonus": 1.4},
        target_speed=0.65,
        finish_margin=0.7,
        start_position_noise=0.0,
        start_yaw_noise=0.0,
    )
    start = task.reset(load_floor_plan("hall_pillars"), np.random.default_rng(0))
    np.testing.assert_allclose(start.position, [2.0, 1.4, -1.0])
    # Arc length, position and unit direction of samples along each leg, 0.5 m from its ends
    # (the 0.6 m closing leg gets one sample on the line, 0.3 m before the end).
    samples: list[tuple[float, float, float, float, float]] = []
    s0 = 0.0
    for (xa, ya), (xb, yb) in itertools.pairwise(WALL_LOOP):
        length = math.hypot(xb - xa, yb - ya)
        ux, uy = (xb - xa) / length, (yb - ya) / length
        left = 0.3 if length > 1.0 else 0.0
        for t in np.arange(0.5, length - 0.5 + 1e-9, 0.5) if length > 1.0 else [0.3]:
            # Left of the direction (ux, uy) in NED (x north, y east) is (uy, -ux).
            samples.append((s0 + t, xa + ux * t + left * uy, ya + uy * t - left * ux, ux, uy))
        s0 += length
    assert s0 == pytest.approx(LOOP_LENGTH)
    s_prev, total = 0.0, 0.0
    for k, (s, x, y, ux, uy) in enumerate(samples):
        psi_path = math.atan2(uy, ux)
        offset = 0.0 if k == len(samples) - 1 else 0.3
        state = at(x, y, 1.25, yaw=psi_path + 0.4, velocity=(0.9 * ux - 0.2 * uy, 0.9 * uy + 0.2 * ux, 0.1))
        terms = task.rewards(context(state))
        assert terms["progress"] == close(1.7 * (s - s_prev)), s
        assert terms["offset"] == close(-2.1 * offset * DT), s
        assert terms["height"] == close(-1.1 * 0.25 * DT), s
        assert terms["heading"] == close(-0.9 * (1.0 - math.cos(0.4)) * DT), s
        assert terms["speed"] == close(-0.6 * abs(0.9 - 0.65) * DT), s
        assert terms["alive"] == close(1.4 * DT)
        total += terms["progress"]
        last = k == len(samples) - 1
        assert task.done(state) is last and task.success(state) is last, s
        s_prev = s
    assert total == close(1.7 * (LOOP_LENGTH - 0.3))


# --------------------------------------------------------------------------------- waypoints
#: lab_room.yaml ``rectangle`` (x, y, height); it closes on its first point.
RECTANGLE = [(1.5, 1.2, 1.0), (7.0, 1.2, 1.0), (7.0, 5.8, 1.0), (1.5, 5.8, 1.0), (1.5, 1.2, 1.0)]


def test_waypoints_count_only_in_order_and_the_last_ends_the_task() -> None:
    w = dict(progress_weight=0.8, height_weight=1.9, waypoint_bonus=6.0)
    task = task_with(WaypointTask, w, reach_radius=0.4, start_position_noise=0.0)
    start = task.reset(load_floor_plan("lab_room"), np.random.default_rng(0))
    np.testing.assert_allclose(start.position, [1.5, 1.2, -1.0])
    # Facing the second waypoint, due north.
    assert start.euler[2] == pytest.approx(0.0, abs=0.2)
    # The third waypoint first: out of order, nothing is reached; the distance to the second
    # shrinks from 5.5 m to hypot(4.6, 0.3) m (the third lies 4.6 m due east of the second).
    terms = task.rewards(context(at(7.0, 5.8, 1.3)))
    assert terms["waypoint"] == 0.0
    assert terms["progress"] == close(0.8 * (5.5 - math.hypot(4.6, 0.3)))
    assert terms["height"] == close(-1.9 * 0.3 * DT)
    assert_point(task.goal_point(), [7.0, 1.2, -1.0])
    distance = math.hypot(4.6, 0.3)
    for i in range(1, len(RECTANGLE)):
        x, y, h = RECTANGLE[i]
        # 0.3 m short of the waypoint along x (within the 0.4 m radius).
        state = at(x - 0.3, y, h)
        terms = task.rewards(context(state))
        assert terms["waypoint"] == 6.0, i
        assert terms["progress"] == close(0.8 * (distance - 0.3)), i
        last = i == len(RECTANGLE) - 1
        assert task.done(state) is last and task.success(state) is last, i
        if not last:
            nx, ny, nh = RECTANGLE[i + 1]
            assert_point(task.goal_point(), [nx, ny, -nh])
            distance = math.hypot(nx - (x - 0.3), ny - y)


# ---------------------------------------------------------------------------------- navigate
def test_navigate_pays_the_goal_bonus_once() -> None:
    # corridor.yaml: start (2, 1.25), goal far_end (28, 1.25), both 1 m up.
    task = task_with(NavigateTask, {"progress_weight": 1.5, "goal_bonus": 12.0}, goal_radius=0.6)
    start = task.reset(load_floor_plan("corridor"), np.random.default_rng(0))
    np.testing.assert_allclose(start.position, [2.0, 1.25, -1.0])
    assert_point(task.goal_point(), [28.0, 1.25, -1.0])
    terms = task.rewards(context(at(10.0, 1.25, 1.0)))
    assert terms["progress"] == close(1.5 * 8.0) and terms["goal"] == 0.0
    assert not task.done(at(10.0, 1.25, 1.0))
    # 0.5 m up and 0.3 m short: 0.583 m away, inside the 0.6 m radius.
    near = at(27.7, 1.25, 1.5)
    terms = task.rewards(context(near))
    assert terms["goal"] == 12.0
    assert terms["progress"] == close(1.5 * (18.0 - math.hypot(0.3, 0.5)))
    assert task.done(near) and task.success(near)
    assert task.rewards(context(at(28.0, 1.25, 1.0)))["goal"] == 0.0  # once only
