"""Command-line entry point of the benchmarks: ``uav-bench`` or ``python -m bench``.

Prints, for this machine, the median cost in milliseconds of each measured operation (a laser
scan for both presets and both ray casters, a camera frame at two resolutions, a physics step),
and with ``--json PATH`` writes the same figures as one flat JSON object, name to median. Names
ending in ``_ms`` are milliseconds; the environment figures are steps per second (``_steps_per_s``)
and throughput ratios (``_speedup``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import sys
from collections.abc import Callable
from pathlib import Path

from baselines.cli import check_output_path

#: Modules whose ``benchmarks(repeats=)`` return ``{name: median}`` (see the module docstring for
#: the units).
SUITES = (
    "bench.world_bench",
    "bench.camera_bench",
    "bench.maps_bench",
    "bench.env_bench",
    "bench.vector_bench",
    "bench.vo_bench",
    "bench.slam_bench",
    "bench.features_bench",
    "bench.icp_bench",
    "bench.wrappers_bench",
    "bench.localization_bench",
    "bench.ray_bench",
    "bench.pyflyt_bench",
)


def collect(repeats: int, suites: tuple[str, ...] = SUITES) -> dict[str, float]:
    """Run the given suites and merge their figures.

    Args:
        repeats: Number of timed repeats each median is taken over.
        suites: Module names of the suites to run (default: all of :data:`SUITES`).

    Returns:
        Mapping of benchmark name to its median (milliseconds for names ending in ``_ms``; steps
        per second or ratios otherwise).
    """
    results: dict[str, float] = {}
    for name in suites:
        module = importlib.import_module(name)
        run: Callable[..., dict[str, float]] = module.benchmarks
        results.update(run(repeats=repeats))
    return results


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run the benchmarks, print a table and optionally write JSON.

    Returns:
        0, or 2 for bad input (one line on stderr, before any suite runs).
    """
    parser = argparse.ArgumentParser(prog="uav-bench", description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write the figures as flat JSON")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats per median (default 7)")
    short = [name.removeprefix("bench.").removesuffix("_bench") for name in SUITES]
    parser.add_argument(
        "--suite",
        action="append",
        choices=short,
        help="run only this suite (repeatable; default: all)",
    )
    args = parser.parse_args(argv)
    try:
        if args.repeats < 1:
            raise ValueError(f"--repeats must be at least 1, got {args.repeats}")
        if args.json is not None:
            check_output_path("--json", args.json)
    except ValueError as exc:
        print(f"uav-bench: error: {exc}", file=sys.stderr)
        return 2
    chosen = tuple(f"bench.{name}_bench" for name in args.suite) if args.suite else SUITES
    results = collect(args.repeats, chosen)
    print(
        f"# uav-envs benchmarks on {platform.node()} ({platform.processor() or platform.machine()}), "
        f"Python {platform.python_version()}; medians of {args.repeats} repeats"
    )
    width = max(len(k) for k in results)
    for key, value in results.items():
        unit = "ms" if key.endswith("_ms") else ""
        print(f"{key:<{width}}  {value:12.4f} {unit}".rstrip())
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
