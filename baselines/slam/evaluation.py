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
  ``radius`` of it; the corner error is the distance of each map corner to the nearest true one;
- **gated errors**: a map feature (a segment's end point, a corner) farther than ``gate`` from
  every true wall segment is **off-map**: its share is reported as a fraction and it is left out
  of the gated mean and median, which then measure the accuracy of what is on the plan's walls;
  :func:`off_map_causes` sorts the off-map ones into those on a round solid (cylinders are no
  wall lines), those on a wall's line past its end, and the rest.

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


def nearest_wall_distances(points: ArrayLike, true_segments: ArrayLike) -> FloatArray:
    """Distance of each point to the nearest true wall segment [m], shape ``(n,)``."""
    p = _points(points, "points")
    ts = _segments(true_segments, "true_segments")
    if len(ts) == 0:
        raise ValueError("true_segments is empty: no wall to measure against")
    if len(p) == 0:
        return np.zeros(0)
    return np.asarray(point_segment_distances(p, ts).min(axis=1), dtype=np.float64)


#: Codes of :func:`off_map_causes`.
ON_MAP, ROUND_SOLID, PAST_WALL_END, OTHER = 0, 1, 2, 3
#: Names of the off-map causes, by code.
OFF_MAP_CAUSES = {ROUND_SOLID: "round solid", PAST_WALL_END: "past a wall end", OTHER: "other"}


def off_map_causes(
    points: ArrayLike, true_segments: ArrayLike, circles: ArrayLike | None = None, gate: float = 0.3
) -> NDArray[np.intp]:
    """Why each map feature point is (or is not) off the plan's walls.

    Codes: :data:`ON_MAP` (within ``gate`` of a true wall segment); :data:`ROUND_SOLID` (within
    ``gate`` of the outline of a circle, a cylinder's cross-section, which has no wall line);
    :data:`PAST_WALL_END` (within ``gate`` of the infinite line of a true wall, beyond the
    segment's end: a map line carried past a corner or a door post); :data:`OTHER` (none of these).

    Args:
        points: ``(n, 2)`` map feature points in the plan's frame [m].
        true_segments: ``(m, 2, 2)`` true walls [m], ``m >= 1``.
        circles: ``(k, 3)`` rows ``(x, y, radius)`` [m] of the round solids at the scan height.
        gate: The gate [m].

    Returns:
        ``(n,)`` codes.
    """
    if gate <= 0.0:
        raise ValueError(f"gate must be positive, got {gate}")
    p = _points(points, "points")
    ts = _segments(true_segments, "true_segments")
    out = np.full(len(p), OTHER, dtype=np.intp)
    if len(p) == 0:
        return out
    on = nearest_wall_distances(p, ts) <= gate
    d, length = _direction(ts)
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1)
    rel = p[:, None, :] - ts[None, :, 0, :]
    along = np.einsum("nmj,mj->nm", rel, d)
    across = np.abs(np.einsum("nmj,mj->nm", rel, normal))
    past = np.any((across <= gate) & ((along < 0.0) | (along > length[None, :])), axis=1)
    out[past] = PAST_WALL_END
    if circles is not None and np.size(circles):
        c = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
        ring = np.abs(np.linalg.norm(p[:, None, :] - c[None, :, :2], axis=2) - c[None, :, 2])
        out[np.any(ring <= gate, axis=1)] = ROUND_SOLID
    out[on] = ON_MAP
    return out


