"""An ICP odometry run over a whole :class:`~baselines.datasets.LaserLog`.

:func:`run_icp` feeds each scan to one :class:`~baselines.odometry.icp.Icp`, with the wheel
odometry's increment as the initial guess where the log has odometry (the constant-velocity guess
otherwise), and returns the poses in the frame of the log's first reference pose. With
:class:`MotionLimits` each registration is bounded by what the vehicle can do in the scan interval
(:attr:`baselines.odometry.icp.IcpConfig.motion_bound`): the guard against back-to-front corridor
matches.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from baselines.datasets.log import LaserLog
from baselines.odometry.icp import Icp, IcpConfig, IcpResult, compose, relative


@dataclass(frozen=True)
class MotionLimits:
    """What the vehicle can do between two scans, the bound of each registration.

    The bound of a scan taken ``dt`` after the last one is ``margin * max_speed * dt`` [m] and
    ``margin * max_yaw_rate * dt`` [rad], each at least the floor (log timestamps jitter: Intel
    has scans 5 ms apart that turned 0.5 rad, FR079 0.3 m and 0.3 rad between scans taken 0.05-0.5 s
    apart); the rotation is also capped at half the scanner's
    field of view, beyond which two scans share less than half their view and a scan-to-scan
    match is more likely a symmetric look-alike than the motion.

    Attributes:
        max_speed: Largest speed of the vehicle [m/s] (> 0).
        max_yaw_rate: Largest turn rate [rad/s] (> 0).
        margin: Factor on both (>= 1).
        floor: Smallest bound, ``(translation [m], rotation [rad])``.
    """

    max_speed: float = 1.0
    max_yaw_rate: float = 1.0
    margin: float = 1.5
    floor: tuple[float, float] = (0.5, 0.5)

    def __post_init__(self) -> None:
        if not (self.max_speed > 0 and self.max_yaw_rate > 0):
            raise ValueError(
                "max_speed [m/s] and max_yaw_rate [rad/s] must be > 0, "
                f"got {self.max_speed}, {self.max_yaw_rate}"
            )
        if not self.margin >= 1:
            raise ValueError(f"margin must be >= 1, got {self.margin}")
        if len(self.floor) != 2 or not all(f > 0 for f in self.floor):
            raise ValueError(f"floor must be (translation [m], rotation [rad]), both > 0, got {self.floor}")

    def bound(self, dt: float, field_of_view: float = 2.0 * math.pi) -> tuple[float, float]:
        """The bound ``(translation [m], rotation [rad])`` of a scan ``dt`` [s] after the last one.

        Args:
            dt: Scan interval [s] (a negative one counts as zero).
            field_of_view: Angle the scanner's beams span [rad]; the rotation is capped at half of it.
        """
        dt = max(float(dt), 0.0)
        trans = max(self.margin * self.max_speed * dt, self.floor[0])
        rot = max(self.margin * self.max_yaw_rate * dt, self.floor[1])
        return trans, min(rot, max(0.5 * field_of_view, self.floor[1]))


@dataclass(frozen=True)
class IcpRun:
    """Outcome of :func:`run_icp`.

    Attributes:
        poses: Estimated laser poses ``(x, y, theta)``, shape ``(n, 3)`` [m, m, rad], starting at
            the log's first reference pose (or the origin, where the reference has none there).
        results: The registration of each scan (the first is the identity).
        seconds_per_scan: Mean processor time of one registration [s].
        guarded_scans: Registrations beyond the motion bound, replaced (``IcpResult.guarded``).
    """

    poses: NDArray[np.float64]
    results: list[IcpResult]
    seconds_per_scan: float

    @property
    def guarded_scans(self) -> int:
        """Registrations beyond the motion bound, replaced (``IcpResult.guarded``)."""
        return sum(r.guarded for r in self.results)


def run_icp(
    log: LaserLog,
    config: IcpConfig | None = None,
    use_odometry: bool = True,
    progress: Callable[[Iterable[int]], Iterable[int]] | None = None,
    limits: MotionLimits | None = None,
) -> IcpRun:
    """Run ICP odometry over every scan of ``log``.

    Args:
        log: The scans.
        config: ICP settings (default :class:`IcpConfig`).
        use_odometry: Use the log's odometry increments as initial guesses, where it has odometry.
        progress: Wraps the scan indices, e.g. ``tqdm.tqdm`` for a progress bar.
        limits: Bound each registration by what the vehicle can do in the scan interval
            (:meth:`MotionLimits.bound`, with the log's field of view) where the guess is the
            constant-velocity prediction (with odometry, ``config.guess_gate`` bounds it around
            the measured increment); ``None``: only ``config.motion_bound``.

    Returns:
        The :class:`IcpRun`.
    """
    icp = Icp(config)
    start = np.zeros(3)
    if log.reference is not None and np.all(np.isfinite(log.reference[0])):
        start = log.reference[0]
    odometry = log.odometry if use_odometry else None
    poses = np.zeros((len(log), 3))
    results: list[IcpResult] = []
    indices: Iterable[int] = range(len(log))
    if progress is not None:
        indices = progress(indices)
    spent = 0.0
    fov = float(np.ptp(log.angles)) + (float(np.mean(np.diff(log.angles))) if len(log.angles) > 1 else 0.0)
    for i in indices:
        guess = None if odometry is None or i == 0 else relative(odometry[i - 1], odometry[i])
        points = log.points(i)
        t0 = time.process_time()
        # Where the odometry measured the motion, the guess gate bounds the registration around it;
        # the vehicle's limits bound the scans whose guess is only the constant-velocity prediction.
        bound = None
        if limits is not None and i > 0 and guess is None:
            bound = limits.bound(log.timestamps[i] - log.timestamps[i - 1], fov)
        results.append(icp.register_frame(points, guess, motion_bound=bound))
        spent += time.process_time() - t0
        poses[i] = compose(start, icp.pose)
    return IcpRun(poses, results, spent / max(len(log) - 1, 1))
