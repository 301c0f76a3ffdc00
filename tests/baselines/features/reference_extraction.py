"""The line and corner extraction as it was before its speed-up (commit aef8045), kept as the reference.

:mod:`baselines.features` was rewritten for speed (fewer numpy calls a scan); this module is the
earlier, more literal implementation of the same algorithm (thesis section 8.3.2, eqs.
(8.22)-(8.27)), copied unchanged except that the three modules ``lines``, ``merge`` and
``corners`` are one file here. What is still the aef8045 text, and binds to nothing that changed,
is imported from the package instead: the ``LineSegment``, ``LineExtractionConfig``, ``Corner``
and ``CornerConfig`` classes, ``_check_scan`` and ``line_mahalanobis``. :data:`UNCHANGED` holds a
hash of each one's aef8045 source; ``tests/baselines/test_frozen_references.py`` fails when the
package's text moves away from it (then copy the aef8045 text here instead of importing it).
``test_fast_matches_reference`` checks that both give the same lines and corners. Do not
optimise this file: it is the yardstick.
"""

from __future__ import annotations

# ======================================== merge.py
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from baselines.features.corners import Corner, CornerConfig  # unchanged since aef8045
from baselines.features.lines import LineExtractionConfig, LineSegment, _check_scan  # unchanged
from baselines.features.merge import line_mahalanobis  # unchanged since aef8045
from baselines.geometry import wrap_angle, wrap_angles

#: The commit this module keeps.
UNCHANGED_SINCE = "aef8045"
#: ``module:qualified name`` of each package object this module imports, or that those call ->
#: the first 16 hex digits of the SHA-256 of its source text at :data:`UNCHANGED_SINCE`
#: (``textwrap.dedent(inspect.getsource(obj))``, UTF-8).
UNCHANGED: dict[str, str] = {
    "baselines.features.corners:Corner": "09e2f917ce7ce06b",
    "baselines.features.corners:CornerConfig": "0161da4e2c48c6a6",
    "baselines.features.lines:LineExtractionConfig": "053927640d523526",
    "baselines.features.lines:LineSegment": "aad9c97f1525ea31",
    "baselines.features.lines:_check_scan": "652ef6f78ede7bb3",
    "baselines.features.merge:line_mahalanobis": "7107f9820b4b40c8",
    "baselines.features.merge:line_difference": "f896b8ef017c5c1d",
    "baselines.geometry:wrap_angle": "53bd8f91c06348ac",
    "baselines.geometry:wrap_angles": "ef6f3cb9c072a764",
}

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Default gate: the 99.9 % quantile of the chi-square distribution with 2 degrees of freedom.
DEFAULT_MERGE_GATE: float = float(chi2.ppf(0.999, 2))


def _extent(mu: tuple[float, float], ends: FloatArray) -> tuple[float, float]:
    """Interval of along-line coordinates ``t = -x sin(alpha) + y cos(alpha)`` of points [m]."""
    t = -ends[:, 0] * math.sin(mu[0]) + ends[:, 1] * math.cos(mu[0])
    return float(t.min()), float(t.max())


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
    d2 = line_mahalanobis(mu[:, None, :], cov[:, None], mu[None, :, :], cov[None, :], model_sigma)
    i_idx, j_idx = np.nonzero(np.triu(d2 < gate, k=1))
    if i_idx.size:
        order = np.argsort(d2[i_idx, j_idx], kind="stable")
        qa, qr = model_sigma[0] ** 2, model_sigma[1] ** 2
        # Per group: (alpha, r), information matrix (a, b, c) = [[a, b], [b, c]], and end points.
        g_mu = [(float(p[0]), float(p[1])) for p in mu]
        g_cov = [(float(c[0, 0]), float(c[0, 1]), float(c[1, 1])) for c in cov]
        g_ends = list(ends)
        for i, j in zip(i_idx[order].tolist(), j_idx[order].tolist(), strict=True):
            a, b = int(parent[i]), int(parent[j])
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
            both = np.vstack([g_ends[a], g_ends[b]])
            if math.isfinite(max_gap):
                lo_a, hi_a = _extent(f_mu, g_ends[a])
                lo_b, hi_b = _extent(f_mu, g_ends[b])
                if max(lo_a, lo_b) - min(hi_a, hi_b) > max_gap:
                    continue
            keep, gone = min(a, b), max(a, b)
            parent[parent == gone] = keep
            g_mu[keep], g_cov[keep], g_ends[keep] = f_mu, (c11, c12, c22), both
    _, labels = np.unique(parent, return_inverse=True)
    return np.asarray(labels, dtype=np.intp)


# ======================================== lines.py


FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Floor on ``cos^2`` of the incidence angle in the perpendicular variance, so that a return at
#: grazing incidence (its range noise along the line) cannot take all the weight of a fit.
GRAZING_FLOOR = 1e-3


