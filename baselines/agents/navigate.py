"""Point-to-point flight through a known floor plan: grid A* on the plan, the waypoint reference and RPT.

The classical baseline of the Navigate tasks (``QuadNavigate-v0``, ``CoaxialNavigate-v0``). At the
first step of an episode :class:`NavigateAgent` plans on the episode's floor plan (the Navigate
environments draw a new one at every reset, so it is read then, as a mission's map would be
handed over before take-off):

1. the clearance grid of the plan's solids at the flight height (:mod:`baselines.planning.grid`,
   on :func:`uav_envs.maps.generator.free_grid`), the walls inflated by the vehicle's collision
   radius plus :attr:`NavigateConfig.margin`;
2. A* from the vehicle to the goal, kept to the middle of doors and corridors, and its corners
   pruned by line of sight (with :attr:`NavigateConfig.sight_margin` beyond the radius);
3. the thesis's waypoint loop: a reference that rests at each corner and runs a trapezoidal speed
   profile between them (:class:`~baselines.agents.waypoints.WaypointTrajectory`, section 5.6),
   tracked by the RPT outer loops (the quadrotor's (5.9)-(5.14), the coaxial's (4.58)-(4.64) over
   the inner loop of section 4.5; :class:`~baselines.control.stick.StickController`).

The registered ``*-navigate-oracle`` agents read the state from ``info["state"]`` (control and
planning quality without estimation). The goal is the mission's goal point
(``task.goal_point()``), not the observation's relative ``goal``.

Measured on the generated plans of seeds 0-9 (16 m x 12 m, a new plan each episode; ``uav-evaluate
--env uav_envs/QuadNavigate-v0 --agent quadrotor-navigate-oracle --episodes 10``): the quadrotor
reached the goal in 10 of 10 episodes without a collision, in 31.3 s on average (18.0-42.9 s), at
0.55 m/s; the coaxial helicopter 10 of 10, 28.5 s (15.9-37.5 s), 0.58 m/s. Planning (pure-Python A*
on 0.1 m cells) took 0.8-1.7 s per episode on the shared 2-core machine, once at the first step.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.agents.base import Agent, AgentError, AirframeName, Measures
from baselines.agents.waypoints import WaypointTrajectory
from baselines.control.stick import StickController
from baselines.geometry import wrap_angle
from baselines.planning.grid import (
    ClearanceGrid,
    PlanningError,
    astar,
    centre_passages,
    prune,
)
from uav_envs.frames import FloatArray

#: The mission of an episode: the floor plan and the goal point, NED [m] ``(3,)``.
Mission = Callable[[], tuple[Any, FloatArray]]


@dataclass(frozen=True)
class NavigateConfig:
    """Settings of :class:`NavigateAgent`.

    Attributes:
        speed: Cruise speed of the reference [m/s].
        acceleration: Acceleration of its speed profile [m/s^2].
        margin: Inflation beyond the collision radius: least clearance of a path cell [m].
        min_spare: Least clearance beyond the radius that the planner's last attempts keep
            (after the margin and half of it) [m]: a passage leaving less either side (a 0.9 m
            door for the quadrotor's 0.86 m) is no route, not one to graze the jambs on.
        sight_margin: Least clearance beyond the radius along a pruned straight leg [m].
        preferred: Clearance from which a grid step costs only its length [m].
        wall_weight: Extra step cost at zero clearance (see :func:`baselines.planning.grid.astar`).
        resolution: Grid cell [m].
        start_delay: Time at the start before moving [s].
        blind_weight: Extra step cost factor of the cells where the laser reaches no two crossing
            walls (:func:`baselines.planning.coverage.blind_cost`); only the sensor-only agent
            (:class:`~baselines.agents.navigate_sensors.SensorNavigateAgent`) plans with it.
            ``0`` plans on the clearance alone: with 2.0 for every route the coaxial reached the
            goal on 7 of the seeds 0-9 instead of 10 (docs/evaluation.md, Navigate). With
            ``face_walls`` it is taken only for a route with a blind stretch longer than
            ``blind_budget`` (the coaxial's registered agent: 1.0 beyond 1.5 m).
        sight_fraction: The reach of that test as a fraction of the laser's range [1].
        sight_min_face: Shortest plan face that test counts [m]: the line extractor's shortest
            segment (:class:`~baselines.features.LineExtractionConfig`, ``min_length``), since a
            shorter face (a door's jamb, a post's facet) never gives the localizer a line. With
            ``0`` the jambs of a door in the only wall in reach counted as the crossing direction
            and the coaxial flew into the door on one-direction fixes.
        face_walls: Only the sensor-only agent: hold the heading from which the laser's field of
            view sees two crossing walls along most of the route (the fewest and shortest
            stretches without, :meth:`~baselines.agents.navigate_sensors.SensorNavigateAgent.choose_heading`)
            instead of the start heading, turning to it before the route starts. ``False`` (the
            quadrotor's registered agent) keeps the start heading.
        blind_budget: With ``face_walls``: the longest stretch of the route without two crossing
            walls in view [m] that is flown as planned; a longer one has the route planned again
            with ``blind_weight`` (a blind cost for all routes moves the ordinary routes towards
            the walls, see ``blind_weight``).
        coverage_min_hits: Rays (5 degrees apart) that must meet a direction's faces for the
            heading's score to count it (``min_hits`` of
            :func:`baselines.planning.coverage.points_coverage`).
        heading_candidates: Headings tried for ``face_walls``, evenly spaced over the circle.
        heading_margin: Least gain in the blind score [m^2] for which ``face_walls`` turns away
            from the start heading.
        leg_headings: Only the sensor-only agent, with ``face_walls``: one heading per leg of the
            route (between the pruned corners) instead of one for the whole route. Each leg keeps
            the heading it is entered with unless another scores ``leg_margin`` less on that leg
            alone (:meth:`~baselines.agents.navigate_sensors.SensorNavigateAgent.choose_leg_headings`);
            where the heading changes the reference waits at the corner while the heading turns at
            ``turn_rate`` and ``turn_settle`` after (:class:`CornerTurns`). ``False`` (every
            registered agent) holds one heading.
        leg_margin: Least gain in a leg's blind score [m^2] for which ``leg_headings`` turns at
            the leg's first corner.
        blind_hold: Only the sensor-only agent, with ``face_walls``: the longest hold [s] of the
            reference at rest at the route's point before each stretch longer than
            ``blind_budget`` without two crossing walls in view at the heading held there (not a
            stretch from the route's start), until the estimator's horizontal acceleration bias is
            known within ``blind_hold_sigma`` (:class:`ReadyHold`); ``0`` never holds.
        blind_hold_sigma: See ``blind_hold`` [m/s^2]: the larger standard deviation of the
            filter's horizontal acceleration-bias estimate below which the hold ends.
        turn_rate: Rate of the heading reference's turn [rad/s].
        turn_settle: Time after the turn before the route starts [s].
        centre_passages: Where the route passes with less than ``margin`` beyond the radius (a
            door narrower than ``2 (radius + margin)``, planned with less margin), move the corners
            of the passage onto its middle on the plan's exact geometry and fly it as one straight
            leg (:func:`baselines.planning.grid.centre_passages`). ``False``: the pruned cell
            centres, up to half a cell off the middle (the route before this setting).
        narrow_speed: Cruise speed on such a passage's leg [m/s] (at most ``speed``).
        settle_tolerance: Before such a leg the reference holds at its first corner until the
            position the agent flies on is within this of it [m] and its speed below
            ``settle_speed`` (the RPT loops overshoot a corner by about 0.14 m after a 0.7 m/s
            leg, across the next leg where the route turns into the door; the quadrotor's sensor
            hover wanders by about 0.05 m, so a tighter tolerance is seldom met); ``0`` never holds.
        settle_speed: See ``settle_tolerance`` [m/s].
        settle_time: Longest hold before a tight leg [s].
    """

    speed: float = 0.7
    acceleration: float = 0.4
    margin: float = 0.12
    min_spare: float = 0.04
    sight_margin: float = 0.3
    preferred: float = 1.0
    wall_weight: float = 2.0
    resolution: float = 0.1
    start_delay: float = 0.5
    blind_weight: float = 0.0
    sight_fraction: float = 0.75
    sight_min_face: float = 0.3
    face_walls: bool = False
    blind_budget: float = math.inf
    heading_candidates: int = 24
    coverage_min_hits: int = 1
    heading_margin: float = 1.0
    leg_headings: bool = False
    leg_margin: float = 1.0
    blind_hold: float = 0.0
    blind_hold_sigma: float = 0.05
    turn_rate: float = 0.5
    turn_settle: float = 1.0
    centre_passages: bool = True
    narrow_speed: float = 0.3
    settle_tolerance: float = 0.05
    settle_speed: float = 0.1
    settle_time: float = 5.0

    def __post_init__(self) -> None:
        if self.coverage_min_hits < 1:
            raise AgentError(f"NavigateConfig.coverage_min_hits must be >= 1, got {self.coverage_min_hits!r}")
        if self.heading_candidates < 1:
            raise AgentError(
                f"NavigateConfig.heading_candidates must be >= 1, got {self.heading_candidates!r}"
            )
        for name in (
            "speed",
            "acceleration",
            "preferred",
            "resolution",
            "sight_fraction",
            "turn_rate",
            "narrow_speed",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise AgentError(f"NavigateConfig.{name} must be positive, got {v!r}")
        for name in (
            "margin",
            "min_spare",
            "sight_margin",
            "sight_min_face",
            "wall_weight",
            "start_delay",
            "blind_weight",
            "heading_margin",
            "leg_margin",
            "blind_hold",
            "blind_hold_sigma",
            "turn_settle",
            "settle_tolerance",
            "settle_speed",
            "settle_time",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise AgentError(f"NavigateConfig.{name} must be >= 0, got {v!r}")
        if self.blind_hold > 0.0 and not self.face_walls:
            raise AgentError(
                "NavigateConfig.blind_hold needs face_walls (its stretches are face_walls' score's)"
            )
        if self.leg_headings and not self.face_walls:
            raise AgentError(
                "NavigateConfig.leg_headings needs face_walls (the headings are its blind score's)"
            )
        if not self.blind_budget >= 0.0:  # math.inf allowed (never planned again), NaN refused
            raise AgentError(f"NavigateConfig.blind_budget must be >= 0, got {self.blind_budget!r}")


def clearance_grid(plan: Any, height: float, clearance: float, resolution: float = 0.1) -> ClearanceGrid:
    """The clearance grid of a plan's solids at a height over its bounds.

    Args:
        plan: A :class:`~uav_envs.maps.FloorPlan`.
        height: Flight height above the floor [m].
        clearance: Radius of the sphere for the vertical test: a solid counts if it reaches
            within this of the height (a table below the flight height counts when it is closer) [m].
        resolution: Cell size [m].
    """
    from uav_envs.maps.generator import free_grid

    (x0, x1), (y0, y1), _ = plan.bounds
    _, distance = free_grid(list(plan.solids), (x0, x1, y0, y1), height, clearance, resolution)
    return ClearanceGrid(distance, (float(x0), float(y0)), float(resolution))


def plan_route(
    plan: Any,
    start: FloatArray,
    goal: FloatArray,
    radius: float,
    config: NavigateConfig,
    cost: Callable[[ClearanceGrid], FloatArray] | None = None,
) -> FloatArray:
    """Corners of a collision-free route from ``start`` to ``goal``, rows ``(x, y, height)`` [m]:
    the route of :func:`plan_route_legs` without its legs' clearances."""
    return plan_route_legs(plan, start, goal, radius, config, cost)[0]


def plan_route_legs(
    plan: Any,
    start: FloatArray,
    goal: FloatArray,
    radius: float,
    config: NavigateConfig,
    cost: Callable[[ClearanceGrid], FloatArray] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Corners of a collision-free route from ``start`` to ``goal`` and the clearance of each leg.

    A* on the clearance grid, the straight ends, line-of-sight pruning; where an inner leg keeps
    less than the inflation (``radius + margin``: a door planned with less margin) and
    ``centre_passages`` is on, the corners of its passage are moved onto the passage's middle on the
    exact distance to the plan's solids and the passage flown as one straight leg
    (:func:`baselines.planning.grid.centre_passages`).

    Args:
        plan: The floor plan.
        start: NED start [m], shape ``(3,)``.
        goal: NED goal [m], shape ``(3,)``.
        radius: The vehicle's collision radius [m].
        config: The planner's settings.
        cost: Gives an extra per-cell cost factor (``>= 1``) on the clearance grid, for A* and
            the pruning (:func:`baselines.planning.grid.astar`, :func:`~baselines.planning.grid.prune`);
            ``None``: none.

    Returns:
        The route, shape ``(k, 3)``, ``k >= 2``: the start at its height, then the corners and
        the goal at the goal's height; and the grid clearance along each leg [m], shape
        ``(k - 1,)`` (:meth:`~baselines.planning.grid.ClearanceGrid.clearance_along`).

    Raises:
        PlanningError: If no route exists with the radius plus the margin, half the margin or
            ``min_spare``, nor with the radius plus ``min_spare`` among the solids that reach within the
            radius (not the radius plus the margin) of the flight height (the first that has one
            is flown).
    """
    height = float(-goal[2])
    hard = radius + config.margin
    grid = clearance_grid(plan, height, hard, config.resolution)
    extra = None if cost is None else cost(grid)
    # A plan narrower than the margin allows (a door under 2 (radius + margin) wide) is planned
    # again with half the margin, then none: closer to the jambs rather than no route at all.
    # Last, a low solid (a shelf, a crate) that the planning sphere's margin reaches below the
    # flight height but the vehicle's own radius does not is taken as clear: with it, an end
    # beside it had no room at all.
    errors: list[PlanningError] = []
    least = min(config.min_spare, config.margin)
    # (the vertical test's radius, the slack): the grid is built again only for the last.
    attempts = [(hard, config.margin), (hard, 0.5 * config.margin), (hard, least)]
    if config.margin > 0.0:
        attempts.append((radius, least))
    for band, slack in attempts:
        if band != hard:
            hard = band
            grid = clearance_grid(plan, height, hard, config.resolution)
            extra = None if cost is None else cost(grid)
        try:
            ends = [_search_end(grid, np.asarray(p, dtype=np.float64)[:2], name, radius, radius + slack)
                    for name, p in (("start", start), ("goal", goal))]  # fmt: skip
            cells = astar(grid, ends[0], ends[1], radius + slack, config.preferred, config.wall_weight, extra)
            break
        except PlanningError as exc:
            errors.append(exc)
    else:
        tried = f"with the margin halved, with {least:g} m to spare" + (
            ", and with solids within the vehicle's radius of the flight height alone"
            if len(attempts) > 3
            else ""
        )
        raise PlanningError(f"{errors[0]}; also {tried}") from errors[-1]
    # A start or goal inside the margin is joined to the search's end by a straight leg.
    cells = np.vstack([start[:2], cells, goal[:2]])
    keep = np.ones(len(cells), dtype=bool)
    keep[1] = not np.array_equal(cells[1], cells[0])
    keep[-2] = not np.array_equal(cells[-2], cells[-1])
    tight = radius + config.sight_margin
    corners = prune(grid, cells[keep], tight, extra)
    legs = [grid.clearance_along(a, b) for a, b in itertools.pairwise(corners)]
    narrow = narrow_clearance(radius, config)
    if min(legs[1:-1], default=math.inf) < narrow:
        exact = SolidDistance(plan, height, hard, grid)
        if config.centre_passages:
            corners = centre_passages(grid, exact, corners, tight, narrow)
            legs = [grid.clearance_along(a, b) for a, b in itertools.pairwise(corners)]
        # The grid's distances run between cell centres and can exceed the true clearance by up
        # to a cell: the inner legs' exact clearance decides whether the vehicle fits.
        spare = _least_spare(exact, corners, radius)
        if spare < least:
            raise PlanningError(
                f"the route found passes {max(spare, 0.0):.2f} m beside the vehicle (radius {radius:.2f} m) "
                f"at its narrowest, under the {least:g} m to spare asked (min_spare): a passage "
                f"about {2.0 * (radius + max(spare, 0.0)):.2f} m wide"
            )
    heights = np.full(len(corners), height)
    heights[0] = float(-start[2])
    return np.column_stack([corners, heights]), np.array(legs)


def _least_spare(exact: SolidDistance, corners: FloatArray, radius: float, step: float = 0.02) -> float:
    """Least exact clearance beyond ``radius`` along the inner legs of ``corners`` (every leg but
    the first and the last, which join a start or a goal inside the margin), sampled every
    ``step`` [m]; ``inf`` without inner legs."""
    least = math.inf
    for a, b in itertools.pairwise(np.asarray(corners, dtype=np.float64)[1:-1, :2]):
        n = max(2, math.ceil(float(np.hypot(*(b - a))) / step) + 1)
        points = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        least = min(least, float(exact(points).min()) - radius)
    return least


class SolidDistance:
    """Exact horizontal distance of points to a plan's solids at one height, and to a grid's edge.

    The solids are those :func:`uav_envs.maps.generator.free_grid` counts at ``height`` for a
    sphere of radius ``clearance`` (the same vertical test); the rectangle of ``grid`` bounds the
    free space as the grid's ring of occupied cells does. A point inside a solid has distance 0.

    Args:
        plan: The floor plan.
        height: Flight height above the floor [m].
        clearance: Radius of the vertical test [m].
        grid: The clearance grid whose extent bounds the free space.
    """

    def __init__(self, plan: Any, height: float, clearance: float, grid: ClearanceGrid) -> None:
        import shapely

        polys = [
            s.polygon()
            for s in plan.solids
            if s.kind not in ("floor", "ceiling") and s.z_min - clearance <= height <= s.z_max + clearance
        ]
        x0, y0 = grid.origin
        nx, ny = grid.distance.shape
        x1, y1 = x0 + nx * grid.resolution, y0 + ny * grid.resolution
        inner = shapely.box(x0, y0, x1, y1)
        frame = shapely.box(x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0).difference(inner)
        self._solids = shapely.union_all([*polys, frame])

    def __call__(self, points: FloatArray) -> FloatArray:
        """Distances [m], shape ``(n,)``, of points ``(x, y)`` [m], shape ``(n, 2)``."""
        import shapely

        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return np.asarray(shapely.distance(self._solids, shapely.points(p)), dtype=np.float64)


def _search_end(grid: ClearanceGrid, xy: FloatArray, name: str, radius: float, hard: float) -> FloatArray:
    """Where A* starts or ends for a route end ``xy`` [m]: the point itself where its cell has the
    planning clearance ``hard``, else the nearest cell centre that has it within ``hard``.

    Generated plans place starts and goals a cell beyond their own clearance
    (:func:`uav_envs.maps.generator.generate_floor_plan`), which can be less than a vehicle's radius
    plus the planner's margin; such an end is reached by a straight leg of at most ``hard`` from
    the inflated free space, if the vehicle itself (``radius``) fits at it.

    Raises:
        PlanningError: If the end's cell has less than ``radius`` clearance, or no cell with
            ``hard`` lies within ``hard`` of it.
    """
    d = float(grid.distance[grid.cell(xy)])
    if d >= hard:
        return xy
    near = grid.nearest_clear(xy, hard, hard) if d >= radius else None
    if near is None or grid.clearance_along(xy, near) < radius:
        raise PlanningError(
            f"the {name} {xy.round(3).tolist()} has {d:.2f} m clearance and no cell with the "
            f"{hard:.2f} m asked (radius {radius:.2f} m plus the margin) within {hard:.2f} m"
        )
    return near


def route_trajectory(
    route: FloatArray,
    legs: FloatArray,
    radius: float,
    config: NavigateConfig,
    tight: NDArray[np.bool_] | None = None,
) -> WaypointTrajectory:
    """The waypoint reference along a route: ``speed``, and ``narrow_speed`` on its narrow passages
    (:func:`tight_legs` of the legs' clearances ``legs`` [m], or ``tight``, per leg, shape
    ``(k - 1,)``, where given: a route whose legs were split keeps the flags of the legs it was
    split from, its first and last leg's included)."""
    narrow = tight_legs(legs, radius, config) if tight is None else np.asarray(tight, dtype=bool)
    speeds = np.where(narrow, min(config.narrow_speed, config.speed), config.speed)
    return WaypointTrajectory(route, config.speed, config.acceleration, config.start_delay, speeds=speeds)


def narrow_clearance(radius: float, config: NavigateConfig) -> float:
    """Grid clearance [m] below which a leg is a narrow passage: the inflation ``radius + margin``
    plus one cell, since the grid's distances run between cell centres and so exceed the true
    clearance by up to a cell (a leg with less may keep less than the inflation)."""
    return radius + config.margin + config.resolution


def tight_legs(legs: FloatArray, radius: float, config: NavigateConfig) -> NDArray[np.bool_]:
    """Which legs of clearance ``legs`` [m] are narrow passages (bool, shape of ``legs``): the inner
    legs (not the first or the last, which join a route end that may lie inside the inflation)
    with less grid clearance than :func:`narrow_clearance`: the inflation the route may not keep
    (a door under about ``2 (radius + margin)``)."""
    d = np.asarray(legs, dtype=np.float64)
    out = d < narrow_clearance(radius, config)
    out[[0, -1]] = False
    return out


class SettleHold:
    """Holds a route's reference at the first corner of each tight leg until the vehicle has settled.

    The waypoint reference rests at every corner for an instant only, and the RPT loops lag it:
    after a 0.7 m/s leg the vehicle overshoots a corner by about 0.1 m and starts the next leg
    from there. Before a leg through a narrow door that is the whole room the door leaves. So the
    reference's clock stops at such a corner (the reference there at rest, no feed-forward) until
    the position flown on is within ``settle_tolerance`` of it and the speed below
    ``settle_speed``, or ``settle_time`` has passed.

    Args:
        trajectory: The route's reference.
        tight: Per leg, whether to settle before it, shape ``(k - 1,)`` (the first leg never: the
            start is at rest).
        config: ``settle_tolerance``, ``settle_speed``, ``settle_time``.
    """

    def __init__(
        self, trajectory: WaypointTrajectory, tight: NDArray[np.bool_], config: NavigateConfig
    ) -> None:
        self.trajectory = trajectory
        self.pending = {int(i) for i in np.flatnonzero(np.asarray(tight, dtype=bool)) if i > 0}
        self.config = config
        #: Time the clock has been held so far [s].
        self.delay = 0.0
        self._held = 0.0

    def reference(
        self, tau: float, dt: float, position: FloatArray, velocity: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The reference at route time ``tau`` [s] (less the time held) for the vehicle at
        ``position`` with ``velocity`` (NED [m], [m/s]), advancing the hold by ``dt`` [s]."""
        c, traj = self.config, self.trajectory
        tau = tau - self.delay
        if c.settle_tolerance > 0.0 and self.pending:
            i = int(np.searchsorted(traj.starts, tau, side="right") - 1)
            if i in self.pending:
                corner = traj.points[i]
                off = float(np.hypot(*(np.asarray(position, dtype=np.float64)[:2] - corner[:2])))
                speed = float(np.hypot(*np.asarray(velocity, dtype=np.float64)[:2]))
                settled = off <= c.settle_tolerance and speed <= c.settle_speed
                if settled or self._held >= c.settle_time:
                    self.pending.discard(i)
                else:
                    self._held += dt
                    self.delay += tau - float(traj.starts[i])
                    return corner.copy(), np.zeros(3), np.zeros(3)
            else:
                self._held = 0.0
        return traj.at(tau)


class RouteReference(Protocol):
    """A route's reference with holds: its trajectory, the time its clock has been held [s] and
    the reference at a route time (:class:`SettleHold`, :class:`ReadyHold`)."""

    @property
    def trajectory(self) -> WaypointTrajectory: ...

    @property
    def delay(self) -> float: ...

    def reference(
        self, tau: float, dt: float, position: FloatArray, velocity: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]: ...


class ReadyHold:
    """Holds a route's reference at rest at given corners until the vehicle is ready, at most a time.

    When the route's clock (less the holds of ``hold``) reaches one of ``corners``, the reference
    stays at that corner, at rest and without feed-forward, until :attr:`ready` is set (by the
    caller, each step) or ``longest`` has passed; then the clock runs on from the corner's
    instant. Each corner is held once.

    Args:
        hold: The route's reference with its settling holds (:class:`SettleHold`).
        corners: Indices of the corners to hold at (``0`` the route's start).
        longest: Longest hold at one corner [s], ``>= 0``.

    Attributes:
        ready: Whether the vehicle may go on (set by the caller before :meth:`reference`).
        held: The time held at each corner passed so far [s], in order.
    """

    def __init__(self, hold: RouteReference, corners: Sequence[int], longest: float) -> None:
        if not (math.isfinite(longest) and longest >= 0.0):
            raise AgentError(f"longest must be >= 0, got {longest!r}")
        n = len(hold.trajectory.points)
        if any(not 0 <= int(i) < n - 1 for i in corners):
            raise AgentError(
                f"corners must be indices of the route's corners before its end (< {n - 1}), got {corners!r}"
            )
        self.hold = hold
        self.pending = {int(i) for i in corners}
        self.longest = float(longest)
        self.ready = False
        self.held: list[float] = []
        self._own = 0.0
        self._held = 0.0

    @property
    def trajectory(self) -> WaypointTrajectory:
        """The route's trajectory (``hold``'s)."""
        return self.hold.trajectory

    @property
    def delay(self) -> float:
        """Time the route's clock has been held, here and by ``hold`` [s]."""
        return self._own + self.hold.delay

    def reference(
        self, tau: float, dt: float, position: FloatArray, velocity: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The reference at route time ``tau`` [s] (less the time held), advancing a hold by ``dt`` [s]."""
        traj = self.trajectory
        tau = tau - self._own
        while self.pending:
            # The first corner still to hold at, once the clock has reached it (a leg shorter
            # than a step, even one of no length, is not stepped over).
            i = min(self.pending)
            route_t = tau - self.hold.delay
            if route_t < float(traj.starts[i]):
                break
            if self.ready or self._held >= self.longest:
                self.pending.discard(i)
                self.held.append(self._held)
                self._held = 0.0
                continue
            self._held += dt
            self._own += route_t - float(traj.starts[i])
            return traj.points[i].copy(), np.zeros(3), np.zeros(3)
        return self.hold.reference(tau, dt, position, velocity)


class CornerTurns:
    """Turns the held heading at the route's corners: one heading per leg, the reference at rest
    at a corner while the heading turns.

    When the route's clock (less the holds of ``hold``) reaches the start of a leg whose heading
    differs from the leg before, the position reference stays at that corner, at rest and without
    feed-forward, while the heading reference turns from the one heading to the other by the
    shorter way at ``turn_rate`` and then holds it for ``settle``; then the route's clock runs on
    from that corner's instant. The heading reference is so continuous and turns at ``turn_rate``
    at most; the position, velocity and acceleration references stay those of the route in the
    map frame (NED), whatever the heading. A tight leg's settling (``hold``) comes after the turn.

    Args:
        hold: The route's reference with its holds (:class:`SettleHold`, :class:`ReadyHold`).
        headings: Heading of each leg [rad], shape ``(k - 1,)`` for ``k`` corners.
        turn_rate: Rate of the turns [rad/s], positive.
        settle: Time at the corner after a turn [s], ``>= 0``.

    Raises:
        AgentError: For headings of another shape or not finite, or a rate or settle out of range.
    """

    def __init__(self, hold: RouteReference, headings: ArrayLike, turn_rate: float, settle: float) -> None:
        h = np.asarray(headings, dtype=np.float64)
        legs = len(hold.trajectory.points) - 1
        if h.shape != (legs,) or not np.all(np.isfinite(h)):
            raise AgentError(f"headings must be {legs} finite headings (one per leg), got shape {h.shape}")
        if not (math.isfinite(turn_rate) and turn_rate > 0.0):
            raise AgentError(f"turn_rate must be positive, got {turn_rate!r}")
        if not (math.isfinite(settle) and settle >= 0.0):
            raise AgentError(f"settle must be >= 0, got {settle!r}")
        self.hold = hold
        self.headings = h
        self.turn_rate = float(turn_rate)
        self.settle = float(settle)
        #: Leg index -> the turn into it [rad] (shorter way), for each leg whose heading changes.
        turns = {i: wrap_angle(float(h[i] - h[i - 1])) for i in range(1, legs)}
        self.turns = {i: turn for i, turn in turns.items() if turn}
        self.pending = sorted(self.turns)
        #: Time the route's clock has been held for the turns so far [s].
        self.delay = 0.0
        #: The heading reference [rad].
        self.yaw = float(h[0])
        self._began: float | None = None

    def duration(self, turn: float) -> float:
        """Time at a corner for a turn of ``turn`` [rad]: the turn at ``turn_rate`` and the settling [s]."""
        return abs(turn) / self.turn_rate + self.settle

    def reference(
        self, tau: float, dt: float, position: FloatArray, velocity: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, float]:
        """Position, velocity, acceleration references (NED [m], [m/s], [m/s^2]) and the heading
        reference [rad] at route time ``tau`` [s] (less the time held) for the vehicle at
        ``position`` with ``velocity``; ``dt`` [s] is passed on to ``hold``."""
        traj = self.hold.trajectory
        while self.pending:
            i = self.pending[0]
            if self._began is None:
                route_t = tau - self.delay - self.hold.delay
                if route_t < float(traj.starts[i]):
                    break
                # Back to the corner's instant, where the reference is at rest.
                self.delay += route_t - float(traj.starts[i])
                self._began = tau
            turn = self.turns[i]
            elapsed = tau - self._began
            if elapsed < self.duration(turn):
                done = min(self.turn_rate * elapsed, abs(turn))
                self.yaw = wrap_angle(float(self.headings[i - 1]) + math.copysign(done, turn))
                return traj.points[i].copy(), np.zeros(3), np.zeros(3), self.yaw
            self.delay += self.duration(turn)
            self._began = None
            self.pending.pop(0)
            self.yaw = float(self.headings[i])
        pr, vr, ar = self.hold.reference(tau - self.delay, dt, position, velocity)
        return pr, vr, ar, self.yaw


class NavigateAgent(Agent):
    """Plan on the known plan, fly the route with the waypoint reference and RPT, on the true state.

    Args:
        airframe: ``"quadrotor"`` or ``"coaxial"``.
        dt: Control period [s].
        radius: Collision radius of the vehicle [m].
        mission: Returns the episode's floor plan and goal point (NED) after ``reset``.
        config: Planner and reference settings.
        controller: Stick controller (default the thesis's of the airframe).
    """

    measures: ClassVar[Measures] = "oracle"

    def __init__(
        self,
        airframe: AirframeName,
        dt: float,
        radius: float,
        mission: Mission,
        config: NavigateConfig | None = None,
        controller: StickController | None = None,
    ) -> None:
        if airframe not in ("quadrotor", "coaxial"):
            raise AgentError(f"unknown airframe {airframe!r}")
        if not radius > 0.0:
            raise AgentError(f"radius must be positive, got {radius}")
        self.airframe = airframe
        self.dt = float(dt)
        self.radius = float(radius)
        self.mission = mission
        self.config = config or NavigateConfig()
        self.controller = controller if controller is not None else StickController(airframe, dt)
        #: The route of the episode, rows ``(x, y, height)`` [m] (``None`` before the first step).
        self.route: FloatArray | None = None
        self.trajectory: WaypointTrajectory | None = None
        self.hold: SettleHold | None = None
        self.yaw_ref = 0.0
        self.t0 = 0.0

    def reset(self, seed: int | None = None) -> None:
        """Forget the route (the next step plans on the episode's plan) and the controller's state."""
        self.controller.reset()
        self.route = None
        self.trajectory = None
        self.hold = None

    def start(self, position: FloatArray, yaw: float, t: float) -> None:
        """Plan the route from ``position`` (NED [m]) and hold heading ``yaw`` [rad] along it."""
        plan, goal = self.mission()
        c = self.config
        self.route, legs = plan_route_legs(plan, np.asarray(position, dtype=np.float64), goal, self.radius, c)
        self.trajectory = route_trajectory(self.route, legs, self.radius, c)
        self.hold = SettleHold(self.trajectory, tight_legs(legs, self.radius, c), c)
        self.yaw_ref = float(yaw)
        self.t0 = float(t)

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from ``info["state"]`` and the route's reference at ``info["t"]``."""
        st = info["state"]
        t = float(info.get("t", 0.0))
        if self.trajectory is None:
            self.start(np.asarray(st["position"], dtype=np.float64), float(st["euler"][2]), t)
        assert self.trajectory is not None and self.hold is not None
        pr, vr, ar = self.hold.reference(t - self.t0, self.dt, st["position"], st["velocity"])
        return self.controller.command(
            st["position"], st["velocity"], st["euler"], st["body_rates"], pr, vr, ar[:2], self.yaw_ref
        )


__all__ = [
    "CornerTurns",
    "NavigateAgent",
    "NavigateConfig",
    "ReadyHold",
    "RouteReference",
    "SettleHold",
    "SolidDistance",
    "clearance_grid",
    "narrow_clearance",
    "plan_route",
    "plan_route_legs",
    "route_trajectory",
    "tight_legs",
]
