"""The SLAM command's ICP prior: the odometry command's settings, and the earlier prior behind flags."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import LaserLog, read_log
from baselines.odometry.__main__ import HEADING_SEARCH
from baselines.odometry.icp import IcpConfig
from baselines.odometry.laser_run import MotionLimits, run_icp
from baselines.slam.__main__ import IcpPriorSettings, icp_prior
from tests.baselines.odometry.laser_scenes import ROOM, cast, step

INTEL = Path(__file__).resolve().parents[3] / ".." / "shared" / "datasets" / "intel" / "intel_gfs.json"


def _room_log(odometry_error: float) -> LaserLog:
    """Scans of the room along a curve with 2 deg beams, odometry off by ``odometry_error`` m a step."""
    angles = np.radians(-90.0 + 2.0 * np.arange(91))
    poses = [(-1.5, -1.0, 0.3)]
    for k in range(9):
        poses.append(step(poses[-1], (0.15, 0.0, 0.05 if k % 2 else -0.03)))
    ranges = np.array([np.hypot(*cast(ROOM, p, angles=angles, max_range=80.0).T) for p in poses])
    truth = np.array(poses)
    odometry = truth + odometry_error * np.arange(len(truth))[:, None] * np.array([1.0, -0.5, 0.0])
    return LaserLog("room", np.arange(len(truth), dtype=float), ranges, angles, 80.0, odometry, truth)


@pytest.mark.parametrize("odometry", [True, False])
def test_the_flags_off_give_the_earlier_prior_registration_for_registration(odometry: bool) -> None:
    # The SLAM command's prior before it took the odometry command's settings: plain Icp, the
    # heading search, no guess gate, the motion bound.
    log = _room_log(0.02)
    if not odometry:
        log = LaserLog(log.name, log.timestamps, log.ranges, log.angles, log.max_range, None, log.reference)
    earlier = icp_prior(log, IcpPriorSettings(sparse_normals=False, guess_gate=False, far_search=False))
    want = run_icp(
        log, IcpConfig(heading_search=HEADING_SEARCH), use_odometry=odometry, limits=MotionLimits()
    )
    np.testing.assert_array_equal(earlier, want.poses)
    # Both follow the room's curve (exact ranges); the default too, from the same odometry.
    np.testing.assert_allclose(icp_prior(log)[:, :2], log.reference[:, :2], atol=0.02)
    np.testing.assert_allclose(earlier[:, :2], log.reference[:, :2], atol=0.02)


@pytest.mark.slow  # about 4 s: reading Intel, three ICP runs over 150 scans, importing evo
@pytest.mark.skipif(not INTEL.is_file(), reason=f"Intel log not found at {INTEL.resolve()}")
def test_on_intel_with_4_degree_beams_the_prior_errs_a_third_of_the_earlier_one() -> None:
    """The first 150 Intel scans with every 4th beam, scored by evo against GMapping.

    Measured: RPE over 1 m 0.192 m for the earlier prior, 0.147 m with the sparse normals alone,
    0.052 m with the odometry command's settings (sparse normals and the odometry guess gate).
    """
    from baselines.odometry.scoring import score
    from bench.laser_sensor_sweep import subsample_beams

    log = subsample_beams(read_log(INTEL).head(150), 4)
    assert log.reference is not None and log.beams == 45
    rpe = {
        name: score(log.timestamps, icp_prior(log, settings), log.reference).rpe_short_mean
        for name, settings in (
            ("earlier", IcpPriorSettings(False, False, False)),
            ("normals", IcpPriorSettings(True, False, False)),
            ("default", IcpPriorSettings()),
        )
    }
    assert rpe["default"] < 0.07 < 0.12 < rpe["normals"] < rpe["earlier"]
    assert rpe["default"] < rpe["earlier"] / 3
