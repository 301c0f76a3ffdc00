"""Wall following on plans nobody tuned it on: both airframes, wind on and off (docs/evaluation.md).

Flies ``quadrotor-wallfollow-sensors`` and ``coaxial-wallfollow-sensors`` on a variety of floor
plans: the packaged ``hall_pillars`` (its own ``wall_follow`` start and ``wall_loop``), the
packaged ``lab_room``, ``corridor`` and ``safmc2013`` (45-degree walls), the hand-written
warehouse (``tests/baselines/plans/warehouse_l.yaml``: a window, a cabinet, a protruding
corner) and office corner (``tests/agents/fixtures/office_corner.yaml``: a door), plans drawn by
:func:`uav_envs.maps.generator.generate_floor_plan` (rooms, doors, pillars, furniture) and by
:func:`~uav_envs.maps.generator.generate_furnished_corner` (doors, windows, cabinets,
45-degree chamfers). A plan without a wall-following route gets one from :func:`wall_loop`: the
boundary of the free space round its start eroded by the set distance (1.4 m), oriented with the
structure on the left, and a start on its longest straight piece.

Per run: whether it collided and when, the distance-to-wall error (the nearest wall face at
flight height minus 1.4 m, outside the corner margins, :func:`baselines.metrics.wall_distance_errors`),
the nearest approach to any solid (cylinders included), and the laser odometry's drift (the
agent's Kalman position, turned into the plan frame by the true start pose, against the truth)::

    python -m bench.wallfollow_variety                        # 30 s episodes, seed 0, wind 0 and 0.5
    python -m bench.wallfollow_variety --duration 60 --seeds 0 1 --json /tmp/wf.json
    python -m bench.wallfollow_variety --plans lab_room safmc2013 --generated 3 --corners 2
    python -m bench.wallfollow_variety --plans --generated-seeds 4 5 7 --furnished 0 1 2 --duration 60
    python -m bench.wallfollow_variety --held-out --winds 0.5 --duration 60   # judged on, never tuned on

``furnished_<seed>`` plans are :func:`~uav_envs.maps.generator.generate_floor_plan` with
:data:`FURNISHED` pieces asked for (crates 0.5-1.2 m, tables, shelves). ``--held-out`` flies the
generated, furnished and corner plans of :data:`HELD_OUT_PLAN_SEEDS` on reset seed
:data:`HELD_OUT_RESET_SEED`: a set kept out of all tuning, flown once a change is chosen. A crash
names the solid nearest to the vehicle, at any height (a crate under the scan plane included).

The scoring (:func:`wall_loop`, :func:`odometry_drift`, :func:`score_run`, :func:`summary_rows`)
is pure; :func:`fly` is the only part that runs the simulator.
"""

from __future__ import annotations

import argparse
import ast
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry import Point

from uav_envs.maps.routes import (  # noqa: F401  (the sweep's route parts, re-exported)
    BOUNDS_MARGIN,
    DISTANCE,
    MIN_STRAIGHT,
    START_BAND,
    START_CLEARANCE,
    RouteError,
    free_space,
    solids_near,
    wall_loop,
    with_wall_loop,
)

ROOT = Path(__file__).resolve().parent.parent
WAREHOUSE = ROOT / "tests" / "baselines" / "plans" / "warehouse_l.yaml"
OFFICE = ROOT / "tests" / "agents" / "fixtures" / "office_corner.yaml"
#: Pieces of furniture (tables, shelves, crates) asked of the generator for ``furnished_<seed>``;
#: those that find no room are left out (typically 3-6 are placed).
FURNISHED = 8
#: Reset and plan seeds kept out of all tuning (``--held-out``): the figures a change is judged
#: by at the end, never looked at while choosing it. (Plan seeds 200-205 on reset seed 3 were
#: the set first and are spent: a check on them led to the climb's limits of 89e0c56.)
HELD_OUT_PLAN_SEEDS = tuple(range(300, 306))
HELD_OUT_RESET_SEED = 4
AGENTS = {
    "quadrotor": ("uav_envs/QuadWallFollow-v0", "quadrotor-wallfollow-sensors"),
    "coaxial": ("uav_envs/CoaxialWallFollow-v0", "coaxial-wallfollow-sensors"),
}


