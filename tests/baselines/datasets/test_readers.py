"""Readers of the real laser logs (``../shared/datasets``) and of hand-made CARMEN and JSON files."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import (
    LogFormatError,
    interpolate_poses,
    read_intel_json,
    read_log,
    read_log_or_report,
)

DATA = Path(__file__).resolve().parents[3] / ".." / "shared" / "datasets"
INTEL = DATA / "intel"
needs_data = pytest.mark.skipif(
    not (INTEL / "intel_gfs.json").is_file(), reason=f"real laser logs not found under {DATA.resolve()}"
)


def _flaser(ranges: list[float], pose: tuple[float, float, float], t: float) -> str:
    body = " ".join(f"{r:.3f}" for r in ranges)
    xyz = " ".join(f"{v:.6f}" for v in pose)
    return f"FLASER {len(ranges)} {body} {xyz} {xyz} {t:.6f} host {t:.6f}\n"


def test_a_carmen_log_reads_the_same_plain_and_gzipped(tmp_path: Path) -> None:
    lines = [
        "# message formats\n",
        "PARAM robot_use_laser on nohost 0\n",
        "ODOM 0 0 0 0 0 0 0.5 host 0.5\n",
        "NEFF 15\n",  # GMapping's output: the FLASER poses are the reference, whatever the name
        _flaser([1.0, 2.0, 81.83, 3.0], (0.0, 0.0, 0.0), 2.0),
        _flaser([1.5, 0.0, 2.5, 3.5], (0.5, 0.1, 0.2), 1.0),  # out of time order, as in intel.gfs.log
    ]
    plain = tmp_path / "a.log"
    plain.write_text("".join(lines))
    packed = tmp_path / "a.log.gz"
    with gzip.open(packed, "wt") as stream:
        stream.write("".join(lines))
    a, b = read_log(plain), read_log(packed)
    np.testing.assert_array_equal(a.ranges, b.ranges)
    np.testing.assert_array_equal(a.timestamps, [1.0, 2.0])  # sorted by time
    np.testing.assert_allclose(a.reference, [[0.5, 0.1, 0.2], [0.0, 0.0, 0.0]])
    assert a.odometry is None and a.max_range == 80.0
    # CARMEN's guess for an old message of 4 beams: 180 deg from -90 deg, 3 gaps.
    np.testing.assert_allclose(a.angles, np.radians([-90, -30, 30, 90]))
    assert a.skipped == {"NEFF": 1, "ODOM": 1, "PARAM": 1, "comment": 1} and a.pose_role == "reference"
    # No return (81.83 m) and zero readings are dropped; beam 0 of the second scan lies 1 m to the right.
    assert len(a.points(1)) == 3
    np.testing.assert_allclose(a.points(1)[0], [0.0, -1.0], atol=1e-12)
    assert len(a.points(0)) == 3


def test_interpolate_poses_measures_the_gap_from_the_nearest_end_at_both_ends() -> None:
    times = [0.0, 1.0, 2.0]
    poses = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.2], [1.0, 2.0, 0.4]]
    at = [-0.5, -0.3, 0.0, 0.3, 0.5, 0.8, 1.0, 2.0, 2.3, 2.5]
    out = interpolate_poses(times, poses, at, max_gap=0.4)
    # 0.3 s outside either end is held (0.3 <= 0.4), 0.5 s is not; inside the span, a query
    # more than 0.4 s from either pose it lies between is NaN (0.3, 0.5 and 0.8 s).
    far = [True, False, False, True, True, True, False, False, False, True]
    np.testing.assert_array_equal(np.isnan(out[:, 0]), far)
    np.testing.assert_allclose(out[1], poses[0])
    np.testing.assert_allclose(out[8], poses[2])
    np.testing.assert_allclose(out[6], poses[1])
    wide = interpolate_poses(times, poses, at, max_gap=0.8)
    np.testing.assert_allclose(wide[5], [0.8, 0.0, 0.16])  # 0.8 s: 0.8 of the way from the first pose
    assert not np.isnan(wide[:, 0]).any()


def test_bad_logs_name_what_was_wrong(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="no such log"):
        read_log(tmp_path / "missing.log")
    broken = tmp_path / "broken.log"
    broken.write_text("FLASER 3 1.0 2.0\n")
    with pytest.raises(LogFormatError, match=r"broken\.log:1: malformed FLASER"):
        read_log(broken)
    empty = tmp_path / "empty.log"
    empty.write_text("ODOM 0 0 0 0 0 0 0 h 0\n")
    with pytest.raises(LogFormatError, match="no laser lines"):
        read_log(empty)
    bad_json = tmp_path / "x.json"
    bad_json.write_text('{"scans": []}')
    with pytest.raises(LogFormatError, match="not an Intel JSON log"):
        read_log(bad_json)
    binary = tmp_path / "x.gz"
    binary.write_bytes(b"\x1f\x8b\x08garbage")
    with pytest.raises(LogFormatError):
        read_log(binary)


def test_read_log_or_report_writes_one_error_line_per_unreadable_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The log commands' reader: ``None`` and ``error: cannot read the log: <why>``, the reader's why."""
    junk = tmp_path / "junk.json"
    junk.write_text("{ not json")
    # A missing file, a folder and a file in none of the formats; max_scans changes nothing.
    for path, max_scans in ((tmp_path / "missing.log", None), (tmp_path, 1), (junk, None)):
        assert read_log_or_report(path, max_scans) is None
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert out == "" and len(lines) == 3
    assert lines[0] == f"error: cannot read the log: no such log: {tmp_path / 'missing.log'}"
    assert lines[1] == f"error: cannot read the log: {tmp_path}: is a folder, not a log"
    with pytest.raises(LogFormatError) as raised:
        read_log(junk)
    assert lines[2] == f"error: cannot read the log: {raised.value}"


