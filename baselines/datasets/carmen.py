"""Reader of CARMEN text logs (``.log``, ``.clf``; plain or gzip): every laser message the field's logs use.

One message a line, ``NAME fields... ipc_timestamp ipc_hostname logger_timestamp`` (older logs
stop after the timestamp, or after the host). The laser messages, as the CARMEN logger's header
defines them:

- ``ROBOTLASER1`` / ``ROBOTLASER2``: ``laser_type start_angle field_of_view angular_resolution
  maximum_range accuracy remission_mode num_readings [ranges] num_remissions [remissions]
  laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv forward_safety_dist
  side_safety_dist turn_axis`` (angles in radians);
- ``RAWLASER1`` ... ``RAWLASER4``: the same configuration, ranges and remissions, no pose;
- the old ``FLASER`` / ``RLASER`` (front / rear): ``num_readings [ranges] x y theta odom_x odom_y
  odom_theta``, and the old pose-less ``LASER`` / ``LASER3`` / ``LASER4``: ``num_readings
  [ranges]``. These carry no beam geometry: the first beam is at -90 deg and the spacing is
  CARMEN's guess from the beam count (180 or 181 beams: 1 deg; 360 or 361: 0.5 deg; 400 or 401:
  0.25 deg, centred; any other count ``n``: 180 deg / (n - 1)), unless the log's ``PARAM
  laser_front_laser_resolution`` (the spacing) or ``laser_front_laser_fov`` (the first beam at
  minus half of it; degrees, ``rear`` for ``RLASER``) say otherwise, or ``field_of_view`` is
  given (then ``n`` beams span it from ``-fov / 2``, the spacing ``fov / n``).

Other lines: ``ODOM x y theta tv rv accel`` (wheel odometry of the robot), ``TRUEPOS true_x true_y
true_theta odom_x odom_y odom_theta`` (a simulator's true pose), ``PARAM name value`` (the laser's
mounting ``robot_frontlaser_offset`` / ``_side_offset`` / ``_angular_offset`` is read),
``SYNC``, ``NEFF``, ``#`` comments and any other message are counted in
:attr:`LaserLog.skipped`, never dropped silently.

Readings: a range at or beyond the maximum range, or 0, is "no return" (:class:`LaserLog`); a
range written as ``nan``, ``inf`` or a negative number (some drivers' way of saying the same:
no echo, out of range, too close) is read as 0, a no return, and counted in
:attr:`LaserLog.invalid_ranges`. Everything else must be a finite number: a pose, timestamp,
start angle, field of view, resolution or maximum range that is NaN or infinite makes the line
malformed (``file:line: malformed NAME line (...)``), and so does a ``PARAM`` of the beam
geometry or the laser's mounting that the read uses (``file:line: PARAM ...``).

Which poses mean what (``poses``): in a raw log the laser message's pose is the odometry of the
laser; in a corrected log (GMapping's ``*.gfs.log``, ``*-corrected.log``) it is the corrected pose,
the reference, and the robot pose is the raw odometry only where it is not rigidly tied to the
laser pose (in the Intel, ACES and FR079 corrected logs both are GMapping's, so they have no
odometry). ``poses="auto"`` decides from the content where it can (:func:`pose_role`): a robot
pose not rigidly tied to the laser pose, or GMapping's ``NEFF`` lines, make a corrected log;
``TRUEPOS`` lines a raw one (the simulator's poses are the reference). Only where the content
cannot tell does the file name decide (:data:`CORRECTED_NAME`), and the log says so
(:attr:`LaserLog.pose_role_source`). Pose-less lasers (``RAWLASER``, ``LASER``) take the
odometry from the ``ODOM`` lines, interpolated at the scan times, and a reference from
``TRUEPOS`` lines where there are any. A reference in a separate file:
:func:`baselines.datasets.read_reference`.

``intel.gfs.log`` has its timestamps re-based: the raw time is the logged time plus
976052857.337 s (:data:`TIME_OFFSETS`, recognised by its first laser line, whatever the file's
name), which makes them match the Intel JSON logs' keys. It also
has four adjacent pairs of scans out of time order; the reader sorts the scans by time.
"""

