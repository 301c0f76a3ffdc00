"""Outer-loop references in the local-wall frame from laser ranges only (sections 4.6-4.7).

A scan's beams ``(range, angle)`` become points in the body's horizontal plane
(``x = r cos a`` forward, ``y = r sin a`` right, FRD, the beam-angle convention of
:mod:`uav_envs.sensors.laser`; :func:`baselines.geometry.scan_points`). A total-least-squares line
through a wall's points (:func:`baselines.geometry.fit_line`, a :class:`~baselines.geometry.Line`)
gives its perpendicular distance ``d`` and its angle ``psi_w`` (``Line.angle``) relative to the
heading; the references of the RPT outer loop follow from (4.65)-(4.69), all in body axes (the
vehicle sits at the origin, ``p = 0``).

Vectors used below, in body axes: ``n`` is the unit normal from the vehicle towards the wall
(the wall is ``{q : n . q = d}``), ``t`` the unit direction of the wall with ``t_x >= 0`` (the
local-wall ``x_w`` axis, at an acute angle with ``x_b``), ``psi_w = atan2(t_y, t_x)``. For a wall
on the left, ``y_w = -n`` and ``R_b/w`` of (4.66) has columns ``(t, -n)``; the functions use
``t`` and ``n`` directly, which holds for a wall on either side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from baselines.control.linear import FloatArray
from baselines.geometry import Line, fit_line, scan_points


def fit_wall(
    ranges: ArrayLike,
    angles: ArrayLike,
    sector: tuple[float, float],
    min_range: float = 0.0,
    max_range: float = math.inf,
) -> Line:
    """Line fit of the returns in a beam sector (``fit_line`` of ``scan_points``, :mod:`baselines.geometry`).

    Typical sectors [rad]: left wall ``(-2.0, -1.1)``, front wall ``(-0.45, 0.45)``, right wall
    ``(1.1, 2.0)``.
    """
    return fit_line(scan_points(ranges, angles, min_range, max_range, sector))


def rotation_body_from_wall(psi_w: float) -> FloatArray:
    """``R_b/w`` of (4.66), shape ``(3, 3)``: wall-frame vectors to body axes (wall on the left)."""
    c, s = math.cos(psi_w), math.sin(psi_w)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class OuterReference:
    """References of the outer loop in body axes (the vehicle at the origin).

    Attributes:
        position: ``p_r`` [m], shape ``(3,)``.
        velocity: ``v_r`` [m/s], shape ``(3,)``.
        acceleration: ``a_r`` [m/s^2], shape ``(3,)``.
        heading: Heading reference relative to the current heading [rad] (to add to ``psi``).
    """

    position: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    heading: float


def _height_term(height: float | None, height_ref: float | None) -> float:
    if (height is None) != (height_ref is None):
        raise ValueError("give both height and height_ref, or neither")
    if height is None or height_ref is None:
        return 0.0
    # Body z points down: reaching height_ref from height means moving down by height - height_ref.
    return float(height - height_ref)


def wall_following_reference(
    wall: Line,
    distance_ref: float,
    speed: float,
    lookahead_time: float,
    height: float | None = None,
    height_ref: float | None = None,
) -> OuterReference:
    """References for flight along a wall, (4.65)-(4.67).

    ``p_R = (v_R dt, r, 0)`` and ``p = (0, d, 0)`` in the local-wall frame give
    ``p_r = R_b/w (p_R - p) = v_R dt t + (d - r) n`` and ``v_r = R_b/w (v_R, 0, 0) = v_R t``; ``a_r = 0``
    (constant speed). The heading reference keeps the heading parallel to the wall (``psi_w``).

    Args:
        wall: The followed wall.
        distance_ref: Distance to hold ``r`` [m], positive.
        speed: Speed along the wall ``v_R`` [m/s] (positive along ``t``, forward).
        lookahead_time: ``dt`` of the next reference point [s].
        height: Measured height above the floor [m] (optional, with ``height_ref``).
        height_ref: Height to hold [m].
    """
    if not distance_ref > 0.0:
        raise ValueError(f"distance_ref must be positive, got {distance_ref}")
    t, n = wall.direction, wall.normal
    pos_xy = speed * lookahead_time * t + (wall.distance - distance_ref) * n
    pos = np.array([pos_xy[0], pos_xy[1], _height_term(height, height_ref)])
    vel = np.array([speed * t[0], speed * t[1], 0.0])
    return OuterReference(pos, vel, np.zeros(3), wall.angle)


def corner_reference(
    front: Line,
    side: Line,
    distance_front: float,
    distance_side: float,
    height: float | None = None,
    height_ref: float | None = None,
) -> OuterReference:
    """References for hovering in a corner, (4.68)-(4.69).

    The hover point ``q`` lies at ``r_x`` from the front wall and ``r_y`` from the side wall:
    ``n_f . q = d_f - r_x`` and ``n_s . q = d_s - r_y`` (exact for any angle between the walls);
    ``v_r = a_r = 0``; the heading is held parallel to the side wall.

    Raises:
        ValueError: If the two walls are parallel (within about 6 deg).
    """
    for name, v in (("distance_front", distance_front), ("distance_side", distance_side)):
        if not v > 0.0:
            raise ValueError(f"{name} must be positive, got {v}")
    m = np.vstack([front.normal, side.normal])
    if abs(np.linalg.det(m)) < 0.1:
        raise ValueError("corner_reference: the front and side walls are (nearly) parallel")
    q = np.linalg.solve(m, np.array([front.distance - distance_front, side.distance - distance_side]))
    pos = np.array([q[0], q[1], _height_term(height, height_ref)])
    return OuterReference(pos, np.zeros(3), np.zeros(3), side.angle)


class FilteredDifference:
    """Velocity from successive positions by finite difference and a first-order low-pass (section 4.6).

    Args:
        time_constant: Filter time constant [s] (0: raw difference).
        size: Length of the position vector.
    """

    def __init__(self, time_constant: float = 0.2, size: int = 3) -> None:
        if not time_constant >= 0.0:
            raise ValueError(f"time_constant must be >= 0, got {time_constant}")
        self.time_constant = float(time_constant)
        self.size = int(size)
        self._last: FloatArray | None = None
        #: Filtered velocity [m/s], shape ``(size,)``.
        self.velocity: FloatArray = np.zeros(self.size)

    def reset(self) -> None:
        """Forget the last position and zero the velocity."""
        self._last = None
        self.velocity = np.zeros(self.size)

    def update(self, position: ArrayLike, dt: float, shift: ArrayLike | None = None) -> FloatArray:
        """Add a position sample taken ``dt`` [s] after the previous one.

        Args:
            position: Position [m], shape ``(size,)``.
            dt: Time since the previous sample [s].
            shift: Displacement of the measuring frame since the previous sample, expressed in the
                current frame [m] (when the positions are relative to a moving frame); ignored if ``None``.

        Returns:
            The filtered velocity [m/s], shape ``(size,)``.
        """
        p = np.asarray(position, dtype=np.float64).reshape(self.size)
        if not dt > 0.0:
            raise ValueError(f"dt must be positive, got {dt}")
        if self._last is not None:
            raw = (p - self._last) / dt
            if shift is not None:
                raw = raw + np.asarray(shift, dtype=np.float64).reshape(self.size) / dt
            k = dt / (self.time_constant + dt)
            self.velocity = self.velocity + k * (raw - self.velocity)
        self._last = p
        return self.velocity.copy()
