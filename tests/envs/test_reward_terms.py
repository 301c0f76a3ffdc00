"""Every task's reward terms through ``gymnasium.make``, against the documented formulas by hand.

Each test makes an environment with non-default weights and a non-default control rate (so that a
wrong weight or a wrong ``dt`` fails), steps it with known sticks and evaluates each term's
formula from the module docstrings of :mod:`uav_envs.tasks` on ``info["state"]``, the (clipped)
sticks, the sticks of the step before (the quadrotor's trim sticks are zero, spec sheet) and
``dt = 1 / control_hz``. The goal points and paths come from the packaged plans' YAML files
(copied here as literals) or from small plans built in the test.
"""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from uav_envs.maps import FloorPlan, load_floor_plan

#: Control rate of every test [Hz]: not the default 50, so that a term using a fixed dt fails.
CONTROL_HZ = 25.0
DT = 1.0 / CONTROL_HZ
#: Sticks of the steps: the first clips (1.5 -> 1.0, -1.25 -> -1.0); all are exact in float32.
ACTIONS = (
    np.array([0.25, -1.25, 0.125, 0.5], np.float32),
    np.array([-0.5, 0.375, 0.0, 1.5], np.float32),
)
CLIPPED = (np.array([0.25, -1.0, 0.125, 0.5]), np.array([-0.5, 0.375, 0.0, 1.0]))
#: The quadrotor's trim sticks (spec sheet: "zero in hover"): the previous action after a reset.
QUAD_TRIM = np.zeros(4)


def close(value: float) -> Any:
    """``pytest.approx`` at the tolerance of these tests (1e-9 relative)."""
    return pytest.approx(value, rel=1e-9, abs=1e-12)


def make(env_id: str, **kwargs: Any) -> gymnasium.Env:
    return gymnasium.make(env_id, noise=False, laser=None, control_hz=CONTROL_HZ, **kwargs)


def norm(v: Any) -> float:
    a = np.asarray(v, dtype=np.float64)
    return math.sqrt(float(np.sum(a * a)))


def stick_change(a: np.ndarray, a_prev: np.ndarray) -> float:
    d = a - a_prev
    return float(np.sum(d * d))


def assert_reward_is_the_sum(reward: SupportsFloat, info: dict[str, Any], terms: tuple[str, ...]) -> None:
    keys = {k for k in info if k.startswith("reward_")}
    assert keys == {f"reward_{t}" for t in terms}
    assert float(reward) == pytest.approx(math.fsum(info[f"reward_{t}"] for t in terms), abs=1e-12)