from __future__ import annotations

import gzip
import hashlib
import math
import re
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from baselines.datasets.log import (
    LaserLog,
    LogFormatError,
    beam_angles,
    check_field_of_view,
    check_log_file,
    interpolate_poses,
    no_return_threshold,
)

#: Time added to a log's timestamps to restore the raw times [s], by the SHA-1 of the log's first
#: line of the laser read (stripped of the line end): the content, so a renamed copy keeps it.
TIME_OFFSETS = {
    "ca0866f5c709f438a62861924bab4a681969b47a": 976052857.337,  # intel.gfs.log, its first FLASER line
}
#: The laser messages by layout: ``robot`` (configuration and two poses), ``raw`` (configuration,
#: no pose), ``old_pose`` (count, ranges, two poses), ``old_raw`` (count and ranges).
LASER_LAYOUTS: dict[str, str] = {
    "ROBOTLASER1": "robot",
    "ROBOTLASER2": "robot",
    "RAWLASER1": "raw",
    "RAWLASER2": "raw",
    "RAWLASER3": "raw",
    "RAWLASER4": "raw",
    "FLASER": "old_pose",
    "RLASER": "old_pose",
    "LASER": "old_raw",
    "LASER3": "old_raw",
    "LASER4": "old_raw",
}
#: With ``laser="auto"``, the first of these the log has is read (the front laser, the richest
#: message first: a log often holds the same scans as ``ROBOTLASER1`` and ``FLASER``).
LASER_PRIORITY = ("ROBOTLASER1", "FLASER", "RAWLASER1", "LASER", "ROBOTLASER2", "RLASER", "RAWLASER2")
#: The laser whose mounting ``PARAM robot_<which>laser_offset`` describes, by message.
_MOUNT = {"FLASER": "front", "ROBOTLASER1": "front", "RAWLASER1": "front", "LASER": "front", "RLASER": "rear"}
#: File names of corrected logs (their laser poses are a SLAM estimate: the reference), where the
#: content cannot tell (:func:`pose_role`); ``uncorrected`` and ``incorrect`` do not match.
CORRECTED_NAME = re.compile(r"(?<!un)(?<!in)correct|\.gfs\b|gfs\.", re.IGNORECASE)
#: Largest spread of ``robot_pose^-1 laser_pose`` over a log for the two to count as rigidly
#: tied (the same trajectory, one with the mounting offset) [m, rad].
RIGID_TOLERANCE = 1e-3

#: Largest difference of the first beam angle, field of view or spacing between a log's laser
#: lines for them to count as one geometry [rad] (the logs write 6-9 decimals).
GEOMETRY_TOLERANCE = 1e-6

#: The numbers of a ``ROBOTLASER`` / ``RAWLASER`` configuration that must be finite, as the logger's
#: header names them [rad, rad, rad, m].
GEOMETRY_FIELDS = ("start_angle", "field_of_view", "angular_resolution", "maximum_range")

PoseRole = Literal["auto", "reference", "odometry", "none"]


@dataclass
class _Scan:
    line: int
    ranges: list[float]
    start: float | None  # first beam angle [rad], None: guess from the count
    increment: float | None  # beam spacing [rad]
    fov: float | None  # field of view the message gives [rad]
    max_range: float | None  # [m]
    laser_pose: tuple[float, float, float] | None
    robot_pose: tuple[float, float, float] | None
    time: float


