"""Plane geometry shared by the baselines: angle wrap, laser scans to points, total-least-squares lines.

- :func:`wrap_angle` wraps an angle to ``[-pi, pi]``;
- :func:`scan_points` turns a scan's valid returns ``(range, angle)`` into points
  ``(r cos a, r sin a)`` of the scanner's plane; :class:`LaserGeometry` adds the scanner mount
  (eqs. (9.10)-(9.13)) and levels the points with the IMU's roll and pitch;
- :func:`fit_line` is the total-least-squares line through 2-D points (the principal axis of their
  scatter, as the wall fits of sections 4.6-4.7, 7.2 and 9.2 use), returned as a :class:`Line`.

Gravity is :data:`uav_envs.frames.GRAVITY`, the world's own. All functions are pure numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uav_envs.frames import FloatArray, euler_to_rotation

#: Reading of a laser beam without a return (as :data:`uav_envs.sensors.laser.NO_RETURN`) [m].
NO_RETURN = 0.0


def wrap_angle(angle: float) -> float:
    """Angle wrapped to ``[-pi, pi]`` [rad] (``angle`` less the nearest multiple of ``2 pi``, exactly)."""
    return math.remainder(angle, 2.0 * math.pi)


def wrap_angles(angle: ArrayLike) -> FloatArray:
    """Angles of any shape wrapped to ``[-pi, pi)`` [rad], as float64 of the input's shape.

    The array form of :func:`wrap_angle` (which is the faster call for one float).
    """
    a = np.asarray(angle, dtype=np.float64)
    return np.asarray((a + np.pi) % (2.0 * np.pi) - np.pi, dtype=np.float64)


def scan_points(
    ranges: ArrayLike,
    angles: ArrayLike,
    min_range: float = NO_RETURN,
    max_range: float = math.inf,
    sector: tuple[float, float] | None = None,
) -> FloatArray:
    """Valid returns of a scan as points of the scan plane, ``(r cos a, r sin a)``.

    Args:
        ranges: Ranges [m], shape ``(n,)``; readings ``<= min_range``, ``>= max_range`` or not
            finite are dropped (the laser reports no return as :data:`NO_RETURN`).
        angles: Beam angles [rad], shape ``(n,)`` (in the frame the points are wanted in: the
            scanner's, or the body's for a scanner mounted level).
        min_range: Readings at or below are invalid [m].
        max_range: Readings at or above are invalid [m].
        sector: Keep only beams with ``lo <= angle <= hi`` [rad].

    Returns:
        Points ``(x, y)`` [m], shape ``(k, 2)``.

    Raises:
        ValueError: If the shapes differ or are not 1-D.
    """
    r = np.asarray(ranges, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    if r.ndim != 1 or r.shape != a.shape:
        raise ValueError(f"ranges and angles must be 1-D of the same shape, got {r.shape} and {a.shape}")
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(r) & np.isfinite(a) & (r > min_range) & (r < max_range)
    if sector is not None:
        lo, hi = sector
        ok &= (a >= lo) & (a <= hi)
    return np.column_stack([r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])])


@dataclass(frozen=True)
class LaserGeometry:
    """Beam angles and mount of a scanning laser.

    Attributes:
        angles: Beam angles in the scanner frame [rad], shape ``(n,)`` (positive towards the
            scanner's ``y`` axis).
        mount_rotation: Scanner-to-body rotation, shape ``(3, 3)``.
        mount_position: Scanner origin in the body frame, FRD [m], shape ``(3,)``.
        max_range: Longest valid range [m]; readings at or beyond it are treated as no return.
    """

    angles: FloatArray
    mount_rotation: FloatArray
    mount_position: FloatArray
    max_range: float

    def body_points(self, ranges: ArrayLike) -> FloatArray:
        """Body-frame FRD points of the valid returns (eqs. (9.10)-(9.12)).

        Args:
            ranges: One scan [m], shape ``(n,)``; :data:`NO_RETURN` and max-range beams are dropped.

        Returns:
            Points [m], shape ``(k, 3)``.

        Raises:
            ValueError: If the scan does not have one range per beam.
        """
        r = np.asarray(ranges, dtype=np.float64).reshape(-1)
        if r.shape != self.angles.shape:
            raise ValueError(f"scan has {r.size} beams, the laser geometry {self.angles.size}")
        xy = scan_points(r, self.angles, NO_RETURN, self.max_range * 0.999)
        pts = np.column_stack([xy[:, 0], xy[:, 1], np.zeros(len(xy))])
        return np.asarray(pts @ self.mount_rotation.T + self.mount_position)

    def level_points(self, ranges: ArrayLike, roll: float, pitch: float) -> FloatArray:
        """Scan points in the heading frame (body turned level: x forward, y right), horizontal part.

        Args:
            ranges: One scan [m], shape ``(n,)``.
            roll: Roll [rad] (from the IMU).
            pitch: Pitch [rad].

        Returns:
            ``(x, y)`` [m], shape ``(k, 2)``, relative to the CG.
        """
        pb = self.body_points(ranges)
        r_level = euler_to_rotation(roll, pitch, 0.0)  # body -> heading frame, eq. (4.1) with psi = 0
        return np.asarray((pb @ r_level.T)[:, :2])

    def body_angles(self) -> FloatArray:
        """Bearings of the beam directions in the body frame, ``atan2(y_b, x_b)`` [rad], shape ``(n,)``.

        The mount may mirror the scanner's angles (section 3.7).
        """
        xy = scan_points(np.ones_like(self.angles), self.angles)
        body = np.column_stack([xy[:, 0], xy[:, 1], np.zeros(len(xy))]) @ self.mount_rotation.T
        return np.asarray(np.arctan2(body[:, 1], body[:, 0]))


@dataclass(frozen=True)
class Line:
    """A straight line of the plane, ``{q : normal . q = distance}``, as :func:`fit_line` reports it.

    Attributes:
        normal: Unit normal from the origin (the vehicle) towards the line, ``(x, y)``, shape ``(2,)``.
        distance: Perpendicular distance of the origin from the line, ``>= 0`` [m].
        direction: Unit direction along the line with ``x >= 0``, shape ``(2,)``.
        angle: Angle of the direction, ``atan2(t_y, t_x)`` in ``[-pi/2, pi/2]`` [rad] (for a wall
            in the heading frame, its angle ``psi_w`` relative to the heading, (4.66)).
        rms: Root-mean-square perpendicular residual of the fitted points [m].
        n_points: Number of points fitted.
    """

    normal: FloatArray
    distance: float
    direction: FloatArray
    angle: float
    rms: float
    n_points: int

    @property
    def normal_angle(self) -> float:
        """Angle of the normal, ``atan2(n_y, n_x)`` [rad]."""
        return math.atan2(float(self.normal[1]), float(self.normal[0]))


def line_direction(normal: ArrayLike) -> FloatArray:
    """Unit direction of a line with unit normal ``normal``, the one with ``x >= 0``, shape ``(2,)``."""
    n = np.asarray(normal, dtype=np.float64).reshape(2)
    t = np.array([-n[1], n[0]])
    if t[0] < 0.0 or (t[0] == 0.0 and t[1] < 0.0):
        t = -t
    return t


def fit_line(points: ArrayLike) -> Line:
    """Total-least-squares line through 2-D points.

    The normal is the eigenvector of the points' scatter matrix with the smallest eigenvalue (the
    principal axis of the centred points is the direction), chosen to point from the origin
    towards the line; the RMS orthogonal residual is the square root of that eigenvalue.

    Args:
        points: Points ``(x, y)`` [m], shape ``(k, 2)``, ``k >= 2``, finite and not all equal.

    Returns:
        The :class:`Line`.

    Raises:
        ValueError: For a wrong shape, fewer than two points, non-finite points or points that
            all coincide (no direction).
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"fit_line needs points of shape (k, 2), got {p.shape}")
    if len(p) < 2 or not np.all(np.isfinite(p)):
        raise ValueError(f"fit_line needs at least 2 finite points, got {len(p)}")
    mean = p.mean(axis=0)
    cov = np.cov((p - mean).T, bias=True)
    w, v = np.linalg.eigh(cov)
    if float(w[1]) <= 1e-24:
        raise ValueError("fit_line: all points coincide, the line direction is undefined")
    n = v[:, 0]  # smallest eigenvalue: the normal
    c = float(n @ mean)
    if c < 0.0:
        n, c = -n, -c
    t = line_direction(n)
    return Line(
        normal=n,
        distance=c,
        direction=t,
        angle=math.atan2(float(t[1]), float(t[0])),
        rms=math.sqrt(max(float(w[0]), 0.0)),
        n_points=len(p),
    )
