"""Compiled loops of the line and corner extraction (thesis section 8.3.2, eqs. (8.22)-(8.27)).

The steps of :func:`baselines.features.lines.extract_lines` and
:func:`baselines.features.corners.extract_corners` written as plain loops over the returns and
segments of one scan and compiled with ``numba.njit``: a 1081-beam scan has a few dozen segments
of a few to a few hundred returns each, so one numpy call per step and segment set costs more in
call overhead (1.5-5 us) than the arithmetic it does. The loops compute the same quantities in
the same order as the array form they replace; ``tests/baselines/features/test_fast_reference.py``
holds them to the earlier implementation (the same segmentation, every number within 1e-9).

Conventions are those of :mod:`baselines.features.lines`: a line is
``x cos(alpha) + y sin(alpha) = r``, ``r >= 0``; a return's perpendicular variance is
``var_rho cos^2(phi - alpha) + var_phi sin^2(phi - alpha)`` with ``cos^2`` floored at
:data:`GRAZING_FLOOR`. Segments are ranges ``[s_k, stop_k)`` of the valid returns in scan order.
Groups of returns (segments, or merged segments) are given as a point-index array ``pts`` with
group ``g`` in ``pts[off[g]:off[g + 1]]``.

The functions are compiled on first use and cached on disk (``cache=True``, next to this file in
``__pycache__``), so a new process loads them instead of compiling again. They take and return
arrays only; the typed entry points are in :mod:`baselines.features.lines` and
:mod:`baselines.features.corners`.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

#: Floor on ``cos^2`` of the incidence angle in the perpendicular variance, so that a return at
#: grazing incidence (its range noise along the line) cannot take all the weight of a fit.
GRAZING_FLOOR = 1e-3

_TWO_PI = 2.0 * math.pi

#: The compiler settings of every kernel here (typed ``Any``: numba has no type hints).
jit: Any = numba.njit(cache=True, nogil=True)


@jit
def _wrap(a):
    """``a`` wrapped to ``[-pi, pi)`` as ``numpy.remainder(a + pi, 2 pi) - pi``."""
    return (a + math.pi) % _TWO_PI - math.pi


@jit
def _remainder(x, y):
    """IEEE remainder ``x - n y``, ``n`` the integer nearest ``x / y`` (``math.remainder``)."""
    absx, absy = abs(x), abs(y)
    m = absx % absy
    c = absy - m
    if m < c:
        rem = m
    elif m > c:
        rem = -c
    else:  # half-way: n even
        rem = m - 2.0 * ((0.5 * (absx - m)) % absy)
    return math.copysign(1.0, x) * rem


@jit
def _chi2_999(n):
    """99.9 % chi-square quantile of ``n`` degrees of freedom (Wilson-Hilferty), ``n >= 1``."""
    k = float(n)
    h = 2.0 / (9.0 * k)
    return k * (1.0 - h + 3.090232 * math.sqrt(h)) ** 3


@jit
def _inv_variance(c, var_rho_k, var_phi_k):
    """``1 / s_k^2`` of one return whose beam is at ``cos(phi_k - alpha) = c`` to the normal."""
    c2 = max(c * c, GRAZING_FLOOR)
    return 1.0 / (var_rho_k * c2 + var_phi_k * (1.0 - c2))


@jit
def _fit_weight(c, var_rho_k, var_phi_k, angular):
    """:func:`_inv_variance`, without the angular term where ``angular`` is off (it is zero)."""
    c2 = max(c * c, GRAZING_FLOOR)
    if angular:
        return 1.0 / (var_rho_k * c2 + var_phi_k * (1.0 - c2))
    return 1.0 / (var_rho_k * c2)


# ---------------------------------------------------------------------- clusters and splitting
@jit
def split_segments(
    x, y, rho, phi, sig, beam, lam, bp_sigma, max_missing, min_points, split_distance, split_sigma
):
    """Clusters by the adaptive breakpoint test, then the recursive end-point split of each.

    Returns ``(s, e)``: first and last return (inclusive) of each segment, in scan order; a
    split point ends one segment and starts the next.
    """
    n = x.size
    c_start = np.empty(n, np.int64)
    c_end = np.empty(n, np.int64)
    nc = 0
    c0 = 0
    for i in range(n - 1):
        dphi = abs(phi[i + 1] - phi[i])
        jump = math.hypot(x[i + 1] - x[i], y[i + 1] - y[i])
        wide = dphi >= lam
        reach = rho[i] * math.sin(dphi) / math.sin(1.0 if wide else lam - dphi)
        reach += bp_sigma * math.hypot(sig[i], sig[i + 1])
        if wide or jump > reach or beam[i + 1] - beam[i] > max_missing + 1:
            if i - c0 + 1 >= min_points:
                c_start[nc] = c0
                c_end[nc] = i
                nc += 1
            c0 = i + 1
    if n - c0 >= min_points:
        c_start[nc] = c0
        c_end[nc] = n - 1
        nc += 1

    out_s = np.empty(n, np.int64)
    out_e = np.empty(n, np.int64)
    stack_s = np.empty(n, np.int64)
    stack_e = np.empty(n, np.int64)
    k = 0
    for c in range(nc):
        depth = 1
        stack_s[0] = c_start[c]
        stack_e[0] = c_end[c]
        while depth:
            depth -= 1
            a, b = stack_s[depth], stack_e[depth]
            if b - a - 1 <= 0:
                out_s[k], out_e[k] = a, b
                k += 1
                continue
            ax, ay = x[a], y[a]
            dx, dy = x[b] - ax, y[b] - ay
            norm = math.hypot(dx, dy)
            if not norm > 0.0:
                norm = 1.0
            best = -1.0
            cut = a
            for i in range(a + 1, b):
                ratio = (
                    abs(dx * (y[i] - ay) - dy * (x[i] - ax)) / norm / (split_distance + split_sigma * sig[i])
                )
                if ratio > best:  # the first point of the greatest ratio
                    best = ratio
                    cut = i
            if best > 1.0:
                stack_s[depth], stack_e[depth] = cut, b  # the right part after the left one
                stack_s[depth + 1], stack_e[depth + 1] = a, cut
                depth += 2
            else:
                out_s[k], out_e[k] = a, b
                k += 1
    return out_s[:k].copy(), out_e[:k].copy()


# ----------------------------------------------------------------------------------- fitting
@jit
def fit_groups(
    x, y, cphi, sphi, var_rho, var_phi, pts, off, alpha0, max_iterations, tolerance, with_covariance
):
    """Maximum-likelihood lines (8.22)-(8.24) of point groups, iterated together.

    Each iteration fits the weighted total-least-squares line of every group for the weights of
    the previous ``alpha``; the iterations stop when no group's ``alpha`` changed by
    ``tolerance`` or more (one criterion for all groups) or after ``max_iterations``.

    Returns ``(alpha, r, cov, t_lo, t_hi)``: shapes ``(g,)``, ``(g,)``, ``(g, 2, 2)`` (the
    covariance (8.24), zeros without ``with_covariance``) and the least and greatest along-line
    coordinate ``-x sin(alpha) + y cos(alpha)`` of each group's returns [m].
    """
    cx, cy, dx, dy, angular = _centred(x, y, var_phi, pts, off)
    alpha, r = _fit_iterate(
        cphi, sphi, var_rho, var_phi, pts, off, alpha0, max_iterations, tolerance, cx, cy, dx, dy, angular
    )
    cov, t_lo, t_hi = _fit_finish(
        cphi, sphi, var_rho, var_phi, pts, off, alpha, cx, cy, dx, dy, angular, with_covariance
    )
    return alpha, r, cov, t_lo, t_hi


@jit
def _centred(x, y, var_phi, pts, off):
    """Each group's mean ``(cx, cy)``, the returns about it ``(dx, dy)``, and whether any return
    has an angular variance: the first step of :func:`fit_groups`."""
    g = off.size - 1
    k_all = pts.size
    angular = False
    for q in range(k_all):
        if var_phi[pts[q]] != 0.0:
            angular = True
            break
    cx = np.empty(g)
    cy = np.empty(g)
    dx = np.empty(k_all)
    dy = np.empty(k_all)
    for j in range(g):
        sx = 0.0
        sy = 0.0
        for q in range(off[j], off[j + 1]):
            sx += x[pts[q]]
            sy += y[pts[q]]
        cnt = float(off[j + 1] - off[j])
        cx[j] = sx / cnt
        cy[j] = sy / cnt
        for q in range(off[j], off[j + 1]):
            dx[q] = x[pts[q]] - cx[j]
            dy[q] = y[pts[q]] - cy[j]
    return cx, cy, dx, dy, angular


@jit
def _fit_iterate(
    cphi, sphi, var_rho, var_phi, pts, off, alpha0, max_iterations, tolerance, cx, cy, dx, dy, angular
):
    """The iterations of :func:`fit_groups`: ``(alpha, r)`` of every group."""
    g = off.size - 1
    alpha = alpha0.copy()
    r = np.zeros(g)
    new = np.empty(g)
    for it in range(max_iterations):
        for j in range(g):
            ca, sa = math.cos(alpha[j]), math.sin(alpha[j])
            s0 = s1 = s2 = s3 = s4 = s5 = 0.0
            for q in range(off[j], off[j + 1]):
                p = pts[q]
                w = _fit_weight(cphi[p] * ca + sphi[p] * sa, var_rho[p], var_phi[p], angular)
                u, v = dx[q], dy[q]
                s0 += w
                s1 += u * w
                s2 += v * w
                s3 += u * u * w
                s4 += v * v * w
                s5 += u * v * w
            mx, my = s1 / s0, s2 / s0
            sxx = s3 / s0 - mx * mx
            syy = s4 / s0 - my * my
            sxy = s5 / s0 - mx * my
            a_new = 0.5 * math.atan2(-2.0 * sxy, syy - sxx)  # weighted total least squares normal
            rr = (cx[j] + mx) * math.cos(a_new) + (cy[j] + my) * math.sin(a_new)
            if rr < 0.0:
                a_new += math.pi
            new[j] = a_new
            r[j] = abs(rr)
        if it == max_iterations - 1:
            for j in range(g):
                alpha[j] = _wrap(new[j])
            break
        step = 0.0
        for j in range(g):
            step = max(step, abs(_wrap(new[j] - alpha[j])))
            alpha[j] = _wrap(new[j])
        if step < tolerance:
            break
    return alpha, r


@jit
def _fit_finish(cphi, sphi, var_rho, var_phi, pts, off, alpha, cx, cy, dx, dy, angular, with_covariance):
    """The extent along each line and (with ``with_covariance``) the covariance (8.24) of the
    lines of :func:`_fit_iterate`: ``(cov, t_lo, t_hi)`` as returned by :func:`fit_groups`."""
    g = off.size - 1
    cov = np.zeros((g, 2, 2))
    t_lo = np.empty(g)
    t_hi = np.empty(g)
    for j in range(g):
        sa, ca = math.sin(alpha[j]), math.cos(alpha[j])
        t0 = -cx[j] * sa + cy[j] * ca  # along-line coordinate of the group's mean
        sw = st = stt = 0.0
        lo = math.inf
        hi = -math.inf
        for q in range(off[j], off[j + 1]):
            tc = -dx[q] * sa + dy[q] * ca
            t = tc + t0
            lo = min(lo, t)
            hi = max(hi, t)
            if with_covariance:
                p = pts[q]
                w = _fit_weight(cphi[p] * ca + sphi[p] * sa, var_rho[p], var_phi[p], angular)
                wt = w * tc
                sw += w
                st += wt
                stt += wt * tc
        t_lo[j] = lo
        t_hi[j] = hi
        if with_covariance:
            # Inverse Fisher information of (alpha, r); its determinant computed centred.
            det = sw * stt - st * st
            s1 = st + t0 * sw  # sum w t
            s2 = stt + 2.0 * t0 * st + t0 * t0 * sw  # sum w t^2
            cov[j, 0, 0] = sw / det
            cov[j, 0, 1] = s1 / det
            cov[j, 1, 0] = s1 / det
            cov[j, 1, 1] = s2 / det
    return cov, t_lo, t_hi


@jit
def _ranges(s, stop, use):
    """``(pts, off)`` of the segments ``[s_k, stop_k)`` with ``use[k]``."""
    g = 0
    total = 0
    for k in range(s.size):
        if use[k]:
            g += 1
            total += stop[k] - s[k]
    pts = np.empty(total, np.int64)
    off = np.empty(g + 1, np.int64)
    off[0] = 0
    j = 0
    q = 0
    for k in range(s.size):
        if use[k]:
            for p in range(s[k], stop[k]):
                pts[q] = p
                q += 1
            j += 1
            off[j] = q
    return pts, off


# ------------------------------------------------------------------ boundaries, absorb, cuts
@jit
def _best_boundary(x, y, cphi, sphi, var_rho, var_phi, lo, hi, a1, r1, a2, r2):
    """First return of the second of two segments over ``[lo, hi)`` with the least residual.

    The returns before the boundary are scored against line 1, the rest against line 2
    (squared distance over its variance); the first boundary of the least total wins.
    """
    c1, s1 = math.cos(a1), math.sin(a1)
    c2_, s2_ = math.cos(a2), math.sin(a2)
    total_b = 0.0
    for p in range(lo, hi):
        d = x[p] * c2_ + y[p] * s2_ - r2
        total_b += d * d * _inv_variance(cphi[p] * c2_ + sphi[p] * s2_, var_rho[p], var_phi[p])
    cum_a = 0.0
    cum_b = 0.0
    best = math.inf
    best_q = 0
    for q in range(hi - lo - 1):  # left part = positions 0 .. q
        p = lo + q
        d = x[p] * c1 + y[p] * s1 - r1
        cum_a += d * d * _inv_variance(cphi[p] * c1 + sphi[p] * s1, var_rho[p], var_phi[p])
        d = x[p] * c2_ + y[p] * s2_ - r2
        cum_b += d * d * _inv_variance(cphi[p] * c2_ + sphi[p] * s2_, var_rho[p], var_phi[p])
        cost = cum_a + total_b - cum_b
        if cost < best:
            best = cost
            best_q = q
    return lo + best_q + 1


@jit
def _absorb(x, y, cphi, sphi, var_rho, var_phi, s, stop, shared, alpha, r, absorb_points):
    """Hand short segments' returns to neighbouring lines that explain them; ``s`` in place.

    See :func:`baselines.features.lines._absorb` (the same test). Returns whether any segment
    was dissolved.
    """
    n_seg = s.size
    count = stop - s
    big = count >= absorb_points
    left_ok = np.zeros(n_seg, np.bool_)
    right_ok = np.zeros(n_seg, np.bool_)
    for k in range(n_seg - 1):
        left_ok[k + 1] = shared[k] and big[k]
        right_ok[k] = shared[k] and big[k + 1]
    changed = False
    zl = np.empty(x.size + 1)
    zr = np.empty(x.size + 1)
    for k in range(n_seg):
        if not (count[k] > 0 and not big[k] and (left_ok[k] or right_ok[k])):
            continue
        lo, hi = s[k], stop[k]
        n = hi - lo
        # zl[q]: the first q returns scored against the left line; zr[q]: the rest, right line.
        zl[0] = 0.0
        if left_ok[k]:
            a, rr = alpha[k - 1], r[k - 1]
            ca, sa = math.cos(a), math.sin(a)
            acc = 0.0
            for q in range(n):
                p = lo + q
                d = x[p] * ca + y[p] * sa - rr
                acc += d * d * _inv_variance(cphi[p] * ca + sphi[p] * sa, var_rho[p], var_phi[p])
                zl[q + 1] = acc
        else:
            for q in range(n):
                zl[q + 1] = math.inf
        zr[n] = 0.0
        if right_ok[k]:
            a, rr = alpha[k + 1], r[k + 1]
            ca, sa = math.cos(a), math.sin(a)
            acc = 0.0
            for q in range(n - 1, -1, -1):
                p = lo + q
                d = x[p] * ca + y[p] * sa - rr
                acc += d * d * _inv_variance(cphi[p] * ca + sphi[p] * sa, var_rho[p], var_phi[p])
                zr[q] = acc
        else:
            for q in range(n):
                zr[q] = math.inf
        best = math.inf
        best_q = 0
        for q in range(n + 1):
            cost = zl[q] + zr[q]
            if cost < best:
                best = cost
                best_q = q
        if best < _chi2_999(n):
            cut = lo + best_q
            s[k] = cut
            if right_ok[k]:
                s[k + 1] = cut
            changed = True
    return changed


@jit
def _misfit_cut(x, y, cphi, sphi, var_rho, var_phi, lo, hi, a, r, min_points):
    """Where to cut the segment ``[lo, hi)`` if its returns fail the chi-square test of its line.

    The cut (first return of the second part, ``min_points`` or more returns either side) is
    where two weighted total-least-squares lines, with the weights of the current line, leave
    the least residual (prefix sums of the centred moments). Returns -1 if the segment passes.
    """
    n = hi - lo
    ca, sa = math.cos(a), math.sin(a)
    w = np.empty(n)
    chi = 0.0
    mx = 0.0
    my = 0.0
    for q in range(n):
        p = lo + q
        w[q] = _inv_variance(cphi[p] * ca + sphi[p] * sa, var_rho[p], var_phi[p])
        d = x[p] * ca + y[p] * sa - r
        chi += w[q] * d * d
        mx += x[p]
        my += y[p]
    if not chi > _chi2_999(n - 2):
        return -1
    mx /= n
    my /= n
    mom = np.empty((n, 6))
    acc = np.zeros(6)
    for q in range(n):
        p = lo + q
        xf, yf = x[p] - mx, y[p] - my
        wx, wy = w[q] * xf, w[q] * yf
        acc[0] += w[q]
        acc[1] += wx
        acc[2] += wy
        acc[3] += wx * xf
        acc[4] += wy * yf
        acc[5] += wx * yf
        for c in range(6):
            mom[q, c] = acc[c]
    best = math.inf
    best_q = min_points
    for q in range(min_points, n - min_points + 1):
        cost = 0.0
        for part in range(2):
            if part == 0:
                sw, sx, sy = mom[q - 1, 0], mom[q - 1, 1], mom[q - 1, 2]
                sxx, syy, sxy = mom[q - 1, 3], mom[q - 1, 4], mom[q - 1, 5]
            else:
                sw = acc[0] - mom[q - 1, 0]
                sx = acc[1] - mom[q - 1, 1]
                sy = acc[2] - mom[q - 1, 2]
                sxx = acc[3] - mom[q - 1, 3]
                syy = acc[4] - mom[q - 1, 4]
                sxy = acc[5] - mom[q - 1, 5]
            a_ = sxx - sx * sx / sw
            c_ = syy - sy * sy / sw
            b_ = sxy - sx * sy / sw
            cost += 0.5 * (a_ + c_) - math.sqrt(0.25 * (a_ - c_) ** 2 + b_ * b_)  # least eigenvalue
        if cost < best:
            best = cost
            best_q = q
    return lo + best_q


@jit
def _stops(s, e, shared):
    """End (exclusive) of each segment: the next segment's start after a shared split point."""
    n_seg = s.size
    stop = np.empty(n_seg, np.int64)
    for k in range(n_seg):
        stop[k] = s[k + 1] if shared[k] else e[k] + 1
        stop[k] = max(stop[k], s[k])
    return stop


