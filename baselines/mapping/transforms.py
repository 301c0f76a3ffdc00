"""Scanner -> body -> world transforms of the rotating laser (thesis section 9.3.1, eqs. (9.10)-(9.16)).

Frames. The world is North-East-Down, the body forward-right-down (section 9.3). The scanner
frame has its ``x`` axis along the beam at angle 0, its ``y`` axis along the beam at angle
``+pi / 2`` and ``z`` completing a right-handed frame, so a return at range ``r`` and beam angle
``a`` is ``(r cos a, r sin a, -H)`` (eqs. (9.10)-(9.12); ``H`` is the height of the beam plane
above the scanner's reference point, 0 when the origin is the centre of the mirror).

The scanner is carried by a mount (``R_mount``, ``T_b/s``) on a servo that turns it about a body
axis through the scanner origin by the servo angle ``s``, so ``R_b/s = R_axis(s) R_mount``
(eq. (9.13) with the servo's "yawing" mode of Fig. 9.7: the axis is body ``z``). The world pose
of the body is its roll, pitch, yaw and NED position (eqs. (9.15)-(9.16)). Both rotations are
the z-y-x Euler matrix printed under (9.13) and (9.15) (:func:`euler_matrix`).

Everything is vectorised over beams: one scan costs two ``(n, 3) @ (3, 3)`` products.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_envs.frames import euler_to_rotation

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def euler_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """The rotation matrix of eqs. (9.13) and (9.15) from roll, pitch, yaw (z-y-x order).

    It is the body-to-NED matrix of eq. (4.1), :func:`uav_envs.frames.euler_to_rotation`.

    Args:
        roll: phi [rad].
        pitch: theta [rad].
        yaw: psi [rad].

    Returns:
        ``R`` with ``v_parent = R @ v_child``, shape ``(3, 3)``.
    """
    return euler_to_rotation(roll, pitch, yaw)


def axis_rotation(axis: ArrayLike, angle: float) -> FloatArray:
    """Rotation by ``angle`` [rad] about ``axis`` (Rodrigues' formula), shape ``(3, 3)``.

    Args:
        axis: Rotation axis, shape ``(3,)``, non-zero (normalised here).
        angle: Right-handed rotation angle [rad].

    Raises:
        ValueError: For an axis that is not a finite non-zero 3-vector.
    """
    a = np.asarray(axis, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or not np.linalg.norm(a) > 0.0:
        raise ValueError(f"axis must be a finite non-zero 3-vector, got {axis!r}")
    x, y, z = a / np.linalg.norm(a)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def polar_to_scanner(ranges: ArrayLike, angles: ArrayLike, h_scanner: float = 0.0) -> FloatArray:
    """Scanner-frame points of one scan, eqs. (9.10)-(9.12).

    Args:
        ranges: Ranges [m], shape ``(n,)``.
        angles: Beam angles [rad], shape ``(n,)``.
        h_scanner: ``H_scanner`` of (9.12): the beam plane's offset along the scanner's ``-z`` [m].

    Returns:
        ``(x, y, z)`` [m], shape ``(n, 3)``.

    Raises:
        ValueError: If ``ranges`` and ``angles`` are not 1-D arrays of the same length.
    """
    r = np.asarray(ranges, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    if r.ndim != 1 or r.shape != a.shape:
        raise ValueError(f"ranges and angles must be 1-D of the same length, got {r.shape} and {a.shape}")
    return np.column_stack([r * np.cos(a), r * np.sin(a), np.full_like(r, -h_scanner)])


def _check_points(points: ArrayLike, who: str) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{who}: points must have shape (n, 3), got {p.shape}")
    return p


def _check_rotation(rotation: ArrayLike, who: str) -> FloatArray:
    r = np.asarray(rotation, dtype=np.float64)
    if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0.0:
        raise ValueError(f"{who}: rotation must be a proper 3x3 rotation matrix, got shape {r.shape}")
    return r


def _check_vector(v: ArrayLike, who: str) -> FloatArray:
    t = np.asarray(v, dtype=np.float64)
    if t.shape != (3,) or not np.all(np.isfinite(t)):
        raise ValueError(f"{who}: translation must be 3 finite numbers, got {v!r}")
    return t


def scanner_to_body(points: ArrayLike, r_bs: ArrayLike, t_bs: ArrayLike) -> FloatArray:
    """Eq. (9.13): ``p_b = R_b/s p_s + T_b/s``.

    Args:
        points: Scanner-frame points [m], shape ``(n, 3)``.
        r_bs: Scanner-to-body rotation, shape ``(3, 3)`` (servo included).
        t_bs: Scanner origin in the body frame, FRD [m], shape ``(3,)`` (eq. (9.14)).

    Returns:
        Body-frame points [m], shape ``(n, 3)``.
    """
    p = _check_points(points, "scanner_to_body")
    return p @ _check_rotation(r_bs, "scanner_to_body").T + _check_vector(t_bs, "scanner_to_body")


def body_to_world(points: ArrayLike, r_gb: ArrayLike, t_gb: ArrayLike) -> FloatArray:
    """Eq. (9.15): ``p_g = R_g/b p_b + T_g/b``.

    Args:
        points: Body-frame points [m], shape ``(n, 3)``.
        r_gb: Body-to-NED rotation (:func:`euler_matrix` of the vehicle's attitude), ``(3, 3)``.
        t_gb: Body origin (the CG) in NED [m], shape ``(3,)`` (eq. (9.16)).

    Returns:
        NED points [m], shape ``(n, 3)``.
    """
    p = _check_points(points, "body_to_world")
    return p @ _check_rotation(r_gb, "body_to_world").T + _check_vector(t_gb, "body_to_world")


def scanner_rotation(
    mount_rotation: ArrayLike, servo_angle: float = 0.0, servo_axis: ArrayLike = (0.0, 0.0, 1.0)
) -> FloatArray:
    """``R_b/s`` of (9.13) for a scanner on a servo: ``R_axis(servo_angle) R_mount``, ``(3, 3)``.

    Args:
        mount_rotation: Scanner-to-body rotation at servo angle 0, shape ``(3, 3)``.
        servo_angle: Servo angle [rad].
        servo_axis: Servo axis in the body frame, shape ``(3,)`` (body ``z``: "yawing" mode).
    """
    r = _check_rotation(mount_rotation, "scanner_rotation")
    return axis_rotation(servo_axis, servo_angle) @ r


def scan_to_world(
    ranges: ArrayLike,
    angles: ArrayLike,
    r_bs: ArrayLike,
    t_bs: ArrayLike,
    position: ArrayLike,
    euler: ArrayLike,
    min_range: float = 0.0,
    max_range: float = math.inf,
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """One scan to the world, eqs. (9.10)-(9.16): the returns and the scanner's origin in NED.

    Args:
        ranges: Ranges [m], shape ``(n,)``; readings ``<= min_range`` (the laser's 0 = no
            return), ``>= max_range`` or non-finite are dropped.
        angles: Beam angles [rad], shape ``(n,)``.
        r_bs: Scanner-to-body rotation (:func:`scanner_rotation`), shape ``(3, 3)``.
        t_bs: Scanner origin in the body frame, FRD [m], shape ``(3,)``.
        position: Vehicle CG in NED [m], shape ``(3,)``.
        euler: Vehicle roll, pitch, yaw [rad], shape ``(3,)``.
        min_range: Shortest valid reading [m].
        max_range: Readings at or beyond this are no return [m].

    Returns:
        ``points`` NED [m] of the valid returns ``(k, 3)``, the scanner origin NED [m] ``(3,)``,
        and the mask of valid beams ``(n,)``.

    Raises:
        ValueError: For mismatched shapes or a bad rotation, translation or attitude.
    """
    r = np.asarray(ranges, dtype=np.float64)
    e = np.asarray(euler, dtype=np.float64)
    if e.shape != (3,) or not np.all(np.isfinite(e)):
        raise ValueError(f"scan_to_world: euler must be (roll, pitch, yaw), 3 finite numbers, got {euler!r}")
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(r) & (r > min_range) & (r < max_range)
    p_s = polar_to_scanner(r, angles)[ok]
    r_gb = euler_matrix(float(e[0]), float(e[1]), float(e[2]))
    t_gb = _check_vector(position, "scan_to_world")
    t_bs_v = _check_vector(t_bs, "scan_to_world")
    # Compose the two rigid transforms once: p_g = R_gb (R_bs p_s + T_bs) + T_gb.
    r_gs = r_gb @ _check_rotation(r_bs, "scan_to_world")
    origin = r_gb @ t_bs_v + t_gb
    return p_s @ r_gs.T + origin, origin, ok
