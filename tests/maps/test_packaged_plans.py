"""The packaged floor plans: they load, and their geometry is the one each is meant to have."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point

from uav_envs.maps import FloorPlan, load_floor_plan, packaged_floor_plans, save_floor_plan
from uav_envs.maps.geometry import cross_section

EXPECTED = {"corner", "corridor", "lab_room", "hall_pillars", "safmc2013"}


def _line_extent(plan: FloorPlan, height: float = 1.0) -> tuple[float, float, float, float]:
    """``(x_min, x_max, y_min, y_max)`` of the ground-truth lines [m]."""
    pts = plan.wall_lines(height).reshape(-1, 2)
    return (pts[:, 0].min(), pts[:, 0].max(), pts[:, 1].min(), pts[:, 1].max())


def _walls_at(plan: FloorPlan, height: float) -> shapely.Geometry:
    return cross_section([s for s in plan.solids if s.kind == "wall"], height)


def test_expected_plans_are_packaged() -> None:
    assert set(packaged_floor_plans()) >= EXPECTED


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_plan_loads_with_free_starts_and_goals(name: str) -> None:
    plan = load_floor_plan(name)
    assert plan.name == name
    assert plan.source == f"{name}.yaml (packaged)"
    assert plan.description
    assert len(plan.wall_lines(1.0)) >= 2
    for key, pose in plan.starts.items():
        assert plan.in_bounds(pose.ned), key
        # A take-off start stands on the floor (safmc2013's `takeoff`): clear of everything else.
        on_floor = pose.height < 0.3
        assert plan.obstacle_at(pose.ned, 0.3, floor_and_ceiling=not on_floor) is None, key
    for key, (x, y, h) in plan.goals.items():
        assert plan.in_bounds([x, y, -h]), key
        assert plan.is_free([x, y, -h], clearance=0.3), key


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_round_trip_through_yaml(name: str, tmp_path: Path) -> None:
    plan = load_floor_plan(name)
    again = load_floor_plan(save_floor_plan(plan, tmp_path / name))
    assert again.to_dict() == plan.to_dict()
    assert len(again.solids) == len(plan.solids)
    for a, b in zip(again.solids, plan.solids, strict=True):
        assert type(a) is type(b) and a.kind == b.kind and a.name == b.name
        assert np.allclose(a.footprint(), b.footprint(), atol=1e-12)
        assert (a.z_min, a.z_max) == (b.z_min, b.z_max)
    np.testing.assert_allclose(again.wall_lines(1.0), plan.wall_lines(1.0), atol=1e-12)


def test_corner_is_two_perpendicular_walls() -> None:
    plan = load_floor_plan("corner")
    lines = plan.wall_lines(1.0)
    assert len(lines) == 2
    d = lines[:, 1] - lines[:, 0]
    assert float(d[0] @ d[1]) == pytest.approx(0.0, abs=1e-12)
    assert plan.start("hover").position == (2.0, 2.0)


def test_corridor_is_30_by_2_5_m_and_closed() -> None:
    plan = load_floor_plan("corridor")
    assert _line_extent(plan) == pytest.approx((0.0, 30.0, 0.0, 2.5))
    lengths = sorted(np.linalg.norm(plan.wall_lines(1.0)[:, 1] - plan.wall_lines(1.0)[:, 0], axis=1))
    assert lengths == pytest.approx([2.5, 2.5, 30.0, 30.0])
    assert all(not w.openings for w in plan.walls)


def test_lab_room_is_9_by_7_m_with_tables_and_a_door() -> None:
    plan = load_floor_plan("lab_room")
    # Above the door and window tops the room is closed and only its inner faces are seen (at
    # 1 m the door and window reveals, 0.2 m deep, are seen as well).
    assert _line_extent(plan, 2.5) == pytest.approx((0.0, 9.0, 0.0, 7.0))
    assert _line_extent(plan, 1.0) == pytest.approx((0.0, 9.0, -0.2, 7.2))
    doors = [o for w in plan.walls for o in w.openings if o.kind == "door"]
    assert doors and all(o.bottom == 0.0 and o.width >= 0.8 and o.top >= 2.0 for o in doors)
    windows = [o for w in plan.walls for o in w.openings if o.kind == "window"]
    assert windows and all(0.0 < o.bottom < 1.0 < o.top for o in windows)
    tables = [s for s in plan.obstacles if s.name.startswith("table")]
    assert len(tables) >= 4
    assert all((s.z_min, s.z_max) == (0.70, 0.75) for s in tables)
    # A horizontal laser at 1 m passes over the tables, one at 0.72 m sees them.
    above = cross_section(list(plan.solids), 1.0)
    through = cross_section(list(plan.solids), 0.72)
    for s in tables:
        assert not above.intersects(Point(s.center))
        assert through.intersects(Point(s.center))
    # The door is a gap in the wall at 1 m, closed above its lintel.
    door_wall = plan.walls[0]
    o = doors[0]
    (ax, ay), (bx, by) = door_wall.points[o.segment], door_wall.points[o.segment + 1]
    u = np.array([bx - ax, by - ay]) / math.hypot(bx - ax, by - ay)
    mid = np.array([ax, ay]) + u * (o.offset + 0.5 * o.width)
    assert not _walls_at(plan, 1.0).intersects(Point(mid))
    assert _walls_at(plan, o.top + 0.1).intersects(Point(mid))


def test_hall_pillars_geometry_for_wall_following() -> None:
    plan = load_floor_plan("hall_pillars")
    assert _line_extent(plan) == pytest.approx((0.0, 30.0, 0.0, 20.0))
    # The protruding corner of the block in the north-east sticks out into the hall.
    outline = [c for c in plan.corners(1.0) if abs(c[0] - 22.0) < 1e-9 and abs(c[1] - 14.0) < 1e-9]
    assert len(outline) == 1 and outline[0][2] == pytest.approx(math.pi / 2)
    walls = _walls_at(plan, 1.0)
    assert len(plan.pillars) >= 4
    for p in plan.pillars:
        assert p.polygon().distance(walls) >= 3.0 - 1e-9, p.name
    # The wall-follow start is 1.4 m from the wall on its left (west, facing north).
    start = plan.start("wall_follow")
    assert start.yaw == 0.0
    assert walls.distance(Point(start.position)) == pytest.approx(1.4)
    # The wall-following loop keeps 1.4 m from the walls along every leg ...
    loop = plan.waypoints["wall_loop"]
    for a, b in itertools.pairwise(loop):
        if np.linalg.norm(b[:2] - a[:2]) > 1.0:
            mid = 0.5 * (a[:2] + b[:2])
            assert walls.distance(Point(mid)) == pytest.approx(1.4), (a, b)
    # ... and passes every pillar with more than a metre to spare.
    path = LineString(loop[:, :2])
    for p in plan.pillars:
        assert p.polygon().distance(path) > 1.0, p.name


def test_safmc2013_walls_window_and_drop_target() -> None:
    plan = load_floor_plan("safmc2013")
    assert plan.wall_angle == pytest.approx(math.radians(45.0))
    lines = plan.wall_lines(1.5)
    d = lines[:, 1] - lines[:, 0]
    angles = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    assert np.allclose(np.round(angles / 45.0), angles / 45.0, atol=1e-6)
    assert np.any(np.abs(np.round(angles / 45.0)) % 2 == 1), "no wall at an odd multiple of 45 deg"
    # The window: the only way from the take-off half to the target half at mission height.
    (window,) = [(w, o) for w in plan.walls for o in w.openings if o.kind == "window"]
    wall, o = window
    assert 0.0 < o.bottom < 1.5 < o.top < wall.height
    section = cross_section(list(plan.solids), 1.5)
    (x0, x1), (y0, y1), _ = plan.bounds
    free = shapely.geometry.box(x0, y0, x1, y1).difference(section)
    start, target = plan.start().position, plan.goals["drop_target"][:2]
    parts = [g for g in getattr(free, "geoms", [free]) if g.area > 1e-6]
    home = [g for g in parts if g.covers(Point(start))]
    assert len(home) == 1 and home[0].covers(Point(target))
    # Below the sill the partition closes the arena into two halves.
    # (Exactly, with no slit of float rounding left between the sill and the wall beside it.)
    low = shapely.geometry.box(x0, y0, x1, y1).difference(cross_section(list(plan.solids), 0.5))
    low_home = [g for g in getattr(low, "geoms", [low]) if g.covers(Point(start))]
    assert len(low_home) == 1 and not low_home[0].covers(Point(target))
    # The mission path flies through the window with 0.3 m to spare around the vehicle.
    mission = plan.waypoints["mission"]
    assert LineString(mission[:, :2]).buffer(0.3).intersection(section).area == pytest.approx(0.0)
    assert np.all((mission[:, 2] > o.bottom + 0.3) & (mission[:, 2] < o.top - 0.3))
    # The drop target: a mat on the floor, the goal above its centre.
    (mat,) = [s for s in plan.obstacles if s.name == "drop_target"]
    gx, gy, gh = plan.goals["drop_target"]
    assert mat.z_min == 0.0 and mat.z_max < 0.1
    assert Point(mat.center).distance(Point(gx, gy)) == pytest.approx(0.0)
    assert gh > mat.z_max