@jit
def segment_lines(x, y, cphi, sphi, var_rho, var_phi, s, e, absorb_points, max_refits, min_points, tolerance):
    """Step 2 of the extraction: fit, move boundaries, absorb short pieces, cut misfits.

    Returns ``(s, stop, count, alpha, r, cov, length)`` of the final segments: ``cov`` and
    ``length`` (extent along the line [m]) are zero for segments of fewer than two returns.
    ``s`` is empty when no segment has two returns.
    """
    n_seg = s.size
    shared = np.zeros(n_seg, np.bool_)
    for k in range(n_seg - 1):
        shared[k] = s[k + 1] == e[k]
    stop = _stops(s, e, shared)
    alpha = np.empty(n_seg)
    for k in range(n_seg):
        alpha[k] = math.atan2(x[e[k]] - x[s[k]], y[s[k]] - y[e[k]])  # the chord's normal
    final = False
    empty = np.zeros(0, np.int64)
    for passes in range(2 + max_refits):
        n_seg = s.size
        # Plain loops rather than array expressions here and below: they compile much faster.
        count = np.empty(n_seg, np.int64)
        fit = np.empty(n_seg, np.bool_)
        alpha0 = np.empty(n_seg)
        n_fit = 0
        for k in range(n_seg):
            count[k] = max(stop[k] - s[k], 0)
            fit[k] = count[k] >= 2
            if fit[k]:
                alpha0[n_fit] = alpha[k]
                n_fit += 1
        if n_fit == 0:
            return empty, empty, empty, np.zeros(0), np.zeros(0), np.zeros((0, 2, 2)), np.zeros(0)
        pts, off = _ranges(s, stop, fit)
        last = final and passes == 1 + max_refits
        cx, cy, dx, dy, angular = _centred(x, y, var_phi, pts, off)
        alpha_f, r_f = _fit_iterate(
            cphi, sphi, var_rho, var_phi, pts, off, alpha0[:n_fit],
            # The weights hardly depend on alpha: two steps from the chord, one from a fit.
            1 if passes == 1 else 2, tolerance, cx, cy, dx, dy, angular,
        )  # fmt: skip
        alpha = np.zeros(n_seg)
        r = np.zeros(n_seg)
        j = 0
        for k in range(n_seg):
            if fit[k]:
                alpha[k], r[k] = alpha_f[j], r_f[j]
                j += 1
        if final:
            cuts = np.full(n_seg, -1, np.int64)
            n_cuts = 0
            if not last:
                for k in range(n_seg):
                    if count[k] >= 2 * min_points:
                        cuts[k] = _misfit_cut(
                            x, y, cphi, sphi, var_rho, var_phi, s[k], stop[k], alpha[k], r[k], min_points
                        )
                        if cuts[k] >= 0:
                            n_cuts += 1
            if n_cuts == 0:
                # The covariance and extent only of the fit that ends the passes.
                cov_f, lo_f, hi_f = _fit_finish(  # (n_cuts == 0: True, typed bool, not a literal)
                    cphi, sphi, var_rho, var_phi, pts, off, alpha_f, cx, cy, dx, dy, angular, n_cuts == 0
                )
                cov = np.zeros((n_seg, 2, 2))
                length = np.zeros(n_seg)
                j = 0
                for k in range(n_seg):
                    if fit[k]:
                        cov[k, 0, 0], cov[k, 0, 1] = cov_f[j, 0, 0], cov_f[j, 0, 1]
                        cov[k, 1, 0], cov[k, 1, 1] = cov_f[j, 1, 0], cov_f[j, 1, 1]
                        length[k] = hi_f[j] - lo_f[j]
                        j += 1
                return s, stop, count, alpha, r, cov, length
            # Each cut segment becomes two, both started from its line.
            s2 = np.empty(n_seg + n_cuts, np.int64)
            e2 = np.empty(n_seg + n_cuts, np.int64)
            shared2 = np.empty(n_seg + n_cuts, np.bool_)
            alpha2 = np.empty(n_seg + n_cuts)
            j = 0
            for k in range(n_seg):
                if cuts[k] >= 0:
                    s2[j], e2[j], shared2[j], alpha2[j] = s[k], cuts[k], True, alpha[k]
                    j += 1
                    s2[j], e2[j], shared2[j], alpha2[j] = cuts[k], e[k], shared[k], alpha[k]
                else:
                    s2[j], e2[j], shared2[j], alpha2[j] = s[k], e[k], shared[k], alpha[k]
                j += 1
            s, e, shared, alpha = s2, e2, shared2, alpha2
            stop = _stops(s, e, shared)
            continue
        final = True
        # Each boundary between two segments of a cluster moves to where the lines fit best.
        s_old = s
        s = s.copy()
        moved = False
        for k in range(n_seg - 1):
            if shared[k] and count[k] >= 3 and count[k + 1] >= 3:
                s[k + 1] = _best_boundary(
                    x,
                    y,
                    cphi,
                    sphi,
                    var_rho,
                    var_phi,
                    s_old[k],
                    stop[k + 1],
                    alpha[k],
                    r[k],
                    alpha[k + 1],
                    r[k + 1],
                )
                moved = True
        if moved:
            for k in range(1, n_seg):
                s[k] = max(s[k], s[k - 1])
            stop = _stops(s, e, shared)
        # Short pieces go to their neighbours, judged by the same lines.
        if _absorb(x, y, cphi, sphi, var_rho, var_phi, s, stop, shared, alpha, r, absorb_points):
            for k in range(1, n_seg):
                s[k] = max(s[k], s[k - 1])
            stop = _stops(s, e, shared)
    return empty, empty, empty, np.zeros(0), np.zeros(0), np.zeros((0, 2, 2)), np.zeros(0)  # not reached