def guess_geometry(beams: int) -> tuple[float, float]:
    """CARMEN's guess ``(first angle, spacing)`` [rad] for an old laser message of ``beams`` readings.

    180 or 181 beams are 1 deg apart, 360 or 361 0.5 deg, from -90 deg; 400 or 401 are 0.25 deg
    apart, centred on the axis (100 deg); any other count spans 180 deg from -90 deg with
    ``beams - 1`` gaps.
    """
    if beams in (180, 181):
        return -math.pi / 2, math.radians(1.0)
    if beams in (360, 361):
        return -math.pi / 2, math.radians(0.5)
    if beams in (400, 401):
        inc = math.radians(0.25)
        return -0.5 * inc * (beams - 1), inc
    return -math.pi / 2, math.pi / max(beams - 1, 1)


def _open_lines(path: Path) -> Iterator[tuple[int, bytes]]:
    with path.open("rb") as probe:
        packed = probe.read(2) == b"\x1f\x8b"
    opener = gzip.open if packed else open
    try:
        with opener(path, "rb") as stream:
            yield from enumerate(stream, start=1)
    except (gzip.BadGzipFile, EOFError, OSError) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise LogFormatError(f"{path}: not a readable CARMEN log ({type(exc).__name__}: {exc})") from None


def _numbers(fields: list[str], start: int, count: int, what: str) -> list[float]:
    if len(fields) < start + count:
        raise ValueError(f"{len(fields)} fields, {what} needs {start + count}")
    return [float(v) for v in fields[start : start + count]]


def _finite(values: list[float], what: str) -> list[float]:
    """``values`` if they are all finite numbers; ``ValueError`` naming ``what`` if not."""
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{what} {' '.join(f'{v:g}' for v in values)} is not finite")
    return values


def _count(fields: list[str], index: int, what: str) -> int:
    if len(fields) <= index:
        raise ValueError(f"no {what} (field {index})")
    n = int(fields[index])
    if n < 0:
        raise ValueError(f"negative {what} {n}")
    return n


def _parse_laser(layout: str, fields: list[str], number: int) -> _Scan:
    """One laser line's fields (the name first) as a :class:`_Scan`; ``ValueError`` if malformed."""
    start = increment = max_range = fov = None
    laser_pose = robot_pose = None
    if layout in ("robot", "raw"):
        config = _numbers(fields, 1, 7, "the laser configuration")
        _, start, fov, increment, max_range, _, _ = config
        for what, value in zip(GEOMETRY_FIELDS, (start, fov, increment, max_range), strict=True):
            _finite([value], what)
        if not increment > 0:  # some drivers leave the resolution out: spread the beams over the view
            if not fov > 0:
                raise ValueError(
                    f"angular_resolution {increment:g} and field_of_view {fov:g}: no beam spacing"
                )
            increment = None
        n = _count(fields, 8, "num_readings")
        ranges = _numbers(fields, 9, n, f"{n} readings")
        k = _count(fields, 9 + n, "num_remissions")
        at = 10 + n + k
        _numbers(fields, 10 + n, k, f"{k} remissions")
        if increment is None:
            increment = fov / max(n - 1, 1)
        if layout == "robot":
            poses = _numbers(fields, at, 11, "the poses and velocities")
            laser_pose = (poses[0], poses[1], poses[2])
            robot_pose = (poses[3], poses[4], poses[5])
            _finite(list(laser_pose), "laser pose")
            _finite(list(robot_pose), "robot pose")
            at += 11
    else:
        n = _count(fields, 1, "num_readings")
        ranges = _numbers(fields, 2, n, f"{n} readings")
        at = 2 + n
        if layout == "old_pose":
            poses = _numbers(fields, at, 6, "the laser and odometry poses")
            laser_pose = (poses[0], poses[1], poses[2])
            robot_pose = (poses[3], poses[4], poses[5])
            _finite(list(laser_pose), "laser pose")
            _finite(list(robot_pose), "odometry pose")
            at += 6
    if n == 0:
        raise ValueError("no readings")
    (time,) = _numbers(fields, at, 1, "the timestamp")
    if len(fields) > at + 3:
        raise ValueError(f"{len(fields) - at - 3} fields more than the message has")
    _finite([time], "timestamp")
    return _Scan(number, ranges, start, increment, fov, max_range, laser_pose, robot_pose, time)


