"""``python -m baselines.slam``'s output files written all or nothing: a run that fails after it
started (its map figure) leaves every existing output as it was; one that succeeds replaces them all.

The checks before the run, shared with the odometry command, are tested in
``tests/baselines/odometry/test_command_outputs.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import read_tum_planar
from baselines.slam.__main__ import main
from tests.baselines.odometry.test_command_outputs import write_room_log


def test_a_failed_run_leaves_the_existing_outputs_byte_identical(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    log = write_room_log(tmp_path / "room.log")
    trajectory, report, figure = tmp_path / "traj.txt", tmp_path / "report.json", tmp_path / "map.png"
    before = {trajectory: b"0.0 1 2 0 0 0 0 1\n", report: b'{"kept": true}\n', figure: b"an old figure"}
    for path, content in before.items():
        path.write_bytes(content)
    argv = ["--log", str(log), "--particles", "5", "--quiet"]
    argv += ["--trajectory", str(trajectory), "--json", str(report), "--plot", str(figure)]
    # A bad output is found before the run; the others are not touched.
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--json", str(tmp_path)])
    assert exit_info.value.code == 2
    assert f"error: --json {tmp_path}: is a folder, not a file" in capsys.readouterr().err
    assert {path: path.read_bytes() for path in before} == before

    def broken(*args: object, **kwargs: object) -> Path:
        raise RuntimeError("the map failed")

    monkeypatch.setattr("baselines.slam.plotting.plot_slam", broken)
    with pytest.raises(RuntimeError, match="the map failed"):
        main(argv)
    assert {path: path.read_bytes() for path in before} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.png", "report.json", "room.log", "traj.txt"]
    monkeypatch.undo()
    assert main(argv) == 0
    times, poses = read_tum_planar(trajectory)
    np.testing.assert_allclose(times, 0.5 * np.arange(6))
    assert np.isfinite(poses).all()
    written = json.loads(report.read_text())
    assert written["scans"] == 6 and written["invalid_ranges"] == 0
    assert figure.read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.png", "report.json", "room.log", "traj.txt"]
