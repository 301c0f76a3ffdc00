"""Laser features: the sector minima against brute force, the feature tables against their definition."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.features import extract_lines, range_sigma
from baselines.wrappers import LaserFeatures, sector_bounds, sector_minima


def _brute_force(ranges: np.ndarray, n_sectors: int, max_range: float) -> np.ndarray:
    n = len(ranges)
    out = np.full(n_sectors, max_range)
    for i in range(n):
        sector = i * n_sectors // n  # beam i lies in the sector whose span holds it
        while not (sector * n // n_sectors <= i < (sector + 1) * n // n_sectors):
            sector += 1 if i >= (sector + 1) * n // n_sectors else -1
        if ranges[i] > 0.0:
            out[sector] = min(out[sector], ranges[i])
    return out


@pytest.mark.parametrize(("n_beams", "n_sectors"), [(1081, 36), (683, 36), (683, 1), (100, 100), (97, 10)])
def test_sector_minima_equal_brute_force(n_beams: int, n_sectors: int) -> None:
    rng = np.random.default_rng(n_beams + n_sectors)
    ranges = rng.uniform(0.1, 30.0, n_beams)
    ranges[rng.random(n_beams) < 0.3] = 0.0  # no returns
    ranges[: n_beams // 5] = 0.0  # whole sectors without a return
    got = sector_minima(ranges, sector_bounds(n_beams, n_sectors), 30.0)
    np.testing.assert_array_equal(got, _brute_force(ranges, n_sectors, 30.0))


def test_sector_bounds_are_validated() -> None:
    with pytest.raises(ValueError, match="got 0"):
        sector_bounds(10, 0)
    with pytest.raises(ValueError, match="got 11"):
        sector_bounds(10, 11)


def test_wrapper_sectors_are_the_scan_minima() -> None:
    env = LaserFeatures(gymnasium.make("uav_envs/QuadHover-v0"), n_sectors=24, keep_laser=True)
    try:
        obs, _ = env.reset(seed=1)
        for _ in range(3):
            obs, *_ = env.step(np.zeros(4, np.float32))
        expected = _brute_force(obs["laser"].astype(np.float64), 24, env.max_range)
        np.testing.assert_allclose(obs["laser_sectors"], expected.astype(np.float32))
        assert obs in env.observation_space
    finally:
        env.close()


def test_lines_are_the_longest_extracted_and_padded() -> None:
    env = LaserFeatures(gymnasium.make("uav_envs/QuadHover-v0", noise=False), k_lines=8, keep_laser=True)
    try:
        obs, _ = env.reset(seed=0)
        scan = obs["laser"].astype(np.float64)
        lines = extract_lines(scan, env.angles, range_sigma(np.where(scan > 0, scan, 1.0), env.accuracy))
        n = min(8, len(lines))
        table = obs["laser_lines"].reshape(8, 3)
        assert obs["laser_lines_mask"].sum() == n >= 2  # the corner's two walls at least
        lengths = sorted((ln.length for ln in lines), reverse=True)[:n]
        np.testing.assert_allclose(table[:n, 2], lengths, rtol=1e-6)
        np.testing.assert_array_equal(table[n:], 0.0)
        # Every return on a line is at least its perpendicular distance r from the scanner.
        assert np.all(table[:n, 1] <= scan[scan > 0].max() + 1e-3)
        assert table[0, 1] >= scan[scan > 0].min() - 0.01
    finally:
        env.close()


def test_arguments_are_validated() -> None:
    base = gymnasium.make("uav_envs/QuadHover-v0")
    with pytest.raises(ValueError, match=r"n_sectors.*got 0"):
        LaserFeatures(base, n_sectors=0)
    with pytest.raises(ValueError, match=r"k_lines.*-1"):
        LaserFeatures(base, k_lines=-1)
    with pytest.raises(ValueError, match="k_corners=2 needs k_lines"):
        LaserFeatures(base, k_corners=2)
    # The UTM-30LX's 1081 beams hold at most 540 lines of two beams each.
    with pytest.raises(
        ValueError, match=r"k_lines=541 is more than a scan of 1081 beams can hold \(at most 540\)"
    ):
        LaserFeatures(base, k_lines=541)
    with pytest.raises(ValueError, match="keep_laser must be True or False, got 'no'"):
        LaserFeatures(base, keep_laser="no")  # type: ignore[arg-type]
    base.close()
    no_laser = gymnasium.make("uav_envs/QuadHover-v0", laser=None)
    with pytest.raises(ValueError, match="'laser' entry"):
        LaserFeatures(no_laser)
    no_laser.close()
