"""Obstacles under the scan plane: the vertical laser's returns, their memory, and the guidance.

- :func:`~baselines.agents.low_obstacles.level_body_points` against the Euler rotation of
  :func:`uav_envs.frames.euler_to_rotation` (a second implementation);
- :func:`~baselines.agents.low_obstacles.low_returns` on a vertical scan cast analytically at a
  crate ahead, a table and the wall beyond: the crate's face is taken, the floor, the table
  below the body and the wall the main laser sees are not;
- :class:`~baselines.agents.low_obstacles.LowObstacleMemory` gives a return back where it is
  after the vehicle moved and turned, and forgets it by age and distance;
- the wall follower climbs over a crate it saw in two scans (its top plus the clearance), not
  over a table under its body, and comes down beyond reach; its guidance with ``look_angle`` is
  the guidance of the turned scan, turned back.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.agents import wall_follow
from baselines.agents.base import AgentError
from baselines.agents.low_obstacles import LowObstacleMemory, level_body_points, low_returns
from baselines.agents.wall_follow import WallFollowAgent
from baselines.geometry import LaserGeometry
from uav_envs.frames import euler_to_rotation

FOV = math.radians(270.0)
N_BEAMS = 1081
#: The vertical laser of section 9.2.2: scan plane in the body x-z plane, 0.1 m below the CG.
VERTICAL = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


def _vertical_laser() -> LaserGeometry:
    return LaserGeometry(np.linspace(-FOV / 2, FOV / 2, N_BEAMS), VERTICAL, np.array([0.0, 0.0, 0.1]), 30.0)


def _cast_vertical(boxes: list[tuple[float, float, float]], height: float, wall: float) -> np.ndarray:
    """Ranges of the level vertical laser ``height`` [m] above the floor (its origin 0.1 m lower)
    at boxes ``(x_near, x_far, top)`` ahead standing on the floor, and a wall at ``x = wall``.

    Beam ``a`` (scanner frame) points along body ``(sin a, 0, cos a)``: ``a = 0`` down, ``a > 0``
    forward. Returns ``inf`` where a beam hits nothing.
    """
    z0 = height - 0.1  # the scanner's height above the floor
    out = np.full(N_BEAMS, np.inf)
    for k, a in enumerate(np.linspace(-FOV / 2, FOV / 2, N_BEAMS)):
        dx, dz = math.sin(a), -math.cos(a)  # dz up
        best = math.inf
        if dz < -1e-9:
            best = z0 / -dz  # the floor
        if dx > 1e-9:
            t = wall / dx
            if z0 + t * dz >= 0.0:
                best = min(best, t)
            for x0, x1, top in boxes:
                t = x0 / dx  # the near face
                if 0.0 <= z0 + t * dz <= top:
                    best = min(best, t)
                if dz < -1e-9:
                    t = (top - z0) / dz  # the top
                    if t > 0.0 and x0 <= t * dx <= x1:
                        best = min(best, t)
        out[k] = best
    return out


@pytest.mark.parametrize(("roll", "pitch"), [(0.0, 0.0), (0.05, -0.08), (-0.2, 0.3)])
def test_levelling_is_the_euler_rotation_less_the_heading(roll: float, pitch: float) -> None:
    p = np.random.default_rng(0).normal(size=(20, 3))
    want = p @ euler_to_rotation(roll, pitch, 0.0).T
    np.testing.assert_allclose(level_body_points(p, roll, pitch), want, atol=1e-12)


def test_the_crate_ahead_is_taken_the_floor_table_and_wall_are_not() -> None:
    laser = _vertical_laser()
    # At 1 m: a crate whose top is 0.1 m below the CG (inside the quadrotor's band -0.1 .. 0.225)
    # 1.5 m ahead, a table top 0.27 m below (under the body) from 0.5 m, the wall at 3.5 m.
    ranges = _cast_vertical([(1.5, 2.0, 0.9), (0.5, 1.0, 0.73)], 1.0, 3.5)
    levelled = level_body_points(laser.body_points(ranges), 0.0, 0.0)
    low = low_returns(levelled, -0.1, 0.225, wall_ahead=3.5)
    assert len(low) > 5
    np.testing.assert_allclose(low[:, 0], 1.5, atol=1e-6)  # the crate's face, nothing else
    np.testing.assert_allclose(low[:, 1], 0.0, atol=1e-9)
    assert np.all((low[:, 2] >= 0.1 - 1e-9) & (low[:, 2] < 0.225))  # from the crate's top down the band
    # The wall is in the band too; it goes on above it (and the main laser sees it ahead).
    assert np.any(np.isclose(low_returns(levelled, -0.1, 0.225, tall_gap=0.0)[:, 0], 3.5))
    np.testing.assert_allclose(low_returns(levelled, -0.1, 0.225)[:, 0], 1.5, atol=1e-6)
    # Tilted by 0.1 rad nose down, the levelled crate is still at 1.5 m (the cast is level, so
    # tilt the scan's points back by the attitude the agent reads).
    r = euler_to_rotation(0.0, 0.1, 0.0)
    tilted = laser.body_points(ranges) @ r  # body points of the same returns at pitch 0.1
    again = low_returns(level_body_points(tilted, 0.0, 0.1), -0.1, 0.225, wall_ahead=3.5)
    np.testing.assert_allclose(again[:, 0], 1.5, atol=1e-6)
    with pytest.raises(AgentError, match="top"):
        low_returns(levelled, 0.3, 0.2)
    # A crate 0.15 m above the CG, taller than the scan plane: the main laser's, left out.
    tall = _cast_vertical([(1.5, 2.0, 1.15)], 1.0, 3.5)
    shelf = low_returns(level_body_points(laser.body_points(tall), 0.0, 0.0), -0.1, 0.225, wall_ahead=3.5)
    assert len(shelf) == 0
    kept = low_returns(level_body_points(laser.body_points(tall), 0.0, 0.0), -0.1, 0.225, 3.5, tall_gap=0.0)
    assert len(kept) > 5


def test_the_memory_gives_a_return_back_where_it_is_and_forgets_it() -> None:
    memory = LowObstacleMemory(memory_time=5.0, max_distance=4.0, min_hits=1)
    # Seen 2 m ahead from (1, 1) heading 90 deg (y): the return is at (1, 3) in the odometry frame.
    memory.add(np.array([[2.0, 0.0, 0.1]]), np.array([1.0, 1.0]), math.pi / 2, 0.0, 1.0)
    memory.add(np.array([[2.0, 0.01, 0.2]]), np.array([1.0, 1.0]), math.pi / 2, 0.1, 1.0)  # the same cell
    assert len(memory) == 1
    # The latest: 0.01 m right of (1, 3) looking along y, that is (0.99, 3); from (2, 3)
    # heading 180 deg (-x) it is 1.01 m straight ahead.
    np.testing.assert_allclose(memory.points(np.array([2.0, 3.0]), math.pi), [[1.01, 0.0]], atol=1e-9)
    assert memory.highest(np.array([2.0, 3.0]), 1.1) == pytest.approx(0.9)  # 1 m - 0.1, the higher
    assert memory.highest(np.array([2.0, 3.0]), 0.9) == -math.inf
    memory.add(np.zeros((0, 2)), np.array([2.0, 3.0]), math.pi, 4.0)
    assert len(memory) == 1
    memory.add(np.zeros((0, 2)), np.array([2.0, 3.0]), math.pi, 5.2)  # 5.1 s unseen
    assert len(memory) == 0
    memory.add(np.array([[1.0, 0.0, 0.0]]), np.zeros(2), 0.0, 0.0)
    memory.add(np.zeros((0, 2)), np.array([5.5, 0.0]), 0.0, 0.1)  # 4.5 m away
    assert len(memory) == 0
    with pytest.raises(AgentError, match="positive"):
        LowObstacleMemory(cell=0.0)
    # By default a cell counts once seen in two scans: a stray return does not.
    twice = LowObstacleMemory()
    twice.add(np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]), np.zeros(2), 0.0, 0.0)
    twice.add(np.array([[1.0, 0.0, 0.0]]), np.zeros(2), 0.0, 0.025)
    np.testing.assert_allclose(twice.points(np.zeros(2), 0.0), [[1.0, 0.0]])


def _laser() -> LaserGeometry:
    return LaserGeometry(np.linspace(-FOV / 2, FOV / 2, N_BEAMS), np.eye(3), np.zeros(3), 30.0)


def _agent(**kwargs: object) -> WallFollowAgent:
    agent = WallFollowAgent("quadrotor", 0.02, _laser(), 101325.0, **kwargs)  # type: ignore[arg-type]
    agent.t, agent.t0 = 10.0, 0.0  # cruising
    agent.planner = None
    return agent


def _wall(x0: float, x1: float, y: float, step: float = 0.02) -> np.ndarray:
    xs = np.arange(x0, x1, step)
    return np.column_stack([xs, np.full_like(xs, y)])


def test_the_follower_climbs_over_a_crate_it_saw_and_not_over_a_table() -> None:
    agent = _agent(height_laser=_vertical_laser(), low_band=(-0.1, 0.225), climb_clearance=0.325)
    x = agent.kf.x
    x[2] = -1.0  # at 1 m
    agent.kf.x = x
    agent.wall_ahead = 3.5  # as the guidance finds it in the main scan
    table = _cast_vertical([(0.5, 1.2, 0.74)], 1.0, 3.5)  # a table top 0.26 m below the CG
    for k in range(3):
        agent._see_low({"height_laser": table}, {"sample_time": {"height_laser": 0.025 * k}}, 0.0, 0.0)
    assert agent.height_ref == 1.0 and len(agent.low_memory) == 0
    crate = _cast_vertical([(1.2, 1.8, 0.9)], 1.0, 3.5)  # a crate top 0.1 m below it, 1.2 m ahead
    agent._see_low({"height_laser": crate}, {"sample_time": {"height_laser": 0.1}}, 0.0, 0.0)
    assert agent.height_ref == 1.0  # one scan is not enough
    agent._see_low({"height_laser": crate}, {"sample_time": {"height_laser": 0.125}}, 0.0, 0.0)
    assert agent.height_ref == pytest.approx(0.9 + 0.325, abs=1e-9)  # its top plus the clearance
    # Further than CLIMB_RADIUS from it, back to the set height.
    x[0] = -wall_follow.CLIMB_RADIUS - 0.1
    agent.kf.x = x
    agent._see_low({"height_laser": table}, {"sample_time": {"height_laser": 0.15}}, 0.0, 0.0)
    assert agent.height_ref == 1.0
    assert agent.low_memory.highest(x[:2], 10.0) == pytest.approx(0.9, abs=1e-9)  # still kept


@pytest.mark.parametrize("side", ["left", "right"])
def test_the_look_angle_turns_the_guidance_and_keeps_its_heading_change(side: str) -> None:
    ranges = np.zeros(N_BEAMS)
    sign = -1.0 if side == "left" else 1.0
    ahead = np.column_stack([np.full(40, 2.0), np.linspace(-2, 2, 40)])
    pts = np.vstack([_wall(-3.0, 2.0, 1.4 * sign), ahead])
    look = math.radians(20.0)
    plain, turned = _agent(side=side), _agent(side=side, look_angle=look)
    # The heading is ``look`` to the open side of the travel: the scan, seen from the travel frame,
    # is the heading frame's turned by ``+look`` (left) or ``-look`` (right).
    a = look if side == "left" else -look
    c, s = math.cos(a), math.sin(a)
    r = np.array([[c, -s], [s, c]])
    # The same scene seen from a heading turned by ``a``: its points are the scene turned by -a.
    seen = pts @ r  # r.T applied to each point
    p_t, v_t, dpsi_t = turned.guidance(seen, ranges)
    p_0, v_0, dpsi_0 = plain.guidance(pts, ranges)
    np.testing.assert_allclose(r @ p_t, p_0, atol=1e-9)
    np.testing.assert_allclose(r @ v_t, v_0, atol=1e-9)
    assert dpsi_t == pytest.approx(dpsi_0, abs=1e-12)
    with pytest.raises(AgentError, match="look_angle"):
        _agent(look_angle=1.0)
