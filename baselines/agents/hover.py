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
from uav_envs.frames import FloatArray


def corner_walls(wall_lines: ArrayLike, point: ArrayLike) -> tuple[KnownWall, KnownWall]:
    """The two non-parallel wall faces nearest to a point (the corner it is meant to hover in).

    Args:
        wall_lines: Lines of :meth:`uav_envs.maps.FloorPlan.wall_lines`, shape ``(n, 2, 2)`` [m].
        point: ``(x, y)`` [m].

    Raises:
        AgentError: If no two non-parallel faces are on the point's free side.
    """
    p = np.asarray(point, dtype=np.float64)[:2]
    walls = [KnownWall.from_segment(a, b) for a, b in np.asarray(wall_lines, dtype=np.float64)]
    walls = [w for w in walls if w.distance(p) > 0.0]
    if not walls:
        raise AgentError("no wall faces the hover point")
    walls.sort(key=lambda w: w.distance(p))
    first = walls[0]
    for w in walls[1:]:
        if abs(float(first.normal @ w.normal)) < 0.5:
            return first, w
    raise AgentError("the hover point sees no two non-parallel walls")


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
        )

    def reset(self, seed: int | None = None) -> None:
        """Forget the estimate and the integrators."""
        self.estimator.reset()
        self.controller.reset()

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from the sensor estimate (never reads ``info["state"]``)."""
        est = self.estimator.update(obs, info)
        self.last_estimate = est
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
