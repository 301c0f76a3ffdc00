"""Wall following from local laser ranges only (chapter 7, (7.1)-(7.4)).

Every valid laser return repels the vehicle and a virtual target two metres ahead, on the side of
the followed wall, attracts it:

    F = F_att - F_rep                                              (7.1)
    F_att = exp(-|T|^2 / (2 sigma_1^2)) T_hat                      (7.2)
    F_rep = sum_k exp(-|W_k|^2 / (2 sigma_2^2)) W_hat_k / (sigma_2 K)   (7.3)

``T`` and ``W_k`` are the vectors from the CG to the target and to the ``k``-th return, ``K`` the
number of valid returns. The thesis calls ``T`` and ``W(k)`` unit vectors pointing to the target and
the points, while the Gaussians take their lengths: here the exponent uses the distances and
the direction is the unit vector (``T_hat``, ``W_hat``), so each force is bounded and the
repulsion of a return decreases with its distance.

The velocity reference is proportional to ``F``; the heading reference moves from the current
heading by ``alpha`` (5 %) of the angle between the heading and a least-squares line through the
followed side's returns. Everything is in the body's horizontal plane (FRD: ``x`` forward,
``y`` right; a wall on the left has ``y < 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from baselines.control.linear import FloatArray
from baselines.geometry import Line, fit_line, scan_points

Side = Literal["left", "right"]

#: (7.4): stiffness of the attraction and of the repulsion [m], and the heading fraction [1].
SIGMA_1: float = 2.0
SIGMA_2: float = 1.0
ALPHA: float = 0.05
#: Distance of the virtual target ahead of the CG [m] (section 7.2).
TARGET_DISTANCE: float = 2.0


def attractive_force(target: ArrayLike, sigma_1: float = SIGMA_1) -> FloatArray:
    """(7.2) for a target at ``target`` (body ``(x, y)`` [m], shape ``(2,)``); shape ``(2,)`` [1]."""
    t = np.asarray(target, dtype=np.float64).reshape(2)
    dist = float(np.hypot(t[0], t[1]))
    if dist == 0.0:
        return np.zeros(2)
    return np.asarray(math.exp(-(dist**2) / (2.0 * sigma_1**2)) * t / dist, dtype=np.float64)


def repulsive_force(points: ArrayLike, sigma_2: float = SIGMA_2, count: int | None = None) -> FloatArray:
    """(7.3) of the returns ``points`` (body ``(x, y)`` [m], shape ``(k, 2)``); shape ``(2,)`` [1].

    Args:
        points: Valid returns.
        sigma_2: Stiffness [m].
        count: ``K``, the number of valid returns (default ``k``).
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    k = pts.shape[0] if count is None else int(count)
    if k == 0 or pts.shape[0] == 0:
        return np.zeros(2)
    dist = np.hypot(pts[:, 0], pts[:, 1])
    ok = dist > 0.0
    w = np.exp(-(dist[ok] ** 2) / (2.0 * sigma_2**2)) / dist[ok]
    return np.asarray((w[:, None] * pts[ok]).sum(axis=0) / (sigma_2 * k), dtype=np.float64)


def virtual_target(side: Side, distance: float = TARGET_DISTANCE, bearing: float = math.pi / 4) -> FloatArray:
    """Body position of the virtual target, front-left or front-right [m], shape ``(2,)``.

    Args:
        side: Side of the followed wall.
        distance: Distance from the CG [m].
        bearing: Angle off the heading towards ``side`` [rad] (section 7.2 says "left-front";
            45 deg is an assumption).
    """
    sign = _side_sign(side)
    return np.array([distance * math.cos(bearing), sign * distance * math.sin(bearing)])


def _side_sign(side: str) -> float:
    if side == "left":
        return -1.0
    if side == "right":
        return 1.0
    raise ValueError(f"side must be 'left' or 'right', got {side!r}")


def side_points(points: ArrayLike, side: Side) -> FloatArray:
    """Returns on one side of the heading (left: ``y < 0``, right: ``y > 0``), shape ``(j, 2)``."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return pts[_side_sign(side) * pts[:, 1] > 0.0]


def heading_reference(yaw: float, wall: Line, alpha: float = ALPHA) -> float:
    """Step 3 of section 7.2: ``yaw + alpha * psi_w`` [rad], ``psi_w`` the line's angle to the heading."""
    return yaw + alpha * wall.angle