# ---------------------------------------------------------------------------------- merging
@jit
def _extent(a, ends, lo_row, hi_row):
    """Least and greatest along-line coordinate of the end-point rows ``[lo_row, hi_row)``."""
    sa, ca = math.sin(a), math.cos(a)
    lo = math.inf
    hi = -math.inf
    for k in range(lo_row, hi_row):
        t = -ends[k, 0] * sa + ends[k, 1] * ca
        lo = min(lo, t)
        hi = max(hi, t)
    return lo, hi


@jit
def _stable_order(v):
    """Indices that sort ``v`` ascending, equal values in their given order: what
    ``numpy.argsort(v, kind="stable")`` returns for values without NaN (a bottom-up merge sort
    in plain loops, cheaper to compile than numba's ``argsort``)."""
    n = v.size
    order = np.empty(n, np.int64)
    for k in range(n):
        order[k] = k
    tmp = np.empty(n, np.int64)
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            i, j, k = lo, mid, lo
            while i < mid and j < hi:
                if v[order[j]] < v[order[i]]:  # the left one first when equal: stable
                    tmp[k] = order[j]
                    j += 1
                else:
                    tmp[k] = order[i]
                    i += 1
                k += 1
            while i < mid:
                tmp[k] = order[i]
                i += 1
                k += 1
            while j < hi:
                tmp[k] = order[j]
                j += 1
                k += 1
        order, tmp = tmp, order
        width *= 2
    return order


