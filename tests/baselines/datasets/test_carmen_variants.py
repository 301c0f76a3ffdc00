"""The CARMEN reader on every laser message and pose layout of the field's logs, each on a small
hand-written log whose beam angles, ranges, odometry and reference are worked out by hand."""

from __future__ import annotations

import gzip
import hashlib
import math
from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import LogFormatError, read_carmen, read_log, read_reference, write_tum
from baselines.datasets.carmen import TIME_OFFSETS, guess_geometry
from baselines.odometry.scoring import score


def _robotlaser(ranges: list[float], laser: tuple, robot: tuple, t: float, name: str = "ROBOTLASER1") -> str:
    # 240 deg from -120 deg in 60 deg steps, max range 5.6 m, two remissions, then the velocities.
    config = f"2 {-math.radians(120):.9f} {math.radians(240):.9f} {math.radians(60):.9f} 5.6 0.01 0"
    body = f"{len(ranges)} " + " ".join(f"{r:g}" for r in ranges) + " 2 0.5 0.7"
    poses = " ".join(f"{v:.6f}" for v in (*laser, *robot))
    return f"{name} {config} {body} {poses} 0.3 0.0 0.5 0.2 0.0 {t:.6f} host {t + 0.001:.6f}\n"


def _flaser(
    ranges: list[float], laser: tuple, robot: tuple, t: float, trailer: str = "host 0", name: str = "FLASER"
) -> str:
    body = " ".join(f"{r:g}" for r in ranges)
    poses = " ".join(f"{v:.6f}" for v in (*laser, *robot))
    return f"{name} {len(ranges)} {body} {poses} {t:.6f} {trailer}\n".replace("  ", " ")


#: The laser pose of a robot at (0.5, 0.2, 0.3) with the laser 0.1 m ahead.
LASER_AT_03 = (0.5 + 0.1 * math.cos(0.3), 0.2 + 0.1 * math.sin(0.3), 0.3)


def test_robotlaser1_takes_its_geometry_and_max_range_from_the_message(tmp_path: Path) -> None:
    log_file = tmp_path / "run.clf"  # a raw log: the laser pose is its odometry
    log_file.write_text(
        "PARAM robot_frontlaser_offset 0.1 nohost 0\n"
        + _robotlaser([1.0, 2.0, 5.6, 3.0, 0.0], (0.1, 0.0, 0.0), (0.0, 0.0, 0.0), 10.0)
        # The laser 0.1 m ahead of the robot along its heading (0.3 rad): rigidly tied, a raw log.
        + _robotlaser([1.5, 2.5, 3.5, 4.5, 5.5], LASER_AT_03, (0.5, 0.2, 0.3), 10.5)
    )
    log = read_log(log_file)
    assert len(log) == 2 and log.beams == 5
    np.testing.assert_allclose(log.angles, np.radians([-120, -60, 0, 60, 120]))
    assert log.max_range == 5.6  # the message's maximum_range: a 5.6 m reading is no return
    assert len(log.points(0)) == 3  # 5.6 m and 0 m dropped
    # Beam 1 of scan 0: 2 m at -60 deg.
    np.testing.assert_allclose(
        log.points(0)[1], [2 * math.cos(math.radians(-60)), 2 * math.sin(math.radians(-60))]
    )
    assert log.reference is None
    np.testing.assert_allclose(log.odometry, [[0.1, 0.0, 0.0], LASER_AT_03], atol=1e-6)
    assert log.pose_role == "odometry"
    np.testing.assert_allclose(log.timestamps, [10.0, 10.5])  # the ipc timestamp, not the logger's
    assert log.skipped == {"PARAM": 1}


