"""Corner extraction: positions and covariance (8.25)-(8.27) on analytic scans."""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import chi2

from baselines.features import (
    CornerConfig,
    LineExtractionConfig,
    extract_corners,
    extract_features,
    intersect_lines,
    range_sigma,
)

FULL = np.linspace(-math.pi, math.pi, 1440, endpoint=False)


def noisy(render, segments, origin, angles, seed):
    true = render(segments, origin, angles)
    sigma = range_sigma(np.where(true > 0, true, 1.0))
    rng = np.random.default_rng(seed)
    return np.where(true > 0, true + sigma * rng.standard_normal(true.size), 0.0), sigma


def nearest(corners, point):
    d = [float(np.hypot(*(c.position - point))) for c in corners]
    k = int(np.argmin(d))
    return corners[k], d[k]


def test_intersection_covariance_matches_a_numerical_jacobian() -> None:
    p1, p2 = np.array([0.4, 2.0]), np.array([2.1, 3.0])
    c1 = np.array([[4e-5, 1e-5], [1e-5, 9e-5]])
    c2 = np.array([[2e-5, -3e-6], [-3e-6, 5e-5]])

    def corner(v: np.ndarray) -> np.ndarray:
        a = np.array([[math.cos(v[0]), math.sin(v[0])], [math.cos(v[2]), math.sin(v[2])]])
        return np.linalg.solve(a, [v[1], v[3]])

    v0 = np.concatenate([p1, p2])
    h = 1e-7
    jac = np.column_stack([(corner(v0 + h * e) - corner(v0 - h * e)) / (2 * h) for e in np.eye(4)])
    block = np.zeros((4, 4))
    block[:2, :2], block[2:, 2:] = c1, c2
    pos, cov = intersect_lines(p1, c1, p2, c2)
    np.testing.assert_allclose(pos, corner(v0), atol=1e-12)
    np.testing.assert_allclose(cov, jac @ block @ jac.T, rtol=1e-6)


def test_room_corners_are_concave_right_angles_at_the_true_place(render, room) -> None:
    walls = room(-2.0, -3.0, 4.0, 2.5)
    ranges, sigma = noisy(render, walls, (0.0, 0.0), FULL, seed=4)
    lines, corners = extract_features(ranges, FULL, sigma)
    assert len(lines) == 4 and len(corners) == 4
    for x, y in [(-2.0, -3.0), (4.0, -3.0), (4.0, 2.5), (-2.0, 2.5)]:
        c, d = nearest(corners, np.array([x, y]))
        e = c.position - (x, y)
        assert e @ np.linalg.solve(c.covariance, e) < chi2.ppf(0.9999, 2)
        assert d < 0.03
        assert not c.convex
        assert abs(c.angle - math.pi / 2) < math.radians(1.0)
        # The bisector points into the room, from the corner towards the scanner's side.
        assert math.cos(c.direction - math.atan2(-y, -x)) > 0.9
        np.testing.assert_allclose(c.full_covariance[:2, :2], c.covariance)


def test_a_box_corner_is_convex(render, room) -> None:
    segments = np.concatenate([room(-3.0, -3.0, 5.0, 3.0), room(1.5, 0.5, 2.3, 1.3)])
    ranges, sigma = noisy(render, segments, (0.0, 0.0), FULL, seed=6)
    _, corners = extract_features(ranges, FULL, sigma)
    box, d = nearest(corners, np.array([1.5, 0.5]))  # the box corner facing the scanner
    assert d < 0.03 and box.convex
    assert abs(box.angle - math.pi / 2) < math.radians(2.0)
    # Three room corners; the fourth, (5, 3), is in the box's shadow.
    assert sum(not c.convex for c in corners) == 3
    assert nearest(corners, np.array([5.0, 3.0]))[1] > 0.5


def test_corner_covariance_is_consistent_monte_carlo(render, room) -> None:
    """Corner NEES averages about 2: within 25 % (the lines' slight overconfidence adds up)."""
    walls = room(-2.0, -3.0, 4.0, 2.5)
    truth = np.array([[-2.0, -3.0], [4.0, -3.0], [4.0, 2.5], [-2.0, 2.5]])
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    nees = []
    for seed in range(60):
        ranges, sigma = noisy(render, walls, (0.0, 0.0), angles, seed=100 + seed)
        _, corners = extract_features(ranges, angles, sigma)
        for c in corners:
            e = c.position - truth[np.argmin(np.hypot(*(truth - c.position).T))]
            nees.append(float(e @ np.linalg.solve(c.covariance, e)))
    nees_arr = np.array(nees)
    assert nees_arr.size >= 0.95 * 4 * 60
    gross = nees_arr > chi2.ppf(0.99999, 2)
    assert gross.mean() < 0.02
    mean = float(nees_arr[~gross].mean())
    assert 2.0 / 1.25 < mean < 2.0 * 1.25, f"mean corner NEES {mean:.3f}"
    assert not 2.0 / 1.25 < mean * 1.6 < 2.0 * 1.25 and not 2.0 / 1.25 < mean / 1.6 < 2.0 * 1.25


def test_no_virtual_corner_where_walls_do_not_meet(render) -> None:
    """Two walls whose ends stop 1 m short of their intersection make no corner."""
    segments = np.array([[[3.0, -3.0], [3.0, 1.0]], [[2.0, 2.0], [-3.0, 2.0]]])
    ranges, sigma = noisy(render, segments, (0.0, 0.0), FULL, seed=8)
    lines, corners = extract_features(ranges, FULL, sigma)
    assert len(lines) == 2 and corners == []
    # Allowed 1.5 m, the same pair is a corner at (3, 2).
    far = extract_corners(lines, CornerConfig(max_distance=1.5))
    assert len(far) == 1 and np.hypot(*(far[0].position - (3.0, 2.0))) < 0.05


def test_shallow_angles_make_no_corner(render) -> None:
    """Two walls meeting at 20 degrees are below the default 30 degree minimum."""
    apex = np.array([3.0, 0.0])
    d1, d2 = (
        np.array([-math.sin(0.0), 1.0]),
        np.array([-math.sin(math.radians(20)), math.cos(math.radians(20))]),
    )
    segments = np.array([[apex, apex - 3 * d1], [apex, apex + 3 * d2]])
    ranges, sigma = noisy(render, segments, (0.0, 0.0), FULL, seed=9)
    cfg = LineExtractionConfig(merge=False)
    lines, corners = extract_features(ranges, FULL, sigma, cfg)
    assert len(lines) == 2 and corners == []
    assert len(extract_corners(lines, CornerConfig(min_angle=math.radians(15)))) == 1
