"""Solid primitives that a floor plan compiles to, and their 2-D cross-sections.

Every static object of a floor plan (wall pieces, pillars, furniture, the floor) becomes a
:class:`Box` or a :class:`Cylinder`. Horizontal coordinates are NED ``(x north, y east)`` in
metres; vertical extents are heights above the floor (``-z_ned``) in metres. The world builds
its PyBullet bodies and its ray-casting meshes from these primitives, so both see exactly the
same geometry.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from uav_envs.frames import FloatArray

SolidKind = Literal["wall", "pillar", "obstacle", "floor", "ceiling"]

#: Number of sides of the prism that stands for a cylinder in meshes and ray casting. With 96
#: sides the chord error (sagitta ``r (1 - cos(pi / n))``) stays below 1 mm up to r = 1.8 m.
CYLINDER_SIDES = 96


@dataclass(frozen=True)
class Box:
    """An upright box, possibly rotated about the vertical.

    Attributes:
        center: Horizontal centre ``(x, y)`` NED [m].
        length: Extent along the heading ``yaw`` [m].
        width: Extent across the heading [m].
        yaw: Heading of the length axis from north towards east [rad].
        z_min: Height of the bottom face above the floor [m].
        z_max: Height of the top face above the floor [m].
        kind: What the box stands for.
        name: Where it came from, for error messages (``"walls[2] segment 1"``).
    """

    center: tuple[float, float]
    length: float
    width: float
    yaw: float
    z_min: float
    z_max: float
    kind: SolidKind
    name: str

    def footprint(self) -> FloatArray:
        """Corner points of the horizontal footprint, counter-clockwise in (x, y), shape ``(4, 2)``."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hl, hw = 0.5 * self.length, 0.5 * self.width
        local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.asarray(self.center)

    def polygon(self) -> Polygon:
        """The footprint as a shapely polygon."""
        return Polygon(self.footprint())

    def contains(self, point: tuple[float, float, float]) -> bool:
        """Whether ``(x, y, height)`` lies inside the box."""
        x, y, h = point
        if not (self.z_min <= h <= self.z_max):
            return False
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = x - self.center[0], y - self.center[1]
        along = c * dx + s * dy
        across = -s * dx + c * dy
        return abs(along) <= 0.5 * self.length and abs(across) <= 0.5 * self.width


@dataclass(frozen=True)
class Cylinder:
    """An upright circular cylinder.

    Attributes:
        center: Horizontal centre ``(x, y)`` NED [m].
        radius: Radius [m].
        z_min: Height of the bottom face above the floor [m].
        z_max: Height of the top face above the floor [m].
        kind: What the cylinder stands for.
        name: Where it came from, for error messages.
    """

    center: tuple[float, float]
    radius: float
    z_min: float
    z_max: float
    kind: SolidKind
    name: str

    def footprint(self, sides: int = CYLINDER_SIDES) -> FloatArray:
        """Vertices of the prism footprint (on the circle), counter-clockwise, shape ``(sides, 2)``."""
        a = np.arange(sides) * (2.0 * math.pi / sides)
        r = self.radius
        return np.column_stack([self.center[0] + r * np.cos(a), self.center[1] + r * np.sin(a)])

    def polygon(self) -> Polygon:
        """The prism footprint as a shapely polygon."""
        return Polygon(self.footprint())

    def contains(self, point: tuple[float, float, float]) -> bool:
        """Whether ``(x, y, height)`` lies inside the cylinder."""
        x, y, h = point
        if not (self.z_min <= h <= self.z_max):
            return False
        return math.hypot(x - self.center[0], y - self.center[1]) <= self.radius


Solid = Box | Cylinder


def cross_section(solids: list[Solid], height: float, kinds: tuple[SolidKind, ...] | None = None) -> Polygon:
    """Union of the footprints of the solids cut by the horizontal plane at ``height``.

    Args:
        solids: The primitives.
        height: Height of the cutting plane above the floor [m].
        kinds: Only these kinds (default: all but floor and ceiling).

    Returns:
        A shapely (multi)polygon, possibly empty.
    """
    kinds = kinds or ("wall", "pillar", "obstacle")
    polys = [s.polygon() for s in solids if s.kind in kinds and s.z_min <= height <= s.z_max]
    if not polys:
        return Polygon()
    return shapely.union_all(polys)


