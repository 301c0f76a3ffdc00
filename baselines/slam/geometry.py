"""Planar pose algebra shared by the SLAM filters.

A pose is ``(x, y, theta)``: position [m] in the world frame and heading [rad]. An odometry
increment ``(dx, dy, dtheta)`` is expressed in the robot frame at the start of the step, so that
composing it onto a pose is ``p' = p + R(theta) (dx, dy)``, ``theta' = theta + dtheta``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.geometry import wrap_angles

FloatArray = NDArray[np.float64]


def rotation(theta: float) -> FloatArray:
    """The 2-D rotation matrix ``R(theta)``, shape (2, 2)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def compose(pose: ArrayLike, delta: ArrayLike) -> FloatArray:
    """Compose a robot-frame increment onto a pose (the odometry motion model).

    Args:
        pose: ``(..., 3)`` poses ``(x, y, theta)`` [m, m, rad].
        delta: ``(..., 3)`` increments ``(dx, dy, dtheta)`` in the robot frame [m, m, rad].

    Returns:
        ``(..., 3)`` composed poses, heading wrapped to ``[-pi, pi)``.
    """
    p = np.asarray(pose, dtype=float)
    d = np.asarray(delta, dtype=float)
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    out = np.empty(np.broadcast_shapes(p.shape, d.shape))
    out[..., 0] = p[..., 0] + c * d[..., 0] - s * d[..., 1]
    out[..., 1] = p[..., 1] + s * d[..., 0] + c * d[..., 1]
    out[..., 2] = wrap_angles(p[..., 2] + d[..., 2])
    return out


def relative(pose_a: ArrayLike, pose_b: ArrayLike) -> FloatArray:
    """The increment that takes pose ``a`` to pose ``b``, in ``a``'s frame (inverse of :func:`compose`).

    Args:
        pose_a: ``(..., 3)`` start poses [m, m, rad].
        pose_b: ``(..., 3)`` end poses [m, m, rad].

    Returns:
        ``(..., 3)`` increments ``(dx, dy, dtheta)`` with ``compose(a, result) == b``.
    """
    a = np.asarray(pose_a, dtype=float)
    b = np.asarray(pose_b, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    ex, ey = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = c * ex + s * ey
    out[..., 1] = -s * ex + c * ey
    out[..., 2] = wrap_angles(b[..., 2] - a[..., 2])
    return out


def to_robot_frame(pose: ArrayLike, points: ArrayLike) -> FloatArray:
    """Express world points in the robot frame: ``R(theta)^T (l - p)``.

    Args:
        pose: ``(3,)`` robot pose [m, m, rad].
        points: ``(n, 2)`` world points [m].

    Returns:
        ``(n, 2)`` points in the robot frame [m].
    """
    p = np.asarray(pose, dtype=float)
    return (np.asarray(points, dtype=float) - p[:2]) @ rotation(float(p[2]))


def to_world_frame(pose: ArrayLike, points: ArrayLike) -> FloatArray:
    """Express robot-frame points in the world frame: ``p + R(theta) z``.

    Args:
        pose: ``(3,)`` robot pose [m, m, rad].
        points: ``(n, 2)`` robot-frame points [m].

    Returns:
        ``(n, 2)`` world points [m].
    """
    p = np.asarray(pose, dtype=float)
    return np.asarray(points, dtype=float) @ rotation(float(p[2])).T + p[:2]
