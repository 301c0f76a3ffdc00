"""Map figures and scores of FastSLAM on the real logs (Intel, ACES, FR079) for ``docs/slam.md``.

Runs :func:`baselines.slam.__main__.run_on_log` (the settings of ``python -m baselines.slam
--method fastslam --particles 100``: the ICP prior as the proposal mean) on each log in
``../shared/datasets`` and writes per log ``docs/figures/slam_<log>.png``: the occupancy grid of
the scans at the estimated poses (three levels), the feature map's lines (cut to the occupied
cells along them) and corners, the estimated path and GMapping's (rigidly fitted to it). The
scores (``evo``, as the command line prints them, plus the RMS position error after a rigid
least-squares fit of the whole path) go to ``docs/figures/slam_real_logs.json`` and a Markdown
table on stdout.

``python docs/make_slam_figures.py [--logs intel aces fr079] [--particles 100] [--max-scans N]
[--replot]`` (``--replot`` redraws the figures from the runs kept in ``--cache``, a temporary folder).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from baselines.datasets import LaserLog

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "datasets"
LOGS = {
    "intel": DATA / "intel" / "intel_gfs.json",
    "aces": DATA / "aces" / "aces-corrected.log.gz",
    "fr079": DATA / "fr079" / "freiburg-079-corrected.log.gz",
}
#: Largest PNG the docs keep [bytes].
MAX_PNG = 300_000


def missing_logs(names: Sequence[str]) -> str | None:
    """The error naming those of the logs ``names`` (keys of :data:`LOGS`) not on disk; ``None``."""
    missing = [str(LOGS[n]) for n in names if not LOGS[n].exists()]
    return f"error: logs not found: {', '.join(missing)}" if missing else None


def read_real_log(name: str, max_scans: int | None) -> LaserLog:
    """The log ``name`` of :data:`LOGS`, cut to its first ``max_scans`` scans (``None``: all)."""
    from baselines.datasets import read_log

    log = read_log(LOGS[name])
    return log if max_scans is None else log.head(max_scans)


def rigid_fit_rmse(estimate: np.ndarray, reference: np.ndarray) -> float:
    """RMS position error [m] after the rigid motion that best fits the reference to the estimate."""
    from baselines.slam.__main__ import reference_in_estimate_frame

    moved = reference_in_estimate_frame(estimate, reference)
    return float(np.sqrt(np.mean(np.sum((moved[:, :2] - estimate[:, :2]) ** 2, axis=1))))


def one_log(name: str, particles: int, max_scans: int | None, cache: Path) -> dict[str, object]:
    """Run and score one log; keep its poses and feature map in ``cache``; return its report."""
    from tqdm import tqdm

    from baselines.slam.__main__ import run_on_log, run_report

    log = read_real_log(name, max_scans)
    t0 = time.perf_counter()
    with tqdm(total=len(log), desc=name, unit="scan") as bar:
        run, priors = run_on_log(log, particles=particles, progress=lambda done, total: bar.update(1))
    report = run_report(run, log, priors, "icp", particles)
    report["wall_s"] = time.perf_counter() - t0
    poses = run.trajectory[:, 1:]
    if log.reference is not None:
        report["rigid_fit_rmse"] = rigid_fit_rmse(poses, log.reference)
    fmap = run.slam.feature_map()
    cache.mkdir(parents=True, exist_ok=True)
    np.savez(cache / f"{name}.npz", poses=poses, lines=fmap["lines"][0], corners=fmap["corners"][0])
    return report


def plot_log(name: str, max_scans: int | None, cache: Path, out: Path, title: str) -> int:
    """Draw ``slam_<name>.png`` from the cached run; return its size [bytes]."""
    from baselines.slam.__main__ import reference_in_estimate_frame
    from baselines.slam.occupancy import render_occupancy
    from baselines.slam.plotting import plot_slam

    log = read_real_log(name, max_scans)
    saved = np.load(cache / f"{name}.npz")
    poses = saved["poses"]
    reference = None if log.reference is None else reference_in_estimate_frame(poses, log.reference)
    grid = render_occupancy(poses, log.ranges, log.angles, log.max_range, resolution=0.1)
    png = out / f"slam_{name}.png"
    plot_slam(
        png,
        grid,
        poses,
        reference,
        saved["lines"],
        saved["corners"],
        title=title,
        size=6.5,
        dpi=80,
        levels=True,
        reference_label="GMapping (rigid fit)",
    )
    size = png.stat().st_size
    if size > MAX_PNG:
        print(f"warning: {png} is {size} bytes (> {MAX_PNG})", file=sys.stderr)
    return size


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, run the logs, write the figures and the JSON; print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", nargs="+", choices=sorted(LOGS), default=list(LOGS))
    parser.add_argument("--particles", type=int, default=100)
    parser.add_argument("--max-scans", type=int, help="use only the first N scans of each log")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    parser.add_argument(
        "--cache",
        type=Path,
        default=Path(tempfile.gettempdir()) / "uav_envs_slam_figures",
        help="where the runs' poses and maps are kept (outside the repository)",
    )
    parser.add_argument("--replot", action="store_true", help="only redraw the figures from the cache")
    args = parser.parse_args(argv)
    error = missing_logs(args.logs)
    if error is not None:
        print(error, file=sys.stderr)
        return 2
    results_path = args.out / "slam_real_logs.json"
    results = json.loads(results_path.read_text()) if results_path.exists() else {}
    for name in args.logs:
        if not args.replot:
            results[name] = one_log(name, args.particles, args.max_scans, args.cache)
        r = results[name]
        title = f"{name}: FastSLAM, {r['particles']} particles, ICP prior ({r['scans']} scans)"
        r["png_bytes"] = plot_log(name, args.max_scans, args.cache, args.out, title)
        results_path.write_text(json.dumps(results, indent=2, default=float) + "\n")
    head = ["log", "scans", "RPE 1 m [m]", "ICP's RPE 1 m [m]", "raw odometry's [m]", "drift [m/m]"]
    head += ["rigid-fit RMSE [m]", "ms a scan (SLAM + features)"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    nan = float("nan")
    for name, r in results.items():
        fs, icp, odo = (r.get(k, {}) for k in ("fastslam", "icp", "odometry"))
        cells = [name, str(r["scans"])]
        cells.append(f"{fs.get('rpe_short_mean', nan):.3f} +- {fs.get('rpe_short_std', nan):.3f}")
        cells.append(f"{icp.get('rpe_short_mean', nan):.3f} (drift {icp.get('drift_per_metre', nan):.3f})")
        cells.append(f"{odo.get('rpe_short_mean', nan):.3f}" if odo else "-")
        cells.append(f"{fs.get('drift_per_metre', nan):.3f}")
        cells.append(f"{r.get('rigid_fit_rmse', nan):.2f}")
        cells.append(f"{r['slam_ms_per_scan']:.0f} + {r['features_ms_per_scan']:.0f}")
        print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