def _rings(geom: object) -> list[FloatArray]:
    """All boundary rings of a (multi)polygon, each an open ``(n, 2)`` vertex array."""
    out: list[FloatArray] = []
    geoms = getattr(geom, "geoms", [geom])
    for g in geoms:
        if g.is_empty:
            continue
        # Exterior counter-clockwise, holes clockwise in (x, y): convex corners turn positive.
        g = orient(g, sign=1.0)
        for ring in [g.exterior, *g.interiors]:
            pts = np.asarray(ring.coords)[:-1]
            if len(pts) >= 3:
                out.append(pts)
    return out


def _simplify_ring(pts: FloatArray, angle_tol: float) -> FloatArray:
    """Drop vertices where the boundary turns by less than ``angle_tol`` [rad]."""
    keep = True
    while keep and len(pts) > 3:
        keep = False
        n = len(pts)
        for i in range(n):
            a, b, c = pts[i - 1], pts[i], pts[(i + 1) % n]
            d1, d2 = b - a, c - b
            n1, n2 = np.linalg.norm(d1), np.linalg.norm(d2)
            if n1 < 1e-9 or n2 < 1e-9:
                pts = np.delete(pts, i, axis=0)
                keep = True
                break
            turn = math.atan2(d1[0] * d2[1] - d1[1] * d2[0], float(d1 @ d2))
            if abs(turn) < angle_tol:
                pts = np.delete(pts, i, axis=0)
                keep = True
                break
    return pts


def boundary_lines_and_corners(
    section: Polygon,
    min_length: float = 0.05,
    angle_tol: float = math.radians(1.0),
    edge_filter: Callable[[FloatArray, FloatArray], bool] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Straight boundary segments and their corners of a cross-section.

    Every boundary edge runs with the solid on its left, so its free side is on its right:
    the outward normal of an edge from ``a`` to ``b`` is ``(b - a)`` turned by -90 degrees,
    ``(dy, -dx)`` in ``(x, y)``.

    Args:
        section: Output of :func:`cross_section` (built from boxes: cylinders are not lines).
        min_length: Shorter segments are dropped [m].
        angle_tol: Vertices turning less than this are merged into one line [rad].
        edge_filter: Called as ``edge_filter(a, b)`` with the end points ``(x, y)`` [m] of each
            merged edge of at least ``min_length``; edges for which it returns ``False`` are
            dropped. ``None`` keeps every edge.

    Returns:
        ``lines`` of shape ``(n, 2, 2)`` (end points ``(x, y)``) and ``corners`` of shape
        ``(m, 3)``: ``(x, y, turn)`` where ``turn`` is the signed turning angle [rad] of the
        boundary at the corner: positive where the solid's corner sticks out into free space
        (convex), negative at an inside corner such as where two room walls meet (concave).
        A corner is reported only where both of its edges are kept.
    """
    lines: list[FloatArray] = []
    corners: list[tuple[float, float, float]] = []
    for ring in _rings(section):
        pts = _simplify_ring(ring, angle_tol)
        n = len(pts)
        keep = []
        for i in range(n):
            a, b = pts[i], pts[(i + 1) % n]
            ok = bool(np.linalg.norm(b - a) >= min_length)
            if ok and edge_filter is not None:
                ok = edge_filter(a, b)
            keep.append(ok)
            if ok:
                lines.append(np.array([a, b]))
        for i in range(n):
            # Vertex i joins edge i - 1 (from pts[i - 1]) and edge i (to pts[i + 1]).
            if keep[i - 1] and keep[i]:
                d1, d2 = pts[i] - pts[i - 1], pts[(i + 1) % n] - pts[i]
                turn = math.atan2(d1[0] * d2[1] - d1[1] * d2[0], float(d1 @ d2))
                corners.append((float(pts[i][0]), float(pts[i][1]), turn))
    return (
        np.array(lines).reshape(-1, 2, 2),
        np.array(corners, dtype=np.float64).reshape(-1, 3),
    )
