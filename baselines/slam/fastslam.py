"""The thesis's customised FastSLAM with line and corner features (section 8.3, (8.28)-(8.44)).

Each of ``M`` particles holds a pose ``(x, y, c)`` and its own map: ``N`` small EKFs, one per
feature, for lines ``(alpha, r)`` (the world-frame normal direction [rad] and distance from the
origin [m], (8.22)-(8.24)) and corners ``(x, y)`` [m] (the position part of (8.25)-(8.27)). One scan:

1. the features of the scan come in robot-frame coordinates with covariances (section 8.3.2,
   :mod:`baselines.features`), as a :class:`FeatureFrame`;
2. motion estimate (section 8.3.3): the scan's corners are matched to the previous scan's by
   Mahalanobis distance (JCBB) and the rigid motion follows in closed form by SVD
   (:func:`corner_motion`); with fewer than two corner pairs the matched lines give it
   (:func:`line_motion`), and without those the odometry (or no motion);
3. proposal (8.34)-(8.39): every particle moves by that estimate with proportional and additive
   Gaussian noise, ``alpha_1 .. alpha_4``;
4. per-particle data association by JCBB (section 8.3.4). As in the thesis the measurement model
   is the identity once a measurement is put in the world frame with the particle's pose, so a
   particle's features are independent and the joint distance is the sum of the individual ones
   (:func:`baselines.slam.association.jcbb_independent`); particles with no ambiguity (at most
   one candidate per measurement and per feature) are resolved in one vectorised step;
5. per-particle EKF update (8.40)-(8.43) of the paired features; unpaired measurements outside a
   wider gate of every feature start new features;
6. importance weight (8.44): the product of the paired measurements' Gaussian likelihoods, and for
   each unpaired one the likelihood at the individual gate's edge (a new feature may not score
   better than a poor match);
7. low-variance (systematic) resampling when the effective sample size ``1 / sum w^2`` drops below
   a fraction of ``M``. (The thesis's own scheme, section 8.3.6, draws ``M`` independent numbers:
   multinomial resampling; the systematic one has the same expectation and less variance.)
8. map management (section 8.4, the duplicates the thesis leaves in its map): every few scans the
   features of each particle are compared pairwise, and two of one type whose difference passes a
   chi-square gate on ``(mu_a - mu_b)^T (Sigma_a + Sigma_b + Q)^-1 (mu_a - mu_b)`` (``Q`` the model
   error added to every measurement, ``line_sigma``/``corner_sigma``) are fused in
   information form, ``Sigma = (Sigma_a^-1 + Sigma_b^-1)^-1`` (given the particle's path the two
   estimates come from disjoint measurements, so they are independent).

Everything per particle is vectorised over particles and features with numpy; only ambiguous
associations go through the branch and bound one particle at a time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.features import Corner, LineSegment
from baselines.geometry import wrap_angles
from baselines.slam.association import chi2_gate, jcbb_independent, jcbb_sum, joint_gates
from baselines.slam.geometry import compose

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


# --------------------------------------------------------------------------------------------
# Measurement frames
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FeatureFrame:
    """The features of one scan, in the robot (scanner) frame.

    Attributes:
        lines: ``(k, 2)`` lines ``(alpha, r)``: normal direction [rad] and distance ``>= 0`` [m].
        line_cov: ``(k, 2, 2)`` covariances of ``(alpha, r)`` (8.24).
        corners: ``(c, 2)`` corner positions [m].
        corner_cov: ``(c, 2, 2)`` covariances of the positions [m^2].
    """

    lines: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    line_cov: FloatArray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    corners: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    corner_cov: FloatArray = field(default_factory=lambda: np.zeros((0, 2, 2)))

    def __post_init__(self) -> None:
        for name, mean, cov in (
            ("lines", self.lines, self.line_cov),
            ("corners", self.corners, self.corner_cov),
        ):
            mean_a = np.asarray(mean, dtype=float).reshape(-1, 2)
            cov_a = np.asarray(cov, dtype=float).reshape(-1, 2, 2)
            if len(mean_a) != len(cov_a):
                raise ValueError(f"FeatureFrame: {len(mean_a)} {name} but {len(cov_a)} covariances")
            if not (np.all(np.isfinite(mean_a)) and np.all(np.isfinite(cov_a))):
                raise ValueError(f"FeatureFrame: {name} contain non-finite values")
            object.__setattr__(self, name, mean_a)
            object.__setattr__(self, "line_cov" if name == "lines" else "corner_cov", cov_a)


def frame_from_features(lines: Sequence[LineSegment], corners: Sequence[Corner]) -> FeatureFrame:
    """Build a :class:`FeatureFrame` from :func:`baselines.features.extract_features` output.

    Args:
        lines: The scan's line features (8.22)-(8.24).
        corners: The scan's corner features; their position and its covariance are used.

    Returns:
        The frame.
    """
    ln = np.array([[seg.alpha, seg.r] for seg in lines], dtype=np.float64).reshape(-1, 2)
    lc = np.array([seg.covariance for seg in lines], dtype=np.float64).reshape(-1, 2, 2)
    cn = np.array([c.position for c in corners], dtype=np.float64).reshape(-1, 2)
    cc = np.array([c.covariance for c in corners], dtype=np.float64).reshape(-1, 2, 2)
    return FeatureFrame(ln, lc, cn, cc)


def lines_to_world(pose: FloatArray, lines: FloatArray, cov: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Robot-frame lines ``(alpha, r)`` to the world frame, for many poses at once.

    ``alpha_w = alpha + c``, ``r_w = r + x cos(alpha_w) + y sin(alpha_w)``, flipped to ``r_w >= 0``;
    the covariance through the Jacobian w.r.t. ``(alpha, r)`` (the pose is exact per particle).

    Args:
        pose: ``(M, 3)`` poses.
        lines: ``(k, 2)`` robot-frame lines.
        cov: ``(k, 2, 2)`` their covariances.

    Returns:
        ``(M, k, 2)`` world lines and ``(M, k, 2, 2)`` covariances.
    """
    a = lines[None, :, 0] + pose[:, None, 2]
    ca, sa = np.cos(a), np.sin(a)
    r = lines[None, :, 1] + pose[:, None, 0] * ca + pose[:, None, 1] * sa
    dr_da = -pose[:, None, 0] * sa + pose[:, None, 1] * ca
    sign = np.where(r < 0.0, -1.0, 1.0)
    jac = np.zeros((*a.shape, 2, 2))
    jac[..., 0, 0] = 1.0
    jac[..., 1, 0] = sign * dr_da
    jac[..., 1, 1] = sign
    out = np.stack([wrap_angles(a + np.where(r < 0.0, np.pi, 0.0)), np.abs(r)], axis=-1)
    return out, _sandwich2(jac, cov[None])


