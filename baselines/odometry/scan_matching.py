"""Laser odometry: the translation between two levelled scans by point-to-line ICP (thesis section 6.2).

:func:`match_scans` aligns a scan with an earlier one, the heading change known from the gyros,
and reports the translation with its information matrix (:class:`ScanMatch`), which tells the
directions the scene constrains.

Pure numpy and scipy; takes no ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uav_envs.frames import FloatArray


@dataclass
class ScanMatch:
    """Result of :func:`match_scans`.

    Attributes:
        translation: Displacement of the vehicle between the scans, in the earlier scan's frame [m], ``(2,)``.
        information: Inverse covariance of the translation, ``sum w n n^T`` with the pair weights
            ``w`` [1/m^2], shape ``(2, 2)``.
        n_pairs: Number of matched pairs in the last iteration.
    """

    translation: FloatArray
    information: FloatArray
    n_pairs: int


def _normals(points: FloatArray, k: int = 6) -> tuple[FloatArray, FloatArray]:
    """Unit normals of a scan's points from the principal axes of ``k`` neighbours; and the planarity."""
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    _, idx = tree.query(points, k=min(k, len(points)))
    nb = points[idx]  # (n, k, 2)
    centred = nb - nb.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", centred, centred) / nb.shape[1]
    w, v = np.linalg.eigh(cov)
    normal = v[:, :, 0]
    flat = w[:, 0] / np.maximum(w[:, 1], 1e-12)
    return normal, flat


def match_scans(
    reference: ArrayLike,
    current: ArrayLike,
    rotation: float,
    guess: ArrayLike = (0.0, 0.0),
    iterations: int = 6,
    max_pair_distance: float = 0.3,
    range_accuracy: float = 0.01,
) -> ScanMatch | None:
    """Point-to-line ICP of two levelled scans for the translation, the rotation known from the gyros.

    Minimises ``sum_i (n_i . (R q_i + t - p_i))^2`` over ``t``, with ``p_i`` the nearest reference
    point of each rotated current point ``q_i`` and ``n_i`` its normal (a linear least-squares
    problem per iteration; the reflection and rotation parts of the full ICP of (6.32)-(6.51) are
    not needed when the heading change is measured). The information matrix ``sum n n^T`` tells
    which directions the geometry constrains: along a single straight wall only its normal is.

    Args:
        reference: Earlier scan, heading frame ``(x, y)`` [m], shape ``(m, 2)``.
        current: Later scan, its own heading frame, shape ``(k, 2)``.
        rotation: Heading change from the earlier to the later scan [rad].
        guess: Initial translation [m].
        iterations: ICP iterations.
        max_pair_distance: Pairs farther apart are dropped [m].
        range_accuracy: Range noise as a fraction of the range (1 %, section 3.6): each pair is
            weighted by the inverse variance of its two ranges.

    Returns:
        The match, or ``None`` with fewer than 10 pairs.
    """
    from scipy.spatial import cKDTree

    p = np.asarray(reference, dtype=np.float64)
    q = np.asarray(current, dtype=np.float64)
    if len(p) < 10 or len(q) < 10:
        return None
    normals, flat = _normals(p)
    tree = cKDTree(p)
    c, s = math.cos(rotation), math.sin(rotation)
    qr = q @ np.array([[c, -s], [s, c]]).T
    t = np.asarray(guess, dtype=np.float64).copy()
    info = np.zeros((2, 2))
    n_pairs = 0
    for _ in range(iterations):
        d, j = tree.query(qr + t, distance_upper_bound=max_pair_distance)
        ok = np.isfinite(d)
        ok[ok] &= flat[j[ok]] < 0.05  # only points on locally straight structure
        n_pairs = int(ok.sum())
        if n_pairs < 10:
            return None
        n = normals[j[ok]]
        r = np.einsum("ij,ij->i", n, qr[ok] + t - p[j[ok]])
        sigma2 = range_accuracy**2 * (np.sum(q[ok] ** 2, axis=1) + np.sum(p[j[ok]] ** 2, axis=1)) + 1e-6
        wgt = 1.0 / sigma2
        info = (n * wgt[:, None]).T @ n
        # Weighted least squares on the constrained subspace (the pseudo-inverse drops a degenerate
        # direction, such as along a single straight wall).
        w, v = np.linalg.eigh(info)
        keep = w > 1e-3 * max(float(w[-1]), 1e-12)
        g = (n * wgt[:, None]).T @ r
        dt = -(v[:, keep] @ ((v[:, keep].T @ g) / w[keep]))
        t = t + dt
        if float(np.hypot(*dt)) < 1e-4:
            break
    return ScanMatch(t, info, n_pairs)