def read_carmen(
    path: str | Path,
    field_of_view: float | None = None,
    time_offset: float | None = None,
    laser: str = "auto",
    poses: PoseRole = "auto",
    strict: bool = True,
) -> LaserLog:
    """Read the scans of one laser of a CARMEN log, with its odometry and reference where it has them.

    Args:
        path: The log, plain text or gzip (recognised by content, whatever the suffix).
        field_of_view: Angle the beams of an old laser message span [rad] (the first beam at
            ``-field_of_view / 2``, the spacing ``field_of_view / n``); ``None``: the log's
            ``PARAM`` lines, else CARMEN's guess (:func:`guess_geometry`). Messages that carry
            their geometry (``ROBOTLASER``, ``RAWLASER``) ignore it.
        time_offset: Added to every timestamp [s]; default from :data:`TIME_OFFSETS` by the
            first laser line's content.
        laser: The laser message to read (a key of :data:`LASER_LAYOUTS`), or ``"auto"``: the
            first of :data:`LASER_PRIORITY` the log has. The other lasers' lines are counted in
            :attr:`LaserLog.skipped`.
        poses: What the laser messages' poses are: ``"reference"`` (a corrected log: the laser
            pose is the reference, the robot pose the odometry unless rigidly tied to it),
            ``"odometry"`` (a raw log: the laser pose is the laser's odometry), ``"none"``, or
            ``"auto"``: decided from the content where it can be, else by the file name
            (:func:`pose_role`). The role taken and how it was decided are
            :attr:`LaserLog.pose_role` and :attr:`LaserLog.pose_role_source`.
        strict: Raise on a malformed line (default); ``False``: skip it and count it in
            :attr:`LaserLog.skipped` as ``"malformed <NAME>"`` (a log cut off mid-line).

    Returns:
        The :class:`LaserLog`, sorted by time; ranges written as NaN, infinite or negative read
        as 0 (no return) and counted in :attr:`LaserLog.invalid_ranges`.

    Raises:
        FileNotFoundError: If ``path`` does not exist.
        IsADirectoryError: If ``path`` is a folder.
        ValueError: Naming the argument, for a ``field_of_view`` that is not a finite angle in
            ``(0, 2 pi]``, a ``time_offset`` that is not finite, or an unknown ``laser`` or
            ``poses``.
        LogFormatError: Naming the file and line, if a line is malformed (with ``strict``; a
            pose, time or beam geometry that is not finite is malformed too), not text, or of
            another beam count than the first scan; if a ``PARAM`` the read uses is not finite;
            or if the log has no line of the laser.
    """
    path = check_log_file(path)
    if laser != "auto" and laser not in LASER_LAYOUTS:
        raise ValueError(f"laser must be 'auto' or one of {sorted(LASER_LAYOUTS)}, got {laser!r}")
    if poses not in ("auto", "reference", "odometry", "none"):
        raise ValueError(f"poses must be 'auto', 'reference', 'odometry' or 'none', got {poses!r}")
    if field_of_view is not None:
        field_of_view = check_field_of_view(field_of_view)
    if time_offset is not None and not math.isfinite(time_offset):
        raise ValueError(f"time_offset must be a finite number of seconds, got {time_offset!r}")
    scans: dict[str, list[_Scan]] = {}
    first_line: dict[str, str] = {}  # SHA-1 of each laser's first line (TIME_OFFSETS)
    odom: list[tuple[float, float, float, float]] = []
    truepos: list[tuple[float, float, float, float]] = []
    params: dict[str, tuple[str, int]] = {}  # name: (value, line number), the last line of each
    skipped: Counter[str] = Counter()

    def malformed(name: str, number: int, why: object) -> None:
        if strict:
            raise LogFormatError(f"{path}:{number}: malformed {name} line ({why})")
        skipped[f"malformed {name}"] += 1

    for number, raw in _open_lines(path):
        try:
            text = raw.decode("ascii")
        except UnicodeDecodeError as exc:
            raise LogFormatError(f"{path}:{number}: not a CARMEN text log (not ASCII: {exc})") from None
        fields = text.split()
        if not fields:
            skipped["blank"] += 1
            continue
        name = fields[0]
        if name.startswith("#"):
            skipped["comment"] += 1
            continue
        layout = LASER_LAYOUTS.get(name)
        try:
            if layout is not None:
                scans.setdefault(name, []).append(_parse_laser(layout, fields, number))
                if name not in first_line:
                    first_line[name] = hashlib.sha1(raw.strip()).hexdigest()
                continue
            if name == "ODOM":
                x, y, th, _, _, _, t = _numbers(fields, 1, 7, "ODOM")
                _finite([x, y, th], "pose")
                _finite([t], "timestamp")
                odom.append((t, x, y, th))
            elif name == "TRUEPOS":
                x, y, th, _, _, _, t = _numbers(fields, 1, 7, "TRUEPOS")
                _finite([x, y, th], "true pose")
                _finite([t], "timestamp")
                truepos.append((t, x, y, th))
            elif name == "PARAM" and len(fields) >= 3:
                params[fields[1]] = (fields[2], number)
            skipped[name] += 1  # counted as read but not a scan; ODOM/TRUEPOS un-counted below if used
        except (ValueError, IndexError) as exc:
            malformed(name, number, exc)
    chosen = laser if laser != "auto" else next((m for m in LASER_PRIORITY if m in scans), None)
    if chosen is None:
        chosen = next(iter(scans), None)
    if chosen is None or chosen not in scans:
        what = "no laser lines" if laser == "auto" else f"no {laser} lines"
        raise LogFormatError(f"{path}: {what} ({', '.join(sorted(LASER_LAYOUTS))} are read)")
    for other, lines in scans.items():
        if other != chosen:
            skipped[other] += len(lines)
    rows = scans[chosen]
    beams = len(rows[0].ranges)
    geometry = _geometry(rows[0])
    for s in rows:
        if len(s.ranges) != beams:
            raise LogFormatError(
                f"{path}:{s.line}: {len(s.ranges)} readings, the first {chosen} line (line {rows[0].line}) "
                f"has {beams}: scans with different beam counts"
            )
        if not np.allclose(_geometry(s), geometry, rtol=0.0, atol=GEOMETRY_TOLERANCE, equal_nan=True):
            raise LogFormatError(
                f"{path}:{s.line}: beam geometry (start, field of view, spacing) {_geometry(s)} rad, "
                f"the first {chosen} line (line {rows[0].line}) has {geometry}: scans with different "
                "beam angles (read them as separate logs)"
            )
    angles = _angles(rows, beams, chosen, params, field_of_view, path)
    offset = TIME_OFFSETS.get(first_line[chosen], 0.0) if time_offset is None else time_offset
    order = np.argsort(np.asarray([s.time for s in rows]), kind="stable")
    rows = [rows[i] for i in order]
    times = np.asarray([s.time for s in rows], dtype=np.float64) + offset
    ranges = np.asarray([s.ranges for s in rows], dtype=np.float64)
    # NaN, inf and negative readings: no return, as 0 (counted; compared so that NaN is caught).
    invalid = ~((ranges >= 0.0) & (ranges < math.inf))
    ranges[invalid] = 0.0
    limits = [s.max_range for s in rows if s.max_range is not None and s.max_range > 0]
    max_range = float(max(limits)) if limits else no_return_threshold(ranges)
    mount = _mounting(params, _MOUNT.get(chosen, "front"), path)
    odometry = reference = None
    laser_poses = np.asarray([s.laser_pose for s in rows], dtype=np.float64) if rows[0].laser_pose else None
    robot = None if laser_poses is None else np.asarray([s.robot_pose for s in rows], dtype=np.float64)
    tied = robot is None or laser_poses is None or _rigidly_tied(robot, laser_poses)
    role: str
    if poses != "auto":
        role, source = poses, "given"
    elif laser_poses is None:
        role, source = "none", f"{chosen} lines carry no pose"
    else:
        role, source = pose_role(path.name, tied, skipped["NEFF"] > 0, bool(truepos))
    if laser_poses is not None and robot is not None and role == "reference":
        reference = laser_poses
        if not tied:
            odometry = _compose(robot, mount)
    elif laser_poses is not None and role == "odometry":
        odometry = laser_poses
    elif laser_poses is None and poses != "none" and odom:
        o = np.asarray(odom, dtype=np.float64)
        odometry = _compose(interpolate_poses(o[:, 0] + offset, o[:, 1:], times, what=f"{path}: ODOM"), mount)
        skipped["ODOM"] -= len(odom)
    if reference is None and poses != "none" and truepos:
        tp = np.asarray(truepos, dtype=np.float64)
        reference = _compose(
            interpolate_poses(tp[:, 0] + offset, tp[:, 1:], times, what=f"{path}: TRUEPOS"), mount
        )
        skipped["TRUEPOS"] -= len(truepos)
    return LaserLog(
        name=path.name,
        timestamps=times,
        ranges=ranges,
        angles=angles,
        max_range=max_range,
        odometry=odometry,
        reference=reference,
        skipped={k: v for k, v in sorted(skipped.items()) if v > 0},
        pose_role=role,
        pose_role_source=source,
        invalid_counts=np.count_nonzero(invalid, axis=1).astype(np.int64),
    )


