"""Run a SLAM method over a real laser log and score it against the log's reference poses.

``python -m baselines.slam --log PATH [--method fastslam|kf|ekf|ukf] [--particles 100] [--plot
map.png] [--trajectory out.txt] [--max-scans N] [--prior icp|odometry|none] [--motion ...]
[--fixed-normals] [--no-guess-gate] [--no-far-search] [--json out.json]`` reads the log
(:func:`baselines.datasets.read_log`), runs :func:`baselines.slam.pipeline.run_fastslam`
(``fastslam``, the default) or :func:`baselines.slam.pipeline.run_point_slam` (``kf``, ``ekf``,
``ukf``: section 8.2's filters with the scans' corners as point landmarks, driven by the same motion
prior as FastSLAM's proposal, the KF taking the prior's heading as exact; they need a prior, ``icp``
or ``odometry``), writes the estimated trajectory (FastSLAM's best particle) as a TUM file, renders
the occupancy grid of the scans at the estimated poses with the feature map and the reference, and
prints the ``evo`` scores (:func:`baselines.odometry.scoring.score`, the same as the odometry
command's) of the estimate and of its motion priors. The default prior is ICP laser odometry
(:func:`icp_prior`: :func:`baselines.odometry.laser_run.run_icp` with the odometry command's
settings and the heading search, the log's odometry as its guesses where there is any; the three
flags turn off its sparse normals, guess gate and far starts) as the proposal mean: the "improved
proposal" of scan-matching particle filters, which on Intel halves the error of the raw-odometry
proposal. A missing or unreadable log, an unknown method, a point filter without a prior or an
output file that cannot be written (checked before the log is read: its folder, and a figure
ending for ``--plot``) exits with status 2. The outputs are written together at the end
(:func:`baselines.cli.staged_outputs`): a run that fails leaves every existing output file as it
was.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from baselines.datasets import LaserLog
    from baselines.slam.pipeline import PointSlamRun, SlamRun

FloatArray = NDArray[np.float64]

#: Proposal noise (alpha_1..alpha_4 of (8.34)-(8.36)) per motion source on the public logs, whose
#: scans are about 0.7 m and 0.2 rad apart: with the odometry alone the proposal must cover its
#: error (measured on Intel against GMapping: about 0.04 m and 0.05 rad a scan), fused with the
#: features about 0.03 m and 0.015 rad.
PROPOSAL: dict[str, tuple[float, float, float, float]] = {
    "features": (0.1, float(np.deg2rad(0.5)), 0.1, 0.01),
    "odometry": (0.0, 0.05, 0.0, 0.04),
    "fused": (0.0, 0.015, 0.0, 0.035),
}
#: The same with ICP laser odometry in place of the wheel odometry (``--prior icp``): ICP errs by
#: about a centimetre and a few milliradians a scan on Intel, so the proposal is that narrow
#: (measured on Intel: 0.038 m RPE at this noise, 0.044 m at twice it, 0.066 m with the wheel
#: odometry's "fused" noise), and the fused estimate weighs it as such (``ICP_STD``).
PROPOSAL_ICP: dict[str, tuple[float, float, float, float]] = {
    "features": PROPOSAL["features"],
    "odometry": (0.0, 0.005, 0.0, 0.01),
    "fused": (0.0, 0.005, 0.0, 0.01),
}
#: ``(sigma_xy [m], sigma_c [rad])`` of an ICP increment as the prior of ``motion="fused"``.
ICP_STD = (0.01, 0.005)
#: The proposal mean of each prior when ``--motion`` is not given.
DEFAULT_MOTION: dict[str, Literal["features", "odometry", "fused"]] = {
    "icp": "odometry",
    "odometry": "fused",
    "none": "features",
}


#: Odometry noise per scan ``(dx, dy, dtheta)`` [m, m, rad] of the point filters by prior. ICP's
#: is FastSLAM's :data:`ICP_STD` (measured on the first 400 Intel scans, EKF SLAM: RPE 1 m
#: 0.036 m at this noise, 0.068 m at twice it, ICP alone 0.028 m); the raw odometry's errs by about
#: 0.04 m and 0.05 rad a scan (against GMapping, see :data:`PROPOSAL`).
POINT_ODOMETRY_STD: dict[str, tuple[float, float, float]] = {
    "icp": (0.01, 0.01, 0.005),
    "odometry": (0.05, 0.05, 0.05),
}
#: Model error added to each corner's covariance in the point filters [m] (FastSLAM's
#: ``corner_sigma``).
POINT_CORNER_SIGMA = 0.05
#: The SLAM methods of the command line.
METHODS = ("fastslam", "kf", "ekf", "ukf")


@dataclass(frozen=True)
class IcpPriorSettings:
    """How :func:`icp_prior` runs the ICP laser odometry (each default: the odometry command's).

    With all three off it is the prior of the SLAM command before they were added (the
    odometry command's ``--fixed-normals``, no guess gate, no far starts).

    Attributes:
        sparse_normals: Fit the normals of sparse returns (coarse beams, long range) over the
            scan's own beam spacing (:class:`~baselines.odometry.laser_run.SparseNormalsIcp`);
            ``False``: every normal within the fixed 0.3 m gap.
        guess_gate: Where the log has odometry, reject registrations farther from its increment
            than :data:`baselines.odometry.__main__.GUESS_GATE`, widened in proportion to
            increments longer than 1 m (``run_icp``'s ``gate_per_metre``); ``False``: no gate.
        far_search: Widen the heading search's starts to the run's measured steps where they
            outgrow its fixed shifts (``run_icp``'s ``far_search``: scans far apart, no odometry).
    """

    sparse_normals: bool = True
    guess_gate: bool = True
    far_search: bool = True


def icp_prior(log: LaserLog, settings: IcpPriorSettings | None = None) -> FloatArray:
    """ICP laser odometry poses ``(T, 3)`` over a log, seeded with its odometry where it has any.

    (Chapter 6.2's scan matching with the odometry command's heading search, run from the
    odometry too where there is any, and motion guard:
    :func:`baselines.odometry.laser_run.run_icp` with :class:`MotionLimits`; the guard matters
    where the log has no odometry, in corridors matched back to front.)

    Args:
        log: The log.
        settings: Normals, guess gate and far starts (default :class:`IcpPriorSettings`).
    """
    import math

    from baselines.odometry.__main__ import command_config
    from baselines.odometry.laser_run import MotionLimits, run_icp

    s = IcpPriorSettings() if settings is None else settings
    odometry = log.odometry is not None
    config = command_config(odometry, search=True)
    if not s.guess_gate:
        config = dataclasses.replace(config, guess_gate=(math.inf, math.inf))
    icp = run_icp(
        log,
        config,
        use_odometry=odometry,
        limits=MotionLimits(),
        sparse_normals=s.sparse_normals,
        gate_per_metre=s.guess_gate,
        far_search=s.far_search,
    )
    return np.asarray(icp.poses, dtype=np.float64)


def run_point_on_log(
    log: LaserLog,
    method: Literal["kf", "ekf", "ukf"],
    prior: Literal["icp", "odometry"] = "icp",
    progress: Callable[[int, int], object] | None = None,
    prior_poses: FloatArray | None = None,
    max_seconds: float | None = None,
    icp_settings: IcpPriorSettings | None = None,
) -> tuple[PointSlamRun, dict[str, FloatArray]]:
    """KF, EKF or UKF SLAM with corner landmarks over a log, the prior's increments as odometry.

    Args:
        log: The log.
        method: ``"kf"``, ``"ekf"`` or ``"ukf"``.
        prior: ``"icp"`` (:func:`icp_prior`) or ``"odometry"`` (the log's own).
        progress: Called as ``progress(done, total)`` after each scan.
        prior_poses: ``(T, 3)`` ICP poses computed before (with ``prior="icp"``), to run several
            filters on one ICP run; default: computed here.
        max_seconds: The filter's time budget (:func:`run_point_slam`); default none.
        icp_settings: The ICP prior's settings (:func:`icp_prior`).

    Returns:
        ``(run, priors)`` as :func:`run_on_log`'s; the run's ``feature_seconds_per_scan`` is the
        corner extraction's mean.

    Raises:
        ValueError: For an unknown method or prior, or ``"odometry"`` on a log without odometry.
    """
    from baselines.slam.ekf import SlamNoise
    from baselines.slam.geometry import relative
    from baselines.slam.pipeline import corner_frames, run_point_slam

    if prior not in POINT_ODOMETRY_STD:
        raise ValueError(
            f"the point filters need a prior, one of {sorted(POINT_ODOMETRY_STD)}; got {prior!r}"
        )
    priors: dict[str, FloatArray] = {}
    if log.odometry is not None:
        priors["odometry"] = log.odometry
    if prior == "icp":
        poses = (
            icp_prior(log, icp_settings) if prior_poses is None else np.asarray(prior_poses, dtype=np.float64)
        )
        priors["icp"] = poses
    elif log.odometry is None:
        raise ValueError(f"the log {log.name!r} has no odometry: use --prior icp")
    else:
        poses = np.asarray(log.odometry, dtype=np.float64)
    frames, feature_seconds = corner_frames(log)
    increments = relative(poses[:-1], poses[1:])
    headings = np.unwrap(poses[:, 2] - poses[0, 2])
    noise = SlamNoise(odometry_std=POINT_ODOMETRY_STD[prior], observation_std=POINT_CORNER_SIGMA)
    run = run_point_slam(
        method, log.timestamps, frames, increments, noise, POINT_CORNER_SIGMA, headings, progress, max_seconds
    )
    return dataclasses.replace(run, feature_seconds_per_scan=feature_seconds), priors


def run_on_log(
    log: LaserLog,
    particles: int = 100,
    prior: Literal["icp", "odometry", "none"] = "icp",
    motion: Literal["features", "odometry", "fused"] | None = None,
    seed: int | None = 0,
    progress: Callable[[int, int], object] | None = None,
    pose_correction: bool = False,
    icp_settings: IcpPriorSettings | None = None,
    prior_poses: FloatArray | None = None,
) -> tuple[SlamRun, dict[str, FloatArray]]:
    """FastSLAM over a log with the command line's settings (:data:`PROPOSAL`, :data:`PROPOSAL_ICP`).

    Args:
        log: The log.
        particles: Number of particles.
        prior: The motion prior: ``"icp"`` (ICP laser odometry, seeded with the log's odometry
            where it has any), ``"odometry"`` (the log's odometry; none on a log without it) or
            ``"none"`` (the features alone).
        motion: The proposal mean (:class:`FastSlamConfig`'s ``motion``); default per prior,
            :data:`DEFAULT_MOTION`.
        seed: Seed of the particle filter.
        progress: Called as ``progress(done, total)`` after each scan.
        pose_correction: Correct each particle's proposal by its map
            (:attr:`FastSlamConfig.pose_correction`).
        icp_settings: The ICP prior's settings (:func:`icp_prior`; default the odometry
            command's).
        prior_poses: ``(T, 3)`` ICP poses computed before (with ``prior="icp"``), to run several
            filters on one ICP run; default: computed here.

    Returns:
        ``(run, priors)``: the run and the prior trajectories to score next to it (``"odometry"``:
        the log's odometry where it has any; ``"icp"``: the ICP poses where they were used).
    """
    from baselines.slam.fastslam import FastSlamConfig
    from baselines.slam.pipeline import run_fastslam

    if prior not in DEFAULT_MOTION:
        raise ValueError(f"prior must be one of {sorted(DEFAULT_MOTION)}, got {prior!r}")
    chosen = DEFAULT_MOTION[prior] if motion is None else motion
    if chosen not in PROPOSAL:
        raise ValueError(f"motion must be one of {sorted(PROPOSAL)}, got {chosen!r}")
    priors: dict[str, FloatArray] = {}
    if log.odometry is not None:
        priors["odometry"] = log.odometry
    alpha, std = PROPOSAL[chosen], FastSlamConfig.odometry_std
    if prior == "icp":
        # ICP scan matching (chapter 6.2) as the proposal mean, in place of the wheel odometry.
        icp = (
            icp_prior(log, icp_settings) if prior_poses is None else np.asarray(prior_poses, dtype=np.float64)
        )
        if icp.shape != (len(log), 3):
            raise ValueError(f"prior_poses must be ({len(log)}, 3), got {icp.shape}")
        log = dataclasses.replace(log, odometry=icp)
        priors["icp"] = icp
        alpha, std = PROPOSAL_ICP[chosen], ICP_STD
    config = FastSlamConfig(
        particles=particles,
        motion=chosen,
        alpha=alpha,
        odometry_std=std,
        seed=seed,
        pose_correction=pose_correction,
    )
    return run_fastslam(log, config, prior != "none", progress=progress), priors


def run_report(
    run: SlamRun, log: LaserLog, priors: dict[str, FloatArray], prior: str, particles: int
) -> dict[str, object]:
    """The command line's JSON report of a run: counts, timing and the ``evo`` scores.

    Args:
        run: The run (:func:`run_on_log`).
        log: The log it ran on.
        priors: The prior trajectories to score next to the estimate, by name.
        prior: The prior's name.
        particles: Number of particles.

    Returns:
        A dictionary (scores under ``"fastslam"`` and each prior's name).
    """
    times, poses = run.trajectory[:, 0], run.trajectory[:, 1:]
    report: dict[str, object] = {
        "log": log.name,
        "scans": len(log),
        "skipped_lines": dict(log.skipped),
        "invalid_ranges": log.invalid_ranges,
        "pose_role": log.pose_role,
        "pose_role_source": log.pose_role_source,
        "particles": particles,
        "prior": prior,
        "motion": run.slam.config.motion,
        "alpha": list(run.slam.config.alpha),
        "slam_ms_per_scan": 1e3 * run.seconds_per_scan,
        "features_ms_per_scan": 1e3 * run.feature_seconds_per_scan,
        "resamples": run.slam.resamples,
        "features_merged": run.slam.merged,
        "features_pruned": run.slam.pruned,
    }
    fmap = run.slam.feature_map()
    report["map_lines"], report["map_corners"] = len(fmap["lines"][0]), len(fmap["corners"][0])
    report.update(_scores("fastslam", times, poses, log, priors))
    return report


def point_run_report(
    run: PointSlamRun, log: LaserLog, priors: dict[str, FloatArray], method: str, prior: str
) -> dict[str, object]:
    """The JSON report of a point-filter run: counts, timing and the ``evo`` scores.

    Args:
        run: The run (:func:`run_point_on_log`).
        log: The log it ran on.
        priors: The prior trajectories to score next to the estimate, by name.
        method: ``"kf"``, ``"ekf"`` or ``"ukf"`` (the key of its scores).
        prior: The prior's name.

    Returns:
        A dictionary (scores under ``method`` and each prior's name).
    """
    times, poses = run.trajectory[:, 0], run.trajectory[:, 1:]
    report: dict[str, object] = {
        "log": log.name,
        "scans": len(log),
        "invalid_ranges": log.invalid_ranges,
        "pose_role": log.pose_role,
        "pose_role_source": log.pose_role_source,
        "method": method,
        "prior": prior,
        "odometry_std": list(POINT_ODOMETRY_STD[prior]),
        "corner_sigma": POINT_CORNER_SIGMA,
        "slam_ms_per_scan": 1e3 * run.seconds_per_scan,
        "slam_max_ms_per_scan": 1e3 * run.max_seconds_per_scan,
        "features_ms_per_scan": 1e3 * run.feature_seconds_per_scan,
        "corners_observed": run.observations,
        "map_corners": len(run.landmarks),
        "scans_run": len(times),
    }
    report.update(_scores(method, times, poses, log, priors))
    return report


def _scores(
    key: str, times: FloatArray, poses: FloatArray, log: LaserLog, priors: dict[str, FloatArray]
) -> dict[str, object]:
    """The ``evo`` scores of a run's poses (under ``key``) and of each prior (under its name).

    Args:
        key: The estimate's name in the report (``"fastslam"``, ``"kf"``, ...).
        times: ``(k,)`` times of the run's poses [s], the first ``k`` scans of the log.
        poses: ``(k, 3)`` estimated poses ``(x [m], y [m], yaw [rad])``.
        log: The log; without a reference trajectory there is nothing to score.
        priors: ``(T, 3)`` prior trajectories by name.

    Returns:
        The scores (:meth:`baselines.odometry.scoring.OdometryScore.as_dict`) by name; empty
        without a reference. A run stopped by its time budget (``k < T``) is scored, with its
        priors, over the scans it ran.
    """
    if log.reference is None:
        return {}
    from baselines.odometry.scoring import score

    k = len(times)
    scores: dict[str, object] = {key: score(times, poses, log.reference[:k]).as_dict()}
    for name, trajectory in priors.items():
        scores[name] = score(times, trajectory[:k], log.reference[:k]).as_dict()
    return scores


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

    covered = np.all(np.isfinite(reference), axis=1)  # a reference file may cover part of the run
    fit = corner_motion(estimate[covered, :2], reference[covered, :2])
    return np.asarray(compose(fit, reference), dtype=float)


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, run, write the outputs; return the exit status."""
    from baselines.cli import staged_outputs, trajectory_outputs
    from baselines.datasets import (
        LOG_ERROR_STATUS,
        add_log_arguments,
        log_options,
        read_log_or_report,
        write_tum,
    )

    parser = argparse.ArgumentParser(prog="python -m baselines.slam", description=__doc__.splitlines()[0])
    parser.add_argument("--log", type=Path, required=True, help="laser log (CARMEN .log/.gz or Intel .json)")
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="fastslam",
        help="SLAM method: the customised FastSLAM (default), or KF, EKF or UKF SLAM with corner "
        "landmarks driven by the prior's increments",
    )
    parser.add_argument("--particles", type=int, default=100, help="number of particles (default 100)")
    parser.add_argument(
        "--prior",
        choices=("icp", "odometry", "none"),
        default="icp",
        help="motion prior: ICP laser odometry (default; seeded with the log's odometry), the "
        "log's odometry, or none (the features alone; FastSLAM only)",
    )
    parser.add_argument(
        "--motion",
        choices=("features", "odometry", "fused"),
        help="FastSLAM's proposal mean: the feature-based motion (thesis), the prior, or both fused "
        "(default: the prior for icp, fused for odometry, features for none)",
    )
    parser.add_argument(
        "--plot", type=Path, help="write a figure of the map and trajectories (.png, .pdf, .svg, ...)"
    )
    parser.add_argument("--trajectory", type=Path, help="write the trajectory as a TUM file")
    parser.add_argument("--json", type=Path, help="write the scores and timing as JSON")
    parser.add_argument("--max-scans", type=int, help="use only the first N scans")
    add_log_arguments(parser)
    parser.add_argument("--seed", type=int, default=0, help="seed of the particle filter")
    parser.add_argument(
        "--pose-correction",
        action="store_true",
        help="FastSLAM: draw each particle's pose from the proposal corrected by its own map",
    )
    parser.add_argument(
        "--fixed-normals",
        action="store_true",
        help="the ICP prior fits every reference normal within the fixed 0.3 m gap (default: the "
        "sparse returns' over a gap from the scan's beam spacing, as python -m baselines.odometry)",
    )
    parser.add_argument(
        "--no-guess-gate",
        action="store_true",
        help="the ICP prior keeps registrations however far from the log's odometry (default: the "
        "odometry command's gate, 0.25 m / 0.2 rad per metre of increment beyond 1 m)",
    )
    parser.add_argument(
        "--no-far-search",
        action="store_true",
        help="the ICP prior's heading search keeps its fixed starts when the run's steps outgrow "
        "them (default: widened to the measured steps, as python -m baselines.odometry)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.particles < 1:
        parser.error(f"--particles must be at least 1, got {args.particles}")
    if args.max_scans is not None and args.max_scans < 2:
        parser.error(f"--max-scans must be at least 2, got {args.max_scans}")
    point = args.method != "fastslam"
    if point and args.prior == "none":
        parser.error(f"--method {args.method} needs a motion prior: --prior icp or --prior odometry")
    if point and args.motion is not None:
        parser.error(f"--motion is FastSLAM's proposal mean; --method {args.method} does not take it")
    # Before the log is read: a bad output path must not cost a run.
    outputs = trajectory_outputs(parser, args.trajectory, args.plot, args.json)
    log = read_log_or_report(args.log, args.max_scans, reference=args.reference, **log_options(args))
    if log is None:
        return LOG_ERROR_STATUS
    if point and args.prior == "odometry" and log.odometry is None:
        print(f"error: the log {log.name!r} has no odometry: use --prior icp", file=sys.stderr)
        return 2

    from tqdm import tqdm

    settings = IcpPriorSettings(not args.fixed_normals, not args.no_guess_gate, not args.no_far_search)
    lines: FloatArray | None
    with tqdm(total=len(log), desc=f"{log.name} {args.method}", unit="scan", disable=args.quiet) as bar:
        if point:
            prun, priors = run_point_on_log(
                log,
                args.method,
                args.prior,
                progress=lambda done, total: bar.update(1),
                icp_settings=settings,
            )
            report = point_run_report(prun, log, priors, args.method, args.prior)
            trajectory, lines, corners = prun.trajectory, None, prun.landmarks
            title = f"{log.name}: {args.method.upper()} SLAM (corners), prior {args.prior}"
        else:
            run, priors = run_on_log(
                log,
                particles=args.particles,
                prior=args.prior,
                motion=args.motion,
                seed=args.seed,
                progress=lambda done, total: bar.update(1),
                pose_correction=args.pose_correction,
                icp_settings=settings,
            )
            report = run_report(run, log, priors, args.prior, args.particles)
            fmap = run.slam.feature_map()
            trajectory, lines, corners = run.trajectory, fmap["lines"][0], fmap["corners"][0]
            title = f"{log.name}: FastSLAM, {args.particles} particles, prior {args.prior}"
    if args.prior == "icp":
        report["icp_prior"] = dataclasses.asdict(settings)
    times, poses = trajectory[:, 0], trajectory[:, 1:]
    reference_local = None if log.reference is None else reference_in_estimate_frame(poses, log.reference)
    text = json.dumps(report, indent=2, default=float)
    print(text)
    # All outputs or none: each to a temporary file beside it, renamed over it once all are written.
    with staged_outputs(outputs) as staged:
        if "--trajectory" in staged:
            write_tum(staged["--trajectory"], times, poses)
        if "--plot" in staged:
            from baselines.slam.occupancy import render_occupancy
            from baselines.slam.plotting import plot_slam

            grid = render_occupancy(poses, log.ranges, log.angles, log.max_range, resolution=0.05)
            plot_slam(
                staged["--plot"],
                grid,
                poses,
                reference_local,
                lines,
                corners,
                title=title,
                reference_label="reference (rigid fit)",
            )
        if "--json" in staged:
            staged["--json"].write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
