"""Linear-systems tools of the control designs: invariant zeros, subspaces, pole placement, ZOH.

All functions are pure and work on ``numpy`` arrays. State-space systems are
``dx/dt = A x + B u``, ``y = C x + D u`` with ``A (n, n)``, ``B (n, m)``, ``C (p, n)``, ``D (p, m)``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.signal as ssig
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: Relative singular-value threshold below which a direction counts as missing [1].
RANK_TOL: float = 1e-8
#: Generalised eigenvalues larger than this in magnitude are infinite zeros [1/s].
_INFINITE_ZERO: float = 1e8


def as_state_space(
    a: ArrayLike, b: ArrayLike, c: ArrayLike, d: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Check the shapes of a state-space quadruple and return it as float arrays.

    Raises:
        ValueError: If a matrix is not 2-D, the shapes do not fit together, or an entry is not finite.
    """
    am = np.atleast_2d(np.asarray(a, dtype=np.float64))
    bm = np.atleast_2d(np.asarray(b, dtype=np.float64))
    cm = np.atleast_2d(np.asarray(c, dtype=np.float64))
    n = am.shape[0]
    if am.ndim != 2 or am.shape != (n, n):
        raise ValueError(f"A must be square (n, n), got shape {am.shape}")
    if bm.ndim != 2 or bm.shape[0] != n:
        raise ValueError(f"B must have shape ({n}, m), got {bm.shape}")
    if cm.ndim != 2 or cm.shape[1] != n:
        raise ValueError(f"C must have shape (p, {n}), got {cm.shape}")
    dm = np.zeros((cm.shape[0], bm.shape[1])) if d is None else np.atleast_2d(np.asarray(d, dtype=np.float64))
    if dm.shape != (cm.shape[0], bm.shape[1]):
        raise ValueError(f"D must have shape {(cm.shape[0], bm.shape[1])}, got {dm.shape}")
    for name, m in (("A", am), ("B", bm), ("C", cm), ("D", dm)):
        if not np.all(np.isfinite(m)):
            raise ValueError(f"{name} has non-finite entries")
    return am, bm, cm, dm


def invariant_zeros(a: ArrayLike, b: ArrayLike, c: ArrayLike, d: ArrayLike | None = None) -> ComplexArray:
    """Finite invariant zeros of a square system (as many outputs as inputs).

    They are the finite generalised eigenvalues ``s`` of the Rosenbrock pencil
    ``[[A - s I, B], [C, D]]``; they include the decoupling zeros (modes that are uncontrollable or
    unobservable).

    Returns:
        The zeros [1/s], shape ``(k,)``, sorted by real part.

    Raises:
        ValueError: For a non-square system or inconsistent shapes.
    """
    am, bm, cm, dm = as_state_space(a, b, c, d)
    n, m = bm.shape
    if cm.shape[0] != m:
        raise ValueError(f"invariant_zeros needs a square system, got {cm.shape[0]} outputs and {m} inputs")
    pencil_a = np.block([[am, bm], [cm, dm]])
    pencil_e = np.zeros((n + m, n + m))
    pencil_e[:n, :n] = np.eye(n)
    w = sla.eig(pencil_a, pencil_e, right=False)
    finite = w[np.isfinite(w) & (np.abs(w) < _INFINITE_ZERO)]
    return np.asarray(finite[np.argsort(finite.real)], dtype=np.complex128)


def controllable_subspace(a: ArrayLike, b: ArrayLike, tol: float = RANK_TOL) -> FloatArray:
    """Orthonormal basis of the controllable subspace of ``(A, B)``, shape ``(n, k)``.

    Built by the Krylov recursion with an orthonormalisation at each step, so it stays well
    conditioned where the plain controllability matrix is not.
    """
    am = np.asarray(a, dtype=np.float64)
    bm = np.asarray(b, dtype=np.float64)
    scale = max(float(np.linalg.norm(am, 2)), 1.0)
    q = sla.orth(bm, rcond=tol)
    while True:
        grown = sla.orth(np.hstack([q, am @ q / scale]), rcond=tol)
        if grown.shape[1] == q.shape[1]:
            return q
        q = grown