@jit
def merge_groups(alpha, r, cov, ends, gate, qa, qr, max_gap):
    """:func:`baselines.features.merge.merge_groups` (the same greedy test): group labels.

    ``ends`` has shape ``(m, 2, 2)``; ``qa``, ``qr`` are the model variances of ``alpha`` and
    ``r``. Labels are numbered in order of each group's first line.
    """
    m = alpha.size
    n_pairs = m * (m - 1) // 2
    d2 = np.empty(n_pairs)
    pi_ = np.empty(n_pairs, np.int64)
    pj = np.empty(n_pairs, np.int64)
    q = 0
    for i in range(m):  # every pair i < j once, in row-major order
        for j in range(i + 1, m):
            da = _wrap(alpha[j] - alpha[i])
            dr = r[j] - r[i]
            s00 = cov[i, 0, 0] + cov[j, 0, 0] + qa
            s01 = cov[i, 0, 1] + cov[j, 0, 1]
            s10 = cov[i, 1, 0] + cov[j, 1, 0]
            s11 = cov[i, 1, 1] + cov[j, 1, 1] + qr
            dist = (s11 * (da * da) - 2.0 * s01 * da * dr + s00 * (dr * dr)) / (s00 * s11 - s01 * s10)
            if dist < gate:
                d2[q], pi_[q], pj[q] = dist, i, j
                q += 1
    group = np.arange(m)
    order = _stable_order(d2[:q])  # (a slice: a count argument compiled twice, once as literal 0)
    # Per group: (alpha, r), covariance (p11, p12, p22) and its end points (rows of g_ends).
    g_a = alpha.copy()
    g_r = r.copy()
    g_c = np.empty((m, 3))
    for k in range(m):
        g_c[k, 0], g_c[k, 1], g_c[k, 2] = cov[k, 0, 0], cov[k, 0, 1], cov[k, 1, 1]
    g_ends = np.empty((m, 2 * m, 2))
    g_n = np.full(m, 2, np.int64)
    for k in range(m):
        for c in range(2):
            g_ends[k, 0, c] = ends[k, 0, c]
            g_ends[k, 1, c] = ends[k, 1, c]
    for o in order:
        a, b = group[pi_[o]], group[pj[o]]
        if a == b:
            continue
        a1, r1, a2, r2 = g_a[a], g_r[a], g_a[b], g_r[b]
        p11, p12, p22 = g_c[a, 0], g_c[a, 1], g_c[a, 2]
        q11, q12, q22 = g_c[b, 0], g_c[b, 1], g_c[b, 2]
        da = _remainder(a2 - a1, _TWO_PI)
        dr = r2 - r1
        s11, s12, s22 = p11 + q11 + qa, p12 + q12, p22 + q22 + qr
        if (s22 * da * da - 2.0 * s12 * da * dr + s11 * dr * dr) / (s11 * s22 - s12 * s12) >= gate:
            continue
        # Information-form fusion of the two estimates.
        d1, d2_ = p11 * p22 - p12 * p12, q11 * q22 - q12 * q12
        i10, i11, i12 = p22 / d1, -p12 / d1, p11 / d1
        i20, i21, i22 = q22 / d2_, -q12 / d2_, q11 / d2_
        f11, f12, f22 = i10 + i20, i11 + i21, i12 + i22
        fd = f11 * f22 - f12 * f12
        c11, c12, c22 = f22 / fd, -f12 / fd, f11 / fd
        v1 = i10 * a1 + i11 * r1 + i20 * (a1 + da) + i21 * r2
        v2 = i11 * a1 + i12 * r1 + i21 * (a1 + da) + i22 * r2
        f_a = _remainder(c11 * v1 + c12 * v2, _TWO_PI)
        f_r = c12 * v1 + c22 * v2
        if math.isfinite(max_gap):
            lo_a, hi_a = _extent(f_a, g_ends[a], 0, g_n[a])
            lo_b, hi_b = _extent(f_a, g_ends[b], 0, g_n[b])
            if max(lo_a, lo_b) - min(hi_a, hi_b) > max_gap:
                continue
        keep, gone = min(a, b), max(a, b)
        for k in range(m):
            if group[k] == gone:
                group[k] = keep
        # The kept group's end points: those of group a, then of group b.
        na, nb = g_n[a], g_n[b]
        both = np.empty((na + nb, 2))
        for k in range(na):
            both[k, 0], both[k, 1] = g_ends[a, k, 0], g_ends[a, k, 1]
        for k in range(nb):
            both[na + k, 0], both[na + k, 1] = g_ends[b, k, 0], g_ends[b, k, 1]
        for k in range(na + nb):
            g_ends[keep, k, 0], g_ends[keep, k, 1] = both[k, 0], both[k, 1]
        g_n[keep] = na + nb
        g_a[keep], g_r[keep] = f_a, f_r
        g_c[keep, 0], g_c[keep, 1], g_c[keep, 2] = c11, c12, c22
    return _renumber(group)


