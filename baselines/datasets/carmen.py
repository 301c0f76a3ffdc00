"""Reader of CARMEN text logs (``FLASER`` messages), plain or gzip-compressed.

A ``FLASER`` line reads ``FLASER n r_1 ... r_n x y theta odom_x odom_y odom_theta ipc_timestamp
ipc_hostname logger_timestamp``. In the corrected public logs (Intel ``intel.gfs.log``, ACES,
FR079) both poses are GMapping's corrected laser pose: it becomes :attr:`LaserLog.reference`, and
the log has no raw odometry (their ``ODOM`` lines have timestamps that run backwards or are
garbled, so they are not used). ``PARAM``, ``SYNC``, ``NEFF``, ``ODOM`` and ``#`` lines are skipped.

``intel.gfs.log`` has its timestamps re-based: the raw time is the logged time plus
976052857.337 s (:data:`TIME_OFFSETS`), which makes them match the Intel JSON logs' keys. It also
has four adjacent pairs of scans out of time order; the reader sorts the scans by time.
"""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np

from baselines.datasets.log import LaserLog, LogFormatError, beam_angles, no_return_threshold

#: Time added to a log's timestamps, by file name, to restore the raw times [s].
TIME_OFFSETS = {"intel.gfs.log": 976052857.337}


def read_carmen(
    path: str | Path, field_of_view: float = math.pi, time_offset: float | None = None
) -> LaserLog:
    """Read the ``FLASER`` scans of a CARMEN log.

    Args:
        path: The log, ``.gz`` or plain text.
        field_of_view: Angle the beams span [rad] (the first beam at ``-field_of_view / 2``).
        time_offset: Added to every timestamp [s]; default from :data:`TIME_OFFSETS` by file name.

    Returns:
        The :class:`LaserLog`, its reference the ``FLASER`` laser poses and no odometry.

    Raises:
        FileNotFoundError: If ``path`` does not exist.
        LogFormatError: If a ``FLASER`` line is malformed or the log has none.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such log: {path}")
    opener = gzip.open if path.suffix == ".gz" else open
    offset = TIME_OFFSETS.get(path.name, 0.0) if time_offset is None else time_offset
    ranges: list[list[float]] = []
    poses: list[list[float]] = []
    times: list[float] = []
    try:
        with opener(path, "rt", encoding="ascii", errors="strict") as stream:
            for number, line in enumerate(stream, start=1):
                if not line.startswith("FLASER"):
                    continue
                fields = line.split()
                try:
                    n = int(fields[1])
                    if len(fields) < n + 11:
                        raise ValueError(f"{len(fields)} fields for {n} beams")
                    ranges.append([float(v) for v in fields[2 : 2 + n]])
                    poses.append([float(v) for v in fields[2 + n : 5 + n]])
                    times.append(float(fields[8 + n]))
                except (ValueError, IndexError) as exc:
                    raise LogFormatError(f"{path}:{number}: malformed FLASER line ({exc})") from None
    except (UnicodeDecodeError, gzip.BadGzipFile, EOFError) as exc:
        raise LogFormatError(f"{path}: not a CARMEN text log ({exc})") from None
    if not ranges:
        raise LogFormatError(f"{path}: no FLASER lines")
    if len({len(r) for r in ranges}) != 1:
        raise LogFormatError(f"{path}: scans with different beam counts")
    order = np.argsort(np.asarray(times), kind="stable")
    r = np.asarray(ranges, dtype=np.float64)[order]
    return LaserLog(
        name=path.name,
        timestamps=np.asarray(times, dtype=np.float64)[order] + offset,
        ranges=r,
        angles=beam_angles(r.shape[1], field_of_view),
        max_range=no_return_threshold(r),
        odometry=None,
        reference=np.asarray(poses, dtype=np.float64)[order],
    )
