"""Print the README's table of baseline figures, produced by the evaluation tool.

Runs :func:`baselines.evaluate.evaluate` for the thesis agent of every registered hover,
wall-following and waypoint environment (sensor noise on, gusts of 0.3 m/s), one episode per
seed, and prints one markdown row per environment and agent with the mean over the seeds and the
worst seed, next to the thesis's flight-test targets. A target holds when it holds on every seed:
read the worst-seed columns. The hover and wall-following rows fly seeds 0-9, the waypoint rows
seeds 0-2. Episodes run in parallel processes::

    python docs/make_baseline_table.py               # the README's table (long: full laps, 10 seeds)
    python docs/make_baseline_table.py --quick       # seeds 0-1, 10 s each, to check the script
    python docs/make_baseline_table.py --seeds 3 --only WallFollow --jobs 2

The figure of each row is the wall-distance error for wall following (the distance to the nearest
wall face minus 1.4 m, outside the corner margins: :func:`baselines.metrics.wall_distance_errors`)
and the horizontal position error otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

from tqdm import tqdm


@dataclass(frozen=True)
class Run:
    """One row of the table.

    Attributes:
        env_id: Registered environment id.
        agent: Agent name (``uav-evaluate --list-agents``).
        seeds: Number of seeds, from 0, one episode each.
        duration: Episode length [s], or ``None`` for the environment's own limit.
        target: The thesis's target, as text.
    """

    env_id: str
    agent: str
    seeds: int
    duration: float | None
    target: str


RUNS: tuple[Run, ...] = (
    Run("uav_envs/CoaxialHover-v0", "coaxial-hover-sensors", 10, 60.0, "RMS <= 0.15 m, max <= 0.35 m"),
    Run("uav_envs/CoaxialHover-v0", "coaxial-hover-oracle", 10, 60.0, "(control alone)"),
    Run("uav_envs/QuadHover-v0", "quadrotor-hover-sensors", 10, 60.0, "RMS <= 0.10 m"),
    Run("uav_envs/QuadHover-v0", "quadrotor-hover-oracle", 10, 60.0, "(control alone)"),
    Run("uav_envs/QuadWaypoints-v0", "quadrotor-waypoints-oracle", 3, None, "RMS <= 0.20 m"),
    Run("uav_envs/CoaxialWaypoints-v0", "coaxial-waypoints-oracle", 3, None, ""),
    Run("uav_envs/CoaxialWallFollow-v0", "coaxial-wallfollow-sensors", 10, None, "wall RMS <= 0.15 m"),
    Run("uav_envs/QuadWallFollow-v0", "quadrotor-wallfollow-sensors", 10, None, "wall RMS <= 0.15 m"),
    Run("uav_envs/QuadNavigate-v0", "quadrotor-navigate-sensors", 10, None, "reach the goal"),
    Run("uav_envs/CoaxialNavigate-v0", "coaxial-navigate-sensors", 10, None, "reach the goal"),
    Run("uav_envs/QuadSAFMC-v0", "quadrotor-safmc-sensors", 10, None, "payload on the 0.5 m mat (9.4)"),
)

#: Gust intensity of every run [m/s].
WIND = 0.3


def fly(env_id: str, agent: str, seed: int, duration: float | None) -> dict[str, Any]:
    """One episode's metrics (run in a worker process)."""
    from baselines.evaluate import evaluate

    report, *_ = evaluate(env_id, agent, 1, seed=seed, duration=duration, env_kwargs={"wind": WIND})
    episode = dict(report["episodes"][0])
    episode["measures"] = report["measures"]
    return episode


def figure_key(run: Run) -> str:
    """The error that the row's target is about."""
    if "WallFollow" in run.env_id:
        return "rms_wall_distance_error_m"
    if "SAFMC" in run.env_id:
        return "drop_error_m"  # the payload's distance from the target; no RMS
    return "rms_position_error_m"  # Navigate has none: its columns stay empty