@jit
def _renumber(labels):
    """Labels ``0 .. g-1`` in order of each label's first appearance."""
    m = labels.size
    out = np.empty(m, np.int64)
    top = 0
    for k in range(m):
        top = max(top, labels[k])
    seen = np.full(top + 1, -1, np.int64)
    g = 0
    for k in range(m):
        if seen[labels[k]] < 0:
            seen[labels[k]] = g
            g += 1
        out[k] = seen[labels[k]]
    return out


@jit
def _take(alpha, r, m22, rows):
    """``alpha[rows]``, ``r[rows]`` (shapes ``(n,)``) and ``m22[rows]`` (shape ``(n, 2, 2)``)."""
    a2 = np.empty(rows.size)
    r2 = np.empty(rows.size)
    m2 = np.empty((rows.size, 2, 2))
    for o in range(rows.size):
        a2[o] = alpha[rows[o]]
        r2[o] = r[rows[o]]
        for a in range(2):
            for b in range(2):
                m2[o, a, b] = m22[rows[o], a, b]
    return a2, r2, m2


@jit
def _ends(alpha, r, t_lo, t_hi):
    """End points ``r n + t d`` of lines, shape ``(m, 2, 2)`` [m]."""
    out = np.empty((alpha.size, 2, 2))
    for k in range(alpha.size):
        ca, sa = math.cos(alpha[k]), math.sin(alpha[k])
        bx, by = r[k] * ca, r[k] * sa
        out[k, 0, 0] = bx + t_lo[k] * -sa
        out[k, 0, 1] = by + t_lo[k] * ca
        out[k, 1, 0] = bx + t_hi[k] * -sa
        out[k, 1, 1] = by + t_hi[k] * ca
    return out


