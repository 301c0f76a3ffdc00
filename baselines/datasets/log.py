"""One type for a 2-D laser log, whatever file it was read from.

A :class:`LaserLog` holds the scans of a run (timestamps, ranges, beam angles), the no-return
threshold, and, where the log has them, the robot's raw odometry and a reference trajectory
(for the public logs, GMapping's corrected poses). The readers in :mod:`baselines.datasets`
return it, so the same odometry pipeline runs on every log.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Fewest scans a reference must cover to be scored (a trajectory error needs two poses).
MIN_COVERED_SCANS = 2
#: Readings at or beyond this mean "no return" in the public logs (81.83 / 81.91 m) [m].
NO_RETURN_RANGE = 80.0


class LogFormatError(ValueError):
    """A log file could not be parsed: the message names the file and what was wrong."""


@dataclass(frozen=True)
class LaserLog:
    """Scans of one run, with its odometry and reference poses where the log has them.

    Attributes:
        name: Short name of the log (the file name).
        timestamps: Scan times, increasing, shape ``(n,)`` [s].
        ranges: Ranges, shape ``(n, beams)`` [m]; readings ``>= max_range`` or ``<= 0`` are no return.
        angles: Beam angles in the sensor frame, shape ``(beams,)`` [rad] (0 ahead, positive to
            the left).
        max_range: No-return threshold [m].
        odometry: Raw wheel odometry at each scan, ``(x, y, theta)``, shape ``(n, 3)`` [m, m, rad],
            or ``None``.
        reference: Reference poses of the laser at each scan, ``(x, y, theta)``, shape ``(n, 3)``
            [m, m, rad], or ``None``; a row of NaN where the reference has no pose near that
            scan (a reference file that covers only part of the run, :meth:`with_reference`).
        skipped: Lines of the file that were read but not used, counted by what they were
            (``"ODOM"``, ``"PARAM"``, ``"comment"``, ``"malformed FLASER"``, ...): nothing of the
            file is dropped without a count here.
        pose_role: What the file's own poses were read as: ``"reference"``, ``"odometry"`` or
            ``"none"`` (not used, or none in the file); ``None`` where the reader does not say.
        pose_role_source: How :attr:`pose_role` was decided (``"given"``, ``"content: ..."``,
            ``"file name ..."``); empty where the reader does not say.
        invalid_counts: Per scan, the readings the file gave as NaN, infinite or negative
            (some drivers' way of writing "no return"), stored in :attr:`ranges` as 0, a no
            return: counted here, not dropped silently; shape ``(n,)``, ``None`` for none
            (:attr:`invalid_ranges` is their sum).
    """

    name: str
    timestamps: FloatArray
    ranges: FloatArray
    angles: FloatArray
    max_range: float
    odometry: FloatArray | None = None
    reference: FloatArray | None = None
    skipped: Mapping[str, int] = field(default_factory=dict)
    pose_role: str | None = None
    pose_role_source: str = ""
    invalid_counts: NDArray[np.int64] | None = None

    def __post_init__(self) -> None:
        n = len(self.timestamps)
        if self.invalid_counts is not None and self.invalid_counts.shape != (n,):
            raise LogFormatError(f"{self.name}: {self.invalid_counts.shape} invalid counts for {n} scans")
        if self.timestamps.shape != (n,) or self.ranges.ndim != 2 or len(self.ranges) != n:
            raise LogFormatError(
                f"{self.name}: timestamps {self.timestamps.shape} and ranges {self.ranges.shape} disagree"
            )
        if self.angles.shape != (self.ranges.shape[1],):
            raise LogFormatError(f"{self.name}: {self.angles.shape} angles for {self.ranges.shape[1]} beams")
        for what, poses in (("odometry", self.odometry), ("reference", self.reference)):
            if poses is not None and poses.shape != (n, 3):
                raise LogFormatError(f"{self.name}: {what} has shape {poses.shape}, expected ({n}, 3)")
        if n > 1 and np.any(np.diff(self.timestamps) < 0):
            raise LogFormatError(f"{self.name}: timestamps are not increasing")

    def __len__(self) -> int:
        return len(self.timestamps)

    @property
    def invalid_ranges(self) -> int:
        """Readings of these scans the file gave as NaN, infinite or negative (read as 0)."""
        return 0 if self.invalid_counts is None else int(self.invalid_counts.sum())

    @property
    def beams(self) -> int:
        """Beams per scan."""
        return int(self.ranges.shape[1])

    def points(self, index: int, min_range: float = 0.0) -> FloatArray:
        """The valid returns of scan ``index`` as points of the sensor plane, shape ``(k, 2)`` [m].

        Args:
            index: Scan number.
            min_range: Returns closer than this are dropped too [m].
        """
        r = self.ranges[index]
        ok = (r > max(min_range, 0.0)) & (r < self.max_range) & np.isfinite(r)
        return np.column_stack([r[ok] * np.cos(self.angles[ok]), r[ok] * np.sin(self.angles[ok])])

    def head(self, count: int) -> LaserLog:
        """The first ``count`` scans as a log of their own."""
        k = max(0, int(count))
        return replace(
            self,
            timestamps=self.timestamps[:k],
            ranges=self.ranges[:k],
            odometry=None if self.odometry is None else self.odometry[:k],
            reference=None if self.reference is None else self.reference[:k],
            invalid_counts=None if self.invalid_counts is None else self.invalid_counts[:k],
        )

    def with_reference(
        self, times: ArrayLike, poses: ArrayLike, max_gap: float = 0.5, name: str = "reference"
    ) -> LaserLog:
        """This log with its reference taken from a separate pose stream (a TUM file, a corrected log).

        Each scan gets the pose interpolated at its time (linear in ``x``, ``y`` and the
        unwrapped heading) between the two nearest stream poses, where both are within
        ``max_gap`` of it; other scans get a row of NaN (left out of the scores).

        Args:
            times: Times of the stream's poses, shape ``(m,)`` [s] (any order).
            poses: ``(x, y, theta)`` of the laser, shape ``(m, 3)`` [m, m, rad].
            max_gap: Largest time from a scan to the stream poses it is interpolated between [s].
            name: What the stream is, for the error message.

        Raises:
            LogFormatError: If the shapes disagree or the reference covers fewer than
                :data:`MIN_COVERED_SCANS` scans (nothing to score).
        """
        ref = interpolate_poses(times, poses, self.timestamps, max_gap, f"{self.name}: {name}")
        covered = int(np.count_nonzero(np.isfinite(ref[:, 0])))
        if covered == 0:
            raise LogFormatError(
                f"{self.name}: {name} has no pose within {max_gap} s of any scan "
                f"(scans {self.timestamps[0]:.3f}-{self.timestamps[-1]:.3f} s)"
            )
        if covered < MIN_COVERED_SCANS:
            raise LogFormatError(
                f"{self.name}: {name} covers {covered} scan (within {max_gap} s); scoring needs at "
                f"least {MIN_COVERED_SCANS}"
            )
        return replace(self, reference=ref)

    def covered_scans(self) -> int:
        """Scans with a reference pose (rows of :attr:`reference` that are not NaN); 0 without one."""
        return (
            0
            if self.reference is None
            else int(np.count_nonzero(np.all(np.isfinite(self.reference), axis=1)))
        )


def check_log_file(path: str | Path, what: str = "log") -> Path:
    """``path`` as a :class:`~pathlib.Path`, if it is a file a reader can open.

    Args:
        path: The file.
        what: What the file is, for the message (``"log"``, ``"reference file"``).

    Raises:
        IsADirectoryError: If ``path`` is a folder.
        FileNotFoundError: If nothing is there, or something that is not a file (a device, a pipe).
    """
    out = Path(path)
    if out.is_dir():
        raise IsADirectoryError(f"{out}: is a folder, not a {what}")
    if not out.is_file():
        raise FileNotFoundError(f"no such {what}: {out}" if not out.exists() else f"{out}: not a {what} file")
    return out


def check_field_of_view(field_of_view: float, what: str = "field_of_view") -> float:
    """A reader's ``field_of_view`` argument, if it is an angle a planar laser can span: ``(0, 2 pi]`` [rad].

    Args:
        field_of_view: The angle [rad].
        what: The argument's name, for the message.

    Raises:
        ValueError: Naming the argument, if it is not a finite angle in ``(0, 2 pi]`` (a
            negative one would reverse the beams, NaN make every angle NaN).
    """
    fov = float(field_of_view)
    if not (math.isfinite(fov) and 0.0 < fov <= 2.0 * math.pi):
        raise ValueError(f"{what} must be a finite angle in (0, 2 pi] rad, got {field_of_view!r}")
    return fov


def beam_angles(beams: int, field_of_view: float = math.pi, first: float = -math.pi / 2) -> FloatArray:
    """Angles of ``beams`` evenly spaced beams, ``first + i * field_of_view / beams`` [rad].

    The public logs' 180 beams are 1 deg apart from -90 deg, their 360 beams 0.5 deg apart.
    """
    return np.asarray(first + np.arange(beams) * (field_of_view / beams), dtype=np.float64)


def no_return_threshold(ranges: FloatArray) -> float:
    """The range at or beyond which a reading is "no return" [m].

    80 m where the log has such readings (81.83 / 81.91 m); otherwise its largest reading if that
    value repeats (a capped sensor, as ACES's 50 m); otherwise infinity.
    """
    finite = ranges[np.isfinite(ranges)]
    if finite.size == 0:
        return math.inf
    if np.any(finite >= NO_RETURN_RANGE):
        return NO_RETURN_RANGE
    top = float(finite.max())
    return top if np.count_nonzero(finite == top) > max(2, finite.size // 10000) else math.inf


def interpolate_poses(
    times: ArrayLike, poses: ArrayLike, at: ArrayLike, max_gap: float = math.inf, what: str = "poses"
) -> FloatArray:
    """Planar poses interpolated at the times ``at``: linear in ``x``, ``y`` and the unwrapped heading.

    Args:
        times: Times of the poses, shape ``(m,)`` [s] (sorted here, stably).
        poses: ``(x, y, theta)``, shape ``(m, 3)`` [m, m, rad].
        at: Query times, shape ``(n,)`` [s].
        max_gap: A query farther than this from either of the two poses it lies between (or
            from the nearest end, outside the span) gets NaN [s]; ``inf``: the ends are held.
        what: Name of the poses for the error message.

    Returns:
        ``(n, 3)`` poses, the heading wrapped to ``[-pi, pi)``.

    Raises:
        LogFormatError: If the shapes disagree or there are no poses.
    """
    t = np.asarray(times, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64)
    q = np.asarray(at, dtype=np.float64)
    if t.ndim != 1 or p.shape != (len(t), 3) or len(t) == 0:
        raise LogFormatError(f"{what}: need (m,) times and (m, 3) poses, m > 0; got {t.shape} and {p.shape}")
    order = np.argsort(t, kind="stable")
    t, p = t[order], p[order]
    heading = np.unwrap(p[:, 2])
    out = np.column_stack([np.interp(q, t, p[:, 0]), np.interp(q, t, p[:, 1]), np.interp(q, t, heading)])
    out[:, 2] = (out[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
    if math.isfinite(max_gap):
        right = np.clip(np.searchsorted(t, q, side="left"), 0, len(t) - 1)
        left = np.clip(right - 1, 0, len(t) - 1)
        exact = t[right] == q
        # Inside the span: the farther of the two poses around the query; outside: the nearest end.
        gap = np.where(
            q < t[0], t[0] - q, np.where(q > t[-1], q - t[-1], np.maximum(q - t[left], t[right] - q))
        )
        far = (gap > max_gap) & ~exact
        out[far] = np.nan
    return out
