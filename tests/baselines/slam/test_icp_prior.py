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


def test_the_slam_command_records_its_prior_settings_and_the_flags_turn_them_off(tmp_path: Path) -> None:
    # A short FLASER log of the room, its poses read as odometry (no reference: nothing scored).
    import json

    from baselines.datasets import beam_angles
    from baselines.odometry.__main__ import main as odometry_main
    from baselines.slam.__main__ import main

    angles = beam_angles(180)
    lines = []
    for k in range(8):
        pose = (-1.5 + 0.15 * k, -1.0, 0.3 + 0.03 * k)
        body = " ".join(f"{r:.4f}" for r in np.hypot(*cast(ROOM, pose, angles=angles, max_range=80.0).T))
        p = " ".join(f"{v:.6f}" for v in pose)
        lines.append(f"FLASER 180 {body} {p} {p} {0.2 * k:.3f} host {0.2 * k:.3f}\n")
    log = tmp_path / "room.log"
    log.write_text("".join(lines))
    out = tmp_path / "out.json"
    argv = ["--log", str(log), "--poses", "odometry", "--particles", "5", "--json", str(out), "--quiet"]
    assert main(argv) == 0
    assert json.loads(out.read_text())["icp_prior"] == {
        "sparse_normals": True, "guess_gate": True, "far_search": True
    }  # fmt: skip
    assert main([*argv, "--fixed-normals", "--no-guess-gate", "--no-far-search"]) == 0
    assert json.loads(out.read_text())["icp_prior"] == {
        "sparse_normals": False, "guess_gate": False, "far_search": False
    }  # fmt: skip
    assert main([*argv[:4], "--json", str(out), "--quiet", "--prior", "odometry"]) == 0
    assert "icp_prior" not in json.loads(out.read_text())  # no ICP prior to describe
    odo = ["--log", str(log), "--poses", "odometry", "--json", str(out), "--quiet"]
    assert odometry_main(odo) == 0 and json.loads(out.read_text())["far_search"] is True
    assert (
        odometry_main([*odo, "--no-far-search"]) == 0 and json.loads(out.read_text())["far_search"] is False
    )