def heading_frame(v: np.ndarray, yaw: float) -> np.ndarray:
    """NED vector turned by ``yaw`` about down (x along the heading, y to its right)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])


# ---------------------------------------------------------------------------------------- hover
HOVER_TERMS = ("alive", "position", "velocity", "attitude", "action", "crash")
HOVER_WEIGHTS = {
    "position_weight": 1.7,
    "velocity_weight": 0.45,
    "attitude_weight": 2.3,
    "action_weight": 0.07,
    "alive_bonus": 3.1,
    "crash_penalty": 37.5,
}
#: ``corner.yaml``: ``hover_point`` at (2, 2), 1 m up, as NED.
HOVER_POINT = np.array([2.0, 2.0, -1.0])


def hover_terms(info: dict[str, Any], a: np.ndarray, a_prev: np.ndarray, w: dict[str, float]) -> dict:
    p, v, e = (info["state"][k] for k in ("position", "velocity", "euler"))
    return {
        "alive": w["alive_bonus"] * DT,
        "position": -w["position_weight"] * norm(p - HOVER_POINT) * DT,
        "velocity": -w["velocity_weight"] * norm(v) * DT,
        "attitude": -w["attitude_weight"] * (e[0] ** 2 + e[1] ** 2) * DT,
        "action": -w["action_weight"] * stick_change(a, a_prev),
        "crash": 0.0,
    }


def test_hover_terms_by_hand() -> None:
    env = make("uav_envs/QuadHover-v0", **HOVER_WEIGHTS)
    try:
        _, info = env.reset(seed=3)
        assert all(info[f"reward_{t}"] == 0.0 for t in HOVER_TERMS)  # no step yet
        prev = QUAD_TRIM
        for action, clipped in zip(ACTIONS, CLIPPED, strict=True):
            _, reward, terminated, truncated, info = env.step(action)
            assert not terminated and not truncated
            expected = hover_terms(info, clipped, prev, HOVER_WEIGHTS)
            for term in HOVER_TERMS:
                assert info[f"reward_{term}"] == close(expected[term]), term
            assert_reward_is_the_sum(reward, info, HOVER_TERMS)
            prev = clipped
        # The vehicle has moved, tilted and sped up: every state term is really exercised.
        assert info["reward_velocity"] < 0.0 and info["reward_attitude"] < 0.0
    finally:
        env.close()


def test_coaxial_hover_prices_the_first_stick_change_from_its_trim() -> None:
    # The coaxial helicopter's trim throttle is +0.046 (spec sheet), the sticks before step 1.
    env = make("uav_envs/CoaxialHover-v0", **HOVER_WEIGHTS)
    try:
        env.reset(seed=0)
        unwrapped: Any = env.unwrapped
        trim = np.asarray(unwrapped.airframe.trim()[0], dtype=np.float64)
        assert trim[2] == pytest.approx(0.046, abs=5e-4) and not np.any(trim[[0, 1, 3]])
        _, reward, _, _, info = env.step(ACTIONS[0])
        expected = hover_terms(info, CLIPPED[0], trim, HOVER_WEIGHTS)
        for term in HOVER_TERMS:
            assert info[f"reward_{term}"] == close(expected[term]), term
        assert_reward_is_the_sum(reward, info, HOVER_TERMS)
    finally:
        env.close()


def test_hover_success_is_the_cylinder_round_the_point() -> None:
    # Radius 0.4 m horizontally, 0.2 m in height; the starts are perturbed by up to 0.5 m
    # horizontally and 0.25 m in height, so some seeds start inside and some outside.
    env = make("uav_envs/QuadHover-v0", success_radius=0.4)
    try:
        flags = []
        for seed in range(12):
            _, info = env.reset(seed=seed)
            e = info["state"]["position"] - HOVER_POINT
            inside = bool(math.hypot(e[0], e[1]) <= 0.4 and abs(e[2]) <= 0.2)
            assert info["is_success"] is inside, seed
            flags.append(inside)
        assert any(flags) and not all(flags)
    finally:
        env.close()


# ------------------------------------------------------------------------------- wall following
WALL_TERMS = ("alive", "progress", "speed", "offset", "height", "heading", "action", "crash")
WALL_WEIGHTS = {
    "target_speed": 0.8,
    "progress_weight": 1.9,
    "speed_weight": 0.35,
    "offset_weight": 2.7,
    "height_weight": 1.3,
    "heading_weight": 0.85,
    "action_weight": 0.045,
    "alive_bonus": 1.6,
    "crash_penalty": 41.0,
}


def test_wall_follow_terms_by_hand() -> None:
    # hall_pillars.yaml: ``wall_loop`` starts with the leg (2, 1.4) -> (28.6, 1.4) at 1 m, due
    # north. Near its start the arc length is s = x - 2, the signed offset is y - 1.4 (east of a
    # northward leg is on the right, positive), the path direction is north (heading 0) and the
    # speed along the path is the north velocity.
    w = WALL_WEIGHTS
    env = make("uav_envs/QuadWallFollow-v0", **w)
    try:
        _, info = env.reset(seed=0)
        x_prev = float(info["state"]["position"][0])
        assert 2.0 < x_prev < 2.5  # past the loop's start vertex: on the first leg
        prev = QUAD_TRIM
        for action, clipped in zip(ACTIONS, CLIPPED, strict=True):
            _, reward, terminated, _, info = env.step(action)
            assert not terminated
            p, v, e = (info["state"][k] for k in ("position", "velocity", "euler"))
            expected = {
                "alive": w["alive_bonus"] * DT,
                "progress": w["progress_weight"] * (p[0] - x_prev),
                "speed": -w["speed_weight"] * abs(v[0] - w["target_speed"]) * DT,
                "offset": -w["offset_weight"] * abs(p[1] - 1.4) * DT,
                "height": -w["height_weight"] * abs(-p[2] - 1.0) * DT,
                "heading": -w["heading_weight"] * (1.0 - math.cos(e[2])) * DT,
                "action": -w["action_weight"] * stick_change(clipped, prev),
                "crash": 0.0,
            }
            for term in WALL_TERMS:
                assert info[f"reward_{term}"] == close(expected[term]), term
            assert_reward_is_the_sum(reward, info, WALL_TERMS)
            assert info["is_success"] is False
            x_prev, prev = float(p[0]), clipped
        assert info["reward_heading"] < 0.0 and info["reward_offset"] < 0.0
    finally:
        env.close()


# ------------------------------------------------------------------------------------ waypoints
WAYPOINT_TERMS = ("alive", "progress", "height", "waypoint", "action", "crash")
WAYPOINT_WEIGHTS = {
    "reach_radius": 0.6,
    "progress_weight": 1.45,
    "height_weight": 2.2,
    "waypoint_bonus": 13.0,
    "action_weight": 0.035,
    "alive_bonus": 0.75,
    "crash_penalty": 29.0,
}


def lab_room_with(path: list[list[float]]) -> FloorPlan:
    """The lab room with its ``rectangle`` path replaced by ``path`` (rows x, y, height [m])."""
    data = load_floor_plan("lab_room").to_dict()
    data["waypoints"] = {"rectangle": path}
    return FloorPlan.from_dict(data)


def waypoint_ned(row: list[float]) -> np.ndarray:
    return np.array([row[0], row[1], -row[2]])


def test_waypoint_terms_by_hand_through_a_reached_waypoint() -> None:
    # The second waypoint lies within reach of every start (start noise +-0.2 m horizontally:
    # at most 0.49 m away), the third 5.3 m on and 0.3 m higher, the fourth elsewhere.
    path = [[1.5, 1.2, 1.0], [1.7, 1.2, 1.2], [7.0, 1.2, 1.5], [7.0, 5.8, 0.8]]
    w = WAYPOINT_WEIGHTS
    env = make("uav_envs/QuadWaypoints-v0", floor_plan=lab_room_with(path), **w)
    try:
        _, info = env.reset(seed=1)
        p0 = info["state"]["position"]
        assert p0[2] == pytest.approx(-1.0)  # the first waypoint's height
        # Step 1: the second waypoint is reached; progress is measured to it, the height error
        # and the following distance to the third (the new current waypoint).
        _, reward, terminated, _, info = env.step(ACTIONS[0])
        p1 = info["state"]["position"]
        assert norm(p1 - waypoint_ned(path[1])) <= 0.6 and not terminated
        expected = {
            "alive": w["alive_bonus"] * DT,
            "progress": w["progress_weight"]
            * (norm(p0 - waypoint_ned(path[1])) - norm(p1 - waypoint_ned(path[1]))),
            "height": -w["height_weight"] * abs(-p1[2] - 1.5) * DT,
            "waypoint": 13.0,
            "action": -w["action_weight"] * stick_change(CLIPPED[0], QUAD_TRIM),
            "crash": 0.0,
        }
        for term in WAYPOINT_TERMS:
            assert info[f"reward_{term}"] == close(expected[term]), term
        assert_reward_is_the_sum(reward, info, WAYPOINT_TERMS)
        assert info["is_success"] is False
        # Step 2: no waypoint; progress towards the third from where step 1 ended.
        obs, reward, _, _, info = env.step(ACTIONS[1])
        p2 = info["state"]["position"]
        target = waypoint_ned(path[2])
        expected = {
            "alive": w["alive_bonus"] * DT,
            "progress": w["progress_weight"] * (norm(p1 - target) - norm(p2 - target)),
            "height": -w["height_weight"] * abs(-p2[2] - 1.5) * DT,
            "waypoint": 0.0,
            "action": -w["action_weight"] * stick_change(CLIPPED[1], CLIPPED[0]),
            "crash": 0.0,
        }
        for term in WAYPOINT_TERMS:
            assert info[f"reward_{term}"] == close(expected[term]), term
        assert_reward_is_the_sum(reward, info, WAYPOINT_TERMS)
        # The goal entry is the third waypoint in the heading frame.
        np.testing.assert_allclose(
            obs["goal"], heading_frame(target - p2, float(info["state"]["euler"][2])), atol=1e-5
        )
    finally:
        env.close()


def test_reaching_the_last_waypoint_ends_the_episode_as_a_success() -> None:
    path = [[1.5, 1.2, 1.0], [1.6, 1.3, 1.1]]
    w = WAYPOINT_WEIGHTS
    env = make("uav_envs/QuadWaypoints-v0", floor_plan=lab_room_with(path), **w)
    try:
        _, info = env.reset(seed=2)
        assert info["is_success"] is False
        _, reward, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        assert terminated and not truncated
        assert info["is_success"] is True
        assert info["reward_waypoint"] == 13.0 and info["reward_crash"] == 0.0
        assert info["reward_height"] == close(-2.2 * abs(-info["state"]["position"][2] - 1.1) * DT)
        assert_reward_is_the_sum(reward, info, WAYPOINT_TERMS)
    finally:
        env.close()


# ------------------------------------------------------------------------------------- navigate
NAVIGATE_TERMS = ("alive", "progress", "goal", "action", "crash")
NAVIGATE_WEIGHTS = {
    "progress_weight": 2.6,
    "goal_bonus": 71.0,
    "action_weight": 0.055,
    "alive_bonus": 0.35,
    "crash_penalty": 33.0,
}
#: ``corridor.yaml``: start ``default`` at (2, 1.25), 1 m up; goal ``far_end`` at (28, 1.25), 1 m up.
CORRIDOR_START = np.array([2.0, 1.25, -1.0])
CORRIDOR_GOAL = np.array([28.0, 1.25, -1.0])


def test_navigate_terms_by_hand() -> None:
    w = NAVIGATE_WEIGHTS
    env = make("uav_envs/QuadNavigate-v0", floor_plan="corridor", goal_radius=0.7, **w)
    try:
        _, info = env.reset(seed=4)
        # The start is the plan's start pose, unperturbed (only the heading is drawn).
        np.testing.assert_allclose(info["state"]["position"], CORRIDOR_START, atol=1e-9)
        p_prev, prev = info["state"]["position"], QUAD_TRIM
        for action, clipped in zip(ACTIONS, CLIPPED, strict=True):
            _, reward, terminated, _, info = env.step(action)
            assert not terminated
            p = info["state"]["position"]
            expected = {
                "alive": w["alive_bonus"] * DT,
                "progress": w["progress_weight"] * (norm(p_prev - CORRIDOR_GOAL) - norm(p - CORRIDOR_GOAL)),
                "goal": 0.0,
                "action": -w["action_weight"] * stick_change(clipped, prev),
                "crash": 0.0,
            }
            for term in NAVIGATE_TERMS:
                assert info[f"reward_{term}"] == close(expected[term]), term
            assert_reward_is_the_sum(reward, info, NAVIGATE_TERMS)
            assert info["is_success"] is False
            p_prev, prev = p, clipped
        assert info["reward_progress"] != 0.0
    finally:
        env.close()


def test_navigate_goal_reached_pays_the_bonus_and_ends_as_a_success() -> None:
    # A goal radius of 26.5 m takes in the start, 26 m from the goal: reached on the first step.
    env = make("uav_envs/QuadNavigate-v0", floor_plan="corridor", goal_radius=26.5, **NAVIGATE_WEIGHTS)
    try:
        _, info = env.reset(seed=0)
        assert info["is_success"] is False
        _, reward, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        assert terminated and not truncated and info["is_success"] is True
        assert info["reward_goal"] == 71.0 and info["reward_crash"] == 0.0
        assert_reward_is_the_sum(reward, info, NAVIGATE_TERMS)
    finally:
        env.close()


# ---------------------------------------------------------------------- leaving the bounds, all
@pytest.mark.parametrize(
    ("env_id", "kwargs", "terms", "ceiling"),
    [
        ("uav_envs/QuadHover-v0", HOVER_WEIGHTS, HOVER_TERMS, 3.0),
        ("uav_envs/QuadWallFollow-v0", WALL_WEIGHTS, WALL_TERMS, 4.0),
        ("uav_envs/QuadWaypoints-v0", WAYPOINT_WEIGHTS, WAYPOINT_TERMS, 2.8),
        ("uav_envs/QuadNavigate-v0", {**NAVIGATE_WEIGHTS, "floor_plan": "corridor"}, NAVIGATE_TERMS, 2.8),
    ],
)
def test_leaving_the_bounds_costs_the_crash_penalty_once(
    env_id: str, kwargs: dict[str, Any], terms: tuple[str, ...], ceiling: float
) -> None:
    # Full throttle climbs at 5.75 m/s (5.4) through the top of the plan's bounds (its YAML).
    env = make(env_id, **kwargs)
    try:
        env.reset(seed=0)
        for _ in range(100):
            _, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, 1.0, 0.0], np.float32))
            assert not truncated
            assert_reward_is_the_sum(reward, info, terms)
            if terminated:
                break
            assert info["reward_crash"] == 0.0
        # Where the plan has a ceiling 0.2 m above the bounds (lab room, corridor) the vehicle
        # also touches it in the same step; either way the penalty is paid once.
        assert terminated and info["out_of_bounds"] is True
        assert info["collision"] is (info["crash_reason"] == "collision ceiling")
        assert -info["state"]["position"][2] > ceiling
        assert info["reward_crash"] == -kwargs["crash_penalty"]
        if "is_success" in info:
            assert info["is_success"] is False
    finally:
        env.close()
