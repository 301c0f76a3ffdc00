"""TUM trajectory files: written here, read back by evo's own reader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from baselines.datasets import read_tum_planar, write_tum


def test_tum_file_round_trips_through_evo(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.1, 0.3, 20)) + 976052857.0
    poses = np.column_stack([rng.normal(size=20), rng.normal(size=20), rng.uniform(-3.1, 3.1, 20)])
    path = write_tum(tmp_path / "sub" / "traj.txt", t, poses)
    assert len(path.read_text().splitlines()) == 20
    tt, back = read_tum_planar(path)
    np.testing.assert_allclose(tt, t, atol=1e-6)
    np.testing.assert_allclose(back, poses, atol=1e-7)
    file_interface = pytest.importorskip("evo.tools.file_interface")
    traj = file_interface.read_tum_trajectory_file(str(path))
    np.testing.assert_allclose(traj.positions_xyz[:, :2], poses[:, :2], atol=1e-7)
    yaw = traj.get_orientations_euler()[:, 2]  # evo's own quaternion-to-Euler conversion
    np.testing.assert_allclose(np.angle(np.exp(1j * (yaw - poses[:, 2]))), 0.0, atol=1e-7)


def test_tum_writer_checks_shapes(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="poses must be"):
        write_tum(tmp_path / "x.txt", [0.0, 1.0], np.zeros((3, 3)))
