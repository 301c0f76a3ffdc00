"""ICP laser odometry: the motion between consecutive 2-D laser scans (thesis section 6.2).

The kernels follow section 6.2.2:

- correspondences by the nearest-neighbour rule (6.32), exact, on a uniform grid built once per
  reference scan (:mod:`baselines.odometry.kernels`; the point-to-line iterations are one compiled
  call; the point-to-point error queries a ``scipy.spatial.cKDTree``);
- :func:`svd_alignment`, the weighted least-squares rigid alignment (6.33): the translation maps
  the weighted centroids (6.34)-(6.36), the rotation comes from the SVD of the cross-covariance
  (6.42)-(6.48) with the reflection fix (6.51).

:class:`Icp` is one odometry run: it keeps the reference (the last scan, or a short window of the
last scans in a common frame) and registers each new scan with :meth:`Icp.register_frame`, from an
initial guess that is the constant-velocity prediction, an odometry increment, or either with the
IMU's yaw increment in place of the heading (section 6.2.1, "Initial Estimation").

Two error metrics are offered (:attr:`IcpConfig.error`): the thesis's point-to-point error
(6.33), solved in closed form by :func:`svd_alignment` at each iteration, and the point-to-line
error (each residual projected on the reference's local normal), solved by Gauss-Newton. On
the real logs the point-to-line error converges in fewer iterations and to a smaller drift (see
``docs/odometry.md``); it is the default.

Degeneracy (section 6.2.1, "Degenerate Cases"): along a single wall, or in a corridor of two
parallel walls, the motion along the walls is not observable. The point-to-line Hessian
``J^T J`` over the final correspondences tells which directions are: its eigenvector of the
smallest eigenvalue, with the rotation scaled by the scan's radius so that all three axes are
lengths, is reported as :attr:`IcpResult.degenerate_direction` when its eigenvalue ratio is under
:attr:`IcpConfig.degeneracy_ratio`, and the solver leaves the initial guess unchanged along it.
The information matrix lets a filter weight, or drop, that direction.

Everything here is numpy, scipy and the compiled loops of :mod:`baselines.odometry.kernels`: no
I/O, no plotting.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from baselines.geometry import wrap_angle
from baselines.odometry import kernels

FloatArray = NDArray[np.float64]

#: Error metrics :class:`Icp` can minimise.
ErrorMetric = Literal["point_to_point", "point_to_line"]
#: Shifts of the position the heading search also starts from [m] (:attr:`IcpConfig.translation_search`):
#: forward and back half a metre and a metre, sideways half a metre.
TRANSLATION_SEARCH = ((0.5, 0.0), (1.0, 0.0), (-0.5, 0.0), (-1.0, 0.0), (0.0, 0.5), (0.0, -0.5))


# --------------------------------------------------------------------------------------------------
# SE(2) helpers


def rotation_2d(theta: float) -> FloatArray:
    """Rotation matrix of angle ``theta`` [rad], shape ``(2, 2)``."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _pose(a: ArrayLike) -> list[float]:
    """``(x, y, theta)`` as Python floats (the same values as numpy's: the arithmetic is IEEE either way)."""
    p: list[float] = np.asarray(a, dtype=np.float64).tolist()
    return p