def corners_to_world(pose: FloatArray, corners: FloatArray, cov: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Robot-frame points to the world frame for many poses: ``p + R(c) z``, ``R Sigma R^T``.

    Args:
        pose: ``(M, 3)`` poses.
        corners: ``(k, 2)`` robot-frame points [m].
        cov: ``(k, 2, 2)`` their covariances.

    Returns:
        ``(M, k, 2)`` world points and ``(M, k, 2, 2)`` covariances.
    """
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (M, 2, 2)
    pts = np.einsum("mij,kj->mki", rot, corners) + pose[:, None, :2]
    return pts, _sandwich2(rot[:, None], cov[None])


# --------------------------------------------------------------------------------------------
# Motion estimation (section 8.3.3)
# --------------------------------------------------------------------------------------------
def corner_motion(previous: ArrayLike, current: ArrayLike) -> FloatArray:
    """Closed-form rigid motion from matched corners by SVD (section 8.3.3, steps 3-7).

    The returned increment is the current scanner pose in the previous scanner's frame, so that
    ``previous_i = R(dc) current_i + (dx, dy)``; it composes onto a pose as in :func:`compose`.
    With ``P``/``Q`` the centred previous/current corners (steps 3-5), ``Q P^T = U S V^T``,
    ``R = V diag(1, d) U^T`` with ``d = sign det(V U^T)`` (no reflection, step 6) and
    ``t = p_bar - R q_bar`` (step 7, here in the previous frame).

    Args:
        previous: ``(n, 2)`` corners in the previous scan [m], ``n >= 2``.
        current: ``(n, 2)`` the same corners in the current scan [m].

    Returns:
        ``(3,)`` increment ``(dx, dy, dc)`` [m, m, rad].
    """
    p = np.asarray(previous, dtype=float).reshape(-1, 2)
    q = np.asarray(current, dtype=float).reshape(-1, 2)
    if len(p) != len(q) or len(p) < 2:
        raise ValueError(f"need two equal sets of at least 2 corners, got {len(p)} and {len(q)}")
    p_bar, q_bar = p.mean(axis=0), q.mean(axis=0)  # step 3
    u, _, vt = np.linalg.svd((q - q_bar).T @ (p - p_bar))  # steps 4-6
    d = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    rot = vt.T @ np.diag([1.0, d]) @ u.T
    t = p_bar - rot @ q_bar  # step 7
    return np.array([t[0], t[1], np.arctan2(rot[1, 0], rot[0, 0])])


def line_motion(
    previous: ArrayLike,
    current: ArrayLike,
    cov: ArrayLike | None = None,
    min_spread: float = np.deg2rad(20.0),
) -> FloatArray | None:
    """Rigid motion from matched lines: rotation from the normals, translation by least squares.

    With the increment ``(dx, dy, dc)`` of :func:`corner_motion`, a line ``(alpha_q, r_q)`` of the
    current scan is ``(alpha_q + dc, r_q + dx cos(alpha_p) + dy sin(alpha_p))`` in the previous one.

    Args:
        previous: ``(n, 2)`` lines ``(alpha, r)`` in the previous scan.
        current: ``(n, 2)`` the same lines in the current scan.
        cov: ``(n, 2, 2)`` covariances of the current lines (weights; default equal weights).
        min_spread: Smallest angle between two of the normals for the translation to be defined.

    Returns:
        ``(3,)`` increment, or ``None`` when the normals do not span the plane.
    """
    p = np.asarray(previous, dtype=float).reshape(-1, 2)
    q = np.asarray(current, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return None
    w_a = np.ones(len(p)) if cov is None else 1.0 / np.asarray(cov, dtype=float)[:, 0, 0]
    w_r = np.ones(len(p)) if cov is None else 1.0 / np.asarray(cov, dtype=float)[:, 1, 1]
    diff = wrap_angles(p[:, 0] - q[:, 0])
    dc = float(np.arctan2(w_a @ np.sin(diff), w_a @ np.cos(diff)))
    normals = np.stack([np.cos(p[:, 0]), np.sin(p[:, 0])], axis=1)
    a = normals * np.sqrt(w_r)[:, None]
    sv = np.linalg.svd(a, compute_uv=False)
    # The smaller singular value of unit normals at angles +-s/2 is sqrt(n) sin(s/2) at best.
    if sv[-1] < np.sqrt(w_r.min()) * np.sin(min_spread / 2.0):
        return None
    t, *_ = np.linalg.lstsq(a, (p[:, 1] - q[:, 1]) * np.sqrt(w_r), rcond=None)
    return np.array([t[0], t[1], dc])


def fused_motion(
    prior: ArrayLike,
    prior_std: tuple[float, float],
    lines: tuple[FloatArray, FloatArray, FloatArray] | None = None,
    corners: tuple[FloatArray, FloatArray, FloatArray] | None = None,
) -> FloatArray:
    """Motion from matched lines and corners together with an odometry prior, by weighted least squares.

    The heading is the weighted circular mean of the matched lines' normal rotations and the
    prior's; given it, the translation solves the stacked linear constraints of the lines
    (``n_p . t = r_p - r_q``), the corners (``t = p - R(dc) q``) and the prior (``t = t_odo``).

    Args:
        prior: ``(3,)`` odometry increment ``(dx, dy, dc)`` [m, m, rad].
        prior_std: ``(sigma_xy [m], sigma_c [rad])`` of the prior.
        lines: ``(previous (n, 2), current (n, 2), current covariances (n, 2, 2))`` matched lines.
        corners: ``(previous (c, 2), current (c, 2), current covariances (c, 2, 2))`` matched corners.

    Returns:
        ``(3,)`` increment ``(dx, dy, dc)``.
    """
    u = np.asarray(prior, dtype=float).reshape(3)
    sxy, sc = prior_std
    w_a = [1.0 / sc**2]
    diffs = [0.0]
    if lines is not None and len(lines[0]):
        lp, lq, lc = lines
        diffs.extend(wrap_angles(lp[:, 0] - lq[:, 0] - u[2]).tolist())
        w_a.extend((1.0 / lc[:, 0, 0]).tolist())
    wa, df = np.asarray(w_a), np.asarray(diffs)
    dc = float(wrap_angles(u[2] + np.arctan2(wa @ np.sin(df), wa @ np.cos(df))))
    rows, rhs, wts = [np.eye(2)], [u[:2]], [np.full(2, 1.0 / sxy**2)]
    if lines is not None and len(lines[0]):
        lp, lq, lc = lines
        rows.append(np.stack([np.cos(lp[:, 0]), np.sin(lp[:, 0])], axis=1))
        rhs.append(lp[:, 1] - lq[:, 1])
        wts.append(1.0 / lc[:, 1, 1])
    if corners is not None and len(corners[0]):
        cp, cq, cc = corners
        pred = cp - cq @ np.array([[np.cos(dc), np.sin(dc)], [-np.sin(dc), np.cos(dc)]])
        rows.append(np.tile(np.eye(2), (len(cp), 1)))
        rhs.append(pred.reshape(-1))
        wts.append((1.0 / np.stack([cc[:, 0, 0], cc[:, 1, 1]], axis=1)).reshape(-1))
    a, b, w = np.vstack(rows), np.concatenate(rhs), np.sqrt(np.concatenate(wts))
    t, *_ = np.linalg.lstsq(a * w[:, None], b * w, rcond=None)
    return np.array([t[0], t[1], dc])


# --------------------------------------------------------------------------------------------
# Configuration and per-type maps
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FastSlamConfig:
    """Settings of :class:`FastSlam`.

    Attributes:
        particles: Number of particles ``M``.
        alpha: Proposal noise ``(alpha_1, alpha_2, alpha_3, alpha_4)`` of (8.31)-(8.36):
            proportional heading [-], additive heading [rad], proportional translation [-] and
            additive translation [m], per scan.
        confidence: Confidence of the individual and joint association gates.
        new_feature_confidence: An unpaired measurement starts a feature only outside this gate
            of every feature of the particle (inside it, it is dropped as ambiguous).
        resample_fraction: Resample when the effective sample size falls below this times ``M``.
        merge_every: Run the duplicate merging every this many scans (0: never).
        merge_confidence: Confidence of the chi-square gate that declares two features one.
        prune_after: At each merge, drop features observed only once and at least this many
            scans ago (0: keep everything).
        line_sigma: ``(sigma_alpha [rad], sigma_r [m])`` added to each measured line's
            covariance (model error: walls are not perfectly straight, the extractor is
            overconfident: section 8.4 blames the duplicates in its map on this). The default
            is what the Intel log needed (at (0.5 deg, 1 cm) and 2 cm its map doubled and its
            drift grew fourfold).
        corner_sigma: Standard deviation added to each corner coordinate [m].
        match_sigma: ``(sigma_xy [m], sigma_c [rad])`` of the motion guess when matching one
            scan's features to the previous scan's.
        motion: ``"features"`` (the thesis: motion from the features, odometry only as the
            guess and the fallback), ``"odometry"`` (odometry as the proposal mean) or
            ``"fused"`` (matched lines and corners and the odometry as a prior in one weighted
            least-squares estimate, :func:`fused_motion`; the features alone without odometry).
        odometry_std: ``(sigma_xy [m], sigma_c [rad])`` of the odometry increment per scan, the
            prior's weight with ``motion="fused"``.
        pose_correction: Draw each particle's pose from the proposal corrected by its own map
            (the FastSLAM 2.0 proposal, Montemerlo et al. 2003): the scan's lines and corners,
            paired with the particle's features by nearest neighbour at the predicted pose,
            update the proposal Gaussian by one EKF step on the pose (information form), the
            pose is drawn from the result, and the weight carries the ratio of the motion
            model's density to the drawn one's, ``N(x; mu_p, Sigma_p) / N(x; mu', Sigma')``, so
            that the draw stays an importance sample of the same posterior. The proposal of
            (8.34)-(8.36) is taken as a Gaussian with those variances (exact when
            ``alpha_1 = alpha_3 = 0``).
        seed: Seed of the particle filter's generator.
    """

    particles: int = 100
    alpha: tuple[float, float, float, float] = (0.1, np.deg2rad(0.5), 0.1, 0.01)
    confidence: float = 0.99
    new_feature_confidence: float = 0.9999
    resample_fraction: float = 0.5
    merge_every: int = 10
    merge_confidence: float = 0.999
    prune_after: int = 20
    line_sigma: tuple[float, float] = (np.deg2rad(2.0), 0.05)
    corner_sigma: float = 0.05
    match_sigma: tuple[float, float] = (0.1, np.deg2rad(5.0))
    motion: Literal["features", "odometry", "fused"] = "features"
    odometry_std: tuple[float, float] = (0.05, 0.05)
    pose_correction: bool = False
    seed: int | None = 0

    def __post_init__(self) -> None:
        if self.particles < 1:
            raise ValueError(f"FastSlamConfig: particles must be at least 1, got {self.particles}")
        if len(self.alpha) != 4 or min(self.alpha) < 0.0:
            raise ValueError(f"FastSlamConfig: alpha must be four non-negative numbers, got {self.alpha}")
        if not 0.0 < self.resample_fraction <= 1.0:
            raise ValueError(
                f"FastSlamConfig: resample_fraction must be in (0, 1], got {self.resample_fraction}"
            )
        if self.motion not in ("features", "odometry", "fused"):
            raise ValueError(
                f"FastSlamConfig: motion must be 'features', 'odometry' or 'fused', got {self.motion!r}"
            )
        if self.merge_every < 0:
            raise ValueError(f"FastSlamConfig: merge_every must be >= 0, got {self.merge_every}")


class _FeatureMap:
    """The maps of one feature type for all particles: padded arrays with a validity mask.

    Valid features always form a prefix of each particle's row (new ones are appended after the
    last valid one; :meth:`compact` restores the prefix after removals).
    """

    def __init__(self, particles: int, angular: bool) -> None:
        self.angular = angular  # first coordinate is an angle (lines)
        self.mean = np.zeros((particles, 8, 2))
        self.cov = np.tile(np.eye(2), (particles, 8, 1, 1))
        self.valid = np.zeros((particles, 8), dtype=bool)
        self.hits = np.zeros((particles, 8), dtype=np.int64)  # times observed
        self.born = np.zeros((particles, 8), dtype=np.int64)  # scan of the first observation

    def _fields(self) -> tuple[str, ...]:
        return ("mean", "cov", "valid", "hits", "born")

    def residual(self, a: FloatArray, b: FloatArray) -> FloatArray:
        d = a - b
        if self.angular:
            d[..., 0] = wrap_angles(d[..., 0])
        return d

    def reserve(self, needed: int) -> None:
        cap = self.mean.shape[1]
        if needed <= cap:
            return
        extra = max(needed, 2 * cap) - cap
        m = self.mean.shape[0]
        self.mean = np.concatenate([self.mean, np.zeros((m, extra, 2))], axis=1)
        self.cov = np.concatenate([self.cov, np.tile(np.eye(2), (m, extra, 1, 1))], axis=1)
        self.valid = np.concatenate([self.valid, np.zeros((m, extra), dtype=bool)], axis=1)
        self.hits = np.concatenate([self.hits, np.zeros((m, extra), dtype=np.int64)], axis=1)
        self.born = np.concatenate([self.born, np.zeros((m, extra), dtype=np.int64)], axis=1)

    def take(self, index: IntArray) -> None:
        for name in self._fields():
            setattr(self, name, getattr(self, name)[index])

    def compact(self) -> None:
        order = np.argsort(~self.valid, axis=1, kind="stable")
        keep = max(1, int(self.valid.sum(axis=1).max()))
        for name in self._fields():
            arr = getattr(self, name)
            idx = order.reshape(order.shape + (1,) * (arr.ndim - 2))
            setattr(self, name, np.take_along_axis(arr, idx, axis=1)[:, :keep])


def _quad2(v: FloatArray, s: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``v^T S^-1 v`` and ``det S`` for stacks of 2-vectors and symmetric 2x2 matrices.

    Written out per component: numpy's batched ``matmul``/``einsum`` on 2x2 blocks is several
    times slower than the elementwise formula.
    """
    a, b, c = s[..., 0, 0], s[..., 0, 1], s[..., 1, 1]
    det = a * c - b * b
    return (c * v[..., 0] ** 2 - 2.0 * b * v[..., 0] * v[..., 1] + a * v[..., 1] ** 2) / det, det


