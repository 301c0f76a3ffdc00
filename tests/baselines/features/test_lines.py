"""Line extraction on analytic scans: exact answers, covariance consistency, merging, clutter."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.stats import chi2

from baselines.features import (
    LineExtractionConfig,
    extract_lines,
    extract_lines_from_points,
    fit_line,
    range_sigma,
)
from baselines.geometry import wrap_angles

#: A full-circle scanner: 1440 beams, 0.25 deg apart.
FULL = np.linspace(-math.pi, math.pi, 1440, endpoint=False)
#: The UTM-30LX: 1081 beams over 270 deg.
UTM = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 1081)


def truth_polar(segment: np.ndarray) -> np.ndarray:
    """``(alpha, r)`` of the line through a segment, ``r >= 0``."""
    d = segment[1] - segment[0]
    n = np.array([d[1], -d[0]]) / np.hypot(*d)
    r = float(n @ segment[0])
    if r < 0:
        n, r = -n, -r
    return np.array([math.atan2(n[1], n[0]), r])


def error(line_params: np.ndarray, truth: np.ndarray) -> np.ndarray:
    return np.array([float(wrap_angles(line_params[0] - truth[0])), line_params[1] - truth[1]])


def match(lines: list, truths: np.ndarray) -> list[int]:
    """Index of the nearest true line (in alpha, then r) for each extracted line."""
    out = []
    for line in lines:
        cost = [abs(error(line.params, t)[0]) + abs(error(line.params, t)[1]) for t in truths]
        out.append(int(np.argmin(cost)))
    return out


def test_fit_line_is_exact_without_noise() -> None:
    angles = np.linspace(-0.4, 0.9, 50)
    alpha, r = 0.3, 2.5
    ranges = r / np.cos(angles - alpha)
    params, cov = fit_line(ranges, angles, 0.01)
    np.testing.assert_allclose(params, [alpha, r], atol=1e-10)
    assert np.all(np.linalg.eigvalsh(cov) > 0)


def test_fit_line_covariance_of_a_normal_view_is_the_textbook_one() -> None:
    """Seen along its normal with equal sigma, the ML fit is ordinary least squares on t."""
    angles = np.linspace(-0.3, 0.3, 41)
    ranges = 2.0 / np.cos(angles)
    sigma = 0.01
    _, cov = fit_line(ranges, angles, sigma)
    t = 2.0 * np.tan(angles)
    w = 1.0 / (sigma * np.cos(angles)) ** 2  # perpendicular variance sigma^2 cos^2
    info = np.array([[np.sum(w * t * t), -np.sum(w * t)], [-np.sum(w * t), np.sum(w)]])
    np.testing.assert_allclose(cov, np.linalg.inv(info), rtol=1e-9, atol=1e-18)


def test_square_room_gives_four_lines_at_the_true_place(render, room) -> None:
    walls = room(-2.0, -3.0, 4.0, 2.5)
    true = render(walls, (0.0, 0.0), FULL)
    rng = np.random.default_rng(1)
    sigma = range_sigma(true)
    ranges = true + sigma * rng.standard_normal(true.size)
    lines = extract_lines(ranges, FULL, sigma)
    truths = np.array([truth_polar(w) for w in walls])
    assert len(lines) == 4
    assert sorted(match(lines, truths)) == [0, 1, 2, 3]
    for line, k in zip(lines, match(lines, truths), strict=True):
        e = error(line.params, truths[k])
        assert e @ np.linalg.solve(line.covariance, e) < chi2.ppf(0.9999, 2)
        # End points close to the room's corners: the wall is seen to its ends.
        assert line.length > 0.95 * float(np.hypot(*(walls[k][1] - walls[k][0])))
    # The wall behind (at +-180 deg) starts and ends the scan: merged across the scan.
    assert max(line.pieces.shape[0] for line in lines) >= 4


def nees_trials(
    render: Callable, walls: np.ndarray, origin: tuple[float, float], angles: np.ndarray, trials: int
) -> tuple[np.ndarray, int]:
    true = render(walls, origin, angles)
    truths = np.array([truth_polar(w - np.asarray(origin)) for w in walls])
    sigma = range_sigma(true)
    rng = np.random.default_rng(7)
    nees, missed = [], 0
    for _ in range(trials):
        ranges = np.where(true > 0, true + sigma * rng.standard_normal(true.size), 0.0)
        lines = extract_lines(ranges, angles, np.where(true > 0, sigma, 1.0))
        missed += len(lines) != len(walls)
        for line, k in zip(lines, match(lines, truths), strict=True):
            e = error(line.params, truths[k])
            nees.append(float(e @ np.linalg.solve(line.covariance, e)))
    return np.array(nees), missed


def test_fit_covariance_is_consistent_monte_carlo() -> None:
    """NEES of the ML fit (8.22)-(8.24) averages 2 within the chi-square 99 % bounds.

    One wall seen obliquely (weights differ along it) with 1 % range noise; the same test
    rejects the covariance scaled by 1.3 or 1/1.3.
    """
    rng = np.random.default_rng(0)
    alpha, r = 0.3, 2.0
    angles = np.linspace(-0.9, 1.2, 200)
    true = r / np.cos(angles - alpha)
    sigma = range_sigma(true)
    nees = []
    for _ in range(500):
        params, cov = fit_line(true + sigma * rng.standard_normal(true.size), angles, sigma)
        e = error(params, np.array([alpha, r]))
        nees.append(float(e @ np.linalg.solve(cov, e)))
    mean, n = float(np.mean(nees)), len(nees)
    lo, hi = chi2.ppf(0.005, 2 * n) / n, chi2.ppf(0.995, 2 * n) / n
    assert lo < mean < hi, f"mean NEES {mean:.3f} outside [{lo:.3f}, {hi:.3f}]"
    assert not lo < mean / 1.3 < hi and not lo < mean * 1.3 < hi


def test_extracted_line_covariance_is_consistent_monte_carlo(render, room) -> None:
    """NEES of whole-scan extraction in a room averages about 2 (within 20 %).

    The segmentation (boundaries chosen near corners, pieces merged) makes the extracted lines
    slightly overconfident: about 2.2 measured over 600 lines, so the band is 20 % and not
    the chi-square bounds of the single fit above; it still rejects a covariance off by 1.5.
    Gross failures (NEES above the 99.999 % quantile: a segmentation error) are counted apart
    and must stay below 1 %.
    """
    walls = room(-2.0, -3.0, 4.0, 2.5)
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    nees, missed = nees_trials(render, walls, (0.0, 0.0), angles, trials=100)
    assert missed <= 1
    gross = nees > chi2.ppf(0.99999, 2)
    assert gross.mean() < 0.01
    mean = float(nees[~gross].mean())
    assert 2.0 / 1.2 < mean < 2.0 * 1.2, f"mean NEES {mean:.3f}"
    assert not 2.0 / 1.2 < mean / 1.5 < 2.0 * 1.2 and not 2.0 / 1.2 < mean * 1.5 < 2.0 * 1.2


def test_door_gap_and_a_box(render, room) -> None:
    """A wall with a door and a box in the room: the door wall is one line; the box adds two."""
    walls = list(room(0.0, 0.0, 6.0, 5.0))
    door = walls.pop(0)  # y = 0 wall, from (0, 0) to (6, 0): a 0.9 m door at x = 2 .. 2.9
    walls += [np.array([door[0], [2.0, 0.0]]), np.array([[2.9, 0.0], door[1]])]
    box = room(3.7, 1.7, 4.3, 2.3)
    segments = np.concatenate([np.array(walls), box])
    origin = np.array([1.5, 0.8])
    true = render(segments, origin, FULL)
    rng = np.random.default_rng(3)
    sigma = range_sigma(true)
    ranges = np.where(true > 0, true + sigma * rng.standard_normal(true.size), 0.0)
    lines = extract_lines(ranges, FULL, np.where(true > 0, sigma, 1.0))
    truths = np.array([truth_polar(s - origin) for s in (*walls[:3], walls[3], box[0], box[3])])
    # Three plain walls, the door wall once, the two box faces the scanner sees.
    assert len(lines) == 6
    assert sorted(match(lines, truths)) == [0, 1, 2, 3, 4, 5]
    door_line = lines[match(lines, truths).index(3)]
    assert door_line.pieces.shape[0] >= 4  # merged across the door
    # The wall behind the box (x = 6) is one line too, its shadow bridged.
    back = lines[match(lines, truths).index(0)]
    assert back.pieces.shape[0] >= 4


def test_collinear_pieces_merge_across_a_gap_and_offset_ones_do_not(render) -> None:
    angles = np.linspace(-1.2, 1.2, 600)
    pieces = np.array([[[2.0, -3.0], [2.0, -0.5]], [[2.0, 0.5], [2.0, 3.0]]])
    true = render(pieces, (0.0, 0.0), angles)
    sigma = range_sigma(np.where(true > 0, true, 1.0))
    rng = np.random.default_rng(5)
    ranges = np.where(true > 0, true + sigma * rng.standard_normal(true.size), 0.0)
    merged = extract_lines(ranges, angles, sigma)
    assert len(merged) == 1 and merged[0].pieces.shape == (4, 2)
    np.testing.assert_allclose(merged[0].end_points[:, 0], 2.0, atol=0.05)
    assert merged[0].length > 5.9
    separate = extract_lines(ranges, angles, sigma, LineExtractionConfig(merge=False))
    assert len(separate) == 2
    # Moved 0.15 m back, the second piece is a different (parallel) line.
    shifted = pieces.copy()
    shifted[1, :, 0] = 2.15
    true = render(shifted, (0.0, 0.0), angles)
    ranges = np.where(true > 0, true + sigma * rng.standard_normal(true.size), 0.0)
    assert len(extract_lines(ranges, angles, sigma)) == 2


def test_furniture_legs_are_not_lines(render) -> None:
    """Small squares (5 cm chair legs) in front of a wall give no line; the wall is one."""
    legs = []
    for cx, cy in [(1.0, -0.5), (1.0, 0.0), (1.4, -0.5), (1.4, 0.0)]:
        c = np.array([[cx, cy], [cx + 0.05, cy], [cx + 0.05, cy + 0.05], [cx, cy + 0.05]])
        legs += list(np.stack([c, np.roll(c, -1, 0)], 1))
    wall = np.array([[[3.0, -4.0], [3.0, 4.0]]])
    segments = np.concatenate([wall, np.array(legs)])
    true = render(segments, (0.0, 0.0), UTM)
    sigma = range_sigma(np.where(true > 0, true, 1.0))
    rng = np.random.default_rng(2)
    ranges = np.where(true > 0, true + sigma * rng.standard_normal(true.size), 0.0)
    lines = extract_lines(ranges, UTM, sigma)
    assert len(lines) == 1
    np.testing.assert_allclose(lines[0].params, [0.0, 3.0], atol=0.02)


def test_points_input_matches_ranges_input(render, room) -> None:
    true = render(room(-2.0, -3.0, 4.0, 2.5), (0.0, 0.0), UTM)
    ok = true > 0
    pts = np.column_stack([true * np.cos(UTM), true * np.sin(UTM)])[ok]
    a = extract_lines(true, UTM, 0.01)
    b = extract_lines_from_points(pts, 0.01)
    # Four walls; the one behind is seen at both ends of the 270 deg scan, 4 m apart (more than
    # the merge gap), so it is two lines.
    assert len(a) == len(b) == 5
    for la, lb in zip(a, b, strict=True):
        np.testing.assert_allclose(la.params, lb.params, atol=1e-9)


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match="shape"):
        extract_lines(np.ones(5), np.ones(4), 0.01)
    with pytest.raises(ValueError, match="sigma"):
        extract_lines(np.ones(10), np.linspace(0, 1, 10), -1.0)
    with pytest.raises(ValueError, match="sigma"):
        extract_lines(np.ones(10), np.linspace(0, 1, 10), np.ones(3))
    with pytest.raises(ValueError, match="min_points"):
        LineExtractionConfig(min_points=1)
    with pytest.raises(ValueError, match="at least 2"):
        fit_line([1.0], [0.0], 0.01)
    assert extract_lines(np.zeros(100), np.linspace(-1, 1, 100), 0.01) == []


def test_a_column_hidden_in_the_noise_leaves_the_wall_intact(render) -> None:
    """A 0.25 m deep column on a wall 6 m away (below the chord threshold there, 0.32 m).

    The wall on both sides is one line at its true place in every draw, holding few of the
    column's returns, and whatever the column's 19 returns become stays there. Whether the
    column face comes out as its own line depends on the draw (about half of them): see
    docs/features.md, Limits.
    """
    segments = np.array(
        [
            [[6.0, -4.0], [6.0, -0.25]],
            [[6.0, -0.25], [5.75, -0.25]],
            [[5.75, -0.25], [5.75, 0.25]],
            [[5.75, 0.25], [6.0, 0.25]],
            [[6.0, 0.25], [6.0, 4.0]],
        ]
    )
    true = render(segments, (0.0, 0.0), UTM)
    sigma = range_sigma(np.where(true > 0, true, 1.0))
    column = np.flatnonzero((true > 0) & (true < 5.9))  # beams on the column's face
    for seed in range(10):
        rng = np.random.default_rng(seed)
        ranges = np.where(true > 0, true + sigma * rng.standard_normal(true.size), 0.0)
        lines = extract_lines(ranges, UTM, sigma)
        walls = [line for line in lines if abs(line.r - 6.0) < 0.03 and abs(line.alpha) < math.radians(0.5)]
        assert len(walls) == 1 and walls[0].pieces.shape[0] == 4, f"seed {seed}"
        assert np.isin(column, walls[0].indices).mean() < 0.2
        for line in lines:
            if line is not walls[0]:
                assert column[0] - 15 <= line.indices[0] and line.indices[-1] <= column[-1] + 15


def test_the_merge_order_is_numpy_stable_argsort() -> None:
    """The order in which the kernel tries pairs for merging: numpy's stable argsort, ties kept."""
    from baselines.features import kernels

    rng = np.random.default_rng(3)
    for n in (0, 1, 2, 7, 64, 1000):
        v = np.round(rng.random(n + 3) * 5.0) / 5.0  # many equal values; the last 3 not sorted
        v[rng.random(v.size) < 0.1] = -0.0
        np.testing.assert_array_equal(kernels._stable_order(v[:n]), np.argsort(v[:n], kind="stable"))
