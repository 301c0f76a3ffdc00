"""Readers of real 2-D laser logs behind one interface, :func:`read_log` -> :class:`LaserLog`.

- CARMEN text logs, plain or gzip, with ``ROBOTLASER1/2``, ``RAWLASER1-4``, ``FLASER``/``RLASER``
  or ``LASER`` lines (:func:`read_carmen`): Intel ``intel.gfs.log``, ACES, Freiburg 079 and the
  other public logs of the field;
- the Intel JSON logs (:func:`read_intel_json`), which carry raw odometry and GMapping poses;
- TUM trajectory files (:func:`write_tum`), the format ``evo`` scores;
- reference poses in a separate file (:func:`read_reference`: TUM, ``t x y theta`` lines, or a
  CARMEN log whose laser poses are the reference), attached by time (``read_log(path,
  reference=...)``).

The logs themselves live outside the project (``../shared/datasets/``, see its README).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from numpy.typing import NDArray

from baselines.datasets.carmen import LASER_LAYOUTS, read_carmen
from baselines.datasets.intel_json import read_intel_json
from baselines.datasets.log import (
    MIN_COVERED_SCANS,
    LaserLog,
    LogFormatError,
    beam_angles,
    check_log_file,
    interpolate_poses,
)
from baselines.datasets.tum import planar_to_tum, read_tum_planar, write_tum

__all__ = [
    "LOG_ERROR_STATUS",
    "LaserLog",
    "LogFormatError",
    "add_log_arguments",
    "beam_angles",
    "interpolate_poses",
    "log_options",
    "planar_to_tum",
    "read_carmen",
    "read_intel_json",
    "read_log",
    "read_log_or_report",
    "read_reference",
    "read_tum_planar",
    "write_tum",
]


def read_log(
    path: str | Path, reference: str | Path | None = None, max_gap: float = 0.5, **options: Any
) -> LaserLog:
    """Read a laser log of any supported format, chosen by its content.

    Args:
        path: A ``.json`` Intel log or a CARMEN log (``.log``, ``.clf``, ``.gz``, ...).
        reference: A file of reference poses to attach by time (:func:`read_reference`),
            replacing the log's own; ``None``: the log's own, if any.
        max_gap: Largest time between a scan and the reference poses interpolated for it [s]
            (:meth:`LaserLog.with_reference`).
        **options: Passed to :func:`read_carmen` (``laser``, ``poses``, ``strict``,
            ``field_of_view``, ``time_offset``) or :func:`read_intel_json` (``field_of_view``).

    Returns:
        The :class:`LaserLog`.

    Raises:
        FileNotFoundError: If ``path`` (or ``reference``) does not exist.
        IsADirectoryError: If it is a folder.
        LogFormatError: If it is in none of the formats.
    """
    path = check_log_file(path)
    with path.open("rb") as stream:
        start = stream.read(64).lstrip()
    if start.startswith(b"{"):
        unknown = set(options) - {"field_of_view"}
        if unknown:
            raise LogFormatError(
                f"{path}: a JSON log; the options {sorted(unknown)} apply to CARMEN logs only"
            )
        log = read_intel_json(path, **options)
    else:
        log = read_carmen(path, **options)
    if reference is not None:
        times, poses = read_reference(reference)
        log = log.with_reference(times, poses, max_gap, name=f"reference {reference}")
    return log


def read_reference(path: str | Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Reference poses of the laser from a file: ``(times (m,) [s], poses (m, 3) [m, m, rad])``.

    The format is chosen by content: lines of 8 numbers are a TUM trajectory (``t x y z qx qy
    qz qw``, the heading from the quaternion); of 4 numbers ``t x y theta``; a CARMEN log
    gives its laser poses as the reference (:func:`read_carmen` with ``poses="reference"``).
    Blank lines and ``#`` comments are skipped.

    Raises:
        FileNotFoundError: If ``path`` does not exist.
        IsADirectoryError: If it is a folder.
        LogFormatError: Naming the file and line, for a line of another length or not numbers.
    """
    path = check_log_file(path, "reference file")
    with path.open("rb") as stream:
        head = stream.read(2)
    if head != b"\x1f\x8b":
        rows: list[list[float]] = []
        width = 0
        with path.open("rb") as stream:
            for number, raw in enumerate(stream, start=1):
                text = raw.decode("ascii", errors="replace").strip()
                if not text or text.startswith("#"):
                    continue
                fields = text.replace(",", " ").split()
                try:
                    values = [float(v) for v in fields]
                except ValueError:
                    if not rows:
                        break  # not a table of numbers: a CARMEN log
                    raise LogFormatError(f"{path}:{number}: not a line of numbers ({text[:60]!r})") from None
                width = width or len(values)
                if len(values) != width or width not in (4, 8):
                    raise LogFormatError(
                        f"{path}:{number}: {len(values)} numbers; a reference file has lines of "
                        f"4 (t x y theta) or 8 (TUM: t x y z qx qy qz qw)"
                        + (f", this one {width} from its first line" if width != len(values) else "")
                    )
                rows.append(values)
        if rows:
            table = np.asarray(rows, dtype=np.float64)
            if width == 4:
                return table[:, 0], table[:, 1:4]
            qx, qy, qz, qw = table[:, 4:8].T
            theta = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy**2 + qz**2))
            return table[:, 0], np.column_stack([table[:, 1], table[:, 2], theta])
    log = read_carmen(path, poses="reference")
    if log.reference is None:
        raise LogFormatError(f"{path}: its laser lines carry no poses to use as the reference")
    return log.timestamps, log.reference


