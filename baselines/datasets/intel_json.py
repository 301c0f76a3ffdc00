"""Reader of the Intel Research Lab JSON logs (``intel_gfs.json``, ``intel_corrected_log.json``).

Each file is ``{"map": {"<raw timestamp>": {"range": [180 floats], "x": m, "y": m, "theta": rad}}}``
with the same keys: in ``intel_gfs.json`` the pose is the robot's raw odometry, in
``intel_corrected_log.json`` GMapping's corrected pose. Reading either file picks up its sibling
from the same folder when it is there, so the log has both odometry and a reference.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from baselines.datasets.log import (
    LaserLog,
    LogFormatError,
    beam_angles,
    check_field_of_view,
    check_log_file,
    no_return_threshold,
)

#: File of the raw-odometry poses.
ODOMETRY_FILE = "intel_gfs.json"
#: File of the corrected (GMapping) poses.
REFERENCE_FILE = "intel_corrected_log.json"


def _load(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
        scans = data["map"]
        if not isinstance(scans, dict) or not scans:
            raise TypeError("'map' is not a non-empty object")
        return scans
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError) as exc:
        raise LogFormatError(f"{path}: not an Intel JSON log ({type(exc).__name__}: {exc})") from None


def _poses(path: Path, scans: dict[str, Any], keys: list[str]) -> np.ndarray:
    try:
        return np.array([[scans[k]["x"], scans[k]["y"], scans[k]["theta"]] for k in keys], dtype=np.float64)
    except (KeyError, TypeError) as exc:
        raise LogFormatError(
            f"{path}: scan without a pose or keys that differ from its sibling ({exc})"
        ) from None


def read_intel_json(path: str | Path, field_of_view: float = math.pi) -> LaserLog:
    """Read an Intel JSON log, with the odometry and the corrected poses of both files if present.

    Args:
        path: ``intel_gfs.json`` or ``intel_corrected_log.json`` (or a file of the same layout:
            a name with "corrected" in it holds reference poses, any other raw odometry).
        field_of_view: Angle the beams span [rad] (the first beam at ``-field_of_view / 2``).

    Returns:
        The :class:`LaserLog`, timestamps the keys [s].

    Raises:
        FileNotFoundError: If ``path`` does not exist.
        IsADirectoryError: If ``path`` is a folder.
        ValueError: If ``field_of_view`` is not a finite angle in ``(0, 2 pi]``.
        LogFormatError: If the file is not such a log.
    """
    path = check_log_file(path)
    field_of_view = check_field_of_view(field_of_view)
    scans = _load(path)
    try:
        keys = sorted(scans, key=float)
        ranges = np.array([scans[k]["range"] for k in keys], dtype=np.float64)
    except (ValueError, KeyError, TypeError) as exc:
        raise LogFormatError(f"{path}: keys must be timestamps and scans must hold 'range' ({exc})") from None
    if ranges.ndim != 2:
        raise LogFormatError(f"{path}: scans with different beam counts")
    is_reference = "corrected" in path.name
    sibling = path.with_name(ODOMETRY_FILE if is_reference else REFERENCE_FILE)
    own = _poses(path, scans, keys)
    other = _poses(sibling, _load(sibling), keys) if sibling.is_file() and sibling != path else None
    odometry, reference = (other, own) if is_reference else (own, other)
    return LaserLog(
        name=path.name,
        timestamps=np.array([float(k) for k in keys]),
        ranges=ranges,
        angles=beam_angles(ranges.shape[1], field_of_view),
        max_range=no_return_threshold(ranges),
        odometry=odometry,
        reference=reference,
        pose_role="reference" if is_reference else "odometry",
        pose_role_source=f"file name {path.name!r}",
    )
