"""A cheaper line extraction for known-map localization (sections 8.3.2 and 9.2.1).

:func:`extract_lines_fast` finds the same kind of lines as
:func:`baselines.features.lines.extract_lines` with fewer numpy passes over the scan, for the
planar localizer of section 9.2.1, which needs the wall lines and their corners:

1. Clusters by the same adaptive breakpoint test and the same recursive end-point split
   (section 8.3.2 steps 1-5), on every ``step``-th return (default 3); a segment with too few
   returns to give a kept line is not split further.
2. Every test of a segment is O(1) from prefix sums of the moments of all returns: its
   unweighted total-least-squares line (the least eigenvalue of the scatter matrix is its
   residual). Each boundary between two segments of a cluster moves to where two such lines
   explain the returns between the two segments' middles best; a segment whose residual fails
   the 99.9 % chi-square test against its mean perpendicular range variance
   ``sigma^2 cos^2(phi - alpha)`` (also from prefix sums) is cut where two lines fit best
   (``max_refits`` rounds).
3. Segments with too few returns or shorter than ``min_length`` are dropped before any weighted
   fit: no covariance is computed for lines that would be discarded.
4. One maximum-likelihood fit (eqs. (8.22)-(8.24), the weights of
   :func:`baselines.features.lines._weights`, two iterations from the total-least-squares line)
   with its covariance (8.24) of every kept segment; collinear segments are merged by the same
   Mahalanobis test (:func:`baselines.features.merge.merge_groups`) and refitted from all their
   returns once, unless the merged line fails the chi-square test of those returns.

Left out against :func:`extract_lines`: its weighted boundary moves and refit passes, and the
hand-over of short segments to their neighbours. The lines are therefore not the same: on the
test room's exact scans the wall lines are exact, and with noise they agree within their
covariance; the localizer's accuracy with them is in docs/localization.md (Cost). This is an
option of the localizer (``PlanarLocalizerConfig(extraction="fast")``), not a replacement of
the chapter-8 extraction.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from baselines.features.lines import (
    GRAZING_FLOOR,
    FloatArray,
    IntArray,
    LineExtractionConfig,
    LineSegment,
    _check_scan,
    _chi2_999,
    _ends,
    _fit_covariance,
    _fit_lines,
    _label,
    _misfit_groups,
    _split_groups,
)
from baselines.features.merge import merge_groups


def extract_lines_fast(
    ranges: ArrayLike,
    angles: ArrayLike,
    sigma: ArrayLike,
    config: LineExtractionConfig | None = None,
    min_length: float | None = None,
    step: int = 3,
    trim: int = 0,
) -> list[LineSegment]:
    """Long line features of one scan, cheaply (see the module docstring).

    Args:
        ranges: Ranges [m], shape ``(n,)``; ``0``, non-finite values and values at or beyond
            ``config.max_range`` are no return.
        angles: Beam angles [rad], shape ``(n,)``, monotonic (scan order).
        sigma: Range standard deviation of each beam [m], scalar or shape ``(n,)``, ``> 0``
            where the beam has a return.
        config: Settings (default :class:`LineExtractionConfig`); ``absorb_points`` and
            ``max_refits`` are not used.
        min_length: Shortest line kept [m]; ``None`` for ``config.min_length``.
        step: Every ``step``-th return is used for the split, ``>= 1``.
        trim: Returns left out of the fits on each side of a boundary between two segments of
            a cluster, ``>= 0``.

    Returns:
        The lines, ordered by their first beam; their ``indices`` index the input scan.

    Raises:
        ValueError: For mismatched shapes, non-finite angles, a non-positive sigma on a valid
            beam, a negative ``min_length``, ``step < 1`` or ``trim < 0``.
    """
    cfg = config if config is not None else LineExtractionConfig()
    shortest = cfg.min_length if min_length is None else float(min_length)
    if not shortest >= 0.0:
        raise ValueError(f"extract_lines_fast: min_length must be >= 0 m, got {min_length}")
    if step < 1:
        raise ValueError(f"extract_lines_fast: step must be >= 1, got {step}")
    if trim < 0:
        raise ValueError(f"extract_lines_fast: trim must be >= 0, got {trim}")
    rho_all, phi_all, sig_all = _check_scan(ranges, angles, sigma, "extract_lines_fast")
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(rho_all) & (rho_all > 0.0) & (rho_all < cfg.max_range)
    beam = valid.nonzero()[0]
    if beam.size < cfg.min_points:
        return []
    rho, phi, sig = rho_all[beam], phi_all[beam], sig_all[beam]
    if not np.all(np.isfinite(sig) & (sig > 0.0)):
        raise ValueError(
            "extract_lines_fast: the range sigma must be finite and > 0 on every beam with a return"
        )
    x, y = rho * np.cos(phi), rho * np.sin(phi)
    var_rho = sig * sig

    # 1. Clusters and the recursive split on every ``step``-th return, by the tests of
    # extract_lines.
    d = np.arange(0, beam.size, step)
    xd, yd, rd, pd, bd, sd = x[d], y[d], rho[d], phi[d], beam[d], sig[d]
    dphi = np.abs(pd[1:] - pd[:-1])
    lam = cfg.breakpoint_angle
    wide = dphi >= lam
    reach = rd[:-1] * np.sin(dphi) / np.sin(np.where(wide, 1.0, lam - dphi))
    reach += cfg.breakpoint_sigma * np.hypot(sd[:-1], sd[1:])
    jump = np.hypot(xd[1:] - xd[:-1], yd[1:] - yd[:-1])
    cut = wide | (jump > reach) | ((bd[1:] - bd[:-1]) > step * (cfg.max_missing + 1))
    edges = cut.nonzero()[0]
    c_start = np.concatenate(([0], edges + 1))
    c_end = np.concatenate((edges, [d.size - 1]))
    few = max(2, -(-cfg.min_points // step))
    big = c_end - c_start + 1 >= few
    if not big.any():
        return []
    thr = cfg.split_distance + cfg.split_sigma * sd
    s, e = _split_long(xd, yd, thr, c_start[big], c_end[big], few)
    # Disjoint full-resolution segments [lo, hi]: a split point goes to the later segment, as in
    # extract_lines; the returns between a cluster's last decimated return and the next
    # cluster's first are left out.
    right = np.concatenate((s[1:] == e[:-1], [False]))
    lo, hi = d[s], d[e] - right

    # 2. Total least squares from prefix sums of the moments of all returns (centred on the
    # scan's mean, so the differences keep their digits). Each boundary between two segments of
    # a cluster moves to where two lines fit the returns between the segments' middles best;
    # then a segment whose returns fail the chi-square test of one line is cut where two lines
    # fit best (up to ``max_refits`` rounds).
    ox, oy = float(x.mean()), float(y.mean())
    dx, dy = x - ox, y - oy
    # Rows 5-7: the range variance and its cos / sin of twice the beam angle, so that the mean
    # perpendicular variance var cos^2(phi - alpha) of a segment is O(1) too.
    mom = np.zeros((8, x.size + 1))
    rows = [
        dx,
        dy,
        dx * dx,
        dy * dy,
        dx * dy,
        var_rho,
        var_rho * np.cos(2.0 * phi),
        var_rho * np.sin(2.0 * phi),
    ]
    np.cumsum(np.stack(rows), axis=1, out=mom[:, 1:])
    few = cfg.min_points
    k = (right & (hi - lo >= 4) & np.concatenate((hi[1:] - lo[1:] >= 4, [False]))).nonzero()[0]
    if k.size:
        q = _best_cuts(mom, (lo[k] + hi[k] + 1) // 2, (lo[k + 1] + hi[k + 1] + 1) // 2 + 1, 3)
        hi = hi.copy()
        lo = lo.copy()
        hi[k], lo[k + 1] = q - 1, q
    for _ in range(cfg.max_refits):
        n = (hi - lo + 1).astype(np.float64)
        sums = mom[:, hi + 1] - mom[:, lo]
        cxx = sums[2] - sums[0] * sums[0] / n
        cyy = sums[3] - sums[1] * sums[1] / n
        cxy = sums[4] - sums[0] * sums[1] / n
        least = 0.5 * (cxx + cyy) - np.sqrt(0.25 * (cxx - cyy) ** 2 + cxy * cxy)
        a2 = np.arctan2(-2.0 * cxy, cyy - cxx)  # twice the normal's angle
        perp = np.maximum(
            0.5 * (sums[5] + sums[6] * np.cos(a2) + sums[7] * np.sin(a2)), GRAZING_FLOOR * sums[5]
        )
        fail = (n >= 2 * few) & (least / perp * n > _chi2_999(np.maximum(n - 2.0, 1.0)))
        if not fail.any():
            break
        f = fail.nonzero()[0]
        q = _best_cuts(mom, lo[f], hi[f] + 1, few)
        lo = np.concatenate((lo, q))
        hi = np.concatenate((hi, hi[f]))
        hi[f] = q - 1
        order = np.argsort(lo, kind="stable")
        lo, hi = lo[order], hi[order]
    n = (hi - lo + 1).astype(np.float64)
    sx, sy, sxx, syy, sxy = (mom[:5, hi + 1] - mom[:5, lo]) / n
    alpha = 0.5 * np.arctan2(-2.0 * (sxy - sx * sy), (syy - sy * sy) - (sxx - sx * sx))
    ca, sa = np.cos(alpha), np.sin(alpha)

    # 3. The ``trim`` returns on each side of a boundary inside a cluster, which may belong to
    # the other line, are left out of the fits. Too few returns or too short (measured before
    # the trim): dropped now, before any weighted fit.
    length = np.abs(-(x[hi] - x[lo]) * sa + (y[hi] - y[lo]) * ca)  # before the trim
    joined = lo[1:] == hi[:-1] + 1
    lo = lo + trim * np.concatenate(([False], joined))
    hi = hi - trim * np.concatenate((joined, [False]))
    # A line seen more obliquely than the breakpoint angle cannot be a surface whose returns
    # stayed in one cluster (the breakpoint test of extract_lines): a jump across a depth
    # edge, e.g. the returns between a box's edge and the wall behind it.
    seen = np.abs(np.cos(phi[(lo + hi) // 2] - alpha)) >= np.sin(cfg.breakpoint_angle)
    keep = (hi - lo + 1 >= cfg.min_points) & (length >= shortest) & seen
    if not keep.any():
        return []
    lo, hi, alpha = lo[keep], hi[keep], alpha[keep]
    r0 = (ox + sx[keep]) * ca[keep] + (oy + sy[keep]) * sa[keep]
    alpha = np.where(r0 < 0.0, alpha + np.pi, alpha)

    # 4. One maximum-likelihood fit with covariance of each kept segment.
    seg, idx = _label(lo, hi + 1)
    m = lo.size
    var_phi = (rho * cfg.angle_sigma) ** 2
    px, py, pphi, pvr, pvp = x[idx], y[idx], phi[idx], var_rho[idx], var_phi[idx]
    a_f, r_f, state = _fit_lines(px, py, pphi, pvr, pvp, seg, m, alpha, 2, cfg.tolerance)
    cov, t = _fit_covariance(state, a_f)
    starts = np.concatenate(([0], (hi - lo + 1).cumsum()[:-1]))
    ends = _ends(a_f, r_f, np.minimum.reduceat(t, starts), np.maximum.reduceat(t, starts))
    pieces = ends
    groups = np.arange(m)
    if cfg.merge and m > 1:
        groups = merge_groups(
            np.column_stack([a_f, r_f]), cov, ends, cfg.merge_gate, cfg.merge_model_sigma, cfg.merge_max_gap
        )
        for attempt in range(2):
            g = int(groups.max()) + 1
            if g == m:
                break
            lab = groups[seg]
            order = np.argsort(lab, kind="stable")
            lab = lab[order]
            ox_, oy_, ophi, ovr, ovp = px[order], py[order], pphi[order], pvr[order], pvp[order]
            size = np.bincount(seg, minlength=m)
            lead = np.full(g, -1)
            for k in np.argsort(size, kind="stable").tolist():
                lead[groups[k]] = k
            a_g, r_g, state = _fit_lines(ox_, oy_, ophi, ovr, ovp, lab, g, a_f[lead], 2, cfg.tolerance)
            # A merged line must still explain its returns (chi-square test, as in
            # extract_lines); else its pieces stay apart.
            bad = _misfit_groups(ox_, oy_, ophi, ovr, ovp, lab, groups, a_g, r_g)
            if bad.any() and attempt == 0:
                groups = _split_groups(groups, bad)
                continue
            a_f, r_f = a_g, r_g
            cov, t = _fit_covariance(state, a_f)
            seg, m, idx = lab, g, idx[order]
            starts = (np.concatenate(([True], lab[1:] != lab[:-1]))).nonzero()[0]
            ends = _ends(a_f, r_f, np.minimum.reduceat(t, starts), np.maximum.reduceat(t, starts))
            break

    n_pts = np.bincount(seg, minlength=m)
    stop_at = n_pts.cumsum().tolist()
    counts, alphas, rs = n_pts.tolist(), a_f.tolist(), r_f.tolist()
    sorted_beams = beam[idx]
    lines = [
        LineSegment(
            alpha=alphas[k],
            r=rs[k],
            covariance=cov[k],
            end_points=ends[k],
            n_points=counts[k],
            indices=sorted_beams[stop_at[k] - counts[k] : stop_at[k]],
            pieces=pieces[groups == k].reshape(-1, 2),
        )
        for k in range(m)
    ]
    if m < len(pieces):
        lines.sort(key=lambda line: int(line.indices[0]))
    return lines


def _split_long(
    x: FloatArray, y: FloatArray, thr: FloatArray, s: IntArray, e: IntArray, few: int
) -> tuple[IntArray, IntArray]:
    """:func:`baselines.features.lines._split` that does not split segments it would drop.

    A segment with fewer than ``few`` interior points is kept as it is (its parts would have too
    few returns to be kept); otherwise the same breadth-first end-point split. Returns
    ``(start, end)`` (inclusive, sorted; a split point ends one segment and starts the next).
    """
    out_s: list[IntArray] = []
    out_e: list[IntArray] = []
    while s.size:
        ax, ay = x[s], y[s]
        dx, dy = x[e] - ax, y[e] - ay
        norm = np.hypot(dx, dy)
        norm[~(norm > 0.0)] = 1.0
        n_in = e - s - 1
        leaf = n_in < few
        if leaf.any():
            out_s.append(s[leaf])
            out_e.append(e[leaf])
            inner = ~leaf
            s, e, n_in = s[inner], e[inner], n_in[inner]
            if not s.size:
                break
            ax, ay, dx, dy, norm = ax[inner], ay[inner], dx[inner], dy[inner], norm[inner]
        offsets = n_in.cumsum() - n_in
        total = int(offsets[-1] + n_in[-1])
        idx = np.arange(total) + (s + 1 - offsets).repeat(n_in)
        dist = np.abs(
            dx.repeat(n_in) * (y[idx] - ay.repeat(n_in)) - dy.repeat(n_in) * (x[idx] - ax.repeat(n_in))
        )
        ratio = dist / (norm.repeat(n_in) * thr[idx])
        best = np.maximum.reduceat(ratio, offsets)
        split = best > 1.0
        if not split.all():
            keep = ~split
            out_s.append(s[keep])
            out_e.append(e[keep])
            if not split.any():
                break
        c = np.minimum.reduceat(np.where(ratio == best.repeat(n_in), idx, total + x.size), offsets)
        s, e, c = s[split], e[split], c[split]
        s, e = np.concatenate((s, c)), np.concatenate((c, e))
    start = np.concatenate(out_s)
    end = np.concatenate(out_e)
    order = np.argsort(start, kind="stable")
    return start[order], end[order]


def _best_cuts(mom: FloatArray, a: IntArray, b: IntArray, margin: int) -> IntArray:
    """Where to cut each run ``[a, b)`` of points in two lines.

    ``mom`` holds the prefix sums of ``(x, y, x^2, y^2, x y)`` (rows 0-4, column ``i`` the sum
    over points ``< i``). For every cut ``q`` in ``[a + margin, b - margin]`` the two parts'
    total-least-squares residuals (the least eigenvalue of each part's scatter matrix) are
    added; the first cut with the least sum wins (``a + margin`` when there is no candidate).

    Returns:
        First point of the second part of each run, shape ``(len(a),)``.
    """
    lo_q = a + margin
    hi_q = np.maximum(b - margin, lo_q)
    run, q = _label(lo_q, hi_q + 1)
    cost = np.zeros(q.size)
    for p0, p1 in ((a[run], q), (q, b[run])):
        m = mom[:5, p1] - mom[:5, p0]
        k = np.maximum(p1 - p0, 1)
        cxx = m[2] - m[0] * m[0] / k
        cyy = m[3] - m[1] * m[1] / k
        cxy = m[4] - m[0] * m[1] / k
        cost += 0.5 * (cxx + cyy) - np.sqrt(0.25 * (cxx - cyy) ** 2 + cxy * cxy)
    first = np.concatenate(([0], (hi_q - lo_q + 1).cumsum()[:-1]))
    best = np.minimum.reduceat(cost, first)
    hit = (cost <= best[run]).nonzero()[0]
    take = np.concatenate(([True], run[hit][1:] != run[hit][:-1]))
    return np.asarray(q[hit[take]], dtype=np.intp)
