"""Ground-truth wall lines and corners against geometry worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point

from tests.maps.conftest import ROOM  # the 4 m x 3 m room with pillars and a table
from uav_envs.maps import FloorPlan, load_floor_plan

HALF_PI = 0.5 * math.pi


def _segments(lines: np.ndarray) -> set[tuple[float, ...]]:
    """Lines as a set of rounded ``(xa, ya, xb, yb)`` tuples (order kept: it carries the free side)."""
    return {tuple(round(float(v), 6) + 0.0 for v in line.ravel()) for line in lines}


def _corners(corners: np.ndarray) -> set[tuple[float, ...]]:
    return {tuple(round(float(v), 6) + 0.0 for v in c) for c in corners}


def _rectangle(x0: float, x1: float, y0: float, y1: float, *, hole: bool) -> set[tuple[float, ...]]:
    """The four edges of an axis-aligned rectangle with the solid on the left of each.

    ``hole``: free space inside (a room: edges run clockwise seen from above in (x, y));
    otherwise the solid is inside (a pillar: counter-clockwise).
    """
    ring = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    if hole:
        ring = ring[::-1]
    return {(*ring[i], *ring[(i + 1) % 4]) for i in range(4)}


def test_corner_lines_and_corner_by_hand() -> None:
    plan = load_floor_plan("corner")
    # Inner faces: y = 0 for x in [0, 6.1] (free side +y) and x = 0 for y in [0, 6.1] (free
    # side +x); the far end caps face away from the flight region and are dropped.
    assert _segments(plan.wall_lines(1.0)) == {(6.1, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 6.1)}
    assert _corners(plan.corners(1.0)) == {(0.0, 0.0, round(-HALF_PI, 6))}
    # All edges: the L-shaped outline of the union of the two 0.2 m thick wall boxes.
    outline = [(-0.2, -0.2), (6.1, -0.2), (6.1, 0.0), (0.0, 0.0), (0.0, 6.1), (-0.2, 6.1)]
    expected = {(*outline[i], *outline[(i + 1) % 6]) for i in range(6)}
    assert _segments(plan.wall_lines(1.0, visible_only=False)) == expected
    turns = sorted(c[2] for c in plan.corners(1.0, visible_only=False))
    assert turns == pytest.approx([-HALF_PI] + [HALF_PI] * 5)


def test_corner_hover_start_is_two_metres_from_both_walls() -> None:
    plan = load_floor_plan("corner")
    x, y = plan.start("hover").position
    assert (x, y) == (2.0, 2.0)
    for (ax, ay), (bx, by) in plan.wall_lines(1.0):
        # Distance from the start to the infinite line through the face.
        d = abs((bx - ax) * (ay - y) - (ax - x) * (by - ay)) / math.hypot(bx - ax, by - ay)
        assert d == pytest.approx(2.0)
    # And to the solids themselves (not only to the lines derived from them).
    walls = [s for s in plan.solids if s.kind == "wall"]
    assert min(s.polygon().distance(Point(x, y)) for s in walls) == pytest.approx(2.0)


def test_small_room_by_hand() -> None:
    plan = FloorPlan.from_dict(ROOM)
    room = _rectangle(0.0, 4.0, 0.0, 3.0, hole=True)
    pillar = _rectangle(1.8, 2.2, 1.3, 1.7, hole=False)
    table = _rectangle(2.8, 3.2, 1.9, 2.5, hole=False)
    assert _segments(plan.wall_lines(1.0)) == room | pillar
    # At 0.72 m the plane cuts the table top; at 0.5 m it passes under it.
    assert _segments(plan.wall_lines(0.72)) == room | pillar | table
    assert _segments(plan.wall_lines(0.5)) == room | pillar
    corners = plan.corners(1.0)
    inside = {(x, y) for x, y, turn in _corners(corners) if turn == round(-HALF_PI, 6)}
    outside = {(x, y) for x, y, turn in _corners(corners) if turn == round(HALF_PI, 6)}
    assert inside == {(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)}
    assert outside == {(1.8, 1.3), (2.2, 1.3), (2.2, 1.7), (1.8, 1.7)}
    assert len(corners) == 8
    # The outside of the closed room is never visible; with every edge it is there too.
    outer = _rectangle(-0.2, 4.2, -0.2, 3.2, hole=False)
    assert _segments(plan.wall_lines(1.0, visible_only=False)) == room | pillar | outer


def test_free_side_of_every_line_is_on_its_right() -> None:
    plan = FloorPlan.from_dict(ROOM)
    for height in (0.72, 1.0):
        for a, b in plan.wall_lines(height):
            d = (b - a) / np.linalg.norm(b - a)
            right = np.array([d[1], -d[0]])
            mid = 0.5 * (a + b)
            outside = mid + 0.01 * right
            inside = mid - 0.01 * right
            assert plan.is_free([outside[0], outside[1], -height])
            assert not plan.is_free([inside[0], inside[1], -height])


def test_door_breaks_the_line_below_its_lintel_only() -> None:
    doc = {**ROOM, "pillars": [], "obstacles": []}
    wall = {**ROOM["walls"][0], "openings": [{"segment": 0, "offset": 1.1, "width": 0.9, "top": 2.0}]}
    plan = FloorPlan.from_dict({**doc, "walls": [wall]})
    room = _rectangle(0.0, 4.0, 0.0, 3.0, hole=True)
    # Segment 0 runs from x = -0.1 at y = -0.1: the door spans x = 1.0 .. 1.9 of the face y = 0.
    assert _segments(plan.wall_lines(2.5)) == room
    at_1m = _segments(plan.wall_lines(1.0))
    south = {(1.0, 0.0, 0.0, 0.0), (4.0, 0.0, 1.9, 0.0)}
    jambs = {(1.0, -0.2, 1.0, 0.0), (1.9, 0.0, 1.9, -0.2)}
    assert at_1m == (room - {(4.0, 0.0, 0.0, 0.0)}) | south | jambs
    # Where the face meets a jamb the boundary turns outward (+90 deg) into the door.
    door_corners = {(x, y, t) for x, y, t in _corners(plan.corners(1.0)) if 0.5 < x < 2.5}
    assert door_corners == {(1.0, 0.0, round(HALF_PI, 6)), (1.9, 0.0, round(HALF_PI, 6))}


def test_diagonal_wall_at_45_degrees() -> None:
    doc = {
        **ROOM,
        "name": "diagonal",
        "wall_angle_deg": 45,
        "pillars": [],
        "obstacles": [],
        "walls": [*ROOM["walls"], {"points": [[1.0, 1.0], [2.5, 2.5]], "thickness": 0.2, "height": 3.0}],
    }
    plan = FloorPlan.from_dict(doc)
    lines = plan.wall_lines(1.0, min_length=0.3)
    d = lines[:, 1] - lines[:, 0]
    lengths = np.linalg.norm(d, axis=1)
    angles = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    diagonal = np.isclose(np.abs(angles) % 90.0, 45.0)
    # The two long faces of the free-standing wall: its centre line (1.5 sqrt 2) plus half the
    # thickness at each end; its 0.2 m end caps fall under min_length.
    assert diagonal.sum() == 2
    assert lengths[diagonal] == pytest.approx([1.5 * math.sqrt(2) + 0.2] * 2)
    assert sorted(angles[diagonal].round(6)) == [-135.0, 45.0]
    assert len(lines) == 6
    with_caps = plan.wall_lines(1.0, min_length=0.1)
    assert len(with_caps) == 8
    # The faces are 0.1 m either side of the centre line y = x.
    for a, b in lines[diagonal]:
        for p in (a, b):
            assert abs(p[1] - p[0]) / math.sqrt(2) == pytest.approx(0.1)
