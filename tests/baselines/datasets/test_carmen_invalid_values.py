"""The CARMEN reader on values no laser, pose or clock can have: ranges written as NaN, infinite or
negative read as no return (0, counted); a non-finite pose, time, beam geometry or ``PARAM`` an error
naming the file and line; bad arguments an error naming the argument; a folder reported as one."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import LogFormatError, read_carmen, read_intel_json, read_log, read_reference

DATA = Path(__file__).resolve().parents[3] / ".." / "shared" / "datasets"
needs_data = pytest.mark.skipif(
    not (DATA / "intel" / "intel.gfs.log").is_file(),
    reason=f"real laser logs not found under {DATA.resolve()}",
)


def _flaser(ranges: list[str], t: float, laser: str = "0 0 0", robot: str = "0 0 0") -> str:
    return f"FLASER {len(ranges)} {' '.join(ranges)} {laser} {robot} {t:.3f} host {t:.3f}\n"


def _robotlaser(
    config: str = "-1.5707963 3.1415927 1.5707963 5.0", laser: str = "0 0 0", t: float = 1.0
) -> str:
    # laser_type, the configuration (start, fov, resolution, max range), accuracy, remission mode,
    # 3 readings, no remissions, laser and robot pose, the velocities and safety distances.
    return f"ROBOTLASER1 0 {config} 0.01 0 3 1.0 2.0 3.0 0 {laser} {laser} 0 0 0.5 0.2 0 {t} host {t}\n"


def test_nan_inf_and_negative_ranges_read_as_no_return_and_are_counted(tmp_path: Path) -> None:
    path = tmp_path / "drops.log"
    path.write_text(
        _flaser(["1.0", "nan", "2.0", "81.83"], 1.0)
        + _flaser(["inf", "-inf", "-0.5", "3.0"], 2.0)
        + _flaser(["1.5", "NaN", "0", "2.5"], 3.0)
    )
    log = read_carmen(path)
    # Each read as 0, the "<= 0" no return of LaserLog; 81.83 m stays the logs' own no return.
    np.testing.assert_array_equal(
        log.ranges, [[1.0, 0.0, 2.0, 81.83], [0.0, 0.0, 0.0, 3.0], [1.5, 0.0, 0.0, 2.5]]
    )
    assert log.invalid_ranges == 5 and np.isfinite(log.ranges).all()
    assert log.max_range == 80.0  # the threshold is the one the valid readings give
    assert [len(log.points(k)) for k in range(3)] == [2, 1, 2]
    # The same log with zeros in their place reads the same.
    same = tmp_path / "zeros.log"
    same.write_text(
        path.read_text()
        .replace("-inf", "0")
        .replace("inf", "0")
        .replace("-0.5", "0")
        .replace("NaN", "0")
        .replace("nan", "0")
    )
    clean = read_carmen(same)
    np.testing.assert_array_equal(clean.ranges, log.ranges)
    assert clean.invalid_ranges == 0 and clean.max_range == log.max_range
    # Through read_log and a message with its own maximum range (5 m) alike.
    assert read_log(path).invalid_ranges == 5
    robot = tmp_path / "robot.clf"
    robot.write_text(_robotlaser().replace(" 3 1.0 2.0 3.0 ", " 3 nan 2.0 -1 "))
    log = read_carmen(robot)
    np.testing.assert_array_equal(log.ranges, [[0.0, 2.0, 0.0]])
    assert log.invalid_ranges == 2 and log.max_range == 5.0


def test_a_non_finite_pose_or_time_is_an_error_naming_the_file_and_line(tmp_path: Path) -> None:
    good = _flaser(["1.0", "2.0"], 1.0)
    path = tmp_path / "bad.log"
    cases = [
        (
            _flaser(["1.0", "2.0"], 2.0, laser="nan nan nan"),
            r"bad\.log:2: malformed FLASER line \(laser pose nan nan nan",
        ),
        (
            _flaser(["1.0", "2.0"], 2.0, robot="0 inf 0"),
            r"bad\.log:2: malformed FLASER line \(odometry pose 0 inf 0",
        ),
        (
            _flaser(["1.0", "2.0"], 2.0).replace("2.000 host", "nan host"),
            r"bad\.log:2: malformed FLASER line \(timestamp nan",
        ),
        (
            "ODOM nan 0 0 0 0 0 1.5 host 1.5\n",
            r"bad\.log:2: malformed ODOM line \(pose nan 0 0 is not finite\)",
        ),
        (
            "ODOM 0 0 0 0 0 0 inf host 1.5\n",
            r"bad\.log:2: malformed ODOM line \(timestamp inf is not finite\)",
        ),
        ("TRUEPOS 0 0 nan 0 0 0 1.5 host 1.5\n", r"bad\.log:2: malformed TRUEPOS line \(true pose 0 0 nan"),
    ]
    for line, message in cases:
        path.write_text(good + line + _flaser(["1.0", "2.0"], 3.0))
        with pytest.raises(LogFormatError, match=message):
            read_carmen(path)
        # Without strict, the line is skipped and counted as any malformed line.
        name = line.split()[0]
        assert read_carmen(path, strict=False).skipped[f"malformed {name}"] == 1
    # A NaN ODOM line in a log of pose-less lasers: an error, not NaN odometry.
    path.write_text(
        "ODOM nan 0 0 0 0 0 1.0 host 1.0\nLASER 2 1.0 2.0 1.5 host 1.5\nODOM 0.1 0 0 0 0 0 2.0 host 2.0\n"
    )
    with pytest.raises(LogFormatError, match=r"bad\.log:1: malformed ODOM line \(pose nan"):
        read_carmen(path)


@pytest.mark.parametrize(
    ("config", "message"),
    [
        ("inf 3.1415927 1.5707963 5.0", r"start_angle inf is not finite"),
        ("-1.5707963 nan 1.5707963 5.0", r"field_of_view nan is not finite"),
        ("-1.5707963 3.1415927 nan 5.0", r"angular_resolution nan is not finite"),
        ("-1.5707963 3.1415927 1.5707963 nan", r"maximum_range nan is not finite"),
        ("-1.5707963 -3.1415927 0 5.0", r"angular_resolution 0 and field_of_view -3.14159: no beam spacing"),
    ],
)
def test_a_non_finite_beam_geometry_is_an_error_naming_the_file_and_line(
    tmp_path: Path, config: str, message: str
) -> None:
    path = tmp_path / "geometry.clf"
    path.write_text(_robotlaser() + _robotlaser(config, t=2.0))
    with pytest.raises(LogFormatError, match=rf"geometry\.clf:2: malformed ROBOTLASER1 line \({message}"):
        read_carmen(path)
    path.write_text(_robotlaser(laser="0 nan 0"))
    with pytest.raises(
        LogFormatError, match=r"geometry\.clf:1: malformed ROBOTLASER1 line \(laser pose 0 nan 0"
    ):
        read_carmen(path)


def test_a_non_finite_param_the_read_uses_is_an_error_naming_its_line(tmp_path: Path) -> None:
    scans = _flaser(["1.0"] * 181, 1.0) + _flaser(["1.0"] * 181, 2.0)
    path = tmp_path / "params.log"
    for param, message in (
        (
            "laser_front_laser_fov inf",
            "PARAM laser_front_laser_fov inf is not a finite number of at most 360",
        ),
        (
            "laser_front_laser_fov 400",
            "PARAM laser_front_laser_fov 400 is not a finite number of at most 360",
        ),
        ("laser_front_laser_resolution nan", "PARAM laser_front_laser_resolution nan is not a finite number"),
        ("robot_frontlaser_offset nan", "PARAM robot_frontlaser_offset nan is not a finite number"),
    ):
        path.write_text(f"# a comment\nPARAM {param} nohost 0\n" + scans)
        with pytest.raises(LogFormatError, match=rf"params\.log:2: {message}$"):
            read_carmen(path)
    # The beam-geometry PARAMs are not used where the laser gives its geometry, or field_of_view is given.
    path.write_text("PARAM laser_front_laser_fov inf nohost 0\n" + scans)
    np.testing.assert_allclose(
        read_carmen(path, field_of_view=math.pi).angles[[0, -1]], [-math.pi / 2, math.pi / 2 - math.pi / 181]
    )
    path.write_text("PARAM laser_front_laser_fov inf nohost 0\n" + _robotlaser())
    np.testing.assert_allclose(read_carmen(path).angles, [-math.pi / 2, 0.0, math.pi / 2], atol=1e-6)
    # As before, a PARAM that is not a number, or not positive, leaves CARMEN's guess (1 deg from -90 deg).
    for param in (
        "laser_front_laser_fov abc",
        "laser_front_laser_resolution 0",
        "robot_frontlaser_offset xyz",
    ):
        path.write_text(f"PARAM {param} nohost 0\n" + scans)
        log = read_carmen(path)
        assert np.isfinite(log.angles).all() and log.angles[0] == pytest.approx(-math.pi / 2)


def test_the_readers_arguments_are_checked_naming_the_argument(tmp_path: Path) -> None:
    path = tmp_path / "run.log"
    path.write_text(_flaser(["1.0"] * 4, 1.0) + _flaser(["1.0"] * 4, 2.0))
    for fov in (math.nan, math.inf, -1.0, 0.0, 7.0):
        with pytest.raises(ValueError, match=r"field_of_view must be a finite angle in \(0, 2 pi\] rad, got"):
            read_carmen(path, field_of_view=fov)
    for offset in (math.nan, math.inf, -math.inf):
        with pytest.raises(ValueError, match=r"time_offset must be a finite number of seconds, got"):
            read_carmen(path, time_offset=offset)
    # The bounds themselves are angles a laser spans: a full turn, and the beams left to right.
    np.testing.assert_allclose(
        read_carmen(path, field_of_view=2 * math.pi).angles, [-math.pi, -math.pi / 2, 0.0, math.pi / 2]
    )
    assert read_carmen(path, time_offset=-1.0).timestamps[0] == 0.0
    json_log = tmp_path / "intel_gfs.json"
    json_log.write_text('{"map": {"1.0": {"range": [1.0, 2.0], "x": 0, "y": 0, "theta": 0}}}')
    with pytest.raises(ValueError, match="field_of_view must be"):
        read_intel_json(json_log, field_of_view=math.nan)
    with pytest.raises(ValueError, match="field_of_view must be"):
        read_log(path, field_of_view=-1.0)


def test_a_folder_is_reported_as_a_folder(tmp_path: Path) -> None:
    for reader in (read_carmen, read_log, read_intel_json):
        with pytest.raises(IsADirectoryError, match=rf"^{tmp_path}: is a folder, not a log$"):
            reader(tmp_path)
    with pytest.raises(IsADirectoryError, match=r"is a folder, not a reference file$"):
        read_reference(tmp_path)
    with pytest.raises(FileNotFoundError, match=r"^no such log: .*missing\.log$"):
        read_carmen(tmp_path / "missing.log")


@needs_data
def test_the_real_logs_have_no_invalid_readings() -> None:
    """The checks change nothing on the field's logs: every value finite, as read before them."""
    for path, scans in (
        (DATA / "intel" / "intel.gfs.log", 910),
        (DATA / "aces" / "aces-corrected.log.gz", 440),
        (DATA / "fr079" / "freiburg-079-corrected.log.gz", 4791),
    ):
        log = read_carmen(path)
        assert len(log) == scans and log.invalid_ranges == 0
        assert (
            log.reference is not None and np.isfinite(log.reference).all() and np.isfinite(log.angles).all()
        )


def test_the_first_scans_count_their_own_invalid_readings(tmp_path: Path) -> None:
    # Two scans, the second with two NaN readings: the first scan alone has none.
    text = "FLASER 3 1.0 2.0 3.0 0 0 0 0 0 0 1.0 h 1.0\nFLASER 3 nan 2.0 nan 0 0 0 0 0 0 2.0 h 2.0\n"
    path = tmp_path / "two.log"
    path.write_text(text)
    log = read_carmen(path)
    assert log.invalid_ranges == 2 and log.invalid_counts is not None
    assert log.invalid_counts.tolist() == [0, 2]
    assert log.head(1).invalid_ranges == 0 and log.head(2).invalid_ranges == 2
