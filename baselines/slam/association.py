"""Data association: individual compatibility, nearest neighbour and JCBB (thesis section 8.3.4).

The joint compatibility branch and bound of Neira & Tardos (2001, the thesis's reference [53])
searches the interpretation tree of pairings ``measurement i -> map feature j`` (or ``i -> *``, a
new or spurious feature) for the hypothesis with the most pairings whose stacked innovation passes
a chi-square test on its *joint* Mahalanobis distance, and among those the one with the lowest
distance. Unlike nearest neighbour it uses the correlation between the predictions (all of them
share the robot pose error), so a common shift of every measurement is explained once instead of
pulling each measurement to whichever feature happens to lie nearest.

Two forms of the joint covariance are supported:

* full (EKF/UKF SLAM): ``S_joint = H P H^T + blkdiag(R_i)``, given as the predicted-measurement
  covariance of all map features, shape ``(n, k, n, k)``, and the measurement noise ``(m, k, k)``;
* independent (FastSLAM, where each particle knows its pose exactly and its features are
  independent): the joint distance is the sum of the individual distances, so only the matrix of
  individual distances ``(m, n)`` is needed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Default confidence of the chi-square gates (individual and joint).
CONFIDENCE = 0.99


@dataclass(frozen=True)
class Hypothesis:
    """The result of a data association.

    Attributes:
        pairs: ``(m,)`` index of the map feature each measurement is paired with, ``-1`` for none.
        distance: Joint squared Mahalanobis distance of the paired innovations (0 when none).
    """

    pairs: IntArray

    distance: float

    @property
    def n_pairs(self) -> int:
        """Number of measurements paired with a map feature."""
        return int(np.count_nonzero(self.pairs >= 0))


@lru_cache(maxsize=1024)
def chi2_gate(dof: int, confidence: float = CONFIDENCE) -> float:
    """The chi-square quantile used as a gate on a squared Mahalanobis distance.

    Args:
        dof: Degrees of freedom (innovation dimension), at least 1.
        confidence: Probability mass inside the gate, in (0, 1).

    Returns:
        The quantile ``chi2.ppf(confidence, dof)``.
    """
    if dof < 1:
        raise ValueError(f"dof must be at least 1, got {dof}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    return float(chi2.ppf(confidence, dof))


def mahalanobis_sq(innovations: ArrayLike, covariances: ArrayLike) -> FloatArray:
    """Squared Mahalanobis distances ``v^T S^-1 v`` over leading batch axes.

    Args:
        innovations: ``(..., k)`` innovations.
        covariances: ``(..., k, k)`` their covariances (symmetric positive definite).

    Returns:
        ``(...)`` squared distances.
    """
    v = np.asarray(innovations, dtype=float)
    s = np.asarray(covariances, dtype=float)
    sol = np.linalg.solve(s, v[..., None])[..., 0]
    return np.asarray(np.einsum("...i,...i->...", v, sol), dtype=float)


def individual_distances(innovations: ArrayLike, prediction_cov: ArrayLike, noise: ArrayLike) -> FloatArray:
    """Individual-compatibility distances of every measurement against every map feature.

    Args:
        innovations: ``(m, n, k)`` innovations ``z_i - h_j`` (angles already wrapped).
        prediction_cov: ``(n, k, n, k)`` covariance of the predicted measurements ``H P H^T``.
        noise: ``(m, k, k)`` measurement noise covariances ``R_i``.

    Returns:
        ``(m, n)`` squared Mahalanobis distances with ``S_ij = (H P H^T)_jj + R_i``.
    """
    v = np.asarray(innovations, dtype=float)
    c = np.asarray(prediction_cov, dtype=float)
    r = np.asarray(noise, dtype=float)
    m, n, k = v.shape
    if c.shape != (n, k, n, k):
        raise ValueError(f"prediction_cov must have shape {(n, k, n, k)}, got {c.shape}")
    if r.shape != (m, k, k):
        raise ValueError(f"noise must have shape {(m, k, k)}, got {r.shape}")
    diag = c[np.arange(n), :, np.arange(n), :]  # (n, k, k)
    return mahalanobis_sq(v, diag[None, :, :, :] + r[:, None, :, :])


def nearest_neighbour(distances: ArrayLike, dof: int, confidence: float = CONFIDENCE) -> Hypothesis:
    """Individual-compatibility nearest neighbour (ICNN): each measurement takes its closest feature.

    Two measurements may take the same feature; this is the baseline JCBB is compared against.

    Args:
        distances: ``(m, n)`` individual squared Mahalanobis distances.
        dof: Innovation dimension ``k`` (sets the chi-square gate).
        confidence: Gate confidence.

    Returns:
        The hypothesis; its ``distance`` is the sum of the paired individual distances.
    """
    d = np.asarray(distances, dtype=float)
    m = d.shape[0]
    pairs = np.full(m, -1, dtype=np.intp)
    if d.size == 0:
        return Hypothesis(pairs, 0.0)
    best = np.argmin(d, axis=1)
    ok = d[np.arange(m), best] < chi2_gate(dof, confidence)
    pairs[ok] = best[ok]
    return Hypothesis(pairs, float(d[np.arange(m), best][ok].sum()))


def _branch_and_bound(
    compatible: list[list[int]],
    joint: Callable[[list[tuple[int, int]]], float],
    joint_gate: Callable[[int], float],
    max_nodes: int,
) -> tuple[list[tuple[int, int]], float]:
    """Depth-first search of the interpretation tree (Neira & Tardos 2001, Fig. 2)."""
    m = len(compatible)
    best: list[tuple[int, int]] = []
    best_d = 0.0
    nodes = 0

    def recurse(i: int, hyp: list[tuple[int, int]], d_hyp: float, used: set[int]) -> None:
        nonlocal best, best_d, nodes
        nodes += 1
        if i == m:
            if len(hyp) > len(best) or (len(hyp) == len(best) and d_hyp < best_d):
                best, best_d = list(hyp), d_hyp
            return
        remaining = m - i - 1
        for j in compatible[i]:
            if j in used or nodes > max_nodes:
                continue
            # Bound: this branch can at best reach len(hyp) + 1 + remaining pairings.
            if len(hyp) + 1 + remaining < len(best):
                break
            cand = [*hyp, (i, j)]
            d = joint(cand)
            if d >= joint_gate(len(cand)):
                continue
            if len(cand) + remaining == len(best) and d >= best_d:
                continue  # distances only grow as pairings are added
            used.add(j)
            recurse(i + 1, cand, d, used)
            used.discard(j)
        # The star branch: measurement i left unpaired.
        if len(hyp) + remaining > len(best) or (len(hyp) + remaining == len(best) and d_hyp < best_d):
            recurse(i + 1, hyp, d_hyp, used)

    recurse(0, [], 0.0, set())
    return best, best_d


def _candidates(distances: FloatArray, gate: float) -> list[list[int]]:
    out = []
    for row in distances:
        (idx,) = np.nonzero(row < gate)
        out.append(idx[np.argsort(row[idx])].tolist())
    return out


def jcbb(
    innovations: ArrayLike,
    prediction_cov: ArrayLike,
    noise: ArrayLike,
    confidence: float = CONFIDENCE,
    max_nodes: int = 20000,
) -> Hypothesis:
    """Joint compatibility branch and bound with the full joint covariance (EKF/UKF SLAM).

    Args:
        innovations: ``(m, n, k)`` innovations ``z_i - h_j`` (angles already wrapped).
        prediction_cov: ``(n, k, n, k)`` covariance ``H P H^T`` of the predicted measurements of
            all ``n`` map features (their cross-covariances included).
        noise: ``(m, k, k)`` measurement noise covariances ``R_i``.
        confidence: Confidence of the individual and joint chi-square gates.
        max_nodes: Bound on the number of tree nodes visited (the search is exponential in the
            worst case); the best hypothesis found so far is returned when it is reached.

    Returns:
        The hypothesis with the most pairings, and among those the lowest joint distance.
    """
    v = np.asarray(innovations, dtype=float)
    c = np.asarray(prediction_cov, dtype=float)
    r = np.asarray(noise, dtype=float)
    if v.ndim != 3:
        raise ValueError(f"innovations must have shape (m, n, k), got {v.shape}")
    m, n, k = v.shape
    pairs = np.full(m, -1, dtype=np.intp)
    if m == 0 or n == 0:
        return Hypothesis(pairs, 0.0)
    d_ind = individual_distances(v, c, r)
    compatible = _candidates(d_ind, chi2_gate(k, confidence))
    gates = [0.0] + [chi2_gate(k * p, confidence) for p in range(1, m + 1)]

    def joint(hyp: list[tuple[int, int]]) -> float:
        ii = np.array([p[0] for p in hyp])
        jj = np.array([p[1] for p in hyp])
        vec = v[ii, jj].reshape(-1)
        s = c[jj][:, :, jj, :].reshape(len(hyp) * k, len(hyp) * k)
        s = s.copy()
        for a, i in enumerate(ii):
            s[a * k : (a + 1) * k, a * k : (a + 1) * k] += r[i]
        return float(vec @ np.linalg.solve(s, vec))

    best, best_d = _branch_and_bound(compatible, joint, lambda p: gates[p], max_nodes)
    for i, j in best:
        pairs[i] = j
    return Hypothesis(pairs, best_d)


def jcbb_independent(
    distances: ArrayLike, dof: int, confidence: float = CONFIDENCE, max_nodes: int = 20000
) -> Hypothesis:
    """JCBB when the predicted features are mutually independent (FastSLAM, per particle).

    With a block-diagonal joint covariance the joint distance of a hypothesis is the sum of its
    individual distances, tested against the chi-square gate of ``dof * pairings`` degrees of
    freedom.

    Args:
        distances: ``(m, n)`` individual squared Mahalanobis distances.
        dof: Innovation dimension ``k`` of one pairing.
        confidence: Confidence of the individual and joint gates.
        max_nodes: Bound on the number of tree nodes visited.

    Returns:
        The hypothesis with the most pairings, and among those the lowest summed distance.
    """
    d = np.asarray(distances, dtype=float)
    if d.ndim != 2:
        raise ValueError(f"distances must have shape (m, n), got {d.shape}")
    m, n = d.shape
    pairs = np.full(m, -1, dtype=np.intp)
    if m == 0 or n == 0:
        return Hypothesis(pairs, 0.0)
    gate = chi2_gate(dof, confidence)
    candidates = []
    for row in d:
        (idx,) = np.nonzero(row < gate)
        idx = idx[np.argsort(row[idx], kind="stable")]
        candidates.append(list(zip(idx.tolist(), row[idx].tolist(), strict=True)))
    best, best_d = jcbb_sum(candidates, joint_gates(dof, m, confidence), max_nodes)
    for i, j in enumerate(best):
        pairs[i] = j
    return Hypothesis(pairs, best_d)


_GATES: dict[tuple[int, int, float], list[float]] = {}


def joint_gates(dof: int, most: int, confidence: float = CONFIDENCE) -> list[float]:
    """Joint gates ``[0, chi2(dof), chi2(2 dof), ..., chi2(most dof)]`` (cached).

    Args:
        dof: Degrees of freedom of one pairing.
        most: Largest number of pairings.
        confidence: Gate confidence.

    Returns:
        ``most + 1`` gates; entry ``p`` is the gate of ``p`` pairings.
    """
    key = (dof, most, confidence)
    if key not in _GATES:
        _GATES[key] = [0.0] + [chi2_gate(dof * p, confidence) for p in range(1, most + 1)]
    return _GATES[key]


def jcbb_sum(
    candidates: list[list[tuple[int, float]]], gates: list[float], max_nodes: int = 20000
) -> tuple[list[int], float]:
    """The branch and bound of :func:`jcbb_independent` on sparse candidate lists.

    The same depth-first search as :func:`jcbb` (Neira & Tardos 2001, Fig. 2), in the same
    order and with the same node budget, but the joint distance of a hypothesis is carried down
    the tree as a running sum (one addition per node instead of a sum over the hypothesis), which
    is exact for independent features and gives the same floating-point sums. Measurements
    without candidates are left out of the tree (they can only take the star branch), which
    tightens the cardinality bound without changing the optimum; only where ``max_nodes`` cuts
    the search short can the answer differ from :func:`jcbb`'s.

    Args:
        candidates: For each measurement, its individually compatible features as
            ``(feature, distance)`` in increasing distance.
        gates: ``gates[p]``: joint gate of ``p`` pairings (:func:`joint_gates`), at least
            ``len(candidates) + 1`` entries.
        max_nodes: Bound on the number of tree nodes visited.

    Returns:
        ``(pairs, distance)``: the feature of each measurement (-1 unpaired) of the hypothesis
        with the most pairings, and among those the lowest summed distance.
    """
    hyp = [-1] * len(candidates)
    rows = [i for i, c in enumerate(candidates) if c]
    lists = [candidates[i] for i in rows]
    m = len(rows)
    best = list(hyp)
    best_len = 0
    best_d = 0.0
    nodes = 0
    used: set[int] = set()

    def recurse(i: int, n_hyp: int, d_hyp: float) -> None:
        nonlocal best, best_len, best_d, nodes
        nodes += 1
        if i == m:
            if n_hyp > best_len or (n_hyp == best_len and d_hyp < best_d):
                best, best_len, best_d = list(hyp), n_hyp, d_hyp
            return
        remaining = m - i - 1
        gate = gates[n_hyp + 1]
        row = rows[i]
        for j, dj in lists[i]:
            if j in used or nodes > max_nodes:
                continue
            # Bound: this branch can at best reach n_hyp + 1 + remaining pairings.
            if n_hyp + 1 + remaining < best_len:
                break
            d = d_hyp + dj
            if d >= gate:
                continue
            if n_hyp + 1 + remaining == best_len and d >= best_d:
                continue  # distances only grow as pairings are added
            used.add(j)
            hyp[row] = j
            recurse(i + 1, n_hyp + 1, d)
            hyp[row] = -1
            used.discard(j)
        # The star branch: measurement i left unpaired.
        if n_hyp + remaining > best_len or (n_hyp + remaining == best_len and d_hyp < best_d):
            recurse(i + 1, n_hyp, d_hyp)

    recurse(0, 0, 0.0)
    return best, best_d
