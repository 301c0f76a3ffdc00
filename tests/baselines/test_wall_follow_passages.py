"""The wall follower in passages narrower than twice its set distance (doors, pillars, corridors).

Before, only the followed side's structure set the reference, (4.65): ``p_r = (d - r) n`` with
``r`` = 1.4 m, so in a passage narrower than 2.8 m the vehicle held 1.4 m from the followed side
and passed the other as near as the passage made it (0.49 m from a door's far jamb in a
generated plan, 0.77 m from a pillar 1.2 m from the wall, ``bench/wallfollow_variety.py``). Now it
holds the middle there. The truth here is the geometry of the synthetic scans and plans.
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents import make_agent
from baselines.agents.base import run_agent_step
from baselines.agents.wall_follow import WallFollowAgent
from uav_envs.maps import FloorPlan


@pytest.fixture(scope="module")
def agent() -> WallFollowAgent:
    env = gymnasium.make("uav_envs/QuadWallFollow-v0")
    try:
        a = make_agent("quadrotor-wallfollow-sensors", env)
    finally:
        env.close()
    assert isinstance(a, WallFollowAgent) and a.distance == 1.4 and a.side == "left"
    a.planner = None  # the potential field only steers far from everything
    return a


def walls_scan(left: float, right: float, step: float = 0.02) -> np.ndarray:
    """Returns of two walls along the heading, ``left`` m on the left (y < 0) and ``right`` on the right."""
    x = np.arange(-6.0, 10.0, step)
    return np.vstack(
        [np.column_stack([x, np.full_like(x, -left)]), np.column_stack([x, np.full_like(x, right)])]
    )


def reference(agent: WallFollowAgent, points: np.ndarray, squeeze: bool) -> np.ndarray:
    agent.reset()
    agent.squeeze = squeeze
    try:
        p_ref, _, _ = agent.guidance(points, np.zeros(0))
    finally:
        agent.squeeze = True
    return np.asarray(p_ref)


@pytest.mark.parametrize(("left", "right"), [(1.4, 0.6), (1.2, 1.0), (0.9, 1.3)])
def test_in_a_corridor_narrower_than_twice_the_distance_it_holds_the_middle(
    agent: WallFollowAgent, left: float, right: float
) -> None:
    middle = 0.5 * (left + right)  # the corridor's centre line, from the two walls
    p_ref = reference(agent, walls_scan(left, right), squeeze=True)
    # The reference position across the corridor (y, right positive) is on the centre line.
    assert right - p_ref[1] == pytest.approx(middle, abs=0.02)
    assert left + p_ref[1] == pytest.approx(middle, abs=0.02)
    # Before: 1.4 m from the left wall, whatever the right one.
    before = reference(agent, walls_scan(left, right), squeeze=False)
    assert left + before[1] == pytest.approx(1.4, abs=0.02)


@pytest.mark.parametrize(("left", "right"), [(1.4, 1.4), (1.4, 2.5), (1.1, 1.9)])
def test_where_the_distance_fits_it_is_the_thesis_reference(
    agent: WallFollowAgent, left: float, right: float
) -> None:
    # d + d_o >= 2 r: (4.65), p_r = (d - r) n, n towards the left wall, (0, -1).
    p_ref = reference(agent, walls_scan(left, right), squeeze=True)
    np.testing.assert_allclose(p_ref, [0.0, -(left - 1.4)], atol=0.02)
    np.testing.assert_allclose(reference(agent, walls_scan(left, right), squeeze=False), p_ref, atol=1e-12)


def test_a_pillar_on_the_other_side_nearer_than_twice_the_distance_is_kept_off(
    agent: WallFollowAgent,
) -> None:
    # A round pillar 0.2 m in radius 1.2 m to the right, abeam; the wall 1.4 m on the left.
    x = np.arange(-6.0, 10.0, 0.02)
    a = np.linspace(0.0, 2 * math.pi, 200, endpoint=False)
    pillar = np.column_stack([0.2 * np.cos(a), 1.4 + 0.2 * np.sin(a)])
    pillar = pillar[pillar[:, 1] < 1.4]  # the face towards the vehicle
    pts = np.vstack([np.column_stack([x, np.full_like(x, -1.4)]), pillar])
    p_ref = reference(agent, pts, squeeze=True)
    # Held at the middle of the 2.6 m between the wall and the pillar's face: 1.3 m from each.
    assert 1.4 + p_ref[1] == pytest.approx(1.3, abs=0.03)
    assert reference(agent, pts, squeeze=False)[1] == pytest.approx(0.0, abs=0.02)


def corridor_plan(width: float) -> FloorPlan:
    """A closed corridor 16 m long (north) and ``width`` wide; faces x = 0, 16, y = 0, width."""
    return FloorPlan.from_dict(
        {
            "name": "narrow_corridor",
            "bounds": {"x": [0.2, 15.8], "y": [0.2, width - 0.2], "height": [0.0, 2.8]},
            "walls": [
                {
                    "points": [
                        [-0.1, -0.1],
                        [16.1, -0.1],
                        [16.1, width + 0.1],
                        [-0.1, width + 0.1],
                        [-0.1, -0.1],
                    ],
                    "thickness": 0.2,
                    "height": 3.0,
                }
            ],
            # 1.4 m from the west wall (y = 0, on the left flying north), 0.8 m from the east one.
            "starts": {"wall_follow": {"position": [2.0, 1.4], "height": 1.0, "yaw_deg": 0}},
            "waypoints": {"wall_loop": [[2.0, 1.1, 1.0], [14.0, 1.1, 1.0]]},
        }
    )


@pytest.mark.slow
def test_the_quadrotor_flies_down_a_narrow_corridor_in_its_middle() -> None:
    width = 2.2
    env = gymnasium.make("uav_envs/QuadWallFollow-v0", floor_plan=corridor_plan(width), max_episode_steps=300)
    try:
        agent = make_agent("quadrotor-wallfollow-sensors", env)
        obs, info = env.reset(seed=0)
        agent.reset(seed=0)
        ys = []
        for _ in range(300):
            obs, _, terminated, truncated, info = env.step(run_agent_step(agent, obs, info))
            assert not info["collision"], info["crash_reason"]
            ys.append(float(info["state"]["position"][1]))
            if terminated or truncated:
                break
    finally:
        env.close()
    y = np.array(ys[-100:])  # the last 2 s of 6
    # The centre line is y = width / 2 = 1.1 m (the distance to either face). Measured: within
    # 0.034 m of it; without the middle (squeeze=False) 0.35 m off, 1.4 m from the west face.
    assert len(y) == 100 and np.max(np.abs(y - width / 2)) < 0.1