def test_a_corrected_log_gives_the_reference_and_an_untied_robot_pose_as_odometry(tmp_path: Path) -> None:
    # The laser pose is the corrected one; the robot pose drifts from it (raw odometry), so it is
    # the odometry, moved to the laser by the mounting offset (0.1 m ahead).
    lines = [
        "PARAM robot_frontlaser_offset 0.1 nohost 0\n",
        _flaser([1.0, 2.0, 3.0], (0.1, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0),
        _flaser([1.0, 2.0, 3.0], (1.1, 0.0, 0.5), (1.0, 0.3, math.pi / 2), 2.0),
    ]
    (tmp_path / "lab-corrected.log").write_text("".join(lines))
    log = read_carmen(tmp_path / "lab-corrected.log")
    np.testing.assert_allclose(log.reference, [[0.1, 0.0, 0.0], [1.1, 0.0, 0.5]])
    assert log.odometry is not None
    np.testing.assert_allclose(log.odometry, [[0.1, 0.0, 0.0], [1.0, 0.4, math.pi / 2]], atol=1e-6)
    # Told it is a raw log, the laser poses are the odometry and there is no reference.
    raw = read_carmen(tmp_path / "lab-corrected.log", poses="odometry")
    assert raw.reference is None
    np.testing.assert_allclose(raw.odometry, [[0.1, 0.0, 0.0], [1.1, 0.0, 0.5]])
    # Robot and laser poses rigidly tied (as in the Intel, ACES and FR079 corrected logs): no odometry.
    tied = [
        _flaser([1.0, 2.0, 3.0], (0.1 * k, 0.0, 0.0), (0.1 * k - 0.04, 0.0, 0.0), float(k)) for k in range(3)
    ]
    (tmp_path / "tied.gfs.log").write_text("".join(tied))
    log = read_carmen(tmp_path / "tied.gfs.log")
    assert log.odometry is None and log.reference is not None


def test_auto_poses_are_decided_by_the_content_and_the_name_only_where_it_cannot_tell(tmp_path: Path) -> None:
    tied = "".join(
        _flaser([1.0, 2.0, 3.0], (0.1 * k, 0.0, 0.0), (0.1 * k, 0.0, 0.0), float(k)) for k in range(3)
    )
    poses = [[0.1 * k, 0.0, 0.0] for k in range(3)]
    # GMapping's NEFF lines: a corrected log under any name, e.g. intel.gfs.log copied to intel.log.
    for name in ("intel.log", "run-uncorrected.log"):
        (tmp_path / name).write_text(tied + "NEFF 15\n")
        log = read_carmen(tmp_path / name)
        assert log.pose_role == "reference" and "NEFF" in log.pose_role_source
        np.testing.assert_allclose(log.reference, poses)
        assert log.odometry is None
    # A robot pose not tied to the laser pose: corrected, whatever the name says.
    drift = "".join(
        _flaser([1.0, 2.0, 3.0], (0.1 * k, 0.0, 0.0), (0.1 * k, 0.02 * k, 0.0), float(k)) for k in range(3)
    )
    (tmp_path / "raw.log").write_text(drift)
    log = read_carmen(tmp_path / "raw.log")
    assert log.pose_role == "reference" and "not rigidly tied" in log.pose_role_source
    np.testing.assert_allclose(log.odometry, [[0.1 * k, 0.02 * k, 0.0] for k in range(3)])
    # TRUEPOS lines hold the reference: the laser poses are the odometry, even under a corrected name.
    (tmp_path / "sim-corrected.log").write_text(
        tied + "TRUEPOS 5 5 0 0 0 0 0.0 host 0\nTRUEPOS 5 6 0 0 0 0 2.0 host 0\n"
    )
    log = read_carmen(tmp_path / "sim-corrected.log")
    assert log.pose_role == "odometry" and "TRUEPOS" in log.pose_role_source
    np.testing.assert_allclose(log.odometry, poses)
    np.testing.assert_allclose(log.reference, [[5.0, 5.0, 0.0], [5.0, 5.5, 0.0], [5.0, 6.0, 0.0]])
    # Tied poses and nothing else: the name decides, and the log says so; "uncorrected" and
    # "incorrect" are raw logs, not corrected ones.
    for name, role in (
        ("a-corrected.log", "reference"),
        ("a.gfs.log", "reference"),
        ("a-uncorrected.log", "odometry"),
        ("incorrect.clf", "odometry"),
        ("a.log", "odometry"),
    ):
        (tmp_path / name).write_text(tied)
        log = read_carmen(tmp_path / name)
        assert (log.pose_role, log.pose_role_source) == (
            role,
            f"file name {name!r} (the content cannot tell)",
        )
        assert (log.reference is None) == (role == "odometry") and (log.odometry is None) == (
            role == "reference"
        )
    given = read_carmen(tmp_path / "a.log", poses="reference")
    assert (given.pose_role, given.pose_role_source) == ("reference", "given")
    np.testing.assert_allclose(given.reference, poses)
    pose_less = tmp_path / "old.log"
    pose_less.write_text("LASER 3 1.0 1.0 1.0 1.5 host 1.5\n")
    assert read_carmen(pose_less).pose_role == "none"


def test_a_rear_laser_turned_by_pi_is_rigidly_tied_to_the_robot(tmp_path: Path) -> None:
    # RLASER 0.2 m behind the robot, facing back: laser = robot (+) (-0.2, 0, pi). Its heading
    # relative to the robot's is pi, written as 3.141593 or -3.141593 as the robot turns.
    robot = [(0.3 * k, 0.1 * k, 0.4 * k - 0.6) for k in range(4)]
    laser = [
        (x - 0.2 * math.cos(th), y - 0.2 * math.sin(th), math.remainder(th + math.pi, 2 * math.pi))
        for x, y, th in robot
    ]
    turn = [math.remainder(lz[2] - rb[2], 4 * math.pi) for lz, rb in zip(laser, robot, strict=True)]
    assert min(turn) < -3.0 and max(turn) > 3.0  # the wrapped relative heading flips sign
    lines = "".join(
        _flaser([1.0, 2.0], lz, rb, float(k), name="RLASER")
        for k, (lz, rb) in enumerate(zip(laser, robot, strict=True))
    )
    (tmp_path / "rear.log").write_text(lines + "NEFF 10\n")
    log = read_carmen(tmp_path / "rear.log")
    assert log.pose_role == "reference" and "NEFF" in log.pose_role_source
    np.testing.assert_allclose(log.reference, laser, atol=1e-6)
    assert log.odometry is None  # the robot poses are the same trajectory, not odometry


def test_the_time_rebase_follows_the_content_not_the_file_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    first = _flaser([1.0, 2.0, 3.0], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0)
    text = first + _flaser([1.0, 2.0, 3.0], (0.1, 0.0, 0.0), (0.1, 0.0, 0.0), 2.0)
    monkeypatch.setitem(TIME_OFFSETS, hashlib.sha1(first.strip().encode()).hexdigest(), 100.0)
    for name in ("intel.gfs.log", "copy.log"):
        (tmp_path / name).write_text(text)
        np.testing.assert_allclose(read_carmen(tmp_path / name).timestamps, [101.0, 102.0])
    (tmp_path / "other.log").write_text(
        text.replace(" 0.000000 0.000000 0.000000 1.0", " 0.000001 0.000000 0.000000 1.0")
    )
    np.testing.assert_allclose(read_carmen(tmp_path / "other.log").timestamps, [1.0, 2.0])


def test_old_laser_messages_use_carmens_beam_guess_or_the_logs_params(tmp_path: Path) -> None:
    assert guess_geometry(181) == (-math.pi / 2, math.radians(1.0))
    assert guess_geometry(361) == (-math.pi / 2, math.radians(0.5))
    start, inc = guess_geometry(401)
    assert inc == pytest.approx(math.radians(0.25)) and start == pytest.approx(-math.radians(50))
    # 181 beams, an old trailer (the timestamp alone), no pose stream: 1 deg apart, the last at +90 deg.
    path = tmp_path / "old.log"
    path.write_text(
        "".join(_flaser([2.0] * 181, (0, 0, 0), (0, 0, 0), float(k), trailer="") for k in range(2))
    )
    log = read_carmen(path)
    assert log.angles[0] == pytest.approx(-math.pi / 2) and log.angles[-1] == pytest.approx(math.pi / 2)
    # The log's PARAM lines: 0.25 deg over 90 deg, the first beam at -45 deg.
    params = "PARAM laser_front_laser_fov 90 nohost 0\nPARAM laser_front_laser_resolution 0.25 nohost 0\n"
    path.write_text(params + _flaser([2.0] * 361, (0, 0, 0), (0, 0, 0), 0.0))
    log = read_carmen(path)
    assert np.degrees(log.angles[0]) == pytest.approx(-45.0) and np.degrees(log.angles[-1]) == pytest.approx(
        45.0
    )
    # An explicit field of view overrides both: 4 beams over 120 deg, 30 deg apart from -60 deg.
    path.write_text(_flaser([1.0] * 4, (0, 0, 0), (0, 0, 0), 0.0))
    np.testing.assert_allclose(
        np.degrees(read_carmen(path, field_of_view=math.radians(120)).angles), [-60, -30, 0, 30]
    )


def test_laser_lines_of_another_beam_geometry_are_an_error_naming_the_line(tmp_path: Path) -> None:
    first = _robotlaser([1.0, 2.0, 3.0, 4.0, 5.0], (0, 0, 0), (0, 0, 0), 1.0)
    path = tmp_path / "mixed.clf"
    # The same 5 beams, 240 deg, but 50 deg apart from -100 deg on line 2 ...
    other = first.replace(f"{-math.radians(120):.9f}", f"{-math.radians(100):.9f}").replace(
        f"{math.radians(60):.9f}", f"{math.radians(50):.9f}"
    )
    for changed in (other, first.replace(f"{math.radians(240):.9f}", f"{math.radians(200):.9f}")):
        path.write_text(first + changed.replace("1.000000", "2.000000"))
        with pytest.raises(
            LogFormatError, match=r"mixed\.clf:2: beam geometry .* the first ROBOTLASER1 line \(line 1\)"
        ):
            read_carmen(path)
    # ... while the same geometry on every line reads, and old messages (no geometry) are not checked.
    path.write_text(first + first.replace("1.000000", "2.000000"))
    assert len(read_carmen(path)) == 2
    path.write_text("".join(_flaser([1.0, 2.0], (0, 0, 0), (0, 0, 0), float(k)) for k in range(2)))
    assert len(read_carmen(path)) == 2


def test_rawlaser_takes_odometry_from_odom_lines_and_the_reference_from_truepos(tmp_path: Path) -> None:
    def raw(ranges: list[float], t: float) -> str:
        return (
            f"RAWLASER1 0 -1.5707963 3.1415927 1.5707963 8.0 0.01 0 {len(ranges)} "
            + " ".join(map(str, ranges))
            + f" 0 {t} host {t}\n"
        )

    path = tmp_path / "raw.log.gz"
    with gzip.open(path, "wt") as stream:
        stream.write(
            "PARAM robot_frontlaser_offset 0.2 nohost 0\n"
            "ODOM 1.0 0.0 0.2 0.5 0.1 0 1.0 host 1.0\n"  # out of order: the reader sorts by time
            "ODOM 0.0 0.0 0.0 0.5 0.1 0 0.0 host 0.0\n"
            "TRUEPOS 0 0 0 0 0 0 0.0 host 0.0\n"
            "TRUEPOS 2 2 0.4 0 0 0 1.0 host 1.0\n"
            + raw([1.0, 2.0, 3.0], 0.5)
            + raw([1.0, 8.0, 3.0], 1.0)
            + "SONAR 0.5 0 host 0\nNEFF 29\n"
        )
    log = read_log(path)
    np.testing.assert_allclose(log.angles, [-math.pi / 2, 0.0, math.pi / 2], atol=1e-7)
    assert log.max_range == 8.0 and len(log.points(1)) == 2
    # ODOM at 0.5 s: (0.5, 0, 0.1), the laser 0.2 m ahead along the heading 0.1 rad.
    expected0 = [0.5 + 0.2 * math.cos(0.1), 0.2 * math.sin(0.1), 0.1]
    expected1 = [1.0 + 0.2 * math.cos(0.2), 0.2 * math.sin(0.2), 0.2]
    np.testing.assert_allclose(log.odometry, [expected0, expected1], atol=1e-12)
    # TRUEPOS at 0.5 s: (1, 1, 0.2), moved by the same mounting.
    np.testing.assert_allclose(log.reference[0], [1 + 0.2 * math.cos(0.2), 1 + 0.2 * math.sin(0.2), 0.2])
    assert log.skipped == {"NEFF": 1, "PARAM": 1, "SONAR": 1}  # ODOM and TRUEPOS were used


def test_the_richest_front_laser_is_read_and_the_others_are_counted(tmp_path: Path) -> None:
    path = tmp_path / "both.log"
    path.write_text(
        _robotlaser([1.0, 2.0, 3.0, 4.0, 5.0], (0, 0, 0), (0, 0, 0), 1.0)
        + _flaser([1.0, 2.0, 3.0, 4.0, 5.0], (0, 0, 0), (0, 0, 0), 1.0)
        + _flaser([3.0, 3.0], (0, 0, 0), (0, 0, 0), 1.0, name="RLASER")
        + "LASER 3 1.0 1.0 1.0 1.5 host 1.5\n"
    )
    log = read_carmen(path)
    assert log.beams == 5 and np.degrees(log.angles[0]) == pytest.approx(-120)
    assert log.skipped == {"FLASER": 1, "LASER": 1, "RLASER": 1}
    assert read_carmen(path, laser="RLASER").beams == 2
    old = read_carmen(path, laser="LASER")  # the old pose-less message
    assert old.beams == 3 and old.odometry is None and old.timestamps[0] == 1.5
    with pytest.raises(LogFormatError, match="no RAWLASER2 lines"):
        read_carmen(path, laser="RAWLASER2")
    with pytest.raises(ValueError, match="laser must be"):
        read_carmen(path, laser="SONAR")


def test_malformed_lines_name_the_file_and_line_or_are_counted(tmp_path: Path) -> None:
    good = _robotlaser([1.0, 2.0, 3.0, 4.0, 5.0], (0, 0, 0), (0, 0, 0), 1.0)
    path = tmp_path / "cut.log"
    # The last line cut off mid-message, as when a logger is stopped.
    path.write_text(good + good.replace("1.000000", "2.000000")[:60] + "\n")
    with pytest.raises(LogFormatError, match=r"cut\.log:2: malformed ROBOTLASER1 line"):
        read_carmen(path)
    lenient = read_carmen(path, strict=False)
    assert len(lenient) == 1 and lenient.skipped == {"malformed ROBOTLASER1": 1}
    path.write_text(good + "ODOM 1 2 x 0 0 0 1 host 1\n")
    with pytest.raises(LogFormatError, match=r"cut\.log:2: malformed ODOM line"):
        read_carmen(path)
    path.write_text(good + _robotlaser([1.0, 2.0], (0, 0, 0), (0, 0, 0), 2.0))
    with pytest.raises(
        LogFormatError, match=r"cut\.log:2: 2 readings, the first ROBOTLASER1 line \(line 1\) has 5"
    ):
        read_carmen(path)
    path.write_text(_flaser([1.0, 2.0], (0, 0, 0), (0, 0, 0), 1.0, trailer="host 1 extra fields"))
    with pytest.raises(LogFormatError, match=r"cut\.log:1: malformed FLASER line \(2 fields more"):
        read_carmen(path)
    path.write_bytes(good.encode() + b"FLASER 1 \xff\n")
    with pytest.raises(LogFormatError, match=r"cut\.log:2: not a CARMEN text log \(not ASCII"):
        read_carmen(path)
    # gzip recognised by content, whatever the name; a truncated gzip stream is an error, not a short log.
    packed = gzip.compress((good * 50).encode())
    path.write_bytes(packed)
    assert len(read_carmen(path)) == 50
    path.write_bytes(packed[: len(packed) // 2])
    with pytest.raises(LogFormatError, match="not a readable CARMEN log"):
        read_carmen(path)


def test_a_reference_file_replaces_the_logs_own_and_may_cover_part_of_the_run(tmp_path: Path) -> None:
    log_file = tmp_path / "run.log"
    log_file.write_text(
        "".join(_flaser([1.0, 2.0, 3.0], (0.1 * k, 0, 0), (0.1 * k, 0, 0), float(k)) for k in range(5))
    )
    times = np.array([0.0, 1.0, 2.0, 3.5])  # the scan at 3 s lies 1 s from the pose at 2 s
    poses = np.array(
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, math.pi - 0.1], [3.0, 1.0, -math.pi + 0.1]]
    )
    write_tum(tmp_path / "ref.txt", times, poses)
    log = read_log(log_file, reference=tmp_path / "ref.txt")
    assert log.odometry is not None  # the log's own poses stay its odometry
    np.testing.assert_allclose(log.reference[:3], poses[:3], atol=1e-7)
    # 3 s lies 1 s from the pose at 2 s: beyond the 0.5 s gap; 4 s lies 0.5 s past the last
    # pose, the nearest end: within it, so the last pose is held.
    assert np.isnan(log.reference[3]).all()
    np.testing.assert_allclose(log.reference[4], poses[3], atol=1e-7)
    # With a wider gap, 3 s is interpolated across the +-pi seam: the heading turns on through pi.
    wide = read_log(log_file, reference=tmp_path / "ref.txt", max_gap=1.5)
    np.testing.assert_allclose(
        wide.reference[3],
        [2 + 2 / 3, 1.0, math.remainder(math.pi - 0.1 + 0.2 * 2 / 3, 2 * math.pi)],
        atol=1e-7,
    )
    # "t x y theta" lines and a corrected CARMEN log give the same poses.
    (tmp_path / "ref4.txt").write_text(
        "# t x y theta\n" + "".join(f"{t} {x} {y} {a}\n" for t, (x, y, a) in zip(times, poses, strict=True))
    )
    _, p4 = read_reference(tmp_path / "ref4.txt")
    np.testing.assert_allclose(p4, poses)
    carmen_ref = tmp_path / "run-corrected.log"
    carmen_ref.write_text(
        "".join(_flaser([1.0], tuple(p), tuple(p), t) for t, p in zip(times, poses, strict=True))
    )
    tc, pc = read_reference(carmen_ref)
    np.testing.assert_allclose(tc, times)
    np.testing.assert_allclose(pc, poses, atol=1e-6)
    # Scores leave out the uncovered scans: an estimate equal to the reference where covered errs by 0.
    estimate = np.nan_to_num(log.reference, nan=50.0)
    result = score(log.timestamps, estimate, log.reference, short_span=1.0)
    assert result.poses == 4 and result.ape_rmse == pytest.approx(0.0, abs=1e-9)
    bad = tmp_path / "bad.txt"
    bad.write_text("0 0 0 0\n1 1 1\n")
    with pytest.raises(LogFormatError, match=r"bad\.txt:2: 3 numbers"):
        read_reference(bad)
    far = tmp_path / "far.txt"
    far.write_text("100 0 0 0\n101 1 0 0\n")
    with pytest.raises(LogFormatError, match=r"no pose within 0\.5 s of any scan"):
        read_log(log_file, reference=far)
