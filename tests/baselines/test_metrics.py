"""Metrics on synthetic trajectories against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines import metrics


def test_settled_mask_starts_at_settle_time() -> None:
    t = np.arange(0.0, 10.0, 1.0)
    m = metrics.settled(t, 5.0)
    assert m.tolist() == [False] * 5 + [True] * 5


def test_rms_of_constants_and_signs() -> None:
    assert metrics.rms([3.0, -3.0, 3.0]) == pytest.approx(3.0)
    assert metrics.rms([3.0, 4.0]) == pytest.approx(math.sqrt(12.5))
    assert math.isnan(metrics.rms([]))


def test_circle_around_goal_has_its_radius_as_error() -> None:
    # A circle of radius 0.3 m around the goal: every horizontal error is 0.3 m; the height does not count.
    t = np.linspace(0.0, 20.0, 401)
    goal = np.array([2.0, 2.0, -1.0])
    p = np.column_stack([2.0 + 0.3 * np.cos(t), 2.0 + 0.3 * np.sin(t), -1.0 + 0.1 * np.sin(3 * t)])
    e = metrics.horizontal_distance(p, goal)
    rms, mx = metrics.position_error_stats(t, e, 5.0)
    assert rms == pytest.approx(0.3, abs=1e-12)
    assert mx == pytest.approx(0.3, abs=1e-12)


def test_linear_drift_rms_matches_integral() -> None:
    # e(t) = 0.1 (t - 5) after the settling time on a fine grid: RMS over [5, 15] -> 0.1 * 10 / sqrt(3).
    t = np.linspace(0.0, 15.0, 150001)
    p = np.column_stack([np.where(t > 5.0, 0.1 * (t - 5.0), 0.0), np.zeros_like(t), np.zeros_like(t)])
    rms, mx = metrics.position_error_stats(t, metrics.horizontal_distance(p, (0.0, 0.0)), 5.0)
    assert rms == pytest.approx(1.0 / math.sqrt(3.0), rel=1e-3)
    assert mx == pytest.approx(1.0, rel=1e-9)


def test_transient_before_settling_is_ignored() -> None:
    t = np.arange(0.0, 10.0, 0.5)
    e = np.where(t < 5.0, 10.0, 0.2)
    assert metrics.position_error_stats(t, e, 5.0) == pytest.approx((0.2, 0.2))


def test_distance_to_segments_by_hand() -> None:
    seg = [[[0.0, 0.0], [4.0, 0.0]], [[4.0, 0.0], [4.0, 3.0]]]
    pts = np.array([[2.0, 1.0], [5.0, 1.5], [-3.0, -4.0], [4.0, 3.0], [6.0, 5.0]])
    d = metrics.distance_to_segments(pts, seg)
    expected = [1.0, 1.0, 5.0, 0.0, math.hypot(2.0, 2.0)]
    assert d == pytest.approx(expected)


def test_closed_rectangle_cross_track_error() -> None:
    rect = np.array([[0.0, 0.0, 1.0], [4.0, 0.0, 1.0], [4.0, 2.0, 1.0], [0.0, 2.0, 1.0]])
    segs = metrics.path_segments(rect, closed=True)
    assert segs.shape == (4, 2, 2)
    # Inside the rectangle at (1, 0.5): nearest side is y = 0 at 0.5 m; at (2, 1) the centre, 1 m.
    assert metrics.distance_to_segments([[1.0, 0.5], [2.0, 1.0]], segs) == pytest.approx([0.5, 1.0])


def test_mean_speed_and_path_length_of_uniform_motion() -> None:
    t = np.linspace(0.0, 10.0, 1001)
    v = np.tile([0.3, 0.4, 0.1], (len(t), 1))  # 0.5 m/s horizontally
    p = np.column_stack([0.3 * t, 0.4 * t, 0.1 * t])
    assert metrics.mean_speed(t, v, 5.0) == pytest.approx(0.5)
    assert metrics.path_length(p) == pytest.approx(5.0)


def test_swept_angle_of_a_clockwise_lap() -> None:
    a = np.linspace(0.0, 2.0 * math.pi, 200)
    # x = cos, y = sin: from north to east first, clockwise seen from above in NED.
    path = np.column_stack([np.cos(a), np.sin(a)])
    assert metrics.swept_angle(path, (0.0, 0.0)) == pytest.approx(2.0 * math.pi)


def test_episode_metrics_for_wall_following_uses_the_reference_line() -> None:
    # Flying parallel to a straight 1.4 m reference line 0.1 m off it at 0.5 m/s.
    t = np.linspace(0.0, 20.0, 1001)
    p = np.column_stack([0.5 * t, np.full_like(t, 1.5), np.full_like(t, -1.0)])
    v = np.tile([0.5, 0.0, 0.0], (len(t), 1))
    ref = np.array([[0.0, 1.4, -1.0], [30.0, 1.4, -1.0]])
    m = metrics.episode_metrics("wall_follow", t, p, v, reference_path=ref)
    assert m["rms_wall_distance_error_m"] == pytest.approx(0.1)
    assert m["max_wall_distance_error_m"] == pytest.approx(0.1)
    assert m["mean_speed_mps"] == pytest.approx(0.5)
    assert m["n_settled"] == float(np.sum(t >= 5.0 - 1e-9))


def test_episode_metrics_hover_height_error() -> None:
    t = np.linspace(0.0, 10.0, 101)
    p = np.tile([2.0, 2.0, -1.2], (len(t), 1))
    m = metrics.episode_metrics("hover", t, p, np.zeros_like(p), goal=(2.0, 2.0, -1.0))
    assert m["rms_position_error_m"] == pytest.approx(0.0)
    assert m["rms_height_error_m"] == pytest.approx(0.2)


def test_summary_pools_rms_by_sample_counts() -> None:
    eps = [
        {"n_settled": 100.0, "rms_position_error_m": 0.1, "max_position_error_m": 0.3, "success": True},
        {"n_settled": 300.0, "rms_position_error_m": 0.2, "max_position_error_m": 0.5, "collision": True},
    ]
    s = metrics.summarize(eps)
    assert s["rms_position_error_m"] == pytest.approx(math.sqrt((100 * 0.01 + 300 * 0.04) / 400))
    assert s["max_position_error_m"] == pytest.approx(0.5)
    assert s["success_rate"] == pytest.approx(0.5)
    assert s["collision_rate"] == pytest.approx(0.5)


def test_bad_input_is_named() -> None:
    with pytest.raises(metrics.MetricsError, match="segments"):
        metrics.distance_to_segments([[0.0, 0.0]], np.zeros((0, 2, 2)))
    with pytest.raises(metrics.MetricsError, match="unknown task kind"):
        metrics.episode_metrics("race", [0.0], np.zeros((1, 3)), np.zeros((1, 3)))
    with pytest.raises(metrics.MetricsError, match="goal"):
        metrics.episode_metrics("hover", [0.0], np.zeros((1, 3)), np.zeros((1, 3)))
    with pytest.raises(metrics.MetricsError, match="non-decreasing"):
        metrics.settled([1.0, 0.0])