def _gated(errors: FloatArray, causes: NDArray[np.intp]) -> tuple[float, float, float, tuple[int, int, int]]:
    """Gated mean, median, off-map fraction and off-map counts by cause of feature errors."""
    nan = float("nan")
    if len(errors) == 0:
        return nan, nan, nan, (0, 0, 0)
    on = causes == ON_MAP
    mean = float(errors[on].mean()) if on.any() else nan
    median = float(np.median(errors[on])) if on.any() else nan
    counts = (
        int(np.sum(causes == ROUND_SOLID)),
        int(np.sum(causes == PAST_WALL_END)),
        int(np.sum(causes == OTHER)),
    )
    return mean, median, float(1.0 - on.mean()), counts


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
        corner_median: Median distance of a map corner to the nearest true corner [m].
        gate: The off-map gate [m].
        endpoint_gated_mean: Mean end point error over the end points within ``gate`` of a true
            wall [m].
        endpoint_gated_median: Median of the same [m].
        endpoint_off_map: Fraction of the end points farther than ``gate`` from every true wall.
        endpoint_off_causes: Off-map end points ``(on a round solid, past a wall end, other)``
            (:func:`off_map_causes`).
        corner_gated_mean: Mean corner error over the map corners within ``gate`` of a true wall [m].
        corner_gated_median: Median of the same [m].
        corner_off_map: Fraction of the map corners farther than ``gate`` from every true wall.
        corner_off_causes: Off-map corners by cause, as ``endpoint_off_causes``.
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
    corner_median: float = float("nan")
    gate: float = 0.3
    endpoint_gated_mean: float = float("nan")
    endpoint_gated_median: float = float("nan")
    endpoint_off_map: float = float("nan")
    endpoint_off_causes: tuple[int, int, int] = (0, 0, 0)
    corner_gated_mean: float = float("nan")
    corner_gated_median: float = float("nan")
    corner_off_map: float = float("nan")
    corner_off_causes: tuple[int, int, int] = (0, 0, 0)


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
    gate: float = 0.3,
    circles: ArrayLike | None = None,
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
        gate: Features farther than this from every true wall are off-map [m].
        circles: ``(k, 3)`` round solids ``(x, y, radius)`` [m] for :func:`off_map_causes`.
    """
    ts = _segments(true_segments, "true_segments")
    tc = _points(true_corners, "true_corners")
    wm = np.ones(len(ts), dtype=bool) if wall_mask is None else np.asarray(wall_mask, dtype=bool)
    cm = np.ones(len(tc), dtype=bool) if corner_mask is None else np.asarray(corner_mask, dtype=bool)
    if wm.shape != (len(ts),) or cm.shape != (len(tc),):
        raise ValueError(f"masks must have shapes ({len(ts)},) and ({len(tc)},), got {wm.shape}, {cm.shape}")
    nan = float("nan")
    lines, e_mean, e_med, w_frac = 0, nan, nan, nan
    e_gated: tuple[float, float, float, tuple[int, int, int]] = (nan, nan, nan, (0, 0, 0))
    if map_segments is not None:
        ms = _segments(map_segments, "map_segments")
        lines = len(ms)
        if lines:
            e = endpoint_errors(ms, ts).reshape(-1)
            e_mean, e_med = float(e.mean()), float(np.median(e))
            e_gated = _gated(e, off_map_causes(ms.reshape(-1, 2), ts, circles, gate))
        rec = walls_recovered(ms, ts[wm], distance_tolerance, angle_tolerance, coverage)
        w_frac = float(rec.mean()) if len(rec) else nan
    corners, c_mean, c_med, c_frac = 0, nan, nan, nan
    c_gated: tuple[float, float, float, tuple[int, int, int]] = (nan, nan, nan, (0, 0, 0))
    if map_corners is not None:
        mc = _points(map_corners, "map_corners")
        corners = len(mc)
        if corners and len(tc):
            ce = corner_errors(mc, tc)
            c_mean, c_med = float(ce.mean()), float(np.median(ce))
            c_gated = _gated(ce, off_map_causes(mc, ts, circles, gate))
        rc = corners_recovered(mc, tc[cm], corner_radius)
        c_frac = float(rc.mean()) if len(rc) else nan
    return MapScore(
        lines,
        e_mean,
        e_med,
        w_frac,
        int(wm.sum()),
        corners,
        c_mean,
        c_frac,
        int(cm.sum()),
        corner_median=c_med,
        gate=gate,
        endpoint_gated_mean=e_gated[0],
        endpoint_gated_median=e_gated[1],
        endpoint_off_map=e_gated[2],
        endpoint_off_causes=e_gated[3],
        corner_gated_mean=c_gated[0],
        corner_gated_median=c_gated[1],
        corner_off_map=c_gated[2],
        corner_off_causes=c_gated[3],
    )


__all__ = [
    "OFF_MAP_CAUSES",
    "MapScore",
    "corner_errors",
    "corners_recovered",
    "endpoint_errors",
    "nearest_wall_distances",
    "observed_corners",
    "observed_length",
    "off_map_causes",
    "point_segment_distances",
    "score_map",
    "transform_points",
    "walls_recovered",
]
