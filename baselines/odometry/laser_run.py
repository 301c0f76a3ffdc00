"""An ICP odometry run over a whole :class:`~baselines.datasets.LaserLog`.

:func:`run_icp` feeds each scan to one :class:`~baselines.odometry.icp.Icp`, with the wheel
odometry's increment as the initial guess where the log has odometry (the constant-velocity guess
otherwise), and returns the poses in the frame of the log's first reference pose. With
:class:`MotionLimits` each registration is bounded by what the vehicle can do in the scan interval
(:attr:`baselines.odometry.icp.IcpConfig.motion_bound`): the guard against back-to-front corridor
matches. With ``sparse_normals`` the reference normals of the points that the fixed neighbour gap
leaves alone (far returns of a scanner with coarse beams) are fitted over a gap derived from the
scan's own beam spacing (:func:`sparse_scan_normals`, :class:`SparseNormalsIcp`). With
``far_search`` the heading search's starts reach as far as the run's measured steps
(:func:`far_starts`), for scans farther apart than its fixed shifts cover.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from baselines.datasets.log import LaserLog
from baselines.odometry.icp import (
    Icp,
    IcpConfig,
    IcpResult,
    Reference,
    as_points,
    compose,
    relative,
    scan_normals,
    scan_windows,
)

#: Steepest incidence (angle between a beam and the surface's normal) at which consecutive
#: returns still count as one surface in :func:`sparse_scan_normals` [rad]: returns ``d`` radians
#: of bearing apart at range ``r`` on such a surface lie about ``r d / cos(incidence)`` apart.
SPARSE_INCIDENCE = math.radians(60.0)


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


def sparse_scan_normals(
    points: NDArray[np.float64],
    window: int = 7,
    max_gap: float = 0.3,
    incidence: float = SPARSE_INCIDENCE,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Scan normals (:func:`~baselines.odometry.icp.scan_normals`), widened where the gap is too tight.

    A point whose window holds fewer than 3 points within ``max_gap`` (itself included) has no
    line fit there (:func:`scan_normals` gives it spread 1, and alone an arbitrary normal): with
    coarse beams or at long range consecutive returns on one wall lie farther apart than the gap
    (``r * spacing``: 0.35 m at 10 m for 2 deg beams). Such a point's window takes instead the
    points within ``|bearing difference| * r / cos(incidence)`` of it, the spacing of returns on a
    surface seen at up to ``incidence`` from its normal, ``r`` the point's range: derived from
    the scan's own bearings, so it follows the scanner's beam spacing; window points more beams
    away than the window's half-width (the median bearing step of consecutive returns is the
    beam spacing) lie across no-return beams and are left out (with two points in the window the
    normal is that of the line through them, spread 1; alone, as before). The other points keep
    their :func:`scan_normals` values exactly.

    Args:
        points: One scan's valid returns in beam order, shape ``(n, 2)`` [m].
        window: Points per window (odd, >= 3).
        max_gap: The fixed gap [m] (:attr:`IcpConfig.normal_max_gap`).
        incidence: Steepest incidence of a surface [rad] (< pi / 2).

    Returns:
        ``(normals (n, 2), spread (n,))`` as :func:`scan_normals`.
    """
    p = np.asarray(points, dtype=np.float64)
    normals, spread = scan_normals(p, window, max_gap)
    n = len(p)
    if n < 3:
        return normals, spread
    idx, inside = scan_windows(n, max(int(window) // 2, 1))
    q = p[idx] - p[:, None, :]
    d2 = q[..., 0] ** 2 + q[..., 1] ** 2
    sparse = np.flatnonzero(np.count_nonzero((d2 <= max_gap**2) & inside, axis=1) < 3)
    if sparse.size == 0:
        return normals, spread
    bearing = np.arctan2(p[:, 1], p[:, 0])
    rng = np.hypot(p[sparse, 0], p[sparse, 1])
    apart = np.abs(np.angle(np.exp(1j * (bearing[idx[sparse]] - bearing[sparse, None]))))
    gap = np.maximum(max_gap, apart * rng[:, None] / math.cos(incidence))
    # The scanner's beam spacing: most consecutive returns are neighbouring beams. A window point
    # more beams away than the window is wide lies across no-return beams (a gap in the view, the
    # far end of a capped range), not on the same surface.
    spacing = float(np.median(np.abs(np.angle(np.exp(1j * np.diff(bearing))))))
    reach = (max(int(window) // 2, 1) + 0.5) * spacing
    ok = (d2[sparse] <= gap**2) & inside[sparse] & (apart <= reach)
    w = ok.astype(np.float64)
    cnt = w.sum(axis=1)
    qx, qy = q[sparse, :, 0], q[sparse, :, 1]
    mx, my = (w * qx).sum(axis=1) / cnt, (w * qy).sum(axis=1) / cnt
    cxx = (w * qx * qx).sum(axis=1) / cnt - mx * mx
    cyy = (w * qy * qy).sum(axis=1) / cnt - my * my
    b = 2.0 * ((w * qx * qy).sum(axis=1) / cnt - mx * my)
    a = cxx - cyy
    r = np.hypot(a, b)
    cos2 = np.divide(a, r, out=np.ones(len(sparse)), where=r > 0)
    normals[sparse, 0] = np.copysign(np.sqrt(np.maximum(0.5 * (1.0 - cos2), 0.0)), -b)
    normals[sparse, 1] = np.sqrt(0.5 * (1.0 + cos2))
    major = 0.5 * (cxx + cyy + r)
    line = 0.5 * (cxx + cyy - r) / np.maximum(major, 1e-30)
    spread[sparse] = np.where((cnt >= 3) & (major > 0), line, 1.0)
    return normals, spread


class SparseNormalsIcp(Icp):
    """:class:`~baselines.odometry.icp.Icp` whose key scans' normals are :func:`sparse_scan_normals`'s.

    (Point-to-line with scan-order normals; everything else as :class:`Icp`.)
    """

    def _key_reference(self, points: NDArray[np.float64]) -> Reference:
        """The key scan's :class:`Reference` with :func:`sparse_scan_normals`' normals and spread."""
        cfg = self.config
        p = as_points(points)
        normals, spread = sparse_scan_normals(p, cfg.normal_neighbours, cfg.normal_max_gap)
        return Reference(p, normals, spread)


def far_starts(
    steps: list[float],
    shifts: tuple[tuple[float, float], ...],
    offsets: tuple[float, ...],
    beyond: float = 1.25,
    spacing: float = 0.5,
    most: int = 4,
) -> tuple[tuple[tuple[float, float], ...], tuple[float, ...]] | None:
    """Starts of the heading search for scans far apart, out to the steps the run has measured.

    The fixed shifts (:attr:`IcpConfig.translation_search`, 1 m at most) and heading offsets
    (1 rad) cover a scanner that moves about a metre between scans. Where the run's median step
    is longer than ``beyond`` times the shifts' forward reach (a lower scan rate, a faster
    vehicle), the search adds forward shifts evenly from the reach out to the 90th percentile of
    the steps (at most ``most``, at least ``spacing`` apart) and the offsets ``+-`` the fixed
    largest offset times the ratio of the median step to the reach (the turns grow with the
    interval as the steps do).

    Args:
        steps: Translations of the run's registrations so far [m].
        shifts: The fixed shifts ``(dx, dy)`` [m].
        offsets: The fixed heading offsets [rad].
        beyond: Factor on the reach the median step must exceed.
        spacing: Smallest distance between the added shifts [m].
        most: Most shifts added.

    Returns:
        ``(added shifts, added offsets)``, or ``None`` where the fixed search reaches the steps.
    """
    reach = max(max((dx for dx, _ in shifts), default=0.0), 0.0)
    turn = max((abs(o) for o in offsets), default=0.0)
    if reach <= 0 or not steps:
        return None
    median = float(np.median(steps))
    if not median > beyond * reach:
        return None
    far = max(float(np.percentile(steps, 90)), median)
    count = min(max(math.floor((far - reach) / spacing + 0.5), 1), most)
    gap = (far - reach) / count
    added = tuple((reach + gap * (k + 1), 0.0) for k in range(count))
    wide = turn * median / reach
    return added, ((-wide, wide) if wide > turn else ())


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
    sparse_normals: bool = False,
    gate_per_metre: bool = False,
    far_search: bool = False,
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
        sparse_normals: Fit the normals of sparse returns over the scan's beam-spacing gap
            (:class:`SparseNormalsIcp`; with ``config.normals == "scan_order"``, the default).
        gate_per_metre: Read ``config.guess_gate`` as the gate of an odometry increment of up to
            1 m, and widen it in proportion beyond (``guess_gate * max(1, d / 1 m)``, ``d`` the
            increment's translation): odometry errs in proportion to the motion, so a log with
            scans farther apart (or a robot that drives faster) needs a wider gate. Both parts of
            the gate, the rotation's too, scale with the translation alone: a turn on the spot
            keeps the base gate (0.2 rad in the odometry command, 18 % of the largest turn
            between two Intel scans, 1.11 rad), which admits a heading error of that much and
            no more, however far it turned.
        far_search: Where the guess is the constant-velocity prediction and the heading search
            runs, widen its starts to the steps the run has measured (:func:`far_starts`: forward
            shifts out to the 90th percentile of the registered translations, heading offsets
            scaled by the median one over the fixed shifts' reach, at most the motion bound's
            turn), once the median of at least 5 registered steps exceeds 1.25 times the fixed
            shifts' reach: scans far apart (a lower scan rate) whose prediction went wrong
            (a turn on the spot, a corridor registered short). A run whose steps stay within the
            fixed reach registers exactly as without it.

    Returns:
        The :class:`IcpRun`.
    """
    if sparse_normals and config is not None and config.normals != "scan_order":
        raise ValueError("sparse_normals needs scan-order normals (IcpConfig.normals='scan_order')")
    icp = SparseNormalsIcp(config) if sparse_normals else Icp(config)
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
    base = icp.config
    steps: list[float] = []
    for i in indices:
        guess = None if odometry is None or i == 0 else relative(odometry[i - 1], odometry[i])
        dt = float(log.timestamps[i] - log.timestamps[i - 1]) if i > 0 else 0.0
        cfg = base
        if gate_per_metre and guess is not None:
            scale = max(1.0, math.hypot(float(guess[0]), float(guess[1])))
            if scale > 1.0:
                cfg = replace(cfg, guess_gate=(base.guess_gate[0] * scale, base.guess_gate[1] * scale))
        if far_search and guess is None and base.heading_search and len(steps) >= 5:
            far = far_starts(steps, base.translation_search, base.heading_search)
            if far is not None:
                shifts, offsets = far
                cap = limits.bound(dt, fov)[1] if limits is not None else math.pi
                # The widened turns at most the motion bound's (half the field of view).
                offsets = tuple(math.copysign(min(abs(o), cap), o) for o in offsets)
                cfg = replace(
                    cfg,
                    translation_search=base.translation_search + shifts,
                    heading_search=base.heading_search + offsets,
                )
        icp.config = cfg
        points = log.points(i)
        t0 = time.process_time()
        # Where the odometry measured the motion, the guess gate bounds the registration around it;
        # the vehicle's limits bound the scans whose guess is only the constant-velocity prediction.
        bound = None
        if limits is not None and i > 0 and guess is None:
            bound = limits.bound(log.timestamps[i] - log.timestamps[i - 1], fov)
        results.append(icp.register_frame(points, guess, motion_bound=bound))
        spent += time.process_time() - t0
        if i > 0 and results[-1].ok:
            steps.append(math.hypot(*icp.last_increment[:2]))
        poses[i] = compose(start, icp.pose)
    return IcpRun(poses, results, spent / max(len(log) - 1, 1))
