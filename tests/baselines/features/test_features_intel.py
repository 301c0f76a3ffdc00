"""Lines and corners on real scans: the Intel Research Lab log (SICK LMS, 180 beams of 1 deg).

The scans are read from ``../shared/datasets/intel/intel_gfs.json`` (relative to the project
root; see its README): beam ``k`` at ``-90 + k`` degrees (counter-clockwise, ``y`` left: the
features come out in that frame), ranges of 80 m or more are no return. There is no ground
truth per scan, so the checks are sanity bounds: enough lines that cover most returns, and
residuals of the size the range noise explains.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from baselines.features import LineExtractionConfig, extract_features, range_sigma

LOG = Path(__file__).resolve().parents[3] / ".." / "shared" / "datasets" / "intel" / "intel_gfs.json"
ANGLES = np.radians(np.arange(-90.0, 90.0, 1.0))
#: The SICK's range noise: about 1 % and its 1 cm resolution.
ACCURACY, RESOLUTION = 0.01, 0.01


@pytest.fixture(scope="module")
def scans() -> list[np.ndarray]:
    if not LOG.is_file():
        pytest.skip(f"the Intel log is not at {LOG} (the shared datasets are not mounted)")
    data = json.loads(LOG.read_text())["map"]
    keys = sorted(data, key=float)
    return [np.asarray(data[k]["range"], dtype=np.float64) for k in keys[::91]]


def test_intel_scans_give_sane_lines_and_corners(scans: list[np.ndarray]) -> None:
    cfg = LineExtractionConfig(max_range=80.0)
    n_corners, coverage, z2 = 0, [], []
    for ranges in scans:
        assert ranges.shape == (180,)
        valid = (ranges > 0) & (ranges < 80.0)
        sigma = range_sigma(ranges, ACCURACY, RESOLUTION)
        lines, corners = extract_features(ranges, ANGLES, sigma, cfg)
        assert 2 <= len(lines) <= 20
        coverage.append(sum(line.n_points for line in lines) / valid.sum())
        assert coverage[-1] > 0.25, f"lines explain only {coverage[-1]:.0%} of the returns"
        pts = np.column_stack([ranges * np.cos(ANGLES), ranges * np.sin(ANGLES)])
        for line in lines:
            z = line.distances(pts[line.indices]) / sigma[line.indices]
            z2.append(float(np.mean(z**2)))
            # The split threshold lets single returns stray up to 5 sigma; the RMS stays below 3.
            assert z2[-1] < 9.0, "residuals far beyond the range noise"
            assert line.length >= cfg.min_length and line.n_points >= cfg.min_points
            assert np.all(np.linalg.eigvalsh(line.covariance) > 0)
        for c in corners:
            assert np.all(np.isfinite(c.position)) and 0 < c.angle < np.pi
        n_corners += len(corners)
    assert n_corners >= 3
    assert np.mean(coverage) > 0.6  # a cluttered office: most returns, not all, are on walls
    assert np.median(z2) < 1.5  # a typical line's residuals are the range noise
