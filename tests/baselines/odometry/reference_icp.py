"""The ICP of :mod:`baselines.odometry.icp` as it was before its iterations were compiled (commit f9e2387).

:func:`baselines.odometry.icp.align` now runs the point-to-line iterations in one compiled call
(:mod:`baselines.odometry.kernels`: the nearest neighbours on a uniform grid instead of
``scipy.spatial.cKDTree``, the moments and the Gauss-Newton step as loops), and the heading search
counts its fits on the same grid. This module is the earlier implementation of what changed,
copied unchanged: the registration (``align``, its Gauss-Newton step and eigenvalue test), the
reference cloud, ``compose`` and ``relative``, the run's ``register_frame`` and the heading
search's start candidates. What is still the f9e2387 text, and binds to nothing that changed, is
imported from the package: the configuration, result and conditioning classes, the normals,
``svd_alignment``, ``line_hessian``, the pair terms and moments, ``_failed``, ``_reexpress`` and a
few more, and ``Icp.__init__`` and ``Icp.reset``, which the reference :class:`Icp` inherits. What
is still the f9e2387 text but calls ``relative`` or the reference cloud (the ranking of the
heading search's candidates) is the package's code run on this module's globals
(:func:`tests.baselines.frozen.rebound`). ``Icp._add_key`` is copied: the package's now builds
each key's cloud through a hook (``Icp._key_reference``), so its text is no longer f9e2387's.
:data:`UNCHANGED` holds a hash of the f9e2387 source of each object imported, inherited or
rebound; ``tests/baselines/test_frozen_references.py`` fails
when the package's text moves away from it (then copy the f9e2387 text here instead).
``tests/baselines/odometry/test_fast_icp.py`` checks that both register the same scans to the same
poses, and that the wall follower flies the same trajectory on either. Do not optimise this file:
it is the yardstick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from baselines.geometry import wrap_angle
from baselines.odometry import icp
from baselines.odometry.icp import (  # unchanged since f9e2387
    IcpConfig,
    IcpResult,
    _cauchy,
    _check_bound,
    _failed,
    _line_moments,
    _line_terms,
    _reexpress,
    _search_config,
    _subsample,
    conditioning,
    estimate_normals,
    line_hessian,
    rotation_2d,
    scan_normals,
    svd_alignment,
)
from tests.baselines.frozen import rebound

#: The commit this module keeps.
UNCHANGED_SINCE = "f9e2387"
#: ``module:qualified name`` of each package object this module imports, inherits or rebinds, or
#: that those call -> the first 16 hex digits of the SHA-256 of its source text at :data:`UNCHANGED_SINCE`
#: (``textwrap.dedent(inspect.getsource(obj))``, UTF-8; ``repr`` for a constant); the module
#: globals these bind to are the ones recorded here.
UNCHANGED: dict[str, str] = {
    "baselines.odometry.icp:rotation_2d": "d157646103d34010",
    "baselines.odometry.icp:svd_alignment": "6f6a61bc8cae8aeb",
    "baselines.odometry.icp:estimate_normals": "8f37eb4f8a105553",
    "baselines.odometry.icp:scan_normals": "fc5640452e83d72f",
    "baselines.odometry.icp:_windows": "2232872e2d656ff5",
    "baselines.odometry.icp:line_hessian": "8f46e611e45c4119",
    "baselines.odometry.icp:Conditioning": "ab26852d8bd5183b",
    "baselines.odometry.icp:conditioning": "826785491d5ee237",
    "baselines.odometry.icp:IcpConfig": "3559f0f69687fe5c",
    "baselines.odometry.icp:IcpResult": "3f836e4e65f24e3d",
    "baselines.odometry.icp:_check_bound": "d93fcf033cf16ba5",
    "baselines.odometry.icp:_subsample": "9677a15d39dfbff4",
    "baselines.odometry.icp:_line_terms": "154792590324b298",
    "baselines.odometry.icp:_line_moments": "b0ad78adef0b14f6",
    "baselines.odometry.icp:_cauchy": "8746eeb82d8814d8",
    "baselines.odometry.icp:_failed": "be55cea1d1fa0416",
    "baselines.odometry.icp:_search_config": "cc4e71710a105554",
    "baselines.odometry.icp:_reexpress": "edf649125e242c26",
    "baselines.odometry.icp:Icp.__init__": "1b01db9c35809f4f",
    "baselines.odometry.icp:Icp.reset": "4f2bc13351276a50",
    "baselines.odometry.icp:_rank_candidates": "9dda2509b53a5d28",
    "baselines.odometry.icp:_distinct": "2df2a54955d09278",
    "baselines.odometry.icp:_best_refined": "5c073919739c23e9",
    "baselines.odometry.icp:TRANSLATION_SEARCH": "f565a96cfa692c66",
    "baselines.geometry:wrap_angle": "53bd8f91c06348ac",
}

#: ``module:qualified name`` of each package method the reference :class:`Icp` inherits although
#: it is not f9e2387's text -> why that leaves the reference the f9e2387 behaviour.
CURRENT: dict[str, str] = {
    "baselines.odometry.icp:Icp._key_reference": (
        "the package's _add_key hook (added after f9e2387); the reference's own _add_key, the "
        "f9e2387 text, does not call it"
    ),
}

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------------------------------
# SE(2) helpers


def compose(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Pose ``a`` followed by ``b`` (``b`` expressed in ``a``'s frame), each ``(x, y, theta)`` [m, rad]."""
    ax, ay, at = np.asarray(a, dtype=np.float64)
    bx, by, bt = np.asarray(b, dtype=np.float64)
    c, s = math.cos(at), math.sin(at)
    return np.array([ax + c * bx - s * by, ay + s * bx + c * by, wrap_angle(at + bt)])


