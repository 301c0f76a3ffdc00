"""bench.slam_bench's 1081-beam flight: its scans against the plan's walls, and the figures it gives
(values are not checked: timing belongs to the benchmarks, not to tests)."""

from __future__ import annotations

import numpy as np

from bench.slam_bench import fastslam_simulated, simulated_flight
from uav_envs.maps import load_floor_plan


def _ray_to_segments(origin: np.ndarray, direction: np.ndarray, segments: np.ndarray) -> float:
    """Distance along a 2-D ray to the nearest of the segments ``(m, 2, 2)``, ``inf`` for none."""
    a, b = segments[:, 0], segments[:, 1]
    e = b - a
    den = direction[0] * e[:, 1] - direction[1] * e[:, 0]
    w = a - origin
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den
        u = (w[:, 0] * direction[1] - w[:, 1] * direction[0]) / den
    ok = (np.abs(den) > 1e-12) & (t > 0.0) & (u >= 0.0) & (u <= 1.0)
    return float(t[ok].min()) if ok.any() else float("inf")


def test_simulated_scans_match_the_plan_walls_and_the_route() -> None:
    log = simulated_flight(scans=40, seed=1)
    assert log.ranges.shape == (40, 1081) and log.angles.shape == (1081,)
    assert log.reference is not None and log.odometry is not None
    # 6 cm a scan along the route from its first waypoint, facing along it.
    np.testing.assert_allclose(np.linalg.norm(np.diff(log.reference[:, :2], axis=0), axis=1), 0.06, atol=1e-9)
    np.testing.assert_allclose(log.reference[0], [1.5, 1.2, 0.0], atol=1e-9)
    # Ranges against an independent 2-D ray cast on the plan's wall lines at the scan height
    # (cylinders are not wall lines, hence the medians): within the UTM-30LX's 3 cm noise.
    walls = load_floor_plan("lab_room").wall_lines(height=1.0, visible_only=False)
    errors = []
    for k in (0, 20, 39):
        x, y, th = log.reference[k]
        for j in range(0, 1081, 20):
            a = th + log.angles[j]
            r = _ray_to_segments(np.array([x, y]), np.array([np.cos(a), np.sin(a)]), walls)
            if np.isfinite(r) and log.ranges[k, j] < log.max_range:
                errors.append(log.ranges[k, j] - r)
    e = np.abs(np.array(errors))
    assert len(e) > 100
    assert np.median(e) < 0.03 and np.mean(e < 0.1) > 0.8


def test_fastslam_simulated_figures() -> None:
    figures = fastslam_simulated(particles=5, scans=25)
    tag = "fastslam_5p_lab1081"
    expected = {f"{tag}_{k}" for k in ("ms", "mean_ms", "scans_per_s", "over_features", "ate_m")}
    assert set(figures) == expected | {"features_lab1081_ms", "odometry_lab1081_ate_m"}
    assert all(v > 0.0 and np.isfinite(v) for v in figures.values())
    # Scans a second from the means of the update and the extraction.
    assert figures[f"{tag}_scans_per_s"] < 1e3 / figures[f"{tag}_mean_ms"]
    # It tracked: the odometry's 1 cm a scan of noise does not become metres.
    assert figures[f"{tag}_ate_m"] < 0.2
