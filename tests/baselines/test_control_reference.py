"""Laser line fits and the local-wall references (4.65)-(4.69) against analytic geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.control import (
    FilteredDifference,
    corner_reference,
    fit_wall,
    rotation_body_from_wall,
    wall_following_reference,
)

# UTM-30LX-like scan: 1081 beams over 270 deg (section 3.6).
ANGLES = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 1081)


def wall_ranges(
    angles: np.ndarray, normal_angle: float, distance: float, max_range: float = 30.0
) -> np.ndarray:
    """Exact ranges to the infinite wall ``{q : n . q = d}`` with ``n = (cos b, sin b)``; 0 = no return."""
    c = np.cos(angles - normal_angle)
    with np.errstate(divide="ignore"):
        r = np.where(c > 1e-9, distance / c, 0.0)
    return np.where(r < max_range, r, 0.0)


@pytest.mark.parametrize("psi_w", [0.0, 0.2, -0.35])
def test_fit_recovers_a_wall_on_the_left(psi_w):
    # A wall on the left at 1.4 m (the 4.7 flight test), running at psi_w to the heading.
    d = 1.4
    normal_angle = psi_w - math.pi / 2
    r = wall_ranges(ANGLES, normal_angle, d)
    line = fit_wall(r, ANGLES, sector=(-2.0, -1.1))
    assert line.distance == pytest.approx(d, abs=1e-9)
    assert line.angle == pytest.approx(psi_w, abs=1e-9)
    np.testing.assert_allclose(line.normal, [math.cos(normal_angle), math.sin(normal_angle)], atol=1e-9)
    assert line.direction[0] > 0.0
    assert line.rms < 1e-9


def test_fit_with_one_percent_range_noise():
    rng = np.random.default_rng(7)
    d, psi_w = 2.0, 0.1
    normal_angle = psi_w - math.pi / 2
    r = wall_ranges(ANGLES, normal_angle, d)
    sector = (ANGLES >= -2.0) & (ANGLES <= -1.1)
    noisy = r + 0.01 * r * rng.standard_normal(r.shape)  # about 1 % accuracy (section 3.6)
    line = fit_wall(noisy, ANGLES, sector=(-2.0, -1.1))
    n = int(np.count_nonzero(sector & (r > 0)))
    # A range error of 1 % of r = d / cos(a) moves a point by 0.01 d across the wall, at any angle.
    sigma = 0.01 * d
    assert abs(line.distance - d) < 5 * sigma / math.sqrt(n)
    # Angle: perpendicular noise over a segment of length L gives about sigma sqrt(12 / n) / L.
    length = d * (math.tan(2.0 - math.pi / 2 + 0.1) + math.tan(math.pi / 2 - 1.1 - 0.1))
    assert abs(line.angle - psi_w) < 5 * sigma * math.sqrt(12.0 / n) / length
    assert line.rms == pytest.approx(sigma, rel=0.15)


def test_wall_following_reference_is_4_65_to_4_67():
    psi_w, d, r_ref, v_r, dt = 0.15, 1.8, 1.4, 0.5, 1.0
    line = fit_wall(wall_ranges(ANGLES, psi_w - math.pi / 2, d), ANGLES, sector=(-2.0, -1.1))
    ref = wall_following_reference(line, r_ref, v_r, dt, height=1.2, height_ref=1.0)
    rot = rotation_body_from_wall(psi_w)  # (4.66), wall on the left
    p_wall_target = np.array([v_r * dt, r_ref, 0.0])
    p_wall_vehicle = np.array([0.0, d, 0.0])
    np.testing.assert_allclose(
        ref.position[:2], (rot @ (p_wall_target - p_wall_vehicle))[:2], atol=1e-9
    )  # (4.65)
    np.testing.assert_allclose(ref.velocity, rot @ np.array([v_r, 0.0, 0.0]), atol=1e-9)  # (4.67)
    np.testing.assert_allclose(ref.acceleration, 0.0)
    assert ref.position[2] == pytest.approx(0.2)  # 0.2 m too high: go down (body z down)
    assert ref.heading == pytest.approx(psi_w)
    with pytest.raises(ValueError, match="height"):
        wall_following_reference(line, r_ref, v_r, dt, height=1.0)


def test_wall_following_on_the_right_moves_towards_the_wall():
    # A right wall 2 m away, held at 1.4 m: the reference point lies 0.6 m to the right.
    line = fit_wall(wall_ranges(ANGLES, math.pi / 2, 2.0), ANGLES, sector=(1.1, 2.0))
    ref = wall_following_reference(line, 1.4, 0.0, 1.0)
    np.testing.assert_allclose(ref.position, [0.0, 0.6, 0.0], atol=1e-9)


@pytest.mark.parametrize("yaw", [0.0, 0.3])
def test_corner_reference_is_the_hover_point(yaw):
    # Corner of a front wall (x = 3) and a left wall (y = -2.5) in a level frame; vehicle at the
    # origin with heading yaw; hover 2 m from both walls (section 4.7): the point (1, -0.5).
    c, s = math.cos(yaw), math.sin(yaw)
    world_to_body = np.array([[c, s], [-s, c]])
    front_n = world_to_body @ np.array([1.0, 0.0])
    left_n = world_to_body @ np.array([0.0, -1.0])
    a_front = math.atan2(front_n[1], front_n[0])
    a_left = math.atan2(left_n[1], left_n[0])
    front = fit_wall(wall_ranges(ANGLES, a_front, 3.0), ANGLES, sector=(a_front - 0.3, a_front + 0.3))
    left = fit_wall(wall_ranges(ANGLES, a_left, 2.5), ANGLES, sector=(a_left - 0.3, a_left + 0.3))
    ref = corner_reference(front, left, 2.0, 2.0)
    np.testing.assert_allclose(ref.position[:2], world_to_body @ np.array([1.0, -0.5]), atol=1e-9)
    np.testing.assert_allclose(ref.velocity, 0.0)
    assert ref.heading == pytest.approx(-yaw, abs=1e-9)  # parallel to the left wall
    with pytest.raises(ValueError, match="parallel"):
        corner_reference(left, left, 2.0, 2.0)


def test_filtered_difference_of_a_ramp():
    f = FilteredDifference(time_constant=0.1, size=1)
    for k in range(200):
        v = f.update([0.3 * 0.02 * k], 0.02)
    assert v[0] == pytest.approx(0.3, rel=1e-9)
