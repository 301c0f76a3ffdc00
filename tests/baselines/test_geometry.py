"""The shared plane geometry against analytic cases: angle wrap, scans to points, line fits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.geometry import LaserGeometry, Line, fit_line, line_direction, scan_points, wrap_angle
from uav_envs.frames import euler_to_rotation


# ------------------------------------------------------------------------------------ angle wrap
@pytest.mark.parametrize(
    ("angle", "expected"),
    [
        (0.0, 0.0),
        (0.5, 0.5),
        (-0.5, -0.5),
        (3.0 * math.pi / 2, -math.pi / 2),
        (-3.0 * math.pi / 2, math.pi / 2),
        (2.0 * math.pi + 0.25, 0.25),
        (-4.0 * math.pi - 0.25, -0.25),
        (101.0, 101.0 - 16.0 * 2.0 * math.pi),
    ],
)
def test_wrap_angle_removes_whole_turns(angle: float, expected: float) -> None:
    assert wrap_angle(angle) == pytest.approx(expected, abs=1e-12)


def test_wrap_angle_at_the_pi_boundaries() -> None:
    # Exactly +-pi stay where they are (the range is closed), just inside stays, just outside
    # comes round to the other end.
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == -math.pi
    eps = 1e-9
    assert wrap_angle(math.pi - eps) == pytest.approx(math.pi - eps, abs=1e-15)
    assert wrap_angle(-math.pi + eps) == pytest.approx(-math.pi + eps, abs=1e-15)
    assert wrap_angle(math.pi + eps) == pytest.approx(-math.pi + eps, abs=1e-15)
    assert wrap_angle(-math.pi - eps) == pytest.approx(math.pi - eps, abs=1e-15)


def test_wrap_angle_keeps_angles_in_range_exactly() -> None:
    # Inside [-pi, pi] nothing is to be removed: the value comes back bit for bit.
    for a in np.linspace(-math.pi, math.pi, 101):
        assert wrap_angle(float(a)) == float(a)
    # Anywhere, the result is in range and differs from the input by a whole number of turns.
    for a in np.random.default_rng(1).uniform(-50.0, 50.0, 200):
        w = wrap_angle(float(a))
        assert -math.pi <= w <= math.pi
        turns = (a - w) / (2.0 * math.pi)
        assert turns == pytest.approx(round(turns), abs=1e-12)


# ------------------------------------------------------------------------------ scans to points
def test_scan_points_of_a_known_scan() -> None:
    # Beams straight ahead, 90 deg right, straight back and 45 deg left (FRD: y right).
    r = np.array([2.0, 1.0, 3.0, math.sqrt(2.0)])
    a = np.array([0.0, math.pi / 2, math.pi, -math.pi / 4])
    np.testing.assert_allclose(
        scan_points(r, a), [[2.0, 0.0], [0.0, 1.0], [-3.0, 0.0], [1.0, -1.0]], atol=1e-15
    )


def test_scan_points_drops_invalid_returns_and_keeps_a_sector() -> None:
    r = np.array([0.0, 1.0, 2.0, 40.0, np.nan, 0.05])
    a = np.array([0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0])
    pts = scan_points(r, a, min_range=0.1, max_range=30.0)
    np.testing.assert_allclose(pts, [[1.0, 0.0], [0.0, 2.0]], atol=1e-15)
    np.testing.assert_allclose(scan_points(r, a, 0.1, 30.0, sector=(1.0, 2.0)), [[0.0, 2.0]], atol=1e-15)
    assert scan_points(np.zeros(3), np.zeros(3)).shape == (0, 2)  # no returns at all
    with pytest.raises(ValueError, match="same shape"):
        scan_points(r, a[:3])


def test_laser_geometry_mount_and_levelling() -> None:
    # A scanner mounted upside down (x forward, y mirrored) 0.1 m below the CG.
    mirror = np.diag([1.0, -1.0, -1.0])
    laser = LaserGeometry(np.array([0.0, math.pi / 2]), mirror, np.array([0.0, 0.0, 0.1]), 30.0)
    pb = laser.body_points([2.0, 1.0])
    np.testing.assert_allclose(pb, [[2.0, 0.0, 0.1], [0.0, -1.0, 0.1]], atol=1e-15)
    np.testing.assert_allclose(laser.body_angles(), [0.0, -math.pi / 2], atol=1e-15)
    # Max-range beams are no returns; levelling by roll and pitch is R(roll, pitch, 0) of (4.1).
    assert laser.body_points([30.0, 1.0]).shape == (1, 3)
    roll, pitch = 0.1, -0.2
    level = laser.level_points([2.0, 1.0], roll, pitch)
    np.testing.assert_allclose(level, (pb @ euler_to_rotation(roll, pitch, 0.0).T)[:, :2], atol=1e-15)
    with pytest.raises(ValueError, match="beams"):
        laser.body_points([1.0, 2.0, 3.0])


# ------------------------------------------------------------------------------------ line fits
def test_fit_line_through_known_points() -> None:
    # y = 0.5 x + 2: unit normal (-0.5, 1) / sqrt(1.25) from the origin, distance 2 / sqrt(1.25).
    x = np.linspace(-1.0, 1.0, 50)
    pts = np.column_stack([x, 0.5 * x + 2.0])
    line = fit_line(pts)
    k = math.hypot(1.0, 0.5)
    np.testing.assert_allclose(line.normal, [-0.5 / k, 1.0 / k], atol=1e-12)
    assert line.distance == pytest.approx(2.0 / k, abs=1e-12)
    np.testing.assert_allclose(line.direction, [1.0 / k, 0.5 / k], atol=1e-12)
    assert line.angle == pytest.approx(math.atan(0.5), abs=1e-12)
    assert line.normal_angle == pytest.approx(math.atan2(1.0, -0.5), abs=1e-12)
    assert line.rms == pytest.approx(0.0, abs=1e-7)
    assert line.n_points == 50
    np.testing.assert_allclose(pts @ line.normal, line.distance, atol=1e-12)


def test_fit_line_residual_of_two_parallel_rows() -> None:
    # Points at y = 1 +- 0.1 in equal numbers: the TLS line is y = 1, the RMS residual 0.1.
    x = np.linspace(-2.0, 2.0, 41)
    pts = np.vstack([np.column_stack([x, np.full_like(x, 1.1)]), np.column_stack([x, np.full_like(x, 0.9)])])
    line = fit_line(pts)
    np.testing.assert_allclose(line.normal, [0.0, 1.0], atol=1e-12)
    assert line.distance == pytest.approx(1.0, abs=1e-12)
    assert line.rms == pytest.approx(0.1, abs=1e-12)


def test_fit_line_normal_points_towards_the_line_and_direction_forward() -> None:
    # A vertical line x = -3 (behind the origin): the normal points to -x, the direction is +y.
    y = np.linspace(-1.0, 1.0, 11)
    line = fit_line(np.column_stack([np.full_like(y, -3.0), y]))
    np.testing.assert_allclose(line.normal, [-1.0, 0.0], atol=1e-12)
    assert line.distance == pytest.approx(3.0, abs=1e-12)
    np.testing.assert_allclose(line.direction, [0.0, 1.0], atol=1e-12)
    assert line.angle == pytest.approx(math.pi / 2, abs=1e-12)


def test_line_direction_has_non_negative_x() -> None:
    for b in np.linspace(-math.pi, math.pi, 37):
        n = np.array([math.cos(b), math.sin(b)])
        t = line_direction(n)
        assert float(t @ n) == pytest.approx(0.0, abs=1e-15)
        assert t[0] > 0.0 or (t[0] == 0.0 and t[1] > 0.0)


def test_fit_line_errors() -> None:
    with pytest.raises(ValueError, match="at least 2"):
        fit_line(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="at least 2"):
        fit_line(np.array([[0.0, 0.0], [np.nan, 1.0]]))
    with pytest.raises(ValueError, match="coincide"):
        fit_line(np.ones((5, 2)))
    with pytest.raises(ValueError, match="shape"):
        fit_line(np.zeros((5, 3)))


def test_line_is_frozen() -> None:
    line = Line(np.array([0.0, 1.0]), 1.0, np.array([1.0, 0.0]), 0.0, 0.0, 2)
    with pytest.raises(AttributeError):
        line.distance = 2.0  # type: ignore[misc]


def test_fit_line_agrees_with_the_principal_axis_of_an_svd() -> None:
    # Second implementation: the direction is the first right-singular vector of the centred points.
    rng = np.random.default_rng(3)
    for _ in range(20):
        b = rng.uniform(-math.pi, math.pi)
        t = np.array([math.cos(b), math.sin(b)])
        pts = rng.uniform(-3.0, 3.0, 2) + np.outer(rng.uniform(-2.0, 2.0, 30), t)
        pts += 0.02 * rng.standard_normal(pts.shape)
        centre = pts.mean(axis=0)
        _, s, vt = np.linalg.svd(pts - centre, full_matrices=False)
        normal = np.array([-vt[0, 1], vt[0, 0]])
        if normal @ centre < 0.0:
            normal = -normal
        line = fit_line(pts)
        np.testing.assert_allclose(line.normal, normal, atol=1e-10)
        assert line.distance == pytest.approx(float(normal @ centre), abs=1e-10)
        assert line.rms == pytest.approx(s[1] / math.sqrt(len(pts)), abs=1e-10)
