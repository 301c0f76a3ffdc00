"""An ICP odometry run over a whole :class:`~baselines.datasets.LaserLog`.

:func:`run_icp` feeds each scan to one :class:`~baselines.odometry.icp.Icp`, with the wheel
odometry's increment as the initial guess where the log has odometry (the constant-velocity guess
otherwise), and returns the poses in the frame of the log's first reference pose.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from baselines.datasets.log import LaserLog
from baselines.odometry.icp import Icp, IcpConfig, IcpResult, compose, relative


@dataclass(frozen=True)
class IcpRun:
    """Outcome of :func:`run_icp`.

    Attributes:
        poses: Estimated laser poses ``(x, y, theta)``, shape ``(n, 3)`` [m, m, rad], starting at
            the log's first reference pose (or the origin).
        results: The registration of each scan (the first is the identity).
        seconds_per_scan: Mean processor time of one registration [s].
    """

    poses: NDArray[np.float64]
    results: list[IcpResult]
    seconds_per_scan: float


def run_icp(
    log: LaserLog,
    config: IcpConfig | None = None,
    use_odometry: bool = True,
    progress: Callable[[Iterable[int]], Iterable[int]] | None = None,
) -> IcpRun:
    """Run ICP odometry over every scan of ``log``.

    Args:
        log: The scans.
        config: ICP settings (default :class:`IcpConfig`).
        use_odometry: Use the log's odometry increments as initial guesses, where it has odometry.
        progress: Wraps the scan indices, e.g. ``tqdm.tqdm`` for a progress bar.

    Returns:
        The :class:`IcpRun`.
    """
    icp = Icp(config)
    start = log.reference[0] if log.reference is not None else np.zeros(3)
    odometry = log.odometry if use_odometry else None
    poses = np.zeros((len(log), 3))
    results: list[IcpResult] = []
    indices: Iterable[int] = range(len(log))
    if progress is not None:
        indices = progress(indices)
    spent = 0.0
    for i in indices:
        guess = None if odometry is None or i == 0 else relative(odometry[i - 1], odometry[i])
        points = log.points(i)
        t0 = time.process_time()
        results.append(icp.register_frame(points, guess))
        spent += time.process_time() - t0
        poses[i] = compose(start, icp.pose)
    return IcpRun(poses, results, spent / max(len(log) - 1, 1))