@dataclass(frozen=True)
class WallFollowingCommand:
    """Output of :meth:`WallFollowingPlanner.plan`.

    Attributes:
        velocity: Horizontal velocity reference in body axes ``(u, v)`` [m/s], shape ``(2,)``.
        heading: Heading reference [rad] (absolute, from the given yaw).
        force: Resultant ``F`` of (7.1) [1], shape ``(2,)``.
        attraction: ``F_att`` [1], shape ``(2,)``.
        repulsion: ``F_rep`` [1], shape ``(2,)``.
        wall: Line fitted to the followed side, or ``None`` with fewer than ``min_line_points``.
    """

    velocity: FloatArray
    heading: float
    force: FloatArray
    attraction: FloatArray
    repulsion: FloatArray
    wall: Line | None


class WallFollowingPlanner:
    """The potential-field wall follower of section 7.2 with the parameters (7.4).

    Args:
        side: Side of the followed wall.
        sigma_1: Attraction stiffness [m].
        sigma_2: Repulsion stiffness [m].
        alpha: Heading fraction [1] (0.05 for the 5 % of (7.4)).
        speed_gain: Velocity reference per unit force [m/s] (assumption: about 0.6 m/s in open space).
        max_speed: Bound on the velocity reference [m/s].
        target_distance: Distance of the virtual target [m].
        target_bearing: Bearing of the target off the heading [rad].
        min_range: Returns at or below are invalid [m].
        max_range: Returns at or above are invalid [m].
        min_line_points: Fewest side returns for a line fit.
    """

    def __init__(
        self,
        side: Side = "left",
        sigma_1: float = SIGMA_1,
        sigma_2: float = SIGMA_2,
        alpha: float = ALPHA,
        speed_gain: float = 1.0,
        max_speed: float = 1.0,
        target_distance: float = TARGET_DISTANCE,
        target_bearing: float = math.pi / 4,
        min_range: float = 0.0,
        max_range: float = math.inf,
        min_line_points: int = 5,
    ) -> None:
        _side_sign(side)
        for name, v in (("sigma_1", sigma_1), ("sigma_2", sigma_2), ("target_distance", target_distance)):
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be positive, got {v}")
        if not 0.0 <= alpha <= 1.0:
            raise ValueError(f"alpha is a fraction in [0, 1], got {alpha}")
        self.side: Side = side
        self.sigma_1 = float(sigma_1)
        self.sigma_2 = float(sigma_2)
        self.alpha = float(alpha)
        self.speed_gain = float(speed_gain)
        self.max_speed = float(max_speed)
        self.target = virtual_target(side, target_distance, target_bearing)
        self.min_range = float(min_range)
        self.max_range = float(max_range)
        self.min_line_points = int(min_line_points)

    def plan(self, ranges: ArrayLike, angles: ArrayLike, yaw: float) -> WallFollowingCommand:
        """References from one scan.

        Args:
            ranges: Ranges [m], shape ``(n,)`` (no return as 0, :func:`~baselines.geometry.scan_points`).
            angles: Beam angles in the body frame [rad], shape ``(n,)``.
            yaw: Current heading [rad].
        """
        pts = scan_points(ranges, angles, self.min_range, self.max_range)
        f_att = attractive_force(self.target, self.sigma_1)
        f_rep = repulsive_force(pts, self.sigma_2)
        force = f_att - f_rep  # (7.1)
        vel = self.speed_gain * force
        speed = float(np.hypot(vel[0], vel[1]))
        if speed > self.max_speed:
            vel = vel * (self.max_speed / speed)
        side = side_points(pts, self.side)
        wall: Line | None = None
        if side.shape[0] >= self.min_line_points:
            try:
                wall = fit_line(side)
            except ValueError:  # all side returns at one point: no direction to follow
                wall = None
        heading = yaw if wall is None else heading_reference(yaw, wall, self.alpha)
        return WallFollowingCommand(vel, heading, force, f_att, f_rep, wall)
