"""The linear Kalman filter's two steps on small dense matrices, compiled (numba).

The estimators' filters have 2 to 9 states and 1 to 3 measurements. On such matrices each numpy
call costs more in overhead (1-5 us) than in arithmetic, and a predict-and-update of the
thesis's filter (6.24)-(6.28) is some twenty calls; these loops do each step in one call.

- :func:`predict`: ``x <- F x + B u``, ``P <- F P F^T + Q`` (6.24)-(6.25);
- :func:`update`: the innovation ``y = z - H x``, its covariance ``S = H P H^T + R``, the
  normalised innovation squared ``y^T S^-1 y`` (for a chi-square gate), and unless it is above
  the gate the gain ``K = P H^T S^-1`` (6.26), ``x <- x + K y`` (6.27) and ``P`` in Joseph's
  form ``(I - K H) P (I - K H)^T + K R K^T`` (6.28), as filterpy's ``KalmanFilter.update``.

The results equal numpy's (and filterpy's) to rounding. The first call of a process compiles
the loops or loads them from numba's on-disk cache (``cache=True``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from uav_envs.frames import FloatArray


@numba.njit(cache=True)
def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    n, k = a.shape
    m = b.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for c in range(m):
            acc = 0.0
            for j in range(k):
                acc += a[i, j] * b[j, c]
            out[i, c] = acc
    return out


@numba.njit(cache=True)
def _mul_t(a: np.ndarray, b: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """``a @ b.T``."""
    n, k = a.shape
    m = b.shape[0]
    out = np.zeros((n, m))
    for i in range(n):
        for c in range(m):
            acc = 0.0
            for j in range(k):
                acc += a[i, j] * b[c, j]
            out[i, c] = acc
    return out


@numba.njit(cache=True)
def _predict(
    x: np.ndarray, p: np.ndarray, f: np.ndarray, b: np.ndarray, u: np.ndarray, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    xn = _mul(f, x) + _mul(b, u)
    pn = _mul_t(_mul(f, p), f) + q
    return xn, pn


@numba.njit(cache=True)
def _inverse(s: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Inverse of a small positive definite matrix (closed form up to 2 x 2, else Gauss-Jordan)."""
    m = s.shape[0]
    out = np.empty((m, m))
    if m == 1:
        out[0, 0] = 1.0 / s[0, 0]
        return out
    if m == 2:
        det = s[0, 0] * s[1, 1] - s[0, 1] * s[1, 0]
        out[0, 0] = s[1, 1] / det
        out[0, 1] = -s[0, 1] / det
        out[1, 0] = -s[1, 0] / det
        out[1, 1] = s[0, 0] / det
        return out
    a = s.copy()
    for i in range(m):
        for j in range(m):
            out[i, j] = 1.0 if i == j else 0.0
    for c in range(m):
        piv = c  # partial pivoting
        for r in range(c + 1, m):
            if abs(a[r, c]) > abs(a[piv, c]):
                piv = r
        if piv != c:
            for j in range(m):
                a[c, j], a[piv, j] = a[piv, j], a[c, j]
                out[c, j], out[piv, j] = out[piv, j], out[c, j]
        d = a[c, c]
        for j in range(m):
            a[c, j] /= d
            out[c, j] /= d
        for r in range(m):
            if r != c:
                f = a[r, c]
                for j in range(m):
                    a[r, j] -= f * a[c, j]
                    out[r, j] -= f * out[c, j]
    return out


@numba.njit(cache=True)
def _update(
    x: np.ndarray, p: np.ndarray, h: np.ndarray, z: np.ndarray, r: np.ndarray, gate: float
) -> tuple[bool, float, np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    y = z - _mul(h, x)
    pht = _mul_t(p, h)
    s = _mul(h, pht) + r
    si = _inverse(s)
    siy = _mul(si, y)
    nis = 0.0
    for i in range(y.shape[0]):
        nis += y[i, 0] * siy[i, 0]
    if not nis <= gate:
        return False, nis, x, p, np.zeros((x.shape[0], z.shape[0]))
    k = _mul(pht, si)
    xn = x + _mul(k, y)
    n = x.shape[0]
    i_kh = -_mul(k, h)
    for i in range(n):
        i_kh[i, i] += 1.0
    pn = _mul_t(_mul(i_kh, p), i_kh) + _mul_t(_mul(k, r), k)
    return True, nis, xn, pn, k


def predict(
    x: FloatArray, p: FloatArray, f: FloatArray, b: FloatArray, u: FloatArray, q: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The time update: ``(F x + B u, F P F^T + Q)``.

    Args:
        x: State, shape ``(n, 1)``.
        p: Its covariance, shape ``(n, n)``.
        f: Transition, shape ``(n, n)``.
        b: Input matrix, shape ``(n, k)``.
        u: Input, shape ``(k, 1)``.
        q: Process noise, shape ``(n, n)``.

    Returns:
        The predicted state ``(n, 1)`` and covariance ``(n, n)`` (new arrays).
    """
    xn, pn = _predict(x, p, f, b, u, q)
    return xn, pn


def update(
    x: FloatArray, p: FloatArray, h: FloatArray, z: FloatArray, r: FloatArray, gate: float = math.inf
) -> tuple[bool, float, FloatArray, FloatArray, FloatArray]:
    """The measurement update of ``z = H x + v``, ``E{v v^T} = R``, unless its NIS is above ``gate``.

    Args:
        x: State, shape ``(n, 1)``.
        p: Its covariance, shape ``(n, n)``.
        h: Measurement matrix, shape ``(m, n)``.
        z: Measurement, shape ``(m, 1)``.
        r: Its covariance, shape ``(m, m)``, positive definite.
        gate: Largest normalised innovation squared taken (``inf``: no gate).

    Returns:
        ``(applied, nis, x, P, K)``: whether the update was applied, the normalised innovation
        squared ``y^T S^-1 y``, the state ``(n, 1)`` and covariance ``(n, n)`` after it (the inputs
        themselves when it was refused) and the gain ``(n, m)`` (zeros when refused).
    """
    applied, nis, xn, pn, k = _update(x, p, h, z, r, float(gate))
    return bool(applied), float(nis), xn, pn, k


__all__ = ["predict", "update"]