def pose_role(name: str, tied: bool, neff: bool, truepos: bool) -> tuple[str, str]:
    """What a CARMEN log's laser poses are, ``(role, how it was decided)``, for ``poses="auto"``.

    From the content first: a robot pose not rigidly tied to the laser pose (a raw log's two are
    the same odometry, one moved by the mounting) means the laser pose was corrected, and so do
    GMapping's ``NEFF`` lines (its effective particle count; the Intel, ACES and FR079 corrected
    logs have them): ``"reference"``. ``TRUEPOS`` lines (a simulator's true poses, the reference)
    mean a raw log: ``"odometry"``. Otherwise the file name decides: ``"reference"`` where it
    matches :data:`CORRECTED_NAME` (``*-corrected.log``, ``*.gfs.log``), else ``"odometry"``.

    Args:
        name: The file name.
        tied: Whether the robot and laser poses are rigidly tied (:data:`RIGID_TOLERANCE`).
        neff: Whether the log has ``NEFF`` lines.
        truepos: Whether the log has ``TRUEPOS`` lines.

    Returns:
        ``("reference" | "odometry", source)``, ``source`` a short phrase saying what decided.
    """
    if not tied:
        return "reference", "content: the robot poses are not rigidly tied to the laser poses"
    if neff:
        return "reference", "content: NEFF lines (GMapping's output)"
    if truepos:
        return "odometry", "content: TRUEPOS lines hold the reference"
    if CORRECTED_NAME.search(name):
        return "reference", f"file name {name!r} (the content cannot tell)"
    return "odometry", f"file name {name!r} (the content cannot tell)"