# ------------------------------------------------------------------------------------ fitting
def _fit(
    x: FloatArray,
    y: FloatArray,
    phi: FloatArray,
    var_rho: FloatArray,
    var_phi: FloatArray,
    lab: IntArray,
    m: int,
    alpha0: FloatArray,
    max_iterations: int,
    tolerance: float,
    with_covariance: bool = True,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Maximum-likelihood lines of all labelled point groups at once.

    Args:
        x: Point coordinates [m], shape ``(k,)`` (only labelled points).
        y: As ``x``.
        phi: Beam angles of the points [rad], shape ``(k,)``.
        var_rho: Range variances [m^2], shape ``(k,)``.
        var_phi: Angular variance times range squared, ``(rho sigma_phi)^2`` [m^2], shape ``(k,)``.
        lab: Group of each point, ``0 .. m-1``, shape ``(k,)``, sorted, every group present.
        m: Number of groups.
        alpha0: Initial normal angles [rad], shape ``(m,)``.
        max_iterations: Iterations at most.
        tolerance: Stop when no ``alpha`` changes more than this [rad].
        with_covariance: Compute the covariance (else it is returned empty, and ``t`` too).

    Returns:
        ``(alpha, r, covariance, t)``: shapes ``(m,)``, ``(m,)``, ``(m, 2, 2)`` and the
        along-line coordinate of every point ``(k,)`` [m].
    """
    # Groups are contiguous runs of the sorted labels: one reduceat sums all moments at once.
    starts = np.flatnonzero(np.concatenate(([True], lab[1:] != lab[:-1])))
    count = np.diff(np.append(starts, lab.size)).astype(np.float64)
    # Centre each group on its plain mean, so the moments below do not cancel digits.
    cx = np.add.reduceat(x, starts) / count
    cy = np.add.reduceat(y, starts) / count
    dx = x - cx[lab]
    dy = y - cy[lab]
    moments = np.column_stack([np.ones_like(dx), dx, dy, dx * dx, dy * dy, dx * dy])
    alpha = alpha0.copy()
    for it in range(max_iterations):
        inc = np.cos(phi - alpha[lab])
        c2 = np.maximum(inc * inc, GRAZING_FLOOR)
        w = 1.0 / (var_rho * c2 + var_phi * (1.0 - c2))
        sw, swx, swy, swxx, swyy, swxy = np.add.reduceat(moments * w[:, None], starts).T
        mx, my = swx / sw, swy / sw
        sxx = swxx / sw - mx * mx
        syy = swyy / sw - my * my
        sxy = swxy / sw - mx * my
        new = 0.5 * np.arctan2(-2.0 * sxy, syy - sxx)  # weighted total least squares normal
        r = (cx + mx) * np.cos(new) + (cy + my) * np.sin(new)
        new = np.where(r < 0.0, new + np.pi, new)
        if it == max_iterations - 1:
            alpha = np.remainder(new + np.pi, 2.0 * np.pi) - np.pi
            break
        step = np.abs(np.remainder(new - alpha + np.pi, 2.0 * np.pi) - np.pi)
        alpha = np.remainder(new + np.pi, 2.0 * np.pi) - np.pi
        if float(step.max()) < tolerance:
            break
    r = np.abs(r)
    if not with_covariance:
        return alpha, r, np.empty((0, 2, 2)), np.empty(0)
    # Fisher information of (alpha, r) at the estimate (see the module docstring).
    sa, ca = np.sin(alpha), np.cos(alpha)
    inc = np.cos(phi - alpha[lab])
    c2 = np.maximum(inc * inc, GRAZING_FLOOR)
    w = 1.0 / (var_rho * c2 + var_phi * (1.0 - c2))
    t0 = -cx * sa + cy * ca  # along-line coordinate of each group's mean
    tc = -dx * sa[lab] + dy * ca[lab]  # along-line coordinate from the group's mean
    t = tc + t0[lab]
    sw, st, stt = np.add.reduceat(np.column_stack([w, w * tc, w * tc * tc]), starts).T
    # det = sum w sum w t^2 - (sum w t)^2 does not change when t is shifted: compute it centred.
    det = sw * stt - st * st
    s1 = st + t0 * sw  # sum w t
    s2 = stt + 2.0 * t0 * st + t0 * t0 * sw  # sum w t^2
    cov = np.empty((m, 2, 2))
    cov[:, 0, 0] = sw / det
    cov[:, 0, 1] = cov[:, 1, 0] = s1 / det
    cov[:, 1, 1] = s2 / det
    return alpha, r, cov, t


def fit_line(
    ranges: ArrayLike,
    angles: ArrayLike,
    sigma: ArrayLike,
    angle_sigma: float = 0.0,
    max_iterations: int = 10,
    tolerance: float = 1e-9,
) -> tuple[FloatArray, FloatArray]:
    """Maximum-likelihood line through one cluster of returns, with its covariance (8.22)-(8.24).

    Args:
        ranges: Ranges [m], shape ``(k,)``, ``k >= 2``, all valid.
        angles: Beam angles [rad], shape ``(k,)``, in scan order.
        sigma: Range standard deviation [m], scalar or shape ``(k,)``, ``> 0``.
        angle_sigma: Beam-angle standard deviation [rad].
        max_iterations: Iterations at most.
        tolerance: Convergence threshold on ``alpha`` [rad].

    Returns:
        ``(params, covariance)``: ``(alpha, r)`` [rad, m], shape ``(2,)``, and its covariance,
        shape ``(2, 2)``.

    Raises:
        ValueError: For mismatched shapes, fewer than two returns, or non-positive or
            non-finite ranges or sigmas.
    """
    rho, phi, sig = _check_scan(ranges, angles, sigma, "fit_line")
    if rho.size < 2 or not np.all((rho > 0.0) & np.isfinite(rho)):
        raise ValueError(f"fit_line needs at least 2 returns with finite ranges > 0, got {rho.size}")
    x, y = rho * np.cos(phi), rho * np.sin(phi)
    lab = np.zeros(rho.size, dtype=np.intp)
    chord = np.array([y[0] - y[-1], x[-1] - x[0]])
    alpha0 = np.array([math.atan2(chord[1], chord[0])])
    alpha, r, cov, _ = _fit(
        x, y, phi, sig**2, (rho * angle_sigma) ** 2, lab, 1, alpha0, max_iterations, tolerance
    )
    return np.array([alpha[0], r[0]]), cov[0]


# ---------------------------------------------------------------------------------- splitting
def _split(
    x: FloatArray, y: FloatArray, thr: FloatArray, s: IntArray, e: IntArray
) -> tuple[IntArray, IntArray]:
    """Recursive end-point split of all clusters at once, breadth first.

    Args:
        x: Point coordinates [m], shape ``(k,)``.
        y: As ``x``.
        thr: Split threshold of each point [m], shape ``(k,)``.
        s: First point of each cluster, shape ``(c,)``.
        e: Last point of each cluster (inclusive), shape ``(c,)``.

    Returns:
        ``(start, end)`` of the final segments (inclusive, sorted; a split point ends one
        segment and starts the next).
    """
    out_s: list[IntArray] = []
    out_e: list[IntArray] = []
    while s.size:
        n_in = e - s - 1
        leaf = n_in <= 0
        out_s.append(s[leaf])
        out_e.append(e[leaf])
        s, e, n_in = s[~leaf], e[~leaf], n_in[~leaf]
        if not s.size:
            break
        seg = np.repeat(np.arange(s.size), n_in)
        offsets = np.concatenate(([0], np.cumsum(n_in)[:-1]))
        idx = np.arange(seg.size) - offsets[seg] + s[seg] + 1
        ax, ay = x[s], y[s]
        dx, dy = x[e] - ax, y[e] - ay
        norm = np.hypot(dx, dy)
        norm = np.where(norm > 0.0, norm, 1.0)
        dist = np.abs(dx[seg] * (y[idx] - ay[seg]) - dy[seg] * (x[idx] - ax[seg])) / norm[seg]
        ratio = dist / thr[idx]
        best = np.maximum.reduceat(ratio, offsets)
        hit = np.flatnonzero(ratio == best[seg])
        first = np.concatenate(([True], seg[hit][1:] != seg[hit][:-1]))
        c = idx[hit[first]]
        split = best > 1.0
        out_s.append(s[~split])
        out_e.append(e[~split])
        s, e, c = s[split], e[split], c[split]
        s, e = np.concatenate((s, c)), np.concatenate((c, e))
    start = np.concatenate(out_s) if out_s else np.zeros(0, dtype=np.intp)
    end = np.concatenate(out_e) if out_e else np.zeros(0, dtype=np.intp)
    order = np.argsort(start, kind="stable")
    return start[order], end[order]


# --------------------------------------------------------------------------------- extraction
def extract_lines(
    ranges: ArrayLike,
    angles: ArrayLike,
    sigma: ArrayLike,
    config: LineExtractionConfig | None = None,
) -> list[LineSegment]:
    """Line features of one scan: split-and-merge, ML fit, merging and filtering (section 8.3.2).

    Args:
        ranges: Ranges [m], shape ``(n,)``; ``0`` (the laser's no-return value), values at or
            beyond ``config.max_range`` and non-finite values are no return.
        angles: Beam angles [rad], shape ``(n,)``, monotonic (the scan order); see the module
            docstring for the frame.
        sigma: Range standard deviation of each beam [m], scalar or shape ``(n,)``, ``> 0``
            where the beam has a return (:func:`range_sigma` gives the scanners' 1 %).
        config: Settings (default :class:`LineExtractionConfig`).

    Returns:
        The lines, ordered by their first beam.

    Raises:
        ValueError: For mismatched shapes, non-finite angles or a non-positive sigma on a
            valid beam.
    """
    cfg = config if config is not None else LineExtractionConfig()
    rho_all, phi_all, sig_all = _check_scan(ranges, angles, sigma, "extract_lines")
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(rho_all) & (rho_all > 0.0) & (rho_all < cfg.max_range)
    beam = np.flatnonzero(valid)
    rho, phi, sig = rho_all[beam], phi_all[beam], sig_all[beam]
    if not np.all(np.isfinite(sig) & (sig > 0.0)):
        raise ValueError("extract_lines: the range sigma must be finite and > 0 on every beam with a return")
    if beam.size < cfg.min_points:
        return []
    x, y = rho * np.cos(phi), rho * np.sin(phi)

    # 1. Clusters: breakpoints between consecutive returns.
    dphi = np.abs(np.diff(phi))
    jump = np.hypot(np.diff(x), np.diff(y))
    lam = cfg.breakpoint_angle
    wide = dphi >= lam
    reach = rho[:-1] * np.sin(dphi) / np.sin(np.where(wide, 1.0, lam - dphi))
    reach += cfg.breakpoint_sigma * np.hypot(sig[:-1], sig[1:])
    cut = wide | (jump > reach) | (np.diff(beam) > cfg.max_missing + 1)
    edges = np.flatnonzero(cut)
    c_start = np.concatenate(([0], edges + 1))
    c_end = np.concatenate((edges, [beam.size - 1]))
    big = c_end - c_start + 1 >= cfg.min_points
    thr = cfg.split_distance + cfg.split_sigma * sig
    s, e = _split(x, y, thr, c_start[big], c_end[big])

    # Partition each cluster into its segments; a split point starts the later segment.
    shared = np.concatenate((s[1:] == e[:-1], [False]))
    stop = np.where(shared, np.concatenate((s[1:], [0])), e + 1)

    # 2. Maximum-likelihood fit of every segment, started from its chord's normal; then each
    # boundary between two segments of a cluster moves to where the two lines explain the
    # returns best (the split point is only the farthest from a chord), and all are refitted.
    var_rho = sig**2
    var_phi = (rho * cfg.angle_sigma) ** 2
    alpha = np.arctan2(x[e] - x[s], y[s] - y[e])
    final = False
    for passes in range(2 + cfg.max_refits):
        seg, idx = _label(s, stop)
        count = np.bincount(seg, minlength=s.size)
        fit = count >= 2
        lab = (np.cumsum(fit) - 1)[seg]
        sel = fit[seg]
        m = int(fit.sum())
        if m == 0:
            return []
        alpha_f, r_f, cov, t = _fit(
            x[idx[sel]],
            y[idx[sel]],
            phi[idx[sel]],
            var_rho[idx[sel]],
            var_phi[idx[sel]],
            lab[sel],
            m,
            alpha[fit],
            # The weights hardly depend on alpha: two steps from the chord, one from a fit.
            1 if passes == 1 else 2,
            cfg.tolerance,
            with_covariance=final,
        )
        alpha = np.zeros(s.size)
        r = np.zeros(s.size)
        alpha[fit], r[fit] = alpha_f, r_f
        if final:
            # A segment whose returns do not fit one line is split where two lines fit best.
            cuts = _misfit_cuts(x, y, phi, var_rho, var_phi, s, stop, count, alpha, r, cfg.min_points)
            if not cuts or passes == 1 + cfg.max_refits:
                break
            s, e, shared, stop, alpha = _insert_cuts(s, e, shared, stop, alpha, cuts)
            continue
        final = True
        s = s.copy()
        movable = shared & (count >= 3) & np.concatenate((count[1:] >= 3, [False]))
        if movable.any():
            k = np.flatnonzero(movable)
            s[k + 1] = _best_boundaries(x, y, phi, var_rho, var_phi, s[k], stop[k + 1], alpha, r, k)
            s = np.maximum.accumulate(s)
            stop = np.maximum(np.where(shared, np.concatenate((s[1:], [0])), e + 1), s)
        # Short pieces go to their neighbours, judged by the same lines.
        if _absorb(x, y, phi, var_rho, var_phi, s, stop, shared, stop - s, alpha, r, cfg.absorb_points):
            s = np.maximum.accumulate(s)
            stop = np.maximum(np.where(shared, np.concatenate((s[1:], [0])), e + 1), s)

    # Keep segments with enough points and long enough (legs, clutter out) for merging.
    fit_index = np.cumsum(fit) - 1
    lo, hi = _group_min_max(t, lab[sel], int(fit.sum()))
    seg_length = np.where(fit, (hi - lo)[fit_index], 0.0)
    keep_seg = (count >= cfg.min_points) & (seg_length >= cfg.min_length)
    if not keep_seg.any():
        return []
    alpha, r = alpha[keep_seg], r[keep_seg]
    cov = cov[fit_index[keep_seg]]
    keep_pt = keep_seg[seg]
    relabel = np.cumsum(keep_seg) - 1
    seg, idx = relabel[seg[keep_pt]], idx[keep_pt]
    m = int(keep_seg.sum())
    px, py, pphi, pvr, pvp = x[idx], y[idx], phi[idx], var_rho[idx], var_phi[idx]
    t = -px * np.sin(alpha[seg]) + py * np.cos(alpha[seg])
    t_lo, t_hi = _group_min_max(t, seg, m)
    ends = _ends(alpha, r, t_lo, t_hi)

    # 3. Merge collinear segments anywhere in the scan and refit them from all their points.
    pieces = ends
    groups = np.arange(m)
    if cfg.merge and m > 1:
        groups = merge_groups(
            np.column_stack([alpha, r]), cov, ends, cfg.merge_gate, cfg.merge_model_sigma, cfg.merge_max_gap
        )
        for attempt in range(2):
            g = int(groups.max()) + 1
            if g == m:
                break
            lab = groups[seg]
            order = np.argsort(lab, kind="stable")
            lab, seg, idx = lab[order], seg[order], idx[order]
            px, py, pphi, pvr, pvp = px[order], py[order], pphi[order], pvr[order], pvp[order]
            # Start each group from its largest segment's fit.
            size = np.bincount(seg, minlength=m)
            lead = np.full(g, -1)
            for k in np.argsort(size, kind="stable"):
                lead[groups[k]] = k
            alpha_g, r_g, cov_g, t = _fit(
                px, py, pphi, pvr, pvp, lab, g, alpha[lead], min(cfg.max_iterations, 3), cfg.tolerance
            )
            # A merged line must still explain its returns (a short piece's wide covariance
            # passes the Mahalanobis gate even 5 sigma off the wall): else its pieces stay apart.
            a_pt = alpha_g[lab]
            c2 = np.maximum(np.cos(pphi - a_pt) ** 2, GRAZING_FLOOR)
            d = px * np.cos(a_pt) + py * np.sin(a_pt) - r_g[lab]
            chi = np.bincount(lab, d * d / (pvr * c2 + pvp * (1.0 - c2)), g)
            n_g = np.bincount(lab, minlength=g)
            bad = (np.bincount(groups, minlength=g) > 1) & (chi > _chi2_999(np.maximum(n_g - 2, 1)))
            if bad.any() and attempt == 0:
                groups = np.where(bad[groups], g + np.arange(m), groups)
                _, first = np.unique(groups, return_index=True)
                rank = np.empty(first.size, dtype=np.intp)
                rank[np.argsort(first, kind="stable")] = np.arange(first.size)
                groups = rank[np.unique(groups, return_inverse=True)[1]]
                continue
            alpha, r, cov = alpha_g, r_g, cov_g
            t_lo, t_hi = _group_min_max(t, lab, g)
            ends = _ends(alpha, r, t_lo, t_hi)
            seg, m = lab, g
            break

    # Filtering: enough points and long enough.
    count = np.bincount(seg, minlength=m)
    length = t_hi - t_lo
    kept = np.flatnonzero((count >= cfg.min_points) & (length >= cfg.min_length))
    order = np.argsort(seg, kind="stable")
    split_at = np.cumsum(count)[:-1]
    point_groups = np.split(beam[idx[order]], split_at)
    piece_groups = [pieces[groups == k].reshape(-1, 2) for k in range(m)]
    lines = [
        LineSegment(
            alpha=float(alpha[k]),
            r=float(r[k]),
            covariance=cov[k],
            end_points=ends[k],
            n_points=int(count[k]),
            indices=np.sort(point_groups[k]),
            pieces=piece_groups[k],
        )
        for k in kept
    ]
    lines.sort(key=lambda line: int(line.indices[0]))
    return lines


def extract_lines_from_points(
    points: ArrayLike, sigma: ArrayLike, config: LineExtractionConfig | None = None
) -> list[LineSegment]:
    """:func:`extract_lines` for scan points ``(x, y)`` given in scan order.

    Args:
        points: Returns [m], shape ``(n, 2)``, in beam order, scanner at the origin.
        sigma: Range standard deviation [m], scalar or shape ``(n,)``.
        config: Settings.

    Returns:
        The lines; their ``indices`` index ``points``.

    Raises:
        ValueError: For a wrong shape.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"extract_lines_from_points: points must have shape (n, 2), got {p.shape}")
    return extract_lines(np.hypot(p[:, 0], p[:, 1]), np.unwrap(np.arctan2(p[:, 1], p[:, 0])), sigma, config)


def _label(start: IntArray, stop: IntArray) -> tuple[IntArray, IntArray]:
    """Segment label and point index of every point of segments ``[start, stop)``."""
    n = np.maximum(stop - start, 0)
    seg = np.repeat(np.arange(start.size), n)
    offsets = np.cumsum(n) - n
    return seg, np.arange(seg.size) - offsets[seg] + start[seg]


def _best_boundaries(
    x: FloatArray,
    y: FloatArray,
    phi: FloatArray,
    var_rho: FloatArray,
    var_phi: FloatArray,
    lo: IntArray,
    hi: IntArray,
    alpha: FloatArray,
    r: FloatArray,
    k: IntArray,
) -> IntArray:
    """Boundaries between segments ``k`` and ``k + 1`` that minimise the normalised residuals.

    Over the window ``[lo, hi)`` of both segments, the returns before the boundary are scored
    against line ``k`` and the rest against line ``k + 1`` (squared perpendicular distance over
    its variance); the boundary with the least total wins.

    Returns:
        New first point of each segment ``k + 1``, shape ``(len(k),)``.
    """
    win, idx = _label(lo, hi)
    z = []
    for line in (k, k + 1):
        a = alpha[line][win]
        d = x[idx] * np.cos(a) + y[idx] * np.sin(a) - r[line][win]
        c2 = np.maximum(np.cos(phi[idx] - a) ** 2, GRAZING_FLOOR)
        z.append(d * d / (var_rho[idx] * c2 + var_phi[idx] * (1.0 - c2)))
    n = hi - lo
    offsets = np.cumsum(n) - n
    cum_a = np.cumsum(z[0])
    cum_b = np.cumsum(z[1])
    base_a = np.concatenate(([0.0], cum_a))[offsets]
    base_b = np.concatenate(([0.0], cum_b))[offsets]
    total_b = cum_b[offsets + n - 1] - base_b
    # Left part = window positions 0 .. q, right part q + 1 .. n - 1 (q < n - 1).
    cost = (cum_a - base_a[win]) + total_b[win] - (cum_b - base_b[win])
    pos = np.arange(win.size) - offsets[win]
    cost = np.where(pos < n[win] - 1, cost, np.inf)
    best = np.minimum.reduceat(cost, offsets)
    hit = np.flatnonzero(cost == best[win])
    first = np.concatenate(([True], win[hit][1:] != win[hit][:-1]))
    return np.asarray(lo + pos[hit[first]] + 1, dtype=np.intp)


def _absorb(
    x: FloatArray,
    y: FloatArray,
    phi: FloatArray,
    var_rho: FloatArray,
    var_phi: FloatArray,
    s: IntArray,
    stop: IntArray,
    shared: NDArray[np.bool_],
    count: IntArray,
    alpha: FloatArray,
    r: FloatArray,
    absorb_points: int,
) -> bool:
    """Hand the returns of short segments to their neighbours where those lines explain them.

    A segment of fewer than ``absorb_points`` returns between (or next to) segments of at least
    that many is dissolved if, for the best cut of its returns between the two neighbouring
    lines, the sum of squared normalised residuals passes the 99.9 % chi-square quantile of its
    number of returns. Short pieces cut off by a noise split or around a corner thus rejoin
    their walls. ``s`` is updated in place.

    Returns:
        Whether any segment was dissolved.
    """
    changed = False
    big = count >= absorb_points
    left_ok = np.concatenate(([False], shared[:-1] & big[:-1]))
    right_ok = np.concatenate((shared[:-1] & big[1:], [False]))
    for k in np.flatnonzero((count > 0) & ~big & (left_ok | right_ok)):
        idx = np.arange(s[k], stop[k])
        n = idx.size
        zs = []
        for nb, ok in ((k - 1, left_ok[k]), (k + 1, right_ok[k])):
            if not ok:
                zs.append(np.full(n, np.inf))
                continue
            a = alpha[nb]
            d = x[idx] * math.cos(a) + y[idx] * math.sin(a) - r[nb]
            c2 = np.maximum(np.cos(phi[idx] - a) ** 2, GRAZING_FLOOR)
            zs.append(d * d / (var_rho[idx] * c2 + var_phi[idx] * (1.0 - c2)))
        # cost[q]: the first q returns to the left line, the rest to the right one.
        left = np.concatenate(([0.0], np.cumsum(zs[0])))
        right = np.concatenate((np.cumsum(zs[1][::-1])[::-1], [0.0]))
        cost = left + right
        q = int(np.argmin(cost))
        if cost[q] < _chi2_999(n):
            cut = int(s[k]) + q
            s[k] = cut
            if right_ok[k]:
                s[k + 1] = cut
            changed = True
    return changed


def _misfit_cuts(
    x: FloatArray,
    y: FloatArray,
    phi: FloatArray,
    var_rho: FloatArray,
    var_phi: FloatArray,
    s: IntArray,
    stop: IntArray,
    count: IntArray,
    alpha: FloatArray,
    r: FloatArray,
    min_points: int,
) -> dict[int, int]:
    """Where to split segments whose returns do not fit one line.

    A segment of at least ``2 min_points`` returns fails if its sum of squared normalised
    residuals exceeds the 99.9 % chi-square quantile of ``n - 2`` degrees of freedom (a step
    hidden in the noise of the chord test, such as a wall column seen from afar). It is cut where
    two weighted total-least-squares lines (weights of the current line) leave the least
    residual, found for every cut at once from prefix sums of the weighted moments.

    Returns:
        Segment index to the first return of its new second part.
    """
    cuts: dict[int, int] = {}
    for k in np.flatnonzero(count >= 2 * min_points):
        idx = np.arange(s[k], stop[k])
        n = idx.size
        a = alpha[k]
        c2 = np.maximum(np.cos(phi[idx] - a) ** 2, GRAZING_FLOOR)
        w = 1.0 / (var_rho[idx] * c2 + var_phi[idx] * (1.0 - c2))
        d = x[idx] * math.cos(a) + y[idx] * math.sin(a) - r[k]
        if float(np.sum(w * d * d)) <= _chi2_999(n - 2):
            continue
        px = x[idx] - x[idx].mean()
        py = y[idx] - y[idx].mean()
        mom = np.cumsum(np.column_stack([w, w * px, w * py, w * px * px, w * py * py, w * px * py]), axis=0)
        total = mom[-1]
        q = np.arange(min_points, n - min_points + 1)
        cost = np.zeros(q.size)
        for part in (mom[q - 1], total - mom[q - 1]):
            sw, sx, sy, sxx, syy, sxy = part.T
            a_ = sxx - sx * sx / sw
            c_ = syy - sy * sy / sw
            b_ = sxy - sx * sy / sw
            cost += 0.5 * (a_ + c_) - np.sqrt(0.25 * (a_ - c_) ** 2 + b_ * b_)  # least eigenvalue
        cuts[int(k)] = int(s[k] + q[int(np.argmin(cost))])
    return cuts


def _insert_cuts(
    s: IntArray,
    e: IntArray,
    shared: NDArray[np.bool_],
    stop: IntArray,
    alpha: FloatArray,
    cuts: dict[int, int],
) -> tuple[IntArray, IntArray, NDArray[np.bool_], IntArray, FloatArray]:
    """Segment arrays with each segment ``k`` in ``cuts`` split in two at ``cuts[k]``."""
    ks = np.array(sorted(cuts), dtype=np.intp)
    c = np.array([cuts[int(k)] for k in ks], dtype=np.intp)
    s2 = np.insert(s, ks + 1, c)
    e2 = np.insert(e, ks + 1, e[ks])
    e2[ks + np.arange(ks.size)] = c
    shared2 = np.insert(shared, ks + 1, shared[ks])
    shared2[ks + np.arange(ks.size)] = True
    stop2 = np.maximum(np.where(shared2, np.concatenate((s2[1:], [0])), e2 + 1), s2)
    alpha2 = np.insert(alpha, ks + 1, alpha[ks])
    return s2, e2, shared2, stop2, alpha2


def _chi2_999(n: ArrayLike) -> FloatArray:
    """99.9 % quantile of the chi-square distribution with ``n`` degrees of freedom.

    Wilson-Hilferty approximation (within 1 % for ``n >= 3``, a little high below).
    """
    k = np.asarray(n, dtype=np.float64)
    h = 2.0 / (9.0 * k)
    return np.asarray(k * (1.0 - h + 3.090232 * np.sqrt(h)) ** 3)


def _group_min_max(values: FloatArray, lab: IntArray, m: int) -> tuple[FloatArray, FloatArray]:
    """Per-group minimum and maximum of ``values``, shapes ``(m,)`` (``lab`` sorted, no group empty)."""
    starts = np.flatnonzero(np.concatenate(([True], lab[1:] != lab[:-1])))
    return np.minimum.reduceat(values, starts), np.maximum.reduceat(values, starts)


def _ends(alpha: FloatArray, r: FloatArray, t_lo: FloatArray, t_hi: FloatArray) -> FloatArray:
    """End points ``r n + t d`` of lines, shape ``(m, 2, 2)`` [m]."""
    n = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)
    d = np.stack([-np.sin(alpha), np.cos(alpha)], axis=-1)
    base = r[:, None] * n
    return np.stack([base + t_lo[:, None] * d, base + t_hi[:, None] * d], axis=1)


# ======================================== corners.py


def _intersect(
    params_1: ArrayLike, cov_1: ArrayLike, params_2: ArrayLike, cov_2: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Intersection of two polar lines and its covariance (see the module docstring).

    Args:
        params_1: ``(alpha, r)`` of line 1 [rad, m], shape ``(..., 2)``.
        cov_1: Its covariance, shape ``(..., 2, 2)``.
        params_2: As ``params_1`` for line 2 (not parallel to line 1).
        cov_2: As ``cov_1`` for line 2.

    Returns:
        ``(position, covariance, jacobian)``: shapes ``(..., 2)`` [m], ``(..., 2, 2)`` [m^2]
        and ``(..., 2, 4)``.
    """
    p1 = np.asarray(params_1, dtype=np.float64)
    p2 = np.asarray(params_2, dtype=np.float64)
    c1, s1 = np.cos(p1[..., 0]), np.sin(p1[..., 0])
    c2, s2 = np.cos(p2[..., 0]), np.sin(p2[..., 0])
    det = c1 * s2 - s1 * c2  # sin(alpha_2 - alpha_1)
    # A^-1 = [[s2, -s1], [-c2, c1]] / det
    inv = np.stack([np.stack([s2, -s1], -1), np.stack([-c2, c1], -1)], -2) / det[..., None, None]
    r = np.stack([p1[..., 1], p2[..., 1]], -1)
    pos = np.einsum("...ij,...j->...i", inv, r)
    t1 = -pos[..., 0] * s1 + pos[..., 1] * c1
    t2 = -pos[..., 0] * s2 + pos[..., 1] * c2
    # J = A^-1 [[-t1, 1, 0, 0], [0, 0, -t2, 1]]; columns (alpha_1, r_1, alpha_2, r_2).
    j = np.concatenate(
        [
            -inv[..., :, :1] * t1[..., None, None],
            inv[..., :, :1],
            -inv[..., :, 1:] * t2[..., None, None],
            inv[..., :, 1:],
        ],
        axis=-1,
    )
    block = np.zeros((*pos.shape[:-1], 4, 4))
    block[..., :2, :2] = np.asarray(cov_1, dtype=np.float64)
    block[..., 2:, 2:] = np.asarray(cov_2, dtype=np.float64)
    cov = j @ block @ np.swapaxes(j, -1, -2)
    return pos, cov, j


def intersect_lines(
    params_1: ArrayLike, cov_1: ArrayLike, params_2: ArrayLike, cov_2: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Intersection of two polar lines and its covariance (see the module docstring).

    Args:
        params_1: ``(alpha, r)`` of line 1 [rad, m], shape ``(..., 2)``.
        cov_1: Its covariance, shape ``(..., 2, 2)``.
        params_2: As ``params_1`` for line 2 (not parallel to line 1).
        cov_2: As ``cov_1`` for line 2.

    Returns:
        ``(position, covariance)``: shapes ``(..., 2)`` [m] and ``(..., 2, 2)`` [m^2].
    """
    pos, cov, _ = _intersect(params_1, cov_1, params_2, cov_2)
    return pos, cov


def extract_corners(lines: Sequence[LineSegment], config: CornerConfig | None = None) -> list[Corner]:
    """Corners of a scan's lines (section 8.3.2, "corner extraction").

    Args:
        lines: Line features of one scan (from :func:`baselines.features.lines.extract_lines`).
        config: Settings (default :class:`CornerConfig`).

    Returns:
        The corners, ordered by their line indices.
    """
    cfg = config if config is not None else CornerConfig()
    m = len(lines)
    if m < 2:
        return []
    params = np.array([ln.params for ln in lines])
    covs = np.array([ln.covariance for ln in lines])
    i, j = np.triu_indices(m, k=1)
    crossing = np.abs(np.sin(params[j, 0] - params[i, 0])) >= math.sin(cfg.min_angle) - 1e-12
    i, j = i[crossing], j[crossing]
    if not i.size:
        return []
    pos, _, jac_p = _intersect(params[i], covs[i], params[j], covs[j])

    # Distance from each intersection to the nearest piece end of each of its lines.
    ends = np.concatenate([ln.pieces for ln in lines])  # (K, 2): two rows per piece
    owner = np.concatenate([np.full(len(ln.pieces), k) for k, ln in enumerate(lines)])
    dist = np.hypot(*(ends[None, :, :] - pos[:, None, :]).transpose(2, 0, 1))  # (q, K)
    big = np.inf
    d_i = np.where(owner[None, :] == i[:, None], dist, big)
    d_j = np.where(owner[None, :] == j[:, None], dist, big)
    near_i, near_j = np.argmin(d_i, axis=1), np.argmin(d_j, axis=1)
    rows = np.arange(i.size)
    real = (d_i[rows, near_i] <= cfg.max_distance) & (d_j[rows, near_j] <= cfg.max_distance)

    q = np.flatnonzero(real)
    if not q.size:
        return []
    a, b, c = i[q], j[q], pos[q]
    # Wall directions from the corner towards the returns of the nearest piece of each line.
    dirs = []
    for line_k, piece_end in ((a, near_i[q]), (b, near_j[q])):
        first = piece_end - piece_end % 2
        mid = 0.5 * (ends[first] + ends[first + 1])
        u = np.column_stack([-np.sin(params[line_k, 0]), np.cos(params[line_k, 0])])
        flip = np.einsum("ij,ij->i", u, mid - c) < 0.0
        dirs.append(np.where(flip[:, None], -u, u))
    th1 = np.arctan2(dirs[0][:, 1], dirs[0][:, 0])
    th2 = np.arctan2(dirs[1][:, 1], dirs[1][:, 0])
    turn = wrap_angles(th2 - th1)
    sign = np.where(turn >= 0.0, 1.0, -1.0)
    direction = wrap_angles(th1 + 0.5 * turn)
    # Concave iff the scanner (the origin) is inside the wedge: -c = s d1 + t d2 with s, t > 0
    # (Cramer's rule on the 2 x 2 system).
    det = dirs[0][:, 0] * dirs[1][:, 1] - dirs[0][:, 1] * dirs[1][:, 0]
    s_ = (-c[:, 0] * dirs[1][:, 1] + c[:, 1] * dirs[1][:, 0]) / det
    t_ = (-dirs[0][:, 0] * c[:, 1] + dirs[0][:, 1] * c[:, 0]) / det
    convex = ~((s_ > 0.0) & (t_ > 0.0))
    # (8.27): angle and direction rows of the Jacobian in (alpha_1, r_1, alpha_2, r_2).
    jac_ab = np.zeros((q.size, 2, 4))
    jac_ab[:, 0, 0], jac_ab[:, 0, 2] = -sign, sign
    jac_ab[:, 1, 0] = jac_ab[:, 1, 2] = 0.5
    block = np.zeros((q.size, 4, 4))
    block[:, :2, :2], block[:, 2:, 2:] = covs[a], covs[b]
    jac = np.concatenate([jac_p[q], jac_ab], axis=1)
    full = jac @ block @ np.swapaxes(jac, 1, 2)
    return [
        Corner(
            position=c[k].copy(),
            covariance=full[k, :2, :2].copy(),
            angle=float(abs(turn[k])),
            direction=float(direction[k]),
            full_covariance=full[k],
            lines=(int(a[k]), int(b[k])),
            convex=bool(convex[k]),
        )
        for k in range(q.size)
    ]


def extract_features(
    ranges: ArrayLike,
    angles: ArrayLike,
    sigma: ArrayLike,
    line_config: LineExtractionConfig | None = None,
    corner_config: CornerConfig | None = None,
) -> tuple[list[LineSegment], list[Corner]]:
    """Lines and corners of one scan, as :func:`baselines.features.extract_features` was."""
    lines = extract_lines(ranges, angles, sigma, line_config)
    return lines, extract_corners(lines, corner_config)
