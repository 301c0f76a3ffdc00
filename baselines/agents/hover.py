"""Corner hover (thesis sections 4.7 and 5.6): hold a point a set distance from two perpendicular walls.

:class:`CornerHoverAgent` flies on its sensors only, as the thesis did: the distances to the two
walls from laser line fits, the heading from the IMU corrected by the wall directions, the height
from the barometer, velocities from a Kalman filter (:mod:`baselines.estimation.wall_state`). Like the
thesis's helicopter it turns to keep one wall in front and the other on its left, its heading
parallel to the left wall (section 4.7). :class:`OracleHoverAgent` flies the same controller on the
ground truth ``info["state"]``, which separates control quality from estimation quality.

The hover point and the walls come from the task's goal in the floor plan (the mission), not from
the vehicle's state. The sensor-only agent forms its reference with the local-wall reference
generation of (4.68)-(4.69) (:func:`baselines.control.reference.corner_reference`) from the
estimated wall distances.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from baselines.agents.base import Agent, AgentError, AirframeName, Measures
from baselines.control.reference import corner_reference
from baselines.control.stick import StickController, heading_rotation
from baselines.estimation.wall_state import WallStateEstimator
from baselines.geometry import LaserGeometry, Line, line_direction
from baselines.localization.walls import KnownWall
from baselines.metrics import distance_to_segments
from uav_envs.frames import FloatArray


def _collinear_groups(walls: list[KnownWall], tolerance: float) -> list[list[KnownWall]]:
    """Faces grouped by the infinite line they lie on (same normal, offsets within ``tolerance``)."""
    groups: list[list[KnownWall]] = []
    for w in walls:
        for g in groups:
            if float(g[0].normal @ w.normal) > 0.999 and abs(g[0].offset - w.offset) < tolerance:
                g.append(w)
                break
        else:
            groups.append([w])
    return groups


def _group_wall(group: list[KnownWall]) -> KnownWall:
    """One face spanning collinear faces (with the openings and the stretches furniture hides)."""
    n = group[0].normal
    t = np.array([-n[1], n[0]])
    ends = np.array([e for w in group for e in (w.start, w.end)])
    along = ends @ t
    base = ends[0] - (ends[0] @ t) * t
    lo, hi = float(along.min()), float(along.max())
    return KnownWall.from_segment(base + lo * t, base + hi * t)


#: Two walls make a hover corner where their normals are less than this cosine apart (about
#: 41 deg): corners from about 41 to 139 deg. The two wall distances then fix the position with
#: at most 1 / sin(41 deg) = 1.5 times a single distance's error; a 120 or 135 deg corner hovers
#: as a square one does (docs/evaluation.md).
CORNER_COS = 0.75
#: Walls crossing at 60 deg or more (the normals' cosine under this) are a corner wherever their
#: lines cross (an opening may cut the corner); walls at 41-60 deg only where they meet.
SQUARE_COS = 0.5
#: The corner angles :data:`CORNER_COS` admits [deg].
CORNER_ANGLES = (math.degrees(math.acos(CORNER_COS)), 180.0 - math.degrees(math.acos(CORNER_COS)))


def _meet(a: KnownWall, b: KnownWall, tolerance: float = 0.5) -> bool:
    """Whether the lines of two non-parallel walls cross within ``tolerance`` [m] of both walls'
    segments (a corner of the two, not two walls of a room that meet only far outside it)."""
    da, db = a.end - a.start, b.end - b.start
    den = float(da[0] * db[1] - da[1] * db[0])
    if abs(den) < 1e-12:
        return False
    w = b.start - a.start
    t = float(w[0] * db[1] - w[1] * db[0]) / den
    x = a.start + t * da
    return all(float(distance_to_segments(x[None, :], [[s.start, s.end]])[0]) <= tolerance for s in (a, b))


def corner_walls(
    wall_lines: ArrayLike,
    point: ArrayLike,
    min_length: float = 1.5,
    furniture_depth: float = 1.0,
    radius: float = 5.0,
) -> tuple[KnownWall, KnownWall]:
    """The two walls of the corner a point is meant to hover in.

    The lines of a floor plan include the faces of furniture and pillars and the short pieces
    left between openings. The walls are found as the dominant lines (as a wall fit of section
    4.7 would see them): faces on the same infinite line are merged (a door or a cabinet splits
    a wall into pieces), merged lines shorter than ``min_length`` within ``radius`` of the point
    are dropped (pillar faces, jambs, table sides), and of parallel lines less than
    ``furniture_depth`` apart only the longest is kept (a cabinet's front against its wall).
    The nearest line that remains and the nearest one that either crosses it at 60 deg or more
    (:data:`SQUARE_COS`) or meets it at 41 deg or more (:data:`CORNER_COS`) are the corner.

    Args:
        wall_lines: Lines of :meth:`uav_envs.maps.FloorPlan.wall_lines`, shape ``(n, 2, 2)`` [m].
        point: ``(x, y)`` [m].
        min_length: Shortest merged line taken for a wall [m].
        furniture_depth: Parallel lines closer than this are one wall and its furniture [m].
        radius: Only the stretch of a line within this distance of the point counts [m].

    Raises:
        AgentError: If no two walls at 41-139 deg to each other are on the point's free side
            (the message gives the angles it found).
    """
    p = np.asarray(point, dtype=np.float64)[:2]
    faces = [KnownWall.from_segment(a, b) for a, b in np.asarray(wall_lines, dtype=np.float64)]
    faces = [w for w in faces if w.distance(p) > 0.0]
    if not faces:
        raise AgentError("no wall faces the hover point")

    def near_length(w: KnownWall) -> float:
        # Length of the segment within `radius` of the point.
        d = w.end - w.start
        length = float(np.hypot(*d))
        u = d / length
        c = float((p - w.start) @ u)
        h2 = radius**2 - w.distance(p) ** 2
        if h2 <= 0.0:
            return 0.0
        h = math.sqrt(h2)
        return max(0.0, min(length, c + h) - max(0.0, c - h))

    lines = [(_group_wall(g), sum(near_length(w) for w in g)) for g in _collinear_groups(faces, 0.02)]
    lines = [(w, n) for w, n in lines if n >= min_length]
    kept = [
        (w, n)
        for w, n in lines
        if not any(
            float(w.normal @ o.normal) > 0.999 and abs(w.offset - o.offset) < furniture_depth and m > n
            for o, m in lines
        )
    ]
    if not kept:
        raise AgentError(f"no wall of at least {min_length} m faces the hover point")
    walls = sorted((w for w, _ in kept), key=lambda w: w.distance(p))
    first = walls[0]
    # The nearest of the walls crossing the first at 60 deg or more (an opening may cut such a
    # corner, so their lines may cross away from both) and those meeting it at 41-60 deg. In an
    # octagon the adjacent wall at 45 deg is the corner, not the wall across the room at 90 deg,
    # beyond a short laser's reach; in a twelve-sided room the walls at 60 deg meet far outside
    # both and none is a corner.
    for w in walls[1:]:
        c = abs(float(first.normal @ w.normal))
        if c < SQUARE_COS or (c < CORNER_COS and _meet(first, w)):
            return first, w
    angles = [math.degrees(math.acos(min(1.0, abs(float(first.normal @ w.normal))))) for w in walls[1:]]
    low = CORNER_ANGLES[0]
    found = ", ".join(f"{a:.0f}" for a in angles) or "none"
    raise AgentError(
        f"the hover point sees no corner: no two walls whose lines cross at 60 deg or more, nor two that "
        f"meet at {low:.0f} deg or more (a corner of {low:.0f}-{180.0 - low:.0f} deg); the nearest wall's "
        f"lines with the others: {found} deg"
    )


def corner_landmarks(
    wall_lines: ArrayLike, walls: tuple[KnownWall, KnownWall], point: ArrayLike, radius: float = 6.0
) -> list[KnownWall]:
    """The plan faces parallel to the corner's walls that a wall fix may be taken from.

    The known-map localization of section 9.2 matches scan lines to every line of the map,
    not only to the walls: the visible pieces of each wall, the front of a cabinet standing
    against it, the far wall of a corridor seen through a door. Each is a
    :class:`~baselines.localization.walls.KnownWall` with its own offset and extent, so that a
    scan segment is associated by where it lies along the wall, and a fix from a cabinet's front
    measures the position as well as one from the wall.

    Args:
        wall_lines: Lines of :meth:`uav_envs.maps.FloorPlan.wall_lines`, shape ``(n, 2, 2)`` [m].
        walls: The corner's walls (:func:`corner_walls`).
        point: The hover point ``(x, y)`` [m].
        radius: Faces farther than this from the point are left out [m].

    Returns:
        Faces facing the point with the normal of one of the walls (at least 0.5 m long).
    """
    p = np.asarray(point, dtype=np.float64)[:2]
    out = []
    for a, b in np.asarray(wall_lines, dtype=np.float64):
        if float(np.hypot(*(b - a))) < 0.5:
            continue
        f = KnownWall.from_segment(a, b)
        if not 0.0 < f.distance(p) < radius:
            continue
        if any(float(f.normal @ w.normal) > 0.999 for w in walls):
            out.append(f)
    return out


def corner_roles(walls: tuple[KnownWall, KnownWall]) -> tuple[KnownWall, KnownWall]:
    """``(front, side)``: the wall to face and the wall that is then on the left (section 4.7).

    For walls that do not allow it (an acute corner) the nearer-first order is kept.
    """
    for front, left in (walls, walls[::-1]):
        h = -front.normal  # facing the front wall
        left_dir = np.array([h[1], -h[0]])  # left of the heading, seen from above in NED
        if float(left_dir @ -left.normal) > 0.5:
            return front, left
    return walls


def corner_heading(walls: tuple[KnownWall, KnownWall]) -> float:
    """Heading with one wall in front and the other on the left, parallel to it (section 4.7) [rad]."""
    front, _ = corner_roles(walls)
    h = -front.normal
    return math.atan2(float(h[1]), float(h[0]))


def wall_line(wall: KnownWall, position: ArrayLike, yaw: float) -> Line:
    """A known wall as seen from a pose, as :func:`baselines.geometry.fit_line` reports it.

    Args:
        wall: The wall face.
        position: NED ``(x, y)`` of the vehicle [m].
        yaw: Heading [rad].

    Returns:
        The :class:`~baselines.geometry.Line` in the heading frame: normal towards
        the wall, perpendicular distance, direction with ``x >= 0`` and its angle ``psi_w``.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    n = np.array([[c, s], [-s, c]]) @ -wall.normal  # NED -> heading frame
    t = line_direction(n)
    return Line(n, wall.distance(position), t, math.atan2(float(t[1]), float(t[0])), 0.0, 0)


class _HoverBase(Agent):
    """Shared by the hover agents: target, heading and the stick controller."""

    def __init__(
        self, airframe: AirframeName, dt: float, target: ArrayLike, yaw_ref: float, controller: Any = None
    ) -> None:
        if airframe not in ("quadrotor", "coaxial"):
            raise AgentError(f"unknown airframe {airframe!r}")
        self.airframe = airframe
        self.dt = float(dt)
        t = np.asarray(target, dtype=np.float64).reshape(-1)
        if t.shape != (3,):
            raise AgentError(f"target must be NED (x, y, z), got {target!r}")
        self.target = t
        self.yaw_ref = float(yaw_ref)
        self.controller = controller if controller is not None else StickController(airframe, dt)

    def _sticks(self, position: Any, velocity: Any, euler: Any, rates: Any) -> FloatArray:
        return self.controller.command(position, velocity, euler, rates, self.target, yaw_ref=self.yaw_ref)


class CornerHoverAgent(_HoverBase):
    """Corner hover on laser, IMU and barometer only.

    Args:
        airframe: ``"quadrotor"`` or ``"coaxial"``.
        dt: Control period [s].
        laser: Geometry of the laser.
        walls: The two wall faces of the corner.
        target: Hover point, NED ``(x, y, z)`` [m].
        p0: Barometer floor pressure [Pa].
        yaw_ref: Heading to hold [rad] (default :func:`corner_heading`).
        controller: Stick controller with the ``command`` method of
            :class:`~baselines.control.stick.StickController` (the default).
        tilt_filter: Re-filter the IMU's roll and pitch (for the ArduIMU, see
            :class:`~baselines.estimation.tilt.TiltFilter`).
        thrust_tilt: Correct the roll and pitch from the laser through the thrust direction
            (:class:`~baselines.estimation.wall_state.WallStateEstimator`); ``None`` (default): on for
            the coaxial helicopter, whose ArduIMU tilt bias the outer loop (4.63) cannot
            otherwise remove, off for the quadrotor.
        robust: Find the walls among the dominant scan lines and gate every wall fix by its
            innovation (``robust`` of :class:`~baselines.estimation.wall_state.WallStateEstimator`,
            the default); ``False`` flies the inlier-gate fits of
            :class:`~baselines.localization.walls.WallLocator`, which furniture and openings
            near the walls mislead.
        landmarks: Plan faces parallel to the walls that fixes may be taken from
            (:func:`corner_landmarks`; default: the two walls alone), robust mode only.
        hold_after: :attr:`diagnostics` reports ``wall_fix`` false once no wall distance has
            been fused for this long [s] (the estimate is then held on the inertial prediction).

    Attributes:
        diagnostics: The estimator's wall-fix counters after the last step
            (:meth:`~baselines.estimation.wall_state.WallFixStatus.as_dict`): ``wall_fix``
            (a wall distance fused within ``hold_after``), ``wall_fix_scans``,
            ``wall_full_fix_scans``, ``wall_fix_rejected`` (fixes dropped by the innovation
            gate), ``laser_scans``, ``inertial_hold_s`` and ``longest_inertial_hold_s``.
    """

    measures: ClassVar[Measures] = "sensors"

    def __init__(
        self,
        airframe: AirframeName,
        dt: float,
        laser: LaserGeometry,
        walls: tuple[KnownWall, KnownWall],
        target: ArrayLike,
        p0: float,
        yaw_ref: float | None = None,
        controller: Any = None,
        tilt_filter: bool = False,
        thrust_tilt: bool | None = None,
        robust: bool = True,
        hold_after: float = 0.5,
        landmarks: list[KnownWall] | None = None,
    ) -> None:
        super().__init__(
            airframe, dt, target, corner_heading(walls) if yaw_ref is None else yaw_ref, controller
        )
        self.walls = walls
        self.front, self.side = corner_roles(walls)
        self.distance_front = self.front.distance(self.target[:2])
        self.distance_side = self.side.distance(self.target[:2])
        self.estimator = WallStateEstimator(
            dt,
            laser,
            list(walls),
            p0,
            self.target[:2].tolist(),
            tilt_filter=tilt_filter,
            thrust_tilt=(airframe == "coaxial") if thrust_tilt is None else bool(thrust_tilt),
            robust=robust,
            landmarks=landmarks,
        )
        self.hold_after = float(hold_after)
        self.diagnostics: dict[str, Any] = self.estimator.status.as_dict(self.hold_after)

    def reset(self, seed: int | None = None) -> None:
        """Forget the estimate and the integrators."""
        self.estimator.reset()
        self.controller.reset()
        self.diagnostics = self.estimator.status.as_dict(self.hold_after)

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from the sensor estimate (never reads ``info["state"]``)."""
        est = self.estimator.update(obs, info)
        self.last_estimate = est
        self.diagnostics = self.estimator.status.as_dict(self.hold_after)
        # The local-wall reference of (4.68)-(4.69) from the estimated wall distances, turned
        # from the heading frame back into NED for the controller.
        yaw = float(est.euler[2])
        ref = corner_reference(
            wall_line(self.front, est.position[:2], yaw),
            wall_line(self.side, est.position[:2], yaw),
            self.distance_front,
            self.distance_side,
        )
        target = est.position.copy()
        target[:2] += heading_rotation(yaw).T @ ref.position[:2]
        target[2] = self.target[2]
        return self.controller.command(
            est.position, est.velocity, est.euler, est.body_rates, target, yaw_ref=self.yaw_ref
        )


class OracleHoverAgent(_HoverBase):
    """Corner hover on the ground-truth state ``info["state"]`` (same controller and target)."""

    measures: ClassVar[Measures] = "oracle"

    def reset(self, seed: int | None = None) -> None:
        """Zero the integrators."""
        self.controller.reset()

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from ``info["state"]``."""
        st = info["state"]
        return self._sticks(st["position"], st["velocity"], st["euler"], st["body_rates"])
