"""Map error of a SLAM feature map against a floor plan's ground truth (pure numpy, no I/O).

The ground truth is :meth:`uav_envs.maps.FloorPlan.wall_lines` (segments) and
:meth:`uav_envs.maps.FloorPlan.corners`; the map is a set of segments (map lines cut to their
extent, :func:`baselines.slam.plotting.line_extents`) and corner points, both already in the
plan's frame (:func:`transform_points` moves start-frame features there with the start pose).

Figures:

- **end point error**: the distance of each end point of a map segment to the nearest true wall
  segment [m] (0 for a perfect map; a map shifted by ``d`` normal to isolated walls gives ``d``);
- **walls recovered**: a true wall counts as recovered when the map segments parallel to it
  (within ``angle_tolerance``) and near its line (both end points within ``distance_tolerance``)
  cover at least ``coverage`` of its length, their projections onto it united;
- **corners recovered**: a true corner counts as recovered when a map corner lies within
  ``radius`` of it; the corner error is the distance of each map corner to the nearest true one.

Which true walls and corners a flight could have recovered is judged from the scans at the true
poses (:func:`observed_length`, :func:`observed_corners`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def _segments(segments: ArrayLike, name: str) -> FloatArray:
    s = np.asarray(segments, dtype=np.float64)
    if s.size == 0:
        return np.zeros((0, 2, 2))
    if s.ndim != 3 or s.shape[1:] != (2, 2):
        raise ValueError(f"{name} must have shape (n, 2, 2) (end points), got {s.shape}")
    if not np.all(np.isfinite(s)):
        raise ValueError(f"{name} contain non-finite end points")
    return s


def _points(points: ArrayLike, name: str) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.size == 0:
        return np.zeros((0, 2))
    if p.ndim != 2 or p.shape[1] < 2:
        raise ValueError(f"{name} must have shape (n, 2) (or (n, k >= 2), x and y first), got {p.shape}")
    return p[:, :2]


def transform_points(points: ArrayLike, pose: ArrayLike) -> FloatArray:
    """Points given in the frame of ``pose`` = ``(x, y, theta)`` [m, m, rad], moved to the world.

    Args:
        points: ``(..., 2)`` points [m] (segments ``(n, 2, 2)`` work too).
        pose: ``(3,)`` the frame's pose in the world.

    Returns:
        Same shape as ``points``: ``R(theta) p + (x, y)``.
    """
    p = np.asarray(points, dtype=np.float64)
    x, y, th = np.asarray(pose, dtype=np.float64).reshape(3)
    c, s = np.cos(th), np.sin(th)
    out = np.empty_like(p)
    out[..., 0] = c * p[..., 0] - s * p[..., 1] + x
    out[..., 1] = s * p[..., 0] + c * p[..., 1] + y
    return out


def point_segment_distances(points: ArrayLike, segments: ArrayLike) -> FloatArray:
    """Distances of points to segments (to the nearest point of each, end points included).

    Args:
        points: ``(n, 2)`` points [m].
        segments: ``(m, 2, 2)`` end points [m].

    Returns:
        ``(n, m)`` distances [m].
    """
    p = _points(points, "points")
    s = _segments(segments, "segments")
    a = s[:, 0]
    d = s[:, 1] - a
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
    rel = p[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("nmj,mj->nm", rel, d) / dd, 0.0, 1.0)
    foot = a[None] + t[..., None] * d[None]
    return np.asarray(np.linalg.norm(p[:, None, :] - foot, axis=2), dtype=np.float64)


def endpoint_errors(map_segments: ArrayLike, true_segments: ArrayLike) -> FloatArray:
    """Distance of each map segment's end points to the nearest true wall segment.

    Args:
        map_segments: ``(k, 2, 2)`` map segments [m].
        true_segments: ``(m, 2, 2)`` true walls [m], ``m >= 1``.

    Returns:
        ``(k, 2)`` distances [m].
    """
    ms = _segments(map_segments, "map_segments")
    ts = _segments(true_segments, "true_segments")
    if len(ts) == 0:
        raise ValueError("true_segments is empty: no wall to measure against")
    if len(ms) == 0:
        return np.zeros((0, 2))
    dist = point_segment_distances(ms.reshape(-1, 2), ts).min(axis=1)
    return dist.reshape(-1, 2)


def _direction(s: FloatArray) -> tuple[FloatArray, FloatArray]:
    d = s[:, 1] - s[:, 0]
    length = np.linalg.norm(d, axis=1)
    return d / np.maximum(length, 1e-12)[:, None], length


def walls_recovered(
    map_segments: ArrayLike,
    true_segments: ArrayLike,
    distance_tolerance: float = 0.15,
    angle_tolerance: float = float(np.deg2rad(5.0)),
    coverage: float = 0.5,
) -> BoolArray:
    """Which true walls the map recovers (see the module docstring).

    Args:
        map_segments: ``(k, 2, 2)`` map segments [m].
        true_segments: ``(m, 2, 2)`` true walls [m].
        distance_tolerance: Largest distance of a map end point from the wall's line [m].
        angle_tolerance: Largest angle between a map segment and the wall [rad].
        coverage: Fraction of the wall's length the matching segments must cover.

    Returns:
        ``(m,)`` true where the wall is recovered.
    """
    if distance_tolerance <= 0.0 or angle_tolerance <= 0.0 or not 0.0 < coverage <= 1.0:
        raise ValueError(
            "need distance_tolerance > 0, angle_tolerance > 0 and 0 < coverage <= 1, got "
            f"{distance_tolerance}, {angle_tolerance}, {coverage}"
        )
    ms = _segments(map_segments, "map_segments")
    ts = _segments(true_segments, "true_segments")
    out = np.zeros(len(ts), dtype=bool)
    if len(ms) == 0 or len(ts) == 0:
        return out
    md, _ = _direction(ms)
    for i, (a, b) in enumerate(ts):
        u = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
        length = float(np.linalg.norm(b - a))
        n = np.array([-u[1], u[0]])
        parallel = np.abs(md @ u) >= np.cos(angle_tolerance)
        near = np.all(np.abs((ms - a) @ n) <= distance_tolerance, axis=1)
        ok = parallel & near
        if not ok.any():
            continue
        t = np.sort(np.clip((ms[ok] - a) @ u, 0.0, length), axis=1)
        covered, end = 0.0, 0.0
        for lo, hi in t[np.argsort(t[:, 0])]:
            lo = max(lo, end)
            if hi > lo:
                covered += hi - lo
                end = hi
        out[i] = covered >= coverage * length - 1e-12
    return out


def corner_errors(map_corners: ArrayLike, true_corners: ArrayLike) -> FloatArray:
    """Distance of each map corner to the nearest true corner [m], shape ``(c,)``."""
    mc = _points(map_corners, "map_corners")
    tc = _points(true_corners, "true_corners")
    if len(tc) == 0:
        raise ValueError("true_corners is empty: no corner to measure against")
    if len(mc) == 0:
        return np.zeros(0)
    return np.asarray(np.linalg.norm(mc[:, None] - tc[None], axis=2).min(axis=1), dtype=np.float64)


def corners_recovered(map_corners: ArrayLike, true_corners: ArrayLike, radius: float = 0.2) -> BoolArray:
    """Which true corners have a map corner within ``radius`` [m], shape ``(m,)``."""
    if radius <= 0.0:
        raise ValueError(f"radius must be positive, got {radius}")
    mc = _points(map_corners, "map_corners")
    tc = _points(true_corners, "true_corners")
    if len(mc) == 0 or len(tc) == 0:
        return np.zeros(len(tc), dtype=bool)
    return np.asarray(np.linalg.norm(tc[:, None] - mc[None], axis=2).min(axis=1) <= radius)


def observed_length(
    true_segments: ArrayLike, points: ArrayLike, tolerance: float = 0.05, bin_size: float = 0.1
) -> FloatArray:
    """Length of each true wall that has scan returns on it [m], shape ``(m,)``.

    Each wall is cut into bins of ``bin_size``; a bin counts when a return (at the true pose) lies
    within ``tolerance`` of the wall's line and projects into it.

    Args:
        true_segments: ``(m, 2, 2)`` true walls [m].
        points: ``(n, 2)`` world returns [m].
        tolerance: Largest distance of a return from the wall [m].
        bin_size: Bin length [m].
    """
    if tolerance <= 0.0 or bin_size <= 0.0:
        raise ValueError(f"tolerance and bin_size must be positive, got {tolerance}, {bin_size}")
    ts = _segments(true_segments, "true_segments")
    p = _points(points, "points")
    out = np.zeros(len(ts))
    for i, (a, b) in enumerate(ts):
        length = float(np.linalg.norm(b - a))
        u = (b - a) / max(length, 1e-12)
        n = np.array([-u[1], u[0]])
        t = (p - a) @ u
        on = (np.abs((p - a) @ n) <= tolerance) & (t >= 0.0) & (t <= length)
        bins = max(1, int(np.ceil(length / bin_size)))
        hit = np.unique(np.minimum((t[on] / length * bins).astype(int), bins - 1))
        out[i] = len(hit) * length / bins
    return out


def observed_corners(
    true_corners: ArrayLike, points: ArrayLike, radius: float = 0.1, count: int = 3
) -> BoolArray:
    """Which true corners have at least ``count`` returns within ``radius`` [m], shape ``(m,)``."""
    tc = _points(true_corners, "true_corners")
    p = _points(points, "points")
    if len(tc) == 0 or len(p) == 0:
        return np.zeros(len(tc), dtype=bool)
    from scipy.spatial import cKDTree

    hits = cKDTree(p).query_ball_point(tc, radius, return_length=True)
    return np.asarray(np.asarray(hits) >= count)


@dataclass(frozen=True)
class MapScore:
    """Map error of one feature map (NaN where the map has no feature of that kind).

    Attributes:
        lines: Map segments scored.
        endpoint_mean: Mean end point distance to the nearest true wall [m].
        endpoint_median: Median of the same [m].
        walls_recovered: Fraction of the eligible true walls recovered.
        walls: Eligible true walls.
        corners: Map corners scored.
        corner_mean: Mean distance of a map corner to the nearest true corner [m].
        corners_recovered: Fraction of the eligible true corners recovered.
        true_corners: Eligible true corners.
    """

    lines: int
    endpoint_mean: float
    endpoint_median: float
    walls_recovered: float
    walls: int
    corners: int
    corner_mean: float
    corners_recovered: float
    true_corners: int


def score_map(
    map_segments: ArrayLike | None,
    map_corners: ArrayLike | None,
    true_segments: ArrayLike,
    true_corners: ArrayLike,
    wall_mask: ArrayLike | None = None,
    corner_mask: ArrayLike | None = None,
    distance_tolerance: float = 0.15,
    angle_tolerance: float = float(np.deg2rad(5.0)),
    coverage: float = 0.5,
    corner_radius: float = 0.2,
) -> MapScore:
    """All map figures of one map (``None`` for a kind of feature the method does not map).

    Args:
        map_segments: ``(k, 2, 2)`` map segments in the plan's frame [m], or ``None``.
        map_corners: ``(c, 2)`` map corners in the plan's frame [m], or ``None``.
        true_segments: ``(m, 2, 2)`` true walls [m] (all of them: end point errors use all).
        true_corners: ``(p, 2)`` (or ``(p, 3)``) true corners [m].
        wall_mask: ``(m,)`` the walls the recovered fraction is over (default: all).
        corner_mask: ``(p,)`` the corners the recovered fraction is over (default: all).
        distance_tolerance: See :func:`walls_recovered`.
        angle_tolerance: See :func:`walls_recovered`.
        coverage: See :func:`walls_recovered`.
        corner_radius: See :func:`corners_recovered`.
    """
    ts = _segments(true_segments, "true_segments")
    tc = _points(true_corners, "true_corners")
    wm = np.ones(len(ts), dtype=bool) if wall_mask is None else np.asarray(wall_mask, dtype=bool)
    cm = np.ones(len(tc), dtype=bool) if corner_mask is None else np.asarray(corner_mask, dtype=bool)
    if wm.shape != (len(ts),) or cm.shape != (len(tc),):
        raise ValueError(f"masks must have shapes ({len(ts)},) and ({len(tc)},), got {wm.shape}, {cm.shape}")
    nan = float("nan")
    lines, e_mean, e_med, w_frac = 0, nan, nan, nan
    if map_segments is not None:
        ms = _segments(map_segments, "map_segments")
        lines = len(ms)
        if lines:
            e = endpoint_errors(ms, ts)
            e_mean, e_med = float(e.mean()), float(np.median(e))
        rec = walls_recovered(ms, ts[wm], distance_tolerance, angle_tolerance, coverage)
        w_frac = float(rec.mean()) if len(rec) else nan
    corners, c_mean, c_frac = 0, nan, nan
    if map_corners is not None:
        mc = _points(map_corners, "map_corners")
        corners = len(mc)
        if corners and len(tc):
            c_mean = float(corner_errors(mc, tc).mean())
        rc = corners_recovered(mc, tc[cm], corner_radius)
        c_frac = float(rc.mean()) if len(rc) else nan
    return MapScore(lines, e_mean, e_med, w_frac, int(wm.sum()), corners, c_mean, c_frac, int(cm.sum()))


__all__ = [
    "MapScore",
    "corner_errors",
    "corners_recovered",
    "endpoint_errors",
    "observed_corners",
    "observed_length",
    "point_segment_distances",
    "score_map",
    "transform_points",
    "walls_recovered",
]
