"""The log commands' output files: checked before the log is read, written all or nothing.

``python -m baselines.odometry`` and ``python -m baselines.slam`` exit with an argparse error
(status 2) naming the option and the path for an output they cannot write, before reading the
log; and a run that fails after it started replaces none of the files that were there.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import read_tum_planar
from baselines.odometry.__main__ import main
from baselines.slam.__main__ import main as slam_main
from tests.baselines.odometry.laser_scenes import ROOM, cast

COMMANDS: dict[str, Callable[[list[str] | None], int]] = {
    "python -m baselines.odometry": main,
    "python -m baselines.slam": slam_main,
}


def write_room_log(path: Path, scans: int = 6) -> Path:
    """A raw FLASER log of ``scans`` scans in the test room, 0.1 m apart, 181 beams 1 deg apart."""
    angles = np.radians(-90.0 + np.arange(181))
    lines = []
    for k in range(scans):
        pose = (-2.0 + 0.1 * k, 0.3, 0.01 * k)
        pts = cast(ROOM, pose, angles=angles, max_range=30.0)
        ranges = " ".join(f"{r:.4f}" for r in np.hypot(pts[:, 0], pts[:, 1]))
        xyt = " ".join(f"{v:.6f}" for v in pose)
        lines.append(f"FLASER 181 {ranges} {xyt} {xyt} {0.5 * k:.3f} host {0.5 * k:.3f}\n")
    path.write_text("".join(lines))
    return path


def _bad_outputs(tmp_path: Path) -> list[tuple[list[str], str]]:
    """Output options no run can write, with the error each must give (after ``error: ``)."""
    folder = tmp_path / "a folder"
    folder.mkdir()
    a_file = tmp_path / "file.txt"
    a_file.write_text("not a folder\n")
    twice = str(tmp_path / "out.txt")
    return [
        (
            ["--plot", str(tmp_path / "map.xyz")],
            f"--plot {tmp_path / 'map.xyz'}: unsupported file type '.xyz'",
        ),
        (["--plot", str(tmp_path / "map")], f"--plot {tmp_path / 'map'}: unsupported file type '(none)'"),
        (["--trajectory", str(folder)], f"--trajectory {folder}: is a folder, not a file"),
        (["--trajectory", str(a_file / "t.txt")], f"--trajectory {a_file / 't.txt'}: cannot write there"),
        (["--json", str(a_file / "r.json")], f"--json {a_file / 'r.json'}: cannot write there"),
        (["--trajectory", twice, "--json", twice], f"--json {twice}: the same file as --trajectory"),
    ]


@pytest.mark.parametrize("prog", sorted(COMMANDS))
def test_an_output_that_cannot_be_written_exits_2_naming_it_before_the_log_is_read(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], prog: str
) -> None:
    missing = tmp_path / "missing.log"  # never read: the outputs are checked first
    for options, message in _bad_outputs(tmp_path):
        with pytest.raises(SystemExit) as exit_info:
            COMMANDS[prog](["--log", str(missing), *options, "--quiet"])
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        errors = [line for line in err.splitlines() if "error:" in line]
        assert err.startswith("usage: ") and errors == [errors[0]]
        assert errors[0].startswith(f"{prog}: error: {message}"), (options, errors[0])
    # A figure ending of matplotlib's other than PNG is fine (the log's error comes next).
    assert COMMANDS[prog](["--log", str(missing), "--plot", str(tmp_path / "map.pdf"), "--quiet"]) == 2
    assert "cannot read the log: no such log" in capsys.readouterr().err
    assert not (tmp_path / "map.pdf").exists()


def test_a_failed_run_leaves_the_existing_outputs_byte_identical(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    log = write_room_log(tmp_path / "room.log")
    trajectory, report, figure = tmp_path / "traj.txt", tmp_path / "report.json", tmp_path / "path.png"
    before = {trajectory: b"0.0 1 2 0 0 0 0 1\n", report: b'{"kept": true}\n'}
    for path, content in before.items():
        path.write_bytes(content)
    argv = ["--log", str(log), "--trajectory", str(trajectory), "--json", str(report), "--quiet"]
    # A bad --plot, caught before the run ...
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--plot", str(tmp_path / "path.xyz")])
    assert exit_info.value.code == 2 and "--plot" in capsys.readouterr().err
    assert {path: path.read_bytes() for path in before} == before

    # ... and a figure that fails to draw after the run, when the trajectory is already written.
    def broken(*args: object, **kwargs: object) -> Path:
        raise RuntimeError("the figure failed")

    monkeypatch.setattr("baselines.odometry.plotting.plot_odometry", broken)
    with pytest.raises(RuntimeError, match="the figure failed"):
        main([*argv, "--plot", str(figure)])
    assert {path: path.read_bytes() for path in before} == before
    assert not figure.exists() and sorted(p.name for p in tmp_path.iterdir()) == [
        "report.json",
        "room.log",
        "traj.txt",
    ]
    # A run that succeeds replaces all three, and leaves no temporary file.
    monkeypatch.undo()
    assert main([*argv, "--plot", str(figure)]) == 0
    times, poses = read_tum_planar(trajectory)
    np.testing.assert_allclose(times, 0.5 * np.arange(6))
    np.testing.assert_allclose(poses[-1], [0.5, 0.0, 0.05], atol=0.02)  # from the first pose, at 0
    assert '"scans": 6' in report.read_text() and figure.read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["path.png", "report.json", "room.log", "traj.txt"]
