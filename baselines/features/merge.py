"""Merging collinear line features by Mahalanobis distance (thesis section 8.3.2, "line merging").

Two line estimates ``(alpha_1, r_1)`` and ``(alpha_2, r_2)`` with covariances ``C_1`` and
``C_2`` (eq. (8.24)) describe the same line if their difference
``d = (wrap(alpha_2 - alpha_1), r_2 - r_1)`` passes the chi-square gate

    D^2 = d^T (C_1 + C_2 + Q)^-1 d  <  chi2_2(p)

where ``Q = diag(sigma_alpha^2, sigma_r^2)`` is an optional model-error term (real walls are
not perfectly straight; a scan is not taken at one instant). The two are fused in information
form, ``C = (C_1^-1 + C_2^-1)^-1`` and ``mu = C (C_1^-1 mu_1 + C_2^-1 mu_2)``, the first-order
combination of independent estimates. :func:`merge_groups` applies this greedily across a whole
scan (not only to neighbouring segments), so that the two halves of a wall broken by a door,
a dropout or an object in front of it become one line.

Lines use the polar form ``x cos(alpha) + y sin(alpha) = r`` with ``r >= 0``; see
:mod:`baselines.features.lines`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from baselines.geometry import wrap_angle, wrap_angles

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Default gate: the 99.9 % quantile of the chi-square distribution with 2 degrees of freedom.
DEFAULT_MERGE_GATE: float = float(chi2.ppf(0.999, 2))


def line_difference(mu_1: ArrayLike, mu_2: ArrayLike) -> FloatArray:
    """Difference ``(wrap(alpha_2 - alpha_1), r_2 - r_1)`` of polar lines, shape ``(..., 2)``.

    Args:
        mu_1: ``(alpha, r)`` [rad, m], shape ``(..., 2)``.
        mu_2: ``(alpha, r)`` [rad, m], broadcastable against ``mu_1``.
    """
    a = np.asarray(mu_1, dtype=np.float64)
    b = np.asarray(mu_2, dtype=np.float64)
    d = b - a
    d[..., 0] = wrap_angles(d[..., 0])
    return d


def line_mahalanobis(
    mu_1: ArrayLike,
    cov_1: ArrayLike,
    mu_2: ArrayLike,
    cov_2: ArrayLike,
    model_sigma: tuple[float, float] = (0.0, 0.0),
) -> FloatArray:
    """Squared Mahalanobis distance between polar lines (section 8.3.2), broadcasting.

    Args:
        mu_1: ``(alpha, r)`` [rad, m], shape ``(..., 2)``.
        cov_1: Covariance of ``mu_1`` (eq. (8.24)), shape ``(..., 2, 2)``.
        mu_2: As ``mu_1`` for the second line.
        cov_2: As ``cov_1`` for the second line.
        model_sigma: ``(sigma_alpha [rad], sigma_r [m])`` of the model-error term ``Q``.

    Returns:
        ``D^2``, shape ``(...)``.
    """
    d = line_difference(mu_1, mu_2)
    s = np.asarray(cov_1, dtype=np.float64) + np.asarray(cov_2, dtype=np.float64)
    s = s + np.diag([model_sigma[0] ** 2, model_sigma[1] ** 2])
    det = s[..., 0, 0] * s[..., 1, 1] - s[..., 0, 1] * s[..., 1, 0]
    quad = (
        s[..., 1, 1] * d[..., 0] ** 2
        - 2.0 * s[..., 0, 1] * d[..., 0] * d[..., 1]
        + s[..., 0, 0] * d[..., 1] ** 2
    )
    return np.asarray(quad / det)


def fuse_lines(
    mu_1: ArrayLike, cov_1: ArrayLike, mu_2: ArrayLike, cov_2: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Information-form fusion of two independent estimates of one polar line.

    Args:
        mu_1: ``(alpha, r)`` [rad, m], shape ``(2,)``.
        cov_1: Its covariance, shape ``(2, 2)``.
        mu_2: The second estimate, shape ``(2,)``.
        cov_2: Its covariance, shape ``(2, 2)``.

    Returns:
        ``(mu, cov)``: fused ``(alpha, r)`` with ``alpha`` wrapped to ``[-pi, pi)``, and its
        covariance ``(C_1^-1 + C_2^-1)^-1``.
    """
    m1 = np.asarray(mu_1, dtype=np.float64)
    i1 = np.linalg.inv(np.asarray(cov_1, dtype=np.float64))
    i2 = np.linalg.inv(np.asarray(cov_2, dtype=np.float64))
    m2 = m1 + line_difference(m1, mu_2)  # the second angle unwrapped next to the first
    cov = np.linalg.inv(i1 + i2)
    mu = cov @ (i1 @ m1 + i2 @ m2)
    mu[0] = float(wrap_angles(mu[0]))
    return mu, np.asarray(cov, dtype=np.float64)


def _extent(mu: tuple[float, float], ends: list[tuple[float, float]]) -> tuple[float, float]:
    """Interval of along-line coordinates ``t = -x sin(alpha) + y cos(alpha)`` of points [m]."""
    sa, ca = math.sin(mu[0]), math.cos(mu[0])
    t = [-x * sa + y * ca for x, y in ends]
    return min(t), max(t)


