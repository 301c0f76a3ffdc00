"""SLAM over a laser log: scans -> features -> filter -> trajectory (no file I/O here).

:func:`run_fastslam` runs the customised FastSLAM (section 8.3); :func:`run_point_slam` the KF,
EKF or UKF SLAM of section 8.2 with the scans' corners as point landmarks. The log is any
:class:`baselines.datasets.LaserLog` (duck-typed: ``timestamps``, ``ranges``, ``angles``,
``max_range``, ``odometry``), so the same pipeline runs on every reader's output.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from baselines.features import CornerConfig, LineExtractionConfig, extract_features, range_sigma
from baselines.slam.ekf import EkfSlam, KfSlam, SlamNoise, UkfSlam
from baselines.slam.fastslam import FastSlam, FastSlamConfig, FeatureFrame, frame_from_features
from baselines.slam.geometry import relative

FloatArray = NDArray[np.float64]
PointMethod = Literal["kf", "ekf", "ukf"]
#: The point-landmark filters by name.
POINT_FILTERS: dict[str, type[EkfSlam] | type[KfSlam]] = {"kf": KfSlam, "ekf": EkfSlam, "ukf": UkfSlam}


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


@dataclass(frozen=True)
class PointSlamRun:
    """The outcome of a point-landmark filter run (:func:`run_point_slam`).

    Attributes:
        trajectory: ``(T, 4)`` rows ``(t, x, y, theta)`` [s, m, m, rad], the filter's mean after
            each scan's update, in the first scan's frame (fewer rows than scans when the run
            was stopped by its time budget).
        landmarks: ``(N, 2)`` landmark (corner) positions after the last scan [m].
        seconds_per_scan: Mean wall time of one predict + update, features excluded [s].
        feature_seconds_per_scan: Mean wall time of the corner extraction [s] (0 when the
            corners were given).
        max_seconds_per_scan: Longest predict + update [s] (the filters' cost grows with the map).
        observations: Corners given to the filter over the run.
    """

    trajectory: FloatArray
    landmarks: FloatArray
    seconds_per_scan: float
    feature_seconds_per_scan: float
    max_seconds_per_scan: float
    observations: int


def corner_frames(log: ScanLog) -> tuple[list[tuple[FloatArray, FloatArray]], float]:
    """Every scan's corners ``(c, 2)`` [m] and covariances ``(c, 2, 2)`` [m^2] in the scanner frame.

    Returns:
        ``(frames, seconds)``: one pair per scan and the mean extraction time per scan [s].
    """
    import time

    frames = []
    t0 = time.perf_counter()
    for k in range(len(log.timestamps)):
        f = scan_features(log.ranges[k], log.angles, log.max_range)
        frames.append((f.corners, f.corner_cov))
    return frames, (time.perf_counter() - t0) / max(len(log.timestamps), 1)


def run_point_slam(
    method: PointMethod,
    timestamps: FloatArray,
    frames: Sequence[tuple[FloatArray, FloatArray]],
    increments: FloatArray,
    noise: SlamNoise,
    corner_sigma: float = 0.05,
    headings: FloatArray | None = None,
    progress: Callable[[int, int], object] | None = None,
    max_seconds: float | None = None,
) -> PointSlamRun:
    """KF, EKF or UKF SLAM (section 8.2) with corner landmarks, driven by odometry increments.

    Each scan: predict with the increment from the previous scan ((8.15) for the KF, (8.16)-(8.17)
    for the EKF, steps 2-5 of the UKF's table (8.18)-(8.21)), then update with the scan's corners
    (JCBB association; a corner outside every landmark's 99.99 % gate starts a landmark).

    Args:
        method: ``"kf"`` (heading given by ``headings``, taken as exact), ``"ekf"`` or ``"ukf"``.
        timestamps: ``(T,)`` scan times [s].
        frames: Per scan ``(corners (c, 2), covariances (c, 2, 2))`` in the scanner frame [m, m^2]
            (:func:`corner_frames`).
        increments: ``(T - 1, 3)`` odometry increments ``(dx, dy, dtheta)`` between scans in the
            frame of the earlier one [m, m, rad].
        noise: Odometry noise per increment and the base observation noise.
        corner_sigma: Model error added to each corner's covariance [m] (a corner of two fitted
            lines is not a point of the world to the extractor's precision).
        headings: ``(T,)`` heading at each scan in the first scan's frame [rad]; needed by the KF.
        progress: Called as ``progress(done, total)`` after each scan.
        max_seconds: Stop after the scan during which the filter's own time (predict + update)
            passes this [s]; the run then covers the first scans only (the UKF's O(N^3) steps
            make a long log take hours).

    Returns:
        The run, over every scan or up to where ``max_seconds`` stopped it; the first pose is the
        origin.
    """
    import time

    n = len(frames)
    if method not in POINT_FILTERS:
        raise ValueError(f"method must be one of {sorted(POINT_FILTERS)}, got {method!r}")
    inc = np.asarray(increments, dtype=float)
    if len(timestamps) != n or inc.shape != (max(n - 1, 0), 3):
        raise ValueError(
            f"need {n} timestamps and ({max(n - 1, 0)}, 3) increments for {n} scans, got "
            f"{len(timestamps)} and {inc.shape}"
        )
    if corner_sigma < 0.0:
        raise ValueError(f"corner_sigma must be at least 0, got {corner_sigma}")
    slam: KfSlam | EkfSlam
    if method == "kf":
        if headings is None or len(headings) != n:
            raise ValueError("method 'kf' needs one heading per scan (the heading is not estimated)")
        slam = KfSlam(noise=noise, heading=float(headings[0]))
    else:
        slam = EkfSlam(noise=noise) if method == "ekf" else UkfSlam(noise=noise)
    poses = np.zeros((n, 3))
    extra = np.eye(2) * corner_sigma**2
    times = np.zeros(n)
    used = 0
    done = 0
    for k in range(n):
        t0 = time.perf_counter()
        if k:
            if isinstance(slam, KfSlam):
                assert headings is not None
                slam.predict(inc[k - 1], heading=float(headings[k]))
            else:
                slam.predict(inc[k - 1])
        z, cov = frames[k]
        if len(z):
            slam.update(z, cov + extra)
            used += len(z)
        times[k] = time.perf_counter() - t0
        poses[k] = slam.pose
        done = k + 1
        if progress is not None:
            progress(done, n)
        if max_seconds is not None and float(times[:done].sum()) > max_seconds:
            break
    else:
        done = n
    traj = np.column_stack([np.asarray(timestamps, dtype=float)[:done], poses[:done]])
    mean = float(times[:done].mean()) if done else 0.0
    worst = float(times[:done].max()) if done else 0.0
    return PointSlamRun(traj, slam.landmarks, mean, 0.0, worst, used)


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
