"""Where a short laser fixes the position (baselines.planning.coverage) and routes that keep there."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from baselines.planning.coverage import blind_cost, fix_coverage
from baselines.planning.grid import ClearanceGrid, PlanningError, astar, cost_along, prune


def _box(x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
    c = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return np.stack([c, np.roll(c, -1, axis=0)], axis=1)


def _corridor() -> tuple[np.ndarray, tuple[float, float], tuple[int, int]]:
    """A 30 m x 2.5 m corridor's faces and a 0.1 m grid over its inside 0.2 m from them (as a
    plan's flight bounds: the faces lie outside the grid)."""
    return _box(0.0, 30.0, 0.0, 2.5), (0.2, 0.2), (296, 21)


def test_a_corridor_is_covered_only_where_an_end_wall_is_within_reach() -> None:
    """Between the side walls only the position across is fixed: a cell is covered exactly where
    an end wall is within the 3 m reach (x <= 3 m or x >= 27 m), up to the 0.3 m sampling."""
    walls, origin, shape = _corridor()
    cov = fix_coverage(walls, origin, shape, 0.1, 3.0)
    x = 0.2 + (np.arange(shape[0]) + 0.5) * 0.1
    row = cov[:, 10]
    assert np.all(row[(x < 2.6) | (x > 27.4)])
    assert not np.any(row[(x > 3.4) & (x < 26.6)])


def test_the_field_of_view_about_the_heading_limits_the_coverage() -> None:
    """Facing north (+x) with a +-60 degree laser, the south end wall behind is not seen: near it
    nothing is covered. Towards the north end the end wall ahead and the side walls are seen,
    until within 0.7 m of it the +-60 degree beams meet the end wall before the side walls
    (1.25 m across at 60 degrees: 0.72 m ahead), and one direction is left."""
    walls, origin, shape = _corridor()
    fov = (-math.pi / 3, math.pi / 3)
    cov = fix_coverage(walls, origin, shape, 0.1, 3.0, heading=0.0, field_of_view=fov)
    x = 0.2 + (np.arange(shape[0]) + 0.5) * 0.1
    row = cov[:, 10]
    assert not np.any(row[x < 3.0])
    assert np.all(row[(x > 27.4) & (x < 29.0)])
    assert not np.any(row[x > 29.45])


def test_a_face_behind_another_does_not_count() -> None:
    """A cross wall 1 m north of a cell hides a second one 2 m north: from south of both, with the
    side walls beyond reach, the two parallel cross walls fix one direction only (no coverage);
    without the near one the far one is seen and still only one direction (no coverage), and a
    wall along x within reach adds the second direction."""
    grid_origin, shape = (0.0, 0.0), (60, 60)
    near = np.array([[[3.0, 1.0], [3.0, 5.0]]])  # x = 3, along y
    far = np.array([[[4.0, 0.0], [4.0, 6.0]]])
    side = np.array([[[0.0, 1.5], [6.0, 1.5]]])  # y = 1.5, along x
    cell = (20, 30)  # centre (2.05, 3.05)
    assert not fix_coverage(np.concatenate([near, far]), grid_origin, shape, 0.1, 2.5, stride=2)[cell]
    assert fix_coverage(np.concatenate([near, side]), grid_origin, shape, 0.1, 2.5, stride=2)[cell]
    # The side wall behind the near cross wall (x > 3 only) is hidden from the cell.
    hidden = np.array([[[3.2, 1.5], [6.0, 1.5]]])
    assert not fix_coverage(np.concatenate([near, hidden]), grid_origin, shape, 0.1, 2.5, stride=2)[cell]


def test_coverage_arguments_are_checked() -> None:
    walls, origin, shape = _corridor()
    with pytest.raises(PlanningError, match="reach"):
        fix_coverage(walls, origin, shape, 0.1, 0.0)
    with pytest.raises(PlanningError, match="walls"):
        fix_coverage(np.zeros((2, 3)), origin, shape, 0.1, 3.0)
    with pytest.raises(PlanningError, match="stride"):
        fix_coverage(walls, origin, shape, 0.1, 3.0, stride=0)


