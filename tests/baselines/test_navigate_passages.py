"""Narrow passages: the route on a door's exact middle, the slow leg through it, the hold before it."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from baselines.agents.base import AgentError
from baselines.agents.navigate import (
    NavigateConfig,
    SettleHold,
    SolidDistance,
    clearance_grid,
    plan_route_legs,
    route_trajectory,
    tight_legs,
)
from baselines.agents.waypoints import WaypointTrajectory
from baselines.planning.grid import ClearanceGrid, PlanningError, centre_passages, min_distance_along
from tests.baselines.door_plans import two_rooms


def _through_door(route: np.ndarray) -> np.ndarray:
    """The route's points (0.5 mm apart) between the door's faces x = 3.9 and 4.1."""
    pts = np.vstack(
        [a + u * (b - a) for a, b in itertools.pairwise(route[:, :2]) for u in np.linspace(0, 1, 4000)]
    )
    return pts[np.abs(pts[:, 0] - 4.0) <= 0.1]


@pytest.mark.parametrize(("door", "centre"), [(1.0, 2.0), (1.0, 2.03), (1.1, 2.0)])
def test_the_route_passes_a_narrow_door_at_its_exact_middle(door: float, centre: float) -> None:
    """The quadrotor (0.43 m) in a 1.0-1.1 m door: the grid's ridge lies up to half a cell (0.05 m)
    off the door's middle, which is most of the 0.07 m the door leaves; the centred route is on
    the middle to 5 mm across the whole door depth (the door's middle line, by geometry), and the
    door is one straight leg, flown at ``narrow_speed``."""
    radius, config = 0.43, NavigateConfig()
    start, goal = np.array([2.0, 2.0, -1.0]), np.array([6.0, 2.0, -1.0])
    plan = two_rooms(door, centre)
    route, legs = plan_route_legs(plan, start, goal, radius, config)
    inside = _through_door(route)
    assert len(inside) and np.max(np.abs(inside[:, 1] - centre)) <= 0.005
    old = plan_route_legs(plan, start, goal, radius, NavigateConfig(centre_passages=False, min_spare=0.0))[0]
    assert np.max(np.abs(_through_door(old)[:, 1] - centre)) >= 0.02  # the case this covers
    # The door is one leg (the corners before and after it), tight; the others are not.
    through = [k for k, (a, b) in enumerate(itertools.pairwise(route[:, :2])) if a[0] < 3.9 and b[0] > 4.1]
    assert len(through) == 1 and tight_legs(legs, radius, config).tolist() == [
        k == through[0] for k in range(len(legs))
    ]
    traj = route_trajectory(route, legs, radius, config)
    assert traj.speeds[through[0]] == pytest.approx(config.narrow_speed)
    # Every point of the route keeps the radius from the exact geometry.
    exact = SolidDistance(
        plan, 1.0, radius + config.margin, clearance_grid(plan, 1.0, radius + config.margin)
    )
    assert (
        min(min_distance_along(exact, a, b) for a, b in itertools.pairwise(route[:, :2])) >= door / 2 - 0.005
    )


def test_a_route_without_tight_legs_is_the_pruned_route() -> None:
    """A 1.6 m door leaves more than the pruning's clearance: nothing is moved or slowed."""
    radius = 0.43
    plan = two_rooms(1.6, 2.2)
    start, goal = np.array([2.0, 2.0, -1.0]), np.array([6.0, 2.0, -1.0])
    on = plan_route_legs(plan, start, goal, radius, NavigateConfig())
    off = plan_route_legs(plan, start, goal, radius, NavigateConfig(centre_passages=False, min_spare=0.0))
    assert np.array_equal(on[0], off[0]) and np.array_equal(on[1], off[1])
    assert not np.any(tight_legs(on[1], radius, NavigateConfig()))


def test_centre_passages_against_the_analytic_middle_of_a_slot() -> None:
    """A slot between the faces y = 1.0 and y = 1.93 (middle 1.465) from x = 2 to 3; the distance
    to the two faces is analytic. The chain of cell centres at y = 1.45 becomes one leg on the
    middle line, and the corners of the wide stretches stay where they were."""

    def distance(points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        dx = np.maximum(np.maximum(2.0 - p[:, 0], p[:, 0] - 3.0), 0.0)
        below, above = p[:, 1] - 1.0, 1.93 - p[:, 1]
        return np.minimum(
            np.hypot(dx, np.maximum(below, 0.0) * (dx > 0) + below * (dx == 0)),
            np.hypot(dx, np.maximum(above, 0.0) * (dx > 0) + above * (dx == 0)),
        )

    # A grid whose clearance is below 0.6 only inside the slot.
    xs = (np.arange(50) + 0.5) * 0.1
    ys = (np.arange(30) + 0.5) * 0.1
    gx, _ = np.meshgrid(xs, ys, indexing="ij")
    d = np.where((gx > 1.9) & (gx < 3.1), 0.45, 1.0)
    grid = ClearanceGrid(d, (0.0, 0.0), 0.1)
    chain = np.array(
        [
            [0.5, 1.45],
            [1.85, 1.45],
            *[[x, 1.45] for x in np.arange(1.95, 3.1, 0.1)],
            [3.15, 1.45],
            [4.5, 1.45],
        ]
    )
    out = centre_passages(grid, distance, chain, 0.6, 0.5)
    assert np.array_equal(out[0], chain[0]) and np.array_equal(out[-1], chain[-1])
    assert len(out) == 4  # start, the corners either side of the slot, goal
    assert np.all(np.abs(out[1:-1, 1] - 1.465) <= 0.0026)  # 41 offsets over +-0.1 m: 5 mm apart
    with pytest.raises(PlanningError, match="corners must have shape"):
        centre_passages(grid, distance, chain[:1], 0.6, 0.5)


def test_per_segment_speeds_follow_the_trapezoid() -> None:
    """A 2 m segment at 0.3 m/s with 0.4 m/s^2 takes 2 / 0.3 + 0.3 / 0.4 s and peaks at 0.3 m/s;
    the first, at the common 0.7 m/s, as without ``speeds``."""
    pts = np.array([[0.0, 0.0, 1.0], [3.0, 0.0, 1.0], [3.0, 2.0, 1.0]])
    plain = WaypointTrajectory(pts, 0.7, 0.4, 0.0)
    slow = WaypointTrajectory(pts, 0.7, 0.4, 0.0, speeds=[0.7, 0.3])
    assert slow.durations[0] == plain.durations[0]
    assert slow.durations[1] == pytest.approx(2.0 / 0.3 + 0.3 / 0.4)
    peak = max(float(np.linalg.norm(slow.at(t)[1])) for t in np.linspace(slow.starts[1], slow.total, 400))
    assert peak == pytest.approx(0.3)
    with pytest.raises(AgentError, match="speeds must be 2 positive speeds"):
        WaypointTrajectory(pts, 0.7, 0.4, 0.0, speeds=[0.7])


def test_the_hold_waits_at_the_corner_before_a_tight_leg_until_settled() -> None:
    """Before the second (tight) leg the reference stays at its corner, at rest and without feed
    forward, while the vehicle is 0.1 m off; once within the tolerance the leg starts where it
    would have, delayed by the time held. The longest hold ends it anyway."""
    pts = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    traj = WaypointTrajectory(pts, 0.7, 0.4, 0.0)
    config = NavigateConfig(settle_tolerance=0.03, settle_speed=0.05, settle_time=1.0)
    hold = SettleHold(traj, np.array([False, True]), config)
    corner = traj.points[1]
    dt, t1 = 0.02, float(traj.starts[1])
    p, v, a = hold.reference(t1 + dt, dt, corner + np.array([0.1, 0.0, 0.0]), np.zeros(3))
    assert np.array_equal(p, corner) and not np.any(v) and not np.any(a)
    for k in range(2, 20):  # still off: held
        p, _, _ = hold.reference(t1 + k * dt, dt, corner + np.array([0.1, 0.0, 0.0]), np.zeros(3))
        assert np.array_equal(p, corner)
    held = hold.delay
    p, v, _ = hold.reference(t1 + 21 * dt, dt, corner + np.array([0.01, 0.0, 0.0]), np.zeros(3))
    assert held == pytest.approx(19 * dt) and np.allclose(p, traj.at(t1 + 21 * dt - held)[0])
    # A fresh hold that never settles gives up after settle_time.
    hold = SettleHold(traj, np.array([False, True]), config)
    n = 0
    while np.array_equal(
        hold.reference(t1 + (n + 1) * dt, dt, corner + np.array([0.2, 0.0, 0.0]), np.zeros(3))[0], corner
    ):
        n += 1
    assert n * dt == pytest.approx(config.settle_time, abs=dt)
