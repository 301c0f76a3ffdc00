"""The classical Navigate agents over floor plans nobody tuned them on.

Flies ``<airframe>-navigate-sensors`` (and, as the reference, ``<airframe>-navigate-oracle``) on a
variety of plans and prints one Markdown table row per agent and case group:

- generated plans (:func:`uav_envs.maps.generator.generate_floor_plan`) of other sizes than the
  Navigate tasks' 16 m x 12 m (``plan_size``), without the corridor (``corridor=False``), with more
  pillars and furniture, on seeds 500-519 (never the documented evaluation seeds 0-9 and 100-109);
- packaged plans of other geometry, each flown from a given start to a given goal: ``lab_room``,
  ``hall_pillars``, ``corridor``, ``safmc2013`` (its arena's corners and a baffle at 45 degrees,
  the only passage a window at 1.5 m), and the hand-written test plans ``warehouse_l`` and
  ``office_corner``.

Per episode: success (the goal reached), collision (or out of bounds), the time to the goal, and
for the sensor agents the horizontal error of the estimate the agent flies on against the truth
(``info["state"]``, read here only to score: the agent never sees it), its median and largest
value over the flight, and the estimator's longest time without a fix.

Usage::

    python -m bench.navigate_variety --agents sensors --groups generated --seeds 500-503
    python -m bench.navigate_variety --agents all --groups all --json variety.json

``--trace DIR`` writes, per episode, an ``.npz`` of the truth, the estimate, the route, the
estimator's fix flags and the true and estimated velocity and attitude (for a failure's root
cause). Two diagnostics change what the sensor agents fly on: ``--blind-weight W`` plans the
route with the extra cost ``W`` where the laser fixes no position
(:mod:`baselines.planning.coverage`; the registered agents use 0), and ``--true-tilt`` is a
counterfactual that hands the tilt filter the true roll, pitch and gyro bias (it reads the truth:
never a result of an agent). ``--navigate FIELD=VALUE`` (repeatable) replaces a field of the sensor
agents' :class:`~baselines.agents.navigate.NavigateConfig`: ``--navigate face_walls=false
--navigate blind_weight=0`` flies the coaxial at its start heading on the clearance route, as
before the heading choice (docs/evaluation.md, Navigate). ``--plan-only`` flies nothing and prints,
per case, what the coaxial's sensor agent plans: the route's longest stretch without two crossing
walls in view at the heading(s) it would hold and at every heading (the bound no choice of heading
goes below), and its turns at corners (``leg_headings``) and holds (``blind_hold``).
``--bias-trace`` flies each case with the sensor agent and prints how the filter's horizontal
acceleration-bias deviation settles (:func:`bias_trace`, :func:`bias_summary`: what ``blind_hold``
waits on). The scoring (:func:`episode_score`, :func:`summarise`, :func:`markdown_table`) and
:func:`bias_summary` are pure.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

#: Airframe -> (environment id, agent name prefix).
AIRFRAMES: dict[str, tuple[str, str]] = {
    "quadrotor": ("uav_envs/QuadNavigate-v0", "quadrotor"),
    "coaxial": ("uav_envs/CoaxialNavigate-v0", "coaxial"),
}
REPO = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Case:
    """One plan to fly.

    Attributes:
        group: Row label of the table (cases of a group are pooled).
        name: The case's own label.
        seed: Reset seed (with ``plan_size`` it also draws the plan).
        env_kwargs: Keywords of ``gymnasium.make`` (``plan_size``, or ``floor_plan`` built by
            ``plan``).
        plan: Builds the fixed plan (``None``: the environment draws one from ``seed``).
        duration: Episode limit [s].
    """

    group: str
    name: str
    seed: int
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    plan: Callable[[], Any] | None = None
    duration: float = 60.0


def _generated(seed: int, size: tuple[float, float], **kw: Any) -> Callable[[], Any]:
    def build() -> Any:
        from uav_envs.maps.generator import generate_floor_plan

        return generate_floor_plan(seed, size, **kw)

    return build


def _packaged(
    path: str, start: tuple[float, float, float], goal: tuple[float, float, float]
) -> Callable[[], Any]:
    """A packaged plan with its first start and first goal replaced by ``start`` and ``goal``
    (``(x, y, height)`` [m]; the start's heading is drawn by the task)."""

    def build() -> Any:
        from uav_envs.maps import load_floor_plan
        from uav_envs.maps.model import Pose

        plan = load_floor_plan(REPO / path)
        pose = Pose((start[0], start[1]), start[2], 0.0)
        return replace(plan, starts={"variety": pose, **plan.starts}, goals={"variety": goal, **plan.goals})

    return build


#: Packaged plans: (label, file, start, goal), starts and goals as (x, y, height) [m].
PACKAGED: tuple[tuple[str, str, tuple[float, float, float], tuple[float, float, float]], ...] = (
    ("lab_room", "maps/lab_room.yaml", (1.5, 1.2, 1.0), (7.0, 5.8, 1.0)),
    ("hall_pillars", "maps/hall_pillars.yaml", (10.0, 10.0, 1.0), (19.0, 17.5, 1.0)),
    ("corridor", "maps/corridor.yaml", (2.0, 1.25, 1.0), (20.0, 1.25, 1.0)),
    ("safmc2013", "maps/safmc2013.yaml", (0.0, 0.0, 1.5), (10.0, -2.0, 1.5)),
    ("warehouse_l", "tests/baselines/plans/warehouse_l.yaml", (2.0, 9.4, 1.0), (20.0, 4.0, 1.0)),
    ("office_corner", "tests/agents/fixtures/office_corner.yaml", (2.0, 2.0, 1.0), (6.0, 5.0, 1.0)),
)


def door_plan(width: float, seed: int, diagonal: bool = False) -> Any:
    """Two rooms joined by one door of ``width`` [m], the door's place drawn from ``seed``.

    ``diagonal=False``: two 4 m x 4 m rooms (inner faces x = 0..8, y = 0..4), the 0.2 m wall
    between them at x = 4, the door's middle at y = 1.2-2.8; start (2, 2), goal (6, 2).
    ``diagonal=True``: an 8 m x 6 m room split by a 0.2 m wall at 45 degrees from (1, 0) to
    (7, 6), the door's middle 3.2-5.3 m along it; start (1.5, 4), goal (6.5, 2). Flight height 1 m.
    """
    from uav_envs.maps import FloorPlan

    rng = np.random.default_rng(seed)
    if diagonal:
        outer, inner = (
            [[-0.1, -0.1], [8.1, -0.1], [8.1, 6.1], [-0.1, 6.1], [-0.1, -0.1]],
            [[1.0, 0.0], [7.0, 6.0]],
        )
        middle, bounds = float(rng.uniform(3.2, 5.3)), {"x": [0.2, 7.8], "y": [0.2, 5.8]}
        start, goal = [1.5, 4.0], [6.5, 2.0]
    else:
        outer, inner = (
            [[-0.1, -0.1], [8.1, -0.1], [8.1, 4.1], [-0.1, 4.1], [-0.1, -0.1]],
            [[4.0, 0.0], [4.0, 4.0]],
        )
        middle, bounds = float(rng.uniform(1.2, 2.8)), {"x": [0.2, 7.8], "y": [0.2, 3.8]}
        start, goal = [2.0, 2.0], [6.0, 2.0]
    door = {
        "segment": 0,
        "offset": middle - width / 2,
        "width": width,
        "bottom": 0.0,
        "top": 2.0,
        "kind": "door",
    }
    return FloorPlan.from_dict(
        {
            "name": f"door_{width:g}_{seed}",
            "description": "two rooms and one door",
            "wall_angle_deg": 45 if diagonal else 90,
            "bounds": {**bounds, "height": [0.0, 2.8]},
            "walls": [
                {"points": outer, "thickness": 0.2, "height": 3.0},
                {"points": inner, "thickness": 0.2, "height": 3.0, "openings": [door]},
            ],
            "starts": {"start": {"position": start, "height": 1.0, "yaw_deg": 0}},
            "goals": {"goal": {"position": goal, "height": 1.0}},
        }
    )


def corner_trip(seed: int) -> Any:
    """A furnished room corner (:func:`uav_envs.maps.generator.generate_furnished_corner`: doors,
    windows below the flight height, cabinets, a pillar, a table, 45-degree walls) flown from its
    hover start to the point of the room farthest from it that keeps 0.9 m from every solid."""
    from baselines.agents.navigate import clearance_grid
    from uav_envs.maps.generator import generate_furnished_corner
    from uav_envs.maps.model import Pose

    plan = generate_furnished_corner(seed)
    start = plan.start()
    grid = clearance_grid(plan, start.height, 0.9)
    cells = np.argwhere(grid.distance >= 0.9)
    centres = np.array([grid.centre((int(i), int(j))) for i, j in cells])
    far = centres[int(np.argmax(np.hypot(*(centres - np.asarray(start.position)).T)))]
    goal = (float(far[0]), float(far[1]), float(start.height))
    pose = Pose(tuple(start.position), start.height, start.yaw)
    return replace(plan, starts={"variety": pose, **plan.starts}, goals={"variety": goal, **plan.goals})


def build_cases(groups: Sequence[str], seeds: Sequence[int]) -> list[Case]:
    """The cases of the named groups (``generated``, ``sizes``, ``open``, ``cluttered``,
    ``packaged``, ``doors``, ``corners``), the generated ones on ``seeds``."""
    out: list[Case] = []
    for g in groups:
        if g == "doors":
            for width, diagonal, label in (
                (1.0, False, "door1.0"),
                (1.1, False, "door1.1"),
                (1.1, True, "diag1.1"),
            ):
                out += [
                    Case(
                        "narrow doors",
                        f"{label}/{s}",
                        s,
                        plan=lambda s=s, w=width, d=diagonal: door_plan(w, s, d),
                    )
                    for s in seeds
                ]
        elif g == "corners":
            out += [
                Case("furnished corners", f"corner/{s}", s, plan=lambda s=s: corner_trip(s)) for s in seeds
            ]
        elif g == "sizes":
            for size in ((12.0, 10.0), (20.0, 18.0), (24.0, 20.0)):
                label = f"{size[0]:g}x{size[1]:g}"
                out += [Case(f"generated {label}", f"{label}/{s}", s, {"plan_size": size}) for s in seeds]
        elif g == "generated":
            out += [Case("generated 16x12", f"16x12/{s}", s, {"plan_size": (16.0, 12.0)}) for s in seeds]
        elif g == "open":
            out += [
                Case("16x12 corridor=False", f"open/{s}", s, plan=_generated(s, (16.0, 12.0), corridor=False))
                for s in seeds
            ]
        elif g == "cluttered":
            out += [
                Case(
                    "16x12 6 pillars, 8 objects",
                    f"clutter/{s}",
                    s,
                    plan=_generated(s, (16.0, 12.0), n_pillars=6, n_furniture=8),
                )
                for s in seeds
            ]
        elif g == "packaged":
            out += [Case(name, name, 0, plan=_packaged(path, a, b)) for name, path, a, b in PACKAGED]
        else:
            raise SystemExit(
                f"unknown group {g!r}; use generated, sizes, open, cluttered, packaged, doors, corners"
            )
    return out


# ---------------------------------------------------------------------------------- scoring (pure)


def episode_score(
    success: bool,
    collision: bool,
    t_end: float,
    truth_xy: np.ndarray | None = None,
    estimate_xy: np.ndarray | None = None,
) -> dict[str, Any]:
    """One episode's scores.

    Args:
        success: The goal was reached.
        collision: A collision or leaving the bounds ended the episode.
        t_end: Time at the episode's end [s].
        truth_xy: True horizontal positions per step [m], shape ``(n, 2)`` (``None``: oracle).
        estimate_xy: The agent's estimate at the same steps [m], shape ``(n, 2)``.

    Returns:
        ``success``, ``collision``, ``time`` [s] (``None`` unless successful), ``err_median``,
        ``err_max`` [m] (``None`` without an estimate).
    """
    out: dict[str, Any] = {
        "success": bool(success),
        "collision": bool(collision),
        "time": float(t_end) if success else None,
        "err_median": None,
        "err_max": None,
    }
    if truth_xy is not None and estimate_xy is not None and len(truth_xy):
        e = np.linalg.norm(np.asarray(estimate_xy, float) - np.asarray(truth_xy, float), axis=1)
        out["err_median"], out["err_max"] = float(np.median(e)), float(np.max(e))
    return out


def summarise(episodes: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Pool episode scores: counts, the mean and range of the successful times, the median of the
    episodes' median errors and the largest error."""
    eps = list(episodes)
    times = [e["time"] for e in eps if e["time"] is not None]
    meds = [e["err_median"] for e in eps if e.get("err_median") is not None]
    maxs = [e["err_max"] for e in eps if e.get("err_max") is not None]
    return {
        "episodes": len(eps),
        "success": sum(e["success"] for e in eps),
        "collisions": sum(e["collision"] for e in eps),
        "time_mean": statistics.fmean(times) if times else None,
        "time_range": (min(times), max(times)) if times else None,
        "err_median": statistics.median(meds) if meds else None,
        "err_max": max(maxs) if maxs else None,
        "failed": [e["name"] for e in eps if not e["success"] and "name" in e],
    }


def markdown_table(rows: Sequence[tuple[str, str, dict[str, Any]]]) -> str:
    """A Markdown table of ``(agent, group, summary)`` rows."""
    lines = [
        "| agent | plans | success | collisions | time, mean (range) | est. error median / max | failed |",
        "|---|---|---|---|---|---|---|",
    ]
    for agent, group, s in rows:
        t = (
            "-"
            if s["time_mean"] is None
            else f"{s['time_mean']:.1f} s ({s['time_range'][0]:.1f}-{s['time_range'][1]:.1f})"
        )
        err = "-" if s["err_median"] is None else f"{s['err_median']:.3f} / {s['err_max']:.2f} m"
        failed = ", ".join(s["failed"]) or "-"
        count = f"{s['success']}/{s['episodes']}"
        lines.append(f"| `{agent}` | {group} | {count} | {s['collisions']} | {t} | {err} | {failed} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------- running


def case_env(case: Case, env_id: str) -> Any:
    """The environment ``env_id`` for one case: its plan (when it names one), its keyword
    arguments and its episode limit at the tasks' 50 Hz control."""
    import gymnasium

    import uav_envs  # noqa: F401  (registers the ids)

    kwargs = dict(case.env_kwargs)
    if case.plan is not None:
        kwargs["floor_plan"] = case.plan()
    kwargs["max_episode_steps"] = round(case.duration * 50.0)
    return gymnasium.make(env_id, **kwargs)


def use_no_rate_state(agent: Any) -> None:
    """Fly a sensor Navigate agent with a tilt filter (the coaxial's) on
    :data:`~baselines.agents.navigate_sensors.NAVIGATE_AHRS_CONFIG` (its settings without the
    gyro-bias rate state, registered before it) from its next reset; an agent without a tilt
    filter is left as it is."""
    if getattr(agent, "tilt_filter", False):
        from baselines.agents.navigate_sensors import NAVIGATE_AHRS_CONFIG

        agent.estimator_setup = replace(agent.estimator_setup, config=NAVIGATE_AHRS_CONFIG)


def fly(
    airframe: str,
    agent_kind: str,
    case: Case,
    trace: Path | None = None,
    blind_weight: float | None = None,
    true_tilt: bool = False,
    navigate: dict[str, Any] | None = None,
    no_rate_state: bool = False,
) -> dict[str, Any]:
    """Fly one case; its score (:func:`episode_score`) with the case's name and diagnostics.

    ``blind_weight`` replaces the sensor agent's ``NavigateConfig.blind_weight`` (the route's
    extra cost where the laser fixes no position; ``None``: the registered agent's).
    ``true_tilt`` is a counterfactual, not an agent: the sensor agent's tilt filter (where it
    runs) is handed the previous step's true roll and pitch and the IMU's true gyro bias, so that
    what is left of a failure is not the roll and pitch estimate. ``navigate`` replaces fields of
    the sensor agent's :class:`~baselines.agents.navigate.NavigateConfig` (e.g. ``face_walls``).
    ``no_rate_state`` flies the coaxial's sensor agent on
    :data:`~baselines.agents.navigate_sensors.NAVIGATE_AHRS_CONFIG` (without the gyro-bias rate
    state of its registered settings).
    """
    from baselines.agents import make_agent
    from baselines.agents.base import run_agent_step

    env_id, prefix = AIRFRAMES[airframe]
    env = case_env(case, env_id)
    try:
        agent = make_agent(f"{prefix}-navigate-{agent_kind}", env)
        if blind_weight is not None and agent_kind == "sensors":
            agent.config = replace(agent.config, blind_weight=blind_weight)  # type: ignore[attr-defined]
        if navigate and agent_kind == "sensors":
            agent.config = replace(agent.config, **navigate)  # type: ignore[attr-defined]
        if no_rate_state and agent_kind == "sensors":
            use_no_rate_state(agent)
        obs, info = env.reset(seed=case.seed)
        agent.reset(seed=case.seed)
        truth: list[np.ndarray] = []
        est: list[np.ndarray] = []
        extra: list[np.ndarray] = []  # true velocity, euler; estimated velocity, euler
        fixes: list[bool] = []
        collision = False
        reason = ""
        while True:
            tilt = getattr(getattr(agent, "estimator", None), "tilt", None)
            if true_tilt and tilt is not None:
                roll, pitch = (float(v) for v in info["state"]["euler"][:2])
                tilt.update = lambda rates, r, p, roll=roll, pitch=pitch: (roll, pitch)
                tilt.bias = np.asarray(env.unwrapped.suite.sensors["imu"].gyroscope.bias[:2], float).copy()
            action = run_agent_step(agent, obs, info)
            obs, _, terminated, truncated, info = env.step(action)
            last = getattr(agent, "last_estimate", None)
            truth.append(np.asarray(info["state"]["position"], float).copy())
            if last is not None:
                est.append(np.asarray(last.position, float).copy())
                fixes.append(bool(last.fix))
                if trace is not None:
                    st = info["state"]
                    extra.append(np.concatenate([st["velocity"], st["euler"], last.velocity, last.euler]))
            if info.get("collision") or info.get("out_of_bounds") or info.get("crash_reason"):
                collision = True
                reason = str(
                    info.get("crash_reason") or ("collision" if info.get("collision") else "out of bounds")
                )
            if terminated or truncated:
                break
        t_end = float(info.get("t", 0.0))
        tr = np.array(truth)
        es = np.array(est) if est else None
        n = 0 if es is None else len(es)
        score = episode_score(
            bool(info.get("is_success", False)),
            collision,
            t_end,
            tr[-n:, :2] if n else None,
            es[:, :2] if es is not None else None,
        )
        score.update(name=case.name, group=case.group, reason=reason, t_end=t_end)
        diag = getattr(agent, "diagnostics", None) or {}
        for key in (
            "map_longest_inertial_s",
            "map_recoveries",
            "map_searches",
            "map_ambiguous",
            "map_relocks",
        ):
            if key in diag:
                score[key] = float(diag[key])
        turns = getattr(agent, "corner_turns", None)
        if turns is not None:  # leg_headings / blind_hold: the turns at corners and the holds [s]
            score["corner_turns"] = len(turns.turns)
        hold = getattr(agent, "ready_hold", None)
        if hold is not None:
            score["blind_holds"] = [round(h, 2) for h in hold.held]
        if trace is not None:
            trace.mkdir(parents=True, exist_ok=True)
            route = getattr(agent, "route", None)
            np.savez(
                trace / f"{airframe}-{agent_kind}-{case.name.replace('/', '_')}.npz",
                truth=tr,
                estimate=np.zeros((0, 3)) if es is None else es,
                fix=np.array(fixes, bool),
                extra=np.array(extra),
                route=np.zeros((0, 3)) if route is None else np.asarray(route),
            )
        return score
    finally:
        env.close()


def _sensor_start(airframe: str, case: Case, navigate: dict[str, Any] | None) -> tuple[Any, Any, Any, Any]:
    """The case's environment and the airframe's sensor Navigate agent (``navigate`` as
    :func:`fly`), both reset to the case's seed: the environment, the agent, the first observation
    and info. The caller closes the environment."""
    from baselines.agents import make_agent

    env = case_env(case, AIRFRAMES[airframe][0])
    try:
        agent: Any = make_agent(f"{AIRFRAMES[airframe][1]}-navigate-sensors", env)
        if navigate:
            agent.config = replace(agent.config, **navigate)
        obs, info = env.reset(seed=case.seed)
        agent.reset(seed=case.seed)
    except BaseException:
        env.close()
        raise
    return env, agent, obs, info


def plan_only(airframe: str, case: Case, navigate: dict[str, Any] | None = None) -> dict[str, Any]:
    """What the sensor agent plans for one case, without flying it: the route's legs, its longest
    stretch without two crossing walls in view at the heading(s) it would hold
    (``route_blind_stretch``) and at every heading of the candidates (the bound no choice of
    heading goes below: blind whichever way the laser looks), the turn at the start and at the
    corners (``leg_headings``) and the holds (``blind_hold``). ``navigate`` as :func:`fly`."""
    from baselines.agents.base import run_agent_step
    from baselines.agents.navigate_sensors import ROUTE_SPACING, blind_stretches

    env, agent, obs, info = _sensor_start(airframe, case, navigate)
    try:
        run_agent_step(agent, obs, info)  # the first step plans
        plan, goal, _ = agent.sensor_mission()
        cov = agent.heading_coverage(plan, goal, agent.route, agent.yaw_start)
        if cov is None:  # seen everywhere without a range limit, nowhere on a plan without faces
            bound = 0.0 if not math.isfinite(agent.laser.max_range) else math.inf
        else:
            bound = max(blind_stretches(~cov[1].any(axis=0), ROUTE_SPACING), default=0.0)
        turns = agent.corner_turns
        hold = agent.ready_hold
        return {
            "name": case.name,
            "legs": len(agent.route) - 1,
            "blind_flown": float(agent.route_blind_stretch),
            "blind_any_heading": float(bound),
            "start_turn_deg": round(float(np.degrees(agent.turn))),
            "corner_turns_deg": {}
            if turns is None
            else {i: round(float(np.degrees(v))) for i, v in turns.turns.items()},
            "holds": [] if hold is None else sorted(hold.pending),
        }
    finally:
        env.close()


def bias_summary(t: Any, sigma: Any, inertial: Any, dt: float) -> dict[str, float]:
    """Summary of a flight's trace of the filter's horizontal acceleration-bias deviation.

    Args:
        t: Time of each step [s], shape ``(n,)``, increasing.
        sigma: The larger standard deviation of the horizontal bias estimate at each step
            [m/s^2], shape ``(n,)``.
        inertial: Time since the last position fix at each step [s], shape ``(n,)``.
        dt: The step [s]: a step with ``inertial <= dt`` had a fix within it.

    Returns:
        ``start`` (the first step's deviation), ``floor`` (the least), ``floor_t`` (the first
        time within 0.001 m/s^2 of the floor [s]), over the steps with a fix from then on
        ``fixed_median`` and ``fixed_max``, and ``max_after`` (the largest from then on, fixed or
        not).
    """
    ts, sd, ins = (np.asarray(x, dtype=np.float64).reshape(-1) for x in (t, sigma, inertial))
    if not (len(ts) == len(sd) == len(ins) > 0):
        raise ValueError(
            f"t, sigma and inertial must be as long and not empty, got {len(ts)}, {len(sd)}, {len(ins)}"
        )
    floor = float(sd.min())
    i = int(np.argmax(sd <= floor + 1e-3))
    after = np.arange(len(ts)) >= i
    fixed = sd[after & (ins <= dt + 1e-9)]
    return {
        "start": float(sd[0]),
        "floor": floor,
        "floor_t": float(ts[i]),
        "fixed_median": float(np.median(fixed)),
        "fixed_max": float(fixed.max()),
        "max_after": float(sd[after].max()),
    }


def bias_trace(airframe: str, case: Case, navigate: dict[str, Any] | None = None) -> dict[str, Any]:
    """Fly one case with the sensor agent, tracing the filter's horizontal acceleration-bias
    deviation each step (the largest eigenvalue's root of its bias states' 2 x 2 covariance block
    [m/s^2]): :func:`bias_summary` of it, with the case's name and the flight's end [s]
    (``navigate`` as :func:`fly`)."""
    from baselines.agents.base import run_agent_step

    env, agent, obs, info = _sensor_start(airframe, case, navigate)
    try:
        ts, sd, ins = [], [], []
        while True:
            obs, _, terminated, truncated, info = env.step(run_agent_step(agent, obs, info))
            sigma = agent.bias_deviation()
            if sigma is None:
                raise SystemExit(f"{airframe}'s sensor agent's filter has no bias state")
            ts.append(float(info.get("t", 0.0)))
            sd.append(sigma)
            ins.append(float(agent.estimator.status.inertial_s))
            if terminated or truncated:
                break
        return {"name": case.name, "end_s": ts[-1], **bias_summary(ts, sd, ins, float(agent.dt))}
    finally:
        env.close()


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.strip().partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


#: The groups ``--groups all`` stands for (``doors`` and ``corners`` are named on their own).
ALL_GROUPS = ("generated", "sizes", "open", "cluttered", "packaged")


def add_case_arguments(p: argparse.ArgumentParser, groups: str = "generated") -> None:
    """The options that choose the cases: ``--groups``, ``--seeds``, ``--only``, ``--duration``
    (read back by :func:`selected_cases`)."""
    p.add_argument(
        "--groups",
        default=groups,
        help="comma-separated: generated, sizes, open, cluttered, packaged, doors, corners; all for "
        "the first five",
    )
    p.add_argument("--seeds", default="500-503", help="seeds of the generated plans, e.g. 500-519")
    p.add_argument("--only", default=None, help="fly only the cases whose name contains this")
    p.add_argument("--duration", type=float, default=60.0, help="episode limit [s]")


def selected_cases(args: argparse.Namespace) -> list[Case]:
    """The cases the options of :func:`add_case_arguments` choose, with their episode limit."""
    groups = list(ALL_GROUPS) if args.groups == "all" else args.groups.split(",")
    cases = [replace(c, duration=args.duration) for c in build_cases(groups, _seeds(args.seeds))]
    return [c for c in cases if args.only in c.name] if args.only else cases


def _config_fields(items: Sequence[str]) -> dict[str, Any]:
    """``FIELD=VALUE`` items as NavigateConfig keywords (VALUE as JSON, ``true``/``false`` for flags)."""
    from dataclasses import fields

    from baselines.agents.navigate import NavigateConfig

    known = {f.name for f in fields(NavigateConfig)}
    out: dict[str, Any] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or name not in known:
            raise SystemExit(f"--navigate takes FIELD=VALUE with FIELD one of {sorted(known)}, got {item!r}")
        try:
            out[name] = json.loads(value)
        except json.JSONDecodeError as exc:
            raise SystemExit(f"--navigate {item!r}: VALUE must be JSON (a number, true or false)") from exc
    return out


def _fly_scored(airframe: str, kind: str, case: Case, options: tuple[Any, ...]) -> dict[str, Any]:
    """:func:`fly` with ``options`` (``trace, blind_weight, true_tilt, navigate, no_rate_state``),
    the score named by airframe and agent."""
    s = fly(airframe, kind, case, *options)
    s.update(airframe=airframe, agent=f"{AIRFRAMES[airframe][1]}-navigate-{kind}")
    return s


def _given(plan: Any) -> Any:
    """``plan`` itself: a case's plan builder once the plan is built (``functools.partial`` of it)."""
    return plan


def _fly_in_processes(
    runs: list[tuple[str, str, Case]],
    options: tuple[Any, ...],
    processes: int,
    done: Callable[[dict[str, Any]], None],
) -> list[dict[str, Any]]:
    """:func:`_fly_scored` of every run in ``processes`` spawned processes, the scores in the
    order of ``runs`` (``done`` called with each as it ends)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # A case's plan builder is a closure, which does not pickle: the plan is built here and sent.
    runs = [(a, k, c if c.plan is None else replace(c, plan=partial(_given, c.plan()))) for a, k, c in runs]
    scores: list[dict[str, Any] | None] = [None] * len(runs)
    with ProcessPoolExecutor(
        max_workers=min(processes, len(runs)), mp_context=multiprocessing.get_context("spawn")
    ) as pool:
        futures = {pool.submit(_fly_scored, a, k, c, options): i for i, (a, k, c) in enumerate(runs)}
        for future in as_completed(futures):
            score = future.result()
            scores[futures[future]] = score
            done(score)
    return [s for s in scores if s is not None]


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--airframes", default="coaxial,quadrotor", help="comma-separated: coaxial, quadrotor")
    p.add_argument("--agents", default="sensors", choices=("sensors", "oracle", "all"))
    add_case_arguments(p)
    p.add_argument("--json", type=Path, default=None, help="write every episode's scores here")
    p.add_argument("--trace", type=Path, default=None, help="write per-episode traces (.npz) here")
    p.add_argument(
        "--blind-weight",
        type=float,
        default=None,
        help="the sensor agents' route cost where the laser fixes no position (default: registered, 0)",
    )
    p.add_argument(
        "--true-tilt",
        action="store_true",
        help="counterfactual: the sensor agents' tilt filter given the true roll, pitch and gyro bias",
    )
    p.add_argument(
        "--navigate",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="replace a field of the sensor agents' NavigateConfig (repeatable), e.g. face_walls=false",
    )
    p.add_argument(
        "--no-rate-state",
        action="store_true",
        help="the coaxial sensor agent on NAVIGATE_AHRS_CONFIG (without the registered gyro-bias rate state)",
    )
    p.add_argument(
        "--plan-only",
        action="store_true",
        help="fly nothing: print each case's route, its longest blind stretch at the held heading(s) "
        "and at every heading, and its corner turns and holds (the coaxial's sensor agent)",
    )
    p.add_argument(
        "--bias-trace",
        action="store_true",
        help="fly each case with the sensor agent and print the filter's horizontal bias deviation: "
        "its start, floor, time to the floor and, from then on, with a fix and at most",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="processes the episodes are flown in (default 1; each case builds its own environment, "
        "so the scores are those of one process)",
    )
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    if args.jobs < 1:
        p.error(f"--jobs must be at least 1, got {args.jobs}")
    navigate = _config_fields(args.navigate)
    cases = selected_cases(args)
    kinds = ["sensors", "oracle"] if args.agents == "all" else [args.agents]
    runs = [(a, k, c) for k in kinds for a in args.airframes.split(",") for c in cases]
    for a in {a for a, _, _ in runs}:
        if a not in AIRFRAMES:
            raise SystemExit(f"unknown airframe {a!r}; use {', '.join(AIRFRAMES)}")
    airframes = list(dict.fromkeys(a for a, _, _ in runs))

    def table(head: list[str], row: Callable[[str, Case], list[str]]) -> int:
        """Print one markdown row per airframe and case (the case named by airframe where several)."""
        print("| case | " + " | ".join(head) + " |")
        print("|---" * (len(head) + 1) + "|")
        for airframe in airframes:
            for case in cases:
                name = case.name if len(airframes) == 1 else f"{airframe} {case.name}"
                print("| " + " | ".join([name, *row(airframe, case)]) + " |", flush=True)
        return 0

    def plan_row(airframe: str, case: Case) -> list[str]:
        r = plan_only(airframe, case, navigate)
        return [
            str(r["legs"]),
            f"{r['blind_flown']:.1f} / {r['blind_any_heading']:.1f} m",
            f"{r['start_turn_deg']} deg",
            str(r["corner_turns_deg"] or "-"),
            str(r["holds"] or "-"),
        ]

    def bias_row(airframe: str, case: Case) -> list[str]:
        b = bias_trace(airframe, case, navigate)
        return [
            f"{b['end_s']:.1f} s",
            f"{b['start']:.3f}",
            f"{b['floor']:.4f}",
            f"{b['floor_t']:.1f} s",
            f"{b['fixed_median']:.4f} / {b['fixed_max']:.3f}",
            f"{b['max_after']:.3f} m/s^2",
        ]

    if args.plan_only:
        head = ["legs", "longest blind stretch, held heading(s) / any heading", "start turn", "corner turns"]
        return table([*head, "holds"], plan_row)
    if args.bias_trace:
        head = ["end", "start", "floor", "at", "with a fix, median / max", "max from then on"]
        return table(head, bias_row)
    bar: Any = None
    if not args.no_progress:
        from tqdm import tqdm

        bar = tqdm(total=len(runs), unit="episode", file=sys.stderr)
    t0 = time.perf_counter()
    options = (args.trace, args.blind_weight, args.true_tilt, navigate, args.no_rate_state)

    def done(s: dict[str, Any]) -> None:
        if bar is not None:
            bar.update()
        else:
            print(json.dumps(s), file=sys.stderr)

    if args.jobs == 1:
        results: list[dict[str, Any]] = []
        for airframe, kind, case in runs:
            if bar is not None:
                bar.set_postfix_str(f"{airframe}-{kind} {case.name}")
            results.append(_fly_scored(airframe, kind, case, options))
            done(results[-1])
    else:
        results = _fly_in_processes(runs, options, args.jobs, done)
    if bar is not None:
        bar.close()
    rows = []
    for agent in dict.fromkeys(r["agent"] for r in results):
        for group in dict.fromkeys(r["group"] for r in results):
            eps = [r for r in results if r["agent"] == agent and r["group"] == group]
            if eps:
                rows.append((agent, group, summarise(eps)))
    print(markdown_table(rows))
    print(f"\n{len(results)} episodes in {time.perf_counter() - t0:.0f} s")
    if args.json is not None:
        args.json.write_text(json.dumps({"episodes": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