def _sandwich2(j: FloatArray, s: FloatArray) -> FloatArray:
    """``J S J^T`` for broadcastable stacks of 2x2 matrices, written out per component."""
    j00, j01, j10, j11 = j[..., 0, 0], j[..., 0, 1], j[..., 1, 0], j[..., 1, 1]
    s00, s01, s10, s11 = s[..., 0, 0], s[..., 0, 1], s[..., 1, 0], s[..., 1, 1]
    t00, t01 = j00 * s00 + j01 * s10, j00 * s01 + j01 * s11
    t10, t11 = j10 * s00 + j11 * s10, j10 * s01 + j11 * s11
    out = np.empty(np.broadcast_shapes(j.shape, s.shape))
    out[..., 0, 0] = t00 * j00 + t01 * j01
    out[..., 0, 1] = t00 * j10 + t01 * j11
    out[..., 1, 0] = t10 * j00 + t11 * j01
    out[..., 1, 1] = t10 * j10 + t11 * j11
    return out


def _lambda_max2(s: FloatArray) -> FloatArray:
    """Largest eigenvalue of a stack of symmetric 2x2 matrices."""
    a, b, c = s[..., 0, 0], s[..., 0, 1], s[..., 1, 1]
    return np.asarray(0.5 * (a + c) + np.sqrt(0.25 * (a - c) ** 2 + b * b), dtype=float)


