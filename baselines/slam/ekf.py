"""KF, EKF and UKF SLAM with point (corner) landmarks in 2-D (thesis section 8.2, (8.15)-(8.21)).

State ``x = (s, l_1, ..., l_N)``: the robot pose ``s = (x, y, theta)`` [m, m, rad] (the linear KF
keeps only ``(x, y)``) followed by landmark positions ``l_j = (x_j, y_j)`` [m] in the world frame,
with one joint covariance ``P`` (8.11)-(8.14). The thesis's names: ``mu`` is :attr:`x`, ``Sigma`` is
:attr:`P`, ``Q`` the motion noise, ``R`` the measurement noise, ``G``/``H`` the Jacobians (8.17).

Models:

* motion (odometry): ``u = (dx, dy, dtheta)`` in the robot frame at the start of the step,
  ``s' = (p + R(theta) (dx, dy), theta + dtheta)`` with zero-mean noise of covariance ``Q`` on ``u``;
* observation: a landmark in Cartesian robot-frame coordinates, ``z = R(theta)^T (l - p)`` [m],
  which is how the thesis's corners are extracted from a scan (section 8.3.2); noise ``R``.

:class:`KfSlam` is the linear case (8.15): with the heading known (from an IMU) both models are
linear in ``(p, l)``: ``p' = p + B u`` with ``B = R(theta)`` and ``z = C x`` with
``C = R(theta)^T [-I, ..., I, ...]``. :class:`EkfSlam` linearises them (8.16)-(8.17).
:class:`UkfSlam` propagates sigma points (8.18)-(8.21): the points and weights are filterpy's
``MerweScaledSigmaPoints`` (the scaled symmetric set of (8.18)-(8.19)); the filter loop is written
here because filterpy's filters fix the state dimension at construction while a SLAM state grows
with every new landmark.

Data association per update is ``"known"`` (landmark labels given), ``"nn"`` (individual
compatibility nearest neighbour) or ``"jcbb"`` (:func:`baselines.slam.association.jcbb`).
Measurements left unpaired start new landmarks only when they are outside a wider gate
(``new_landmark_confidence``, default 0.9999) of every existing landmark, so an ambiguous
measurement is dropped rather than duplicated.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints
from numpy.typing import ArrayLike, NDArray

from baselines.geometry import wrap_angles
from baselines.slam.association import (
    CONFIDENCE,
    Hypothesis,
    chi2_gate,
    jcbb,
    mahalanobis_sq,
    nearest_neighbour,
)
from baselines.slam.geometry import rotation

FloatArray = NDArray[np.float64]
Association = Literal["known", "nn", "jcbb"]


@dataclass(frozen=True)
class SlamNoise:
    """Noise of the odometry and the landmark observations.

    Attributes:
        odometry_std: ``(3,)`` standard deviations of ``(dx, dy, dtheta)`` per step [m, m, rad].
        observation_std: Standard deviation of each Cartesian landmark coordinate [m].
    """

    odometry_std: tuple[float, float, float] = (0.02, 0.02, np.deg2rad(1.0))
    observation_std: float = 0.05

    def __post_init__(self) -> None:
        if len(self.odometry_std) != 3 or min(self.odometry_std) <= 0.0:
            raise ValueError(f"odometry_std must be three positive numbers, got {self.odometry_std}")
        if self.observation_std <= 0.0:
            raise ValueError(f"observation_std must be positive, got {self.observation_std}")

    @property
    def Q(self) -> FloatArray:
        """``(3, 3)`` odometry noise covariance on ``(dx, dy, dtheta)``."""
        return np.diag(np.square(self.odometry_std))

    @property
    def R(self) -> FloatArray:
        """``(2, 2)`` observation noise covariance."""
        return np.eye(2) * self.observation_std**2


def _as_observations(z: ArrayLike, R: ArrayLike | None, default: FloatArray) -> tuple[FloatArray, FloatArray]:
    obs = np.asarray(z, dtype=float).reshape(-1, 2) if np.size(z) else np.zeros((0, 2))
    if R is None:
        cov = np.broadcast_to(default, (len(obs), 2, 2)).copy()
    else:
        cov = np.asarray(R, dtype=float)
        cov = np.broadcast_to(cov, (len(obs), 2, 2)).copy() if cov.shape == (2, 2) else cov
    if cov.shape != (len(obs), 2, 2):
        raise ValueError(f"R must have shape (2, 2) or {(len(obs), 2, 2)}, got {cov.shape}")
    return obs, cov


@dataclass
class _Base:
    """Shared state handling: landmark bookkeeping, association and the batch Kalman update."""

    noise: SlamNoise = field(default_factory=SlamNoise)
    association: Association = "jcbb"
    confidence: float = CONFIDENCE
    new_landmark_confidence: float = 0.9999
    x: FloatArray = field(init=False)
    P: FloatArray = field(init=False)
    labels: list[object] = field(init=False, default_factory=list)

    pose_dim = 3

    def __post_init__(self) -> None:
        if self.association not in ("known", "nn", "jcbb"):
            raise ValueError(f"association must be 'known', 'nn' or 'jcbb', got {self.association!r}")

    @property
    def n_landmarks(self) -> int:
        """Number of landmarks in the state."""
        return (len(self.x) - self.pose_dim) // 2

    @property
    def landmarks(self) -> FloatArray:
        """``(N, 2)`` landmark position estimates [m]."""
        return self.x[self.pose_dim :].reshape(-1, 2).copy()

    def landmark_cov(self, j: int) -> FloatArray:
        """``(2, 2)`` covariance of landmark ``j`` [m^2]."""
        a = self.pose_dim + 2 * j
        return self.P[a : a + 2, a : a + 2].copy()

    # --- models, specialised by the subclasses -------------------------------------------
    def _heading(self) -> float:
        raise NotImplementedError

    def _predict_obs(self, x: FloatArray, j: int) -> FloatArray:
        """``h_j(x)``: the Cartesian robot-frame observation of landmark ``j``."""
        a = self.pose_dim + 2 * j
        th = self._heading() if self.pose_dim == 2 else float(x[2])
        return rotation(th).T @ (x[a : a + 2] - x[:2])

    def _obs_jacobian(self, j: int) -> FloatArray:
        """``H_j``: Jacobian of ``h_j`` w.r.t. the full state, shape ``(2, len(x))``."""
        x = self.x
        a = self.pose_dim + 2 * j
        th = self._heading() if self.pose_dim == 2 else float(x[2])
        rt = rotation(th).T
        h = np.zeros((2, len(x)))
        h[:, 0:2] = -rt
        if self.pose_dim == 3:
            c, s = np.cos(th), np.sin(th)
            d = x[a : a + 2] - x[:2]
            h[:, 2] = np.array([[-s, c], [-c, -s]]) @ d
        h[:, a : a + 2] = rt
        return h

    # --- association -------------------------------------------------------------------
    def _all_predictions(self, obs: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Innovations ``(m, N, 2)``, ``H P H^T`` ``(N, 2, N, 2)`` and stacked ``H`` ``(2N, n)``.

        The dense form, O(N^3): the filters use :meth:`_predictions`; this is its check.
        """
        n_l = self.n_landmarks
        if n_l == 0:
            return np.zeros((len(obs), 0, 2)), np.zeros((0, 2, 0, 2)), np.zeros((0, len(self.x)))
        h_all = np.vstack([self._obs_jacobian(j) for j in range(n_l)])
        zhat = np.array([self._predict_obs(self.x, j) for j in range(n_l)])
        cov = (h_all @ self.P @ h_all.T).reshape(n_l, 2, n_l, 2)
        return obs[:, None, :] - zhat[None, :, :], cov, h_all

    def _pose_blocks(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The Jacobian blocks of every ``h_j``: ``A`` ``(N, 2, p)`` on the pose, ``B`` ``(2, 2)``.

        ``H_j`` is ``A_j`` on the pose columns, ``B = R(theta)^T`` (the same for every landmark) on
        landmark ``j``'s and zero elsewhere; also returns the predictions ``h_j(x)`` ``(N, 2)``.
        """
        p = self.pose_dim
        th = self._heading() if p == 2 else float(self.x[2])
        rt = rotation(th).T
        d = self.x[p:].reshape(-1, 2) - self.x[:2]
        a = np.zeros((len(d), 2, p))
        a[:, :, 0:2] = -rt
        if p == 3:
            c, s = np.cos(th), np.sin(th)
            a[:, :, 2] = d @ np.array([[-s, c], [-c, -s]]).T
        return a, rt, d @ rt.T

    def _predictions(
        self, subset: NDArray[np.intp] | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Predicted observations and the blocks of ``H P H^T`` without forming ``H`` densely.

        ``(H P H^T)_jk = A_j P_ss A_k^T + A_j P_sk B^T + B P_js A_k^T + B P_jk B^T`` with ``s`` the
        pose and ``j, k`` landmarks: O(N) for the diagonal blocks of all landmarks and O(K^2) for
        the full covariance of a subset of ``K``, instead of the O(N^3) of ``H P H^T``.

        Args:
            subset: Landmark indices whose full joint covariance is wanted, or ``None``.

        Returns:
            ``(zhat (N, 2), diagonal blocks (N, 2, 2), joint (K, 2, K, 2))`` (joint empty without
            a subset).
        """
        p = self.pose_dim
        n_l = self.n_landmarks
        a, b, zhat = self._pose_blocks()
        pss = self.P[:p, :p]
        psl = self.P[:p, p:].reshape(p, n_l, 2).transpose(1, 0, 2)  # (N, p, 2): P_s,l_j
        lj = np.arange(n_l)
        idx = p + 2 * lj
        pll = np.empty((n_l, 2, 2))
        pll[:, 0, 0] = self.P[idx, idx]
        pll[:, 0, 1] = self.P[idx, idx + 1]
        pll[:, 1, 0] = self.P[idx + 1, idx]
        pll[:, 1, 1] = self.P[idx + 1, idx + 1]
        cross = a @ psl @ b.T  # (N, 2, 2): A_j P_sj B^T
        diag = a @ pss @ a.transpose(0, 2, 1) + cross + cross.transpose(0, 2, 1) + b @ pll @ b.T
        if subset is None or len(subset) == 0:
            return zhat, diag, np.zeros((0, 2, 0, 2))
        sub = np.asarray(subset, dtype=np.intp)
        k = len(sub)
        asub = a[sub]  # (K, 2, p)
        ps_sub = psl[sub]  # (K, p, 2)
        cols = (p + 2 * sub[:, None] + np.arange(2)[None, :]).reshape(-1)
        pll_sub = self.P[np.ix_(cols, cols)].reshape(k, 2, k, 2)
        t1 = np.einsum("jap,pq,kbq->jakb", asub, pss, asub)
        t2 = np.einsum("jap,kpc,bc->jakb", asub, ps_sub, b)  # A_j P_s,k B^T
        t3 = t2.transpose(2, 3, 0, 1)  # B P_j,s A_k^T
        t4 = np.einsum("ac,jckd,bd->jakb", b, pll_sub, b)
        return zhat, diag, t1 + t2 + t3 + t4

    def _distances(self, obs: FloatArray, cov: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Innovations ``(m, N, 2)``, individual distances ``(m, N)`` and predictions ``(N, 2)``."""
        zhat, diag, _ = self._predictions()
        innov = obs[:, None, :] - zhat[None, :, :]
        d = mahalanobis_sq(innov, diag[None, :, :, :] + cov[:, None, :, :])
        return innov, d, zhat

    def _jcbb(self, innov: FloatArray, d: FloatArray, cov: FloatArray) -> Hypothesis:
        """JCBB over the landmarks individually compatible with some observation.

        A landmark outside every observation's individual gate is never paired by JCBB, so it is
        left out before the joint covariance is formed; the answer is the same.
        """
        m = len(innov)
        pairs = np.full(m, -1, dtype=np.intp)
        if d.shape[1] == 0:
            return Hypothesis(pairs, 0.0)
        sub = np.flatnonzero((d < chi2_gate(2, self.confidence)).any(axis=0))
        if len(sub) == 0:
            return Hypothesis(pairs, 0.0)
        _, _, joint = self._predictions(sub)
        hyp = jcbb(innov[:, sub], joint, cov, self.confidence)
        pairs[hyp.pairs >= 0] = sub[hyp.pairs[hyp.pairs >= 0]]
        return Hypothesis(pairs, hyp.distance)

    def associate(self, z: ArrayLike, R: ArrayLike | None = None) -> Hypothesis:
        """Pair observations with landmarks by nearest neighbour or JCBB (the configured method).

        Args:
            z: ``(m, 2)`` Cartesian robot-frame observations [m].
            R: ``(2, 2)`` or ``(m, 2, 2)`` observation covariances (default: the configured noise).

        Returns:
            The association hypothesis (``pairs[i] == -1`` for an unpaired observation).
        """
        obs, cov = _as_observations(z, R, self.noise.R)
        innov, d, _ = self._distances(obs, cov)
        if self.association == "nn":
            return nearest_neighbour(d, 2, self.confidence)
        return self._jcbb(innov, d, cov)

    def update(
        self, z: ArrayLike, R: ArrayLike | None = None, labels: Sequence[object] | None = None
    ) -> NDArray[np.intp]:
        """Correct the state with one frame of landmark observations; add new landmarks.

        Args:
            z: ``(m, 2)`` Cartesian robot-frame observations [m].
            R: ``(2, 2)`` or ``(m, 2, 2)`` observation covariances (default: the configured noise).
            labels: With ``association="known"``, one hashable label per observation; a label
                not seen before starts a landmark. Ignored otherwise.

        Returns:
            ``(m,)`` landmark index each observation was used for (``-1``: dropped as ambiguous).
        """
        obs, cov = _as_observations(z, R, self.noise.R)
        m = len(obs)
        out = np.full(m, -1, dtype=np.intp)
        if m == 0:
            return out
        if self.association == "known":
            if labels is None or len(labels) != m:
                raise ValueError("association='known' needs one label per observation")
            index = {lab: j for j, lab in enumerate(self.labels)}
            pairs = np.array([index.get(lab, -1) for lab in labels], dtype=np.intp)
            new = [i for i in range(m) if pairs[i] < 0]
        else:
            innov, d, _ = self._distances(obs, cov)
            hyp = (
                nearest_neighbour(d, 2, self.confidence)
                if self.association == "nn"
                else self._jcbb(innov, d, cov)
            )
            pairs = hyp.pairs
            gate = chi2_gate(2, self.new_landmark_confidence)
            new = [i for i in range(m) if pairs[i] < 0 and (d.shape[1] == 0 or d[i].min() >= gate)]
        matched = np.flatnonzero(pairs >= 0)
        if len(matched):
            self._correct(obs[matched], cov[matched], pairs[matched])
            out[matched] = pairs[matched]
        for i in new:
            out[i] = self._add_landmark(obs[i], cov[i])
            self.labels.append(labels[i] if labels is not None else self.n_landmarks - 1)
        return out

    def _correct(self, obs: FloatArray, cov: FloatArray, idx: NDArray[np.intp]) -> None:
        """Batch Kalman update with stacked observations (steps 4-6 of the KF/EKF tables)."""
        h = np.vstack([self._obs_jacobian(int(j)) for j in idx])
        zhat = np.concatenate([self._predict_obs(self.x, int(j)) for j in idx])
        r = np.zeros((2 * len(idx), 2 * len(idx)))
        for a in range(len(idx)):
            r[2 * a : 2 * a + 2, 2 * a : 2 * a + 2] = cov[a]
        pht = self.P @ h.T
        s = h @ pht + r  # innovation covariance H P H^T + R
        k = np.linalg.solve(s, pht.T).T  # K = P H^T S^-1 (step 4)
        self.x = self.x + k @ (obs.reshape(-1) - zhat)  # step 5
        if self.pose_dim == 3:
            self.x[2] = float(wrap_angles(self.x[2]))
        self.P = self.P - k @ pht.T  # step 6: (I - K H) P = P - K (P H^T)^T
        self.P = 0.5 * (self.P + self.P.T)

    def _add_landmark(self, z: FloatArray, r: FloatArray) -> int:
        """Augment the state with ``l = p + R(theta) z`` and its linearised covariance."""
        n = len(self.x)
        th = self._heading() if self.pose_dim == 2 else float(self.x[2])
        rot = rotation(th)
        l_new = self.x[:2] + rot @ z
        g = np.zeros((2, n))  # Jacobian of l w.r.t. the state
        g[:, 0:2] = np.eye(2)
        if self.pose_dim == 3:
            c, s = np.cos(th), np.sin(th)
            g[:, 2] = np.array([[-s, -c], [c, -s]]) @ z
        p_lx = g @ self.P
        p_ll = p_lx @ g.T + rot @ r @ rot.T
        self.x = np.concatenate([self.x, l_new])
        self.P = np.block([[self.P, p_lx.T], [p_lx, p_ll]])
        return self.n_landmarks - 1


@dataclass
class KfSlam(_Base):
    """Linear Kalman filter SLAM (8.15): heading known, state ``(x, y, l_1, ..., l_N)``.

    Args:
        noise: Odometry and observation noise (the heading component of the odometry noise is
            unused: the heading is given).
        association: ``"known"``, ``"nn"`` or ``"jcbb"``.
        confidence: Confidence of the chi-square gates.
        new_landmark_confidence: An unpaired observation starts a landmark only outside this gate.
        position: Initial position ``(x, y)`` [m], known exactly (it fixes the map frame).
        heading: Initial heading [rad].
    """

    position: tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    pose_dim = 2

    def __post_init__(self) -> None:
        super().__post_init__()
        self.x = np.array(self.position, dtype=float)
        self.P = np.zeros((2, 2))

    def _heading(self) -> float:
        return self.heading

    @property
    def pose(self) -> FloatArray:
        """``(3,)`` current pose estimate; the heading is the known one."""
        return np.array([self.x[0], self.x[1], self.heading])

    def predict(self, u: ArrayLike, heading: float | None = None) -> None:
        """Motion step ``x' = A x + B u`` (A = I), ``P' = A P A^T + B Q B^T`` (steps 2-3).

        Args:
            u: ``(2,)`` or ``(3,)`` robot-frame displacement ``(dx, dy[, dtheta])`` [m, m, rad].
            heading: Heading after the step [rad] (from the IMU); default: the previous heading
                plus ``dtheta`` when given, else unchanged. The displacement is rotated by the
                heading at the start of the step.
        """
        d = np.asarray(u, dtype=float).reshape(-1)
        if d.shape not in ((2,), (3,)):
            raise ValueError(f"u must have 2 or 3 elements, got {d.shape}")
        b = rotation(self.heading)  # B: robot frame -> world frame
        self.x[:2] = self.x[:2] + b @ d[:2]
        q = b @ self.noise.Q[:2, :2] @ b.T
        self.P[:2, :2] = self.P[:2, :2] + q
        if heading is not None:
            self.heading = float(heading)
        elif len(d) == 3:
            self.heading = float(wrap_angles(self.heading + d[2]))


@dataclass
class EkfSlam(_Base):
    """Extended Kalman filter SLAM (8.16)-(8.17) with Cartesian point observations.

    Args:
        noise: Odometry and observation noise.
        association: ``"known"``, ``"nn"`` or ``"jcbb"``.
        confidence: Confidence of the chi-square gates.
        new_landmark_confidence: An unpaired observation starts a landmark only outside this gate.
        initial_pose: ``(x, y, theta)`` [m, m, rad], known exactly (it fixes the map frame).
    """

    initial_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.x = np.array(self.initial_pose, dtype=float)
        self.P = np.zeros((3, 3))

    @property
    def pose(self) -> FloatArray:
        """``(3,)`` current pose estimate ``(x, y, theta)``."""
        return self.x[:3].copy()

    @property
    def pose_cov(self) -> FloatArray:
        """``(3, 3)`` pose covariance."""
        return self.P[:3, :3].copy()

    def predict(self, u: ArrayLike, Q: ArrayLike | None = None) -> None:
        """Motion step: ``mu' = g(u, mu)``, ``P' = G P G^T + V Q V^T`` (steps 2-3), O(N).

        Only the pose rows and columns of ``P`` change: the landmarks do not move.

        Args:
            u: ``(3,)`` odometry ``(dx, dy, dtheta)`` in the robot frame [m, m, rad].
            Q: ``(3, 3)`` covariance of ``u`` (default: the configured odometry noise).
        """
        d = np.asarray(u, dtype=float).reshape(-1)
        if d.shape != (3,):
            raise ValueError(f"u must have 3 elements (dx, dy, dtheta), got {d.shape}")
        q = self.noise.Q if Q is None else np.asarray(Q, dtype=float)
        th = float(self.x[2])
        c, s = np.cos(th), np.sin(th)
        g = np.array([[1.0, 0.0, -s * d[0] - c * d[1]], [0.0, 1.0, c * d[0] - s * d[1]], [0.0, 0.0, 1.0]])
        v = np.eye(3)
        v[:2, :2] = rotation(th)  # Jacobian of g w.r.t. u
        self.x[0] += c * d[0] - s * d[1]
        self.x[1] += s * d[0] + c * d[1]
        self.x[2] = float(wrap_angles(th + d[2]))
        self.P[:3, :] = g @ self.P[:3, :]
        self.P[:, :3] = self.P[:, :3] @ g.T
        self.P[:3, :3] += v @ q @ v.T

    def _heading(self) -> float:
        return float(self.x[2])


@dataclass
class UkfSlam(EkfSlam):
    """Unscented Kalman filter SLAM (8.18)-(8.21) over the whole state.

    The sigma points and weights are filterpy's ``MerweScaledSigmaPoints`` (alpha, beta, kappa of
    (8.19)); prediction and correction follow the thesis's 14-step table, with the motion noise
    added in the world frame as ``V Q V^T`` (step 5) and the observation noise as ``R`` (step 9).
    New landmarks are initialised as in :class:`EkfSlam` (linearised), then refined by the filter.

    Args:
        noise: Odometry and observation noise.
        association: ``"known"``, ``"nn"`` or ``"jcbb"`` (association linearises the observation
            model at the mean, as in the EKF).
        confidence: Confidence of the chi-square gates.
        new_landmark_confidence: An unpaired observation starts a landmark only outside this gate.
        initial_pose: ``(x, y, theta)`` [m, m, rad].
        alpha: Sigma-point spread, in (0, 1].
        beta: Prior-distribution parameter (2 is optimal for a Gaussian).
        kappa: Secondary scaling, at least 0.
    """

    alpha: float = 0.5
    beta: float = 2.0
    kappa: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 < self.alpha <= 1.0 or self.kappa < 0.0:
            raise ValueError(f"need alpha in (0, 1] and kappa >= 0, got {self.alpha}, {self.kappa}")

    def _sigmas(self, x: FloatArray, P: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        pts = MerweScaledSigmaPoints(len(x), self.alpha, self.beta, self.kappa, subtract=_residual)
        # A tiny jitter keeps the Cholesky factor defined when P is exactly singular (t = 0).
        jitter = 1e-12 * np.eye(len(x))
        return pts.sigma_points(x, P + jitter), pts.Wm, pts.Wc

    def predict(self, u: ArrayLike, Q: ArrayLike | None = None) -> None:
        """Unscented motion step (steps 2-5): sigma points through ``g``, weighted mean and covariance.

        Args:
            u: ``(3,)`` odometry ``(dx, dy, dtheta)`` in the robot frame [m, m, rad].
            Q: ``(3, 3)`` covariance of ``u`` (default: the configured odometry noise).
        """
        d = np.asarray(u, dtype=float).reshape(-1)
        if d.shape != (3,):
            raise ValueError(f"u must have 3 elements (dx, dy, dtheta), got {d.shape}")
        q = self.noise.Q if Q is None else np.asarray(Q, dtype=float)
        chi, wm, wc = self._sigmas(self.x, self.P)
        c, s = np.cos(chi[:, 2]), np.sin(chi[:, 2])
        moved = chi.copy()  # step 3: g(u, chi)
        moved[:, 0] += c * d[0] - s * d[1]
        moved[:, 1] += s * d[0] + c * d[1]
        moved[:, 2] += d[2]
        mean = _weighted_mean(moved, wm)  # step 4, (8.20)
        dev = moved - mean
        dev[:, 2] = wrap_angles(dev[:, 2])
        p_new = (wc[:, None] * dev).T @ dev  # step 5, (8.21)
        v = np.eye(3)
        v[:2, :2] = rotation(float(mean[2]))
        p_new[:3, :3] += v @ q @ v.T
        self.x, self.P = mean, 0.5 * (p_new + p_new.T)

    def _correct(self, obs: FloatArray, cov: FloatArray, idx: NDArray[np.intp]) -> None:
        """Unscented correction (steps 6-13) with all paired observations stacked."""
        chi, wm, wc = self._sigmas(self.x, self.P)  # step 6
        c, s = np.cos(chi[:, 2]), np.sin(chi[:, 2])
        zs = []
        for j in idx:  # step 7: Z = h(chi), R(theta)^T (l - p) per sigma point
            a = 3 + 2 * int(j)
            dx, dy = chi[:, a] - chi[:, 0], chi[:, a + 1] - chi[:, 1]
            zs.append(np.stack([c * dx + s * dy, -s * dx + c * dy], axis=1))
        zsig = np.concatenate(zs, axis=1)  # (2n+1, 2k)
        zhat = wm @ zsig  # step 8
        dz = zsig - zhat
        r = np.zeros((2 * len(idx), 2 * len(idx)))
        for a in range(len(idx)):
            r[2 * a : 2 * a + 2, 2 * a : 2 * a + 2] = cov[a]
        s_mat = (wc[:, None] * dz).T @ dz + r  # step 9
        dx_ = chi - self.x
        dx_[:, 2] = wrap_angles(dx_[:, 2])
        pxz = (wc[:, None] * dx_).T @ dz  # step 10
        k = np.linalg.solve(s_mat, pxz.T).T  # step 11
        self.x = self.x + k @ (obs.reshape(-1) - zhat)  # step 12
        self.x[2] = float(wrap_angles(self.x[2]))
        self.P = self.P - k @ s_mat @ k.T  # step 13
        self.P = 0.5 * (self.P + self.P.T)


def _residual(a: FloatArray, b: FloatArray) -> FloatArray:
    out = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    out[2] = float(wrap_angles(out[2]))
    return out


def _weighted_mean(points: FloatArray, wm: FloatArray) -> FloatArray:
    """Weighted mean of state sigma points, the heading averaged on the circle."""
    mean = wm @ points
    mean[2] = np.arctan2(wm @ np.sin(points[:, 2]), wm @ np.cos(points[:, 2]))
    return np.asarray(mean, dtype=float)