def test_read_log_or_report_keeps_the_first_scans(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "a.log"
    log.write_text("".join(_flaser([1.0 + k, 2.0, 3.0], (0.1 * k, 0.0, 0.0), float(k)) for k in range(4)))
    whole, head = read_log_or_report(log), read_log_or_report(log, max_scans=2)
    assert whole is not None and head is not None and capsys.readouterr().err == ""
    assert len(whole) == 4 and len(head) == 2
    np.testing.assert_array_equal(head.ranges, read_log(log).ranges[:2])
    np.testing.assert_array_equal(head.timestamps, [0.0, 1.0])


def test_intel_json_pairs_odometry_with_corrected_poses(tmp_path: Path) -> None:
    scans = {
        "10.5": {"range": [1.0, 2.0], "x": 1.0, "y": 0.0, "theta": 0.1},
        "9.5": {"range": [3.0, 4.0], "x": 0.0, "y": 0.0, "theta": 0.0},
    }
    corrected = {k: {**v, "x": v["x"] + 0.01} for k, v in scans.items()}
    (tmp_path / "intel_gfs.json").write_text(json.dumps({"map": scans}))
    (tmp_path / "intel_corrected_log.json").write_text(json.dumps({"map": corrected}))
    for name in ("intel_gfs.json", "intel_corrected_log.json"):
        log = read_intel_json(tmp_path / name)
        np.testing.assert_array_equal(log.timestamps, [9.5, 10.5])
        assert log.odometry is not None and log.reference is not None
        np.testing.assert_allclose(log.reference[:, 0] - log.odometry[:, 0], 0.01)


@needs_data
def test_the_intel_logs_agree_with_each_other() -> None:
    """``intel.gfs.log`` re-based by 976052857.337 s is the corrected JSON log, scan for scan."""
    js = read_log(INTEL / "intel_gfs.json")
    carmen = read_log(INTEL / "intel.gfs.log")
    assert len(js) == len(carmen) == 910 and js.beams == 180
    np.testing.assert_allclose(carmen.timestamps, js.timestamps, atol=0.01)
    np.testing.assert_allclose(carmen.ranges, js.ranges, atol=1e-9)
    assert js.reference is not None and carmen.reference is not None and js.odometry is not None
    np.testing.assert_allclose(carmen.reference[:, :2], js.reference[:, :2], atol=1e-5)
    assert np.degrees(js.angles[0]) == pytest.approx(-90.0) and np.degrees(
        js.angles[1] - js.angles[0]
    ) == pytest.approx(1.0)
    # The raw odometry drifts from the corrected poses by metres over the run (500 m of travel).
    assert np.hypot(*(js.odometry[-1, :2] - js.reference[-1, :2])) > 1.0
    assert js.max_range == 80.0
    assert all(np.all(np.hypot(*js.points(i).T) < 80.0) for i in range(0, 910, 50))


@needs_data
def test_a_renamed_copy_of_intel_gfs_log_reads_the_same(tmp_path: Path) -> None:
    """The poses' role (NEFF lines) and the time re-base (the first FLASER line) follow the content."""
    copy = tmp_path / "intel.log"
    copy.write_bytes((INTEL / "intel.gfs.log").read_bytes())
    original, renamed = read_log(INTEL / "intel.gfs.log"), read_log(copy)
    assert original.pose_role == renamed.pose_role == "reference" and renamed.odometry is None
    assert renamed.timestamps[0] == original.timestamps[0] > 976052857.337
    np.testing.assert_array_equal(renamed.reference, original.reference)
    np.testing.assert_array_equal(renamed.timestamps, original.timestamps)


@needs_data
def test_aces_log_caps_at_50_m() -> None:
    log = read_log(DATA / "aces" / "aces-corrected.log.gz")
    assert len(log) == 440 and log.beams == 180
    assert log.max_range == 50.0
    assert log.reference is not None
    assert np.all(np.hypot(*np.diff(log.reference[:, :2], axis=0).T) < 2.0)  # scan-to-scan motion [m]


@pytest.mark.slow
@needs_data
def test_fr079_log_has_360_half_degree_beams() -> None:
    log = read_log(DATA / "fr079" / "freiburg-079-corrected.log.gz")
    assert len(log) == 4791 and log.beams == 360
    assert np.degrees(log.angles[1] - log.angles[0]) == pytest.approx(0.5)


def test_read_log_or_report_names_a_bad_reference_as_the_reference(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "a.log"
    log.write_text("".join(_flaser([1.0 + k, 2.0, 3.0], (0.1 * k, 0.0, 0.0), float(k)) for k in range(4)))
    junk = tmp_path / "reference.json"
    junk.write_text("{ not a reference")
    assert read_log_or_report(log, reference=junk) is None
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: cannot use the reference {junk} (a TUM file, ")
    assert "cannot read the log" not in err
