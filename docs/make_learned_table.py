"""The learned-against-classical table of docs/training.md from ``uav-evaluate --json`` files.

Each file is one agent on one environment (a classical agent by name, or a saved policy as
``sb3:PATH.zip``), written by ``uav-evaluate ... --episodes 10 --seed 1000 --json FILE``. The
table has one row per file, in the order given, with the same figures for every agent: the
success rate, the pooled RMS and the largest position error after the settling time (hover: the
horizontal distance to the hover point; waypoints: the distance to the waypoint path), the
collision rate, the mean return, the plan (``--env-kwargs`` ``floor_plan``, or the
environment's default) and the mean episode duration. Nothing is flown here::

    python docs/make_learned_table.py runs/eval/hover_ppo_s0.json runs/eval/hover_oracle.json ...
    python docs/make_learned_table.py --label "PPO seed 0=runs/eval/hover_ppo_s0.json" ...

A file that is missing or lacks the summary is an error naming it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

HEADER = (
    "| environment | plan | agent | measures | episodes (seeds) | success | RMS error [m] | max error [m] "
    "| collisions | return (mean) | duration (mean) [s] |"
)


def _fmt(value: Any, digits: int = 3) -> str:
    """A number with ``digits`` decimals, ``-`` for a missing or non-finite one."""
    if not isinstance(value, int | float) or not math.isfinite(float(value)):
        return "-"
    return f"{float(value):.{digits}f}"


def row(report: dict[str, Any], label: str | None = None) -> str:
    """One Markdown row of a ``uav-evaluate --json`` report.

    Args:
        report: the parsed JSON (keys ``env_id``, ``agent``, ``episodes``, ``summary``).
        label: the agent column's text; the report's agent name when ``None``.

    Returns:
        The row, without a trailing newline.

    Raises:
        KeyError: if the report lacks ``env_id``, ``agent``, ``episodes`` or ``summary``.
    """
    s = report["summary"]
    eps = report["episodes"]
    seeds = [int(e["seed"]) for e in eps if "seed" in e]
    seed_text = f"{len(eps)} ({min(seeds)}-{max(seeds)})" if seeds else str(len(eps))
    agent = label or str(report["agent"])
    env = str(report["env_id"]).removeprefix("uav_envs/")
    plan = (report.get("env_kwargs") or {}).get("floor_plan")
    plan_text = "default" if plan is None else Path(str(plan)).stem
    n = len(eps)
    success = f"{round(float(s['success_rate']) * n)}/{n}"
    collisions = f"{round(float(s['collision_rate']) * n)}/{n}"
    return (
        f"| {env} | {plan_text} | {agent} | {report.get('measures', '-')} | {seed_text} | {success} | "
        f"{_fmt(s.get('rms_position_error_m'))} | {_fmt(s.get('max_position_error_m'))} | {collisions} | "
        f"{_fmt(s.get('return'), 2)} | {_fmt(s.get('duration_s'), 1)} |"
    )


def main(argv: list[str] | None = None) -> int:
    """Print the table; ``--help`` for the options."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", help="uav-evaluate --json files, one row each")
    ap.add_argument(
        "--label", action="append", default=[], metavar="TEXT=FILE", help="a row with its own agent text"
    )
    args = ap.parse_args(argv)
    items: list[tuple[str | None, str]] = [(None, f) for f in args.files]
    for spec in args.label:
        text, sep, path = spec.rpartition("=")
        if not sep or not text:
            print(f"make_learned_table: error: --label needs TEXT=FILE, got {spec!r}", file=sys.stderr)
            return 2
        items.append((text, path))
    if not items:
        print("make_learned_table: error: give at least one JSON file", file=sys.stderr)
        return 2
    lines = [HEADER, "|" + "---|" * HEADER.count(" | ") + "---|"]
    for label, path in items:
        try:
            report = json.loads(Path(path).read_text())
            lines.append(row(report, label))
        except (OSError, json.JSONDecodeError, KeyError, ValueError) as exc:
            print(f"make_learned_table: error: {path}: {exc!r}", file=sys.stderr)
            return 2
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
