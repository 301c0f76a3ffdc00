"""ICP odometry on logs: the command on a synthetic CARMEN log, and the first Intel scans against
GMapping's poses (real data from ``../shared/datasets``, skipped when absent)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import beam_angles, read_log, read_tum_planar
from baselines.odometry.__main__ import main
from baselines.odometry.icp import IcpConfig, relative
from baselines.odometry.laser_run import run_icp
from baselines.odometry.scoring import score
from tests.baselines.odometry.laser_scenes import ROOM, cast, step

INTEL = Path(__file__).resolve().parents[3] / ".." / "shared" / "datasets" / "intel" / "intel_gfs.json"


def _synthetic_log(path: Path, n: int = 12) -> np.ndarray:
    """A CARMEN log of a sensor driving a curve in the synthetic room; returns the true poses."""
    beams = 180
    angles = beam_angles(beams)  # the reader's convention: 1 deg apart from -90 deg
    pose = (-1.5, -1.0, 0.3)
    poses, lines = [], []
    for i in range(n):
        xs, ys, th = pose
        pts = cast(ROOM, pose, angles=angles)  # the room is closed: every beam returns
        ranges = np.hypot(pts[:, 0], pts[:, 1])
        assert len(ranges) == beams
        body = " ".join(f"{r:.4f}" for r in ranges)
        p = f"{xs:.6f} {ys:.6f} {th:.6f}"
        lines.append(f"FLASER {beams} {body} {p} {p} {0.2 * i:.3f} host {0.2 * i:.3f}\n")
        poses.append(pose)
        pose = step(pose, (0.12, 0.0, 0.04))
    path.write_text("".join(lines))
    return np.array(poses)


@pytest.mark.slow  # about 5 s, most of it importing evo and matplotlib
def test_the_command_writes_a_trajectory_plot_and_scores(tmp_path: Path) -> None:
    log_path = tmp_path / "room.log"  # told a corrected log: its FLASER poses are the reference
    truth = _synthetic_log(log_path)
    out = tmp_path / "out"
    rc = main(
        [
            "--log", str(log_path), "--plot", str(out / "p.png"), "--trajectory", str(out / "t.txt"),
            "--json", str(out / "s.json"), "--poses", "reference", "--quiet",
        ]
    )  # fmt: skip
    assert rc == 0
    assert (out / "p.png").stat().st_size > 1000
    _, poses = read_tum_planar(out / "t.txt")
    # Exact ranges in a closed room: the path is tracked to millimetres.
    np.testing.assert_allclose(poses[:, :2], truth[:, :2], atol=3e-3)
    summary = json.loads((out / "s.json").read_text())
    assert summary["scans"] == len(truth) and summary["ape_max"] < 3e-3
    assert (summary["pose_role"], summary["pose_role_source"]) == ("reference", "given")


def test_the_command_rejects_bad_input_with_status_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["--log", str(tmp_path / "missing.log")]) == 2
    junk = tmp_path / "junk.json"
    junk.write_text("{ not json")
    assert main(["--log", str(junk)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("error: cannot read the log") for line in err)
    with pytest.raises(SystemExit) as exit_info:
        main(["--log", str(junk), "--local-map", "0"])
    assert exit_info.value.code == 2
    assert "--local-map must be at least 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["--log", str(junk), "--motion-limits", "1", "0"])
    assert exit_info.value.code == 2
    assert "--motion-limits must both be > 0" in capsys.readouterr().err


@pytest.mark.skipif(not INTEL.is_file(), reason=f"Intel log not found at {INTEL.resolve()}")
def test_icp_on_the_first_100_intel_scans_beats_odometry_and_gmapping_error() -> None:
    """Short-span error against GMapping's poses: under half GMapping's own 0.070 m on the Intel
    relations of Kümmerle et al. 2009, and at most half that of the raw odometry ICP starts from."""
    log = read_log(INTEL).head(100)
    assert log.odometry is not None and log.reference is not None
    run = run_icp(log)
    icp = score(log.timestamps, run.poses, log.reference)
    odo = score(log.timestamps, log.odometry, log.reference)
    assert icp.rpe_short_relations > 50
    assert icp.rpe_short_mean < 0.5 * 0.070
    assert icp.rpe_short_mean < 0.5 * odo.rpe_short_mean


@pytest.mark.slow  # about 3 s of ICP on an idle core
@pytest.mark.skipif(not INTEL.is_file(), reason=f"Intel log not found at {INTEL.resolve()}")
def test_a_local_map_halves_the_drift_over_50_scans_on_intel() -> None:
    """Matching the last 10 key scans (0.1 m / 0.05 rad apart) instead of the last scan, first 450 scans.

    The error of the 50-scan relative motions against GMapping's poses, from every 10th scan:
    0.45 m scan to scan, 0.19 m with the local map (the full log: drift 0.0145 and 0.0094 m/m).
    """
    log = read_log(INTEL).head(450)
    assert log.reference is not None
    errors = {}
    for scans in (1, 10):
        key = (0.1, 0.05) if scans > 1 else (0.0, 0.0)
        cfg = IcpConfig(
            guess_gate=(0.25, 0.2), local_map_scans=scans, keyframe_distance=key[0], keyframe_angle=key[1]
        )
        poses = run_icp(log, cfg).poses
        ref = log.reference
        rel = [
            np.hypot(*(relative(poses[i], poses[i + 50])[:2] - relative(ref[i], ref[i + 50])[:2]))
            for i in range(0, len(log) - 50, 10)
        ]
        errors[scans] = float(np.mean(rel))
    assert errors[10] < 0.6 * errors[1]
