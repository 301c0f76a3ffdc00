"""Map-error figures of the simulated SLAM table against analytic cases."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.slam.evaluation import (
    ON_MAP,
    OTHER,
    PAST_WALL_END,
    ROUND_SOLID,
    corner_errors,
    corners_recovered,
    endpoint_errors,
    observed_corners,
    observed_length,
    off_map_causes,
    score_map,
    transform_points,
    walls_recovered,
)

#: An 8 m x 6 m room's four walls and its corners.
ROOM = np.array(
    [
        [[0.0, 0.0], [8.0, 0.0]],
        [[8.0, 0.0], [8.0, 6.0]],
        [[8.0, 6.0], [0.0, 6.0]],
        [[0.0, 6.0], [0.0, 0.0]],
    ]
)
ROOM_CORNERS = np.array([[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [0.0, 6.0]])
#: Two parallel walls 5 m apart, far from anything else (a normal shift moves every end point off).
PARALLEL = np.array([[[0.0, 0.0], [10.0, 0.0]], [[0.0, 5.0], [10.0, 5.0]]])


def test_perfect_map_has_zero_error_and_recovers_everything() -> None:
    s = score_map(ROOM, ROOM_CORNERS, ROOM, ROOM_CORNERS)
    assert s.endpoint_mean == 0.0 and s.endpoint_median == 0.0
    assert s.walls_recovered == 1.0 and s.walls == 4
    assert s.corner_mean == 0.0 and s.corners_recovered == 1.0 and s.true_corners == 4


@pytest.mark.parametrize("shift", [0.03, 0.1])
def test_normal_shift_gives_the_shift(shift: float) -> None:
    moved = PARALLEL + np.array([0.0, shift])
    np.testing.assert_allclose(endpoint_errors(moved, PARALLEL), shift, atol=1e-12)
    # Within the 0.15 m tolerance both walls are recovered; beyond it neither.
    assert walls_recovered(moved, PARALLEL).all()
    assert not walls_recovered(PARALLEL + np.array([0.0, 0.2]), PARALLEL).any()


def test_shifted_corners_give_the_shift_and_the_radius_decides() -> None:
    d = np.array([0.1, 0.05])
    np.testing.assert_allclose(corner_errors(ROOM_CORNERS + d, ROOM_CORNERS), np.hypot(*d), atol=1e-12)
    assert corners_recovered(ROOM_CORNERS + d, ROOM_CORNERS, radius=0.2).all()
    assert not corners_recovered(ROOM_CORNERS + d, ROOM_CORNERS, radius=0.1).any()


def test_coverage_and_direction_decide_recovery() -> None:
    wall = ROOM[:1]
    assert walls_recovered(np.array([[[0.0, 0.02], [4.5, 0.02]]]), wall).all()  # 56 % covered
    assert not walls_recovered(np.array([[[0.0, 0.02], [3.5, 0.02]]]), wall).any()  # 44 %
    # Two halves that overlap count once: 0-3 and 2-4 cover 4 m of 8, exactly half.
    halves = np.array([[[0.0, 0.0], [3.0, 0.0]], [[2.0, 0.0], [4.0, 0.0]]])
    assert walls_recovered(halves, wall, coverage=0.5).all()
    assert not walls_recovered(halves, wall, coverage=0.51).any()
    # A segment across the wall (its end points 1 m off the line) does not count.
    assert not walls_recovered(np.array([[[1.0, -1.0], [1.0, 1.0]]]), wall).any()


def test_transform_points_moves_a_start_frame_map_to_the_world() -> None:
    pose = np.array([2.0, 1.0, np.pi / 2])
    local = np.array([[1.0, 0.0], [0.0, 2.0]])
    np.testing.assert_allclose(transform_points(local, pose), [[2.0, 2.0], [0.0, 1.0]], atol=1e-12)
    # A room mapped in the frame of that pose comes back exactly.
    c, s = np.cos(pose[2]), np.sin(pose[2])
    inv = (ROOM - pose[:2]) @ np.array([[c, -s], [s, c]])
    np.testing.assert_allclose(transform_points(inv, pose), ROOM, atol=1e-12)


def test_observed_length_and_corners() -> None:
    # Returns from 0.1 m to 2.95 m along the bottom wall, 0.02 m off it, and one far away: the
    # 0.1 m bins 1-29 are hit, 2.9 m.
    pts = np.column_stack([np.linspace(0.1, 2.95, 30), np.full(30, 0.02)])
    pts = np.vstack([pts, [[4.0, 3.0]]])
    np.testing.assert_allclose(observed_length(ROOM, pts), [2.9, 0.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_array_equal(
        observed_corners(ROOM_CORNERS, pts, radius=0.2, count=2), [True, False, False, False]
    )


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match="true_segments"):
        endpoint_errors(ROOM, np.zeros((0, 2, 2)))
    with pytest.raises(ValueError, match="map_segments"):
        endpoint_errors(np.zeros((3, 2)), ROOM)
    with pytest.raises(ValueError, match="radius"):
        corners_recovered(ROOM_CORNERS, ROOM_CORNERS, radius=0.0)


def test_gated_errors_leave_out_and_sort_the_off_map_features() -> None:
    """Medians, gated means and the off-map causes of a hand-made map of the 8 m x 6 m room."""
    circle = np.array([[4.0, 3.0, 0.5]])  # a round pillar in the middle of the room
    segments = np.array(
        [
            [[1.0, 0.05], [5.0, 0.05]],  # the bottom wall, 5 cm off: on the map
            [[3.0, 3.0], [5.0, 3.0]],  # across the middle, 3 m from every wall: other
            [[8.5, 0.0], [9.5, 0.0]],  # the bottom wall's line past its end at x = 8
            [[4.5, 3.0], [4.6, 3.0]],  # on the pillar's outline (0.0 and 0.1 m off it)
        ]
    )
    corners = np.array([[0.1, 0.0], [4.0, 3.0], [4.4, 3.0], [-0.5, 6.0]])
    np.testing.assert_array_equal(
        off_map_causes(segments.reshape(-1, 2), ROOM, circle),
        [ON_MAP, ON_MAP, OTHER, OTHER, PAST_WALL_END, PAST_WALL_END, ROUND_SOLID, ROUND_SOLID],
    )
    # Without the circle the pillar's points are "other"; a wider gate takes the past-end ones in.
    assert list(off_map_causes(segments[3], ROOM)) == [OTHER, OTHER]
    assert off_map_causes(segments[2], ROOM, gate=0.6)[0] == ON_MAP
    s = score_map(segments, corners, ROOM, ROOM_CORNERS, circles=circle, gate=0.3)
    # End point errors 0.05, 0.05, 3, 3, 0.5, 1.5, 3, 3.
    assert s.endpoint_mean == pytest.approx(14.1 / 8)
    assert s.endpoint_median == pytest.approx(2.25)
    assert s.endpoint_gated_mean == pytest.approx(0.05) and s.endpoint_gated_median == pytest.approx(0.05)
    assert s.endpoint_off_map == 0.75 and s.endpoint_off_causes == (2, 2, 2)
    # Corner errors 0.1, 5, sqrt(3.6^2 + 3^2), 0.5; only the first is on a wall.
    far = np.hypot(3.6, 3.0)
    assert s.corner_mean == pytest.approx((0.1 + 5.0 + far + 0.5) / 4)
    assert s.corner_median == pytest.approx((0.5 + far) / 2)
    assert s.corner_gated_mean == pytest.approx(0.1) and s.corner_gated_median == pytest.approx(0.1)
    assert s.corner_off_map == 0.75 and s.corner_off_causes == (1, 1, 1)
    # A perfect map: nothing off it, gated figures equal to the plain ones.
    p = score_map(ROOM, ROOM_CORNERS, ROOM, ROOM_CORNERS)
    assert p.endpoint_off_map == 0.0 and p.corner_off_map == 0.0 and p.endpoint_gated_mean == 0.0
    with pytest.raises(ValueError, match="gate"):
        off_map_causes(corners, ROOM, gate=0.0)
