"""Task parts on their own: path projection, heading frame, crash rules, reward terms."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from uav_envs.maps import load_floor_plan
from uav_envs.state import VehicleState
from uav_envs.tasks.base import StepContext, TaskError, heading_frame
from uav_envs.tasks.crash import CrashRules, crash_reason
from uav_envs.tasks.hover import HoverTask, HoverWeights
from uav_envs.tasks.path import Polyline
from uav_envs.world import Contact


def test_polyline_projection_of_a_square() -> None:
    # A 4 m square flown north, east, south, then west (clockwise on a north-up map).
    path = Polyline([[0, 0, 1], [4, 0, 1], [4, 4, 1], [0, 4, 1], [0, 0, 1]])
    assert path.length == pytest.approx(16.0)
    s, d = path.project([2.0, 0.5])
    assert s == pytest.approx(2.0)
    assert d == pytest.approx(0.5)  # east of a northward leg: on the right
    s, d = path.project([3.0, 4.5])
    # On the south-bound third leg, east of it is to the left of the direction of travel.
    assert s == pytest.approx(8.0 + 1.0) and d == pytest.approx(-0.5)
    # The closed loop's start and end coincide: the window decides which one is meant.
    assert path.project([0.0, 0.1], 0.0, 2.0)[0] == pytest.approx(0.0)
    assert path.project([0.0, 0.1], 14.0, 16.0)[0] == pytest.approx(15.9)
    point, direction = path.at(6.0)
    np.testing.assert_allclose(point, [4.0, 2.0, 1.0])
    np.testing.assert_allclose(direction, [0.0, 1.0])


def test_polyline_rejects_bad_paths() -> None:
    with pytest.raises(TaskError, match="at least 2"):
        Polyline([[0, 0, 1]])
    with pytest.raises(TaskError, match="zero length"):
        Polyline([[0, 0, 1], [0, 0, 2]])


def test_heading_frame_is_the_yaw_rotation() -> None:
    # Facing east (yaw = 90 deg): a point to the north is on the left (y < 0).
    np.testing.assert_allclose(
        heading_frame(np.array([1.0, 0.0, 0.5]), math.pi / 2), [0.0, -1.0, 0.5], atol=1e-12
    )
    v = np.array([0.3, -1.2, 0.0])
    assert np.linalg.norm(heading_frame(v, 0.7)) == pytest.approx(np.linalg.norm(v))


def _contact(kind: str, other: str) -> Contact:
    return Contact(other, kind, np.zeros(3), np.array([0.0, 0.0, -1.0]), 0.0, 1.0)


def test_crash_rules() -> None:
    rules = CrashRules()
    slow = VehicleState.from_euler(velocity=(0.2, 0.0, 0.3))
    fast = VehicleState.from_euler(velocity=(0.0, 0.0, 1.5))
    tilted = VehicleState.from_euler(euler=(0.0, math.radians(70.0), 0.0))
    assert crash_reason([], slow, rules) is None
    assert crash_reason([_contact("floor", "floor")], slow, rules) is None  # a landing
    assert crash_reason([_contact("floor", "floor")], fast, rules) == "floor impact"
    assert crash_reason([_contact("wall", "walls[0]")], slow, rules) == "collision walls[0]"
    assert crash_reason([_contact("pillar", "pillar_a1")], slow, rules) == "collision pillar_a1"
    assert crash_reason([], tilted, rules) == "tipped over"


def test_hover_terms_by_hand() -> None:
    task = HoverTask(
        HoverWeights(position_weight=2.0, velocity_weight=1.0, attitude_weight=1.0, action_weight=0.5)
    )
    task.reset(load_floor_plan("corner"), np.random.default_rng(0))
    state = VehicleState.from_euler(
        position=(2.0, 5.0, -1.0), euler=(0.1, -0.2, 0.0), velocity=(0.0, 0.6, 0.8)
    )
    ctx = StepContext(state, np.array([0.5, 0, 0, 0]), np.zeros(4), 0.02, False, False)
    terms = task.rewards(ctx)
    assert terms["position"] == pytest.approx(-2.0 * 3.0 * 0.02)  # 3 m east of the point
    assert terms["velocity"] == pytest.approx(-1.0 * 1.0 * 0.02)
    assert terms["attitude"] == pytest.approx(-(0.01 + 0.04) * 0.02)
    assert terms["action"] == pytest.approx(-0.5 * 0.25)
    assert terms["alive"] == pytest.approx(2.0 * 0.02)
    assert terms["crash"] == 0.0
    crashed = StepContext(state, np.zeros(4), np.zeros(4), 0.02, True, False)
    assert task.rewards(crashed)["crash"] == -50.0
    assert not task.success(state)
    assert task.success(VehicleState.from_euler(position=(2.3, 2.3, -1.1)))


def test_navigate_draws_a_new_plan_per_episode_fixed_by_the_seed() -> None:
    env = gymnasium.make("uav_envs/QuadNavigate-v0")
    try:
        env.reset(seed=1)
        first = env.unwrapped.plan
        env.reset(seed=2)
        second = env.unwrapped.plan
        env.reset(seed=1)
        again = env.unwrapped.plan
        assert first.source != second.source
        assert first.source == again.source
        assert env.unwrapped.world.plan is again
        # The goal entry is the plan's goal seen from the start.
        obs, info = env.reset(seed=3)
        gx, gy, gh = next(iter(env.unwrapped.plan.goals.values()))
        rel = np.array([gx, gy, -gh]) - info["state"]["position"]
        assert np.linalg.norm(obs["goal"]) == pytest.approx(np.linalg.norm(rel), rel=1e-5)
    finally:
        env.close()


def test_navigate_with_a_fixed_plan() -> None:
    env = gymnasium.make("uav_envs/QuadNavigate-v0", floor_plan="corridor")
    try:
        env.reset(seed=0)
        assert env.unwrapped.plan.name == "corridor"
        np.testing.assert_allclose(env.unwrapped.task.goal_point(), [28.0, 1.25, -1.0])
    finally:
        env.close()


@pytest.mark.parametrize("bad", [-1.0, math.inf, math.nan, True, "1"])
def test_reward_weights_are_checked_once_on_construction(bad: object) -> None:
    with pytest.raises(TaskError, match=r"HoverTask: alive_bonus must be"):
        HoverWeights(alive_bonus=bad)  # type: ignore[arg-type]
    w = HoverWeights(alive_bonus=3)
    assert w.alive_bonus == 3.0 and isinstance(w.alive_bonus, float)
