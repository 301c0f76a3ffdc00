"""Readers of real 2-D laser logs behind one interface, :func:`read_log` -> :class:`LaserLog`.

- CARMEN text logs with ``FLASER`` lines, plain or gzip (:func:`read_carmen`): Intel
  ``intel.gfs.log``, ACES, Freiburg 079;
- the Intel JSON logs (:func:`read_intel_json`), which carry raw odometry and GMapping poses;
- TUM trajectory files (:func:`write_tum`), the format ``evo`` scores.

The logs themselves live outside the project (``../shared/datasets/``, see its README).
"""

from __future__ import annotations

from pathlib import Path

from baselines.datasets.carmen import read_carmen
from baselines.datasets.intel_json import read_intel_json
from baselines.datasets.log import LaserLog, LogFormatError, beam_angles
from baselines.datasets.tum import planar_to_tum, read_tum_planar, write_tum

__all__ = [
    "LaserLog",
    "LogFormatError",
    "beam_angles",
    "planar_to_tum",
    "read_carmen",
    "read_intel_json",
    "read_log",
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