def merge_groups(
    params: ArrayLike,
    covariances: ArrayLike,
    end_points: ArrayLike,
    gate: float = DEFAULT_MERGE_GATE,
    model_sigma: tuple[float, float] = (0.0, 0.0),
    max_gap: float = math.inf,
) -> IntArray:
    """Group line estimates that describe one line, greedily by Mahalanobis distance.

    Candidate pairs are those whose :func:`line_mahalanobis` is below ``gate``, taken in
    increasing order of ``D^2``; a pair joins two groups if the groups' fused estimates
    (:func:`fuse_lines`) still pass the gate and, with a finite ``max_gap``, the gap between
    their extents along the fused line is at most ``max_gap``.

    Args:
        params: ``(alpha, r)`` of each line [rad, m], shape ``(m, 2)``.
        covariances: Their covariances, shape ``(m, 2, 2)``.
        end_points: End points of each line [m], shape ``(m, 2, 2)``.
        gate: Chi-square gate on ``D^2`` (2 degrees of freedom).
        model_sigma: ``(sigma_alpha [rad], sigma_r [m])`` added to the covariance sum.
        max_gap: Largest gap along the line between two merged pieces [m].

    Returns:
        Group label of each line, shape ``(m,)``, labels ``0 .. g-1`` numbered in order of
        each group's first line.

    Raises:
        ValueError: For inconsistent shapes or a non-positive gate.
    """
    mu = np.asarray(params, dtype=np.float64)
    cov = np.asarray(covariances, dtype=np.float64)
    ends = np.asarray(end_points, dtype=np.float64)
    m = mu.shape[0] if mu.ndim == 2 else -1
    if mu.shape != (m, 2) or cov.shape != (m, 2, 2) or ends.shape != (m, 2, 2):
        raise ValueError(
            f"merge_groups: need params (m, 2), covariances (m, 2, 2), end_points (m, 2, 2); "
            f"got {mu.shape}, {cov.shape}, {ends.shape}"
        )
    if not gate > 0.0:
        raise ValueError(f"merge_groups: gate must be > 0, got {gate}")
    parent = np.arange(m)
    if m < 2:
        return parent
    # Every pair i < j once, in row-major order.
    i_all, j_all = np.triu_indices(m, k=1)
    d2 = line_mahalanobis(mu[i_all], cov[i_all], mu[j_all], cov[j_all], model_sigma)
    close = d2 < gate
    i_idx, j_idx = i_all[close], j_all[close]
    group = list(range(m))  # the group (lowest member) of each line
    if i_idx.size:
        order = d2[close].argsort(kind="stable")
        qa, qr = model_sigma[0] ** 2, model_sigma[1] ** 2
        # Per group: (alpha, r), information matrix (a, b, c) = [[a, b], [b, c]], and end points.
        g_mu = [(float(p[0]), float(p[1])) for p in mu]
        g_cov = [(float(c[0, 0]), float(c[0, 1]), float(c[1, 1])) for c in cov]
        g_ends = [[(float(x), float(y)) for x, y in e] for e in ends.tolist()]
        for i, j in zip(i_idx[order].tolist(), j_idx[order].tolist(), strict=True):
            a, b = group[i], group[j]
            if a == b:
                continue
            (a1, r1), (a2, r2) = g_mu[a], g_mu[b]
            (p11, p12, p22), (q11, q12, q22) = g_cov[a], g_cov[b]
            da = wrap_angle(a2 - a1)
            dr = r2 - r1
            s11, s12, s22 = p11 + q11 + qa, p12 + q12, p22 + q22 + qr
            if (s22 * da * da - 2.0 * s12 * da * dr + s11 * dr * dr) / (s11 * s22 - s12 * s12) >= gate:
                continue
            # Information-form fusion (see fuse_lines), in scalars.
            d1, d2_ = p11 * p22 - p12 * p12, q11 * q22 - q12 * q12
            i1 = (p22 / d1, -p12 / d1, p11 / d1)
            i2 = (q22 / d2_, -q12 / d2_, q11 / d2_)
            f11, f12, f22 = i1[0] + i2[0], i1[1] + i2[1], i1[2] + i2[2]
            fd = f11 * f22 - f12 * f12
            c11, c12, c22 = f22 / fd, -f12 / fd, f11 / fd
            v1 = i1[0] * a1 + i1[1] * r1 + i2[0] * (a1 + da) + i2[1] * r2
            v2 = i1[1] * a1 + i1[2] * r1 + i2[1] * (a1 + da) + i2[2] * r2
            f_mu = (wrap_angle(c11 * v1 + c12 * v2), c12 * v1 + c22 * v2)
            both = g_ends[a] + g_ends[b]
            if math.isfinite(max_gap):
                lo_a, hi_a = _extent(f_mu, g_ends[a])
                lo_b, hi_b = _extent(f_mu, g_ends[b])
                if max(lo_a, lo_b) - min(hi_a, hi_b) > max_gap:
                    continue
            keep, gone = min(a, b), max(a, b)
            group = [keep if g == gone else g for g in group]
            g_mu[keep], g_cov[keep], g_ends[keep] = f_mu, (c11, c12, c22), both
    rank = {g: k for k, g in enumerate(sorted(set(group)))}
    return np.array([rank[g] for g in group], dtype=np.intp)