def _distance_to_segments(p: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Closed-form point-to-segment distances, shape ``(n, k)``."""
    a, e = segments[:, 0], segments[:, 1] - segments[:, 0]
    r = p[:, None, :] - a[None]
    u = np.clip(np.einsum("nkd,kd->nk", r, e) / np.einsum("kd,kd->k", e, e), 0.0, 1.0)
    return np.linalg.norm(r - u[..., None] * e[None], axis=-1)


def test_the_route_keeps_to_where_crossing_walls_are_in_reach() -> None:
    """A 14 m x 10 m hall with a row of 0.8 m pillars 0.8 m from its south wall, start and goal in
    the middle of the west and east ends. The shortest route runs down the middle, 3.4 m from the
    nearest pillar face and 5 m from the side walls, so with a 3 m reach most of it sees walls of
    one direction (the ends) or none; with the blind cost the route keeps within reach of the
    pillars. Scored independently of the ray test, by the closed-form distance to the faces: the
    length of route with no pillar face and no pair of crossing walls within 3 m drops to under a
    third, for a route at most 15 % longer."""
    walls = [_box(0.0, 14.0, 0.0, 10.0)]
    pillars = [_box(x - 0.4, x + 0.4, 0.8, 1.6) for x in (3.0, 5.5, 8.0, 10.5)]
    segments = np.concatenate(walls + pillars)
    res = 0.1
    xs, ys = (np.arange(140) + 0.5) * res, (np.arange(100) + 0.5) * res
    px, py = np.meshgrid(xs, ys, indexing="ij")
    cells = np.column_stack([px.ravel(), py.ravel()])
    d_all = _distance_to_segments(cells, segments).min(axis=1)
    inside_pillar = np.zeros(len(cells), dtype=bool)
    for x in (3.0, 5.5, 8.0, 10.5):
        inside_pillar |= (np.abs(cells[:, 0] - x) < 0.4) & (np.abs(cells[:, 1] - 1.2) < 0.4)
    distance = np.where(inside_pillar, 0.0, d_all).reshape(140, 100)
    grid = ClearanceGrid(distance, (0.0, 0.0), res)
    start, goal = np.array([1.5, 5.0]), np.array([12.5, 5.0])

    def route(cost: np.ndarray | None) -> np.ndarray:
        return prune(grid, astar(grid, start, goal, 0.45, 1.0, 2.0, cost), 0.6, cost)

    def blind_length(path: np.ndarray) -> float:
        total = 0.0
        for a, b in itertools.pairwise(path):
            n = max(2, math.ceil(np.linalg.norm(b - a) / 0.05))
            pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
            pillar_near = _distance_to_segments(pts, np.concatenate(pillars)).min(axis=1) <= 3.0
            d_room = _distance_to_segments(pts, walls[0])  # faces y=0, x=14, y=10, x=0
            crossing = (np.minimum(d_room[:, 0], d_room[:, 2]) <= 3.0) & (
                np.minimum(d_room[:, 1], d_room[:, 3]) <= 3.0
            )
            blind = ~(pillar_near | crossing)
            total += float(np.mean(blind)) * float(np.linalg.norm(b - a))
        return total

    def length(path: np.ndarray) -> float:
        return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))

    plain = route(None)
    cost = blind_cost(grid, segments, 3.0, 2.0)
    kept = route(cost)
    assert blind_length(plain) > 4.0  # [m]
    assert blind_length(kept) < blind_length(plain) / 3.0
    assert length(kept) < 1.15 * length(plain)
    assert min(grid.clearance_along(a, b) for a, b in itertools.pairwise(kept)) >= 0.6
    # The kept route costs less than the straight line through the blind middle.
    assert cost_along(grid, cost, kept[0], kept[-1]) > sum(
        cost_along(grid, cost, a, b) for a, b in itertools.pairwise(kept)
    )


def test_without_a_cost_the_route_is_unchanged() -> None:
    """All-ones costs give the clearance-only route, corner for corner."""
    _, origin, shape = _corridor()
    y = 0.2 + (np.arange(shape[1]) + 0.5) * 0.1
    distance = np.broadcast_to(np.minimum(y, 2.5 - y)[None, :], shape).copy()
    grid = ClearanceGrid(distance, origin, 0.1)
    a = prune(grid, astar(grid, [1.0, 1.25], [28.0, 1.25], 0.4), 0.5)
    ones = np.ones(shape)
    b = prune(grid, astar(grid, [1.0, 1.25], [28.0, 1.25], 0.4, cell_cost=ones), 0.5, ones)
    np.testing.assert_array_equal(a, b)


def test_a_face_too_short_for_two_rays_counts_only_with_one_hit() -> None:
    """2 m south of a long wall along x, with a 0.1 m stub along y 2 m east (its end on the point's
    row): the stub subtends atan(0.1 / 2) = 2.9 degrees, less than the 5-degree ray step, so at
    most one ray meets it. With ``min_hits=1`` the wall and the stub are two crossing directions;
    asking for three rays per direction leaves the stub out and nothing is covered."""
    from baselines.planning.coverage import points_coverage

    wall = [[[-5.0, 2.0], [5.0, 2.0]]]  # y = 2, along x
    stub = [[[2.0, -0.05], [2.0, 0.05]]]  # x = 2, along y, 0.1 m
    walls = np.array(wall + stub)
    point = np.array([[0.0, 0.0]])
    assert math.degrees(math.atan2(0.1, 2.0)) < 5.0
    assert points_coverage(walls, point, 3.0)[0]
    assert not points_coverage(walls, point, 3.0, min_hits=3)[0]
    assert not points_coverage(np.array(wall), point, 3.0)[0]
    with pytest.raises(PlanningError, match="min_hits"):
        points_coverage(walls, point, 3.0, min_hits=0)
