"""The visibility association of the robust wall fixes: a wall with a cabinet in front of it.

The scene (NED, metres): the wall ``y = 0`` from ``x = -3`` to ``3``, free side ``y > 0``; a
cabinet 0.45 m deep against it whose front ``y = 0.45`` runs from ``x = -1`` to ``1``; the vehicle
at ``(0, 1.5)`` heading north (``yaw = 0``, heading frame = NED offsets). A scan segment on the
cabinet front is 1.05 m away. Matched to the wall it says ``y = 1.05``, matched to the front
``y = 1.5``; both pass the distance gate and tie in the farthest-first order, so the wall (listed
first) took it. Seen from ``(0, 1.05)`` the wall's stretch under those bearings is behind the
cabinet front; seen from ``(0, 1.5)`` the front is what the rays hit first.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.estimation.face_visibility import (
    VisibleSegmentLocator,
    first_hit_fraction,
    first_hits,
    same_line_groups,
)
from baselines.estimation.wall_state import WallStateEstimator
from baselines.geometry import LaserGeometry
from baselines.localization.wall_segments import SegmentWallLocator
from baselines.localization.walls import KnownWall

WALL = KnownWall.from_segment((3.0, 0.0), (-3.0, 0.0))
FRONT = KnownWall.from_segment((1.0, 0.45), (-1.0, 0.45))
TRUTH = np.array([0.0, 1.5])


def _front_returns(n: int = 40) -> np.ndarray:
    # Returns on the cabinet front, in beam order (increasing bearing), heading frame = NED offsets.
    x = np.linspace(-0.8, 0.8, n)
    return np.column_stack([x, np.full(n, 0.45 - TRUTH[1])])


def test_scene_is_as_described() -> None:
    assert np.allclose(WALL.normal, [0.0, 1.0]) and WALL.offset == pytest.approx(0.0)
    assert np.allclose(FRONT.normal, [0.0, 1.0]) and FRONT.offset == pytest.approx(0.45)
    assert same_line_groups([WALL, FRONT]) == [0, 1]
    assert same_line_groups([WALL, FRONT, KnownWall.from_segment((-4.0, 0.0), (-6.0, 0.0))]) == [0, 1, 0]


def test_first_hits_against_the_geometry() -> None:
    faces = [WALL, FRONT]
    # Straight down the y axis the front is at 1.05 m, the wall at 1.5 m; towards (-2, 0) the ray
    # crosses y = 0.45 at x = -1.4, beside the cabinet, and ends on the wall; away from both: none.
    rays = np.array([[0.0, -1.0], [-2.0, -1.5], [0.0, 1.0]])
    assert first_hits(faces, TRUTH, rays).tolist() == [1, 0, -1]


def test_the_wall_behind_the_cabinet_is_hidden() -> None:
    faces, groups = [WALL, FRONT], same_line_groups([WALL, FRONT])
    rays = _front_returns(7)
    # Where each face puts the vehicle: the wall at (0, 1.05), where every ray meets the front
    # 0.6 m away, before the wall; the front at (0, 1.5), where every ray ends on the front.
    assert first_hit_fraction(faces, groups, 0, TRUTH, rays, 1.05) == 0.0
    assert first_hit_fraction(faces, groups, 1, TRUTH, rays, 1.05) == 1.0


def test_old_association_picks_the_wall_the_visible_one_the_front() -> None:
    pts = _front_returns()
    old = SegmentWallLocator([WALL, FRONT]).candidates(pts, TRUTH, 0.0)
    new = VisibleSegmentLocator([WALL, FRONT]).candidates(pts, TRUTH, 0.0)
    # The segment locator alone: one segment, candidate of both faces at the same distance.
    assert len(old[0]) == 1 and len(old[1]) == 1
    assert old[0][0].distance == pytest.approx(1.05, abs=0.01) == old[1][0].distance
    # With visibility: the front only, the same candidate.
    assert new[0] == [] and new[1] == old[1]


def _estimator(visibility: bool) -> WallStateEstimator:
    laser = LaserGeometry(np.linspace(-math.pi, math.pi, 9), np.eye(3), np.zeros(3), 30.0)
    return WallStateEstimator(
        0.01, laser, [WALL], 101325.0, TRUTH, robust=True, landmarks=[WALL, FRONT], visibility=visibility
    )


@pytest.mark.parametrize(("visibility", "expected_y"), [(False, 1.05), (True, 1.5)])
def test_robust_fix_with_and_without_visibility(visibility: bool, expected_y: float) -> None:
    est = _estimator(visibility)
    est.horizontal.reset(TRUTH, est.initial_sigma**2)
    fixed, rejected = est._robust_fix(_front_returns(), 0.0)
    assert (fixed, rejected) == (1, 0)
    # The prior (0.5 m) is much wider than the fix (about 0.03 m): the fused y is the fix's.
    assert est.horizontal.position[1] == pytest.approx(expected_y, abs=0.02)


def test_one_line_is_left_as_the_segment_locator_gives_it() -> None:
    # Two pieces of one wall (a door between them) and a segment on the wall: no competition of
    # lines, the candidates are the parent's.
    left, right = (
        KnownWall.from_segment((3.0, 0.0), (0.5, 0.0)),
        KnownWall.from_segment((-0.5, 0.0), (-3.0, 0.0)),
    )
    x = np.linspace(-2.0, 2.0, 60)
    x = x[np.abs(x) > 0.6]
    pts = np.column_stack([x, np.full(len(x), -TRUTH[1])])
    old = SegmentWallLocator([left, right]).candidates(pts, TRUTH, 0.0)
    new = VisibleSegmentLocator([left, right]).candidates(pts, TRUTH, 0.0)
    assert new == old and all(len(c) >= 1 for c in new)


def test_bad_ray_count_is_refused() -> None:
    with pytest.raises(ValueError, match="rays"):
        VisibleSegmentLocator([WALL], rays=0)
