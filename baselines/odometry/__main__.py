"""Run ICP laser odometry over a real laser log and score it against the log's reference poses.

``python -m baselines.odometry --log PATH [--plot out.png] [--trajectory out.txt] [--max-scans N]
[--json out.json] [--local-map K] [--motion-limits SPEED YAW_RATE] [--no-motion-guard]
[--fixed-normals] [--fixed-gate] [--no-far-search] [--reference FILE] [--laser NAME]
[--skip-malformed]``
reads the log (:func:`baselines.datasets.read_log`), registers every scan
(:func:`baselines.odometry.laser_run.run_icp`, with the log's odometry as the prior where it has
one, the normals of sparse returns fitted over the scan's beam spacing, the heading search's
starts widened to the run's measured steps where they outgrow its fixed shifts), writes the trajectory
as a TUM file, plots it over the reference and prints the ``evo`` scores
(:mod:`baselines.odometry.scoring`). A missing or unreadable log, or an output file that cannot be
written (checked before the log is read: its folder, and a figure ending for ``--plot``), exits
with status 2. The outputs are written together at the end (:func:`baselines.cli.staged_outputs`):
a run that fails leaves every existing output file as it was.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable
from pathlib import Path

from baselines.cli import staged_outputs, trajectory_outputs
from baselines.datasets import (
    LOG_ERROR_STATUS,
    add_log_arguments,
    log_options,
    read_log_or_report,
    write_tum,
)
from baselines.odometry.icp import IcpConfig

#: Heading offsets tried when the log has no odometry prior [rad] (see IcpConfig.heading_search).
HEADING_SEARCH = (-1.0, -0.6, -0.3, 0.3, 0.6, 1.0)
#: With an odometry prior, registrations farther than this from it are rejected ([m], [rad]; see
#: IcpConfig.guess_gate): wheel odometry between two scans errs by centimetres, false minima by more.
#: The command widens it in proportion to odometry increments longer than 1 m (``run_icp``'s
#: ``gate_per_metre``): odometry errs in proportion to the distance driven.
GUESS_GATE = (0.25, 0.2)
#: With ``--local-map K``: a scan joins the local map after the sensor moved this far ([m], [rad]).
LOCAL_MAP_KEYFRAME = (0.1, 0.05)


def command_config(prior: bool, search: bool, error: str = "point_to_line", local_map: int = 1) -> IcpConfig:
    """The command's ICP settings.

    Args:
        prior: Whether the log's odometry is the initial guess (then :data:`GUESS_GATE` applies).
        search: Whether to run the heading search (:data:`HEADING_SEARCH`; the command's default
            is to run it exactly where there is no odometry prior).
        error: ``"point_to_line"`` or ``"point_to_point"``.
        local_map: Key scans of the local map (1: scan to scan; more: keys after
            :data:`LOCAL_MAP_KEYFRAME`).
    """
    # Without odometry the far-apart scans of the public logs need starts at other headings too.
    return IcpConfig(
        error=error,  # type: ignore[arg-type]
        heading_search=HEADING_SEARCH if search else (),
        guess_gate=GUESS_GATE if prior else (math.inf, math.inf),
        local_map_scans=local_map,
        keyframe_distance=LOCAL_MAP_KEYFRAME[0] if local_map > 1 else 0.0,
        keyframe_angle=LOCAL_MAP_KEYFRAME[1] if local_map > 1 else 0.0,
    )


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, run, write the outputs; return the exit status."""
    parser = argparse.ArgumentParser(prog="python -m baselines.odometry", description=__doc__.splitlines()[0])
    parser.add_argument("--log", type=Path, required=True, help="laser log (CARMEN .log/.gz or Intel .json)")
    parser.add_argument(
        "--plot",
        type=Path,
        help="write a figure of the trajectory over the reference (.png, .pdf, .svg, ...)",
    )
    parser.add_argument("--trajectory", type=Path, help="write the trajectory as a TUM file")
    parser.add_argument("--json", type=Path, help="write the scores and timing as JSON")
    parser.add_argument("--max-scans", type=int, help="use only the first N scans")
    add_log_arguments(parser)
    parser.add_argument(
        "--error",
        choices=("point_to_line", "point_to_point"),
        default="point_to_line",
        help="ICP error metric",
    )
    parser.add_argument("--no-odometry", action="store_true", help="ignore the log's odometry prior")
    parser.add_argument(
        "--heading-search",
        choices=("auto", "on", "off"),
        default="auto",
        help="multi-start at other headings (auto: only without an odometry prior)",
    )
    parser.add_argument(
        "--local-map",
        type=int,
        default=1,
        metavar="K",
        help="match against the last K key scans (a scan becomes a key after 0.1 m or 0.05 rad; "
        "default 1: scan to scan)",
    )
    parser.add_argument(
        "--motion-limits",
        type=float,
        nargs=2,
        default=(1.0, 1.0),
        metavar=("SPEED", "YAW_RATE"),
        help="largest speed [m/s] and turn rate [rad/s] of the vehicle: a registration beyond "
        "1.5 times what they allow in the scan interval (at least 0.5 m / 0.5 rad, the turn at most "
        "half the field of view; only without an odometry prior) is replaced by a plausible "
        "heading-search candidate or the prediction (default 1 1)",
    )
    parser.add_argument("--no-motion-guard", action="store_true", help="do not bound the registrations")
    parser.add_argument(
        "--fixed-gate",
        action="store_true",
        help="keep the odometry guess gate at 0.25 m / 0.2 rad for every increment (default: widened "
        "in proportion to increments longer than 1 m)",
    )
    parser.add_argument(
        "--fixed-normals",
        action="store_true",
        help="fit every reference normal within the fixed 0.3 m gap (default: the sparse returns, "
        "which have fewer than 3 window points within it, over a gap from the scan's beam spacing)",
    )
    parser.add_argument(
        "--no-far-search",
        action="store_true",
        help="keep the heading search's fixed starts (shifts up to 1 m, turns up to 1 rad) however "
        "long the run's steps (default: once the median registered step passes 1.25 m, forward "
        "shifts out to the 90th percentile step and turns scaled with the median step)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.max_scans is not None and args.max_scans < 2:
        parser.error(f"--max-scans must be at least 2, got {args.max_scans}")
    if not all(v > 0 for v in args.motion_limits):
        parser.error(f"--motion-limits must both be > 0, got {args.motion_limits}")
    if args.local_map < 1:
        parser.error(f"--local-map must be at least 1, got {args.local_map}")
    # Before the log is read: a bad output path must not cost a run.
    outputs = trajectory_outputs(parser, args.trajectory, args.plot, args.json)
    log = read_log_or_report(args.log, args.max_scans, reference=args.reference, **log_options(args))
    if log is None:
        return LOG_ERROR_STATUS

    from tqdm import tqdm

    from baselines.odometry.laser_run import MotionLimits, run_icp

    def bar(indices: Iterable[int]) -> Iterable[int]:
        return tqdm(indices, desc=log.name, unit="scan", disable=args.quiet)

    prior = log.odometry is not None and not args.no_odometry
    search = args.heading_search == "on" or (args.heading_search == "auto" and not prior)
    config = command_config(prior, search, args.error, args.local_map)
    limits = None if args.no_motion_guard else MotionLimits(*args.motion_limits)
    run = run_icp(
        log,
        config,
        use_odometry=prior,
        progress=bar,
        limits=limits,
        sparse_normals=not args.fixed_normals,
        gate_per_metre=not args.fixed_gate,
        far_search=not args.no_far_search,
    )
    summary: dict[str, object] = {
        "log": str(args.log),
        "scans": len(log),
        "skipped_lines": dict(log.skipped),
        "invalid_ranges": log.invalid_ranges,
        "pose_role": log.pose_role,
        "pose_role_source": log.pose_role_source,
        "error": args.error,
        "odometry_prior": prior,
        "heading_search": search,
        "local_map_scans": args.local_map,
        "sparse_normals": not args.fixed_normals,
        "gate_per_metre": not args.fixed_gate,
        "far_search": not args.no_far_search,
        "motion_limits": None if limits is None else [limits.max_speed, limits.max_yaw_rate],
        "ms_per_scan": 1e3 * run.seconds_per_scan,
        "degenerate_scans": sum(r.degenerate_direction is not None for r in run.results),
        "failed_scans": sum(not r.ok for r in run.results),
        "guarded_scans": run.guarded_scans,
    }
    if log.reference is not None:
        from baselines.odometry.scoring import score

        summary.update(score(log.timestamps, run.poses, log.reference).as_dict())
    for key, value in summary.items():
        print(f"{key:<22} {value:.4f}" if isinstance(value, float) else f"{key:<22} {value}")
    # All outputs or none: each to a temporary file beside it, renamed over it once all are written.
    with staged_outputs(outputs) as staged:
        if "--trajectory" in staged:
            write_tum(staged["--trajectory"], log.timestamps, run.poses)
        if "--plot" in staged:
            from baselines.odometry.plotting import plot_odometry

            plot_odometry(staged["--plot"], run.poses, log.reference, title=f"{log.name}: ICP ({args.error})")
        if "--json" in staged:
            staged["--json"].write_text(json.dumps(summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