def _angles(
    rows: list[_Scan],
    beams: int,
    name: str,
    params: dict[str, tuple[str, int]],
    field_of_view: float | None,
    path: Path,
) -> np.ndarray:
    """The beam angles of the chosen laser [rad] (see :func:`read_carmen`).

    Raises:
        LogFormatError: Naming the file and line, if the ``PARAM`` of the resolution or field of
            view is not finite, or the field of view is over 360 deg.
    """
    first = rows[0]
    if first.start is not None and first.increment is not None:
        return np.asarray(first.start + np.arange(beams) * first.increment, dtype=np.float64)
    if field_of_view is not None:
        return beam_angles(beams, field_of_view, -0.5 * field_of_view)
    side = "rear" if name == "RLASER" else "front"
    start, inc = guess_geometry(beams)
    resolution = _param_number(params, f"laser_{side}_laser_resolution", path)
    fov = _param_number(params, f"laser_{side}_laser_fov", path, limit=360.0)
    if resolution is not None and resolution > 0:  # 0 or less (or not a number): CARMEN's guess
        inc = math.radians(resolution)
    if fov is not None and fov > 0:
        start = -0.5 * math.radians(fov)
    return np.asarray(start + np.arange(beams) * inc, dtype=np.float64)


def _param_number(
    params: dict[str, tuple[str, int]], name: str, path: Path, limit: float = math.inf
) -> float | None:
    """The number of ``PARAM name``; ``None`` where the log has none or it is not a number.

    Raises:
        LogFormatError: Naming the file and the ``PARAM`` line, if it is not finite or beyond
            ``limit`` (an impossible value, where one that is not a number is just ignored).
    """
    if name not in params:
        return None
    text, number = params[name]
    try:
        value = float(text)
    except ValueError:
        return None  # a PARAM that is not a number: as without it
    if not math.isfinite(value) or value > limit:
        what = "a finite number" + ("" if math.isinf(limit) else f" of at most {limit:g}")
        raise LogFormatError(f"{path}:{number}: PARAM {name} {text} is not {what}")
    return value


