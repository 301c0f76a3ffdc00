"""The localizer's cheaper line extraction (baselines.features.fast) on analytic scans.

Checked against the analytic walls of the test room and against the chapter-8 extraction
(:func:`baselines.features.extract_lines`) on the same scans.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.features import LineSegment, extract_corners, extract_lines, range_sigma
from baselines.features.fast import extract_lines_fast
from baselines.localization.planar import PlanarLocalizerConfig
from tests.baselines.localization.test_planar import ANGLES, CORNERS, SEGMENTS, cast, noisy

POSES = [(1.5, 1.2, 0.3), (6.5, 2.0, -2.0), (3.0, 5.0, 1.2), (4.0, 2.0, 0.1)]


def _walls_in_scanner(pose: tuple[float, float, float]) -> np.ndarray:
    """``(alpha, r)`` of every segment of the room in the scanner frame at ``pose``, ``(k, 2)``."""
    x, y, yaw = pose
    out = []
    for (ax, ay), (bx, by) in SEGMENTS:
        n = math.atan2(bx - ax, -(by - ay))  # a normal of the segment in the map
        r = (ax - x) * math.cos(n) + (ay - y) * math.sin(n)
        if r < 0:
            n, r = n + math.pi, -r
        out.append((math.remainder(n - yaw, 2 * math.pi), r))
    return np.array(out)


def _nearest_wall(line: LineSegment, walls: np.ndarray) -> tuple[float, float]:
    """Angle and distance differences to the nearest analytic wall line."""
    da = np.abs(np.remainder(walls[:, 0] - line.alpha + math.pi, 2 * math.pi) - math.pi)
    dr = np.abs(walls[:, 1] - line.r)
    k = int(np.argmin(da / 1e-3 + dr / 1e-3))
    return float(da[k]), float(dr[k])


@pytest.mark.parametrize("pose", POSES)
def test_noise_free_lines_are_the_walls(pose: tuple[float, float, float]) -> None:
    ranges = cast(SEGMENTS, pose)
    lines = extract_lines_fast(ranges, ANGLES, range_sigma(ranges))
    assert len(lines) >= 4
    walls = _walls_in_scanner(pose)
    exact = extract_lines(ranges, ANGLES, range_sigma(ranges))
    # Every line lies on a wall, except where the chapter-8 extraction also returns a line off
    # the walls (at pose 0 a wall seen past the pillar's edge, 0.015 rad and 5 cm off): no more
    # of those, and none further off.
    off = [_nearest_wall(ln, walls) for ln in lines]
    off_exact = [_nearest_wall(ln, walls) for ln in exact]
    bad = [o for o in off if o[0] > 1e-6 or o[1] > 1e-6]
    bad_exact = [o for o in off_exact if o[0] > 1e-6 or o[1] > 1e-6]
    assert len(bad) <= len(bad_exact)
    for da, dr in bad:
        assert da <= max(o[0] for o in bad_exact) and dr <= max(o[1] for o in bad_exact)
    for line in lines:
        assert line.n_points == line.indices.size and np.all(np.diff(line.indices) > 0)
    # Every long wall line of the chapter-8 extraction is found, with its corners.
    for ln, (da, dr) in zip(exact, off_exact, strict=True):
        if ln.length < 1.0 or da > 1e-6 or dr > 1e-6:
            continue
        assert any(
            abs(math.remainder(f.alpha - ln.alpha, 2 * math.pi)) < 1e-6 and abs(f.r - ln.r) < 1e-6
            for f in lines
        )
    on_wall = [o[0] <= 1e-6 and o[1] <= 1e-6 for o in off]
    found = extract_corners(lines)
    assert len(found) >= len(extract_corners(exact)) - 1
    # Corners of two wall lines are the room's and the pillar's corners.
    corners = np.array([c.position for c in found if on_wall[c.lines[0]] and on_wall[c.lines[1]]])
    assert len(corners) >= 2
    c, s = math.cos(pose[2]), math.sin(pose[2])
    in_map = corners @ np.array([[c, s], [-s, c]]) + pose[:2]
    assert (
        np.min(np.hypot(*(in_map[:, None, :] - CORNERS[None, :, :]).transpose(2, 0, 1)), axis=1).max() < 1e-6
    )


def test_noisy_lines_agree_with_the_chapter_8_extraction() -> None:
    rng = np.random.default_rng(11)
    for pose in POSES:
        ranges = noisy(cast(SEGMENTS, pose), rng)
        sigma = range_sigma(ranges)
        lines = extract_lines_fast(ranges, ANGLES, sigma)
        exact = extract_lines(ranges, ANGLES, sigma)
        walls = _walls_in_scanner(pose)
        for ln in (ln for ln in exact if ln.length >= 1.0):
            twin = [
                f
                for f in lines
                if abs(math.remainder(f.alpha - ln.alpha, 2 * math.pi)) < 0.02 and abs(f.r - ln.r) < 0.03
            ]
            assert twin, (pose, ln.alpha, ln.r)
            # Both are within a few of their standard deviations of the analytic wall.
            for f in (ln, twin[0]):
                da, dr = _nearest_wall(f, walls)
                assert (
                    da < 5 * math.sqrt(f.covariance[0, 0]) + 1e-3
                    and dr < 5 * math.sqrt(f.covariance[1, 1]) + 5e-3
                )


def test_short_lines_are_left_out_and_bad_input_is_named() -> None:
    ranges = cast(SEGMENTS, POSES[0])
    sigma = range_sigma(ranges)
    long_only = extract_lines_fast(ranges, ANGLES, sigma, min_length=2.0)
    assert long_only and all(ln.length >= 2.0 - 1e-9 for ln in long_only)
    assert len(long_only) < len(extract_lines_fast(ranges, ANGLES, sigma))
    with pytest.raises(ValueError, match="min_length"):
        extract_lines_fast(ranges, ANGLES, sigma, min_length=-1.0)
    with pytest.raises(ValueError, match="step"):
        extract_lines_fast(ranges, ANGLES, sigma, step=0)
    with pytest.raises(ValueError, match="sigma"):
        extract_lines_fast(ranges, ANGLES, 0.0)
    with pytest.raises(ValueError, match="extraction"):
        PlanarLocalizerConfig(extraction="quick")
    assert extract_lines_fast(np.zeros(ANGLES.size), ANGLES, 0.01) == []
