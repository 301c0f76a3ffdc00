"""The procedural generator: determinism, connectivity, free start and goal, valid plans."""

from __future__ import annotations

import math
from collections import deque
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, box

from uav_envs.maps import FloorPlan, generate_floor_plan, load_floor_plan, save_floor_plan
from uav_envs.maps.generator import free_grid
from uav_envs.maps.geometry import Solid, cross_section
from uav_envs.world import World

CLEARANCE = 0.6
SEEDS = range(12)
VARIANTS = {
    "corridor": {},
    "rooms": {"corridor": False},
    "large": {"size": (20.0, 18.0)},
    "narrow": {"size": (10.0, 7.0), "corridor": False},
}


def _blocking(plan: FloorPlan, height: float, clearance: float) -> list[Solid]:
    """Solids a sphere of radius ``clearance`` at ``height`` could touch (vertical overlap)."""
    return [
        s
        for s in plan.solids
        if s.kind not in ("floor", "ceiling") and s.z_min - clearance <= height <= s.z_max + clearance
    ]


def _free_region(plan: FloorPlan, height: float, clearance: float) -> shapely.Geometry:
    """Exact free space of a sphere's centre: the bounds minus the solids grown by ``clearance``."""
    (x0, x1), (y0, y1), _ = plan.bounds
    grown = shapely.union_all([s.polygon().buffer(clearance) for s in _blocking(plan, height, clearance)])
    return box(x0, y0, x1, y1).difference(grown)


def _flood_fill_components(plan: FloorPlan, height: float, clearance: float, res: float = 0.1) -> int:
    """Connected components of the free cells of a grid over the bounds (breadth-first, 8-neighbour)."""
    (x0, x1), (y0, y1), _ = plan.bounds
    xs = np.arange(x0 + 0.5 * res, x1, res)
    ys = np.arange(y0 + 0.5 * res, y1, res)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    solids = shapely.union_all([s.polygon() for s in _blocking(plan, height, clearance)])
    dist = shapely.distance(solids, shapely.points(gx.ravel(), gy.ravel())).reshape(gx.shape)
    free = dist >= clearance
    seen = np.zeros_like(free)
    components = 0
    for start in zip(*np.nonzero(free), strict=True):
        if seen[start]:
            continue
        components += 1
        seen[start] = True
        queue = deque([start])
        while queue:
            i, j = queue.popleft()
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    ni, nj = i + di, j + dj
                    if (
                        0 <= ni < free.shape[0]
                        and 0 <= nj < free.shape[1]
                        and free[ni, nj]
                        and not seen[ni, nj]
                    ):
                        seen[ni, nj] = True
                        queue.append((ni, nj))
    return components


def _plans() -> list[tuple[str, FloorPlan]]:
    return [(f"{v}-{s}", generate_floor_plan(s, **kw)) for v, kw in VARIANTS.items() for s in SEEDS]


PLANS = _plans()


def test_same_seed_gives_the_same_plan() -> None:
    for kw in VARIANTS.values():
        a, b = generate_floor_plan(7, **kw), generate_floor_plan(7, **kw)
        assert a.to_dict() == b.to_dict()
        assert a.solids == b.solids


def test_different_seeds_give_different_plans() -> None:
    for kw in VARIANTS.values():
        docs = [generate_floor_plan(s, **kw).to_dict() for s in SEEDS]
        walls = {repr(d["walls"]) for d in docs}
        starts = {repr(d["starts"]) for d in docs}
        assert len(walls) == len(SEEDS)
        assert len(starts) == len(SEEDS)


@pytest.mark.parametrize(("label", "plan"), PLANS, ids=[p[0] for p in PLANS])
def test_free_space_is_connected_and_start_and_goal_are_free(label: str, plan: FloorPlan) -> None:
    start = plan.start("start")
    goal = plan.goals["goal"]
    assert plan.source.startswith("<generated seed=")
    assert start.height == goal[2] == 1.0
    # Clearance by the plan's own test and by the distance to every solid's footprint.
    for ned in (start.ned, np.array([goal[0], goal[1], -goal[2]])):
        assert plan.in_bounds(ned)
        assert plan.is_free(ned, clearance=CLEARANCE)
        solids = _blocking(plan, -ned[2], CLEARANCE)
        assert min(s.polygon().distance(Point(ned[0], ned[1])) for s in solids) >= CLEARANCE
    # Connected: exactly, as one polygon holding start and goal ...
    region = _free_region(plan, 1.0, CLEARANCE)
    assert region.geom_type == "Polygon", f"{label}: free space in {len(region.geoms)} parts"
    assert region.covers(Point(start.position)) and region.covers(Point(goal[:2]))
    # ... and by a grid flood fill.
    assert _flood_fill_components(plan, 1.0, CLEARANCE) == 1


