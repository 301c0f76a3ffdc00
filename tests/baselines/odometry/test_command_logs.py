"""``python -m baselines.odometry`` on a hand-written ROBOTLASER1 log with a separate reference file."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import write_tum
from baselines.odometry.__main__ import main
from baselines.slam.__main__ import main as slam_main
from tests.baselines.odometry.laser_scenes import ROOM, cast


def _robotlaser(ranges: np.ndarray, pose: tuple[float, float, float], t: float) -> str:
    config = f"0 {-math.pi / 2:.9f} {math.pi:.9f} {math.radians(1.0):.9f} 30.0 0.01 0"
    body = f"{len(ranges)} " + " ".join(f"{r:.4f}" for r in ranges) + " 0"
    poses = " ".join(f"{v:.6f}" for v in (*pose, *pose))
    return f"ROBOTLASER1 {config} {body} {poses} 0.2 0.0 0.5 0.2 0.0 {t:.3f} host {t:.3f}\n"


def test_the_command_reads_a_robotlaser_log_and_scores_against_a_reference_file(tmp_path: Path) -> None:
    angles = np.radians(-90.0 + np.arange(181))
    truth = np.array([(-2.0 + 0.1 * k, 0.3, 0.01 * k) for k in range(12)])
    lines = ["# a raw log: the laser poses are odometry, drifting 2 cm a scan sideways\n"]
    for k, pose in enumerate(truth):
        pts = cast(ROOM, tuple(pose), angles=angles, max_range=30.0)
        drift = (pose[0], pose[1] + 0.02 * k, pose[2])
        # The last two scans 1.5 and 2 s after the reference's last pose: beyond the 0.5 s gap.
        lines.append(_robotlaser(np.hypot(pts[:, 0], pts[:, 1]), drift, 0.5 * k + (1.0 if k >= 10 else 0.0)))
    lines.append("ROBOTLASER1 0 -1.57 3.14\n")  # cut off: skipped with --skip-malformed, and counted
    log = tmp_path / "room.clf"
    log.write_text("".join(lines))
    # The reference covers the first 10 scans only.
    write_tum(tmp_path / "truth.txt", 0.5 * np.arange(10), truth[:10])
    out = tmp_path / "out.json"
    argv = ["--log", str(log), "--reference", str(tmp_path / "truth.txt"), "--json", str(out), "--quiet"]
    assert main([*argv, "--skip-malformed"]) == 0
    report = json.loads(out.read_text())
    assert report["scans"] == 12 and report["odometry_prior"] is True
    assert report["skipped_lines"] == {"comment": 1, "malformed ROBOTLASER1": 1}
    # Tied poses, no NEFF or TRUEPOS lines: the name decides (a raw log), and the report says so.
    assert report["pose_role"] == "odometry" and report["pose_role_source"].startswith("file name 'room.clf'")
    assert report["poses"] == 10  # the scans the reference covers
    assert math.isnan(report["rpe_short_mean"])  # 0.9 m of travel: no 1 m relation, and no crash
    assert report["ape_max"] < 0.02  # ICP corrects the odometry's 2 cm a scan
    assert main(argv) == 2  # strict: the malformed line is an error
    # Read as a corrected log, the drifting laser poses are the reference and there is no prior.
    assert main([*argv[:2], "--poses", "reference", "--skip-malformed", "--json", str(out), "--quiet"]) == 0
    report = json.loads(out.read_text())
    assert report["odometry_prior"] is False and report["poses"] == 12


def test_an_unknown_laser_exits_2_naming_the_choices(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "run.log"
    log.write_text("FLASER 2 1.0 2.0 0 0 0 0 0 0 1.0 host 1.0\n")
    for command in (main, slam_main):
        with pytest.raises(SystemExit) as exit_info:
            command(["--log", str(log), "--laser", "FOO", "--quiet"])
        assert exit_info.value.code == 2
        error = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
        assert len(error) == 1 and "invalid choice: 'FOO'" in error[0]
        assert all(name in error[0] for name in ("'auto'", "'ROBOTLASER1'", "'FLASER'", "'RAWLASER1'"))


def test_a_reference_covering_fewer_than_two_scans_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "run.log"
    log.write_text("".join(f"FLASER 2 1.0 2.0 {0.1 * k} 0 0 {0.1 * k} 0 0 {k}.0 host 0\n" for k in range(5)))
    one = tmp_path / "one.txt"
    write_tum(one, np.array([2.0]), np.zeros((1, 3)))  # covers the scan at 2 s only
    late = tmp_path / "late.txt"
    write_tum(late, np.array([3.0, 4.0]), np.zeros((2, 3)))  # the scans at 3 and 4 s
    for command in (main, slam_main):
        for argv, why in (
            (["--reference", str(one)], "covers 1 scan (within 0.5 s); scoring needs at least 2"),
            (["--reference", str(late), "--max-scans", "3"], "covers 0 of the first 3 scans of run.log"),
        ):
            assert command(["--log", str(log), *argv, "--quiet"]) == 2
            out = capsys.readouterr()
            assert out.out == "" and len(out.err.splitlines()) == 1
            assert out.err.startswith("error: ") and why in out.err