@jit
def extract(
    x, y, rho, phi, cphi, sphi, sig, beam, lam, bp_sigma, max_missing, split_distance, split_sigma,
    angle_sigma, absorb_points, max_refits, min_points, min_length, merge, gate, qa, qr,
    max_gap, max_iterations, tolerance,
):  # fmt: skip
    """Lines of one scan's valid returns, steps 1-3 of :func:`baselines.features.lines.extract_lines`.

    Returns ``(alpha, r, cov, ends, idx, idx_off, pieces, piece_off)`` of the lines ordered by
    their first beam: shapes ``(L,)``, ``(L,)``, ``(L, 2, 2)``, ``(L, 2, 2)``; line ``k``'s beam
    indices are ``idx[idx_off[k]:idx_off[k + 1]]`` (increasing) and its pieces' end points
    ``pieces[piece_off[k]:piece_off[k + 1]]`` (two rows a piece).
    """
    var_rho = np.empty(rho.size)
    var_phi = np.empty(rho.size)
    for p in range(rho.size):
        var_rho[p] = sig[p] * sig[p]
        v = rho[p] * angle_sigma
        var_phi[p] = v * v
    s, e = split_segments(
        x, y, rho, phi, sig, beam, lam, bp_sigma, max_missing, min_points, split_distance, split_sigma
    )
    s, stop, count, alpha, r, cov, length = segment_lines(
        x, y, cphi, sphi, var_rho, var_phi, s, e, absorb_points, max_refits, min_points, tolerance
    )
    # Keep segments with enough points and long enough (legs, clutter out) for merging.
    keep = np.empty(s.size, np.bool_)
    for k in range(s.size):
        keep[k] = count[k] >= min_points and length[k] >= min_length
    pts, off = _ranges(s, stop, keep)
    rows = np.empty(off.size - 1, np.int64)
    j = 0
    for k in range(s.size):
        if keep[k]:
            rows[j] = k
            j += 1
    alpha, r, cov = _take(alpha, r, cov, rows)
    m = alpha.size
    t_lo = np.empty(m)
    t_hi = np.empty(m)
    for j in range(m):
        sa, ca = math.sin(alpha[j]), math.cos(alpha[j])
        lo = math.inf
        hi = -math.inf
        for q in range(off[j], off[j + 1]):
            t = -x[pts[q]] * sa + y[pts[q]] * ca
            lo = min(lo, t)
            hi = max(hi, t)
        t_lo[j] = lo
        t_hi[j] = hi
    ends = _ends(alpha, r, t_lo, t_hi)

    # 3. Merge collinear segments anywhere in the scan and refit them from all their points.
    pieces = ends
    groups = np.arange(m)
    if merge and m > 1:
        groups = merge_groups(alpha, r, cov, ends, gate, qa, qr, max_gap)
        for attempt in range(2):
            g = 0
            for k in range(m):
                g = max(g, groups[k] + 1)
            if g == m:
                break
            # The returns of each group, segment by segment (each group's in scan order).
            g_pts = np.empty(pts.size, np.int64)
            g_off = np.zeros(g + 1, np.int64)
            q = 0
            for j in range(g):
                for k in range(m):
                    if groups[k] == j:
                        for o in range(off[k], off[k + 1]):
                            g_pts[q] = pts[o]
                            q += 1
                g_off[j + 1] = q
            # Start each group from its largest segment's fit (the last of equal size).
            lead = np.full(g, -1, np.int64)
            for k in range(m):
                if (
                    lead[groups[k]] < 0
                    or off[k + 1] - off[k] >= off[lead[groups[k]] + 1] - off[lead[groups[k]]]
                ):
                    lead[groups[k]] = k
            alpha_lead = np.empty(g)
            for j in range(g):
                alpha_lead[j] = alpha[lead[j]]
            alpha_g, r_g, cov_g, lo_g, hi_g = fit_groups(
                x,
                y,
                cphi,
                sphi,
                var_rho,
                var_phi,
                g_pts,
                g_off,
                alpha_lead,
                min(max_iterations, 3),
                tolerance,
                merge,
            )  # (merge is True here; a variable, so that this call shares the compiled fit)
            # A merged line must still explain its returns (a short piece's wide covariance
            # passes the Mahalanobis gate even 5 sigma off the wall): else its pieces stay apart.
            members = np.zeros(g, np.int64)
            for k in range(m):
                members[groups[k]] += 1
            bad = np.zeros(g, np.bool_)
            any_bad = False
            for j in range(g):
                a = alpha_g[j]
                ca, sa = math.cos(a), math.sin(a)
                chi = 0.0
                for o in range(g_off[j], g_off[j + 1]):
                    p = g_pts[o]
                    d = x[p] * ca + y[p] * sa - r_g[j]
                    chi += d * d * _inv_variance(cphi[p] * ca + sphi[p] * sa, var_rho[p], var_phi[p])
                bad[j] = members[j] > 1 and chi > _chi2_999(max(g_off[j + 1] - g_off[j] - 2, 1))
                any_bad = any_bad or bad[j]
            if any_bad and attempt == 0:
                # Each segment of a failing group in a group of its own.
                for k in range(m):
                    if bad[groups[k]]:
                        groups[k] = g + k
                groups = _renumber(groups)
                continue
            alpha, r, cov = alpha_g, r_g, cov_g
            t_lo, t_hi = lo_g, hi_g
            ends = _ends(alpha, r, t_lo, t_hi)
            pts, off, m = g_pts, g_off, g
            break

    # Filtering: enough points and long enough; the lines in order of their first beam.
    n_lines = 0
    first = np.empty(m, np.int64)
    kept = np.empty(m, np.int64)
    for j in range(m):
        if off[j + 1] - off[j] >= min_points and t_hi[j] - t_lo[j] >= min_length:
            lowest = pts[off[j]]
            for o in range(off[j], off[j + 1]):
                lowest = min(lowest, pts[o])
            first[n_lines] = lowest
            kept[n_lines] = j
            n_lines += 1
    # In order of the first beam (distinct; a few lines: insertion sort).
    for o in range(1, n_lines):
        f, line = first[o], kept[o]
        q = o
        while q > 0 and first[q - 1] > f:
            first[q], kept[q] = first[q - 1], kept[q - 1]
            q -= 1
        first[q], kept[q] = f, line
    kept = kept[:n_lines]
    idx_off = np.zeros(n_lines + 1, np.int64)
    piece_off = np.zeros(n_lines + 1, np.int64)
    for o, line in enumerate(kept):
        idx_off[o + 1] = idx_off[o] + off[line + 1] - off[line]
        n_pieces = 0
        for k in range(groups.size):
            if groups[k] == line:
                n_pieces += 1
        piece_off[o + 1] = piece_off[o] + 2 * n_pieces
    idx = np.empty(idx_off[n_lines], np.int64)
    out_pieces = np.empty((piece_off[n_lines], 2))
    for o, line in enumerate(kept):
        # A line's returns are in scan order (its segments in turn), so its beams increase.
        for q in range(off[line + 1] - off[line]):
            idx[idx_off[o] + q] = beam[pts[off[line] + q]]
        row = piece_off[o]
        for k in range(groups.size):
            if groups[k] == line:
                for c in range(2):
                    out_pieces[row, c] = pieces[k, 0, c]
                    out_pieces[row + 1, c] = pieces[k, 1, c]
                row += 2
    ends = _take(alpha, r, ends, kept)[2]
    alpha, r, cov = _take(alpha, r, cov, kept)
    return alpha, r, cov, ends, idx, idx_off, out_pieces, piece_off


