"""Compiled loops of the point-to-line ICP (thesis section 6.2.2): nearest neighbours and iterations.

:func:`baselines.odometry.icp.align` spent most of a registration in call overhead: each iteration
was a ``scipy.spatial.cKDTree`` query of the few hundred moved points (6.32) and a dozen numpy
calls on arrays of that size (the pairs' terms, the residuals, the Cauchy weights, the 5 x 5 moment
matrix). Here the whole loop of Fig. 6.31 is one compiled call:

- the nearest-neighbour rule (6.32) on a uniform grid over the reference (a counting sort of its
  points by cell, :func:`build_grid`), searched ring by ring around the query's cell until no
  nearer point can remain; exact, as the k-d tree: the nearest reference point within the bound,
  the squared distance ``dx * dx + dy * dy`` accepted when strictly below the bound squared (the
  tree's rule); among points at exactly the same distance (quantised ranges make such ties) the
  search reports the tie, and :func:`line_icp` stops so that the caller takes the k-d tree's
  choice;
- a search also gives a lower bound on the distance of every other reference point, so that in
  the next iterations a moved point keeps its neighbour without a new search wherever the
  triangle inequality proves it (the neighbour's distance plus twice the motion since the search
  below that bound; likewise no neighbour within the gate): the pairs are those of a full search;
- the point-to-line Gauss-Newton step of :func:`baselines.odometry.icp.align` on the moment
  matrix ``M = A^T W A`` of the pairs, the 3 x 3 system solved by the same closed form and,
  where it is degenerate, on the constrained subspace through ``numpy.linalg.eigh``.

The arithmetic is that of the numpy code it replaces, in the same order, except for the sums
(numpy's BLAS products and pairwise sums against plain loops here), so a registration agrees to
rounding (``tests/baselines/odometry/test_fast_icp.py`` holds it to the earlier implementation
within 1e-9 on simulated scans and on the real logs).

The functions are compiled on first use and cached on disk (``cache=True``, in ``__pycache__``
next to this file). They take and return arrays and scalars only; the typed entry points are in
:mod:`baselines.odometry.icp`.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

#: The compiler settings of every kernel here (typed ``Any``: numba has no type hints).
jit: Any = numba.njit(cache=True, nogil=True)
#: The same, inlined into the caller (the inner loops of the nearest-neighbour search).
inline: Any = numba.njit(cache=True, nogil=True, inline="always")

#: Cells of a grid per reference point (at most; fewer where the points span a small area).
CELLS_PER_POINT = 16
#: Smallest cell side [m].
MIN_CELL = 0.02

#: Margin of the proofs that a moved point's nearest neighbour has not changed [m] (far above the
#: rounding of the distances, far below the spacing of scan points).
_SLACK = 1e-9

#: Outcomes of :func:`line_icp`.
CONVERGED, EXHAUSTED, TOO_FEW_PAIRS, TIED = 0, 1, 2, 3


@jit
def build_grid(points):
    """A uniform grid over ``points (m, 2)`` [m], the points sorted by cell (stable counting sort).

    Returns:
        ``(geometry (4,), shape (2,), start (cells + 1,), order (m,), cell_points (m, 2))``:
        ``geometry`` is ``(x0, y0, cell, 1 / cell)`` with ``(x0, y0)`` the lower corner [m];
        ``shape`` is ``(nx, ny)``; the points of cell ``ix + nx * iy`` are
        ``order[start[c]:start[c + 1]]``, in increasing index, and ``cell_points`` are the
        points in that order (a row's cells are consecutive in it).
    """
    m = points.shape[0]
    x0 = y0 = 0.0
    x1 = y1 = 0.0
    if m > 0:
        x0 = x1 = points[0, 0]
        y0 = y1 = points[0, 1]
    for i in range(1, m):
        x, y = points[i, 0], points[i, 1]
        x0 = min(x0, x)
        x1 = max(x1, x)
        y0 = min(y0, y)
        y1 = max(y1, y)
    w = x1 - x0
    h = y1 - y0
    cells = max(CELLS_PER_POINT * m, 1)
    cell = max(math.sqrt(max(w, MIN_CELL) * max(h, MIN_CELL) / cells), MIN_CELL)
    inv = 1.0 / cell
    nx = int(w * inv) + 1
    ny = int(h * inv) + 1
    start = np.zeros(nx * ny + 1, np.int64)
    cell_of = np.empty(m, np.int64)
    for i in range(m):
        ix = min(int((points[i, 0] - x0) * inv), nx - 1)
        iy = min(int((points[i, 1] - y0) * inv), ny - 1)
        c = ix + nx * iy
        cell_of[i] = c
        start[c + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(m, np.int64)
    for i in range(m):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1
    cell_points = np.empty((m, 2))
    for k in range(m):
        cell_points[k, 0] = points[order[k], 0]
        cell_points[k, 1] = points[order[k], 1]
    geometry = np.array([x0, y0, cell, inv])
    shape = np.array([nx, ny], np.int64)
    return geometry, shape, start, order, cell_points


@inline
def _scan(cell_points, order, k0, k1, qx, qy, b1, j1, b2):
    """``cell_points[k0:k1]`` into the nearest and second-nearest squared distances to ``(qx, qy)``.

    ``b1`` [m^2] is the smallest squared distance seen, ``j1`` its point's index (through
    ``order``; the lowest index among points at exactly ``b1``), ``b2`` the second smallest
    (``b1`` itself where two points share it).
    """
    for k in range(k0, k1):
        dx = qx - cell_points[k, 0]
        dy = qy - cell_points[k, 1]
        d2 = dx * dx + dy * dy
        if d2 <= b2:
            if d2 < b1:
                b2 = b1
                b1 = d2
                j1 = order[k]
            elif d2 == b1:
                b2 = d2
                j1 = min(j1, order[k])
            else:
                b2 = d2
    return b1, j1, b2


@inline
def nearest(geometry, shape, start, order, cell_points, qx, qy, bound2):
    """Index of the grid's point nearest to ``(qx, qy)`` with squared distance below ``bound2``.

    The rings of cells around the query's cell are searched outwards until every point left is
    farther than the nearest found (or than the bound).

    Args:
        geometry, shape, start, order, cell_points: The grid (:func:`build_grid`).
        qx, qy: The query point [m].
        bound2: The bound squared [m^2]; a point is taken only if ``dx * dx + dy * dy < bound2``.

    Returns:
        ``(j, d2, tied, lower)``: the index (-1 if none), its squared distance [m^2] (``bound2``
        if none), whether another point lies at exactly that distance (``j`` is then the lowest
        index), and a lower bound on the distance [m] of every other point (with ``j = -1``: of
        every point).
    """
    x0, y0, cell, inv = geometry[0], geometry[1], geometry[2], geometry[3]
    nx, ny = shape[0], shape[1]
    fx = (qx - x0) * inv
    fy = (qy - y0) * inv
    # The query's cell (clamped into a range that keeps the integers small far outside the grid).
    cx = math.floor(min(max(fx, -2.0 - nx), 2.0 * nx + 2.0))
    cy = math.floor(min(max(fy, -2.0 - ny), 2.0 * ny + 2.0))
    # Distance from the query to its own cell's sides, in cells (0 outside the clamped range).
    edge = max(min(fx - cx, cx + 1.0 - fx, fy - cy, cy + 1.0 - fy), 0.0)
    b1 = b2 = math.inf
    j1 = -1
    unseen = math.inf  # lower bound on the distance of the points not visited [m]
    reach = max(cx, nx - 1 - cx, cy, ny - 1 - cy, 0)
    k = 0
    while k <= reach:
        if k > 0:
            # Every point of ring k and beyond is at least this far from the query [m].
            low = (k - 1 + edge) * cell
            if low * low > min(b1, bound2) * (1.0 + 1e-9):
                unseen = low
                break
        ylo, yhi = max(cy - k, 0), min(cy + k, ny - 1)
        xlo, xhi = max(cx - k, 0), min(cx + k, nx - 1)
        for iy in range(ylo, yhi + 1):
            row = iy * nx
            if iy == cy - k or iy == cy + k:
                # The ring's top or bottom row: its cells are consecutive in the sorted points.
                if xlo <= xhi:
                    b1, j1, b2 = _scan(
                        cell_points, order, start[row + xlo], start[row + xhi + 1], qx, qy, b1, j1, b2
                    )
            else:
                ix = cx - k
                if 0 <= ix < nx:
                    c = row + ix
                    b1, j1, b2 = _scan(cell_points, order, start[c], start[c + 1], qx, qy, b1, j1, b2)
                ix = cx + k
                if k > 0 and 0 <= ix < nx:
                    c = row + ix
                    b1, j1, b2 = _scan(cell_points, order, start[c], start[c + 1], qx, qy, b1, j1, b2)
        k += 1
    if b1 < bound2:
        return j1, b1, b2 == b1, min(math.sqrt(b2), unseen)
    return -1, bound2, False, min(math.sqrt(b1), unseen)


@jit
def query(geometry, shape, start, order, cell_points, queries, bound):
    """Nearest neighbours of ``queries (n, 2)`` within ``bound`` [m], as ``cKDTree.query`` reports them.

    Returns:
        ``(distance (n,), index (n,), tied (n,))``: ``inf`` and ``m`` (the number of points) where
        none is within the bound, as the tree reports a missing neighbour; ``tied`` where another
        point lies at exactly the same distance (the index is then the lowest of them, where the
        tree takes the first it visits).
    """
    n = queries.shape[0]
    dist = np.empty(n)
    idx = np.empty(n, np.int64)
    tied = np.zeros(n, np.bool_)
    bound2 = bound * bound
    for i in range(n):
        j, d2, tie, _ = nearest(
            geometry, shape, start, order, cell_points, queries[i, 0], queries[i, 1], bound2
        )
        if j < 0:
            dist[i] = np.inf
            idx[i] = order.shape[0]
        else:
            dist[i] = math.sqrt(d2)
            idx[i] = j
            tied[i] = tie
    return dist, idx, tied


@jit
def count_near(geometry, shape, start, order, cell_points, src, c, s, tx, ty, near):
    """How many of ``src`` moved by ``(R(theta), t)`` lie within ``near`` [m] of a point.

    ``R = [[c, -s], [s, c]]``; a moved point counts where its nearest neighbour's distance (the
    square root of the squared one, as the tree reports it) is below ``near``.
    """
    bound2 = near * near
    count = 0
    for i in range(src.shape[0]):
        px, py = src[i, 0], src[i, 1]
        qx = px * c + py * -s + tx
        qy = px * s + py * c + ty
        j, d2, _, _ = nearest(geometry, shape, start, order, cell_points, qx, qy, bound2)
        if j >= 0 and math.sqrt(d2) < near:
            count += 1
    return count


@jit
def _hessian_entries(m, c, s):
    """``(h00, h01, h11, h02, h12, h22)`` of ``J^T W J``, ``J = A Q``, ``Q = (e2, e3, (-s, c, 0, 0, 0))``."""
    h22 = s * s * m[0, 0] - 2.0 * s * c * m[0, 1] + c * c * m[1, 1]
    return m[2, 2], m[2, 3], m[3, 3], -s * m[0, 2] + c * m[1, 2], -s * m[0, 3] + c * m[1, 3], h22


@jit
def _extremes(a00, a01, a02, a11, a12, a22):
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


@jit
def line_step(m, c, s, tx, ty, inv_l, ratio):
    """The Gauss-Newton step ``-H^-1 g`` on the constrained subspace (``reference_icp._line_step``)."""
    mv = np.empty(5)
    for r in range(5):
        mv[r] = m[r, 0] * c + m[r, 1] * s + m[r, 2] * tx + m[r, 3] * ty + m[r, 4]
    g0, g1, g2 = mv[2], mv[3], (-s * mv[0] + c * mv[1]) * inv_l
    a00, a01, a11, h02, h12, h22 = _hessian_entries(m, c, s)
    a02, a12, a22 = h02 * inv_l, h12 * inv_l, h22 * inv_l * inv_l
    lo, hi = _extremes(a00, a01, a02, a11, a12, a22)
    if hi > 0 and lo > ratio * hi:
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
    g = np.array([g0, g1, g2])
    delta = np.zeros(3)
    for k in range(3):
        if ev[k] > ratio * ev[2]:
            proj = (vec[0, k] * g[0] + vec[1, k] * g[1] + vec[2, k] * g[2]) / ev[k]
            for r in range(3):
                delta[r] -= vec[r, k] * proj
    return delta[0], delta[1], delta[2] * inv_l


@jit
def _moments(src, line_data, sel, idx, count, c, s, tx, ty, inv_scale, m):
    """``M = A^T W A`` of the pairs at the pose into ``m (5, 5)``; returns ``(sum w, sum w r^2)``.

    ``A_i = (n . p, n x p, n_x, n_y, -n . q)`` of pair ``i`` (source point ``p``, reference normal
    ``n`` and offset ``n . q``), ``r_i = A_i . (c, s, tx, ty, 1)`` and ``w_i = 1 / (1 + (r_i /
    scale)^2)`` (Cauchy).
    """
    for a in range(5):
        for b in range(5):
            m[a, b] = 0.0
    sw = 0.0
    swr = 0.0
    for k in range(count):
        i, j = sel[k], idx[k]
        px, py = src[i, 0], src[i, 1]
        nx, ny, off = line_data[j, 0], line_data[j, 1], line_data[j, 2]
        a0 = nx * px + ny * py
        a1 = ny * px - nx * py
        r = a0 * c + a1 * s + nx * tx + ny * ty + off
        u = r * inv_scale
        u *= u
        u += 1.0
        w = 1.0 / u
        sw += w
        swr += w * r * r
        v0, v1, v2, v3, v4 = a0, a1, nx, ny, off
        m[0, 0] += w * v0 * v0
        m[0, 1] += w * v0 * v1
        m[0, 2] += w * v0 * v2
        m[0, 3] += w * v0 * v3
        m[0, 4] += w * v0 * v4
        m[1, 1] += w * v1 * v1
        m[1, 2] += w * v1 * v2
        m[1, 3] += w * v1 * v3
        m[1, 4] += w * v1 * v4
        m[2, 2] += w * v2 * v2
        m[2, 3] += w * v2 * v3
        m[2, 4] += w * v2 * v4
        m[3, 3] += w * v3 * v3
        m[3, 4] += w * v3 * v4
        m[4, 4] += w * v4 * v4
    for a in range(5):
        for b in range(a):
            m[a, b] = m[b, a]
    return sw, swr


@jit
def line_icp(
    src,
    ref_points,
    line_data,
    spread,
    geometry,
    shape,
    start,
    order,
    cell_points,
    theta,
    tx,
    ty,
    first,
    forced,
    max_iterations,
    tolerance,
    gate,
    max_spread,
    trim_fraction,
    min_pairs,
    inv_scale,
    inv_l,
    ratio,
):
    """The point-to-line iterations ``first, ..., max_iterations`` of :func:`baselines.odometry.icp.align`.

    Each iteration (Fig. 6.31) moves ``src (n, 2)`` by the estimate ``(theta, tx, ty)``, pairs
    every moved point with its nearest reference point within ``gate`` [m] (6.32), keeps the pairs
    whose reference spread is at most ``max_spread`` (where ``max_spread < 1``), trims them to the
    closest ``trim_fraction`` (where ``< 1`` and more than ``min_pairs`` remain), fails with
    fewer than ``min_pairs``, and takes one Gauss-Newton step (:func:`line_step`) on their
    moments; it stops when a step moves less than ``tolerance`` [m, rad]. At the end the moments
    of the last pairs are taken again at the final estimate.

    A moved point with two nearest reference points at exactly the same distance stops the
    iterations before its pairs are used (:data:`TIED`), so that the caller can take the k-d
    tree's choice: ``forced (n,)`` then gives, for iteration ``first`` only, the neighbour of
    each such point (-2 elsewhere: search).

    Returns:
        ``(status, iterations, theta, tx, ty, pairs, moments (5, 5), sum w, sum w r^2, sel, idx,
        moved (n, 2), tied (n,))``: the outcome (:data:`CONVERGED`, :data:`EXHAUSTED`,
        :data:`TOO_FEW_PAIRS` or :data:`TIED`), the iterations run (for :data:`TIED`, the one to
        rerun from the returned estimate), the estimate [rad, m, m], the number of pairs of the
        last iteration, and (for the first two outcomes) the moment matrix at the estimate with
        the Cauchy weights' sums, and the pairs (``sel[:pairs]`` into ``src``, ``idx[:pairs]``
        into the reference); for :data:`TIED`, the moved points and which were tied.
    """
    n = src.shape[0]
    sel = np.empty(n, np.int64)
    idx = np.empty(n, np.int64)
    d2s = np.empty(n)
    moved = np.empty((n, 2))
    tied = np.zeros(n, np.bool_)
    m = np.zeros((5, 5))
    bound2 = gate * gate
    gate_spread = max_spread < 1.0
    # Where each point's neighbour was last searched for, what was found (-2: not searched), its
    # distance and a lower bound on the distance of every other reference point [m].
    sx = np.empty(n)
    sy = np.empty(n)
    at = np.full(n, -2, np.int64)
    near = np.empty(n)
    other = np.empty(n)
    count = 0
    it = first
    status = EXHAUSTED
    for it in range(first, max_iterations + 1):
        c, s = math.cos(theta), math.sin(theta)
        count = 0
        ties = False
        for i in range(n):
            px, py = src[i, 0], src[i, 1]
            qx = px * c + py * -s + tx
            qy = px * s + py * c + ty
            if it == first and forced[i] > -2:
                j = forced[i]
                d2 = bound2
                if j >= 0:
                    dx = qx - ref_points[j, 0]
                    dy = qy - ref_points[j, 1]
                    d2 = dx * dx + dy * dy
            elif at[i] >= 0 and near[i] + 2.0 * math.hypot(qx - sx[i], qy - sy[i]) + _SLACK < other[i]:
                # Still the only nearest: moved by delta since its search, the point searched
                # for is at most near + delta away and every other at least other - delta.
                j = at[i]
                dx = qx - ref_points[j, 0]
                dy = qy - ref_points[j, 1]
                d2 = dx * dx + dy * dy
                if not d2 < bound2:
                    j = -1
            elif at[i] == -1 and other[i] - math.hypot(qx - sx[i], qy - sy[i]) > gate + _SLACK:
                j = -1  # still none within the bound
            else:
                j, d2, tie, lower = nearest(geometry, shape, start, order, cell_points, qx, qy, bound2)
                sx[i], sy[i], at[i], other[i] = qx, qy, j, lower
                near[i] = math.sqrt(d2) if j >= 0 else 0.0
                if tie:
                    ties = True
                    tied[i] = True
                    moved[i, 0] = qx
                    moved[i, 1] = qy
                    at[i] = -2
            if j < 0:
                continue
            if gate_spread and not spread[j] <= max_spread:
                continue
            sel[count] = i
            idx[count] = j
            d2s[count] = d2
            count += 1
        if ties:
            return TIED, it, theta, tx, ty, count, m, 0.0, 0.0, sel, idx, moved, tied
        if trim_fraction < 1 and count > min_pairs:
            dist = np.sqrt(d2s[:count])
            kth = int(trim_fraction * (count - 1))
            cut = np.sort(dist)[kth]
            kept = 0
            for k in range(count):
                if dist[k] <= cut:
                    sel[kept] = sel[k]
                    idx[kept] = idx[k]
                    kept += 1
            count = kept
        if count < min_pairs:
            return TOO_FEW_PAIRS, it, theta, tx, ty, count, m, 0.0, 0.0, sel, idx, moved, tied
        _moments(src, line_data, sel, idx, count, c, s, tx, ty, inv_scale, m)
        dx, dy, dth = line_step(m, c, s, tx, ty, inv_l, ratio)
        tx += dx
        ty += dy
        theta += dth
        if math.hypot(dx, dy) < tolerance and abs(dth) < tolerance:
            status = CONVERGED
            break
    c, s = math.cos(theta), math.sin(theta)
    sw, swr = _moments(src, line_data, sel, idx, count, c, s, tx, ty, inv_scale, m)
    return status, it, theta, tx, ty, count, m, sw, swr, sel, idx, moved, tied


@jit
def conditioning(m, c, s, inv_l):
    """The point-to-line Hessian at ``(c, s) = (cos theta, sin theta)`` and its eigen-analysis.

    As ``icp.line_hessian`` and ``icp.conditioning``: ``H = J^T W J``, here from the moment
    matrix ``m (5, 5)``, and the eigenvalues and unit eigenvectors of ``D H D`` with
    ``D = diag(1, 1, inv_l)`` (``numpy.linalg.eigh``, the same LAPACK routine as numpy's), the
    vectors taken back to unscaled units and normalised.

    Returns:
        ``(H (3, 3), eigenvalues (3,) ascending, directions (3, 3) as columns, ratio)``, the ratio
        the smallest over the largest eigenvalue (0 where the largest is not positive).
    """
    h00, h01, h11, h02, h12, h22 = _hessian_entries(m, c, s)
    h = np.empty((3, 3))
    h[0, 0], h[0, 1], h[0, 2] = h00, h01, h02
    h[1, 0], h[1, 1], h[1, 2] = h01, h11, h12
    h[2, 0], h[2, 1], h[2, 2] = h02, h12, h22
    scale = np.array([1.0, 1.0, inv_l])
    hs = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            hs[i, j] = h[i, j] * (scale[i] * scale[j])
    w, v = np.linalg.eigh(hs)
    dirs = np.empty((3, 3))
    for k in range(3):
        d0, d1, d2 = v[0, k] * scale[0], v[1, k] * scale[1], v[2, k] * scale[2]
        norm = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        dirs[0, k], dirs[1, k], dirs[2, k] = d0 / norm, d1 / norm, d2 / norm
    ratio = w[0] / w[2] if w[2] > 0 else 0.0
    return h, w, dirs, ratio
