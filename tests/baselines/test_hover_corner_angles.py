"""The corner hover takes corners of 41-139 deg, not only square ones, and names the angles it
found where there is none."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.agents.base import AgentError
from baselines.agents.hover import corner_walls


def _corner(angle_deg: float, length: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
    """Two wall faces meeting at the origin at ``angle_deg`` (one along +x), and the point 2 m
    from both on the bisector."""
    a = math.radians(angle_deg)
    lines = np.array(
        [[[length, 0.0], [0.0, 0.0]], [[0.0, 0.0], [length * math.cos(a), length * math.sin(a)]]]
    )
    half = 0.5 * a
    point = (2.0 / math.sin(half)) * np.array([math.cos(half), math.sin(half)])
    return lines, point


@pytest.mark.parametrize("angle", [90.0, 60.0, 120.0, 135.0])
def test_corners_of_41_to_139_degrees_are_taken(angle: float) -> None:
    lines, point = _corner(angle)
    first, second = corner_walls(lines, point)
    assert first.distance(point) == pytest.approx(2.0) and second.distance(point) == pytest.approx(2.0)
    crossing = math.degrees(math.acos(abs(float(first.normal @ second.normal))))
    assert crossing == pytest.approx(min(angle, 180.0 - angle))


def test_a_flat_corner_is_refused_with_the_angle_found() -> None:
    lines, point = _corner(150.0)
    with pytest.raises(
        AgentError, match=r"no corner: .* at 41 deg or more \(a corner of 41-139 deg\).*: 30 deg"
    ):
        corner_walls(lines, point)


def test_walls_of_a_many_sided_room_that_do_not_meet_are_no_corner() -> None:
    # A regular 12-sided room: neighbours meet at 150 deg (30 deg between the lines), every
    # second wall's line crosses at 60 deg far outside both walls. No corner: refused.
    k = np.arange(13)
    ring = 5.0 * np.column_stack([np.cos(k * math.pi / 6.0), np.sin(k * math.pi / 6.0)])
    lines = np.stack([ring[1:], ring[:-1]], axis=1)  # faces towards the inside
    with pytest.raises(AgentError, match="no corner"):
        corner_walls(lines, np.array([3.0, 0.3]))


def test_a_nearer_slanted_wall_that_does_not_meet_the_first_is_no_corner() -> None:
    # A floor wall along x, a 45 deg wall 3.6 m away whose line crosses the floor wall's 1 m past
    # its end, a square wall 3.9 m away: the square one.
    lines = np.array(
        [[[8.0, 0.0], [-2.0, 0.0]], [[3.0, 6.0], [8.0, 1.0]], [[-2.0, 0.0], [-2.0, 6.0]]], dtype=np.float64
    )
    point = np.array([1.9, 2.0])
    _, second = corner_walls(lines, point)
    assert np.allclose(np.abs(second.normal), [1.0, 0.0])


def test_an_octagon_corner_is_its_two_adjacent_walls() -> None:
    # A regular octagon, faces 5 m from the centre; the point 2.1 m from two adjacent faces (a
    # 135 deg corner). The face across the room crosses the first at 90 deg but 3.8 m away, where
    # the coaxial's 4 m laser barely reaches: the adjacent face, which meets the first, is taken.
    k = np.arange(9) + 0.5
    ring = (5.0 / math.cos(math.pi / 8.0)) * np.column_stack(
        [np.cos(k * math.pi / 4.0), np.sin(k * math.pi / 4.0)]
    )
    lines = np.stack([ring[1:], ring[:-1]], axis=1)  # faces towards the inside
    bisector = np.array(
        [math.cos(math.pi / 8.0), math.sin(math.pi / 8.0)]
    )  # towards the corner of faces 0 and 1
    point = (5.0 - 2.1) / math.cos(math.pi / 8.0) * bisector
    first, second = corner_walls(lines, point)
    assert first.distance(point) == pytest.approx(2.1) and second.distance(point) == pytest.approx(2.1)
    crossing = math.degrees(math.acos(abs(float(first.normal @ second.normal))))
    assert crossing == pytest.approx(45.0)
