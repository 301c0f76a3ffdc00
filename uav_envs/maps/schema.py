"""The floor-plan YAML schema: parsing and validating a document, and writing a plan back.

The format is documented in ``docs/floor_plans.md``. In short (NED ``x`` north, ``y``
east, metres; heights above the floor, metres; angles in degrees in the file)::

    name: corner
    description: Two perpendicular walls (thesis section 4.7)
    wall_angle_deg: 90            # walls at multiples of this angle (section 9.2.1)
    bounds: {x: [-1, 8], y: [-1, 8], height: [0, 3]}   # the flight volume
    ceiling: 3.2                  # optional ceiling height
    floor_texture: {seed: 7, cell: 0.2}
    wall_texture: {color: [0.85, 0.85, 0.8]}
    walls:
      - points: [[0, 0], [0, 8]]  # a polyline of wall centre lines
        thickness: 0.2
        height: 3.0
        openings:                 # doors and windows, per polyline segment
          - {segment: 0, offset: 2.0, width: 0.9, bottom: 0.0, top: 2.0, kind: door}
    pillars:
      - {shape: box, center: [5, 5], size: [0.5, 0.5], yaw_deg: 0, height: 3.0}
      - {shape: cylinder, center: [6, 2], radius: 0.3, height: 3.0}
    obstacles:
      - {name: table, shape: box, center: [3, 4], size: [1.2, 0.6], z: [0.70, 0.75]}
    starts:   {hover: {position: [2, 2], height: 1.0, yaw_deg: 0}}
    goals:    {target: {position: [5, 5], height: 1.0}}
    waypoints: {square: [[2, 2, 1], [5, 2, 1]]}
    magnetic_disturbances: [{center: [4, 4], radius: 1.0, yaw_error_deg: 15}]

:func:`parse_floor_plan` (behind :meth:`FloorPlan.from_dict`) checks everything before it
builds anything, so a malformed plan raises :class:`MapError` (naming the file, the entry and
the fault) and never yields a half-built world. :func:`floor_plan_to_dict` is its inverse.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from shapely.geometry import Point

from uav_envs.frames import FloatArray
from uav_envs.maps.compile import FLOOR_MARGIN
from uav_envs.maps.geometry import Box, Cylinder, Solid
from uav_envs.maps.model import FloorPlan, MagneticZone, Opening, Pose, Wall

#: Largest deviation of a wall segment's direction from a multiple of ``wall_angle_deg`` [deg].
WALL_ANGLE_TOL_DEG = 0.05


#: Smallest ``wall_angle_deg`` [deg] (90 / 900): finer angles are below the tolerance above.
MIN_WALL_ANGLE_DEG = 0.1
#: Limits on the size of a plan, so that an untrusted file cannot take minutes or gigabytes.
#: The packaged and generated plans stay far below them (at most 11 walls, 25 wall points,
#: 14 openings and 9 pillars and obstacles).
MAX_WALLS = 1000
#: Most wall points, all walls together.
MAX_WALL_POINTS = 10_000
#: Most openings, all walls together.
MAX_OPENINGS = 2000
#: Most pillars and obstacles together.
MAX_SOLIDS = 1000
#: Most entries in each of ``starts``, ``goals``, ``waypoints`` and ``magnetic_disturbances``.
MAX_NAMED = 1000
#: Most waypoints, all paths together.
MAX_WAYPOINT_POINTS = 10_000
#: Smallest ``floor_texture.cell`` [m].
MIN_TEXTURE_CELL = 0.02
#: Most rectangles in the floor texture (``1.2 * floor area / cell**2``, see
#: :func:`uav_envs.maps.texture.floor_texture`); about 3 s of drawing.
MAX_TEXTURE_RECTANGLES = 100_000
#: Largest ``floor_texture.seed`` (integers up to it are exact as floats).
MAX_TEXTURE_SEED = 2**53
#: Horizontal clearance of a start or goal from every solid at its height [m]: the rotor
#: radius of the smaller airframe, the coaxial's 0.25 m (Table 4.2), so that no vehicle starts
#: with a rotor inside a solid.
POINT_CLEARANCE = 0.25
#: Longest value ``repr`` in a message [characters].
MESSAGE_VALUE_CHARS = 80


class MapError(ValueError):
    """A floor plan is malformed; the message names the file, the entry and the fault."""


def short_repr(value: Any, limit: int = MESSAGE_VALUE_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters (``...`` marks a cut), for messages."""
    try:
        text = repr(value)
    except ValueError:  # an integer with too many digits to print
        text = f"<{type(value).__name__} too long to print>"
    return text if len(text) <= limit else f"{text[: limit - 3]}..."