def _inv2(s: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Inverse and determinant of a stack of 2x2 matrices."""
    det = s[..., 0, 0] * s[..., 1, 1] - s[..., 0, 1] * s[..., 1, 0]
    inv = np.empty_like(s)
    inv[..., 0, 0] = s[..., 1, 1]
    inv[..., 1, 1] = s[..., 0, 0]
    inv[..., 0, 1] = -s[..., 0, 1]
    inv[..., 1, 0] = -s[..., 1, 0]
    return inv / det[..., None, None], det


# --------------------------------------------------------------------------------------------
# The filter
# --------------------------------------------------------------------------------------------
class FastSlam:
    """FastSLAM with line and corner features (thesis section 8.3).

    Args:
        config: The settings.
        initial_pose: ``(x, y, c)`` of every particle at the first scan [m, m, rad].

    Attributes:
        poses: ``(M, 3)`` particle poses.
        log_weights: ``(M,)`` normalised log importance weights.
    """

    def __init__(
        self, config: FastSlamConfig | None = None, initial_pose: ArrayLike = (0.0, 0.0, 0.0)
    ) -> None:
        self.config = config or FastSlamConfig()
        m = self.config.particles
        pose = np.asarray(initial_pose, dtype=float).reshape(-1)
        if pose.shape != (3,):
            raise ValueError(f"initial_pose must be (x, y, theta), got shape {pose.shape}")
        self.poses = np.tile(pose, (m, 1))
        self.log_weights = np.full(m, -np.log(m))
        self.lines = _FeatureMap(m, angular=True)
        self.corners = _FeatureMap(m, angular=False)
        self._rng = np.random.default_rng(self.config.seed)
        self._previous: FeatureFrame | None = None
        self._history: list[FloatArray] = []
        self._parents: list[IntArray] = []
        self.scans = 0
        self.resamples = 0
        self.merged = 0
        self.pruned = 0
        self._last_merge = 0
        self.last_motion_source = "none"
        self._gate = chi2_gate(2, self.config.confidence)
        self._gate_new = chi2_gate(2, self.config.new_feature_confidence)
        self._gate_merge = chi2_gate(2, self.config.merge_confidence)

    # --- public outputs ----------------------------------------------------------------------
    @property
    def best(self) -> int:
        """Index of the particle with the highest weight."""
        return int(np.argmax(self.log_weights))

    @property
    def pose(self) -> FloatArray:
        """``(3,)`` pose of the best particle [m, m, rad]."""
        return self.poses[self.best].copy()

    @property
    def effective_sample_size(self) -> float:
        """``1 / sum w^2`` of the normalised weights."""
        w = np.exp(self.log_weights)
        return float(1.0 / np.sum(w * w))

    def trajectory(self, particle: int | None = None) -> FloatArray:
        """``(T, 3)`` path of a particle (default: the best one), traced through its ancestors."""
        k = self.best if particle is None else int(particle)
        out = np.empty((len(self._history), 3))
        for t in range(len(self._history) - 1, -1, -1):
            out[t] = self._history[t][k]
            k = int(self._parents[t][k])
        return out

    def feature_map(self, particle: int | None = None) -> dict[str, tuple[FloatArray, FloatArray]]:
        """The world-frame map of a particle (default: the best one).

        Returns:
            ``{"lines": (mean (n, 2), cov (n, 2, 2)), "corners": (mean (c, 2), cov (c, 2, 2))}``.
        """
        k = self.best if particle is None else int(particle)
        return {
            name: (fm.mean[k][fm.valid[k]].copy(), fm.cov[k][fm.valid[k]].copy())
            for name, fm in (("lines", self.lines), ("corners", self.corners))
        }

    # --- one scan ----------------------------------------------------------------------------
    def update(self, frame: FeatureFrame, odometry: ArrayLike | None = None) -> FloatArray:
        """Process one scan's features.

        Args:
            frame: The scan's features in the robot frame.
            odometry: ``(3,)`` increment ``(dx, dy, dc)`` since the previous scan in the previous
                robot frame [m, m, rad], or ``None``. With ``motion="features"`` it is the guess
                for matching the features and the fallback when they do not fix the motion.

        Returns:
            ``(3,)`` pose of the best particle after the scan.
        """
        cfg = self.config
        frame = self._inflate(frame)
        odo = None if odometry is None else np.asarray(odometry, dtype=float).reshape(3)
        log_lik = np.zeros(cfg.particles)
        if self._previous is not None:
            motion = self._estimate_motion(self._previous, frame, odo)
            if cfg.pose_correction:
                log_lik += self._propagate_corrected(motion, frame)
            else:
                self._propagate(motion)
        meas, mcov = lines_to_world(self.poses, frame.lines, frame.line_cov)
        log_lik += self._observe(self.lines, meas, mcov)
        meas, mcov = corners_to_world(self.poses, frame.corners, frame.corner_cov)
        log_lik += self._observe(self.corners, meas, mcov)
        lw = self.log_weights + log_lik  # (8.44), in logarithms
        self.log_weights = lw - _logsumexp(lw)
        self._history.append(self.poses.copy())
        self._parents.append(np.arange(cfg.particles))
        if self.effective_sample_size < cfg.resample_fraction * cfg.particles:
            self._resample()
        self.scans += 1
        if cfg.merge_every and self.scans % cfg.merge_every == 0:
            self.merge_duplicates()
        self._previous = frame
        return self.pose

    def _inflate(self, frame: FeatureFrame) -> FeatureFrame:
        ls = np.diag(np.square(self.config.line_sigma))
        cs = np.eye(2) * self.config.corner_sigma**2
        return FeatureFrame(frame.lines, frame.line_cov + ls, frame.corners, frame.corner_cov + cs)

    def _estimate_motion(self, prev: FeatureFrame, cur: FeatureFrame, odo: FloatArray | None) -> FloatArray:
        """Section 8.3.3: the motion from the matched features of two consecutive scans."""
        guess = np.zeros(3) if odo is None else odo
        if self.config.motion == "odometry" and odo is not None:
            self.last_motion_source = "odometry"
            return odo
        sxy, sc = self.config.match_sigma
        estimate: FloatArray | None = None
        if self.config.motion == "fused" and odo is not None:
            g = odo
            for _ in range(2):  # match with the odometry, then again with the first estimate
                cp = self._match_corners(prev, cur, g, sxy, sc)
                lp = self._match_lines(prev, cur, g, sxy, sc)
                g = fused_motion(
                    odo,
                    self.config.odometry_std,
                    (prev.lines[lp[:, 0]], cur.lines[lp[:, 1]], cur.line_cov[lp[:, 1]]),
                    (prev.corners[cp[:, 0]], cur.corners[cp[:, 1]], cur.corner_cov[cp[:, 1]]),
                )
                sxy, sc = sxy / 4.0, sc / 4.0
            self.last_motion_source = "fused"
            return g
        for _ in range(2):  # match with the guess, then again with the first estimate
            g = guess if estimate is None else estimate
            pairs = self._match_corners(prev, cur, g, sxy, sc)
            if len(pairs) >= 2:
                estimate = corner_motion(prev.corners[pairs[:, 0]], cur.corners[pairs[:, 1]])
                self.last_motion_source = "corners"
                sxy, sc = sxy / 4.0, sc / 4.0
                continue
            lpairs = self._match_lines(prev, cur, g, sxy, sc)
            found = (
                line_motion(prev.lines[lpairs[:, 0]], cur.lines[lpairs[:, 1]], cur.line_cov[lpairs[:, 1]])
                if len(lpairs) >= 2
                else None
            )
            if found is None:
                break
            estimate = found
            self.last_motion_source = "lines"
            sxy, sc = sxy / 4.0, sc / 4.0
        if estimate is None:
            self.last_motion_source = "odometry" if odo is not None else "none"
            return guess
        return estimate

    def _match_corners(
        self, prev: FeatureFrame, cur: FeatureFrame, guess: FloatArray, sxy: float, sc: float
    ) -> IntArray:
        if len(prev.corners) == 0 or len(cur.corners) == 0:
            return np.zeros((0, 2), dtype=np.intp)
        q, qc = corners_to_world(guess[None], cur.corners, cur.corner_cov)
        rng = np.linalg.norm(cur.corners, axis=1)
        extra = (sxy**2 + (sc * rng) ** 2)[:, None, None] * np.eye(2)
        s = prev.corner_cov[None, :] + (qc[0] + extra)[:, None]
        v = q[0][:, None, :] - prev.corners[None, :, :]
        d, _ = _quad2(v, s)
        hyp = jcbb_independent(d, 2, self.config.confidence)
        cur_i = np.flatnonzero(hyp.pairs >= 0)
        return np.stack([hyp.pairs[cur_i], cur_i], axis=1).astype(np.intp)

    def _match_lines(
        self, prev: FeatureFrame, cur: FeatureFrame, guess: FloatArray, sxy: float, sc: float
    ) -> IntArray:
        if len(prev.lines) == 0 or len(cur.lines) == 0:
            return np.zeros((0, 2), dtype=np.intp)
        q, qc = lines_to_world(guess[None], cur.lines, cur.line_cov)
        s = prev.line_cov[None, :] + (qc[0] + np.diag([sc**2, sxy**2]))[:, None]
        v = q[0][:, None, :] - prev.lines[None, :, :]
        v[..., 0] = wrap_angles(v[..., 0])
        d, _ = _quad2(v, s)
        hyp = jcbb_independent(d, 2, self.config.confidence)
        cur_i = np.flatnonzero(hyp.pairs >= 0)
        return np.stack([hyp.pairs[cur_i], cur_i], axis=1).astype(np.intp)

    def _propagate(self, motion: FloatArray) -> None:
        """The proposal (8.34)-(8.36) applied to every particle, then the pose update."""
        a1, a2, a3, a4 = self.config.alpha
        n = self._rng.standard_normal((self.config.particles, 5))
        dc = motion[2] * (1.0 + a1 * n[:, 0]) + a2 * n[:, 1]  # (8.34)
        dx = motion[0] * (1.0 + a3 * n[:, 2]) + a4 * n[:, 3]  # (8.35)
        dy = motion[1] * (1.0 + a3 * n[:, 2]) + a4 * n[:, 4]  # (8.36)
        # (8.37)-(8.39) with the increment expressed in the frame at the start of the step.
        self.poses = compose(self.poses, np.stack([dx, dy, dc], axis=1))

    def _proposal_covariance(self, motion: FloatArray) -> FloatArray:
        """``(M, 3, 3)`` world-frame covariance of the proposal (8.34)-(8.36) taken as a Gaussian."""
        a1, a2, a3, a4 = self.config.alpha
        var = np.array(
            [(a3 * motion[0]) ** 2 + a4**2, (a3 * motion[1]) ** 2 + a4**2, (a1 * motion[2]) ** 2 + a2**2]
        )
        var = np.maximum(var, 1e-12)
        c, s = np.cos(self.poses[:, 2]), np.sin(self.poses[:, 2])
        cov = np.zeros((self.config.particles, 3, 3))
        cov[:, 0, 0] = c * c * var[0] + s * s * var[1]
        cov[:, 1, 1] = s * s * var[0] + c * c * var[1]
        cov[:, 0, 1] = cov[:, 1, 0] = c * s * (var[0] - var[1])
        cov[:, 2, 2] = var[2]
        return cov

    def _propagate_corrected(self, motion: FloatArray, frame: FeatureFrame) -> FloatArray:
        """The proposal corrected by each particle's map (:attr:`FastSlamConfig.pose_correction`).

        Returns:
            ``(M,)`` log of ``N(x; mu_p, Sigma_p) / N(x; mu', Sigma')`` at the drawn poses.
        """
        m = self.config.particles
        mu = compose(self.poses, np.tile(motion, (m, 1)))
        cov_p = self._proposal_covariance(motion)
        info_p = np.asarray(np.linalg.inv(cov_p), dtype=np.float64)
        info = info_p.copy()
        vec = np.zeros((m, 3))
        for fm, to_world in ((self.lines, lines_to_world), (self.corners, corners_to_world)):
            means = frame.lines if fm is self.lines else frame.corners
            covs = frame.line_cov if fm is self.lines else frame.corner_cov
            if len(means) == 0 or not fm.valid.any():
                continue
            meas, mcov = to_world(mu, means, covs)
            pm, pk, pn = self._coarse_gate(fm, meas, mcov)
            if len(pm) == 0:
                continue
            v = fm.residual(fm.mean[pm, pn], meas[pm, pk])  # innovation, map minus measurement
            h = np.zeros((len(pm), 2, 3))
            if fm.angular:
                a = meas[pm, pk, 0]
                h[:, 0, 2] = 1.0
                h[:, 1, 0], h[:, 1, 1] = np.cos(a), np.sin(a)
                h[:, 1, 2] = -mu[pm, 0] * np.sin(a) + mu[pm, 1] * np.cos(a)
            else:
                rz = meas[pm, pk] - mu[pm, :2]
                h[:, 0, 0] = h[:, 1, 1] = 1.0
                h[:, 0, 2], h[:, 1, 2] = -rz[:, 1], rz[:, 0]
            z = fm.cov[pm, pn] + mcov[pm, pk]
            # Gate with the pose's uncertainty too; keep each measurement's nearest feature.
            d, _ = _quad2(v, z + h @ cov_p[pm] @ np.swapaxes(h, 1, 2))
            ok = np.flatnonzero(d < self._gate)
            if len(ok) == 0:
                continue
            order = ok[np.lexsort((d[ok], pk[ok], pm[ok]))]
            key = pm[order] * len(means) + pk[order]
            first = order[np.r_[True, key[1:] != key[:-1]]]
            hi = h[first]
            zi = _inv2(z[first])[0]
            ht_zi = np.swapaxes(hi, 1, 2) @ zi  # (n, 3, 2)
            np.add.at(info, pm[first], ht_zi @ hi)
            np.add.at(vec, pm[first], np.einsum("nij,nj->ni", ht_zi, v[first]))
        cov_q = np.linalg.inv(info)
        cov_q = 0.5 * (cov_q + np.swapaxes(cov_q, 1, 2))
        mu_q = mu + np.einsum("mij,mj->mi", cov_q, vec)
        chol = np.linalg.cholesky(cov_q)
        draw = mu_q + np.einsum("mij,mj->mi", chol, self._rng.standard_normal((m, 3)))
        draw[:, 2] = wrap_angles(draw[:, 2])
        self.poses = draw

        def log_density(x: FloatArray, mean: FloatArray, inf: FloatArray) -> FloatArray:
            e = x - mean
            e[:, 2] = wrap_angles(e[:, 2])
            out = 0.5 * np.linalg.slogdet(inf)[1] - 0.5 * np.einsum("mi,mij,mj->m", e, inf, e)
            return np.asarray(out, dtype=np.float64)

        return np.asarray(log_density(draw, mu, info_p) - log_density(draw, mu_q, info), dtype=np.float64)

    def _observe(self, fm: _FeatureMap, meas: FloatArray, mcov: FloatArray) -> FloatArray:
        """Per-particle association, EKF update (8.40)-(8.43), new features; the log-likelihood."""
        m_part, k = meas.shape[:2]
        out = np.zeros(m_part)
        if k == 0:
            return out
        # Individual compatibility of the (particle, measurement, feature) triples that pass a
        # conservative bound (every other triple is outside the widest gate used below).
        pm, pk, pn = self._coarse_gate(fm, meas, mcov)
        v = fm.residual(meas[pm, pk], fm.mean[pm, pn])  # (t, 2)
        z = fm.cov[pm, pn] + mcov[pm, pk]  # (8.40): Z = Sigma + Sigma^z
        d, zdet = _quad2(v, z)
        pair = self._associate_sparse(m_part, k, pm, pk, pn, d)  # (M, k) entry, -1 unpaired
        # Weight (8.44): paired measurements by their likelihood, unpaired by the gate's edge.
        am, ak = np.nonzero(pair >= 0)
        e = pair[am, ak]
        an = pn[e]
        np.add.at(out, am, -0.5 * np.log((2.0 * np.pi) ** 2 * zdet[e]) - 0.5 * d[e])
        um, uk = np.nonzero(pair < 0)
        mdet = mcov[um, uk, 0, 0] * mcov[um, uk, 1, 1] - mcov[um, uk, 0, 1] ** 2
        np.add.at(out, um, -0.5 * np.log((2.0 * np.pi) ** 2 * mdet) - 0.5 * self._gate)
        # EKF update of the paired features (8.41)-(8.43).
        if len(am):
            sig = fm.cov[am, an]
            gain = sig @ _inv2(z[e])[0]  # (8.41)
            fm.mean[am, an] = fm.mean[am, an] + np.einsum("nij,nj->ni", gain, v[e])  # (8.42)
            if fm.angular:
                fm.mean[am, an, 0] = wrap_angles(fm.mean[am, an, 0])
            new_cov = (np.eye(2) - gain) @ sig  # (8.43)
            fm.cov[am, an] = 0.5 * (new_cov + np.swapaxes(new_cov, -1, -2))
            np.add.at(fm.hits, (am, an), 1)
        # New features: unpaired and outside the wide gate of every feature of the particle.
        near = np.zeros((m_part, k), dtype=bool)
        inside = d < self._gate_new
        near[pm[inside], pk[inside]] = True
        fresh = (pair < 0) & ~near
        nm, nk = np.nonzero(fresh)
        if len(nm):
            counts = fm.valid.sum(axis=1)  # valid features are always a prefix (see compact)
            rank = np.cumsum(fresh, axis=1)[nm, nk] - 1
            slot = counts[nm] + rank
            fm.reserve(int(slot.max()) + 1)
            fm.mean[nm, slot] = meas[nm, nk]
            fm.cov[nm, slot] = mcov[nm, nk]
            fm.valid[nm, slot] = True
            fm.hits[nm, slot] = 1
            fm.born[nm, slot] = self.scans
        return out

    def _coarse_gate(
        self, fm: _FeatureMap, meas: FloatArray, mcov: FloatArray
    ) -> tuple[IntArray, IntArray, IntArray]:
        """The ``(particle, measurement, feature)`` triples that may lie inside the new-feature gate.

        A squared Mahalanobis distance is at least ``v_0^2 / Z_00`` (one coordinate) and at least
        ``|v|^2 / lambda_max(Z)``; with ``Z = Sigma + Sigma^z`` both denominators are bounded by
        the particle's largest feature (co)variance plus the measurement's. Lines are tested on the
        angle (``cos(alpha_z - alpha) > cos(bound)``, no wrapping), corners on the distance. Every
        triple left out has a distance of at least the new-feature gate, so it can neither be
        paired (the individual gate is narrower) nor stop a measurement from starting a feature:
        the result equals the dense computation over all triples.
        """
        gate = self._gate_new * 1.001  # a margin against rounding: extra triples cost only time
        valid = fm.valid
        if fm.angular:
            var = np.where(valid, fm.cov[..., 0, 0], 0.0).max(axis=1, initial=0.0)  # (M,)
            bound = np.sqrt(gate * (var[:, None] + mcov[..., 0, 0]))  # (M, k)
            thr = np.where(bound >= np.pi, -2.0, np.cos(np.minimum(bound, np.pi)))
            ca, sa = np.cos(fm.mean[..., 0]), np.sin(fm.mean[..., 0])
            cz, sz = np.cos(meas[..., 0]), np.sin(meas[..., 0])
            close = cz[:, :, None] * ca[:, None, :] + sz[:, :, None] * sa[:, None, :] > thr[..., None]
            close &= valid[:, None, :]
            pm, pk, pn = np.nonzero(close)
            # Then the distance coordinate of the survivors (the same bound on v_1^2 / Z_11; the
            # residual of r is not wrapped).
            var_r = np.where(valid, fm.cov[..., 1, 1], 0.0).max(axis=1, initial=0.0)
            dr = meas[pm, pk, 1] - fm.mean[pm, pn, 1]
            ok = dr * dr < gate * (var_r[pm] + mcov[pm, pk, 1, 1])
            return pm[ok], pk[ok], pn[ok]
        lam = np.where(valid, _lambda_max2(fm.cov), 0.0).max(axis=1, initial=0.0)
        bound = gate * (lam[:, None] + _lambda_max2(mcov))  # (M, k)
        dx = meas[:, :, None, 0] - fm.mean[:, None, :, 0]
        dy = meas[:, :, None, 1] - fm.mean[:, None, :, 1]
        close = dx * dx + dy * dy < bound[..., None]
        close &= valid[:, None, :]
        cm, ck, cn = np.nonzero(close)
        return cm, ck, cn

    def _associate(self, d: FloatArray) -> IntArray:
        """:meth:`_associate_sparse` on a dense ``(M, k, N)`` distance array (infinite: no pair).

        Returns:
            ``(M, k)`` the feature paired with each measurement, -1 unpaired.
        """
        m_part, k, _ = d.shape
        pm, pk, pn = np.nonzero(np.isfinite(d))
        pair = self._associate_sparse(m_part, k, pm, pk, pn, d[pm, pk, pn])
        return np.where(pair >= 0, pn[np.maximum(pair, 0)], -1)

    def _associate_sparse(
        self, m_part: int, k: int, pm: IntArray, pk: IntArray, pn: IntArray, d: FloatArray
    ) -> IntArray:
        """JCBB per particle on sparse distances; unambiguous particles in one vectorised step.

        Args:
            m_part: Number of particles.
            k: Number of measurements.
            pm, pk, pn: ``(t,)`` particle, measurement and feature of each computed distance.
            d: ``(t,)`` the distances (pairs not listed are incompatible).

        Returns:
            ``(M, k)`` index into the ``t`` entries of each measurement's pairing, -1 unpaired.

        A particle is unambiguous when each measurement has at most one individually compatible
        feature and each feature at most one measurement. Then JCBB's answer (the most pairings
        whose summed distance passes the joint gate, the lowest sum among those) is exactly the
        largest ``p`` such that the ``p`` smallest distances pass ``chi2(2 p)``: for any ``p``
        those ``p`` have the smallest sum of all size-``p`` subsets.
        """
        pair = np.full((m_part, k), -1, dtype=np.intp)
        c = np.flatnonzero(d < self._gate)
        if len(c) == 0:
            return pair
        cm, ck, cn, cd = pm[c], pk[c], pn[c], d[c]
        per_meas = np.bincount(cm * k + ck, minlength=m_part * k).reshape(m_part, k)
        n_feat = int(cn.max()) + 1
        per_feat = np.bincount(cm * n_feat + cn, minlength=m_part * n_feat).reshape(m_part, n_feat)
        simple = (per_meas.max(axis=1) <= 1) & (per_feat.max(axis=1) <= 1)
        one = simple[cm]
        direct = np.full((m_part, k), -1, dtype=np.intp)
        dist = np.full((m_part, k), np.inf)
        direct[cm[one], ck[one]] = c[one]
        dist[cm[one], ck[one]] = cd[one]
        order = np.argsort(dist, axis=1)
        cums = np.cumsum(np.take_along_axis(dist, order, axis=1), axis=1)  # (M, k), inf past the pairs
        passes = cums < _chi2_table(2, k, self.config.confidence)[1:]
        # Largest p with the p smallest passing (passes is not monotone in p in general).
        p_best = np.where(passes.any(axis=1), k - np.argmax(passes[:, ::-1], axis=1), 0)
        keep = np.arange(k)[None, :] < p_best[:, None]  # in sorted order
        np.put_along_axis(pair, order, np.where(keep, np.take_along_axis(direct, order, axis=1), -1), axis=1)
        # Ambiguous particles: JCBB over each one's candidate lists (in increasing distance).
        hard = ~one
        if hard.any():
            hs = np.lexsort((cd[hard], ck[hard], cm[hard]))
            hm, hk, hn, hd, he = cm[hard][hs], ck[hard][hs], cn[hard][hs], cd[hard][hs], c[hard][hs]
            group = hm * k + hk  # one candidate list per (particle, measurement), in order
            cut = np.flatnonzero(np.diff(group)) + 1
            starts, ends = np.r_[0, cut], np.r_[cut, len(group)]
            g_m, g_k = hm[starts].tolist(), hk[starts].tolist()
            hn_l, hd_l = hn.tolist(), hd.tolist()
            gates = joint_gates(2, k, self.config.confidence)
            chosen = np.full((m_part, k), -1, dtype=np.intp)
            cands: list[list[tuple[int, float]]] = [[] for _ in range(k)]
            for g, (a, b) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
                cands[g_k[g]] = list(zip(hn_l[a:b], hd_l[a:b], strict=True))
                if g + 1 == len(g_m) or g_m[g + 1] != g_m[g]:  # the particle's last list
                    chosen[g_m[g]] = jcbb_sum(cands, gates)[0]
                    cands = [[] for _ in range(k)]
            # The entry of each chosen (particle, measurement, feature), found by its key.
            key = group * n_feat + hn
            rank = np.argsort(key, kind="stable")
            sm, sk = np.nonzero(chosen >= 0)
            want = (sm * k + sk) * n_feat + chosen[sm, sk]
            pair[sm, sk] = he[rank[np.searchsorted(key[rank], want)]]
        return pair

    def _resample(self) -> None:
        """Low-variance (systematic) resampling of particles and their maps."""
        m = self.config.particles
        w = np.exp(self.log_weights)
        positions = (self._rng.random() + np.arange(m)) / m
        index = np.minimum(np.searchsorted(np.cumsum(w), positions), m - 1).astype(np.intp)
        self.poses = self.poses[index]
        self.lines.take(index)
        self.corners.take(index)
        self.log_weights = np.full(m, -np.log(m))
        self._parents[-1] = self._parents[-1][index]
        self._history[-1] = self._history[-1][index]
        self.resamples += 1

    def merge_duplicates(self) -> int:
        """Map management (section 8.4): prune stale features, fuse duplicates that pass the gate.

        Returns:
            The number of features fused away over all particles by this call (pruned ones are
            counted in :attr:`pruned`).
        """
        removed = 0
        model = {
            id(self.lines): np.diag(np.square(self.config.line_sigma)),
            id(self.corners): np.eye(2) * self.config.corner_sigma**2,
        }
        for fm in (self.lines, self.corners):
            if self.config.prune_after:
                # Features seen once and not again within prune_after scans: clutter, or a
                # measurement taken from a badly placed particle.
                stale = fm.valid & (fm.hits < 2) & (fm.born < self.scans - self.config.prune_after)
                fm.valid &= ~stale
                self.pruned += int(stale.sum())
            fm.compact()
            n = fm.mean.shape[1]
            # Only features created since the last merge can be new duplicates: compare those
            # (K of them at most per particle) with all the particle's features.
            fresh = fm.valid & (fm.born >= self._last_merge)
            k = int(fresh.sum(axis=1).max(initial=0))
            if n < 2 or k == 0:
                continue
            rows = np.argsort(~fresh, axis=1, kind="stable")[:, :k]  # (M, K) feature indices
            row_ok = np.take_along_axis(fresh, rows, axis=1)
            mr = np.take_along_axis(fm.mean, rows[..., None], axis=1)
            cr = np.take_along_axis(fm.cov, rows[..., None, None], axis=1)
            v = fm.residual(mr[:, :, None, :], fm.mean[:, None, :, :])  # (M, K, n, 2)
            # As for a measurement against a feature: both covariances plus the model error.
            d, _ = _quad2(v, cr[:, :, None] + fm.cov[:, None, :] + model[id(fm)])
            earlier = np.arange(n)[None, None, :] < rows[:, :, None]
            close = row_ok[:, :, None] & fm.valid[:, None, :] & earlier & (d < self._gate_merge)
            # Each fresh feature b joins the first earlier feature a it is close to, unless a
            # itself leaves this round (chains wait for the next round).
            has = close.any(axis=2)
            pm, pk = np.nonzero(has)
            pb = rows[pm, pk]
            pa = np.argmax(close, axis=2)[pm, pk]
            leaving = np.zeros_like(fm.valid)
            leaving[pm, pb] = True
            keep = ~leaving[pm, pa]
            pm, pb, pa = pm[keep], pb[keep], pa[keep]
            if len(pm) == 0:
                continue
            # Information-form fusion of all b into their a (the b unwrapped next to a).
            info = _inv2(fm.cov)[0]
            info_sum = info.copy()
            vec = np.einsum("mnij,mnj->mni", info, fm.mean)
            mb = fm.mean[pm, pa] + fm.residual(fm.mean[pm, pb], fm.mean[pm, pa])
            np.add.at(info_sum, (pm, pa), info[pm, pb])
            np.add.at(vec, (pm, pa), np.einsum("kij,kj->ki", info[pm, pb], mb))
            ta = np.unique(pm * n + pa)
            tm, tn = ta // n, ta % n
            cov = _inv2(info_sum[tm, tn])[0]
            mean = np.einsum("kij,kj->ki", cov, vec[tm, tn])
            if fm.angular:
                mean[:, 0] = wrap_angles(mean[:, 0])
            fm.mean[tm, tn], fm.cov[tm, tn] = mean, 0.5 * (cov + np.swapaxes(cov, -1, -2))
            np.add.at(fm.hits, (pm, pa), fm.hits[pm, pb])
            fm.born[pm, pa] = np.minimum(fm.born[pm, pa], fm.born[pm, pb])
            fm.valid[pm, pb] = False
            removed += len(pm)
            fm.compact()
        self.merged += removed
        self._last_merge = self.scans
        return removed


_CHI2_CACHE: dict[tuple[int, int, float], FloatArray] = {}


def _chi2_table(dof: int, most: int, confidence: float) -> FloatArray:
    """Joint gates ``chi2(dof * p)`` for ``p = 0 .. most`` (entry 0 is infinite)."""
    key = (dof, most, confidence)
    if key not in _CHI2_CACHE:
        _CHI2_CACHE[key] = np.array([np.inf] + [chi2_gate(dof * p, confidence) for p in range(1, most + 1)])
    return _CHI2_CACHE[key]


def _logsumexp(a: FloatArray) -> float:
    top = float(np.max(a))
    return top + float(np.log(np.sum(np.exp(a - top))))


__all__ = [
    "FastSlam",
    "FastSlamConfig",
    "FeatureFrame",
    "corner_motion",
    "corners_to_world",
    "frame_from_features",
    "fused_motion",
    "line_motion",
    "lines_to_world",
]
