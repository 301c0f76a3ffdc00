"""Run FastSLAM over a real laser log and score it against the log's reference poses.

``python -m baselines.slam --log PATH [--method fastslam] [--particles 100] [--plot map.png]
[--trajectory out.txt] [--max-scans N] [--motion features|odometry] [--json out.json]`` reads the
log (:func:`baselines.datasets.read_log`), runs :func:`baselines.slam.pipeline.run_fastslam`,
writes the best particle's trajectory as a TUM file, renders the occupancy grid of the scans at
the estimated poses with the feature map and the reference, and prints the ``evo`` scores
(:func:`baselines.odometry.scoring.score`, the same as the odometry command's) of the estimate and
of its motion prior: the log's raw odometry, or on a log without odometry (ACES) ICP laser
odometry (:func:`baselines.odometry.laser_run.run_icp`) in its place. A missing or unreadable log
exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

if TYPE_CHECKING:
    from baselines.datasets import LaserLog
    from baselines.slam.pipeline import SlamRun

#: Proposal noise (alpha_1..alpha_4 of (8.34)-(8.36)) per motion source on the public logs, whose
#: scans are about 0.7 m and 0.2 rad apart: with the odometry alone the proposal must cover its
#: error (measured on Intel against GMapping: about 0.04 m and 0.05 rad a scan), fused with the
#: features about 0.03 m and 0.015 rad.
PROPOSAL: dict[str, tuple[float, float, float, float]] = {
    "features": (0.1, float(np.deg2rad(0.5)), 0.1, 0.01),
    "odometry": (0.0, 0.05, 0.0, 0.04),
    "fused": (0.0, 0.015, 0.0, 0.035),
}


def run_on_log(
    log: LaserLog,
    particles: int = 100,
    motion: Literal["features", "odometry", "fused"] = "fused",
    seed: int | None = 0,
    use_odometry: bool = True,
    icp_prior: bool = True,
    progress: Callable[[int, int], object] | None = None,
) -> tuple[SlamRun, LaserLog, str]:
    """FastSLAM over a log with the command line's settings (:data:`PROPOSAL`).

    Args:
        log: The log.
        particles: Number of particles.
        motion: ``"features"``, ``"odometry"`` or ``"fused"`` (the proposal mean).
        seed: Seed of the particle filter.
        use_odometry: Use the log's odometry (or, with ``icp_prior``, ICP in its place).
        icp_prior: On a log without odometry, run ICP laser odometry first and use it as the
            odometry (:func:`baselines.odometry.laser_run.run_icp`).
        progress: Called as ``progress(done, total)`` after each scan.

    Returns:
        ``(run, log, prior)``: the run, the log it ran on (with the ICP poses as its odometry
        where that prior was used) and the prior's name (``"odometry"``, ``"icp"`` or ``"none"``).
    """
    import dataclasses

    from baselines.slam.fastslam import FastSlamConfig
    from baselines.slam.pipeline import run_fastslam

    if motion not in PROPOSAL:
        raise ValueError(f"motion must be one of {sorted(PROPOSAL)}, got {motion!r}")
    config = FastSlamConfig(particles=particles, motion=motion, alpha=PROPOSAL[motion], seed=seed)
    prior = "odometry" if (log.odometry is not None and use_odometry) else "none"
    if log.odometry is None and use_odometry and icp_prior:
        # A laser-only log: ICP scan matching (chapter 6.2) stands in for the wheel odometry.
        from baselines.odometry.__main__ import HEADING_SEARCH
        from baselines.odometry.icp import IcpConfig
        from baselines.odometry.laser_run import run_icp

        icp = run_icp(log, IcpConfig(heading_search=HEADING_SEARCH), use_odometry=False)
        log = dataclasses.replace(log, odometry=icp.poses)
        prior = "icp"
    return run_fastslam(log, config, use_odometry, progress=progress), log, prior


def run_report(run: SlamRun, log: LaserLog, prior: str, particles: int, motion: str) -> dict[str, object]:
    """The command line's JSON report of a run: counts, timing and the ``evo`` scores.

    Args:
        run: The run (:func:`run_on_log`).
        log: The log it ran on.
        prior: The prior's name.
        particles: Number of particles.
        motion: The proposal mean's source.

    Returns:
        A flat-ish dictionary (scores under ``"fastslam"`` and the prior's name).
    """
    times, poses = run.trajectory[:, 0], run.trajectory[:, 1:]
    report: dict[str, object] = {
        "log": log.name,
        "scans": len(log),
        "particles": particles,
        "motion": motion,
        "prior": prior,
        "slam_ms_per_scan": 1e3 * run.seconds_per_scan,
        "features_ms_per_scan": 1e3 * run.feature_seconds_per_scan,
        "resamples": run.slam.resamples,
        "features_merged": run.slam.merged,
        "features_pruned": run.slam.pruned,
    }
    fmap = run.slam.feature_map()
    report["map_lines"], report["map_corners"] = len(fmap["lines"][0]), len(fmap["corners"][0])
    if log.reference is not None:
        from baselines.odometry.scoring import score

        report["fastslam"] = score(times, poses, log.reference).as_dict()
        if log.odometry is not None:
            report[prior] = score(times, log.odometry, log.reference).as_dict()
    return report


def reference_in_estimate_frame(estimate: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The reference poses moved by the rigid motion that best fits their positions to the estimate's.

    (Least squares over all positions, :func:`baselines.slam.fastslam.corner_motion`; for a
    figure, where an alignment at the first pose alone turns a small initial heading difference
    into metres at the far end.)

    Args:
        estimate: ``(T, 3)`` estimated poses.
        reference: ``(T, 3)`` reference poses in their own frame.

    Returns:
        ``(T, 3)`` reference poses in the estimate's frame.
    """
    from baselines.slam.fastslam import corner_motion
    from baselines.slam.geometry import compose

    fit = corner_motion(estimate[:, :2], reference[:, :2])
    return np.asarray(compose(fit, reference), dtype=float)


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, run, write the outputs; return the exit status."""
    from baselines.datasets import LogFormatError, read_log, write_tum

    parser = argparse.ArgumentParser(prog="python -m baselines.slam", description=__doc__.splitlines()[0])
    parser.add_argument("--log", type=Path, required=True, help="laser log (CARMEN .log/.gz or Intel .json)")
    parser.add_argument("--method", choices=("fastslam",), default="fastslam", help="SLAM method")
    parser.add_argument("--particles", type=int, default=100, help="number of particles (default 100)")
    parser.add_argument(
        "--motion",
        choices=("features", "odometry", "fused"),
        default="fused",
        help="proposal mean: the feature-based motion (thesis), the odometry, or both fused",
    )
    parser.add_argument("--plot", type=Path, help="write a PNG of the map and trajectories")
    parser.add_argument("--trajectory", type=Path, help="write the trajectory as a TUM file")
    parser.add_argument("--json", type=Path, help="write the scores and timing as JSON")
    parser.add_argument("--max-scans", type=int, help="use only the first N scans")
    parser.add_argument("--no-odometry", action="store_true", help="ignore the log's odometry")
    parser.add_argument(
        "--no-icp-prior",
        action="store_true",
        help="on a log without odometry, do not use ICP laser odometry as the motion prior",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the particle filter")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.particles < 1:
        parser.error(f"--particles must be at least 1, got {args.particles}")
    if args.max_scans is not None and args.max_scans < 2:
        parser.error(f"--max-scans must be at least 2, got {args.max_scans}")
    try:
        log = read_log(args.log)
    except (FileNotFoundError, IsADirectoryError, LogFormatError, OSError) as exc:
        print(f"error: cannot read the log: {exc}", file=sys.stderr)
        return 2
    if args.max_scans is not None:
        log = log.head(args.max_scans)

    from tqdm import tqdm

    with tqdm(total=len(log), desc=log.name, unit="scan", disable=args.quiet) as bar:
        run, log, prior = run_on_log(
            log,
            particles=args.particles,
            motion=args.motion,
            seed=args.seed,
            use_odometry=not args.no_odometry,
            icp_prior=not args.no_icp_prior,
            progress=lambda done, total: bar.update(1),
        )
    report = run_report(run, log, prior, args.particles, args.motion)
    times, poses = run.trajectory[:, 0], run.trajectory[:, 1:]
    fmap = run.slam.feature_map()
    reference_local = None if log.reference is None else reference_in_estimate_frame(poses, log.reference)
    if args.trajectory is not None:
        write_tum(args.trajectory, times, poses)
    if args.plot is not None:
        from baselines.slam.occupancy import render_occupancy
        from baselines.slam.plotting import plot_slam

        grid = render_occupancy(poses, log.ranges, log.angles, log.max_range, resolution=0.05)
        plot_slam(
            args.plot,
            grid,
            poses,
            reference_local,
            fmap["lines"][0],
            fmap["corners"][0],
            title=f"{log.name}: FastSLAM, {args.particles} particles, motion from {args.motion}",
            reference_label="reference (rigid fit)",
        )
    text = json.dumps(report, indent=2, default=float)
    print(text)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
