"""The figure helpers: line extents from an occupancy grid, the rigid fit of a reference path."""

from __future__ import annotations

import numpy as np

from baselines.slam.__main__ import reference_in_estimate_frame
from baselines.slam.geometry import compose
from baselines.slam.occupancy import render_occupancy
from baselines.slam.plotting import line_extents
from tests.baselines.slam.test_occupancy import _room_ranges


def test_line_extents_span_the_walls_of_a_room_and_skip_an_unsupported_line() -> None:
    half = (4.0, 3.0)
    angles = np.deg2rad(np.arange(-180.0, 180.0, 0.5))
    poses = np.array([[0.0, 0.0, 0.0], [1.5, 1.0, 0.7], [-2.0, -1.0, 2.0]])
    ranges = np.array([_room_ranges(p, angles, half) for p in poses])
    grid = render_occupancy(poses, ranges, angles, max_range=30.0, resolution=0.05)
    # The walls y = 3 (normal +y, r = 3) and x = -4 (normal -x, r = 4), a line outside the room
    # and one across it (it meets the side walls a cell wide each: its longest run is that short).
    lines = np.array([[np.pi / 2, 3.0], [np.pi, 4.0], [np.pi / 2, 10.0], [np.pi / 2, 1.0]])
    seg = line_extents(lines, grid)
    top = np.sort(seg[0][:, 0])
    np.testing.assert_allclose(seg[0][:, 1], 3.0, atol=1e-9)
    np.testing.assert_allclose(top, [-4.0, 4.0], atol=0.15)  # the wall's length, to a cell or two
    np.testing.assert_allclose(seg[1][:, 0], -4.0, atol=1e-9)
    np.testing.assert_allclose(np.sort(seg[1][:, 1]), [-3.0, 3.0], atol=0.15)
    assert np.all(np.isnan(seg[2]))
    assert np.linalg.norm(seg[3][1] - seg[3][0]) < 0.3


def test_reference_is_moved_onto_the_estimate_by_the_exact_rigid_motion() -> None:
    rng = np.random.default_rng(2)
    reference = np.cumsum(rng.normal(0.0, 0.5, (50, 3)), axis=0)
    motion = np.array([3.0, -2.0, 0.8])
    estimate = compose(motion, reference)
    np.testing.assert_allclose(reference_in_estimate_frame(estimate, reference), estimate, atol=1e-9)