# ------------------------------------------------------------------------------------ parsing
_TOP_KEYS = {
    "name",
    "description",
    "bounds",
    "walls",
    "pillars",
    "obstacles",
    "starts",
    "goals",
    "waypoints",
    "magnetic_disturbances",
    "wall_angle_deg",
    "ceiling",
    "floor_texture",
    "wall_texture",
}
_REQUIRED_TOP = {"name", "bounds", "walls", "starts"}


class _Ctx:
    """Builds messages that name the file and the entry."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, what: str) -> MapError:
        if len(what) > 4 * MESSAGE_VALUE_CHARS:
            what = what[: 4 * MESSAGE_VALUE_CHARS - 3] + "..."
        return MapError(f"{self.source}: {where}: {what}")

    def count(self, n: int, where: str, limit: int, what: str) -> None:
        if n > limit:
            raise self.fail(where, f"{n} {what}, over the limit of {limit}")

    def mapping(self, value: Any, where: str, allowed: set[str], required: set[str]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(where, f"expected a mapping, got {type(value).__name__}")
        unknown = sorted(set(map(str, value)) - allowed)
        if unknown:
            raise self.fail(where, f"unknown key(s) {unknown}; allowed: {sorted(allowed)}")
        missing = sorted(required - set(value))
        if missing:
            raise self.fail(where, f"missing field(s) {missing}")
        return value

    def number(self, value: Any, where: str, *, positive: bool = False, nonneg: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where, f"expected a number, got {short_repr(value)}")
        try:
            v = float(value)
        except OverflowError:
            raise self.fail(where, f"number too large, got {short_repr(value)}") from None
        if not math.isfinite(v):
            raise self.fail(where, f"must be finite, got {v}")
        if positive and v <= 0:
            raise self.fail(where, f"must be positive, got {v}")
        if nonneg and v < 0:
            raise self.fail(where, f"must be non-negative, got {v}")
        return v

    def vector(self, value: Any, where: str, n: int) -> tuple[float, ...]:
        if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != n:
            raise self.fail(where, f"expected a list of {n} numbers, got {short_repr(value)}")
        return tuple(self.number(v, f"{where}[{i}]") for i, v in enumerate(value))

    def interval(self, value: Any, where: str) -> tuple[float, float]:
        lo, hi = self.vector(value, where, 2)
        if not lo < hi:
            raise self.fail(where, f"expected [low, high] with low < high, got {[lo, hi]}")
        return lo, hi

    def seq(self, value: Any, where: str) -> Sequence[Any]:
        if value is None:
            return []
        if not isinstance(value, Sequence) or isinstance(value, str):
            raise self.fail(where, f"expected a list, got {type(value).__name__}")
        return value


def _parse_solid(ctx: _Ctx, item: Any, where: str, kind: str, default_height: float | None) -> Solid:
    keys = {"name", "shape", "center", "size", "yaw_deg", "radius", "height", "z"}
    m = ctx.mapping(item, where, keys, {"shape", "center"})
    shape = m["shape"]
    center = ctx.vector(m["center"], f"{where}.center", 2)
    name = str(m.get("name", where))
    if "z" in m and "height" in m:
        raise ctx.fail(where, "give either 'z' ([bottom, top]) or 'height', not both")
    if "z" in m:
        z0, z1 = ctx.interval(m["z"], f"{where}.z")
        if z0 < 0:
            raise ctx.fail(f"{where}.z", f"bottom must be at or above the floor (>= 0), got {z0}")
    elif "height" in m:
        z0, z1 = 0.0, ctx.number(m["height"], f"{where}.height", positive=True)
    elif default_height is not None:
        z0, z1 = 0.0, default_height
    else:
        raise ctx.fail(where, "missing field 'z' ([bottom, top] heights) or 'height'")
    if shape == "box":
        if "radius" in m:
            raise ctx.fail(where, "'radius' is for cylinders; a box takes 'size'")
        if "size" not in m:
            raise ctx.fail(where, "missing field 'size' ([length, width])")
        ln, wd = ctx.vector(m["size"], f"{where}.size", 2)
        if ln <= 0 or wd <= 0:
            raise ctx.fail(f"{where}.size", f"must be positive, got {[ln, wd]}")
        yaw = math.radians(ctx.number(m.get("yaw_deg", 0.0), f"{where}.yaw_deg"))
        return Box((center[0], center[1]), ln, wd, yaw, z0, z1, kind, name)  # type: ignore[arg-type]
    if shape == "cylinder":
        if "size" in m or "yaw_deg" in m:
            raise ctx.fail(where, "a cylinder takes 'radius', not 'size' or 'yaw_deg'")
        if "radius" not in m:
            raise ctx.fail(where, "missing field 'radius'")
        r = ctx.number(m["radius"], f"{where}.radius", positive=True)
        return Cylinder((center[0], center[1]), r, z0, z1, kind, name)  # type: ignore[arg-type]
    raise ctx.fail(f"{where}.shape", f"unknown shape {short_repr(shape)}; expected 'box' or 'cylinder'")


def _check_distinct_names(ctx: _Ctx, groups: dict[str, tuple[Solid, ...]]) -> None:
    """Refuse two solids of the plan with the same name: a collision reports the solid it hit
    by name, and the name must say which one."""
    first: dict[str, str] = {}
    for group, solids in groups.items():
        for i, solid in enumerate(solids):
            where = f"{group}[{i}]"
            if solid.name in first:
                raise ctx.fail(
                    f"{where}.name",
                    f"{short_repr(solid.name)} is already the name of {first[solid.name]}; solids need "
                    "distinct names (a collision names the solid it hit)",
                )
            first[solid.name] = where


def _parse_wall(ctx: _Ctx, item: Any, where: str) -> Wall:
    m = ctx.mapping(item, where, {"points", "thickness", "height", "openings"}, {"points", "height"})
    raw = ctx.seq(m["points"], f"{where}.points")
    if len(raw) < 2:
        raise ctx.fail(f"{where}.points", f"a wall needs at least 2 points, got {len(raw)}")
    pts = [ctx.vector(p, f"{where}.points[{i}]", 2) for i, p in enumerate(raw)]
    thickness = ctx.number(m.get("thickness", 0.2), f"{where}.thickness", positive=True)
    height = ctx.number(m["height"], f"{where}.height", positive=True)
    lengths = []
    for i in range(len(pts) - 1):
        seg = math.dist(pts[i], pts[i + 1])
        if seg < 1e-6:
            raise ctx.fail(
                f"{where}.points", f"segment {i} ({list(pts[i])} -> {list(pts[i + 1])}) has zero length"
            )
        lengths.append(seg)
    openings = []
    for oi, o in enumerate(ctx.seq(m.get("openings"), f"{where}.openings")):
        ow = f"{where}.openings[{oi}]"
        om = ctx.mapping(o, ow, {"segment", "offset", "width", "bottom", "top", "kind"}, {"offset", "width"})
        seg_i = om.get("segment", 0)
        if isinstance(seg_i, bool) or not isinstance(seg_i, int) or not 0 <= seg_i < len(lengths):
            raise ctx.fail(
                f"{ow}.segment",
                f"must be a segment index in [0, {len(lengths) - 1}], got {short_repr(seg_i)}",
            )
        kind = str(om.get("kind", "door"))
        if kind not in ("door", "window"):
            raise ctx.fail(f"{ow}.kind", f"must be 'door' or 'window', got {short_repr(kind)}")
        offset = ctx.number(om["offset"], f"{ow}.offset", nonneg=True)
        width = ctx.number(om["width"], f"{ow}.width", positive=True)
        bottom = ctx.number(om.get("bottom", 0.0), f"{ow}.bottom", nonneg=True)
        top = ctx.number(om.get("top", height), f"{ow}.top", positive=True)
        if offset + width > lengths[seg_i] + 1e-9:
            raise ctx.fail(
                ow,
                f"opening ends at {offset + width:.3f} m, past the segment's length {lengths[seg_i]:.3f} m",
            )
        if not bottom < top <= height:
            raise ctx.fail(
                ow, f"need 0 <= bottom < top <= wall height {height}, got bottom {bottom}, top {top}"
            )
        openings.append(Opening(seg_i, offset, width, bottom, top, kind))
    by_seg: dict[int, list[Opening]] = {}
    for o in openings:
        by_seg.setdefault(o.segment, []).append(o)
    for seg_i, group in by_seg.items():
        group.sort(key=lambda o: o.offset)
        for a, b in itertools.pairwise(group):
            if b.offset < a.offset + a.width:
                raise ctx.fail(f"{where}.openings", f"openings overlap on segment {seg_i}")
    return Wall(tuple((p[0], p[1]) for p in pts), thickness, height, tuple(openings))


def parse_floor_plan(data: Any, source: str = "<dict>") -> FloorPlan:
    """Validate a parsed YAML document and build the plan.

    Args:
        data: The parsed document.
        source: Where it came from, for messages.

    Raises:
        MapError: On the first fault found, naming ``source``, the entry and the fault.
    """
    ctx = _Ctx(source)
    top = ctx.mapping(data, "top level", _TOP_KEYS, _REQUIRED_TOP)
    name = top["name"]
    if not isinstance(name, str) or not name:
        raise ctx.fail("name", f"expected a non-empty string, got {short_repr(name)}")
    b = ctx.mapping(top["bounds"], "bounds", {"x", "y", "height"}, {"x", "y", "height"})
    bounds = (
        ctx.interval(b["x"], "bounds.x"),
        ctx.interval(b["y"], "bounds.y"),
        ctx.interval(b["height"], "bounds.height"),
    )
    if bounds[2][0] < 0:
        raise ctx.fail("bounds.height", f"must start at or above the floor, got {bounds[2][0]}")
    ceiling = None
    if top.get("ceiling") is not None:
        ceiling = ctx.number(top["ceiling"], "ceiling", positive=True)
        if ceiling < bounds[2][1]:
            raise ctx.fail(
                "ceiling", f"ceiling {ceiling} m is below the top of the flight bounds {bounds[2][1]} m"
            )
    wall_angle_deg = ctx.number(top.get("wall_angle_deg", 90.0), "wall_angle_deg", positive=True)
    if (
        not MIN_WALL_ANGLE_DEG <= wall_angle_deg <= 90.0
        or abs(90.0 / wall_angle_deg - round(90.0 / wall_angle_deg)) > 1e-6
    ):
        raise ctx.fail(
            "wall_angle_deg",
            f"must divide 90 degrees (90, 45, 30, ..., at least {MIN_WALL_ANGLE_DEG}), got {wall_angle_deg}",
        )
    walls_raw = ctx.seq(top["walls"], "walls")
    _check_sizes(ctx, top, walls_raw)
    walls = tuple(_parse_wall(ctx, w, f"walls[{i}]") for i, w in enumerate(walls_raw))
    for wi, wall in enumerate(walls):
        for si, (p0, p1) in enumerate(itertools.pairwise(wall.points)):
            direction = math.degrees(math.atan2(p1[1] - p0[1], p1[0] - p0[0]))
            rest = direction % wall_angle_deg
            if min(rest, wall_angle_deg - rest) > WALL_ANGLE_TOL_DEG:
                raise ctx.fail(
                    f"walls[{wi}].points",
                    f"segment {si} ({list(p0)} -> {list(p1)}) runs at {direction:.2f} deg, not a multiple of "
                    f"wall_angle_deg {wall_angle_deg:g} (tolerance {WALL_ANGLE_TOL_DEG} deg)",
                )
    pillars = tuple(
        _parse_solid(ctx, p, f"pillars[{i}]", "pillar", None)
        for i, p in enumerate(ctx.seq(top.get("pillars"), "pillars"))
    )
    obstacles = tuple(
        _parse_solid(ctx, o, f"obstacles[{i}]", "obstacle", None)
        for i, o in enumerate(ctx.seq(top.get("obstacles"), "obstacles"))
    )
    _check_distinct_names(ctx, {"pillars": pillars, "obstacles": obstacles})
    ft = ctx.mapping(top.get("floor_texture", {}), "floor_texture", {"seed", "cell"}, set())
    seed = ft.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_TEXTURE_SEED:
        raise ctx.fail(
            "floor_texture.seed", f"must be a non-negative integer at most 2**53, got {short_repr(seed)}"
        )
    cell = ctx.number(ft.get("cell", 0.25), "floor_texture.cell", positive=True)
    (bx0, bx1), (by0, by1) = bounds[0], bounds[1]
    floor_area = (bx1 - bx0 + 2 * FLOOR_MARGIN) * (by1 - by0 + 2 * FLOOR_MARGIN)
    rectangles = 1.2 * floor_area / (cell * cell)
    if cell < MIN_TEXTURE_CELL or rectangles > MAX_TEXTURE_RECTANGLES:
        raise ctx.fail(
            "floor_texture.cell",
            f"cell {cell:g} m gives {rectangles:.3g} texture rectangles over the {floor_area:.4g} m^2 floor; "
            f"need cell >= {MIN_TEXTURE_CELL} m and at most {MAX_TEXTURE_RECTANGLES} rectangles "
            f"(cell >= {math.sqrt(1.2 * floor_area / MAX_TEXTURE_RECTANGLES):.3g} m here)",
        )
    floor_texture = {"seed": float(seed), "cell": cell}
    wt = ctx.mapping(top.get("wall_texture", {}), "wall_texture", {"color"}, set())
    color = ctx.vector(wt.get("color", [0.85, 0.85, 0.8]), "wall_texture.color", 3)
    if not all(0.0 <= c <= 1.0 for c in color):
        raise ctx.fail("wall_texture.color", f"components must be in [0, 1], got {list(color)}")

    starts_raw = ctx.mapping(top["starts"], "starts", set(map(str, _keys(top["starts"]))), set())
    if not starts_raw:
        raise ctx.fail("starts", "a plan needs at least one named start pose")
    starts: dict[str, Pose] = {}
    for key, sp in starts_raw.items():
        w = f"starts.{key}"
        sm = ctx.mapping(sp, w, {"position", "height", "yaw_deg"}, {"position", "height"})
        pos = ctx.vector(sm["position"], f"{w}.position", 2)
        starts[str(key)] = Pose(
            (pos[0], pos[1]),
            ctx.number(sm["height"], f"{w}.height", nonneg=True),
            math.radians(ctx.number(sm.get("yaw_deg", 0.0), f"{w}.yaw_deg")),
        )
    goals: dict[str, tuple[float, float, float]] = {}
    goals_raw = top.get("goals") or {}
    for key, gp in ctx.mapping(goals_raw, "goals", set(map(str, _keys(goals_raw))), set()).items():
        w = f"goals.{key}"
        gm = ctx.mapping(gp, w, {"position", "height"}, {"position", "height"})
        pos = ctx.vector(gm["position"], f"{w}.position", 2)
        goals[str(key)] = (pos[0], pos[1], ctx.number(gm["height"], f"{w}.height", nonneg=True))
    waypoints: dict[str, FloatArray] = {}
    waypoints_raw = top.get("waypoints") or {}
    for key, path in ctx.mapping(
        waypoints_raw, "waypoints", set(map(str, _keys(waypoints_raw))), set()
    ).items():
        w = f"waypoints.{key}"
        rows = [ctx.vector(p, f"{w}[{i}]", 3) for i, p in enumerate(ctx.seq(path, w))]
        if not rows:
            raise ctx.fail(w, "a waypoint path needs at least one point")
        waypoints[str(key)] = np.array(rows)
    zones = []
    for zi, z in enumerate(ctx.seq(top.get("magnetic_disturbances"), "magnetic_disturbances")):
        w = f"magnetic_disturbances[{zi}]"
        zm = ctx.mapping(z, w, {"center", "radius", "yaw_error_deg"}, {"center", "radius", "yaw_error_deg"})
        c = ctx.vector(zm["center"], f"{w}.center", 2)
        zones.append(
            MagneticZone(
                (c[0], c[1]),
                ctx.number(zm["radius"], f"{w}.radius", positive=True),
                math.radians(ctx.number(zm["yaw_error_deg"], f"{w}.yaw_error_deg")),
            )
        )
    description = top.get("description", "")
    plan = FloorPlan(
        name=name,
        description=str(description),
        bounds=bounds,
        walls=walls,
        pillars=pillars,
        obstacles=obstacles,
        starts=starts,
        goals=goals,
        waypoints=waypoints,
        magnetic_zones=tuple(zones),
        wall_angle=math.radians(wall_angle_deg),
        ceiling=ceiling,
        floor_texture=floor_texture,
        wall_color=(color[0], color[1], color[2]),
        source=source,
    )
    # Points that must be in free space, checked against the compiled solids.
    points = [(f"starts.{k}", [*p.position, p.height]) for k, p in starts.items()]
    points += [(f"goals.{k}", list(g)) for k, g in goals.items()]
    points += [
        (f"waypoints.{k}[{i}]", p.tolist()) for k, path in waypoints.items() for i, p in enumerate(path)
    ]
    for where, (x, y, h) in points:
        ned = (x, y, -h)
        if not plan.in_bounds(ned):
            raise ctx.fail(where, f"position {[x, y, h]} is outside the bounds")
        blocker = plan.obstacle_at(ned)
        if blocker is not None:
            raise ctx.fail(
                where, f"position {[x, y, h]} is inside an obstacle ({blocker.kind} '{blocker.name}')"
            )
        if where.startswith(("starts.", "goals.")):
            near = _solid_within(plan, x, y, h, POINT_CLEARANCE)
            if near is not None:
                raise ctx.fail(
                    where,
                    f"position {[x, y, h]} is {near[1]:.3f} m from {near[0].kind} '{near[0].name}'; "
                    f"a start or goal needs {POINT_CLEARANCE} m (a rotor radius) "
                    "to every solid at its height",
                )
    return plan


def _check_sizes(ctx: _Ctx, top: Mapping[str, Any], walls: Sequence[Any]) -> None:
    """Refuse a plan over the size limits before any of it is parsed."""
    ctx.count(len(walls), "walls", MAX_WALLS, "walls")
    n_points = n_openings = 0
    for w in walls:
        if isinstance(w, Mapping):
            for key in ("points", "openings"):
                v = w.get(key)
                n = len(v) if isinstance(v, Sequence) and not isinstance(v, str) else 0
                if key == "points":
                    n_points += n
                else:
                    n_openings += n
    ctx.count(n_points, "walls", MAX_WALL_POINTS, "wall points in all")
    ctx.count(n_openings, "walls", MAX_OPENINGS, "openings in all")
    n_solids = sum(len(ctx.seq(top.get(k), k)) for k in ("pillars", "obstacles"))
    ctx.count(n_solids, "pillars/obstacles", MAX_SOLIDS, "pillars and obstacles together")
    for key in ("starts", "goals", "waypoints", "magnetic_disturbances"):
        v = top.get(key)
        if isinstance(v, Mapping | Sequence) and not isinstance(v, str):
            ctx.count(len(v), key, MAX_NAMED, "entries")
    paths = top.get("waypoints")
    if isinstance(paths, Mapping):
        total = sum(len(p) for p in paths.values() if isinstance(p, Sequence) and not isinstance(p, str))
        ctx.count(total, "waypoints", MAX_WAYPOINT_POINTS, "waypoints in all")


def _solid_within(
    plan: FloorPlan, x: float, y: float, h: float, clearance: float
) -> tuple[Solid, float] | None:
    """The first wall, pillar or obstacle spanning height ``h`` within ``clearance`` of ``(x, y)``
    horizontally, with its distance [m]; floor and ceiling do not count."""
    pt = Point(x, y)
    for s in plan.solids:
        if s.kind in ("floor", "ceiling") or not s.z_min <= h <= s.z_max:
            continue
        d = float(s.polygon().distance(pt))
        if d < clearance:
            return s, d
    return None


def _keys(value: Any) -> list[Any]:
    """The keys of a mapping, or none for anything else (which ``_Ctx.mapping`` then rejects)."""
    return list(value) if isinstance(value, Mapping) else []


# ------------------------------------------------------------------------------------ writing
def floor_plan_to_dict(plan: FloorPlan) -> dict[str, Any]:
    """The plan as a YAML-ready document: see :meth:`FloorPlan.to_dict`."""
    (x0, x1), (y0, y1), (h0, h1) = plan.bounds
    doc: dict[str, Any] = {
        "name": plan.name,
        "description": plan.description,
        "wall_angle_deg": _deg(plan.wall_angle),
        "bounds": {"x": [x0, x1], "y": [y0, y1], "height": [h0, h1]},
    }
    if plan.ceiling is not None:
        doc["ceiling"] = plan.ceiling
    doc["floor_texture"] = {
        "seed": int(plan.floor_texture["seed"]),
        "cell": float(plan.floor_texture["cell"]),
    }
    doc["wall_texture"] = {"color": list(plan.wall_color)}
    walls = []
    for w in plan.walls:
        wd: dict[str, Any] = {
            "points": [list(p) for p in w.points],
            "thickness": w.thickness,
            "height": w.height,
        }
        if w.openings:
            wd["openings"] = [
                {
                    "segment": o.segment,
                    "offset": o.offset,
                    "width": o.width,
                    "bottom": o.bottom,
                    "top": o.top,
                    "kind": o.kind,
                }
                for o in w.openings
            ]
        walls.append(wd)
    doc["walls"] = walls
    if plan.pillars:
        doc["pillars"] = [_solid_dict(s, f"pillars[{i}]") for i, s in enumerate(plan.pillars)]
    if plan.obstacles:
        doc["obstacles"] = [_solid_dict(s, f"obstacles[{i}]") for i, s in enumerate(plan.obstacles)]
    doc["starts"] = {
        k: {"position": list(p.position), "height": p.height, "yaw_deg": _deg(p.yaw)}
        for k, p in plan.starts.items()
    }
    if plan.goals:
        doc["goals"] = {k: {"position": [g[0], g[1]], "height": g[2]} for k, g in plan.goals.items()}
    if plan.waypoints:
        doc["waypoints"] = {
            k: [[float(v) for v in row] for row in path] for k, path in plan.waypoints.items()
        }
    if plan.magnetic_zones:
        doc["magnetic_disturbances"] = [
            {"center": list(z.center), "radius": z.radius, "yaw_error_deg": _deg(z.yaw_error)}
            for z in plan.magnetic_zones
        ]
    return doc


def _deg(angle: float) -> float:
    """Radians to degrees, rounded to 1e-9 deg so that degrees -> radians -> degrees is exact."""
    return round(math.degrees(angle), 9) + 0.0


def _solid_dict(s: Solid, default_name: str) -> dict[str, Any]:
    """One pillar or obstacle as a YAML entry (the inverse of ``_parse_solid``)."""
    d: dict[str, Any] = {}
    if s.name != default_name:
        d["name"] = s.name
    if isinstance(s, Box):
        d.update(shape="box", center=list(s.center), size=[s.length, s.width], yaw_deg=_deg(s.yaw))
    else:
        d.update(shape="cylinder", center=list(s.center), radius=s.radius)
    if s.z_min == 0.0:
        d["height"] = s.z_max
    else:
        d["z"] = [s.z_min, s.z_max]
    return d
