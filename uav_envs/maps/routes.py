"""A wall-following route for a floor plan that has none: the free space eroded by the set distance.

The wall-following task (:mod:`uav_envs.tasks.wall_follow`) follows a plan's ``wall_loop`` path
from its ``wall_follow`` start. For a plan with neither (a generated plan, a user's plan),
:func:`with_wall_loop` lays one: the outer boundary of the free space at flight height eroded by
the set distance of thesis section 4.7 (1.4 m) -- the curve at that distance from the nearest
structure, square in an inside corner and an arc round a protruding one -- run with the structure
on the left, and a start on its longest straight piece clear of what stands above or below the
flight height.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry import Point, Polygon
from shapely.geometry import box as shapely_box
from shapely.geometry.polygon import orient

#: The set distance of the task (section 4.7) [m].
DISTANCE = 1.4
#: The shortest straight piece of a loop that a start is put on [m].
MIN_STRAIGHT = 2.0


#: The plans' bounds lie this far inside the wall faces (a rotor radius) [m].
BOUNDS_MARGIN = 0.2


#: A start is put where nothing within this height of the flight height is nearer than
#: START_CLEARANCE (the task perturbs it by 0.2 m; the environment wants 0.25 m to every solid) [m].
START_BAND = 0.4
START_CLEARANCE = 0.7


class RouteError(ValueError):
    """No wall-following route can be laid in a plan."""


def free_space(plan: Any, height: float) -> Any:
    """The free space at ``height``: the bounds (widened to the wall faces) less every solid's section.

    Args:
        plan: A :class:`uav_envs.maps.FloorPlan`.
        height: Height of the cut [m].

    Returns:
        A shapely (multi)polygon in the plan frame ``(x, y)`` [m].
    """
    from uav_envs.maps.geometry import cross_section

    (x0, x1), (y0, y1), _ = plan.bounds
    m = BOUNDS_MARGIN
    return shapely_box(x0 - m, y0 - m, x1 + m, y1 + m).difference(cross_section(list(plan.solids), height))


def inside_free_space(plan: Any, height: float) -> Any:
    """The part of :func:`free_space` that holds the plan's starts: the building's inside.

    The bounds are a box; where the outer walls are not (an L- or T-shaped building), the box
    also holds free space outside them, which a route must not follow. The piece taken is the
    one that holds the plan's first start (or lies nearest it), with every other piece that
    holds a start of the plan.

    Args:
        plan: A :class:`uav_envs.maps.FloorPlan`.
        height: Height of the cut [m].

    Returns:
        A shapely (multi)polygon in the plan frame ``(x, y)`` [m].
    """
    free = free_space(plan, height)
    pieces = [g for g in getattr(free, "geoms", [free]) if not g.is_empty]
    starts = [Point(*pose.position) for pose in plan.starts.values()]
    if len(pieces) <= 1 or not starts:
        return free
    first = min(pieces, key=lambda g: g.distance(starts[0]))
    kept = [g for g in pieces if g is first or any(g.contains(p) for p in starts)]
    return shapely.union_all(kept)


def solids_near(plan: Any, height: float, band: float) -> Any:
    """Union of the footprints of the walls, pillars and obstacles that reach within ``band`` [m]
    of ``height`` [m] (shapely geometry, possibly empty)."""
    polys = [
        s.polygon()
        for s in plan.solids
        if s.kind in ("wall", "pillar", "obstacle") and s.z_max >= height - band and s.z_min <= height + band
    ]
    return shapely.union_all(polys) if polys else Polygon()


def wall_loop(
    plan: Any,
    height: float,
    seed_point: ArrayLike | None = None,
    distance: float = DISTANCE,
    tolerance: float = 0.05,
) -> tuple[np.ndarray, tuple[float, float, float]]:
    """A left-wall-following loop and a start on it.

    The loop is the outer boundary of the building's free space (:func:`inside_free_space`)
    eroded by ``distance`` (its part nearest ``seed_point``, or the largest part): the curve at
    ``distance`` from the nearest structure (square in an inside corner, an arc round a
    protruding one), run with the structure on the left (the erosion's exterior
    counter-clockwise in ``(x, y)``, whose left in NED is the outside). It is cut open at the
    start, the middle of its longest straight piece.

    Args:
        plan: A :class:`uav_envs.maps.FloorPlan`.
        height: Flight height [m].
        seed_point: A point of the free space to follow the walls of, ``(x, y)`` [m]; ``None``:
            the largest room (the largest part of the eroded free space).
        distance: The set distance [m].
        tolerance: Simplification of the loop [m].

    Returns:
        ``(waypoints (k, 3) [x, y, height], (x, y, yaw) of the start [m, m, rad])``; the
        waypoints start and end at the start.

    Raises:
        RouteError: If the eroded region is empty or has no straight piece of 2 m.
    """
    region = inside_free_space(plan, height).buffer(-distance, quad_segs=16)
    parts = [g for g in getattr(region, "geoms", [region]) if not g.is_empty]
    if not parts:
        raise RouteError(f"{plan.name}: no free space {distance} m from the walls")
    if seed_point is None:
        part = max(parts, key=lambda g: g.area)
    else:
        seed_xy = np.asarray(seed_point, dtype=np.float64).reshape(-1)
        p = Point(float(seed_xy[0]), float(seed_xy[1]))
        part = min(parts, key=lambda g: g.distance(p))
    ring = np.asarray(orient(Polygon(part.exterior), 1.0).exterior.simplify(tolerance).coords)[:-1]
    edges = np.roll(ring, -1, axis=0) - ring
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    # The start: the middle of the longest straight piece clear of what stands above or below
    # the flight height within START_BAND (a table top the vehicle's body would touch).
    near = solids_near(plan, height, START_BAND)
    i = -1
    for j in np.argsort(-lengths, kind="stable"):
        mid = ring[j] + 0.5 * edges[j]
        if lengths[j] >= MIN_STRAIGHT and near.distance(Point(*mid)) >= START_CLEARANCE:
            i = int(j)
            break
    if i < 0:
        raise RouteError(f"{plan.name}: the loop has no clear straight piece of {MIN_STRAIGHT} m for a start")
    start = ring[i] + 0.5 * edges[i]
    yaw = math.atan2(float(edges[i, 1]), float(edges[i, 0]))
    order = np.vstack([start, np.roll(ring, -(i + 1), axis=0), start])
    path = np.column_stack([order, np.full(len(order), float(height))])
    return path, (float(start[0]), float(start[1]), yaw)


def with_wall_loop(plan: Any, height: float = 1.0) -> Any:
    """``plan`` with a ``wall_follow`` start and a ``wall_loop`` path laid by :func:`wall_loop`.

    A plan that has both keeps its own and is returned as it is.

    Args:
        plan: A :class:`uav_envs.maps.FloorPlan`.
        height: Flight height of the route [m].

    Returns:
        A :class:`~uav_envs.maps.FloorPlan` (its goals dropped: the task has none).

    Raises:
        RouteError: If no route can be laid (see :func:`wall_loop`).
    """
    from uav_envs.maps import FloorPlan

    if "wall_follow" in plan.starts and "wall_loop" in plan.waypoints:
        return plan
    path, (x, y, yaw) = wall_loop(plan, height)
    doc = plan.to_dict()
    doc["starts"] = {"wall_follow": {"position": [x, y], "height": height, "yaw_deg": math.degrees(yaw)}}
    doc["waypoints"] = {"wall_loop": path.tolist()}
    doc.pop("goals", None)
    return FloorPlan.from_dict(doc, source=f"{plan.source} + wall_loop")