def _geometry(scan: _Scan) -> tuple[float, float, float]:
    """A laser line's ``(first angle, field of view, spacing)`` [rad]; NaN where it gives none."""
    nan = math.nan
    return (
        nan if scan.start is None else round(scan.start, 9),
        nan if scan.fov is None else round(scan.fov, 9),
        nan if scan.increment is None else round(scan.increment, 9),
    )


def _mounting(params: dict[str, tuple[str, int]], which: str, path: Path) -> tuple[float, float, float]:
    """The laser's pose on the robot from ``PARAM robot_<which>laser_offset`` etc. [m, m, rad].

    A missing ``PARAM``, or one that is not a number, is 0.

    Raises:
        LogFormatError: Naming the file and line, if one is not finite.
    """
    out = [
        _param_number(params, f"robot_{which}laser_{key}", path)
        for key in ("offset", "side_offset", "angular_offset")
    ]
    return out[0] or 0.0, out[1] or 0.0, out[2] or 0.0


def _compose(poses: np.ndarray, mount: tuple[float, float, float]) -> np.ndarray:
    """Robot poses ``(n, 3)`` moved to the laser: each composed with the mounting pose."""
    if mount == (0.0, 0.0, 0.0):
        return poses
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    x = poses[:, 0] + c * mount[0] - s * mount[1]
    y = poses[:, 1] + s * mount[0] + c * mount[1]
    th = (poses[:, 2] + mount[2] + np.pi) % (2 * np.pi) - np.pi
    return np.column_stack([x, y, th])


def _rigidly_tied(robot: np.ndarray, laser: np.ndarray) -> bool:
    """Whether ``robot^-1 laser`` is one fixed pose over the log (then both are the same trajectory).

    The relative heading is compared on the circle (to the first scan's, wrapped), so a laser
    turned by about pi (a rear laser), whose relative heading flips between -pi and pi, is tied.
    """
    c, s = np.cos(robot[:, 2]), np.sin(robot[:, 2])
    dx, dy = laser[:, 0] - robot[:, 0], laser[:, 1] - robot[:, 1]
    turn = laser[:, 2] - robot[:, 2]
    rel = np.column_stack([c * dx + s * dy, -s * dx + c * dy, np.angle(np.exp(1j * (turn - turn[0])))])
    return bool(np.all(np.ptp(rel, axis=0) <= RIGID_TOLERANCE))
