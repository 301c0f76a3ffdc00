"""Command-line entry point of the benchmarks: ``uav-bench`` or ``python -m bench``.

Prints, for this machine, the median cost in milliseconds of each measured operation (a laser
scan for both presets and both ray casters, a camera frame at two resolutions, a physics step),
and with ``--json PATH`` writes the same figures as one flat JSON object, name to median ms.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import sys
from collections.abc import Callable
from pathlib import Path

#: Modules whose ``benchmarks()`` return ``{name: median_ms}``; each is optional so that a
#: missing optional dependency disables only its own figures.
SUITES = ("bench.world_bench", "bench.camera_bench")


def collect(repeats: int) -> dict[str, float]:
    """Run every suite and merge their figures.

    Args:
        repeats: Number of timed repeats each median is taken over.

    Returns:
        Mapping of benchmark name to median milliseconds.
    """
    results: dict[str, float] = {}
    for name in SUITES:
        module = importlib.import_module(name)
        run: Callable[..., dict[str, float]] = module.benchmarks
        results.update(run(repeats=repeats))
    return results


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run the benchmarks, print a table and optionally write JSON."""
    parser = argparse.ArgumentParser(prog="uav-bench", description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write the figures as flat JSON")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats per median (default 7)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, got {args.repeats}")
    results = collect(args.repeats)
    print(
        f"# uav-envs benchmarks on {platform.node()} ({platform.processor() or platform.machine()}), "
        f"Python {platform.python_version()}; medians of {args.repeats} repeats"
    )
    width = max(len(k) for k in results)
    for key, value in results.items():
        print(f"{key:<{width}}  {value:10.4f} ms")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
