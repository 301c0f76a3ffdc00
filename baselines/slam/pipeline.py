"""FastSLAM over a laser log: scans -> features -> filter -> trajectory (no file I/O here).

The log is any :class:`baselines.datasets.LaserLog` (duck-typed: ``timestamps``, ``ranges``,
``angles``, ``max_range``, ``odometry``), so the same pipeline runs on every reader's output.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from baselines.features import CornerConfig, LineExtractionConfig, extract_features, range_sigma
from baselines.slam.fastslam import FastSlam, FastSlamConfig, FeatureFrame, frame_from_features
from baselines.slam.geometry import relative

FloatArray = NDArray[np.float64]


class ScanLog(Protocol):
    """What the pipeline reads from a log (:class:`baselines.datasets.LaserLog` has it)."""

    @property
    def timestamps(self) -> FloatArray: ...
    @property
    def ranges(self) -> FloatArray: ...
    @property
    def angles(self) -> FloatArray: ...
    @property
    def max_range(self) -> float: ...
    @property
    def odometry(self) -> FloatArray | None: ...


@dataclass(frozen=True)
class SlamRun:
    """The outcome of a run.

    Attributes:
        trajectory: ``(T, 4)`` rows ``(t, x, y, theta)`` [s, m, m, rad] of the best particle.
        slam: The filter after the last scan (its map, counters).
        seconds_per_scan: Mean wall time of one filter update, features excluded [s].
        feature_seconds_per_scan: Mean wall time of the feature extraction [s].
    """

    trajectory: FloatArray
    slam: FastSlam
    seconds_per_scan: float
    feature_seconds_per_scan: float


def scan_features(
    ranges: FloatArray,
    angles: FloatArray,
    max_range: float,
    line_config: LineExtractionConfig | None = None,
    corner_config: CornerConfig | None = None,
) -> FeatureFrame:
    """The :class:`FeatureFrame` of one scan (:func:`baselines.features.extract_features`).

    Args:
        ranges: ``(n,)`` ranges [m]; readings ``>= max_range`` or ``<= 0`` are no return.
        angles: ``(n,)`` beam angles [rad].
        max_range: No-return threshold [m].
        line_config: Settings of the line extraction.
        corner_config: Settings of the corner extraction.
    """
    r = np.where((ranges >= max_range) | ~np.isfinite(ranges) | (ranges <= 0.0), 0.0, ranges)
    lines, corners = extract_features(r, angles, range_sigma(r), line_config, corner_config)
    return frame_from_features(lines, corners)


def odometry_increments(odometry: FloatArray) -> FloatArray:
    """``(T - 1, 3)`` robot-frame increments between consecutive odometry poses ``(T, 3)``."""
    o = np.asarray(odometry, dtype=float)
    return relative(o[:-1], o[1:])


def run_fastslam(
    log: ScanLog,
    config: FastSlamConfig | None = None,
    use_odometry: bool = True,
    progress: Callable[[int, int], object] | None = None,
) -> SlamRun:
    """Run :class:`FastSlam` over every scan of a log.

    Args:
        log: The laser log.
        config: Filter settings.
        use_odometry: Give the log's odometry to the filter (as the matching guess and fallback,
            or as the proposal mean with ``motion="odometry"``).
        progress: Called as ``progress(done, total)`` after each scan (for a progress bar).

    Returns:
        The run; the first pose is the origin (the map frame is the first scan's).
    """
    import time

    n = len(log.timestamps)
    odo = None
    if use_odometry and log.odometry is not None:
        odo = odometry_increments(log.odometry)
    slam = FastSlam(config)
    t_feat = t_slam = 0.0
    for k in range(n):
        t0 = time.perf_counter()
        frame = scan_features(log.ranges[k], log.angles, log.max_range)
        t1 = time.perf_counter()
        slam.update(frame, None if (odo is None or k == 0) else odo[k - 1])
        t2 = time.perf_counter()
        t_feat += t1 - t0
        t_slam += t2 - t1
        if progress is not None:
            progress(k + 1, n)
    traj = np.column_stack([log.timestamps, slam.trajectory()])
    return SlamRun(traj, slam, t_slam / max(n, 1), t_feat / max(n, 1))


def relative_translation_errors(estimate: FloatArray, reference: FloatArray, delta: int = 1) -> FloatArray:
    """Translational RPE: ``|| trans(rel(ref_i, ref_i+d)) - trans(rel(est_i, est_i+d)) ||`` [m].

    The relative-pose error of Kümmerle et al. 2009 on consecutive pairs (not their hand-checked
    relations), the same quantity as ``evo_rpe --pose_relation trans_part --delta d``.

    Args:
        estimate: ``(T, 3)`` estimated poses.
        reference: ``(T, 3)`` reference poses.
        delta: Pose index step of each relation.

    Returns:
        ``(T - delta,)`` errors [m].
    """
    e = relative(estimate[:-delta], estimate[delta:])
    r = relative(reference[:-delta], reference[delta:])
    # The error pose rel_ref^-1 * rel_est; its translation has the norm below.
    err = relative(r, e)
    return np.asarray(np.hypot(err[:, 0], err[:, 1]), dtype=float)