def observable_subspace(a: ArrayLike, c: ArrayLike, tol: float = RANK_TOL) -> FloatArray:
    """Orthonormal basis of the observable subspace of ``(A, C)`` (row space of the observability
    matrix), shape ``(n, k)``."""
    return controllable_subspace(np.asarray(a, dtype=np.float64).T, np.asarray(c, dtype=np.float64).T, tol)


def uncontrollable_eigenvalues(a: ArrayLike, b: ArrayLike, tol: float = RANK_TOL) -> ComplexArray:
    """Eigenvalues of ``A`` that no feedback ``u = K x`` can move, shape ``(n - k,)``."""
    am = np.asarray(a, dtype=np.float64)
    q = controllable_subspace(am, b, tol)
    n = am.shape[0]
    if q.shape[1] == n:
        return np.zeros(0, dtype=np.complex128)
    full, _ = np.linalg.qr(np.hstack([q, np.eye(n)]))
    perp = full[:, q.shape[1] : n]
    return np.asarray(np.linalg.eigvals(perp.T @ am @ perp), dtype=np.complex128)


def place_on_controllable(a: ArrayLike, b: ArrayLike, poles: ArrayLike, tol: float = RANK_TOL) -> FloatArray:
    """Gain ``K`` (shape ``(m, n)``) such that ``A + B K`` has ``poles`` on the controllable subspace.

    The uncontrollable eigenvalues stay where they are; ``poles`` lists only the others
    (``k`` values, the dimension of the controllable subspace). Uses ``scipy.signal.place_poles``
    on the restriction of ``(A, B)`` to that subspace.

    Raises:
        ValueError: If the number of poles is not the dimension of the controllable subspace.
    """
    am = np.asarray(a, dtype=np.float64)
    bm = np.asarray(b, dtype=np.float64)
    p = np.asarray(poles, dtype=np.complex128).ravel()
    q = controllable_subspace(am, bm, tol)
    if p.size != q.shape[1]:
        raise ValueError(
            f"{p.size} poles given but the controllable subspace has dimension {q.shape[1]} "
            f"(the other {am.shape[0] - q.shape[1]} eigenvalues cannot be moved)"
        )
    poles_arg = p.real if np.all(p.imag == 0) else p
    res = ssig.place_poles(q.T @ am @ q, q.T @ bm, poles_arg, method="YT", maxiter=100)
    return np.asarray(-res.gain_matrix @ q.T, dtype=np.float64)


def place_observer(a: ArrayLike, c: ArrayLike, poles: ArrayLike, tol: float = RANK_TOL) -> FloatArray:
    """Output-injection gain ``L`` (shape ``(n, p)``) such that ``A + L C`` has ``poles`` on the
    observable part; unobservable eigenvalues stay where they are (dual of
    :func:`place_on_controllable`)."""
    am = np.asarray(a, dtype=np.float64)
    cm = np.asarray(c, dtype=np.float64)
    return np.asarray(place_on_controllable(am.T, cm.T, poles, tol).T, dtype=np.float64)


def zoh(a: ArrayLike, b: ArrayLike, dt: float) -> tuple[FloatArray, FloatArray]:
    """Zero-order-hold discretisation ``x[k+1] = Ad x[k] + Bd u[k]`` over a step ``dt`` [s]."""
    if not dt > 0.0:
        raise ValueError(f"dt must be positive, got {dt}")
    am = np.asarray(a, dtype=np.float64)
    bm = np.asarray(b, dtype=np.float64)
    n, m = bm.shape
    ad, bd, _, _, _ = ssig.cont2discrete((am, bm, np.zeros((1, n)), np.zeros((1, m))), dt, method="zoh")
    return np.asarray(ad, dtype=np.float64), np.asarray(bd, dtype=np.float64)


def match_eigenvalues(computed: ArrayLike, expected: ArrayLike) -> float:
    """Largest distance between two multisets of eigenvalues after optimal pairing.

    Used to compare a closed loop's spectrum with a design list; returns ``inf`` if the sizes differ.
    """
    from scipy.optimize import linear_sum_assignment

    x = np.asarray(computed, dtype=np.complex128).ravel()
    y = np.asarray(expected, dtype=np.complex128).ravel()
    if x.size != y.size:
        return float("inf")
    cost = np.abs(x[:, None] - y[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max()) if x.size else 0.0
