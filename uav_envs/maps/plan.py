"""The floor-plan data model: parsing and validating a plan, and what code derives from it.

The YAML format is documented in ``docs/floor_plans.md``. In short (NED ``x`` north, ``y``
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

:func:`FloorPlan.from_dict` checks everything before it builds anything, so a malformed plan
raises :class:`MapError` (naming the file, the entry and the fault) and never yields a
half-built world.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry import Point, Polygon
from shapely.geometry import box as shapely_box

from uav_envs.frames import FloatArray
from uav_envs.maps.geometry import (
    Box,
    Cylinder,
    Solid,
    boundary_lines_and_corners,
    cross_section,
)

#: Thickness of the floor slab below height 0 [m].
FLOOR_THICKNESS = 0.2
#: Margin by which the floor slab extends past the flight bounds [m].
FLOOR_MARGIN = 2.0
#: Largest deviation of a wall segment's direction from a multiple of ``wall_angle_deg`` [deg].
WALL_ANGLE_TOL_DEG = 0.05
#: Distance from a boundary edge at which its free side is probed for visibility [m].
_PROBE = 1e-3
#: Overlap of a window sill or lintel with the wall pieces beside it [m].
_SEAM = 1e-9


class MapError(ValueError):
    """A floor plan is malformed; the message names the file, the entry and the fault."""


# ---------------------------------------------------------------------------------------- model
@dataclass(frozen=True)
class Opening:
    """A door or window cut into one segment of a wall polyline.

    Attributes:
        segment: Index of the polyline segment.
        offset: Distance from the segment's first point to the opening's near edge [m].
        width: Width along the segment [m].
        bottom: Height of the sill (0 for a door) [m].
        top: Height of the lintel [m].
        kind: ``"door"`` or ``"window"``.
    """

    segment: int
    offset: float
    width: float
    bottom: float
    top: float
    kind: str


@dataclass(frozen=True)
class Wall:
    """A wall polyline.

    Attributes:
        points: Centre-line vertices ``(x, y)`` [m], shape ``(n, 2)``, n >= 2.
        thickness: [m].
        height: [m].
        openings: Doors and windows.
    """

    points: tuple[tuple[float, float], ...]
    thickness: float
    height: float
    openings: tuple[Opening, ...] = ()


@dataclass(frozen=True)
class Pose:
    """A named start pose: NED horizontal position, height above the floor and heading.

    Attributes:
        position: ``(x, y)`` [m].
        height: [m].
        yaw: Heading [rad].
    """

    position: tuple[float, float]
    height: float
    yaw: float

    @property
    def ned(self) -> FloatArray:
        """NED position ``(x, y, z)`` [m], shape ``(3,)``."""
        return np.array([self.position[0], self.position[1], -self.height])


@dataclass(frozen=True)
class MagneticZone:
    """A zone where the magnetometer-aided yaw is biased (section 6.1.2, near steel).

    Attributes:
        center: ``(x, y)`` [m].
        radius: [m].
        yaw_error: Yaw bias at the centre, fading linearly to zero at the radius [rad].
    """

    center: tuple[float, float]
    radius: float
    yaw_error: float


@dataclass(frozen=True)
class FloorPlan:
    """A validated indoor floor plan and the static solids it compiles to.

    Build one with :func:`uav_envs.maps.load_floor_plan` or :meth:`from_dict`.

    Attributes:
        name: Plan name.
        description: One line on what it is for.
        bounds: Flight volume ``((x_min, x_max), (y_min, y_max), (h_min, h_max))`` [m].
        walls: Wall polylines.
        pillars: Pillar solids.
        obstacles: Furniture and other obstacles.
        starts: Named start poses.
        goals: Named goal points ``(x, y, height)`` [m].
        waypoints: Named waypoint paths, each shape ``(n, 3)`` rows ``(x, y, height)`` [m].
        magnetic_zones: Zones of yaw disturbance.
        wall_angle: Walls lie at multiples of this angle (section 9.2.1) [rad].
        ceiling: Ceiling height or ``None`` for none [m].
        floor_texture: Floor texture settings (``seed`` int, ``cell`` metres).
        wall_color: RGB of the walls in ``[0, 1]``.
        source: File the plan came from, ``"<dict>"``, or ``"<generated seed=N>"`` for a plan
            from :func:`uav_envs.maps.generator.generate_floor_plan`.
    """

    name: str
    description: str
    bounds: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    walls: tuple[Wall, ...]
    pillars: tuple[Solid, ...]
    obstacles: tuple[Solid, ...]
    starts: Mapping[str, Pose]
    goals: Mapping[str, tuple[float, float, float]]
    waypoints: Mapping[str, FloatArray]
    magnetic_zones: tuple[MagneticZone, ...]
    wall_angle: float
    ceiling: float | None
    floor_texture: Mapping[str, float]
    wall_color: tuple[float, float, float]
    source: str = "<dict>"
    solids: tuple[Solid, ...] = field(init=False, repr=False, compare=False)
    _features: dict[tuple[float, float, bool], tuple[FloatArray, FloatArray]] = field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "solids", tuple(_compile(self)))
        object.__setattr__(self, "_features", {})

    # ------------------------------------------------------------------------- derived facts
    def wall_lines(
        self, height: float = 1.0, min_length: float = 0.05, *, visible_only: bool = True
    ) -> FloatArray:
        """Ground-truth straight boundary lines seen by a horizontal laser at ``height``.

        Derived from the box solids (walls, box pillars and obstacles) that the plane cuts:
        the boundary of the union of their cross-sections, collinear pieces merged.
        Cylinders are not line features. With ``visible_only`` a boundary edge counts only if
        it can face the flight region (see ``docs/floor_plans.md``): the back faces of an
        outer wall, the end caps of a wall that stops at the bounds and the outside of a
        closed room are dropped.

        Args:
            height: Scan-plane height above the floor [m].
            min_length: Shorter lines are dropped [m].
            visible_only: Keep only edges that face the flight region; ``False`` gives every
                boundary edge of the cross-section.

        Returns:
            Shape ``(n, 2, 2)``: end points ``(x, y)`` of each line [m], running with the
            solid on the left, free space on the right.
        """
        return self._line_features(height, min_length, visible_only)[0].copy()

    def corners(
        self, height: float = 1.0, min_length: float = 0.05, *, visible_only: bool = True
    ) -> FloatArray:
        """Ground-truth corners of the line features at ``height``: where two kept lines meet.

        Args:
            height: Scan-plane height above the floor [m].
            min_length: Lines shorter than this do not make corners [m].
            visible_only: As in :meth:`wall_lines`.

        Returns:
            Shape ``(m, 3)``: ``(x, y, turn)`` [m, m, rad], ``turn`` the boundary's signed
            turning angle: negative at an inside (concave) corner such as where two room walls
            meet, positive at a corner that sticks out into free space (a pillar's, a
            protruding corner's).
        """
        return self._line_features(height, min_length, visible_only)[1].copy()

    def _line_features(
        self, height: float, min_length: float, visible_only: bool
    ) -> tuple[FloatArray, FloatArray]:
        key = (float(height), float(min_length), bool(visible_only))
        if key not in self._features:
            boxes: list[Solid] = [s for s in self.solids if isinstance(s, Box)]
            edge_filter = self._visibility_filter(height) if visible_only else None
            self._features[key] = boundary_lines_and_corners(
                cross_section(boxes, height), min_length, edge_filter=edge_filter
            )
        return self._features[key]

    def _visibility_filter(self, height: float) -> Callable[[FloatArray, FloatArray], bool]:
        """The test of :meth:`wall_lines` for whether a boundary edge can face the flight region.

        The flight region is the part of the bounds rectangle that is free at ``height`` and
        connected to a start, goal or waypoint (all of it if none lies there). An edge is kept
        if (a) some of the flight region lies strictly on its free side and (b) the free space
        just outside it belongs to the same connected free space as the flight region.
        """
        section = cross_section(list(self.solids), height)
        (x0, x1), (y0, y1), _ = self.bounds
        rect = shapely_box(x0, y0, x1, y1)
        parts = _polygons(rect.difference(section))
        seeds = [Point(p.position) for p in self.starts.values()]
        seeds += [Point(g[0], g[1]) for g in self.goals.values()]
        seeds += [Point(float(r[0]), float(r[1])) for path in self.waypoints.values() for r in path]
        flight = [g for g in parts if any(g.covers(pt) for pt in seeds)] or parts
        if not flight:
            return lambda a, b: False
        flight_union = shapely.union_all(flight)
        bx0, by0, bx1, by1 = shapely.union_all([rect, section]).bounds
        outer = shapely_box(bx0 - 1.0, by0 - 1.0, bx1 + 1.0, by1 + 1.0).difference(section)
        region = shapely.union_all([g for g in _polygons(outer) if g.intersects(flight_union)])
        shapely.prepare(region)
        vertices = np.vstack([np.asarray(r.coords) for g in flight for r in (g.exterior, *g.interiors)])

        def faces_flight_region(a: FloatArray, b: FloatArray) -> bool:
            d = b - a
            normal = np.array([d[1], -d[0]]) / float(np.linalg.norm(d))
            if float(np.max((vertices - a) @ normal)) <= 1e-6:
                return False
            probe = 0.5 * (a + b) + _PROBE * normal
            return bool(shapely.intersects_xy(region, float(probe[0]), float(probe[1])))

        return faces_flight_region

    @functools.cached_property
    def _wall_segments(self) -> FloatArray:
        """The lines of :meth:`wall_lines` at 1 m, shape ``(n, 2, 2)`` [m], computed once.

        ``cached_property`` writes to the instance ``__dict__`` directly, so it works on the
        frozen dataclass; it is no field, so equality and ``repr`` ignore it.
        """
        lines = self.wall_lines(height=1.0)
        return np.asarray(lines, dtype=np.float64).reshape(-1, 2, 2)

    def wall_distance(self, position: ArrayLike) -> float | None:
        """Horizontal distance from a point to the nearest wall line at 1 m height [m].

        The lines are those of :meth:`wall_lines` at ``height=1.0`` (visible boundary lines of
        walls, box pillars and box obstacles); the distance is to the nearest point of the
        nearest segment, not to its infinite line.

        Args:
            position: NED position, shape ``(3,)`` or ``(2,)``; only ``x`` and ``y`` are used [m].

        Returns:
            The distance [m], or ``None`` when the plan has no wall lines.
        """
        walls = self._wall_segments
        if len(walls) == 0:
            return None
        a = walls[:, 0]
        d = walls[:, 1] - a
        q = np.asarray(position, dtype=np.float64)[:2]
        # Foot of the perpendicular on each segment, clamped to its end points.
        t = np.clip(np.einsum("ij,ij->i", q - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
        foot = a + d * t[:, None]
        return float(np.min(np.hypot(q[0] - foot[:, 0], q[1] - foot[:, 1])))

    def in_bounds(self, position_ned: ArrayLike) -> bool:
        """Whether an NED position lies inside the flight volume."""
        (x0, x1), (y0, y1), (h0, h1) = self.bounds
        x, y, z = (float(v) for v in np.asarray(position_ned, dtype=np.float64))
        return x0 <= x <= x1 and y0 <= y <= y1 and h0 <= -z <= h1

    def is_free(self, position_ned: ArrayLike, clearance: float = 0.0) -> bool:
        """Whether a sphere of radius ``clearance`` at an NED position is clear of all solids.

        The test is conservative: a solid counts if the point is within ``clearance`` of its
        footprint horizontally and of its height range vertically.

        Args:
            position_ned: ``(x, y, z)`` [m].
            clearance: Sphere radius [m].
        """
        return self.obstacle_at(position_ned, clearance) is None

    def obstacle_at(self, position_ned: ArrayLike, clearance: float = 0.0) -> Solid | None:
        """The first solid that makes :meth:`is_free` false at a position, or ``None``.

        Args:
            position_ned: ``(x, y, z)`` [m].
            clearance: Sphere radius [m].
        """
        x, y, z = (float(v) for v in np.asarray(position_ned, dtype=np.float64))
        h = -z
        pt = Point(x, y)
        for s in self.solids:
            if s.kind in ("floor", "ceiling"):
                if (s.kind == "floor" and h < clearance) or (s.kind == "ceiling" and h > s.z_min - clearance):
                    return s
                continue
            if h < s.z_min - clearance or h > s.z_max + clearance:
                continue
            # Cheap rejection by the footprint's circumscribed circle before the exact test.
            reach = s.radius if isinstance(s, Cylinder) else 0.5 * math.hypot(s.length, s.width)
            if math.hypot(x - s.center[0], y - s.center[1]) > reach + clearance + 1e-9:
                continue
            if s.polygon().distance(pt) <= clearance and (clearance > 0 or s.contains((x, y, h))):
                return s
        return None

    def magnetic_yaw_error(self, x: float, y: float) -> float:
        """Yaw bias at ``(x, y)`` from the magnetic-disturbance zones [rad]."""
        total = 0.0
        for z in self.magnetic_zones:
            d = math.hypot(x - z.center[0], y - z.center[1])
            if d < z.radius:
                total += z.yaw_error * (1.0 - d / z.radius)
        return total

    def start(self, name: str | None = None) -> Pose:
        """A named start pose (default: the first one).

        Raises:
            KeyError: If the plan has no start of that name.
        """
        if name is None:
            return next(iter(self.starts.values()))
        if name not in self.starts:
            raise KeyError(f"floor plan '{self.name}' has no start '{name}'; it has {sorted(self.starts)}")
        return self.starts[name]

    # ----------------------------------------------------------------------------- parsing
    @classmethod
    def from_dict(cls, data: Any, source: str = "<dict>") -> FloorPlan:
        """Validate a parsed YAML document and build the plan.

        Args:
            data: The parsed document.
            source: Where it came from, for messages.

        Raises:
            MapError: On the first fault found, naming ``source``, the entry and the fault.
        """
        return _parse(data, source)

    def to_dict(self) -> dict[str, Any]:
        """The plan as a YAML-ready document (plain lists, floats and strings).

        :meth:`from_dict` of the result gives a plan with the same content and solids, and
        ``to_dict`` of that plan gives the same document again, so a plan saved as YAML
        (:func:`uav_envs.maps.loader.save_floor_plan`) loads back identically.
        """
        (x0, x1), (y0, y1), (h0, h1) = self.bounds
        doc: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "wall_angle_deg": _deg(self.wall_angle),
            "bounds": {"x": [x0, x1], "y": [y0, y1], "height": [h0, h1]},
        }
        if self.ceiling is not None:
            doc["ceiling"] = self.ceiling
        doc["floor_texture"] = {
            "seed": int(self.floor_texture["seed"]),
            "cell": float(self.floor_texture["cell"]),
        }
        doc["wall_texture"] = {"color": list(self.wall_color)}
        walls = []
        for w in self.walls:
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
        if self.pillars:
            doc["pillars"] = [_solid_dict(s, f"pillars[{i}]") for i, s in enumerate(self.pillars)]
        if self.obstacles:
            doc["obstacles"] = [_solid_dict(s, f"obstacles[{i}]") for i, s in enumerate(self.obstacles)]
        doc["starts"] = {
            k: {"position": list(p.position), "height": p.height, "yaw_deg": _deg(p.yaw)}
            for k, p in self.starts.items()
        }
        if self.goals:
            doc["goals"] = {k: {"position": [g[0], g[1]], "height": g[2]} for k, g in self.goals.items()}
        if self.waypoints:
            doc["waypoints"] = {
                k: [[float(v) for v in row] for row in path] for k, path in self.waypoints.items()
            }
        if self.magnetic_zones:
            doc["magnetic_disturbances"] = [
                {"center": list(z.center), "radius": z.radius, "yaw_error_deg": _deg(z.yaw_error)}
                for z in self.magnetic_zones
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


def _polygons(geom: Any) -> list[Polygon]:
    """The non-empty polygons of a shapely geometry (a polygon, a multi-polygon, a collection)."""
    if isinstance(geom, Polygon):
        return [] if geom.is_empty else [geom]
    return [g for part in getattr(geom, "geoms", []) for g in _polygons(part)]


# -------------------------------------------------------------------------------- compilation
def _compile(plan: FloorPlan) -> list[Solid]:
    """Turn the plan into static solids: floor, walls split around openings, pillars, obstacles."""
    (x0, x1), (y0, y1), _ = plan.bounds
    m = FLOOR_MARGIN
    solids: list[Solid] = [
        Box(
            center=(0.5 * (x0 + x1), 0.5 * (y0 + y1)),
            length=x1 - x0 + 2 * m,
            width=y1 - y0 + 2 * m,
            yaw=0.0,
            z_min=-FLOOR_THICKNESS,
            z_max=0.0,
            kind="floor",
            name="floor",
        )
    ]
    if plan.ceiling is not None:
        solids.append(
            Box(
                center=(0.5 * (x0 + x1), 0.5 * (y0 + y1)),
                length=x1 - x0 + 2 * m,
                width=y1 - y0 + 2 * m,
                yaw=0.0,
                z_min=plan.ceiling,
                z_max=plan.ceiling + FLOOR_THICKNESS,
                kind="ceiling",
                name="ceiling",
            )
        )
    for wi, wall in enumerate(plan.walls):
        solids.extend(_wall_solids(wall, f"walls[{wi}]"))
    solids.extend(plan.pillars)
    solids.extend(plan.obstacles)
    return solids


def _wall_solids(wall: Wall, name: str) -> list[Box]:
    """Boxes of one wall polyline; each segment is extended by half the thickness at both ends
    so that consecutive segments close their corner."""
    out: list[Box] = []
    pts = np.asarray(wall.points, dtype=np.float64)
    t = wall.thickness
    for si in range(len(pts) - 1):
        a, b = pts[si], pts[si + 1]
        d = b - a
        seg_len = float(np.linalg.norm(d))
        u = d / seg_len
        yaw = math.atan2(u[1], u[0])
        # Intervals along the segment [s0, s1] with vertical extents [z0, z1].
        openings = sorted((o for o in wall.openings if o.segment == si), key=lambda o: o.offset)
        pieces: list[tuple[float, float, float, float]] = []
        s = -0.5 * t
        for o in openings:
            pieces.append((s, o.offset, 0.0, wall.height))
            # The sill and the lintel reach _SEAM into the full-height pieces beside them: boxes
            # that only touch can leave a float-rounding crack between them, in cross-sections
            # (a zero-width passage through the wall) and in the ray-casting meshes.
            if o.bottom > 0.0:
                pieces.append((o.offset - _SEAM, o.offset + o.width + _SEAM, 0.0, o.bottom))
            if o.top < wall.height:
                pieces.append((o.offset - _SEAM, o.offset + o.width + _SEAM, o.top, wall.height))
            s = o.offset + o.width
        pieces.append((s, seg_len + 0.5 * t, 0.0, wall.height))
        for pi, (s0, s1, z0, z1) in enumerate(pieces):
            if s1 - s0 <= 1e-9 or z1 - z0 <= 1e-9:
                continue
            mid = a + u * (0.5 * (s0 + s1))
            out.append(
                Box(
                    center=(float(mid[0]), float(mid[1])),
                    length=s1 - s0,
                    width=t,
                    yaw=yaw,
                    z_min=z0,
                    z_max=z1,
                    kind="wall",
                    name=f"{name} segment {si} piece {pi}",
                )
            )
    return out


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
        return MapError(f"{self.source}: {where}: {what}")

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
            raise self.fail(where, f"expected a number, got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise self.fail(where, f"must be finite, got {v}")
        if positive and v <= 0:
            raise self.fail(where, f"must be positive, got {v}")
        if nonneg and v < 0:
            raise self.fail(where, f"must be non-negative, got {v}")
        return v

    def vector(self, value: Any, where: str, n: int) -> tuple[float, ...]:
        if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != n:
            raise self.fail(where, f"expected a list of {n} numbers, got {value!r}")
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
    raise ctx.fail(f"{where}.shape", f"unknown shape {shape!r}; expected 'box' or 'cylinder'")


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
                f"{ow}.segment", f"must be a segment index in [0, {len(lengths) - 1}], got {seg_i!r}"
            )
        kind = str(om.get("kind", "door"))
        if kind not in ("door", "window"):
            raise ctx.fail(f"{ow}.kind", f"must be 'door' or 'window', got {kind!r}")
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


def _parse(data: Any, source: str) -> FloorPlan:
    ctx = _Ctx(source)
    top = ctx.mapping(data, "top level", _TOP_KEYS, _REQUIRED_TOP)
    name = top["name"]
    if not isinstance(name, str) or not name:
        raise ctx.fail("name", f"expected a non-empty string, got {name!r}")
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
    if wall_angle_deg > 90.0 or abs(90.0 / wall_angle_deg - round(90.0 / wall_angle_deg)) > 1e-6:
        raise ctx.fail("wall_angle_deg", f"must divide 90 degrees (90, 45, 30, ...), got {wall_angle_deg}")
    walls = tuple(_parse_wall(ctx, w, f"walls[{i}]") for i, w in enumerate(ctx.seq(top["walls"], "walls")))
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
    ft = ctx.mapping(top.get("floor_texture", {}), "floor_texture", {"seed", "cell"}, set())
    seed = ft.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ctx.fail("floor_texture.seed", f"must be a non-negative integer, got {seed!r}")
    floor_texture = {
        "seed": float(seed),
        "cell": ctx.number(ft.get("cell", 0.25), "floor_texture.cell", positive=True),
    }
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
    return plan


def _keys(value: Any) -> list[Any]:
    """The keys of a mapping, or none for anything else (which ``_Ctx.mapping`` then rejects)."""
    return list(value) if isinstance(value, Mapping) else []
