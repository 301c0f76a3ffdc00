"""The wall-following potential field (7.1)-(7.4) against analytic forces and line fits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from baselines.planning import (
    ALPHA,
    SIGMA_1,
    SIGMA_2,
    WallFollowingPlanner,
    attractive_force,
    repulsive_force,
    side_points,
    virtual_target,
)

N_BEAMS = 7200


def full_circle(offset: float = 0.0) -> np.ndarray:
    """Beam angles evenly over the full circle, symmetric about ``offset`` [rad]."""
    step = 2 * math.pi / N_BEAMS
    return offset - math.pi + (np.arange(N_BEAMS) + 0.5) * step


def ranges_to_walls(angles: np.ndarray, walls: list[tuple[float, float]]) -> np.ndarray:
    """Nearest hit among infinite walls ``(normal angle, distance)``; 0 where none is hit."""
    best = np.full(angles.shape, np.inf)
    for b, d in walls:
        c = np.cos(angles - b)
        with np.errstate(divide="ignore"):
            r = np.where(c > 1e-12, d / c, np.inf)
        best = np.minimum(best, r)
    return np.where(np.isfinite(best), best, 0.0)


def test_constants_are_7_4():
    assert (SIGMA_1, SIGMA_2, ALPHA) == (2.0, 1.0, 0.05)


def test_attraction_of_the_target_two_metres_front_left():
    t = virtual_target("left")
    np.testing.assert_allclose(t, [math.sqrt(2), -math.sqrt(2)])
    f = attractive_force(t)
    # exp(-2^2 / (2 * 2^2)) along the unit vector to the target.
    np.testing.assert_allclose(f, math.exp(-0.5) * np.array([1.0, -1.0]) / math.sqrt(2))
    np.testing.assert_allclose(virtual_target("right")[1], math.sqrt(2))
    with pytest.raises(ValueError, match="side"):
        virtual_target("up")  # type: ignore[arg-type]


def test_repulsion_of_single_points():
    # One return 1 m ahead: exp(-1/2) / (sigma_2 K) towards it, K = 1.
    np.testing.assert_allclose(repulsive_force([[1.0, 0.0]]), [math.exp(-0.5), 0.0])
    # Two returns: the average, with K = 2.
    f = repulsive_force([[0.0, 2.0], [0.0, -0.5]])
    np.testing.assert_allclose(f, [0.0, (math.exp(-2.0) - math.exp(-0.125)) / 2])
    np.testing.assert_allclose(repulsive_force(np.zeros((0, 2))), [0.0, 0.0])


def _single_wall_repulsion_y(d: float) -> float:
    # Continuum of (7.3) for a wall on the left: K is half the beams, the integral over the left half.
    val, _ = quad(
        lambda a: math.exp(-(d**2) / (2 * SIGMA_2**2 * math.sin(a) ** 2)) * math.sin(a), -math.pi, 0.0
    )
    return val / (SIGMA_2 * math.pi)


def test_single_wall_repulsion_points_at_the_wall():
    d = 1.2
    a = full_circle()
    r = ranges_to_walls(a, [(-math.pi / 2, d)])
    pts = np.column_stack([r * np.cos(a), r * np.sin(a)])[r > 0]
    f = repulsive_force(pts)
    assert abs(f[0]) < 1e-12  # symmetric about the perpendicular
    assert f[1] == pytest.approx(_single_wall_repulsion_y(d), rel=1e-3)
    assert f[1] < 0.0  # towards the wall on the left, so F = F_att - F_rep pushes away from it


def test_corner_ahead_force_is_on_the_bisector():
    d = 0.9
    bisector = np.array([1.0, -1.0]) / math.sqrt(2)  # towards the front-left corner
    a = full_circle(offset=-math.pi / 4)
    r = ranges_to_walls(a, [(0.0, d), (-math.pi / 2, d)])
    planner = WallFollowingPlanner("left", max_speed=10.0)
    cmd = planner.plan(r, a, yaw=0.0)
    # Both walls and the target are symmetric about the bisector: so is the force.
    assert abs(cmd.repulsion[0] * bisector[1] - cmd.repulsion[1] * bisector[0]) < 1e-12
    assert abs(cmd.force[0] * bisector[1] - cmd.force[1] * bisector[0]) < 1e-12
    # Its size: returns on 3/4 of the circle; the front wall is hit first for a in (-pi/4, pi/2).
    integral, _ = quad(
        lambda x: math.exp(-(d**2) / (2 * SIGMA_2**2 * math.cos(x) ** 2)) * math.cos(x + math.pi / 4),
        -math.pi / 4,
        math.pi / 2,
    )
    rep = 2 * integral / (SIGMA_2 * 1.5 * math.pi)
    assert float(cmd.repulsion @ bisector) == pytest.approx(rep, rel=1e-3)
    assert float(cmd.force @ bisector) == pytest.approx(math.exp(-0.5) - rep, rel=1e-3)


def test_left_wall_is_held_at_the_force_balance():
    # Lateral balance of (7.1) beside a single left wall: exp(-1/2) sin(45 deg) = |F_rep,y|(d).
    d_star = brentq(lambda d: math.exp(-0.5) / math.sqrt(2) + _single_wall_repulsion_y(d), 0.05, 5.0)
    a = full_circle()
    planner = WallFollowingPlanner("left", max_speed=10.0)
    for d, sign in ((d_star - 0.1, 1.0), (d_star + 0.1, -1.0)):
        cmd = planner.plan(ranges_to_walls(a, [(-math.pi / 2, d)]), a, yaw=0.0)
        assert np.sign(cmd.velocity[1]) == sign  # too close: away (right, +y); too far: towards it
        assert cmd.velocity[0] > 0.0  # and always forward along the wall
    cmd = planner.plan(ranges_to_walls(a, [(-math.pi / 2, d_star)]), a, yaw=0.0)
    assert abs(cmd.force[1]) < 1e-3
    np.testing.assert_allclose(cmd.velocity, planner.speed_gain * cmd.force)


def test_heading_from_the_followed_side_only():
    # Left wall at -0.15 rad to the heading, right wall at 0.25 rad (the walls open up ahead, so
    # neither reaches the other side within the scan): only the followed one counts.
    a = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 1081)
    r = ranges_to_walls(a, [(-0.15 - math.pi / 2, 1.5), (0.25 + math.pi / 2, 1.5)])
    yaw = 1.0
    left = WallFollowingPlanner("left").plan(r, a, yaw)
    assert left.wall is not None
    assert left.wall.angle == pytest.approx(-0.15, abs=1e-9)
    assert left.heading == pytest.approx(yaw + 0.05 * -0.15, abs=1e-9)
    right = WallFollowingPlanner("right").plan(r, a, yaw)
    assert right.heading == pytest.approx(yaw + 0.05 * 0.25, abs=1e-9)


def test_side_points_and_speed_limit():
    pts = np.array([[1.0, -1.0], [1.0, 1.0], [2.0, -0.5]])
    np.testing.assert_allclose(side_points(pts, "left"), [[1.0, -1.0], [2.0, -0.5]])
    np.testing.assert_allclose(side_points(pts, "right"), [[1.0, 1.0]])
    planner = WallFollowingPlanner("left", speed_gain=5.0, max_speed=0.5)
    cmd = planner.plan(np.zeros(10), np.linspace(-1, 1, 10), yaw=0.3)  # no returns at all
    assert np.hypot(*cmd.velocity) == pytest.approx(0.5)
    assert cmd.wall is None and cmd.heading == 0.3
    with pytest.raises(ValueError, match="alpha"):
        WallFollowingPlanner(alpha=5.0)


def test_kinematic_vehicle_settles_beside_the_wall():
    # A vehicle that flies the velocity reference exactly, 10 Hz scans (UTM-30LX-like), a straight
    # wall along north 1.5 m to the left, starting 0.3 rad off. The heading closes by alpha of the
    # angle each scan, and the distance converges to the lateral force balance.
    a = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 1081)
    planner = WallFollowingPlanner("left")
    pos = np.array([0.0, 0.0])  # north, east; the wall is east = -1.5
    yaw = 0.3
    dt = 0.1
    for _ in range(1500):
        d = pos[1] + 1.5
        r = ranges_to_walls(a, [(-math.pi / 2 - yaw, d)])
        cmd = planner.plan(r, a, yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        pos = pos + dt * np.array(
            [c * cmd.velocity[0] - s * cmd.velocity[1], s * cmd.velocity[0] + c * cmd.velocity[1]]
        )
        yaw = cmd.heading
    assert abs(yaw) < 1e-6  # (1 - 0.05)^1500 of the initial 0.3 rad
    balance = brentq(
        lambda dd: planner.plan(ranges_to_walls(a, [(-math.pi / 2, dd)]), a, 0.0).force[1], 0.1, 3.0
    )
    assert pos[1] + 1.5 == pytest.approx(balance, abs=1e-3)
    assert 0.7 < balance < 1.0  # 0.83 m for this scan (docs/controllers.md)