@pytest.mark.parametrize(("label", "plan"), PLANS, ids=[p[0] for p in PLANS])
def test_walls_doors_and_objects(label: str, plan: FloorPlan) -> None:
    assert plan.wall_angle == pytest.approx(math.pi / 2)
    for wall in plan.walls:
        for (ax, ay), (bx, by) in zip(wall.points[:-1], wall.points[1:], strict=True):
            assert ax == bx or ay == by
        for o in wall.openings:
            assert o.kind == "door" and o.bottom == 0.0 and o.width >= 2 * CLEARANCE + 0.2
    walls = cross_section([s for s in plan.solids if s.kind == "wall"], 2.5)
    (x0, x1), (y0, y1), _ = plan.bounds
    rooms = box(x0 - 0.2, y0 - 0.2, x1 + 0.2, y1 + 0.2).difference(walls)
    assert len(getattr(rooms, "geoms", [rooms])) >= 2  # closed rooms above the doors
    for s in (*plan.pillars, *plan.obstacles):
        assert s.polygon().distance(walls) >= 2 * CLEARANCE + 0.2 - 1e-9, s.name
    # The generated plan is a valid plan document.
    assert FloorPlan.from_dict(plan.to_dict(), source="again").to_dict() == plan.to_dict()


def test_room_count_and_corridor() -> None:
    for seed in range(5):
        for corridor, n in ((False, 5), (True, 4), (True, 1), (False, 1)):
            plan = generate_floor_plan(seed, corridor=corridor, n_rooms=n)
            walls = cross_section([s for s in plan.solids if s.kind == "wall"], 2.5)
            spaces = box(0.0, 0.0, 16.0, 12.0).difference(walls)
            parts = getattr(spaces, "geoms", [spaces])
            assert len(parts) == n + corridor
            if corridor:
                # One space runs the whole 16 m length, at most 2.4 m wide: the corridor.
                narrow = [g for g in parts if g.bounds[3] - g.bounds[1] <= 2.4 + 1e-9]
                assert len(narrow) == 1 and narrow[0].bounds[2] - narrow[0].bounds[0] == pytest.approx(16.0)


def test_round_trip_and_world(tmp_path: Path) -> None:
    plan = generate_floor_plan(3)
    again = load_floor_plan(save_floor_plan(plan, tmp_path / "gen"))
    assert again.to_dict() == plan.to_dict()
    world = World(plan)
    try:
        start = plan.start("start").ned
        dirs = np.array([[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0], [0, -1.0, 0]])
        origins = np.tile(start, (4, 1))
        fast = world.cast(origins, dirs, 30.0)
        slow = world.cast(origins, dirs, 30.0, backend="pybullet")
        np.testing.assert_allclose(fast, slow, atol=1e-4)
        assert np.all(fast >= CLEARANCE) and np.all(np.isfinite(fast))
    finally:
        world.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seed": -1}, "seed must be a non-negative integer"),
        ({"seed": 1.5}, "seed must be a non-negative integer"),
        ({"seed": 0, "size": (2.0, 12.0)}, "size must lie between"),
        ({"seed": 0, "size": "big"}, "size must be"),
        ({"seed": 0, "clearance": 0.0}, "clearance must be"),
        ({"seed": 0, "flight_height": 0.3}, "flight_height"),
        ({"seed": 0, "min_room": 1.0}, "min_room"),
        ({"seed": 0, "n_rooms": 0}, "n_rooms must be at least 1"),
        ({"seed": 0, "n_pillars": -2}, "n_pillars"),
    ],
)
def test_bad_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        generate_floor_plan(**kwargs)


@pytest.mark.parametrize(("door_width", "parts"), [(None, 2), (1.0, 2), (1.6, 1)])
def test_connectivity_checks_see_a_closed_or_too_narrow_door(door_width: float | None, parts: int) -> None:
    # Two 4 m x 4 m rooms split by a wall at x = 4; a sphere of radius 0.6 needs a door > 1.2 m.
    partition: dict = {"points": [[4.0, 0.0], [4.0, 4.0]], "height": 3.0}
    if door_width is not None:
        partition["openings"] = [{"offset": 1.0, "width": door_width, "top": 2.1}]
    doc = {
        "name": "two_rooms",
        "bounds": {"x": [0.2, 8.0], "y": [0.2, 3.8], "height": [0.0, 2.8]},
        "walls": [
            {"points": [[-0.1, -0.1], [8.3, -0.1], [8.3, 4.1], [-0.1, 4.1], [-0.1, -0.1]], "height": 3.0},
            partition,
        ],
        "starts": {"a": {"position": [1.5, 2.0], "height": 1.0}},
    }
    plan = FloorPlan.from_dict(doc)
    region = _free_region(plan, 1.0, CLEARANCE)
    assert len(getattr(region, "geoms", [region])) == parts
    assert _flood_fill_components(plan, 1.0, CLEARANCE) == parts


def test_free_grid_distance_matches_exact_distance() -> None:
    plan = generate_floor_plan(2)  # 16 m x 12 m
    res = 0.1
    _, dist = free_grid(list(plan.solids), (0.0, 16.0, 0.0, 12.0), 1.0, CLEARANCE, res)
    xs = (np.arange(dist.shape[0]) + 0.5) * res
    ys = (np.arange(dist.shape[1]) + 0.5) * res
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    solids = shapely.union_all([s.polygon() for s in _blocking(plan, 1.0, CLEARANCE)])
    exact = shapely.distance(solids, shapely.points(gx.ravel(), gy.ravel())).reshape(gx.shape)
    # Grid distances run between cell centres: within a cell diagonal of the exact ones.
    free = exact > 0
    assert np.all(np.abs(dist[free] - exact[free]) <= res * math.sqrt(2) + 1e-9)