def relative(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Pose of ``b`` in the frame of ``a`` (the increment ``a^-1 b``), each ``(x, y, theta)`` [m, rad]."""
    ax, ay, at = np.asarray(a, dtype=np.float64)
    bx, by, bt = np.asarray(b, dtype=np.float64)
    c, s = math.cos(at), math.sin(at)
    dx, dy = bx - ax, by - ay
    return np.array([c * dx + s * dy, -s * dx + c * dy, wrap_angle(bt - at)])


# --------------------------------------------------------------------------------------------------
# The reference cloud and the registration


@dataclass
class Reference:
    """A reference cloud: points, their normals and line spread, and the k-d tree built once over them.

    Attributes:
        points: Points, shape ``(m, 2)`` [m].
        normals: Unit normals, shape ``(m, 2)``.
        spread: Line spread of each point's neighbourhood (see :func:`scan_normals`), shape ``(m,)``.
        tree: The k-d tree over :attr:`points`.
        offset: ``n_i . q_i`` of each point, shape ``(m,)`` [m] (computed).
        line_data: ``(n_x, n_y, -n . q)`` of each point, shape ``(m, 3)`` (computed).
    """

    points: FloatArray
    normals: FloatArray
    spread: FloatArray
    tree: cKDTree = field(repr=False)
    offset: FloatArray = field(init=False, repr=False)
    line_data: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # n_i . q_i of every point: the point-to-line residual is n . x - offset.
        self.offset = np.einsum("ij,ij->i", self.normals, self.points)
        # (n_x, n_y, -n . q) of each point, gathered per pair by the point-to-line solver.
        self.line_data = np.column_stack([self.normals, -self.offset])


def _as_points(points: ArrayLike) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must have shape (n, 2) [m], got {p.shape}")
    return p[np.all(np.isfinite(p), axis=1)]


def make_reference(points: ArrayLike, config: IcpConfig | None = None) -> Reference:
    """The :class:`Reference` of one scan (points in beam order), tree and normals built once.

    Args:
        points: The scan's valid returns in beam order, shape ``(m, 2)`` [m].
        config: Settings (for :attr:`IcpConfig.normal_neighbours`).
    """
    cfg = IcpConfig() if config is None else config
    p = _as_points(points)
    tree = cKDTree(p)
    if cfg.normals == "nearest":
        normals, spread = estimate_normals(p, tree, cfg.normal_neighbours)
    else:
        normals, spread = scan_normals(p, cfg.normal_neighbours, cfg.normal_max_gap)
    return Reference(p, normals, spread, tree)


def merge_references(parts: list[tuple[FloatArray, FloatArray, FloatArray]]) -> Reference:
    """One :class:`Reference` from several ``(points, normals, spread)`` already in a common frame."""
    p = np.concatenate([a for a, _, _ in parts])
    return Reference(
        p, np.concatenate([b for _, b, _ in parts]), np.concatenate([c for _, _, c in parts]), cKDTree(p)
    )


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
    ``v = (cos theta, sin theta, tx, ty, 1)``, so with ``A`` the ``(n, 5)`` matrix of the pairs
    (rebuilt only when the pairs change), ``r = A v``, and the Hessian and gradient are
    ``Q^T M Q`` and ``Q^T M v`` of the ``5 x 5`` moment matrix ``M = A^T W A``; the 3 x 3 system is
    solved in closed form unless it is degenerate. No per-point arrays are built for the Jacobian.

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
    theta = float(x0[2])
    tx, ty = float(x0[0]), float(x0[1])
    ref_p = reference.points
    line = cfg.error == "point_to_line"
    converged = False
    it = 0
    sel = np.zeros(0, dtype=np.intp)
    idx = np.zeros(0, dtype=np.intp)
    w = np.zeros(0)
    rms = math.inf
    radius = float(np.sqrt(np.mean(src[:, 0] ** 2 + src[:, 1] ** 2))) if len(src) else 1.0
    inv_l = 1.0 / max(radius, 1e-9)
    inv_scale = 1.0 / cfg.robust_scale if cfg.robust_scale > 0 else 0.0
    tree, gate = reference.tree, cfg.max_correspondence_distance
    spread_gate = line and cfg.max_line_spread < 1.0
    rt = np.empty((2, 2))
    a_mat = np.zeros((0, 5))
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
        if spread_gate:
            new_sel = new_sel[reference.spread[j[new_sel]] <= cfg.max_line_spread]
        if cfg.trim_fraction < 1 and len(new_sel) > cfg.min_correspondences:
            kth = int(cfg.trim_fraction * (len(new_sel) - 1))
            new_sel = new_sel[dist[new_sel] <= np.partition(dist[new_sel], kth)[kth]]
        if len(new_sel) < cfg.min_correspondences:
            return _failed(x0, it, len(new_sel))
        new_idx = j[new_sel]
        if not line:
            sel, idx = new_sel, new_idx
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
            continue
        if len(new_sel) != len(sel) or not (bool((new_idx == idx).all()) and bool((new_sel == sel).all())):
            sel, idx = new_sel, new_idx
            a_mat = _line_terms(reference, src[sel], idx)
        # r_i = n_i . (R p_i + t - q_i) = A_i . (cos, sin, tx, ty, 1), Cauchy-weighted.
        res, w, m = _line_moments(a_mat, (c, s_, tx, ty), inv_scale)
        dx, dy, dth = _line_step(m, c, s_, tx, ty, inv_l, cfg.degeneracy_ratio)
        tx += dx
        ty += dy
        theta += dth
        if math.hypot(dx, dy) < cfg.tolerance and abs(dth) < cfg.tolerance:
            converged = True
            break
    # Conditioning and information at the solution, from the point-to-line Hessian either way.
    c, s_ = math.cos(theta), math.sin(theta)
    r = np.array([[c, -s_], [s_, c]])
    t = np.array([tx, ty])
    if not line:
        a_mat = _line_terms(reference, src[sel], idx)
    res, w_line, m = _line_moments(a_mat, (c, s_, tx, ty), inv_scale)
    if line:
        w = w_line
        wm = w * res
        rms = math.sqrt(float(wm @ res) / float(w.sum()))
    h = _line_hessian_from_moments(m, c, s_) if line else line_hessian(src[sel] @ r.T, a_mat[:, 2:4], w)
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


def _line_hessian_from_moments(m: list[list[float]], c: float, s: float) -> FloatArray:
    """``J^T W J`` of ``(dx, dy, dtheta)``: ``J = A Q``, ``Q`` the columns ``e_2, e_3, (-s, c, 0, 0, 0)``.

    Args:
        m: The moment matrix ``A^T W A``, ``5 x 5`` nested lists.
        c: ``cos theta`` of the estimate.
        s: ``sin theta``.
    """
    h00, h01, h11, h02, h12, h22 = _hessian_entries(m, c, s)
    return np.array([[h00, h01, h02], [h01, h11, h12], [h02, h12, h22]])


def _hessian_entries(
    m: list[list[float]], c: float, s: float
) -> tuple[float, float, float, float, float, float]:
    """The six entries ``(h00, h01, h11, h02, h12, h22)`` of :func:`_line_hessian_from_moments`."""
    m0, m1 = m[0], m[1]
    h22 = s * s * m0[0] - 2.0 * s * c * m0[1] + c * c * m1[1]
    return m[2][2], m[2][3], m[3][3], -s * m0[2] + c * m1[2], -s * m0[3] + c * m1[3], h22


def _line_step(
    m: list[list[float]], c: float, s: float, tx: float, ty: float, inv_l: float, ratio: float
) -> tuple[float, float, float]:
    """The Gauss-Newton step ``-H^-1 g`` on the constrained subspace, from the moment matrix ``m``.

    The Hessian is scaled by ``D = diag(1, 1, 1 / L)`` (:func:`conditioning`). Where its smallest
    eigenvalue (closed form for a symmetric 3 x 3 matrix) is at least ``ratio`` times the largest,
    the step is the plain solution (Cramer's rule); otherwise the degenerate directions are left
    out through the eigen-decomposition, as the solver always did.
    """
    mv = [row[0] * c + row[1] * s + row[2] * tx + row[3] * ty + row[4] for row in m]
    # g = Q^T M v, scaled by D.
    g0, g1, g2 = mv[2], mv[3], (-s * mv[0] + c * mv[1]) * inv_l
    a00, a01, a11, h02, h12, h22 = _hessian_entries(m, c, s)
    a02, a12, a22 = h02 * inv_l, h12 * inv_l, h22 * inv_l * inv_l
    lo, hi = _symmetric_3x3_extremes(a00, a01, a02, a11, a12, a22)
    if hi > 0 and lo > ratio * hi:
        # Cofactors of the symmetric matrix; delta = -A^-1 g.
        c00 = a11 * a22 - a12 * a12
        c01 = a02 * a12 - a01 * a22
        c02 = a01 * a12 - a02 * a11
        c11 = a00 * a22 - a02 * a02
        c12 = a01 * a02 - a00 * a12
        c22 = a00 * a11 - a01 * a01
        det = a00 * c00 + a01 * c01 + a02 * c02
        d0 = -(c00 * g0 + c01 * g1 + c02 * g2) / det
        d1 = -(c01 * g0 + c11 * g1 + c12 * g2) / det
        d2 = -(c02 * g0 + c12 * g1 + c22 * g2) / det
        return d0, d1, d2 * inv_l
    hs = np.array([[a00, a01, a02], [a01, a11, a12], [a02, a12, a22]])
    ev, vec = np.linalg.eigh(hs)
    good = ev > ratio * ev[-1]
    vg = vec[:, good]
    delta = -(vg @ ((vg.T @ np.array([g0, g1, g2])) / ev[good]))
    return float(delta[0]), float(delta[1]), float(delta[2]) * inv_l


def _symmetric_3x3_extremes(
    a00: float, a01: float, a02: float, a11: float, a12: float, a22: float
) -> tuple[float, float]:
    """Smallest and largest eigenvalue of a symmetric 3 x 3 matrix (the trigonometric closed form)."""
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1
    if p2 <= 1e-300:
        return q, q
    p = math.sqrt(p2 / 6.0)
    det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02) + a02 * (a01 * a12 - b11 * a02)
    half = det / (2.0 * p**3)
    phi = math.acos(min(max(half, -1.0), 1.0)) / 3.0
    return q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0), q + 2.0 * p * math.cos(phi)


# --------------------------------------------------------------------------------------------------
# The odometry run


class Icp(icp.Icp):
    """f9e2387's odometry run: its ``register_frame`` and ``_add_key`` as they were (on this module's
    ``align``, reference cloud and heading search); ``__init__`` and ``reset``, unchanged since, are
    inherited (see :data:`UNCHANGED`), and so is the package's ``_key_reference``, which nothing
    here calls (see :data:`CURRENT`). The arguments: :class:`baselines.odometry.icp.Icp`.
    """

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
        radius = float(np.sqrt(np.mean(np.sum(pts**2, axis=1)))) if len(pts) else 1.0
        if cfg.heading_search:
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
        if initial_guess is not None and found.ok:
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
        key = make_reference(points, self.config)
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
    src = _subsample(points, cfg.max_points)

    def fit(rotation: FloatArray, translation: FloatArray) -> int:
        dist, _ = reference.tree.query(src @ rotation.T + translation, distance_upper_bound=near)
        return int(np.count_nonzero(dist < near))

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


# The package's f9e2387 text of the candidates' ranking, on this module's relative.
_rank_candidates = rebound(icp._rank_candidates, globals())
_distinct = rebound(icp._distinct, globals())
_best_refined = rebound(icp._best_refined, globals())