def odometry_drift(
    true_xy: ArrayLike, true_yaw0: float, odometry_xy: ArrayLike, flown: ArrayLike | None = None
) -> dict[str, float]:
    """Drift of an odometry that starts at the true start pose, each sample.

    The odometry frame has its origin at the start and its ``x`` axis along the start heading
    (the wall follower's Kalman filter); turned by ``true_yaw0`` and moved to the true start it
    is compared with the truth.

    Args:
        true_xy: True positions ``(n, 2)`` [m], the first the start.
        true_yaw0: True heading at the start [rad].
        odometry_xy: Odometry positions ``(n, 2)`` [m], its frame.
        flown: Distance flown up to each sample ``(n,)`` [m]; default from ``true_xy``.

    Returns:
        ``final_m`` (error at the end), ``max_m``, ``per_metre`` (the final error over the
        distance flown, NaN under 1 m) and ``flown_m``.
    """
    t = np.asarray(true_xy, dtype=np.float64).reshape(-1, 2)
    o = np.asarray(odometry_xy, dtype=np.float64).reshape(-1, 2)
    if t.shape != o.shape or len(t) == 0:
        raise ValueError(f"true_xy and odometry_xy must have one shape (n, 2), got {t.shape}, {o.shape}")
    c, s = math.cos(true_yaw0), math.sin(true_yaw0)
    mapped = t[0] + o @ np.array([[c, s], [-s, c]])
    err = np.hypot(*(mapped - t).T)
    if flown is None:
        flown = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(t, axis=0).T))])
    f = float(np.asarray(flown, dtype=np.float64).reshape(-1)[-1])
    return {
        "final_m": float(err[-1]),
        "max_m": float(err.max()),
        "per_metre": float(err[-1] / f) if f >= 1.0 else math.nan,
        "flown_m": f,
    }


def score_run(
    t: ArrayLike,
    xy: ArrayLike,
    walls: ArrayLike,
    corners: ArrayLike,
    clearance: ArrayLike,
    collided: bool,
    settle_time: float = 5.0,
    distance: float = DISTANCE,
) -> dict[str, float]:
    """The figures of one run: wall-distance error, nearest approach, time flown.

    Args:
        t: Times [s], shape ``(n,)``.
        xy: True horizontal positions ``(n, 2)`` [m].
        walls: Wall faces at flight height ``(m, 2, 2)`` (:meth:`~uav_envs.maps.FloorPlan.wall_lines`).
        corners: Their corners ``(c, 3)`` (:meth:`~uav_envs.maps.FloorPlan.corners`).
        clearance: Distance to the nearest solid at each sample ``(n,)`` [m].
        collided: Whether the run ended in a crash or out of the bounds.
        settle_time: The wall error counts from this time on [s].
        distance: The set distance [m].

    Returns:
        ``wall_rms_m`` (as ``uav-evaluate``'s ``rms_wall_distance_error_m``: the nearest wall
        face, NaN within the corner margins), ``clear_rms_m`` and ``clear_max_m`` (the nearest
        solid, cylinders and every corner included: on the ideal route, the eroded free space's
        boundary, it is ``distance`` everywhere), ``min_clearance_m``, ``flown_s`` (the time to
        the crash, or the whole run) and ``collision`` (0 or 1); NaN where no sample counts.
    """
    from baselines.metrics import wall_distance_errors

    tt = np.asarray(t, dtype=np.float64).reshape(-1)
    after = tt >= tt[0] + settle_time
    err = wall_distance_errors(np.asarray(xy), np.asarray(walls), np.asarray(corners), distance)
    err = err[after & np.isfinite(err)]
    c = np.asarray(clearance, dtype=np.float64).reshape(-1)
    ce = c[after] - distance
    return {
        "wall_rms_m": float(np.sqrt(np.mean(err**2))) if err.size else math.nan,
        "clear_rms_m": float(np.sqrt(np.mean(ce**2))) if ce.size else math.nan,
        "clear_max_m": float(np.max(np.abs(ce))) if ce.size else math.nan,
        "min_clearance_m": float(np.min(c)),
        "flown_s": float(tt[-1] - tt[0]),
        "collision": 1.0 if collided else 0.0,
    }


def route_rms(t: ArrayLike, xy: ArrayLike, route: Any, settle_time: float = 5.0) -> float:
    """RMS distance [m] of the positions ``xy`` ``(n, 2)`` [m] from the route (a shapely line, the
    task's path), from ``settle_time`` [s] after the first of the times ``t`` ``(n,)`` [s] on; NaN
    where no sample counts. Where a plan's walls are not all the structure the route keeps its
    distance from (a pillar, furniture), it says whether the follower kept to the route, which the
    wall-distance error cannot."""
    tt = np.asarray(t, dtype=np.float64).reshape(-1)
    p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)[tt >= tt[0] + settle_time]
    if len(p) == 0:
        return math.nan
    d = shapely.distance(route, shapely.points(p))
    return float(np.sqrt(np.mean(np.asarray(d) ** 2)))


