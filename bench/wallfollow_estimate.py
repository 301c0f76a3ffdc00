"""The sensor wall followers' estimate against the truth, one episode (a diagnostic, docs/evaluation.md).

Flies ``quadrotor-wallfollow-sensors`` or ``coaxial-wallfollow-sensors`` on one plan of
``bench/wallfollow_variety.py`` and compares, at every control step, the agent's Kalman velocity
and position (its odometry frame: origin and heading of the start) with ``info["state"]`` moved
into that frame, and each scan match's measured displacement since its keyframe with the true
one. Only this script reads the truth; the agent never does::

    python -m bench.wallfollow_estimate --plan generated_4 --airframe coaxial --seed 1 --duration 8
    python -m bench.wallfollow_estimate --plan hall_pillars --agent-set normal_neighbours=7

``--agent-set`` sets a constructor argument of the agent (``WallFollowAgent``), for an A/B of its
settings. :func:`to_odometry_frame` and :func:`error_summary` are pure; :func:`fly` runs the
simulator.
"""

from __future__ import annotations

import argparse
import ast
import math
import sys
from typing import Any

import numpy as np
from numpy.typing import ArrayLike


def to_odometry_frame(xy: ArrayLike, start_xy: ArrayLike, start_yaw: float) -> np.ndarray:
    """Plan-frame ``(x, y)`` [m] (or velocities, with ``start_xy`` zero) into the odometry frame.

    The odometry frame has its origin at ``start_xy`` and its ``x`` axis along ``start_yaw`` [rad].

    Args:
        xy: Points, shape ``(n, 2)`` or ``(2,)``.
        start_xy: The start, shape ``(2,)``.
        start_yaw: The start heading [rad].

    Returns:
        The points in the odometry frame, the shape of ``xy``.
    """
    c, s = math.cos(start_yaw), math.sin(start_yaw)
    d = np.asarray(xy, dtype=np.float64) - np.asarray(start_xy, dtype=np.float64)
    return np.asarray(d @ np.array([[c, -s], [s, c]]))


def error_summary(estimate: ArrayLike, truth: ArrayLike) -> dict[str, float]:
    """RMS and largest norm of ``estimate - truth``, rows ``(n, 2)``; NaN without rows."""
    e = np.asarray(estimate, dtype=np.float64).reshape(-1, 2) - np.asarray(truth, dtype=np.float64).reshape(
        -1, 2
    )
    if e.size == 0:
        return {"rms": math.nan, "max": math.nan}
    n = np.hypot(e[:, 0], e[:, 1])
    return {"rms": float(np.sqrt(np.mean(n**2))), "max": float(np.max(n))}


def fly(
    plan_name: str, airframe: str, seed: int, wind: float, duration: float, settings: dict[str, Any]
) -> dict[str, Any]:
    """One episode; the per-step and per-match errors and samples at whole seconds."""
    import gymnasium

    import uav_envs  # noqa: F401
    from baselines.agents.base import run_agent_step
    from baselines.agents.wall_follow import make_wall_follower
    from baselines.evaluate import agent_env_kwargs
    from bench.wallfollow_variety import AGENTS, plan_with_route

    env_id, agent_name = AGENTS[airframe]
    plan = plan_with_route(plan_name)
    kwargs = agent_env_kwargs(agent_name, {"floor_plan": plan, "wind": wind})
    env = gymnasium.make(env_id, max_episode_steps=max(1, round(duration * 50)), **kwargs)
    agent = make_wall_follower(env, **settings)
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    start_xy = np.asarray(info["state"]["position"][:2], dtype=np.float64)
    start_yaw = float(info["state"]["euler"][2])
    now = {"p": np.zeros(2)}
    key = {"p": np.zeros(2)}
    matches: list[tuple[float, float, float, float]] = []
    new_key, fuse = agent._new_key, agent._fuse

    def spy_key(points: Any) -> None:
        key["p"] = now["p"].copy()
        new_key(points)

    def spy_fuse(measured: Any, *args: Any) -> None:
        d = np.asarray(measured) - agent.key_position
        t = now["p"] - key["p"]
        matches.append((float(d[0]), float(d[1]), float(t[0]), float(t[1])))
        fuse(measured, *args)

    agent._new_key, agent._fuse = spy_key, spy_fuse  # type: ignore[method-assign, assignment]
    rows = []
    while True:
        st = info["state"]
        now["p"] = to_odometry_frame(np.asarray(st["position"][:2]), start_xy, start_yaw)
        tv = to_odometry_frame(np.asarray(st["velocity"][:2]), np.zeros(2), start_yaw)
        rows.append((float(info["t"]), *agent.kf.velocity[:2], *tv, *agent.kf.position[:2], *now["p"]))
        obs, _, terminated, truncated, info = env.step(run_agent_step(agent, obs, info))
        if terminated or truncated:
            break
    env.close()
    r = np.array(rows)
    m = np.array(matches).reshape(-1, 4)
    return {
        "velocity": error_summary(r[:, 1:3], r[:, 3:5]),
        "position": error_summary(r[:, 5:7], r[:, 7:9]),
        "matches": error_summary(m[:, 0:2], m[:, 2:4]),
        "samples": [row for row in r if abs(row[0] - round(row[0])) < 1e-6],
    }


def main(argv: list[str] | None = None) -> int:
    """Run one episode and print its errors; ``--help`` for the options."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--plan", default="generated_4", help="a plan of bench.wallfollow_variety")
    ap.add_argument("--airframe", default="coaxial", choices=["quadrotor", "coaxial"])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--wind", type=float, default=0.0, help="gust level [m/s]")
    ap.add_argument("--duration", type=float, default=8.0, help="episode length [s]")
    ap.add_argument(
        "--agent-set", nargs="*", default=[], metavar="KEY=VALUE", help="agent constructor arguments"
    )
    args = ap.parse_args(argv)
    settings: dict[str, Any] = {}
    for item in args.agent_set:
        k, sep, v = item.partition("=")
        if not sep:
            print(f"--agent-set: expected KEY=VALUE, got {item!r}", file=sys.stderr)
            return 2
        settings[k] = ast.literal_eval(v)
    out = fly(args.plan, args.airframe, args.seed, args.wind, args.duration, settings)
    print("  t [s]  v_est (x, y)   v_true (x, y) [m/s]  p_est (x, y)   p_true (x, y) [m]")
    for row in out["samples"]:
        print(f"{row[0]:6.1f} " + " ".join(f"{x:6.2f}" for x in row[1:]))
    for name in ("velocity", "position", "matches"):
        print(f"{name} error: RMS {out[name]['rms']:.3f}, largest {out[name]['max']:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
