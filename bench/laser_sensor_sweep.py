"""Laser odometry (and FastSLAM) on the real logs as other sensors would have recorded them.

Each public log of ``../shared/datasets`` (Intel, ACES, FR079; all 180 deg, 1 or 0.5 deg beams)
is transformed on the fly, nothing written to disk, into what a different scanner or robot would
have logged, and ICP odometry (``python -m baselines.odometry``'s settings: the odometry prior
where the log has one, else the heading search, except on FR079, whose published command runs
``--heading-search off`` (:data:`HEADING_SEARCH`); the motion bound) runs over it, scored by
``evo`` against the log's reference poses (:func:`baselines.odometry.scoring.score`):

- ``beams/2``, ``beams/4``: every 2nd or 4th beam (1 -> 2 or 4 deg; FR079 0.5 -> 1 or 2 deg);
- ``fov120``: the middle 120 deg of the view only;
- ``range8``, ``range5.6``: readings beyond 8 m or 5.6 m (a URG-04LX) are no return;
- ``skip2``: every other scan (twice the motion between scans);
- ``no-odom``: the odometry dropped (Intel is the only log with it);
- ``small``: ``beams/2``, ``fov120`` and ``range5.6`` together.

``python -m bench.laser_sensor_sweep [--logs intel aces fr079] [--variants ...] [--max-scans N]
[--fixed-normals] [--fixed-gate] [--no-far-search] [--slam] [--earlier-slam-prior] [--particles 10]
[--slam-logs ...] [--json out.json]``
prints a Markdown table (RPE over 1 m, drift per metre, APE, failed and guarded registrations,
ICP time) with a progress bar over the runs; ``--slam`` adds FastSLAM (``python -m
baselines.slam``'s settings, ``--particles`` particles) on each variant (``--earlier-slam-prior``:
with its ICP prior as before it took the odometry command's settings); ``--fixed-normals``,
``--fixed-gate`` and ``--no-far-search`` run the odometry with the command's flags of those
names. Variants that change nothing on a log (``no-odom`` on a log without odometry) are left out.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from baselines.datasets import LaserLog, read_log

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "datasets"
#: The logs by short name, relative to the data folder.
LOGS = {
    "intel": "intel/intel_gfs.json",
    "aces": "aces/aces-corrected.log.gz",
    "fr079": "fr079/freiburg-079-corrected.log.gz",
}
#: Whether the heading search runs without an odometry prior, by log: as in the published
#: commands of ``docs/odometry.md`` (FR079's scans are 0.24 s apart: ``--heading-search off``).
HEADING_SEARCH = {"intel": True, "aces": True, "fr079": False}


def subsample_beams(log: LaserLog, step: int) -> LaserLog:
    """Every ``step``-th beam (the beam spacing times ``step``)."""
    return replace(log, ranges=np.ascontiguousarray(log.ranges[:, ::step]), angles=log.angles[::step].copy())


def cut_view(log: LaserLog, degrees: float) -> LaserLog:
    """Only the beams within ``degrees / 2`` of the axis."""
    keep = np.abs(log.angles) <= math.radians(degrees) / 2 + 1e-9
    return replace(log, ranges=np.ascontiguousarray(log.ranges[:, keep]), angles=log.angles[keep].copy())


def cap_range(log: LaserLog, max_range: float) -> LaserLog:
    """Readings at or beyond ``max_range`` [m] become no return (the sensor's cap)."""
    r = np.where(log.ranges >= max_range, max_range, log.ranges)
    return replace(log, ranges=r, max_range=float(max_range))


def skip_scans(log: LaserLog, step: int) -> LaserLog:
    """Every ``step``-th scan."""
    pick = slice(None, None, step)
    return replace(
        log,
        timestamps=log.timestamps[pick].copy(),
        ranges=log.ranges[pick].copy(),
        odometry=None if log.odometry is None else log.odometry[pick].copy(),
        reference=None if log.reference is None else log.reference[pick].copy(),
        invalid_counts=None if log.invalid_counts is None else log.invalid_counts[pick].copy(),
    )


def drop_odometry(log: LaserLog) -> LaserLog:
    """The log without its odometry."""
    return replace(log, odometry=None)


#: The transformations by name.
VARIANTS: dict[str, Callable[[LaserLog], LaserLog]] = {
    "original": lambda log: log,
    "beams/2": lambda log: subsample_beams(log, 2),
    "beams/4": lambda log: subsample_beams(log, 4),
    "fov120": lambda log: cut_view(log, 120.0),
    "range8": lambda log: cap_range(log, 8.0),
    "range5.6": lambda log: cap_range(log, 5.6),
    "skip2": lambda log: skip_scans(log, 2),
    "no-odom": drop_odometry,
    "small": lambda log: cap_range(cut_view(subsample_beams(log, 2), 120.0), 5.6),
}


def run_odometry(
    log: LaserLog,
    search: bool = True,
    sparse_normals: bool = True,
    gate_per_metre: bool = True,
    far_search: bool = True,
) -> dict[str, float | int]:
    """ICP odometry with the command's settings (odometry prior where there is one), scored.

    Args:
        log: The log.
        search: Run the heading search where there is no odometry prior.
        sparse_normals: The command's default normals (``False``: ``--fixed-normals``).
        gate_per_metre: The command's default guess gate (``False``: ``--fixed-gate``).
        far_search: The command's default far starts (``False``: ``--no-far-search``).
    """
    from baselines.odometry.__main__ import command_config
    from baselines.odometry.laser_run import MotionLimits, run_icp
    from baselines.odometry.scoring import score

    prior = log.odometry is not None
    t0 = time.perf_counter()
    config = command_config(prior, search and not prior)
    run = run_icp(
        log,
        config,
        use_odometry=prior,
        limits=MotionLimits(),
        sparse_normals=sparse_normals,
        gate_per_metre=gate_per_metre,
        far_search=far_search,
    )
    wall = time.perf_counter() - t0
    assert log.reference is not None
    s = score(log.timestamps, run.poses, log.reference)
    return {
        "rpe_1m": s.rpe_short_mean,
        "rpe_1m_std": s.rpe_short_std,
        "drift": s.drift_per_metre,
        "ape_rmse": s.ape_rmse,
        "failed": sum(not r.ok for r in run.results),
        "guarded": run.guarded_scans,
        "ms_per_scan": 1e3 * run.seconds_per_scan,
        "wall_s": wall,
    }


def run_slam(log: LaserLog, particles: int, earlier_prior: bool = False) -> dict[str, float | int]:
    """FastSLAM with the command's settings (the ICP prior), scored.

    Args:
        log: The log.
        particles: Number of particles.
        earlier_prior: The SLAM command's ICP prior before the odometry command's settings
            (``--fixed-normals --no-guess-gate --no-far-search``).
    """
    from baselines.odometry.scoring import score
    from baselines.slam.__main__ import IcpPriorSettings, run_on_log

    settings = IcpPriorSettings(False, False, False) if earlier_prior else IcpPriorSettings()
    t0 = time.perf_counter()
    run, _ = run_on_log(log, particles=particles, icp_settings=settings)
    wall = time.perf_counter() - t0
    assert log.reference is not None
    times, poses = run.trajectory[:, 0], run.trajectory[:, 1:]
    s = score(times, poses, log.reference[: len(times)])
    return {"rpe_1m": s.rpe_short_mean, "drift": s.drift_per_metre, "ape_rmse": s.ape_rmse, "wall_s": wall}


def describe(log: LaserLog) -> str:
    """``beams x spacing deg, view deg, max range m, odometry or not``."""
    step = float(np.degrees(np.median(np.diff(log.angles)))) if log.beams > 1 else 0.0
    view = float(np.degrees(np.ptp(log.angles))) + step
    cap = "inf" if not math.isfinite(log.max_range) else f"{log.max_range:g} m"
    odometry = "odometry" if log.odometry is not None else "no odometry"
    return f"{log.beams} x {step:g} deg, {view:.0f} deg, {cap}, {odometry}"


def _fmt(value: object, digits: int = 4) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.{digits}f}"
    return str(value)