def compose(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Pose ``a`` followed by ``b`` (``b`` expressed in ``a``'s frame), each ``(x, y, theta)`` [m, rad]."""
    ax, ay, at = _pose(a)
    bx, by, bt = _pose(b)
    c, s = math.cos(at), math.sin(at)
    return np.array([ax + c * bx - s * by, ay + s * bx + c * by, wrap_angle(at + bt)])


def relative(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Pose of ``b`` in the frame of ``a`` (the increment ``a^-1 b``), each ``(x, y, theta)`` [m, rad]."""
    ax, ay, at = _pose(a)
    bx, by, bt = _pose(b)
    c, s = math.cos(at), math.sin(at)
    dx, dy = bx - ax, by - ay
    return np.array([c * dx + s * dy, -s * dx + c * dy, wrap_angle(bt - at)])


# --------------------------------------------------------------------------------------------------
# Kernels


def svd_alignment(
    source: ArrayLike, target: ArrayLike, weights: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """Rigid transform that best maps ``source`` onto ``target`` in the weighted least-squares sense.

    Solves (6.33), ``argmin_{R,t} sum_i w_i |R p_i + t - q_i|^2``: the centroids (6.35), the
    translation (6.36) ``t = q_bar - R p_bar``, ``S = X W Y^T = U Sigma V^T`` (6.44), and the
    rotation (6.51) ``R = V diag(1, ..., det(V U^T)) U^T``, which is a proper rotation also where
    ``V U^T`` alone would be a reflection (collinear or noisy, nearly degenerate point sets).

    Args:
        source: Points ``p_i``, shape ``(n, d)`` with ``d`` 2 or 3 [m].
        target: Corresponding points ``q_i``, shape ``(n, d)`` [m].
        weights: Weights ``w_i > 0``, shape ``(n,)`` (default: all ones).

    Returns:
        ``(R, t)``: rotation ``(d, d)`` with ``det R = +1`` and translation ``(d,)`` [m].

    Raises:
        ValueError: If the shapes differ, ``n < 2``, or a weight is negative or all are zero.
    """
    p = np.asarray(source, dtype=np.float64)
    q = np.asarray(target, dtype=np.float64)
    if p.ndim != 2 or p.shape != q.shape or p.shape[1] not in (2, 3):
        raise ValueError(f"source and target must both be (n, 2) or (n, 3), got {p.shape} and {q.shape}")
    if len(p) < 2:
        raise ValueError(f"need at least 2 point pairs, got {len(p)}")
    w = np.ones(len(p)) if weights is None else np.asarray(weights, dtype=np.float64)
    if w.shape != (len(p),) or np.any(w < 0) or not np.any(w > 0):
        raise ValueError(f"weights must be ({len(p)},), non-negative and not all zero")
    wsum = w.sum()
    p_bar = w @ p / wsum  # (6.35)
    q_bar = w @ q / wsum
    x = p - p_bar  # (6.38)
    y = q - q_bar
    s = (x * w[:, None]).T @ y  # S = X W Y^T (6.44), rows of x are the columns of X
    u, _, vt = np.linalg.svd(s)
    v = vt.T
    d = np.ones(p.shape[1])
    d[-1] = np.sign(np.linalg.det(v @ u.T)) or 1.0
    r = (v * d) @ u.T  # (6.51)
    t = q_bar - r @ p_bar  # (6.36)
    return r, t


def estimate_normals(
    points: ArrayLike, tree: cKDTree | None = None, neighbours: int = 5
) -> tuple[FloatArray, FloatArray]:
    """Unit normals of 2-D points from the scatter of their nearest neighbours.

    The normal of each point is the minor principal axis of the covariance of its ``neighbours``
    nearest points (itself included): the direction across a wall.

    Args:
        points: Points, shape ``(n, 2)`` [m].
        tree: A k-d tree over ``points`` to reuse (built here if not given).
        neighbours: Points per neighbourhood (at least 2; clipped to ``n``).

    Returns:
        ``(normals (n, 2), spread (n,))``: unit normals (sign arbitrary) and the ratio of the minor
        to the major variance of each neighbourhood (as :func:`scan_normals`).
    """
    p = np.asarray(points, dtype=np.float64)
    k = min(max(int(neighbours), 2), len(p))
    tree = cKDTree(p) if tree is None else tree
    _, idx = tree.query(p, k=k)
    nb = p[idx]  # (n, k, 2)
    d = nb - nb.mean(axis=1, keepdims=True)
    sxx = np.einsum("ij,ij->i", d[:, :, 0], d[:, :, 0])
    syy = np.einsum("ij,ij->i", d[:, :, 1], d[:, :, 1])
    sxy = np.einsum("ij,ij->i", d[:, :, 0], d[:, :, 1])
    # Major axis angle of the 2x2 scatter, closed form; the normal is perpendicular to it.
    phi = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    disc = np.sqrt((0.5 * (sxx - syy)) ** 2 + sxy**2)
    major, minor = 0.5 * (sxx + syy) + disc, 0.5 * (sxx + syy) - disc
    spread = np.where(major > 0, minor / np.maximum(major, 1e-30), 1.0)
    return np.stack([-np.sin(phi), np.cos(phi)], axis=1), spread


def scan_normals(points: ArrayLike, window: int = 5, max_gap: float = 0.3) -> tuple[FloatArray, FloatArray]:
    """Unit normals of the points of one scan, in beam order, from a sliding window of neighbours.

    A scan's points come in beam order, so a point's neighbours on a wall are the points next to
    it in the array: the normal is the minor axis of the scatter of ``window`` consecutive points
    (no tree search; all windows at once as one ``(n, window)`` gather). Neighbours farther than
    ``max_gap`` from the point (a jump to another surface) are left out of its window.

    Args:
        points: One scan's valid returns in beam order, shape ``(n, 2)`` [m].
        window: Points per window (odd, >= 3).
        max_gap: Largest distance of a window's point from the centre point [m].

    Returns:
        ``(normals (n, 2), spread (n,))``: unit normals (sign arbitrary) and the ratio of the
        minor to the major variance of each window (0 on a straight wall, 1 for a round blob,
        1 also where a point has no neighbour within ``max_gap``).
    """
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    half = max(int(window) // 2, 1)
    if n < 2:
        return np.tile([1.0, 0.0], (n, 1)), np.ones(n)
    idx, inside = _windows(n, half)
    q = p[idx] - p[:, None, :]  # (n, w, 2), relative to the centre point: better conditioned
    qx, qy = q[..., 0], q[..., 1]
    xx, yy = qx * qx, qy * qy
    ok = xx + yy <= max_gap**2
    ok &= inside
    w = ok.astype(np.float64)
    cnt = w.sum(axis=1)
    inv = 1.0 / cnt
    mx = np.einsum("ij,ij->i", w, qx) * inv
    my = np.einsum("ij,ij->i", w, qy) * inv
    cxx = np.einsum("ij,ij->i", w, xx) * inv - mx * mx
    cyy = np.einsum("ij,ij->i", w, yy) * inv - my * my
    b = 2.0 * (np.einsum("ij,ij->i", w, qx * qy) * inv - mx * my)
    # The major axis is at angle phi with (cos 2 phi, sin 2 phi) = (cxx - cyy, 2 cxy) / r; the
    # normal (-sin phi, cos phi) follows from the half-angle formulas (no trigonometric calls).
    a = cxx - cyy
    r = np.hypot(a, b)
    cos2 = np.divide(a, r, out=np.ones(n), where=r > 0)
    normals = np.empty((n, 2))
    normals[:, 0] = np.copysign(np.sqrt(np.maximum(0.5 * (1.0 - cos2), 0.0)), -b)
    normals[:, 1] = np.sqrt(0.5 * (1.0 + cos2))
    tr = cxx + cyy
    major = 0.5 * (tr + r)
    spread = np.where((cnt >= 3) & (major > 0), 0.5 * (tr - r) / np.maximum(major, 1e-30), 1.0)
    return normals, spread


@lru_cache(maxsize=32)
def _windows(n: int, half: int) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
    """Indices ``(n, 2 half + 1)`` of each point's window (clipped to the scan) and which lie inside it."""
    idx = np.arange(n)[:, None] + np.arange(-half, half + 1)[None, :]
    inside = (idx >= 0) & (idx < n)
    clipped = np.clip(idx, 0, n - 1)
    clipped.setflags(write=False)
    inside.setflags(write=False)
    return clipped, inside


def scan_windows(n: int, half: int) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
    """Indices ``(n, 2 half + 1)`` of each of ``n`` scan points' window of neighbours in beam order.

    The indices are clipped to the scan; the second array says which lie inside it. Both are
    read-only and cached (the windows of :func:`scan_normals`).
    """
    return _windows(n, half)


def line_hessian(points: ArrayLike, normals: ArrayLike, weights: ArrayLike | None = None) -> FloatArray:
    """Point-to-line Gauss-Newton Hessian ``sum_i w_i J_i^T J_i`` of an increment ``(dx, dy, dtheta)``.

    With the residual ``r_i = n_i . (R p_i + t - q_i)`` and ``R p_i`` the rotated source point,
    ``J_i = [n_x, n_y, n_i . perp(R p_i)]`` where ``perp(x, y) = (-y, x)``.

    Args:
        points: Rotated source points ``R p_i``, shape ``(n, 2)`` [m].
        normals: Unit normals of their correspondences, shape ``(n, 2)``.
        weights: Weights, shape ``(n,)`` (default ones).

    Returns:
        The Hessian, shape ``(3, 3)`` (units m^0, m, m^2 by block).
    """
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    jac = np.column_stack([n[:, 0], n[:, 1], n[:, 1] * p[:, 0] - n[:, 0] * p[:, 1]])
    w = np.ones(len(p)) if weights is None else np.asarray(weights, dtype=np.float64)
    return (jac * w[:, None]).T @ jac


@dataclass(frozen=True)
class Conditioning:
    """How well a registration constrains each direction of the increment ``(dx, dy, dtheta)``.

    Attributes:
        eigenvalues: Eigenvalues of the scaled Hessian ``D H D``, ascending, shape ``(3,)`` [m^0]
            (``D = diag(1, 1, 1/L)``: the rotation measured as an arc of radius ``L``).
        directions: Matching eigenvectors as columns in unscaled ``(dx, dy, dtheta)`` units,
            each normalised, shape ``(3, 3)``.
        ratio: Smallest over largest eigenvalue (1 for an isotropic problem, 0 for a degenerate one).
        radius: The length ``L`` [m] (rms distance of the points from the scanner).
    """

    eigenvalues: FloatArray
    directions: FloatArray
    ratio: float
    radius: float


def conditioning(hessian: ArrayLike, radius: float) -> Conditioning:
    """Eigen-analysis of a point-to-line Hessian with the rotation axis scaled by ``radius``.

    Args:
        hessian: ``J^T J`` of :func:`line_hessian`, shape ``(3, 3)``.
        radius: Length that turns a rotation into a displacement [m] (> 0).

    Returns:
        The :class:`Conditioning`.
    """
    h = np.asarray(hessian, dtype=np.float64)
    scale = np.array([1.0, 1.0, 1.0 / max(radius, 1e-9)])
    w, v = np.linalg.eigh(h * np.outer(scale, scale))
    dirs = v * scale[:, None]
    dirs /= np.linalg.norm(dirs, axis=0, keepdims=True)
    ratio = float(w[0] / w[-1]) if w[-1] > 0 else 0.0
    return Conditioning(w, dirs, max(ratio, 0.0), float(radius))


# --------------------------------------------------------------------------------------------------
# Configuration and result


@dataclass(frozen=True)
class IcpConfig:
    """Settings of :class:`Icp`.

    Attributes:
        error: ``"point_to_line"`` (default, Gauss-Newton) or ``"point_to_point"`` (the SVD
            alignment of (6.33)-(6.51) at each iteration).
        max_iterations: Iterations per scan (the loop of Fig. 6.31).
        tolerance: Convergence: stop when an iteration moves the estimate by less than this
            [m] in translation and [rad] in rotation.
        max_correspondence_distance: Pairs farther apart than this are rejected [m].
        trim_fraction: Of the pairs within the distance, keep this closest fraction (trimmed ICP;
            1 keeps all).
        robust_scale: Scale of the Cauchy weight ``1 / (1 + (r / s)^2)`` of each residual [m]
            (0: unweighted least squares).
        max_points: The current scan is subsampled by a uniform stride to at most this many points.
        normals: How reference normals are fitted: ``"nearest"``, to the k nearest points (a
            k-d tree query), or ``"scan_order"``, to consecutive points of the scan (no query;
            needs points in beam order).
        normal_neighbours: Nearest or consecutive points of a reference scan its normals are fitted to.
        normal_max_gap: Neighbours farther than this from a point are left out of its normal [m].
        max_line_spread: Point-to-line pairs whose reference neighbourhood spreads more than this
            (minor over major variance; 0 on a line) are rejected: clutter, corners.
        local_map_scans: The reference is this many last scans, in the frame of the last one
            (1: plain scan-to-scan matching).
        keyframe_distance: A scan joins the reference only after the sensor has moved this far
            [m] (or turned :attr:`keyframe_angle`) since the last scan that joined (0: every scan).
        keyframe_angle: See :attr:`keyframe_distance` [rad].
        degeneracy_ratio: Directions whose eigenvalue ratio (see :func:`conditioning`) is under
            this are reported degenerate and left at the initial guess.
        min_correspondences: Fewer pairs than this fail the registration (the guess is returned).
        heading_search: Offsets of the guess's heading to also start from [rad], for logs without
            odometry whose scans are far apart: each start runs a few iterations and the one
            with the most pairs within a tenth of the correspondence distance is refined (the
            "zero guess, many iterations" approach of section 6.2.1, made robust). Empty: off.
        translation_search: With the heading search, shifts ``(dx, dy)`` [m] of the position to
            also start from, applied to the best of the guess and the heading search's starts, in
            its frame and at its heading (ranked with those starts; default
            :data:`TRANSLATION_SEARCH`). The constant-velocity guess of a vehicle that turned on
            the spot is no translation; in a corridor, where the scan barely changes along the
            walls, ICP started there stays at zero while the vehicle drives off (ACES: a metre a
            scan). Only where the guess is that prediction (no explicit guess passed to
            :meth:`Icp.register_frame`): with an explicit one (odometry) a shifted start can win
            a look-alike fit far from it (the simulated flights of ``docs/make_slam_sim_table.py``,
            a few centimetres a scan, whose IMU-heading guess has no translation: ICP ATE on
            generated plan 3 0.41 -> 1.08 m with the shifts). Empty: no shifts.
        guess_gate: A registration farther than this from an explicit initial guess (odometry),
            ``(translation [m], rotation [rad])``, is taken for a false minimum: the guess is kept
            and the result marked not ``ok``.
        motion_bound: The largest plausible motion between consecutive scans, ``(translation [m],
            rotation [rad])`` of the increment from the last scan (default unbounded: no guard).
            A registration beyond it is taken for a false minimum (in a corridor, the
            back-to-front match of a symmetric scan pair): the heading search's plausible
            candidates are refined instead, else the prediction is kept, and the result is marked
            :attr:`IcpResult.guarded`. :meth:`Icp.register_frame` can override it per scan (a
            bound derived from the scan interval, see ``baselines.odometry.laser_run.MotionLimits``).
        candidate_margin: Heading-search starts whose fit (pairs within a tenth of the
            correspondence distance) is within this fraction of the best plausible fit count as
            equally good; of those, the one nearest the prediction is refined.
        refine_candidates: With the heading search and no explicit guess (the constant-velocity
            prediction; with odometry always 1), refine this many starts (1: only the first
            ranked; more: with it the distinct plausible starts of the most coarse support) and
            keep the plausible registration of the most :attr:`IcpResult.support`, the one
            nearest the prediction among those within :attr:`support_margin` of it. The coarse
            fit counts points near reference points, which along a corridor favours no motion
            (the beams hit the same spots again); the refined support counts points on the
            reference's surfaces.
        support_margin: Fraction of the most support within which refined candidates count as
            equally good (see :attr:`refine_candidates`).
    """

    error: ErrorMetric = "point_to_line"
    max_iterations: int = 30
    tolerance: float = 1e-4
    max_correspondence_distance: float = 1.0
    trim_fraction: float = 1.0
    robust_scale: float = 0.1
    max_points: int = 400
    normals: Literal["scan_order", "nearest"] = "scan_order"
    normal_neighbours: int = 7
    normal_max_gap: float = 0.3
    max_line_spread: float = 1.0
    local_map_scans: int = 1
    keyframe_distance: float = 0.0
    keyframe_angle: float = 0.0
    degeneracy_ratio: float = 0.01
    min_correspondences: int = 10
    heading_search: tuple[float, ...] = ()
    translation_search: tuple[tuple[float, float], ...] = TRANSLATION_SEARCH
    guess_gate: tuple[float, float] = (math.inf, math.inf)
    motion_bound: tuple[float, float] = (math.inf, math.inf)
    candidate_margin: float = 0.05
    refine_candidates: int = 5
    support_margin: float = 0.03

    def __post_init__(self) -> None:
        _check_bound(self.motion_bound, "motion_bound")
        if not all(len(v) == 2 and all(math.isfinite(x) for x in v) for v in self.translation_search):
            raise ValueError(
                f"translation_search must hold finite (dx, dy) shifts [m], got {self.translation_search}"
            )
        if self.refine_candidates < 1:
            raise ValueError(f"refine_candidates must be >= 1, got {self.refine_candidates}")
        if not 0 <= self.support_margin < 1:
            raise ValueError(f"support_margin must be in [0, 1), got {self.support_margin}")
        if not 0 <= self.candidate_margin < 1:
            raise ValueError(f"candidate_margin must be in [0, 1), got {self.candidate_margin}")
        if self.error not in ("point_to_point", "point_to_line"):
            raise ValueError(f"error must be 'point_to_point' or 'point_to_line', got {self.error!r}")
        if self.max_iterations < 1:
            raise ValueError(f"max_iterations must be >= 1, got {self.max_iterations}")
        if self.max_correspondence_distance <= 0:
            raise ValueError(
                f"max_correspondence_distance must be > 0 [m], got {self.max_correspondence_distance}"
            )
        if not 0 < self.trim_fraction <= 1:
            raise ValueError(f"trim_fraction must be in (0, 1], got {self.trim_fraction}")
        if self.max_points < 3 or self.local_map_scans < 1 or self.normal_neighbours < 2:
            raise ValueError("max_points >= 3, local_map_scans >= 1 and normal_neighbours >= 2 are required")


@dataclass(frozen=True)
class IcpResult:
    """Outcome of one registration: the motion of the sensor from the reference to the new scan.

    Attributes:
        rotation: Rotation of the increment, shape ``(2, 2)``.
        translation: Translation of the increment, in the reference scan's frame, shape ``(2,)`` [m].
        information: Information matrix of ``(dx, dy, dtheta)``, ``J^T J / sigma^2`` with ``sigma``
            the rms point-to-line residual, shape ``(3, 3)``.
        converged: Whether the iterations met the tolerance before :attr:`IcpConfig.max_iterations`.
        iterations: Iterations run.
        rms_residual: Root-mean-square residual of the minimised error over the kept pairs [m].
        correspondences: Pairs kept at the last iteration.
        conditioning: Eigen-analysis of the point-to-line Hessian at the solution.
        degenerate_direction: Unit vector in ``(dx, dy, dtheta)`` the scans do not constrain, or
            ``None`` when all are constrained.
        ok: Whether enough pairs were found (otherwise the increment is the initial guess).
        guarded: Whether :attr:`IcpConfig.motion_bound` changed the outcome: the heading-search
            start chosen without it, or the registration first found, lay beyond it and was replaced
            (by a plausible candidate, or by the prediction, in which case :attr:`ok` is false).
        support: Sum of the Cauchy weights of the kept pairs' point-to-line residuals at the
            solution: a soft count of the scan's points that lie on the reference's surfaces
            (how the multi-start search compares refined candidates).
    """

    rotation: FloatArray
    translation: FloatArray
    information: FloatArray
    converged: bool
    iterations: int
    rms_residual: float
    correspondences: int
    conditioning: Conditioning | None = None
    degenerate_direction: FloatArray | None = None
    ok: bool = True
    guarded: bool = False
    support: float = 0.0

    @property
    def increment(self) -> FloatArray:
        """The increment as ``(dx, dy, dtheta)`` [m, m, rad]."""
        theta = math.atan2(self.rotation[1, 0], self.rotation[0, 0])
        return np.array([self.translation[0], self.translation[1], theta])

    @property
    def covariance(self) -> FloatArray:
        """Covariance of ``(dx, dy, dtheta)``: the pseudo-inverse of :attr:`information`, ``(3, 3)``.

        Along a degenerate direction the information is near zero and this is unbounded; use
        :attr:`information` (or drop :attr:`degenerate_direction`) in a filter.
        """
        return np.asarray(np.linalg.pinv(self.information), dtype=np.float64)


@dataclass
class Reference:
    """A reference cloud: points, their normals and line spread, and the search structures over them.

    Attributes:
        points: Points, shape ``(m, 2)`` [m].
        normals: Unit normals, shape ``(m, 2)``.
        spread: Line spread of each point's neighbourhood (see :func:`scan_normals`), shape ``(m,)``.
        offset: ``n_i . q_i`` of each point, shape ``(m,)`` [m] (computed).
        line_data: ``(n_x, n_y, -n . q)`` of each point, shape ``(m, 3)`` (computed).

    The nearest-neighbour structures are built on first use and kept: :attr:`grid` (the uniform
    grid of :mod:`baselines.odometry.kernels`, which the point-to-line registration and the
    heading search query) and :attr:`tree` (a ``scipy.spatial.cKDTree``, for the point-to-point
    error and the nearest-neighbour normals).
    """

    points: FloatArray
    normals: FloatArray
    spread: FloatArray
    offset: FloatArray = field(init=False, repr=False)
    line_data: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.points = np.ascontiguousarray(self.points, dtype=np.float64)
        # n_i . q_i of every point: the point-to-line residual is n . x - offset.
        self.offset = np.einsum("ij,ij->i", self.normals, self.points)
        # (n_x, n_y, -n . q) of each point, gathered per pair by the point-to-line solver.
        self.line_data = np.column_stack([self.normals, -self.offset])
        self.spread = np.ascontiguousarray(self.spread, dtype=np.float64)

    @cached_property
    def tree(self) -> cKDTree:
        """The k-d tree over :attr:`points` (built on first use)."""
        return cKDTree(self.points)

    @cached_property
    def grid(
        self,
    ) -> tuple[
        FloatArray, NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], FloatArray, NDArray[np.int64]
    ]:
        """The uniform grid over :attr:`points` (:func:`baselines.odometry.kernels.build_grid`)."""
        return kernels.build_grid(self.points)

    def query(self, points: ArrayLike, bound: float) -> tuple[FloatArray, NDArray[np.int64]]:
        """Nearest reference point of each of ``points (n, 2)`` within ``bound`` [m], on the grid.

        Returns:
            ``(distance (n,) [m], index (n,))`` as ``cKDTree.query(points, distance_upper_bound=bound)``
            gives them: ``inf`` and ``m`` where no point is within the bound.
        """
        q = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        dist, idx, tied = kernels.query(*self.grid, q, float(bound))
        if tied.any():  # equally near points: the one the tree takes
            idx[tied] = self.tree.query(q[tied], distance_upper_bound=float(bound))[1]
        return dist, idx


def _check_bound(bound: tuple[float, float], name: str) -> None:
    if len(bound) != 2 or not all(b > 0 for b in bound):
        raise ValueError(f"{name} must be (translation [m], rotation [rad]), both > 0, got {bound}")


def _as_points(points: ArrayLike) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must have shape (n, 2) [m], got {p.shape}")
    finite = np.isfinite(p)
    if finite.all():  # the common case, without the slow row-wise reduction and boolean gather
        return p.copy()
    return p[np.all(finite, axis=1)]


def as_points(points: ArrayLike) -> FloatArray:
    """A scan's points as a new ``(k, 2)`` float array [m], rows with a non-finite value dropped.

    Raises:
        ValueError: If ``points`` is not of shape ``(n, 2)``.
    """
    return _as_points(points)


def _subsample(points: FloatArray, max_points: int) -> FloatArray:
    if len(points) <= max_points:
        return points
    stride = math.ceil(len(points) / max_points)
    return points[::stride]


def make_reference(points: ArrayLike, config: IcpConfig | None = None) -> Reference:
    """The :class:`Reference` of one scan (points in beam order), tree and normals built once.

    Args:
        points: The scan's valid returns in beam order, shape ``(m, 2)`` [m].
        config: Settings (for :attr:`IcpConfig.normal_neighbours`).
    """
    cfg = IcpConfig() if config is None else config
    p = _as_points(points)
    if cfg.normals == "nearest":
        tree = cKDTree(p)
        normals, spread = estimate_normals(p, tree, cfg.normal_neighbours)
        reference = Reference(p, normals, spread)
        reference.tree = tree
        return reference
    normals, spread = scan_normals(p, cfg.normal_neighbours, cfg.normal_max_gap)
    return Reference(p, normals, spread)


def merge_references(parts: list[tuple[FloatArray, FloatArray, FloatArray]]) -> Reference:
    """One :class:`Reference` from several ``(points, normals, spread)`` already in a common frame."""
    p = np.concatenate([a for a, _, _ in parts])
    return Reference(p, np.concatenate([b for _, b, _ in parts]), np.concatenate([c for _, _, c in parts]))


def align(
    reference: Reference,
    points: ArrayLike,
    initial_guess: ArrayLike = (0.0, 0.0, 0.0),
    config: IcpConfig | None = None,
) -> IcpResult:
    """Register ``points`` against a reference: the pose of the new scan in the reference's frame.

    Each iteration (Fig. 6.31) finds the nearest reference point of every moved point (6.32),
    rejects pairs beyond :attr:`IcpConfig.max_correspondence_distance` and the farthest
    ``1 - trim_fraction``, weights the rest (Cauchy), and solves either (6.33) in closed form
    (:func:`svd_alignment`) or the point-to-line Gauss-Newton step on the constrained subspace.

    Point-to-line, one Gauss-Newton step per look-up: the residuals are linear in
    ``v = (cos theta, sin theta, tx, ty, 1)``, so with ``A`` the ``(n, 5)`` matrix of the pairs,
    ``r = A v``, and the Hessian and gradient are ``Q^T M Q`` and ``Q^T M v`` of the ``5 x 5``
    moment matrix ``M = A^T W A``; the 3 x 3 system is solved in closed form unless it is
    degenerate. The iterations run in one compiled call (:func:`kernels.line_icp`), the
    neighbours found on the reference's grid (the k-d tree's choice where two are exactly as near).

    Args:
        reference: The reference cloud (:func:`make_reference`).
        points: The new scan in its own frame, shape ``(n, 2)`` [m].
        initial_guess: Starting increment ``(dx, dy, dtheta)`` [m, m, rad].
        config: Settings (default :class:`IcpConfig`).

    Returns:
        The :class:`IcpResult`.
    """
    cfg = IcpConfig() if config is None else config
    src = _subsample(_as_points(points), cfg.max_points)
    x0 = np.asarray(initial_guess, dtype=np.float64).reshape(3)
    radius = float(np.sqrt(np.mean(src[:, 0] ** 2 + src[:, 1] ** 2))) if len(src) else 1.0
    inv_scale = 1.0 / cfg.robust_scale if cfg.robust_scale > 0 else 0.0
    if cfg.error == "point_to_line":
        return _align_line(reference, src, x0, cfg, radius, inv_scale)
    theta = float(x0[2])
    tx, ty = float(x0[0]), float(x0[1])
    ref_p = reference.points
    converged = False
    it = 0
    sel = np.zeros(0, dtype=np.intp)
    idx = np.zeros(0, dtype=np.intp)
    w = np.zeros(0)
    rms = math.inf
    tree, gate = reference.tree, cfg.max_correspondence_distance
    rt = np.empty((2, 2))
    c = s_ = 0.0
    for it in range(1, cfg.max_iterations + 1):
        c, s_ = math.cos(theta), math.sin(theta)
        rt[0, 0], rt[0, 1], rt[1, 0], rt[1, 1] = c, s_, -s_, c
        moved = src @ rt
        moved[:, 0] += tx
        moved[:, 1] += ty
        # Correspondences (6.32) by the k-d tree, rejected beyond the distance, then trimmed.
        dist, j = tree.query(moved, distance_upper_bound=gate)
        new_sel = np.flatnonzero(dist < math.inf)
        if cfg.trim_fraction < 1 and len(new_sel) > cfg.min_correspondences:
            kth = int(cfg.trim_fraction * (len(new_sel) - 1))
            new_sel = new_sel[dist[new_sel] <= np.partition(dist[new_sel], kth)[kth]]
        if len(new_sel) < cfg.min_correspondences:
            return _failed(x0, it, len(new_sel))
        sel, idx = new_sel, j[new_sel]
        # Point-to-point: the closed form (6.33)-(6.51) on the pairs, composed onto the estimate.
        t = np.array([tx, ty])
        err = dist[sel]
        w = _cauchy(err, cfg.robust_scale)
        dr, dt = svd_alignment(moved[sel], ref_p[idx], w)
        theta += math.atan2(dr[1, 0], dr[0, 0])
        tx, ty = dr @ t + dt
        step_t, step_r = math.hypot(dt[0], dt[1]), abs(math.atan2(dr[1, 0], dr[0, 0]))
        rms = math.sqrt(float(w @ err**2) / float(w.sum()))
        if step_t < cfg.tolerance and step_r < cfg.tolerance:
            converged = True
            break
    # Conditioning and information at the solution, from the point-to-line Hessian.
    c, s_ = math.cos(theta), math.sin(theta)
    r = np.array([[c, -s_], [s_, c]])
    t = np.array([tx, ty])
    a_mat = _line_terms(reference, src[sel], idx)
    res, w_line, _ = _line_moments(a_mat, (c, s_, tx, ty), inv_scale)
    h = line_hessian(src[sel] @ r.T, a_mat[:, 2:4], w)
    cond = conditioning(h, radius)
    degenerate = cond.directions[:, 0] if cond.ratio < cfg.degeneracy_ratio else None
    # Weights normalised to a mean of 1, sigma^2 the weighted mean squared line residual.
    wmean = max(float(w.mean()), 1e-12)
    sigma2 = max(float(w @ res**2) / float(w.sum()), 1e-8)
    return IcpResult(
        rotation=r,
        translation=t,
        information=h / (wmean * sigma2),
        converged=converged,
        iterations=it,
        rms_residual=rms,
        correspondences=len(sel),
        conditioning=cond,
        degenerate_direction=degenerate,
        support=float(w_line.sum()),
    )


def _align_line(
    reference: Reference, src: FloatArray, x0: FloatArray, cfg: IcpConfig, radius: float, inv_scale: float
) -> IcpResult:
    """The point-to-line registration of :func:`align`, its iterations compiled (:func:`kernels.line_icp`)."""
    src = np.ascontiguousarray(src)
    theta, tx, ty = float(x0[2]), float(x0[0]), float(x0[1])
    first = 1
    forced = np.full(len(src), -2, dtype=np.int64)  # no neighbour given: search every one
    while True:
        status, it, theta, tx, ty, count, m, sw, swr, _, _, moved, tied = kernels.line_icp(
            src,
            reference.points,
            reference.line_data,
            reference.spread,
            *reference.grid,
            theta,
            tx,
            ty,
            first,
            forced,
            cfg.max_iterations,
            cfg.tolerance,
            cfg.max_correspondence_distance,
            cfg.max_line_spread,
            cfg.trim_fraction,
            cfg.min_correspondences,
            inv_scale,
            1.0 / max(radius, 1e-9),
            cfg.degeneracy_ratio,
        )
        if status != kernels.TIED:
            break
        # Two reference points at exactly the same distance from a moved point (quantised ranges
        # do this): take the one the k-d tree takes, and rerun the iteration with it.
        first = it
        forced = np.full(len(src), -2, dtype=np.int64)
        ties = np.flatnonzero(tied)
        _, j = reference.tree.query(moved[ties], distance_upper_bound=cfg.max_correspondence_distance)
        forced[ties] = np.where(j < len(reference.points), j, -1)
    if status == kernels.TOO_FEW_PAIRS:
        return _failed(x0, it, count)
    c, s_ = math.cos(theta), math.sin(theta)
    h, eigenvalues, directions, ratio = kernels.conditioning(m, c, s_, 1.0 / max(radius, 1e-9))
    cond = Conditioning(eigenvalues, directions, max(float(ratio), 0.0), float(radius))
    # Weights normalised to a mean of 1, sigma^2 the weighted mean squared line residual.
    wmean = max(sw / count, 1e-12)
    sigma2 = max(swr / sw, 1e-8)
    return IcpResult(
        rotation=np.array([[c, -s_], [s_, c]]),
        translation=np.array([tx, ty]),
        information=h / (wmean * sigma2),
        converged=status == kernels.CONVERGED,
        iterations=it,
        rms_residual=math.sqrt(swr / sw),
        correspondences=count,
        conditioning=cond,
        degenerate_direction=cond.directions[:, 0] if cond.ratio < cfg.degeneracy_ratio else None,
        support=sw,
    )


def _line_terms(reference: Reference, src: FloatArray, idx: NDArray[np.intp]) -> FloatArray:
    """``A (n, 5)``: ``(n . p, n x p, n_x, n_y, -n . q)`` of each pair, ``r = A (cos, sin, tx, ty, 1)``."""
    a = np.empty((len(idx), 5))
    a[:, 2:] = reference.line_data[idx]
    nx, ny = a[:, 2], a[:, 3]
    px, py = src[:, 0], src[:, 1]
    a[:, 0] = nx * px + ny * py
    a[:, 1] = ny * px - nx * py
    return a


def _line_moments(
    a: FloatArray, pose: tuple[float, float, float, float], inv_scale: float
) -> tuple[FloatArray, FloatArray, list[list[float]]]:
    """Residuals ``r = A v``, Cauchy weights and the moment matrix ``A^T W A`` (as nested lists)."""
    v = np.array([pose[0], pose[1], pose[2], pose[3], 1.0])
    res = a @ v
    u = res * inv_scale
    u *= u
    u += 1.0
    w = 1.0 / u
    m = (a.T * w) @ a
    return res, w, m.tolist()


def _cauchy(residual: FloatArray, scale: float) -> FloatArray:
    if scale <= 0:
        return np.ones_like(residual)
    return 1.0 / (1.0 + (residual / scale) ** 2)


def _failed(guess: FloatArray, iterations: int, pairs: int) -> IcpResult:
    return IcpResult(
        rotation=rotation_2d(float(guess[2])),
        translation=guess[:2].copy(),
        information=np.zeros((3, 3)),
        converged=False,
        iterations=iterations,
        rms_residual=math.inf,
        correspondences=pairs,
        ok=False,
    )


# --------------------------------------------------------------------------------------------------
# The odometry run


class Icp:
    """ICP laser odometry over a sequence of scans, one :meth:`register_frame` call per scan.

    The state is the pose of the last scan in the frame of the first, the last increment (for the
    constant-velocity guess) and the reference cloud (the last scan, or the last
    :attr:`IcpConfig.local_map_scans` key scans, in the last scan's frame).

    Args:
        config: Settings (default :class:`IcpConfig`).

    Example:
        >>> import numpy as np
        >>> angles = np.linspace(-np.pi, np.pi, 360, endpoint=False)
        >>> scan = np.column_stack([np.cos(angles), 2 * np.sin(angles)])  # an ellipse [m]
        >>> icp = Icp()
        >>> _ = icp.register_frame(scan)
        >>> moved = (scan - [0.05, 0.0]) @ rotation_2d(-0.02).T  # the sensor moved 5 cm, turned
        >>> np.round(icp.register_frame(moved).increment, 3) + 0.0
        array([0.05, 0.  , 0.02])
    """

    def __init__(self, config: IcpConfig | None = None) -> None:
        self.config = IcpConfig() if config is None else config
        self.reset()

    def reset(self) -> None:
        """Forget all scans: the next one starts a new run at the origin."""
        self.pose = np.zeros(3)
        self.last_increment = np.zeros(3)
        self._reference: Reference | None = None
        self._reference_pose = np.zeros(3)
        # Key scans of the reference: pose in the run's frame, and their points, normals and
        # spread in their own frame.
        self._keys: list[tuple[FloatArray, Reference]] = []

    def register_frame(
        self,
        points: ArrayLike,
        initial_guess: ArrayLike | None = None,
        yaw_increment: float | None = None,
        motion_bound: tuple[float, float] | None = None,
    ) -> IcpResult:
        """Register a new scan and advance the pose.

        Args:
            points: The scan's valid returns in the sensor frame, shape ``(n, 2)`` [m].
            initial_guess: Predicted increment ``(dx, dy, dtheta)`` since the last scan [m, m, rad]
                (e.g. from wheel odometry); default: the last increment (constant velocity).
            yaw_increment: Heading change since the last scan from the IMU [rad]; replaces the
                guess's ``dtheta``.
            motion_bound: The largest plausible increment for this scan, ``(translation [m],
                rotation [rad])``; default :attr:`IcpConfig.motion_bound`.

        Returns:
            The registration, expressed as the increment from the last scan (its information and
            degenerate direction rotated into the last scan's frame); for the first scan, the
            identity with ``converged=True`` and zero iterations.
        """
        cfg = self.config
        pts = _as_points(points)
        if self._reference is None:
            self._add_key(self.pose, pts)
            return IcpResult(np.eye(2), np.zeros(2), np.zeros((3, 3)), True, 0, 0.0, 0)
        guess = self.last_increment.copy() if initial_guess is None else np.asarray(initial_guess, float)
        if guess.shape != (3,):
            raise ValueError(f"initial_guess must be (dx, dy, dtheta), got shape {guess.shape}")
        if yaw_increment is not None:
            guess = np.array([guess[0], guess[1], float(yaw_increment)])
        bound = cfg.motion_bound if motion_bound is None else motion_bound
        _check_bound(bound, "motion_bound")

        def plausible(in_ref: FloatArray) -> bool:
            inc = relative(self.pose, compose(self._reference_pose, in_ref))
            return math.hypot(inc[0], inc[1]) <= bound[0] and abs(float(inc[2])) <= bound[1]

        # Register against the reference, which lives in the frame of the last key scan.
        in_reference = relative(self._reference_pose, compose(self.pose, guess))
        ranked: list[FloatArray] = []
        candidates: list[tuple[FloatArray, int, float]] = []
        rejected = False
        search = cfg
        radius = 1.0
        if cfg.heading_search:
            radius = float(np.sqrt(np.mean(np.sum(pts**2, axis=1)))) if len(pts) else 1.0
            search, from_still = _search_config(cfg, initial_guess is None)
            still = relative(self._reference_pose, self.pose) if from_still else None
            candidates = _start_candidates(self._reference, pts, in_reference, search, still)
            ranked = _rank_candidates(candidates, in_reference, plausible, cfg.candidate_margin, radius)
            # The bound changed the choice where, unbounded, the start refined would lie beyond it.
            free = _rank_candidates(candidates, in_reference, lambda _: True, cfg.candidate_margin, radius)
            rejected = bool(free) and not plausible(free[0])
        start = ranked[0] if ranked else in_reference
        found = align(self._reference, pts, start, cfg)
        if search.refine_candidates > 1 and len(ranked) > 1:
            # Besides the start nearest the prediction, the plausible starts of the most support.
            fitted = sorted((cf for cf in candidates if plausible(cf[0])), key=lambda cf: -cf[2])
            others: list[FloatArray] = []
            for c, _, _ in fitted:
                if len(others) == search.refine_candidates - 1:
                    break
                if all(_distinct(c, o) for o in [start, *others]):
                    others.append(c)
            found = _best_refined(
                [found] + [align(self._reference, pts, c, cfg) for c in others],
                in_reference,
                plausible,
                cfg.support_margin,
                radius,
            )
        if initial_guess is not None and found.ok and not all(g == math.inf for g in cfg.guess_gate):
            # (An infinite gate rejects nothing, NaN offsets included: it is skipped.)
            off = relative(in_reference, found.increment)
            if math.hypot(off[0], off[1]) > cfg.guess_gate[0] or abs(off[2]) > cfg.guess_gate[1]:
                found = _failed(in_reference, found.iterations, found.correspondences)
        if found.ok and not plausible(found.increment):
            # A false minimum beyond the bound: refine the next plausible candidates (at most
            # three), else keep the prediction.
            for other in ranked[1:4]:
                trial = align(self._reference, pts, other, cfg)
                if trial.ok and plausible(trial.increment):
                    found = replace(trial, guarded=True)
                    break
            else:
                found = replace(_failed(in_reference, found.iterations, found.correspondences), guarded=True)
        elif rejected:
            found = replace(found, guarded=True)
        new_pose = compose(self._reference_pose, found.increment)
        increment = relative(self.pose, new_pose)
        result = _reexpress(found, increment, self._reference_pose[2] - self.pose[2])
        self.last_increment = increment
        self.pose = new_pose
        moved = relative(self._reference_pose, self.pose)
        if math.hypot(moved[0], moved[1]) >= cfg.keyframe_distance or abs(moved[2]) >= cfg.keyframe_angle:
            self._add_key(self.pose, pts)
        return result

    def _add_key(self, pose: FloatArray, points: FloatArray) -> None:
        """Make ``points`` (taken at ``pose``) a key scan and rebuild the reference in its frame."""
        key = self._key_reference(points)
        self._keys.append((pose.copy(), key))
        del self._keys[: -self.config.local_map_scans]
        if len(self._keys) == 1:
            self._reference = key
        else:
            parts = []
            for key_pose, ref in self._keys:
                rel = relative(pose, key_pose)
                rot = rotation_2d(rel[2])
                parts.append((ref.points @ rot.T + rel[:2], ref.normals @ rot.T, ref.spread))
            self._reference = merge_references(parts)
        self._reference_pose = pose.copy()

    def _key_reference(self, points: FloatArray) -> Reference:
        """The :class:`Reference` of one key scan in its own frame (:func:`make_reference`).

        The hook of :meth:`_add_key`: a subclass that fits a key's normals otherwise overrides
        this alone (:class:`baselines.odometry.laser_run.SparseNormalsIcp`).

        Args:
            points: The key scan's valid returns in beam order, shape ``(m, 2)`` [m].
        """
        return make_reference(points, self.config)


def _search_config(cfg: IcpConfig, predicted: bool) -> tuple[IcpConfig, bool]:
    """The heading search's settings for one scan, and whether to start from no motion too.

    The starts from no motion, the shifted starts (:attr:`IcpConfig.translation_search`) and the
    refinement of several candidates (:attr:`IcpConfig.refine_candidates`) are for the
    constant-velocity guess (``predicted``), which after a turn on the spot keeps turning and
    has no translation. With an explicit guess (odometry) the search is the heading offsets
    alone and the start nearest the guess among those of the best fit is refined.
    """
    if not predicted:
        return replace(cfg, translation_search=(), refine_candidates=1), False
    return cfg, True


def _start_candidates(
    reference: Reference,
    points: FloatArray,
    guess: FloatArray,
    cfg: IcpConfig,
    still: FloatArray | None = None,
) -> list[tuple[FloatArray, int, float]]:
    """The multi-start search's starts, each after a few coarse iterations, with its fit.

    The starts are the guess, the guess without translation and their heading offsets
    (:attr:`IcpConfig.heading_search`); where the guess turns (its heading differs from
    ``still``'s by more than 0.1 rad), also ``still`` (no motion since the last scan) and its
    heading offsets, since after a turn on the spot the constant-velocity guess keeps turning;
    then the best of those (most support) shifted by each of
    :attr:`IcpConfig.translation_search` (in its frame, at its heading: the heading search finds
    the turn, the shifts the distance). Each runs 8 iterations with a three times wider
    correspondence gate (a wider basin). The fit is the number of points within a tenth of the
    normal gate, the support :attr:`IcpResult.support` after those iterations. The guess
    itself comes first, with the fit it has as it is (and no support).

    Returns:
        ``(pose in the reference's frame (3,), fit, support)`` of each start that found enough pairs.
    """
    coarse = replace(
        cfg,
        max_iterations=8,
        heading_search=(),
        translation_search=(),
        max_correspondence_distance=3.0 * cfg.max_correspondence_distance,
        trim_fraction=min(cfg.trim_fraction, 0.8),
    )
    near = 0.1 * cfg.max_correspondence_distance
    src = np.ascontiguousarray(_subsample(points, cfg.max_points))
    grid = reference.grid

    def fit(rotation: FloatArray, translation: FloatArray) -> int:
        # The moved points within ``near`` of a reference point (the grid's exact nearest neighbour).
        c, s = float(rotation[0, 0]), float(rotation[1, 0])
        tx, ty = float(translation[0]), float(translation[1])
        return int(kernels.count_near(*grid, src, c, s, tx, ty, near))

    out: list[tuple[FloatArray, int, float]] = [(guess, fit(rotation_2d(float(guess[2])), guess[:2]), 0.0)]

    def trial_from(start: ArrayLike) -> None:
        trial = align(reference, points, start, coarse)
        if trial.ok:
            out.append((trial.increment, fit(trial.rotation, trial.translation), trial.support))

    bases = [guess]
    if still is not None and abs(wrap_angle(float(guess[2]) - float(still[2]))) > 0.1:
        bases.append(np.asarray(still, dtype=np.float64))
    for base in bases:
        starts = [base[:2], np.zeros(2)] if np.any(base[:2] != 0) else [base[:2]]
        for offset in (0.0, *cfg.heading_search):
            for shift in starts:
                trial_from(np.array([shift[0], shift[1], base[2] + offset]))
    if cfg.translation_search:
        # Shifts around the best start so far: its heading is found, its position may be the
        # zero-motion look-alike of a corridor.
        around = max(out, key=lambda cf: cf[2])[0]
        for dx, dy in cfg.translation_search:
            trial_from(compose(around, (dx, dy, 0.0)))
    return out


def _rank_candidates(
    candidates: list[tuple[FloatArray, int, float]],
    prediction: FloatArray,
    plausible: Callable[[FloatArray], bool],
    margin: float,
    radius: float,
) -> list[FloatArray]:
    """The plausible candidates in the order to try them: the nearly best, nearest the prediction first.

    A candidate is nearly best when its fit is at least ``(1 - margin)`` times the best plausible
    fit, less 2 points; those come first, ordered by their distance from ``prediction``
    (translation plus the rotation as an arc of ``radius`` [m]); the other plausible ones follow
    by fit. Implausible candidates are left out.
    """
    kept = [(c, f) for c, f, _ in candidates if plausible(c)]
    if not kept:
        return []
    best = max(f for _, f in kept)

    def distance(c: FloatArray) -> float:
        d = relative(prediction, c)
        return math.hypot(d[0], d[1]) + radius * abs(float(d[2]))

    good = [(c, f) for c, f in kept if f >= (1.0 - margin) * best - 2]
    rest = [(c, f) for c, f in kept if f < (1.0 - margin) * best - 2]
    good.sort(key=lambda cf: distance(cf[0]))
    rest.sort(key=lambda cf: -cf[1])
    return [c for c, _ in good + rest]


def _distinct(a: FloatArray, b: FloatArray) -> bool:
    """Whether two starts differ by more than 2 cm or 0.01 rad (refining both would be repeated work)."""
    d = relative(a, b)
    return math.hypot(d[0], d[1]) > 0.02 or abs(float(d[2])) > 0.01


def _best_refined(
    trials: list[IcpResult],
    prediction: FloatArray,
    plausible: Callable[[FloatArray], bool],
    margin: float,
    radius: float,
) -> IcpResult:
    """Of refined registrations (the first the default), the plausible one of the most support.

    Those within ``margin`` of the most support count as equally good; of those, the nearest the
    prediction (translation plus the rotation as an arc of ``radius`` [m]) wins. Where none is
    ``ok`` and plausible, the first is returned as it is.
    """
    kept = [t for t in trials if t.ok and plausible(t.increment)]
    if not kept:
        return trials[0]
    best = max(t.support for t in kept)

    def distance(t: IcpResult) -> float:
        d = relative(prediction, t.increment)
        return math.hypot(d[0], d[1]) + radius * abs(float(d[2]))

    return min((t for t in kept if t.support >= (1.0 - margin) * best), key=distance)


def _reexpress(found: IcpResult, increment: FloatArray, dtheta: float) -> IcpResult:
    """``found`` (a pose in the reference's frame) as the increment from the last scan.

    The two differ by a fixed rotation ``dtheta`` of the translation axes and a shift, so the
    information rotates as ``A H A^T`` with ``A = diag(R(dtheta), 1)``.
    """
    a = np.eye(3)
    a[:2, :2] = rotation_2d(dtheta)
    direction = None if found.degenerate_direction is None else a @ found.degenerate_direction
    cond = found.conditioning
    if cond is not None:
        cond = Conditioning(cond.eigenvalues, a @ cond.directions, cond.ratio, cond.radius)
    return IcpResult(
        rotation=rotation_2d(float(increment[2])),
        translation=increment[:2].copy(),
        information=a @ found.information @ a.T,
        converged=found.converged,
        iterations=found.iterations,
        rms_residual=found.rms_residual,
        correspondences=found.correspondences,
        conditioning=cond,
        degenerate_direction=direction,
        ok=found.ok,
        guarded=found.guarded,
        support=found.support,
    )
