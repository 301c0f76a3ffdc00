"""Route planning beside a low solid: a goal beside a shelf far below the flight height has a
route; one beside a solid the vehicle itself would touch has none, with a message saying so."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.agents.navigate import NavigateConfig, plan_route_legs
from baselines.planning.grid import PlanningError
from uav_envs.maps import FloorPlan

RADIUS = 0.43  # the quadrotor's collision radius [m]


def _store_room(shelf_height: float) -> FloorPlan:
    """A 3 m square room, a shelf 0.4 m deep along the east wall, the goal 0.35 m from it."""
    doc = {
        "name": "store",
        "description": "a 3 m store room with a shelf",
        "bounds": {"x": [0.2, 2.8], "y": [0.2, 2.8], "height": [0.0, 2.3]},
        "walls": [{"points": [[-0.1, -0.1], [3.1, -0.1], [3.1, 3.1], [-0.1, 3.1], [-0.1, -0.1]],
                   "thickness": 0.2, "height": 2.5}],
        "obstacles": [{"name": "shelf", "shape": "box", "center": [2.75, 2.0], "size": [0.4, 1.2],
                       "height": shelf_height}],
        "starts": {"nav": {"position": [0.7, 0.7], "height": 1.0}},
        "goals": {"nav_goal": {"position": [2.2, 2.3], "height": 1.0}},
    }  # fmt: skip
    return FloorPlan.from_dict(doc)


def test_a_shelf_half_a_metre_below_leaves_the_goal_beside_it_reachable() -> None:
    plan = _store_room(0.5)
    start, goal = np.array([0.7, 0.7, -1.0]), np.array([2.2, 2.3, -1.0])
    route, legs = plan_route_legs(plan, start, goal, RADIUS, NavigateConfig())
    np.testing.assert_allclose(route[0], [0.7, 0.7, 1.0])
    np.testing.assert_allclose(route[-1], [2.2, 2.3, 1.0])
    # Every leg keeps the vehicle's radius from the walls (the shelf is below it).
    assert legs.min() >= RADIUS - 0.1


def test_a_solid_within_the_radius_of_the_flight_height_still_blocks() -> None:
    # A cabinet top 0.25 m below the flight height: the vehicle's own sphere reaches it.
    plan = _store_room(0.75)
    start, goal = np.array([0.7, 0.7, -1.0]), np.array([2.2, 2.3, -1.0])
    with pytest.raises(PlanningError, match="solids within the vehicle's radius of the flight height alone"):
        plan_route_legs(plan, start, goal, RADIUS, NavigateConfig())
