"""Compiled association and increment of the planar localizer (thesis eqs. (9.4)-(9.7)).

One round of :meth:`baselines.localization.planar.PlanarLocalizer._increment` as a loop over the
few observed and known features of a scan (``numba.njit``, cached on disk next to this file):
with a handful of corners and lines a scan, numpy's per-call overhead was most of its cost. The
steps and their order are those of the docstring of :mod:`baselines.localization.planar`.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

#: The compiler settings of every kernel here (typed ``Any``: numba has no type hints).
jit: Any = numba.njit(cache=True, nogil=True)


@jit
def increment(
    px, py, c, s, corners, convex, corner_cov, corner_var, known, known_convex, use_convex, refine,
    model_var, refine_gate, corner_gate, min_corners, normals, line_ends, line_var,
    wall_normal, wall_u, wall_t0, wall_length, wall_offsets, cos_angle_gate, wall_gate,
    end_points, end_var, end_gate,
):  # fmt: skip
    """Pair the features at position ``(px, py)`` and heading ``(cos, sin) = (c, s)``.

    Corners (9.4)-(9.5): each observed corner (heading frame, ``(k, 2)``) is moved into the map
    and paired with its nearest known corner (``(m, 2)``) of the same convexity (if
    ``use_convex``) within ``corner_gate``; with ``refine`` a pair must also pass the chi-square
    gate of the corner's covariance plus ``model_var``. A known corner keeps the nearest of the
    observed corners paired with it. With fewer than ``min_corners`` pairs, each observed line
    (normals ``(L, 2)``, distances, end points ``(L, 2, 2)``) is paired with the known wall
    (``(K, ...)``) of the same direction that overlaps it and whose line passes nearest the
    middle of its end points, within ``wall_gate``; its row is ``N . delta = d - N . M`` with the
    wall's normal ``N``, offset ``d`` and that middle ``M``. Each open end of a paired line
    (``end_points`` ``(L, 2, 2)``, heading frame; ``end_var`` ``(L, 2)``, ``inf`` where closed)
    that lies within ``end_gate`` along the wall of the wall's end on the same side (the end
    beyond the line's middle) adds the row ``U . delta = t_end - U . E``, ``U`` the wall's
    direction, ``t_end`` its end and ``E`` the observed end in the map.

    Returns ``(n_rows, degenerate, d0, d1, p, q, r, g0, g1, n_corners, n_walls, n_ends, cost)``: the
    normal equations ``[[p, q], [q, r]] delta = (g0, g1)`` of the weighted least squares (9.7),
    their solution ``(d0, d1)`` by Cramer's rule unless ``degenerate`` (one direction observed;
    then ``cost`` is the residual at zero increment), and the weighted squared residual.
    """
    # Corners.
    k = corners.shape[0]
    m = known.shape[0]
    nearest = np.zeros(k, np.int64)
    dist = np.full(k, math.inf)
    ex = np.zeros(k)
    ey = np.zeros(k)
    if m > 0:
        for i in range(k):
            qx = px + (corners[i, 0] * c - corners[i, 1] * s)  # (9.4)
            qy = py + (corners[i, 0] * s + corners[i, 1] * c)
            c00 = corner_cov[i, 0, 0] + model_var
            c01 = corner_cov[i, 0, 1]
            c11 = corner_cov[i, 1, 1] + model_var
            for j in range(m):
                dx = known[j, 0] - qx
                dy = known[j, 1] - qy
                d = math.hypot(dx, dy)
                if use_convex and convex[i] != known_convex[j]:
                    d = math.inf
                if refine:
                    m2 = (c11 * dx * dx - 2.0 * c01 * dx * dy + c00 * dy * dy) / (c00 * c11 - c01 * c01)
                    if not m2 <= refine_gate:
                        d = math.inf
                if d < dist[i]:  # the first known corner of the least distance
                    dist[i] = d
                    nearest[i] = j
                    ex[i] = dx
                    ey[i] = dy
    # One observed corner per known corner: the nearest; rows in the order of the known ones.
    taken = np.full(max(m, 1), -1, np.int64)
    for i in np.argsort(dist):
        if dist[i] <= corner_gate and taken[nearest[i]] < 0:
            taken[nearest[i]] = i
    n_corners = 0
    sw = 0.0
    g0 = 0.0
    g1 = 0.0
    for j in range(m):
        i = taken[j]
        if i >= 0:
            w = 1.0 / corner_var[i]
            n_corners += 1
            sw += w
            g0 += w * ex[i]
            g1 += w * ey[i]

    # Walls, only when too few corners paired.
    n_lines = normals.shape[0]
    n_known = wall_normal.shape[0]
    # One-dimensional rows (direction, right-hand side, weight): the walls' first, then the ends'.
    wall_w = np.zeros(3 * n_lines)
    wall_nx = np.zeros(3 * n_lines)
    wall_ny = np.zeros(3 * n_lines)
    wall_b = np.zeros(3 * n_lines)
    wall_line = np.zeros(n_lines, np.int64)
    wall_of = np.zeros(n_lines, np.int64)
    n_walls = 0
    if n_corners < min_corners and n_known > 0:
        for ln in range(n_lines):
            nx = normals[ln, 0] * c - normals[ln, 1] * s
            ny = normals[ln, 0] * s + normals[ln, 1] * c
            ax = px + (line_ends[ln, 0, 0] * c - line_ends[ln, 0, 1] * s)
            ay = py + (line_ends[ln, 0, 0] * s + line_ends[ln, 0, 1] * c)
            bx = px + (line_ends[ln, 1, 0] * c - line_ends[ln, 1, 1] * s)
            by = py + (line_ends[ln, 1, 0] * s + line_ends[ln, 1, 1] * c)
            mx, my = 0.5 * (ax + bx), 0.5 * (ay + by)  # the observed piece's middle in the map
            best = math.inf
            best_b = 0.0
            best_nx = 0.0
            best_ny = 0.0
            best_k = 0
            for w_k in range(n_known):
                cs = nx * wall_normal[w_k, 0] + ny * wall_normal[w_k, 1]
                sign = 1.0 if cs > 0.0 else (-1.0 if cs < 0.0 else 0.0)
                # The known wall's normal, towards the same side as the observed one, and the
                # distance of the piece's middle from the wall along it: independent of where
                # the map origin is (the observed normal's small direction error would else be
                # multiplied by the distance from the origin).
                wnx, wny = sign * wall_normal[w_k, 0], sign * wall_normal[w_k, 1]
                res = sign * wall_offsets[w_k] - (wnx * mx + wny * my)
                e = abs(res)
                ta = ax * wall_u[w_k, 0] + ay * wall_u[w_k, 1]
                tb = bx * wall_u[w_k, 0] + by * wall_u[w_k, 1]
                ok = (
                    abs(cs) >= cos_angle_gate
                    and e <= wall_gate
                    and max(ta, tb) > wall_t0[w_k]
                    and min(ta, tb) < wall_t0[w_k] + wall_length[w_k]
                )
                if ok and e < best:
                    best = e
                    best_b = res
                    best_nx, best_ny = wnx, wny
                    best_k = w_k
            if best < math.inf:
                wall_w[n_walls] = 1.0 / line_var[ln]
                wall_nx[n_walls] = best_nx
                wall_ny[n_walls] = best_ny
                wall_b[n_walls] = best_b
                wall_line[n_walls] = ln
                wall_of[n_walls] = best_k
                n_walls += 1

    # The open ends of the paired lines, against their walls' ends: rows after the walls'.
    n_ends = 0
    if end_gate > 0.0:
        for i in range(n_walls):
            ln = wall_line[i]
            w_k = wall_of[i]
            ux, uy = wall_u[w_k, 0], wall_u[w_k, 1]
            mid = 0.0
            for e in range(2):
                ex_ = px + (line_ends[ln, e, 0] * c - line_ends[ln, e, 1] * s)
                ey_ = py + (line_ends[ln, e, 0] * s + line_ends[ln, e, 1] * c)
                mid += 0.5 * (ex_ * ux + ey_ * uy)
            for e in range(2):
                if not end_var[ln, e] < math.inf:
                    continue
                ex_ = px + (end_points[ln, e, 0] * c - end_points[ln, e, 1] * s)
                ey_ = py + (end_points[ln, e, 0] * s + end_points[ln, e, 1] * c)
                t = ex_ * ux + ey_ * uy
                t_end = wall_t0[w_k] + wall_length[w_k] if t > mid else wall_t0[w_k]
                if abs(t_end - t) <= end_gate:
                    row = n_walls + n_ends
                    wall_w[row] = 1.0 / end_var[ln, e]
                    wall_nx[row] = ux
                    wall_ny[row] = uy
                    wall_b[row] = t_end - t
                    n_ends += 1

    # Normal equations [[p, q], [q, r]] delta = (g0, g1).
    p = sw
    q = 0.0
    r = sw
    for ln in range(n_walls + n_ends):
        w = wall_w[ln]
        p += w * wall_nx[ln] * wall_nx[ln]
        q += w * wall_nx[ln] * wall_ny[ln]
        r += w * wall_ny[ln] * wall_ny[ln]
        g0 += w * wall_nx[ln] * wall_b[ln]
        g1 += w * wall_ny[ln] * wall_b[ln]
    least = 0.5 * (p + r) - math.hypot(0.5 * (p - r), q)
    degenerate = least <= 1e-9 * max(1.0, p + r)
    d0 = 0.0
    d1 = 0.0
    if not degenerate:
        det = p * r - q * q
        d0 = (r * g0 - q * g1) / det
        d1 = (p * g1 - q * g0) / det
    cost = 0.0
    for j in range(m):
        i = taken[j]
        if i >= 0:
            cost += (1.0 / corner_var[i]) * ((ex[i] - d0) ** 2 + (ey[i] - d1) ** 2)
    for ln in range(n_walls + n_ends):
        cost += wall_w[ln] * (wall_b[ln] - wall_nx[ln] * d0 - wall_ny[ln] * d1) ** 2
    n_rows = n_corners + n_walls + n_ends
    return n_rows, degenerate, d0, d1, p, q, r, g0, g1, n_corners, n_walls, n_ends, cost