#: The table's name of each figure.
ERROR_NAMES = {
    "rms_wall_distance_error_m": "wall distance",
    "drop_error_m": "payload drop",
    "rms_position_error_m": "position",
}


def _f(value: float, fmt: str = "{:.3f}") -> str:
    return "" if value is None or not math.isfinite(value) else fmt.format(value)


def row(run: Run, episodes: list[dict[str, Any]]) -> str:
    """The markdown row of a run from its per-seed episodes."""
    key = figure_key(run)
    episodes = sorted(episodes, key=lambda e: int(e["seed"]))
    figures = [float(e.get(key, math.nan)) for e in episodes]
    finite = [(f, int(e["seed"])) for f, e in zip(figures, episodes, strict=True) if math.isfinite(f)]
    worst, worst_seed = max(finite) if finite else (math.nan, -1)
    mean = sum(f for f, _ in finite) / len(finite) if finite else math.nan
    max_key = key.replace("rms_", "max_")
    worst_max = max((float(e.get(max_key, math.nan)) for e in episodes), default=math.nan)
    speeds = [float(e["mean_speed_mps"]) for e in episodes if math.isfinite(float(e["mean_speed_mps"]))]
    speed = sum(speeds) / len(speeds) if speeds else math.nan
    successes = sum(bool(e["success"]) for e in episodes)
    collisions = [int(e["seed"]) for e in episodes if e["collision"]]
    worst_text = f"{_f(worst)} (seed {worst_seed})" if finite else ""
    seeds = f"0-{len(episodes) - 1}" if len(episodes) > 1 else "0"
    crashed = f"{len(collisions)} ({', '.join(map(str, collisions))})" if collisions else "0"
    return (
        f"| `{run.env_id.removeprefix('uav_envs/')}` | `{run.agent}` | {episodes[0]['measures']} | {seeds} "
        f"| {ERROR_NAMES[key]} | {_f(mean)} "
        f"| {worst_text} | {_f(worst_max)} | {_f(speed, '{:.2f}')} "
        f"| {successes}/{len(episodes)} | {crashed} | {run.target} |"
    )


HEADER = (
    "| environment | agent | measures | seeds | error | RMS mean [m] | RMS worst seed [m] | max [m] "
    "| mean speed [m/s] | success | collisions (seeds) | thesis target |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|"
)


def main(argv: list[str] | None = None) -> int:
    """Run the evaluations and print the markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="seeds 0-1, one 10 s episode each")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per row (default: each row's own)")
    parser.add_argument("--duration", type=float, default=None, help="episode length [s] of every row")
    parser.add_argument("--only", default="", help="only the rows whose environment id contains this")
    parser.add_argument("--jobs", type=int, default=2, help="parallel worker processes (default 2)")
    args = parser.parse_args(argv)
    if args.quick:
        args.seeds, args.duration = args.seeds or 2, args.duration or 10.0
    if (args.seeds is not None and args.seeds < 1) or args.jobs < 1:
        parser.error("--seeds and --jobs must be at least 1")
    runs = [r for r in RUNS if args.only in r.env_id]
    if not runs:
        parser.error(f"no row's environment id contains {args.only!r}")
    jobs = [
        (i, seed, args.duration if args.duration is not None else r.duration)
        for i, r in enumerate(runs)
        for seed in range(args.seeds if args.seeds is not None else r.seeds)
    ]
    results: dict[int, list[dict[str, Any]]] = {i: [] for i in range(len(runs))}
    started = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(fly, runs[i].env_id, runs[i].agent, seed, d): i for i, seed, d in jobs}
        for future in tqdm(as_completed(futures), total=len(futures), desc="episodes", file=sys.stderr):
            results[futures[future]].append(future.result())
    print(HEADER)
    for i, r in enumerate(runs):
        print(row(r, results[i]))
    print(
        f"\n({time.perf_counter() - started:.0f} s on {args.jobs} processes, wind {WIND} m/s, "
        "one episode a seed)",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
