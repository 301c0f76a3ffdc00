"""Print the README's table of baseline figures, produced by the evaluation tool.

Runs :func:`baselines.evaluate.evaluate` for the thesis agent of every registered hover,
wall-following and waypoint environment (sensor noise on, gusts of 0.3 m/s), and prints one
markdown row per run with the summary metrics, next to the thesis's flight-test targets::

    python docs/make_baseline_table.py            # about two minutes on two cores
    python docs/make_baseline_table.py --quick    # one short episode each, to check the script
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from tqdm import tqdm

from baselines.evaluate import evaluate

#: (env id, agent, episodes, duration [s] or None for the env's own limit, target text).
RUNS: tuple[tuple[str, str, int, float | None, str], ...] = (
    ("uav_envs/CoaxialHover-v0", "coaxial-hover-sensors", 3, 60.0, "RMS <= 0.15 m, max <= 0.35 m"),
    ("uav_envs/CoaxialHover-v0", "coaxial-hover-oracle", 3, 60.0, "(control alone)"),
    ("uav_envs/QuadHover-v0", "quadrotor-hover-sensors", 3, 60.0, "RMS <= 0.10 m"),
    ("uav_envs/QuadHover-v0", "quadrotor-hover-oracle", 3, 60.0, "(control alone)"),
    ("uav_envs/QuadWaypoints-v0", "quadrotor-waypoints-oracle", 3, None, "RMS <= 0.20 m"),
    ("uav_envs/CoaxialWaypoints-v0", "coaxial-waypoints-oracle", 3, None, ""),
    ("uav_envs/CoaxialWallFollow-v0", "coaxial-wallfollow-sensors", 1, None, "wall RMS <= 0.15 m"),
    ("uav_envs/QuadWallFollow-v0", "quadrotor-wallfollow-sensors", 1, None, "a lap, no collision"),
)

#: Gust intensity of every run [m/s].
WIND = 0.3


def _metric(summary: dict[str, Any], key: str, fmt: str = "{:.3f}") -> str:
    value = summary.get(key)
    return "" if value is None else fmt.format(value)


def main(argv: list[str] | None = None) -> int:
    """Run the evaluations and print the markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one 10 s episode per run")
    args = parser.parse_args(argv)
    rows = [
        "| environment | agent | measures | episodes | RMS error [m] | max error [m] | wall-distance RMS [m] "
        "| mean speed [m/s] | success | collision | thesis target |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    started = time.perf_counter()
    for env_id, agent, episodes, duration, target in tqdm(RUNS, desc="evaluations", file=sys.stderr):
        if args.quick:
            episodes, duration = 1, 10.0
        report, *_ = evaluate(env_id, agent, episodes, seed=0, duration=duration, env_kwargs={"wind": WIND})
        s = report["summary"]
        rows.append(
            f"| `{env_id.removeprefix('uav_envs/')}` | `{agent}` | {report['measures']} | {episodes} "
            f"| {_metric(s, 'rms_position_error_m')} | {_metric(s, 'max_position_error_m')} "
            f"| {_metric(s, 'rms_wall_distance_error_m')} | {_metric(s, 'mean_speed_mps', '{:.2f}')} "
            f"| {_metric(s, 'success_rate', '{:.0%}')} | {_metric(s, 'collision_rate', '{:.0%}')} "
            f"| {target} |"
        )
    print("\n".join(rows))
    print(f"\n({time.perf_counter() - started:.0f} s, wind {WIND} m/s, seeds from 0)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