def table(rows: list[dict[str, object]], slam: bool) -> str:
    """The Markdown table of the sweep."""
    head = (
        "| log | variant | sensor | scans | ICP RPE 1 m [m] | ICP drift [m/m] | ICP APE [m] "
        "| failed / guarded | ICP ms/scan |"
    )
    rule = "|---|---|---|---|---|---|---|---|---|"
    if slam:
        head += " FastSLAM RPE 1 m [m] | FastSLAM drift [m/m] |"
        rule += "---|---|"
    lines = [head, rule]
    for r in rows:
        o = r["odometry"]
        assert isinstance(o, dict)
        line = (
            f"| {r['log']} | {r['variant']} | {r['sensor']} | {r['scans']} | {_fmt(o['rpe_1m'])} +- "
            f"{_fmt(o['rpe_1m_std'])} | {_fmt(o['drift'])} | {_fmt(o['ape_rmse'], 2)} | "
            f"{o['failed']} / {o['guarded']} | {_fmt(o['ms_per_scan'], 1)} |"
        )
        if slam:
            f = r.get("fastslam")
            line += f" {_fmt(f['rpe_1m'])} | {_fmt(f['drift'])} |" if isinstance(f, dict) else " - | - |"
        lines.append(line)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, run the sweep, print the table; return the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m bench.laser_sensor_sweep", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--data", type=Path, default=DATA, help="the datasets folder (default ../shared/datasets)"
    )
    parser.add_argument("--logs", nargs="+", choices=sorted(LOGS), default=list(LOGS), help="logs to run")
    parser.add_argument(
        "--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS), help="variants"
    )
    parser.add_argument("--max-scans", type=int, help="only the first N scans of each log")
    parser.add_argument("--slam", action="store_true", help="also run FastSLAM on each variant")
    parser.add_argument("--slam-logs", nargs="+", choices=sorted(LOGS), help="FastSLAM only on these logs")
    parser.add_argument("--particles", type=int, default=10, help="FastSLAM particles (default 10)")
    parser.add_argument("--fixed-normals", action="store_true", help="the odometry's --fixed-normals")
    parser.add_argument("--fixed-gate", action="store_true", help="the odometry's --fixed-gate")
    parser.add_argument("--no-far-search", action="store_true", help="the odometry's --no-far-search")
    parser.add_argument(
        "--earlier-slam-prior",
        action="store_true",
        help="FastSLAM's ICP prior as before it took the odometry command's settings "
        "(python -m baselines.slam --fixed-normals --no-guess-gate --no-far-search)",
    )
    parser.add_argument("--json", type=Path, help="write the rows as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    from tqdm import tqdm

    jobs: list[tuple[str, str]] = []
    logs: dict[str, LaserLog] = {}
    for name in args.logs:
        path = args.data / LOGS[name]
        if not path.is_file():
            print(f"error: no log {path}", file=sys.stderr)
            return 2
        log = read_log(path)
        logs[name] = log if args.max_scans is None else log.head(args.max_scans)
        for variant in args.variants:
            if variant == "no-odom" and logs[name].odometry is None:
                continue
            jobs.append((name, variant))
    rows: list[dict[str, object]] = []
    for name, variant in tqdm(jobs, desc="sweep", unit="run", disable=args.quiet):
        log = VARIANTS[variant](logs[name])
        row: dict[str, object] = {
            "log": name,
            "variant": variant,
            "sensor": describe(log),
            "scans": len(log),
            "odometry": run_odometry(
                log, HEADING_SEARCH[name], not args.fixed_normals, not args.fixed_gate, not args.no_far_search
            ),
        }
        if args.slam and (args.slam_logs is None or name in args.slam_logs):
            row["fastslam"] = run_slam(log, args.particles, args.earlier_slam_prior)
        rows.append(row)
        if args.json is not None:  # each row as it comes: a long sweep can be read while it runs
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(rows, indent=2, default=float) + "\n")
    print(table(rows, args.slam))
    return 0


if __name__ == "__main__":
    sys.exit(main())
