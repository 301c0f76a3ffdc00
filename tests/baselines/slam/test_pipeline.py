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


@pytest.mark.skipif(not INTEL.exists(), reason="the Intel log is not in ../shared/datasets")
@pytest.mark.parametrize("method", ["kf", "ekf", "ukf"])
def test_cli_runs_each_point_filter_on_intel_scans(
    method: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """KF/EKF/UKF SLAM on 20 Intel scans with the raw odometry as the prior: TUM, JSON, scores."""
    import json

    from baselines.datasets import read_log, read_tum_planar

    out, js = tmp_path / "t.txt", tmp_path / "r.json"
    args = ["--log", str(INTEL), "--max-scans", "20", "--method", method, "--prior", "odometry"]
    assert main([*args, "--trajectory", str(out), "--json", str(js), "--quiet"]) == 0
    t, poses = read_tum_planar(out)
    assert poses.shape == (20, 3) and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(poses[0], 0.0, atol=1e-12)
    report = json.loads(js.read_text())
    assert report["method"] == method and report["scans"] == 20
    assert set(report[method]) == set(report["odometry"])
    # Without a corner the filter's mean is the dead-reckoned odometry; it moved with it.
    odo = read_log(INTEL).head(20).odometry
    assert odo is not None
    travelled = np.linalg.norm(odo[-1, :2] - odo[0, :2])
    assert abs(np.linalg.norm(poses[-1, :2]) - travelled) < 0.5 * travelled
    assert report["map_corners"] <= report["corners_observed"]


def test_cli_rejects_an_unknown_method_and_a_point_filter_without_prior(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "none.json"
    with pytest.raises(SystemExit) as exc:
        main(["--log", str(log), "--method", "graphslam"])
    assert exc.value.code == 2
    assert "invalid choice: 'graphslam'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["--log", str(log), "--method", "ekf", "--prior", "none"])
    assert exc.value.code == 2
    assert "--method ekf needs a motion prior" in capsys.readouterr().err


@pytest.mark.parametrize("method", ["kf", "ekf", "ukf"])
def test_point_slam_without_corners_dead_reckons_exactly(method: str) -> None:
    """No landmark seen: each filter's mean is the composition of the increments (8.15)-(8.17).

    (With a heading noise of 1e-6 rad a step: the UKF's mean of ``p + R(theta) u`` is the
    composition only as far as the heading is certain, E[cos theta] = cos(mu) exp(-sigma^2 / 2).)
    """
    from baselines.slam.ekf import SlamNoise
    from baselines.slam.geometry import compose
    from baselines.slam.pipeline import run_point_slam

    rng = np.random.default_rng(2)
    inc = np.column_stack([rng.uniform(0.0, 0.3, 9), rng.uniform(-0.05, 0.05, 9), rng.uniform(-0.2, 0.2, 9)])
    truth = [np.zeros(3)]
    for u in inc:
        truth.append(compose(truth[-1], u))
    poses = np.array(truth)
    empty = [(np.zeros((0, 2)), np.zeros((0, 2, 2)))] * 10
    noise = SlamNoise(odometry_std=(0.02, 0.02, 1e-6))
    run = run_point_slam(method, np.arange(10.0), empty, inc, noise, headings=poses[:, 2])  # type: ignore[arg-type]
    np.testing.assert_allclose(run.trajectory[:, 0], np.arange(10.0))
    np.testing.assert_allclose(run.trajectory[:, 1:3], poses[:, :2], atol=1e-9)
    np.testing.assert_allclose(np.unwrap(run.trajectory[:, 3]), poses[:, 2], atol=1e-9)
    assert run.landmarks.shape == (0, 2) and run.observations == 0
    # A zero time budget stops after the first scan.
    short = run_point_slam(method, np.arange(10.0), empty, inc, noise, headings=poses[:, 2], max_seconds=0.0)  # type: ignore[arg-type]
    np.testing.assert_array_equal(short.trajectory, run.trajectory[:1])


def test_point_slam_rejects_bad_input() -> None:
    from baselines.slam.ekf import SlamNoise
    from baselines.slam.pipeline import run_point_slam

    frames = [(np.zeros((0, 2)), np.zeros((0, 2, 2)))] * 3
    with pytest.raises(ValueError, match="method must be one of"):
        run_point_slam("pf", np.arange(3.0), frames, np.zeros((2, 3)), SlamNoise())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"\(2, 3\) increments"):
        run_point_slam("ekf", np.arange(3.0), frames, np.zeros((3, 3)), SlamNoise())
    with pytest.raises(ValueError, match="needs one heading per scan"):
        run_point_slam("kf", np.arange(3.0), frames, np.zeros((2, 3)), SlamNoise())
