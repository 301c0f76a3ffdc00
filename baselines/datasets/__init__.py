"""Readers of real 2-D laser logs behind one interface, :func:`read_log` -> :class:`LaserLog`.

- CARMEN text logs with ``FLASER`` lines, plain or gzip (:func:`read_carmen`): Intel
  ``intel.gfs.log``, ACES, Freiburg 079;
- the Intel JSON logs (:func:`read_intel_json`), which carry raw odometry and GMapping poses;
- TUM trajectory files (:func:`write_tum`), the format ``evo`` scores.

The logs themselves live outside the project (``../shared/datasets/``, see its README).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TextIO

from baselines.datasets.carmen import read_carmen
from baselines.datasets.intel_json import read_intel_json
from baselines.datasets.log import LaserLog, LogFormatError, beam_angles
from baselines.datasets.tum import planar_to_tum, read_tum_planar, write_tum

__all__ = [
    "LOG_ERROR_STATUS",
    "LaserLog",
    "LogFormatError",
    "beam_angles",
    "planar_to_tum",
    "read_carmen",
    "read_intel_json",
    "read_log",
    "read_log_or_report",
    "read_tum_planar",
    "write_tum",
]


def read_log(path: str | Path) -> LaserLog:
    """Read a laser log of any supported format, chosen by its content.

    Args:
        path: A ``.json`` Intel log or a CARMEN log (``.log``, ``.clf``, ``.gz``, ...).

    Returns:
        The :class:`LaserLog`.

    Raises:
        FileNotFoundError: If ``path`` is not a file.
        LogFormatError: If it is in none of the formats.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such log: {path}")
    with path.open("rb") as stream:
        start = stream.read(64).lstrip()
    if start.startswith(b"{"):
        return read_intel_json(path)
    return read_carmen(path)


#: The exit status of the log commands (``python -m baselines.odometry``, ``python -m
#: baselines.slam``) when the log cannot be read, as for their other bad input.
LOG_ERROR_STATUS = 2


def read_log_or_report(
    path: str | Path, max_scans: int | None = None, stream: TextIO | None = None
) -> LaserLog | None:
    """Read a log for a command line: the log, or ``None`` after one error line.

    The commands built on the logs return :data:`LOG_ERROR_STATUS` when this gives ``None``.

    Args:
        path: The log (:func:`read_log`).
        max_scans: Keep only the first ``max_scans`` scans (:meth:`LaserLog.head`); ``None``
            for all of them.
        stream: Where the error line goes; ``None`` for ``sys.stderr``.

    Returns:
        The log, or ``None`` if it is missing, unreadable or in none of the formats; then
        ``error: cannot read the log: <why>`` has been written to ``stream``.
    """
    try:
        log = read_log(path)
    except (LogFormatError, OSError) as exc:  # OSError: missing, a folder, unreadable
        print(f"error: cannot read the log: {exc}", file=sys.stderr if stream is None else stream)
        return None
    return log if max_scans is None else log.head(max_scans)