# ---------------------------------------------------------------------------------- corners
@jit
def corners(alpha, r, cov, pieces, piece_off, min_sin, max_distance):
    """Corners of lines (8.25)-(8.27), see :func:`baselines.features.corners.extract_corners`.

    ``pieces[piece_off[k]:piece_off[k + 1]]`` are line ``k``'s piece end points (two rows a
    piece). Returns ``(pairs, position, angle, direction, full, convex)`` of the corners in the
    order of their line pairs: shapes ``(q, 2)``, ``(q, 2)``, ``(q,)``, ``(q,)``, ``(q, 4, 4)``,
    ``(q,)``.
    """
    m = alpha.size
    n_max = m * (m - 1) // 2
    pairs = np.empty((n_max, 2), np.int64)
    position = np.empty((n_max, 2))
    angle = np.empty(n_max)
    direction = np.empty(n_max)
    full = np.empty((n_max, 4, 4))
    convex = np.empty(n_max, np.bool_)
    jac = np.zeros((4, 4))
    block = np.zeros((4, 4))
    tmp = np.empty((4, 4))
    near = np.empty(2, np.int64)
    dirs = np.empty((2, 2))
    nq = 0
    for i in range(m):
        for j in range(i + 1, m):
            if not abs(math.sin(alpha[j] - alpha[i])) >= min_sin - 1e-12:
                continue
            c1, s1 = math.cos(alpha[i]), math.sin(alpha[i])
            c2, s2 = math.cos(alpha[j]), math.sin(alpha[j])
            det = c1 * s2 - s1 * c2  # sin(alpha_2 - alpha_1)
            # A^-1 = [[s2, -s1], [-c2, c1]] / det
            i00, i01, i10, i11 = s2 / det, -s1 / det, -c2 / det, c1 / det
            px = i00 * r[i] + i01 * r[j]
            py = i10 * r[i] + i11 * r[j]
            # The nearest piece end of each line must be close to the intersection.
            real = True
            for side in range(2):
                line = i if side == 0 else j
                best = math.inf
                near[side] = piece_off[line]
                for k in range(piece_off[line], piece_off[line + 1]):
                    d = math.hypot(pieces[k, 0] - px, pieces[k, 1] - py)
                    if d < best:
                        best = d
                        near[side] = k
                if not best <= max_distance:
                    real = False
            if not real:
                continue
            # Wall directions from the corner towards the middle of each nearest piece.
            for side in range(2):
                line = i if side == 0 else j
                k0 = near[side] - (near[side] - piece_off[line]) % 2
                mx = 0.5 * (pieces[k0, 0] + pieces[k0 + 1, 0])
                my = 0.5 * (pieces[k0, 1] + pieces[k0 + 1, 1])
                ux, uy = -math.sin(alpha[line]), math.cos(alpha[line])
                if ux * (mx - px) + uy * (my - py) < 0.0:
                    ux, uy = -ux, -uy
                dirs[side, 0], dirs[side, 1] = ux, uy
            th1 = math.atan2(dirs[0, 1], dirs[0, 0])
            th2 = math.atan2(dirs[1, 1], dirs[1, 0])
            turn = _wrap(th2 - th1)
            sign = 1.0 if turn >= 0.0 else -1.0
            # Concave iff the scanner is inside the wedge: -c = s d1 + t d2 with s, t > 0.
            dd = dirs[0, 0] * dirs[1, 1] - dirs[0, 1] * dirs[1, 0]
            s_ = (-px * dirs[1, 1] + py * dirs[1, 0]) / dd
            t_ = (-dirs[0, 0] * py + dirs[0, 1] * px) / dd
            # Jacobian of (x, y, angle, direction) in (alpha_1, r_1, alpha_2, r_2), (8.27).
            t1 = -px * s1 + py * c1
            t2 = -px * s2 + py * c2
            jac[0, 0], jac[0, 1], jac[0, 2], jac[0, 3] = -i00 * t1, i00, -i01 * t2, i01
            jac[1, 0], jac[1, 1], jac[1, 2], jac[1, 3] = -i10 * t1, i10, -i11 * t2, i11
            jac[2, 0], jac[2, 2] = -sign, sign
            jac[3, 0], jac[3, 2] = 0.5, 0.5
            for a in range(2):
                for b in range(2):
                    block[a, b] = cov[i, a, b]
                    block[2 + a, 2 + b] = cov[j, a, b]
            # jac block jac^T, the products in the order of numpy's matmul.
            for a in range(4):
                for b in range(4):
                    acc = 0.0
                    for k in range(4):
                        acc += jac[a, k] * block[k, b]
                    tmp[a, b] = acc
            for a in range(4):
                for b in range(4):
                    acc = 0.0
                    for k in range(4):
                        acc += tmp[a, k] * jac[b, k]
                    full[nq, a, b] = acc
            pairs[nq, 0], pairs[nq, 1] = i, j
            position[nq, 0], position[nq, 1] = px, py
            angle[nq] = abs(turn)
            direction[nq] = _wrap(th1 + 0.5 * turn)
            convex[nq] = not (s_ > 0.0 and t_ > 0.0)
            nq += 1
    return pairs[:nq], position[:nq], angle[:nq], direction[:nq], full[:nq], convex[:nq]
