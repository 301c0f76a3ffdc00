"""``FloorPlan.wall_distance`` against distances worked out by hand and against shapely."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest
from shapely.geometry import LineString, Point

from tests.maps.conftest import ROOM  # the 4 m x 3 m room with pillars and a table
from uav_envs.maps import FloorPlan, load_floor_plan


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ((2.0, 2.0, -1.0), 2.0),  # the hover point: 2 m from both inner faces x = 0 and y = 0
        ((2.0, 3.0, -1.0), 2.0),  # nearer the south face x = 0 than the west face y = 0
        ((1.0, 0.5), 0.5),  # a 2-vector works too
        # Past the end (6.1, 0) of the face y = 0: the distance is to the end point.
        ((7.0, 1.0, -1.0), math.hypot(0.9, 1.0)),
    ],
)
def test_corner_by_hand(point: tuple[float, ...], expected: float) -> None:
    plan = load_floor_plan("corner")
    assert plan.wall_distance(np.array(point)) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ((0.6, 0.6, -1.0), 0.6),  # the start, 0.6 m from two room walls
        ((2.0, 1.0, -1.0), 0.3),  # below the box pillar's face y = 1.3
        ((1.5, 1.0, -1.0), 0.3 * math.sqrt(2.0)),  # nearest is the pillar's corner (1.8, 1.3)
        ((1.0, 1.5, -1.0), 0.8),  # the round pillar is no line feature: the box's face x = 1.8
    ],
)
def test_small_room_by_hand(point: tuple[float, ...], expected: float) -> None:
    plan = FloorPlan.from_dict(ROOM)
    assert plan.wall_distance(point) == pytest.approx(expected, abs=1e-12)


def test_agrees_with_shapely_at_random_points() -> None:
    plan = FloorPlan.from_dict(ROOM)
    segments = [LineString(line) for line in plan.wall_lines(height=1.0)]
    rng = np.random.default_rng(3)
    for q in rng.uniform([-1.0, -1.0], [5.0, 4.0], size=(200, 2)):
        expected = min(s.distance(Point(q)) for s in segments)
        assert plan.wall_distance(q) == pytest.approx(expected, abs=1e-12)


def test_none_without_wall_lines() -> None:
    doc = {
        "name": "open",
        "bounds": {"x": [0, 4], "y": [0, 4], "height": [0, 3]},
        "walls": [],
        "pillars": [{"shape": "cylinder", "center": [2.0, 2.0], "radius": 0.3, "height": 3.0}],
        "starts": {"a": {"position": [1.0, 1.0], "height": 1.0}},
    }
    assert FloorPlan.from_dict(doc).wall_distance((1.0, 1.0, -1.0)) is None


def test_cache_leaves_equality_pickling_and_copies_intact() -> None:
    plan = FloorPlan.from_dict(ROOM)
    fresh = FloorPlan.from_dict(ROOM)
    q = (1.5, 1.0, -1.0)
    d = plan.wall_distance(q)
    assert plan == fresh
    for other in (pickle.loads(pickle.dumps(plan)), copy.deepcopy(plan), copy.copy(plan)):
        assert other == plan
        assert other.wall_distance(q) == d
    # The cached segments are not shared with what callers get from wall_lines.
    plan.wall_lines(height=1.0)[:] = 0.0
    assert plan.wall_distance(q) == d
