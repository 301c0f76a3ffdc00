"""Flight-quality metrics of an episode, as pure functions of logged arrays.

The evaluation tool (:mod:`baselines.evaluate`) logs, each control step, the simulated time and
the ground-truth state; these functions turn the logs into the numbers of its table and JSON.
Every function is pure: numpy in, floats or arrays out, no I/O.

Conventions: positions are NED ``(x, y, z)`` [m] with shape ``(n, 3)`` (only ``x, y`` enter the
horizontal errors), times [s] shape ``(n,)``, increasing. Errors are measured after a settling
time (:data:`SETTLE_TIME`, 5 s) so that the take-off transient does not count.

The figures of merit, per task kind:

- hover: the horizontal distance from the hover point (thesis section 4.7: a corner hover 2 m from
  two walls within about a 0.5 m circle; section 5.6 for the quadrotor);
- waypoints: the horizontal distance from the rectangular waypoint path (the polyline through
  the waypoints, closed), i.e. the cross-track error of section 5.6's waypoint flight;
- wall following: the wall-distance error, the horizontal distance from the vehicle to the nearest
  wall face of the plan at flight height minus the set distance (1.4 m, section 4.7), counted only
  outside :data:`CORNER_MARGIN` of the corners (where the set distance to two faces cannot hold);
  the horizontal distance from the task's reference path, which runs at the set distance from the
  walls, as the position error; and the mean horizontal ground speed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uav_envs.frames import FloatArray

#: Time after the start of an episode before position errors count [s].
SETTLE_TIME = 5.0

#: Distance the wall follower holds from the wall [m] (section 4.7).
WALL_DISTANCE = 1.4

#: Samples closer than ``set distance + CORNER_MARGIN`` to a corner of the wall faces do not count
#: in the wall-distance error [m]: round a corner the nearest face changes and no vehicle can hold
#: the set distance to both.
CORNER_MARGIN = 1.0


class MetricsError(ValueError):
    """Bad input to a metric; the message names it."""


def _times(t: ArrayLike) -> FloatArray:
    ta = np.asarray(t, dtype=np.float64)
    if ta.ndim != 1 or ta.size == 0 or not np.all(np.isfinite(ta)):
        raise MetricsError(f"times must be a non-empty finite 1-D array, got shape {ta.shape}")
    if np.any(np.diff(ta) < 0.0):
        raise MetricsError("times must be non-decreasing")
    return ta


def _points(p: ArrayLike, name: str = "positions") -> FloatArray:
    pa = np.asarray(p, dtype=np.float64)
    if pa.ndim != 2 or pa.shape[1] < 2 or not np.all(np.isfinite(pa)):
        raise MetricsError(f"{name} must be a finite (n, 2) or (n, 3) array, got shape {pa.shape}")
    return pa[:, :2]


def settled(t: ArrayLike, settle_time: float = SETTLE_TIME) -> np.ndarray:
    """Mask of the samples at or after the settling time.

    Args:
        t: Times [s], shape ``(n,)``, measured from the episode start.
        settle_time: Settling time [s], ``>= 0``.

    Returns:
        Boolean mask, shape ``(n,)``: ``t - t[0] >= settle_time``.
    """
    ta = _times(t)
    if not settle_time >= 0.0:
        raise MetricsError(f"settle_time must be >= 0 s, got {settle_time}")
    return np.asarray(ta - ta[0] >= settle_time - 1e-9)


def rms(values: ArrayLike) -> float:
    """Root mean square of the values (NaN for none)."""
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    return float(np.sqrt(np.mean(v * v))) if v.size else math.nan


def horizontal_distance(positions: ArrayLike, point: ArrayLike) -> FloatArray:
    """Horizontal distance from each position to a fixed point.

    Args:
        positions: NED positions [m], shape ``(n, 2)`` or ``(n, 3)``.
        point: ``(x, y)`` or ``(x, y, z)`` [m].

    Returns:
        Distances [m], shape ``(n,)``.
    """
    p = _points(positions)
    q = np.asarray(point, dtype=np.float64).reshape(-1)
    if q.size < 2:
        raise MetricsError(f"point must have at least (x, y), got {point!r}")
    return np.asarray(np.hypot(p[:, 0] - q[0], p[:, 1] - q[1]))


def distance_to_segments(points: ArrayLike, segments: ArrayLike) -> FloatArray:
    """Distance from each point to the nearest of a set of line segments (horizontal plane).

    Args:
        points: Points ``(x, y[, z])`` [m], shape ``(n, 2)`` or ``(n, 3)``.
        segments: End points, shape ``(m, 2, 2)`` [m], ``m >= 1``.

    Returns:
        Distances [m], shape ``(n,)``.
    """
    p = _points(points, "points")
    s = np.asarray(segments, dtype=np.float64)
    if s.ndim != 3 or s.shape[1:] != (2, 2) or s.shape[0] == 0:
        raise MetricsError(f"segments must have shape (m, 2, 2) with m >= 1, got {s.shape}")
    a = s[:, 0, :][None, :, :]  # (1, m, 2)
    d = (s[:, 1, :] - s[:, 0, :])[None, :, :]
    ap = p[:, None, :] - a  # (n, m, 2)
    dd = np.sum(d * d, axis=2)
    u = np.where(dd > 0.0, np.sum(ap * d, axis=2) / np.where(dd > 0.0, dd, 1.0), 0.0)
    u = np.clip(u, 0.0, 1.0)
    closest = a + u[:, :, None] * d
    return np.asarray(np.min(np.linalg.norm(p[:, None, :] - closest, axis=2), axis=1))


def wall_distance_errors(
    positions: ArrayLike,
    walls: ArrayLike,
    corners: ArrayLike | None = None,
    distance: float = WALL_DISTANCE,
    corner_margin: float = CORNER_MARGIN,
) -> FloatArray:
    """Error of the distance to the nearest wall face, NaN near corners.

    Args:
        positions: ``(x, y[, z])`` [m], shape ``(n, 2)`` or ``(n, 3)``.
        walls: Wall faces at flight height, end points shape ``(m, 2, 2)`` [m]
            (:meth:`uav_envs.maps.FloorPlan.wall_lines`).
        corners: Corner points ``(x, y[, turn])`` [m], shape ``(k, 2)`` or ``(k, 3)``
            (:meth:`uav_envs.maps.FloorPlan.corners`); ``None`` or empty for none.
        distance: The set distance [m], ``> 0``.
        corner_margin: Samples within ``distance + corner_margin`` of a corner are NaN [m], ``>= 0``.

    Returns:
        ``distance to the nearest face - distance`` [m] (signed: positive too far), shape ``(n,)``.
    """
    if not (distance > 0.0 and corner_margin >= 0.0):
        raise MetricsError(f"distance must be > 0 and corner_margin >= 0, got {distance}, {corner_margin}")
    p = _points(positions)
    err = distance_to_segments(p, walls) - distance
    if corners is not None:
        c = np.asarray(corners, dtype=np.float64)
        if c.size:
            if c.ndim != 2 or c.shape[1] < 2:
                raise MetricsError(f"corners must have shape (k, 2) or (k, 3), got {c.shape}")
            dc = np.min(np.hypot(p[:, None, 0] - c[None, :, 0], p[:, None, 1] - c[None, :, 1]), axis=1)
            err = np.where(dc < distance + corner_margin, np.nan, err)
    return np.asarray(err)


def path_segments(waypoints: ArrayLike, closed: bool = True) -> FloatArray:
    """The segments of the polyline through waypoints.

    Args:
        waypoints: ``(x, y[, h])`` [m], shape ``(k, 2)`` or ``(k, 3)``, ``k >= 2``.
        closed: Add the segment from the last waypoint back to the first.

    Returns:
        Shape ``(k, 2, 2)`` if closed, else ``(k - 1, 2, 2)``.
    """
    w = _points(waypoints, "waypoints")
    if len(w) < 2:
        raise MetricsError(f"need at least 2 waypoints, got {len(w)}")
    ends = np.vstack([w, w[:1]]) if closed else w
    return np.stack([ends[:-1], ends[1:]], axis=1)


def position_error_stats(
    t: ArrayLike, errors: ArrayLike, settle_time: float = SETTLE_TIME
) -> tuple[float, float]:
    """RMS and maximum of an error signal after the settling time.

    Args:
        t: Times [s], shape ``(n,)``.
        errors: Error magnitudes [m], shape ``(n,)``.
        settle_time: Samples before ``t[0] + settle_time`` are ignored [s].

    Returns:
        ``(rms, max)`` [m]; NaN for both when no sample is settled.
    """
    e = np.asarray(errors, dtype=np.float64).reshape(-1)
    mask = settled(t, settle_time)
    if e.shape != mask.shape:
        raise MetricsError(f"errors shape {e.shape} does not match times shape {mask.shape}")
    e = e[mask]
    if e.size == 0:
        return math.nan, math.nan
    return rms(e), float(np.max(np.abs(e)))


def mean_speed(t: ArrayLike, velocities: ArrayLike, settle_time: float = SETTLE_TIME) -> float:
    """Mean horizontal ground speed after the settling time.

    Args:
        t: Times [s], shape ``(n,)``.
        velocities: NED velocities [m/s], shape ``(n, 2)`` or ``(n, 3)``.
        settle_time: Settling time [s].

    Returns:
        Mean of ``hypot(v_n, v_e)`` over the settled samples [m/s] (NaN for none).
    """
    v = _points(velocities, "velocities")
    mask = settled(t, settle_time)
    if len(v) != len(mask):
        raise MetricsError(f"velocities length {len(v)} does not match times length {len(mask)}")
    s = np.hypot(v[mask, 0], v[mask, 1])
    return float(np.mean(s)) if s.size else math.nan


def path_length(positions: ArrayLike) -> float:
    """Horizontal length of a flown path [m]."""
    p = _points(positions)
    return float(np.sum(np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))))


def swept_angle(positions: ArrayLike, centre: ArrayLike) -> float:
    """Signed angle swept around a centre by a path, unwrapped [rad].

    Seen from above in NED (x north, y east) a clockwise loop gives a positive angle, because
    the angle is ``atan2(y - y_c, x - x_c)`` and east lies at +90 deg from north. One full lap
    around the centre sweeps ``2 pi`` in magnitude.

    Args:
        positions: Path ``(x, y[, z])`` [m], shape ``(n, 2)`` or ``(n, 3)``.
        centre: ``(x, y)`` [m].
    """
    p = _points(positions)
    c = np.asarray(centre, dtype=np.float64).reshape(-1)
    ang = np.unwrap(np.arctan2(p[:, 1] - c[1], p[:, 0] - c[0]))
    return float(ang[-1] - ang[0])


def summarize(episodes: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """Aggregate per-episode metrics.

    Error figures are pooled, not averaged: the summary RMS is the root of the mean of the
    episodes' squared RMS values weighted by their settled sample counts (``n_settled``; for the
    wall-distance error ``wall_distance_samples``), the
    maximum is the largest maximum. Rates are the fraction of episodes with the flag set.
    Other numeric keys are averaged over the episodes that have a finite value.

    Args:
        episodes: Per-episode metric dictionaries as made by the evaluation tool. Keys used:
            ``n_settled``, ``*rms*`` errors, ``max_*`` maxima, ``success`` and ``collision`` (bool).

    Returns:
        The summary: ``rms_position_error_m``, ``max_position_error_m``, ``success_rate``,
        ``collision_rate``, ``n_episodes`` and the means of the other numeric keys.
    """
    if not episodes:
        raise MetricsError("summarize needs at least one episode")
    out: dict[str, float] = {"n_episodes": float(len(episodes))}
    keys: list[str] = []
    for ep in episodes:
        for k in ep:
            if k not in keys:
                keys.append(k)
    weights = np.array([float(ep.get("n_settled", 1.0)) for ep in episodes])
    # The wall-distance error counts only its own samples (outside the corner margins).
    wall_weights = np.array(
        [float(ep.get("wall_distance_samples", ep.get("n_settled", 1.0))) for ep in episodes]
    )
    for k in keys:
        if k in ("success", "collision", "n_settled", "seed", "crash_reason"):
            continue
        vals = np.array([float(ep[k]) if isinstance(ep.get(k), int | float) else math.nan for ep in episodes])
        ok = np.isfinite(vals)
        if not np.any(ok):
            out[k] = math.nan
        elif k.startswith("rms_"):
            w = (wall_weights if k == "rms_wall_distance_error_m" else weights)[ok]
            out[k] = float(np.sqrt(np.sum(w * vals[ok] ** 2) / np.sum(w))) if np.sum(w) > 0 else math.nan
        elif k.startswith("max_"):
            out[k] = float(np.max(vals[ok]))
        else:
            out[k] = float(np.mean(vals[ok]))
    out["success_rate"] = float(np.mean([bool(ep.get("success", False)) for ep in episodes]))
    out["collision_rate"] = float(np.mean([bool(ep.get("collision", False)) for ep in episodes]))
    out.setdefault("rms_position_error_m", math.nan)
    out.setdefault("max_position_error_m", math.nan)
    return out


#: Task kinds whose figures :func:`episode_metrics` knows.
TASK_KINDS: tuple[str, ...] = ("hover", "waypoints", "wall_follow", "navigate", "safmc")


def episode_metrics(
    kind: str,
    t: ArrayLike,
    positions: ArrayLike,
    velocities: ArrayLike,
    *,
    goal: ArrayLike | None = None,
    reference_path: ArrayLike | None = None,
    walls: ArrayLike | None = None,
    corners: ArrayLike | None = None,
    wall_distance: float = WALL_DISTANCE,
    corner_margin: float = CORNER_MARGIN,
    settle_time: float = SETTLE_TIME,
) -> dict[str, float]:
    """The figures of one episode from its ground-truth log.

    Args:
        kind: ``"hover"`` (needs ``goal``), ``"waypoints"``, ``"wall_follow"`` or ``"safmc"``
            (need ``reference_path``; for the SAFMC mission the error is the distance from its
            path, which the take-off, the hold and the landing leave).
        t: Times [s], shape ``(n,)``.
        positions: NED positions [m], shape ``(n, 3)``.
        velocities: NED velocities [m/s], shape ``(n, 3)``.
        goal: Hover point NED ``(x, y[, z])`` [m].
        reference_path: Reference polyline, NED ``(k, 2)`` or ``(k, 3)`` [m], used as given
            (a closed loop repeats its first point).
        walls: Wall following: the plan's wall faces at flight height, shape ``(m, 2, 2)`` [m]
            (see :func:`wall_distance_errors`); without them the wall-distance keys are NaN.
        corners: Wall following: the corners of those faces, shape ``(k, 2)`` or ``(k, 3)`` [m].
        wall_distance: Wall following: the set distance [m].
        corner_margin: Wall following: margin round the corners where the wall-distance error
            does not count [m].
        settle_time: Samples before it do not count in the errors [s].

    Returns:
        ``n_settled``, ``rms_position_error_m`` and ``max_position_error_m`` (horizontal distance
        to the goal for hover, to the reference path otherwise), ``mean_speed_mps``,
        ``path_length_m``, ``duration_s``, ``rms_height_error_m`` (hover: to the goal height) and,
        for wall following, ``rms_wall_distance_error_m`` and ``max_wall_distance_error_m``: the
        error of the distance to the nearest wall face (:func:`wall_distance_errors`) over the
        settled samples outside the corner margin, and ``wall_distance_samples``, their number.

    Raises:
        MetricsError: For an unknown kind or a missing goal or path.
    """
    ta = _times(t)
    p = np.asarray(positions, dtype=np.float64)
    v = np.asarray(velocities, dtype=np.float64)
    if p.shape != (len(ta), 3) or v.shape != (len(ta), 3):
        raise MetricsError(
            f"positions and velocities must have shape ({len(ta)}, 3), got {p.shape} and {v.shape}"
        )
    if kind not in TASK_KINDS:
        raise MetricsError(f"unknown task kind {kind!r}; known kinds: {TASK_KINDS}")
    out: dict[str, float] = {}
    mask = settled(ta, settle_time)
    out["n_settled"] = float(np.sum(mask))
    out["duration_s"] = float(ta[-1] - ta[0])
    if kind == "hover":
        if goal is None:
            raise MetricsError("hover metrics need the goal point")
        g = np.asarray(goal, dtype=np.float64).reshape(-1)
        err = horizontal_distance(p, g)
        if g.size >= 3:
            out["rms_height_error_m"] = rms((p[:, 2] - g[2])[mask]) if np.any(mask) else math.nan
    elif kind == "navigate":  # no path to follow: the distance to the goal point
        if goal is None:
            raise MetricsError("navigate metrics need the goal point")
        g = np.asarray(goal, dtype=np.float64).reshape(-1)
        dist = np.linalg.norm(p[:, : g.size] - g[None, :], axis=1)
        out["final_goal_distance_m"] = float(dist[-1])
        out["min_goal_distance_m"] = float(np.min(dist))
        err = np.full(len(ta), math.nan)
    else:
        if reference_path is None:
            raise MetricsError(f"{kind} metrics need the reference path")
        err = distance_to_segments(p, path_segments(reference_path, closed=False))
    out["rms_position_error_m"], out["max_position_error_m"] = (
        (math.nan, math.nan) if kind == "navigate" else position_error_stats(ta, err, settle_time)
    )
    if kind == "wall_follow":
        out["rms_wall_distance_error_m"] = out["max_wall_distance_error_m"] = math.nan
        out["wall_distance_samples"] = 0.0
        if walls is not None:
            we = wall_distance_errors(p, walls, corners, wall_distance, corner_margin)
            we = we[mask & np.isfinite(we)]
            out["wall_distance_samples"] = float(we.size)
            if we.size:
                out["rms_wall_distance_error_m"] = rms(we)
                out["max_wall_distance_error_m"] = float(np.max(np.abs(we)))
    out["mean_speed_mps"] = mean_speed(ta, v, settle_time)
    out["path_length_m"] = path_length(p)
    return out
