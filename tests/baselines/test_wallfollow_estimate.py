"""The pure parts of ``bench/wallfollow_estimate.py``: the odometry frame and the error figures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bench.wallfollow_estimate import error_summary, to_odometry_frame


def test_the_odometry_frame_has_the_start_at_its_origin_and_the_start_heading_along_x() -> None:
    start, yaw = np.array([2.0, -1.0]), math.radians(30.0)
    ahead = start + 3.0 * np.array([math.cos(yaw), math.sin(yaw)])
    right = start + 2.0 * np.array([-math.sin(yaw), math.cos(yaw)])  # NED: y is to the right of x
    got = to_odometry_frame(np.array([start, ahead, right]), start, yaw)
    np.testing.assert_allclose(got, [[0.0, 0.0], [3.0, 0.0], [0.0, 2.0]], atol=1e-12)


def test_the_error_figures_are_the_rms_and_largest_norm() -> None:
    got = error_summary([[3.0, 4.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]])
    assert got["rms"] == pytest.approx(math.sqrt(12.5)) and got["max"] == pytest.approx(5.0)
    assert math.isnan(error_summary(np.zeros((0, 2)), np.zeros((0, 2)))["rms"])
