"""KF, EKF and UKF SLAM on the real logs (Intel, ACES, FR079) beside FastSLAM, for ``docs/slam.md``.

Runs :func:`baselines.slam.__main__.run_point_on_log` (the settings of ``python -m baselines.slam
--method kf|ekf|ukf``: the scans' corners as point landmarks, ICP laser odometry as the motion,
JCBB) on each log in ``../shared/datasets``, ICP computed once per log and kept in ``--cache`` (a
temporary folder). Each filter has a time budget (``--max-seconds``, its own predict + update
time, features excluded): a filter that passes it stops there and is scored over the scans it
ran (the UKF's O(N^3) steps on a map of hundreds of corners). The scores (``evo``, as the command
line prints them) go to ``docs/figures/slam_filters_real_logs.json`` and a Markdown table on
stdout, with FastSLAM's row from ``docs/figures/slam_real_logs.json``
(``docs/make_slam_figures.py``) where it is there.

``python docs/make_slam_real_table.py [--logs intel aces fr079] [--methods kf ekf ukf]
[--max-seconds 300] [--max-scans N] [--table-only]`` (``--table-only`` prints the table of the
kept JSON without running).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from make_slam_figures import LOGS, ROOT, missing_logs, read_real_log  # this folder's FastSLAM script


def icp_poses(name: str, log: object, cache: Path) -> np.ndarray:
    """The ICP prior of a log, from ``cache`` when it was computed before for as many scans."""
    from baselines.slam.__main__ import icp_prior

    path = cache / f"icp_{name}_{len(log)}.npy"  # type: ignore[arg-type]
    if path.exists():
        return np.asarray(np.load(path), dtype=np.float64)
    t0 = time.perf_counter()
    poses = icp_prior(log)  # type: ignore[arg-type]
    print(f"{name}: ICP {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    cache.mkdir(parents=True, exist_ok=True)
    np.save(path, poses)
    return poses


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, run the filters on the logs, write the JSON; print the table."""
    from tqdm import tqdm

    from baselines.slam.__main__ import point_run_report, run_point_on_log

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", nargs="+", choices=sorted(LOGS), default=list(LOGS))
    parser.add_argument("--methods", nargs="+", choices=("kf", "ekf", "ukf"), default=["kf", "ekf", "ukf"])
    parser.add_argument("--max-seconds", type=float, default=300.0, help="time budget of one filter run [s]")
    parser.add_argument("--max-scans", type=int, help="use only the first N scans of each log")
    parser.add_argument("--table-only", action="store_true", help="only print the table of the kept JSON")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    parser.add_argument(
        "--cache", type=Path, default=Path(tempfile.gettempdir()) / "uav_envs_slam_figures", help="ICP runs"
    )
    args = parser.parse_args(argv)
    error = missing_logs(args.logs)
    if error is not None:
        print(error, file=sys.stderr)
        return 2
    results_path = args.out / "slam_filters_real_logs.json"
    results = json.loads(results_path.read_text()) if results_path.exists() else {}
    for name in [] if args.table_only else args.logs:
        log = read_real_log(name, args.max_scans)
        icp = icp_poses(name, log, args.cache)
        for method in args.methods:
            t0 = time.perf_counter()
            with tqdm(total=len(log), desc=f"{name} {method}", unit="scan", mininterval=2.0) as bar:
                run, priors = run_point_on_log(
                    log,
                    method,
                    "icp",
                    progress=lambda done, total: bar.update(1),
                    prior_poses=icp,
                    max_seconds=args.max_seconds,
                )
            report = point_run_report(run, log, priors, method, "icp")
            report["wall_s"] = time.perf_counter() - t0
            report["load_average"] = list(os.getloadavg())
            results.setdefault(name, {})[method] = report
            args.out.mkdir(parents=True, exist_ok=True)
            results_path.write_text(json.dumps(results, indent=2, default=float) + "\n")
    fast_path = args.out / "slam_real_logs.json"
    fast = json.loads(fast_path.read_text()) if fast_path.exists() else {}
    head = ["log", "method", "scans run", "RPE 1 m [m]", "ICP's RPE 1 m [m]", "drift [m/m]", "ICP's drift"]
    head += ["APE RMSE [m]", "ICP's APE [m]"]
    head += ["map corners", "filter ms a scan: mean / max", "features [ms]"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    nan = float("nan")
    for name in results:
        rows: list[tuple[str, dict[str, object]]] = []
        if name in fast:
            rows.append(("fastslam", fast[name]))
        rows.extend(sorted(results[name].items(), key=lambda kv: ("kf", "ekf", "ukf").index(kv[0])))
        for method, r in rows:
            est = r.get(method, {})
            icp_s = r.get("icp", {})
            assert isinstance(est, dict) and isinstance(icp_s, dict)
            ran = r.get("scans_run", r["scans"])
            label = (
                f"FastSLAM ({r.get('particles', '?')} particles)" if method == "fastslam" else method.upper()
            )
            cells = [name, label]
            cells.append(f"{ran} of {r['scans']}")
            cells.append(f"{est.get('rpe_short_mean', nan):.3f} +- {est.get('rpe_short_std', nan):.3f}")
            cells.append(f"{icp_s.get('rpe_short_mean', nan):.3f}")
            cells.append(f"{est.get('drift_per_metre', nan):.3f}")
            cells.append(f"{icp_s.get('drift_per_metre', nan):.3f}")
            cells.append(f"{est.get('ape_rmse', nan):.2f}")
            cells.append(f"{icp_s.get('ape_rmse', nan):.2f}")
            cells.append(str(r.get("map_corners", "-")))
            worst = r.get("slam_max_ms_per_scan")
            cells.append(f"{r['slam_ms_per_scan']:.1f}" + ("" if worst is None else f" / {worst:.0f}"))
            cells.append(f"{r['features_ms_per_scan']:.1f}")
            print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
