"""How close the map-closed command wrapper's estimate stays to the truth, flight by flight.

Flies :class:`baselines.wrappers.EstimatedVelocityCommand` with ``state="map"`` (the known-map
localization estimate the outer loop closes on) on an environment for a range of seeds, under a
scripted command, and compares the estimate the wrapper flies on with the ground truth
``info["state"]`` of the same step (read here only to score; the wrapper never sees it). Prints
per flight and per environment:

- the horizontal position error [m]: the median over the flight's steps (each flight's median),
  the median of those over the seeds, the worst flight's median and the largest error of any step;
- the height error's median [m] (the barometer's, which the localization does not correct);
- the crashes (``collision``, ``out_of_bounds`` or a ``crash_reason``), with the step.

Commands: ``zero`` (hold where the episode starts), ``forward`` (0.3 m/s forward in the heading
frame for 3 s, then zero) and ``random`` (a new random velocity and yaw rate every 0.5 s, see
:data:`COMMANDS`). ``--oracle`` flies the same actions on the true state as well
(``OracleVelocityCommand``), so that a crash of the command itself (into a wall ahead) can be told
from one the estimate caused; ``--config NAME`` swaps the estimator settings for a comparison.

Usage (any tree: it only uses the wrapper's public constructor and its last state)::

    python -m bench.map_command_accuracy --env CoaxialNavigate-v0 --env QuadNavigate-v0 \\
        --seeds 0-9 --steps 500 --command zero --command forward --json out.json

To measure another commit, run it from a worktree of that commit with ``PYTHONPATH`` pointing at
the worktree (``git worktree add /tmp/wt <commit>``, then
``PYTHONPATH=/tmp/wt python /path/to/bench/map_command_accuracy.py ...``).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: Scripted commands: name -> (forward speed [m/s], seconds it lasts), zero afterwards. ``random``
#: is a new command every :data:`RANDOM_HOLD` steps, uniform in +-:data:`RANDOM_SPAN` of the
#: action range (forward, right, yaw rate; no climb), drawn from the flight's seed: roughly what an
#: untrained policy sends.
COMMANDS: dict[str, tuple[float, float]] = {"zero": (0.0, 0.0), "forward": (0.3, 3.0), "random": (0.0, 0.0)}
RANDOM_HOLD = 25
RANDOM_SPAN = np.array([0.6, 0.6, 0.0, 0.5])


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if "-" in part:
            lo, hi = (int(v) for v in part.split("-", 1))
            if hi < lo:
                raise argparse.ArgumentTypeError(f"seed range {part!r} runs backwards")
            out.extend(range(lo, hi + 1))
        elif part:
            out.append(int(part))
    if not out:
        raise argparse.ArgumentTypeError(f"no seeds in {text!r}")
    return out


def actions(command: str, seed: int, steps: int, dt: float, max_speed: float) -> np.ndarray:
    """The command's actions, shape ``(steps, 4)``, float32 (fractions of the wrapper's limits)."""
    if command not in COMMANDS:
        raise ValueError(f"unknown command {command!r}; known: {sorted(COMMANDS)}")
    out = np.zeros((steps, 4), np.float32)
    if command == "random":
        rng = np.random.default_rng(seed)
        for k0 in range(0, steps, RANDOM_HOLD):
            out[k0 : k0 + RANDOM_HOLD] = rng.uniform(-1.0, 1.0, 4) * RANDOM_SPAN
        return out
    speed, duration = COMMANDS[command]
    if speed > max_speed:
        raise ValueError(f"the {command!r} command's {speed} m/s exceeds max_speed {max_speed}")
    out[: round(duration / dt), 0] = speed / max_speed
    return out


def _crash(info: dict[str, Any]) -> str:
    if info.get("collision") or info.get("out_of_bounds") or info.get("crash_reason"):
        return str(info.get("crash_reason") or ("collision" if info.get("collision") else "out of bounds"))
    return ""


def fly(
    env_id: str,
    seed: int,
    steps: int,
    command: str,
    max_speed: float,
    config: str | None = None,
    oracle: bool = False,
) -> dict[str, Any]:
    """One flight through the map-closed velocity command; the estimate's error against the truth.

    Args:
        env_id: Registered id without the ``uav_envs/`` prefix.
        seed: Reset seed (and the ``random`` command's).
        steps: Control steps to fly (fewer if the episode ends).
        command: A key of :data:`COMMANDS`.
        max_speed: ``max_speed`` of the wrapper [m/s] (the commands are fractions of it).
        config: ``None`` flies the wrapper as it is; else the name of a
            :class:`~baselines.agents.navigate_sensors.MapEstimatorConfig` of
            :mod:`baselines.agents.navigate_sensors` (``AHRS_CONFIG``, ``NAVIGATE_AHRS_CONFIG``)
            whose settings replace the wrapper's (for comparisons).
        oracle: Also fly the same actions through ``OracleVelocityCommand`` (the true state) and
            report whether that flight crashed too (a crash of both is the command's).

    Returns:
        ``seed``, ``steps`` flown, ``median``, ``max`` (horizontal error [m]), ``height_median`` [m],
        ``crash`` (the step of a crash, or ``None``), ``reason``, ``oracle_crash`` (the oracle
        flight's crash step, ``None`` without one or without ``oracle``) and ``seconds`` (wall time).
    """
    import gymnasium

    import uav_envs  # noqa: F401  (registers the ids)
    from baselines.agents import navigate_sensors
    from baselines.wrappers import EstimatedVelocityCommand, OracleVelocityCommand

    env = EstimatedVelocityCommand(
        gymnasium.make(f"uav_envs/{env_id}"), state="map", frame="heading", max_speed=max_speed
    )
    if config is not None:
        settings = getattr(navigate_sensors, config)
        if not isinstance(settings, navigate_sensors.MapEstimatorConfig):
            raise ValueError(f"{config!r} is not a MapEstimatorConfig of baselines.agents.navigate_sensors")
        source = env._source  # the map source builds its estimator at each reset with this
        source.build = lambda e: navigate_sensors.map_estimator(e, settings)  # type: ignore[union-attr]
    t0 = time.perf_counter()
    _, info = env.reset(seed=seed)
    plan = actions(command, seed, steps, float(env.dt), max_speed)
    horizontal: list[float] = []
    height: list[float] = []
    crash: int | None = None
    reason = ""
    for k in range(steps):
        _, _, terminated, truncated, info = env.step(plan[k])
        est = env._state  # the state the outer loop flew on (the wrapper's last estimate)
        assert est is not None
        truth = info["state"]["position"]
        e = np.asarray(est["position"], dtype=np.float64) - np.asarray(truth, dtype=np.float64)
        horizontal.append(math.hypot(float(e[0]), float(e[1])))
        height.append(abs(float(e[2])))
        if _crash(info):
            crash, reason = k, _crash(info)
        if terminated or truncated:
            break
    seconds = time.perf_counter() - t0
    env.close()
    oracle_crash: int | None = None
    if oracle:
        inner = gymnasium.make(f"uav_envs/{env_id}")
        ref = OracleVelocityCommand(inner, frame="heading", max_speed=max_speed)
        ref.reset(seed=seed)
        for k in range(steps):
            _, _, terminated, truncated, info = ref.step(plan[k])
            if _crash(info):
                oracle_crash = k
            if terminated or truncated:
                break
        ref.close()
    return {
        "seed": seed,
        "steps": len(horizontal),
        "median": float(np.median(horizontal)),
        "max": float(np.max(horizontal)),
        "height_median": float(np.median(height)),
        "crash": crash,
        "reason": reason,
        "oracle_crash": oracle_crash,
        "seconds": seconds,
    }


def summarise(flights: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Median of the flights' medians, worst flight median, largest step error [m], crashes."""
    medians = [f["median"] for f in flights]
    worst = max(flights, key=lambda f: f["median"])
    return {
        "flights": len(flights),
        "median_of_medians": statistics.median(medians),
        "worst_median": worst["median"],
        "worst_median_seed": worst["seed"],
        "worst_step": max(f["max"] for f in flights),
        "height_median": statistics.median(f["height_median"] for f in flights),
        "crashes": [f"{f['seed']}@{f['crash']}" for f in flights if f["crash"] is not None],
        "oracle_crashes": [
            f"{f['seed']}@{f['oracle_crash']}" for f in flights if f.get("oracle_crash") is not None
        ],
    }


def _commit() -> str:
    try:
        import baselines

        root = Path(baselines.__file__).resolve().parents[1]
        cmd = ["git", "-C", str(root), "describe", "--always", "--dirty"]
        out = subprocess.run(cmd, capture_output=True, text=True, check=False)
        return out.stdout.strip() or "unknown"
    except Exception:  # a label only
        return "unknown"


def main(argv: Sequence[str] | None = None) -> int:
    """Command line; returns the exit status."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--env",
        action="append",
        help="environment id without 'uav_envs/' (repeat; default CoaxialNavigate-v0 and QuadNavigate-v0)",
    )
    p.add_argument("--seeds", type=_seeds, default=_seeds("0-9"), help="e.g. 0-9 or 0,3,5 (default 0-9)")
    p.add_argument("--steps", type=int, default=500, help="control steps per flight (default 500)")
    p.add_argument(
        "--command",
        action="append",
        choices=sorted(COMMANDS),
        help="scripted command (repeat; default zero and forward)",
    )
    p.add_argument("--max-speed", type=float, default=0.5, help="the wrapper's max_speed [m/s] (default 0.5)")
    p.add_argument(
        "--config",
        help="replace the wrapper's estimator settings by this MapEstimatorConfig of "
        "baselines.agents.navigate_sensors (e.g. AHRS_CONFIG), for comparisons",
    )
    p.add_argument(
        "--oracle", action="store_true", help="also fly each command on the true state, to tell its crashes"
    )
    p.add_argument("--json", type=Path, help="write every flight and the summaries here")
    args = p.parse_args(argv)
    if args.steps < 1:
        p.error(f"--steps must be >= 1, got {args.steps}")
    envs = args.env or ["CoaxialNavigate-v0", "QuadNavigate-v0"]
    commands = args.command or ["zero", "forward"]
    commit = _commit()
    runs = f"{len(envs)} env(s) x {len(commands)} command(s) x {len(args.seeds)} seeds"
    settings = args.config or "the wrapper's own"
    print(f"# tree at {commit}; {runs}; estimator settings: {settings}", flush=True)
    results: dict[str, Any] = {"commit": commit, "steps": args.steps, "config": args.config, "runs": {}}
    for env_id in envs:
        for command in commands:
            flights = []
            for seed in args.seeds:
                f = fly(env_id, seed, args.steps, command, args.max_speed, args.config, args.oracle)
                flights.append(f)
                crash = "" if f["crash"] is None else f"  CRASH at step {f['crash']} ({f['reason']})"
                if args.oracle:
                    k = f["oracle_crash"]
                    crash += "" if k is None else f"  oracle crash at step {k}"
                print(
                    f"{env_id} {command} seed {seed}: {f['steps']} steps, median {f['median']:.4f} m, "
                    f"max {f['max']:.3f} m, height {f['height_median']:.3f} m, {f['seconds']:.1f} s{crash}",
                    flush=True,
                )
            s = summarise(flights)
            results["runs"][f"{env_id}/{command}"] = {"summary": s, "flights": flights}
            print(
                f"== {env_id} {command}: median of medians {s['median_of_medians']:.4f} m, worst median "
                f"{s['worst_median']:.4f} m (seed {s['worst_median_seed']}), "
                f"worst step {s['worst_step']:.3f} m, height {s['height_median']:.3f} m, "
                f"crashes {len(s['crashes'])} {s['crashes']}"
                + (f", oracle crashes {s['oracle_crashes']}" if args.oracle else ""),
                flush=True,
            )
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