def summary_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per airframe: runs, collisions, the median and worst clearance and route RMS, the nearest
    approach, the worst drift per metre."""
    out = []
    for airframe in sorted({r["airframe"] for r in rows}):
        rs = [r for r in rows if r["airframe"] == airframe]
        rms = np.array([r["clear_rms_m"] for r in rs if math.isfinite(r["clear_rms_m"])])
        drift = np.array([r["drift_per_metre"] for r in rs if math.isfinite(r["drift_per_metre"])])
        route = np.array([r.get("route_rms_m", math.nan) for r in rs])
        route = route[np.isfinite(route)]
        nearest = np.array([r["min_clearance_m"] for r in rs if math.isfinite(r["min_clearance_m"])])
        out.append(
            {
                "airframe": airframe,
                "runs": len(rs),
                "collisions": int(sum(r["collision"] for r in rs)),
                "median_clear_rms_m": float(np.median(rms)) if rms.size else math.nan,
                "worst_clear_rms_m": float(np.max(rms)) if rms.size else math.nan,
                "median_route_rms_m": float(np.median(route)) if route.size else math.nan,
                "worst_route_rms_m": float(np.max(route)) if route.size else math.nan,
                "nearest_m": float(np.min(nearest)) if nearest.size else math.nan,
                "worst_drift_per_metre": float(np.max(drift)) if drift.size else math.nan,
            }
        )
    return out


# ------------------------------------------------------------------------------------ plans
def plan_with_route(name: str, height: float = 1.0) -> Any:
    """The plan called ``name`` with a ``wall_follow`` start and a ``wall_loop`` path.

    ``name``: a packaged plan, ``warehouse_l``, ``office_corner``, ``generated_<seed>``
    (:func:`~uav_envs.maps.generator.generate_floor_plan`, alternately with and without a
    corridor), ``furnished_<seed>`` (the same generator with :data:`FURNISHED` pieces of
    furniture, a corridor on odd seeds) or ``furnished_corner_<seed>``. A plan that has both
    keeps its own.
    """
    from uav_envs.maps import load_floor_plan
    from uav_envs.maps.generator import generate_floor_plan, generate_furnished_corner

    if name == "warehouse_l":
        plan = load_floor_plan(WAREHOUSE)
    elif name == "office_corner":
        plan = load_floor_plan(OFFICE)
    elif name.startswith("generated_"):
        seed = int(name.split("_")[1])
        plan = generate_floor_plan(seed, corridor=seed % 2 == 0)
    elif name.startswith("furnished_") and not name.startswith("furnished_corner_"):
        seed = int(name.split("_")[1])
        plan = generate_floor_plan(seed, corridor=seed % 2 == 1, n_furniture=FURNISHED)
    elif name.startswith("furnished_corner_"):
        plan = generate_furnished_corner(int(name.rsplit("_", 1)[1]))
    else:
        plan = load_floor_plan(name)
    return with_wall_loop(plan, height)


def _clearance(plan: Any, height: float) -> Any:
    """A function ``(x, y) -> distance to the nearest solid at height`` [m] (cylinders included)."""
    from uav_envs.maps.geometry import cross_section

    section = cross_section(list(plan.solids), height)
    boundary = section.boundary
    shapely.prepare(boundary)
    return lambda x, y: float(boundary.distance(Point(x, y)))


def nearest_solid(plan: Any, x: float, y: float) -> str:
    """The solid whose footprint is nearest to ``(x, y)`` [m], at any height: ``"name (top z m)"``.

    Says what a crash hit, a piece of furniture under the flight height included.
    """
    best, name = math.inf, ""
    for s in plan.solids:
        if s.kind not in ("wall", "pillar", "obstacle"):
            continue
        d = float(s.polygon().distance(Point(x, y)))
        if d < best:
            best, name = d, f"{s.name or s.kind} (top {s.z_max:g} m)"
    return name


# ------------------------------------------------------------------------------------ flying
Job = tuple[str, str, int, float, float, tuple[tuple[str, Any], ...]]


def fly_or_error(job: Job) -> dict[str, Any]:
    """:func:`fly`, or a row naming the error where the run could not be made (the rest go on)."""
    try:
        return fly(job)
    except Exception as exc:  # reported in the table, never silently
        plan, airframe, seed, wind, *_ = job
        nan = math.nan
        keys = (
            "wall_rms_m",
            "route_rms_m",
            "clear_rms_m",
            "clear_max_m",
            "min_clearance_m",
            "flown_s",
            "drift_final_m",
        )
        return {
            "plan": plan,
            "airframe": airframe,
            "seed": seed,
            "wind": wind,
            **dict.fromkeys(keys, nan),
            "drift_per_metre": nan,
            "collision": 0.0,
            "crash_reason": f"not run: {type(exc).__name__}: {exc}",
        }


def fly(job: Job) -> dict[str, Any]:
    """One episode ``(plan, airframe, seed, wind, duration, agent settings)`` -> its row.

    The agent settings are ``(attribute, value)`` pairs set on the agent after it is built (an
    A/B switch such as ``squeeze``); an attribute it lacks is an error.
    """
    import gymnasium

    import uav_envs  # noqa: F401
    from baselines.agents import make_agent
    from baselines.agents.base import run_agent_step
    from baselines.evaluate import agent_env_kwargs

    plan_name, airframe, seed, wind, duration, settings = job
    env_id, agent_name = AGENTS[airframe]
    plan = plan_with_route(plan_name)
    kwargs = agent_env_kwargs(agent_name, {"floor_plan": plan, "wind": wind})
    env = gymnasium.make(env_id, max_episode_steps=max(1, round(duration * 50)), **kwargs)
    agent = make_agent(agent_name, env)
    for key, value in settings:
        if not hasattr(agent, key):
            raise AttributeError(f"{agent_name} has no setting {key!r}")
        setattr(agent, key, value)
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    path = np.asarray(env.unwrapped.task.path())  # type: ignore[attr-defined]
    height = -float(path[0, 2])
    near = _clearance(plan, height)
    route = shapely.LineString(path[:, :2])
    ts, xy, odo, clear = [], [], [], []
    yaw0 = float(info["state"]["euler"][2])
    collided, reason, success = False, "", False

    def record(info: dict[str, Any]) -> None:
        p = info["state"]["position"]
        ts.append(float(info["t"]))
        xy.append((float(p[0]), float(p[1])))
        odo.append((float(agent.kf.position[0]), float(agent.kf.position[1])))
        clear.append(near(float(p[0]), float(p[1])))

    record(info)
    while True:
        action = run_agent_step(agent, obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        record(info)
        if info.get("collision") or info.get("out_of_bounds") or info.get("crash_reason"):
            collided, reason = True, str(info.get("crash_reason") or "out of bounds")
            reason += f" at {ts[-1]:.1f} s: {nearest_solid(plan, *xy[-1])}"
        if terminated or truncated:
            success = bool(info.get("is_success", False))
            break
    walls, corners = plan.wall_lines(height), plan.corners(height)
    env.close()
    row: dict[str, Any] = {"plan": plan_name, "airframe": airframe, "seed": seed, "wind": wind}
    row.update(score_run(ts, xy, walls, corners, clear, collided))
    row["route_rms_m"] = route_rms(ts, xy, route)
    drift = odometry_drift(xy, yaw0, odo)
    row.update({"drift_final_m": drift["final_m"], "drift_per_metre": drift["per_metre"]})
    row.update({"flown_m": drift["flown_m"], "crash_reason": reason, "loop_done": success})
    row.update({f"agent_{k}": v for k, v in agent.diagnostics.items()})
    return row


def _fmt(v: float, digits: int = 3) -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{digits}f}"


def markdown(rows: list[dict[str, Any]]) -> str:
    """The runs and the per-airframe summary as Markdown tables."""
    lines = [
        "| plan | airframe | seed | wind [m/s] | wall RMS [m] | clearance RMS [m] | clearance max [m] "
        "| nearest [m] | route RMS [m] | flown [s] | drift [m] | drift / m | crash |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['plan']} | {r['airframe']} | {r['seed']} | {r['wind']:g} | {_fmt(r['wall_rms_m'])} | "
            f"{_fmt(r['clear_rms_m'])} | {_fmt(r['clear_max_m'])} | {_fmt(r['min_clearance_m'], 2)} | "
            f"{_fmt(r.get('route_rms_m', math.nan))} | {_fmt(r['flown_s'], 1)} | "
            f"{_fmt(r['drift_final_m'], 2)} | {_fmt(r['drift_per_metre'], 3)} | {r['crash_reason'] or 'no'} |"
        )
    lines += [
        "",
        "| airframe | runs | collisions | median clearance RMS [m] | worst clearance RMS [m] "
        "| median / worst route RMS [m] | nearest [m] | worst drift / m |",
    ]
    lines.append("|---|---|---|---|---|---|---|---|")
    for s in summary_rows(rows):
        lines.append(
            f"| {s['airframe']} | {s['runs']} | {s['collisions']} | {_fmt(s['median_clear_rms_m'])} | "
            f"{_fmt(s['worst_clear_rms_m'])} | "
            f"{_fmt(s['median_route_rms_m'])} / {_fmt(s['worst_route_rms_m'])} | "
            f"{_fmt(s['nearest_m'], 2)} | {_fmt(s['worst_drift_per_metre'])} |"
        )
    return "\n".join(lines)


DEFAULT_PLANS = ("hall_pillars", "lab_room", "corridor", "safmc2013", "warehouse_l", "office_corner")


def main(argv: list[str] | None = None) -> int:
    """Run the sweep; ``--help`` for the options."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--plans", nargs="*", default=list(DEFAULT_PLANS), help="named plans (default: six)")
    ap.add_argument("--generated", type=int, default=4, help="generate_floor_plan seeds 0..N-1 (default 4)")
    ap.add_argument("--corners", type=int, default=4, help="furnished corners, seeds 0..N-1 (default 4)")
    ap.add_argument("--generated-seeds", nargs="*", type=int, default=None, help="generated seeds instead")
    ap.add_argument("--furnished", nargs="*", type=int, default=[], help="furnished_<seed> plans")
    ap.add_argument("--corner-seeds", nargs="*", type=int, default=None, help="these corner seeds instead")
    ap.add_argument(
        "--held-out",
        action="store_true",
        help="the held-out set only: generated, furnished and corner plans of seeds "
        f"{HELD_OUT_PLAN_SEEDS[0]}-{HELD_OUT_PLAN_SEEDS[-1]}, reset seed {HELD_OUT_RESET_SEED}",
    )
    ap.add_argument("--airframes", nargs="*", default=list(AGENTS), choices=list(AGENTS))
    ap.add_argument("--seeds", nargs="*", type=int, default=[0], help="reset seeds (default 0)")
    ap.add_argument("--winds", nargs="*", type=float, default=[0.0, 0.5], help="gust levels [m/s]")
    ap.add_argument("--duration", type=float, default=30.0, help="episode length [s] (default 30)")
    ap.add_argument("--jobs", type=int, default=1, help="parallel processes (default 1)")
    ap.add_argument("--json", default="", help="also write the rows to this JSON file")
    ap.add_argument(
        "--agent-set",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="set an agent attribute (a Python literal) before each episode, e.g. squeeze=False",
    )
    args = ap.parse_args(argv)
    gen = range(args.generated) if args.generated_seeds is None else args.generated_seeds
    cor = range(args.corners) if args.corner_seeds is None else args.corner_seeds
    furnished = args.furnished
    if args.held_out:
        args.plans, gen, cor, furnished = [], HELD_OUT_PLAN_SEEDS, HELD_OUT_PLAN_SEEDS, HELD_OUT_PLAN_SEEDS
        args.seeds = [HELD_OUT_RESET_SEED]
    plans = [*args.plans, *(f"generated_{i}" for i in gen), *(f"furnished_{i}" for i in furnished)]
    plans += [f"furnished_corner_{i}" for i in cor]
    usable = []
    for p in plans:  # every plan is checked before the first flight
        try:
            plan_with_route(p)
        except RouteError as exc:  # no room for the set distance: said, and left out
            print(f"left out: {exc}", file=sys.stderr)
            continue
        except (ValueError, OSError) as exc:
            print(f"plan {p!r}: {exc}", file=sys.stderr)
            return 2
        usable.append(p)
    plans = usable
    settings = []
    for item in args.agent_set:
        key, sep, value = item.partition("=")
        if not sep:
            print(f"--agent-set: expected KEY=VALUE, got {item!r}", file=sys.stderr)
            return 2
        settings.append((key, ast.literal_eval(value)))
    jobs = [
        (p, a, s, w, args.duration, tuple(settings))
        for p in plans
        for a in args.airframes
        for s in args.seeds
        for w in args.winds
    ]
    from tqdm import tqdm

    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        rows = list(
            tqdm(pool.map(fly_or_error, jobs), total=len(jobs), desc="wall following", file=sys.stderr)
        )
    print(markdown(rows))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
