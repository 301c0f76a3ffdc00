"""JCBB against nearest neighbour on an exact case, and against exhaustive enumeration."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from baselines.slam.association import (
    chi2_gate,
    individual_distances,
    jcbb,
    jcbb_independent,
    nearest_neighbour,
)


def _shifted_pose_case() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two landmarks 0.6 m apart and a third far away; the pose estimate is 0.5 m off in x.

    Every prediction shares the pose error (sigma 0.3 m), so the joint covariance is
    ``H P H^T`` with ``H = [-I, I]``: fully correlated position blocks plus tiny landmark noise.
    """
    zhat = np.array([[0.0, 0.0], [0.6, 0.0], [3.0, 3.0]])
    z = zhat + np.array([0.5, 0.0])  # true measurements, all shifted by the pose error
    n, k = 3, 2
    p_pose = np.eye(2) * 0.3**2
    cov = np.zeros((n, k, n, k))
    for a in range(n):
        for b in range(n):
            cov[a, :, b, :] = p_pose + (np.eye(2) * 0.01**2 if a == b else 0.0)
    noise = np.broadcast_to(np.eye(2) * 0.01**2, (3, 2, 2)).copy()
    return z[:, None, :] - zhat[None, :, :], cov, noise


def test_nearest_neighbour_fails_where_jcbb_succeeds() -> None:
    innov, cov, noise = _shifted_pose_case()
    d = individual_distances(innov, cov, noise)
    nn = nearest_neighbour(d, 2)
    assert nn.pairs[0] == 1  # measurement of landmark 0 lies 0.1 m from landmark 1's prediction
    hyp = jcbb(innov, cov, noise)
    np.testing.assert_array_equal(hyp.pairs, [0, 1, 2])
    # The common shift s explains all three at once. With S = 11^T (x) P + I (x) s2 I and
    # v = 1 (x) s: v^T S^-1 v = 3 s^T (3 P + s2 I)^-1 s, s2 = landmark + measurement variance.
    assert hyp.distance == pytest.approx(3 * 0.25 / (3 * 0.09 + 2 * 0.01**2), rel=1e-9)


def _brute_force(innov: np.ndarray, cov: np.ndarray, noise: np.ndarray) -> tuple[int, float]:
    m, n, k = innov.shape
    d_ind = individual_distances(innov, cov, noise)
    g1 = chi2_gate(k)
    best = (0, 0.0)
    for assign in itertools.product(range(-1, n), repeat=m):
        used = [j for j in assign if j >= 0]
        if len(used) != len(set(used)):
            continue
        pairs = [(i, j) for i, j in enumerate(assign) if j >= 0]
        if any(d_ind[i, j] >= g1 for i, j in pairs):
            continue
        if not pairs:
            continue
        ii = np.array([p[0] for p in pairs])
        jj = np.array([p[1] for p in pairs])
        v = innov[ii, jj].reshape(-1)
        s = cov[jj][:, :, jj, :].reshape(len(pairs) * k, -1).copy()
        for a, i in enumerate(ii):
            s[a * k : a * k + k, a * k : a * k + k] += noise[i]
        dist = float(v @ np.linalg.solve(s, v))
        if dist >= chi2_gate(k * len(pairs)):
            continue
        if len(pairs) > best[0] or (len(pairs) == best[0] and dist < best[1]):
            best = (len(pairs), dist)
    return best


@pytest.mark.parametrize("seed", range(8))
def test_jcbb_equals_exhaustive_search(seed: int) -> None:
    rng = np.random.default_rng(seed)
    m, n, k = 4, 4, 2
    lm = rng.uniform(0.0, 1.5, (n, 2))
    jac = rng.normal(0.0, 0.3, (n * k, 3))  # shared pose error
    cov = (jac @ jac.T + np.eye(n * k) * 0.02).reshape(n, k, n, k)
    noise = np.broadcast_to(np.eye(2) * 0.01, (m, 2, 2)).copy()
    truth = rng.permutation(n)[:m]
    z = lm[truth] + rng.normal(0.0, 0.2, (m, 2)) + rng.normal(0.0, 0.3, 2)
    innov = z[:, None, :] - lm[None, :, :]
    hyp = jcbb(innov, cov, noise)
    n_best, d_best = _brute_force(innov, cov, noise)
    assert hyp.n_pairs == n_best
    assert hyp.distance == pytest.approx(d_best, abs=1e-9)


def test_independent_form_equals_full_form_with_block_diagonal_covariance() -> None:
    rng = np.random.default_rng(11)
    m, n, k = 5, 6, 2
    blocks = [np.diag(rng.uniform(0.01, 0.05, 2)) for _ in range(n)]
    cov = np.zeros((n, k, n, k))
    for j, b in enumerate(blocks):
        cov[j, :, j, :] = b
    noise = np.broadcast_to(np.eye(2) * 0.01, (m, 2, 2)).copy()
    innov = rng.normal(0.0, 0.2, (m, n, k))
    full = jcbb(innov, cov, noise)
    ind = jcbb_independent(individual_distances(innov, cov, noise), k)
    np.testing.assert_array_equal(full.pairs, ind.pairs)
    assert full.distance == pytest.approx(ind.distance)


def test_running_sum_search_equals_the_full_form_search_on_many_cases() -> None:
    # jcbb_independent carries the joint distance down the tree and skips measurements without
    # candidates; jcbb recomputes x^T S^-1 x with the full covariance at every node.
    rng = np.random.default_rng(12)
    m, n, k = 7, 8, 2
    for _ in range(60):
        cov = np.zeros((n, k, n, k))
        for j in range(n):
            cov[j, :, j, :] = np.diag(rng.uniform(0.01, 0.05, 2))
        noise = np.broadcast_to(np.eye(2) * 0.01, (m, 2, 2)).copy()
        innov = rng.normal(0.0, 0.25, (m, n, k))
        innov[rng.random(m) < 0.3] += 5.0  # measurements with no candidate at all
        full = jcbb(innov, cov, noise)
        ind = jcbb_independent(individual_distances(innov, cov, noise), k)
        np.testing.assert_array_equal(full.pairs, ind.pairs)
        assert full.distance == pytest.approx(ind.distance, rel=1e-9)


def test_empty_inputs_and_bad_shapes() -> None:
    assert jcbb(np.zeros((2, 0, 2)), np.zeros((0, 2, 0, 2)), np.zeros((2, 2, 2))).n_pairs == 0
    with pytest.raises(ValueError, match="distances must have shape"):
        jcbb_independent(np.zeros(3), 2)
    with pytest.raises(ValueError, match="prediction_cov must have shape"):
        individual_distances(np.zeros((1, 2, 2)), np.zeros((2, 2)), np.zeros((1, 2, 2)))
