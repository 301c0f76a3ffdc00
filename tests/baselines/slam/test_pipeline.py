"""FastSLAM end to end: simulated 180-beam scans -> baselines.features -> filter; the CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from baselines.slam.__main__ import main
from baselines.slam.fastslam import FastSlamConfig
from baselines.slam.geometry import relative
from baselines.slam.pipeline import relative_translation_errors, run_fastslam
from tests.baselines.slam.simulation import simulate_scans

INTEL = Path(__file__).resolve().parents[4] / "shared" / "datasets" / "intel" / "intel_gfs.json"


def _local(poses: np.ndarray) -> np.ndarray:
    return relative(poses[0], poses)


@pytest.mark.slow
@pytest.mark.parametrize("motion", ["features", "fused"])
def test_fastslam_on_simulated_scans_beats_dead_reckoning(motion: str) -> None:
    log = simulate_scans(np.random.default_rng(0), 100, (0.01, 0.01, np.deg2rad(1.0)), 0.01)
    assert log.odometry is not None and log.reference is not None
    # Exact walls: no model error beyond a small inflation of the extractor's covariances.
    cfg = FastSlamConfig(
        particles=30,
        motion=motion,  # type: ignore[arg-type]
        line_sigma=(np.deg2rad(0.5), 0.01),
        corner_sigma=0.02,
        odometry_std=(0.02, np.deg2rad(1.5)),
    )
    run = run_fastslam(log, cfg)  # type: ignore[arg-type]
    est = run.trajectory[:, 1:]
    ref = _local(log.reference)
    err = np.linalg.norm(est[:, :2] - ref[:, :2], axis=1)
    dr = np.linalg.norm(_local(log.odometry)[:, :2] - ref[:, :2], axis=1)
    assert err[-1] < dr[-1] / 3.0, (err[-1], dr[-1])
    assert err.mean() < dr.mean() / 2.0
    assert run.slam.last_motion_source in ("corners", "lines", "fused")


def test_relative_translation_errors_of_a_shifted_copy_are_zero_and_of_a_scaled_one_exact() -> None:
    ref = np.column_stack([np.arange(5.0), np.zeros(5), np.zeros(5)])
    moved = ref + np.array([3.0, -2.0, 0.0])
    np.testing.assert_allclose(relative_translation_errors(moved, ref), 0.0, atol=1e-12)
    np.testing.assert_allclose(relative_translation_errors(ref * np.array([1.1, 1.0, 1.0]), ref), 0.1)


def test_cli_rejects_a_missing_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--log", str(tmp_path / "none.json"), "--quiet"]) == 2
    assert "cannot read the log" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.skipif(not INTEL.exists(), reason="the Intel log is not in ../shared/datasets")
def test_cli_on_the_intel_log_writes_a_tum_trajectory_and_a_map(tmp_path: Path) -> None:
    from baselines.datasets import read_tum_planar

    out, png = tmp_path / "t.txt", tmp_path / "map.png"
    args = ["--log", str(INTEL), "--max-scans", "15", "--particles", "10"]
    code = main([*args, "--trajectory", str(out), "--plot", str(png), "--quiet"])
    assert code == 0
    t, poses = read_tum_planar(out)
    assert poses.shape == (15, 3) and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(poses[0], 0.0, atol=1e-12)
    assert png.stat().st_size > 10_000