#: The exit status of the log commands (``python -m baselines.odometry``, ``python -m
#: baselines.slam``) when the log cannot be read, as for their other bad input.
LOG_ERROR_STATUS = 2


def read_log_or_report(
    path: str | Path,
    max_scans: int | None = None,
    stream: TextIO | None = None,
    reference: str | Path | None = None,
    **options: Any,
) -> LaserLog | None:
    """Read a log for a command line: the log, or ``None`` after one error line.

    The commands built on the logs return :data:`LOG_ERROR_STATUS` when this gives ``None``.

    Args:
        path: The log (:func:`read_log`).
        max_scans: Keep only the first ``max_scans`` scans (:meth:`LaserLog.head`); ``None``
            for all of them.
        stream: Where the error line goes; ``None`` for ``sys.stderr``.
        reference: A reference file (:func:`read_log`).
        **options: The reader's options (:func:`read_log`).

    Returns:
        The log, or ``None`` if it is missing, unreadable or in none of the formats (then
        ``error: cannot read the log: <why>`` has been written to ``stream``), or if its
        reference covers fewer than :data:`~baselines.datasets.log.MIN_COVERED_SCANS` of the
        first ``max_scans`` scans (an error line saying so).
    """
    out = sys.stderr if stream is None else stream
    try:
        log = read_log(path, None, **options)
    except (LogFormatError, OSError) as exc:  # OSError: missing, a folder, unreadable
        print(f"error: cannot read the log: {exc}", file=out)
        return None
    if reference is not None:
        # The reference apart, so that its faults are named as the reference's, not the log's.
        try:
            times, poses = read_reference(reference)
            log = log.with_reference(times, poses, options.get("max_gap", 0.5), name=f"reference {reference}")
        except (LogFormatError, OSError) as exc:
            print(
                f"error: cannot use the reference {reference} (a TUM file, 't x y theta' lines or a "
                f"corrected CARMEN log; its times those of the log's scans): {exc}",
                file=out,
            )
            return None
    if max_scans is not None:
        log = log.head(max_scans)
        covered = log.covered_scans()
        if log.reference is not None and covered < MIN_COVERED_SCANS:
            print(
                f"error: the reference covers {covered} of the first {len(log)} scans of {log.name} "
                f"(--max-scans); scoring needs at least {MIN_COVERED_SCANS}",
                file=sys.stderr if stream is None else stream,
            )
            return None
    return log


def add_log_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the log commands' reader options: ``--reference``, ``--laser``, ``--poses``, ``--skip-malformed``.

    Read them back as :func:`read_log` keywords with :func:`log_options`.
    """
    parser.add_argument(
        "--reference",
        type=Path,
        help="reference poses to score against, replacing the log's own (TUM file, 't x y theta' "
        "lines, or a corrected CARMEN log), matched to the scans by time",
    )
    parser.add_argument(
        "--laser",
        default="auto",
        choices=("auto", *LASER_LAYOUTS),
        metavar="NAME",
        help="CARMEN logs: the laser message to read (ROBOTLASER1, FLASER, RAWLASER1, ...; default: "
        "the front laser's richest message)",
    )
    parser.add_argument(
        "--poses",
        choices=("auto", "reference", "odometry", "none"),
        default="auto",
        help="CARMEN logs: what the laser messages' poses are (default auto: from the content where it "
        "can tell, e.g. NEFF lines or robot poses not tied to the laser poses, else the reference in a "
        "log whose name says corrected or gfs, else the odometry; the report's pose_role says which)",
    )
    parser.add_argument(
        "--skip-malformed",
        action="store_true",
        help="CARMEN logs: skip malformed lines (counted in the report) instead of stopping at the first",
    )


def log_options(args: argparse.Namespace) -> dict[str, Any]:
    """The reader keywords (:func:`read_log`) of the options :func:`add_log_arguments` added.

    Only those that differ from the reader's defaults, so that a JSON log (which takes none of
    them) reads with the defaults. The reference file is ``args.reference``.
    """
    options: dict[str, Any] = {}
    if args.laser != "auto":
        options["laser"] = args.laser
    if args.skip_malformed:
        options["strict"] = False
    if args.poses != "auto":
        options["poses"] = args.poses
    return options
