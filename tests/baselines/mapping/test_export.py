"""PLY export: the header and the points parse back, in both encodings."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from baselines.mapping import height_colors, read_ply, write_ply


@pytest.mark.parametrize("binary", [True, False])
def test_ply_round_trip(tmp_path: Path, binary: bool) -> None:
    rng = np.random.default_rng(0)
    pts = rng.uniform(-5, 5, size=(257, 3))
    col = height_colors(-pts[:, 2])
    path = write_ply(tmp_path / "map.ply", pts, col, binary=binary, comment="lab_room\nvoxels")
    raw = path.read_bytes()
    header = raw[: raw.index(b"end_header\n")].decode("ascii").splitlines()
    fmt = "binary_little_endian" if binary else "ascii"
    assert header[:3] == ["ply", f"format {fmt} 1.0", "comment lab_room voxels"]
    assert "element vertex 257" in header
    assert header[-6:] == [
        "property float x",
        "property float y",
        "property float z",
        "property uchar red",
        "property uchar green",
        "property uchar blue",
    ]
    if binary:  # 3 float32 + 3 uint8 per vertex after the header
        assert len(raw) - raw.index(b"end_header\n") - len(b"end_header\n") == 257 * 15
    back, back_col = read_ply(path)
    np.testing.assert_allclose(back, pts, rtol=1e-6, atol=1e-5)
    assert back_col is not None and np.array_equal(back_col, col)


def test_ply_without_colour_and_z_up(tmp_path: Path) -> None:
    pts = np.array([[1.0, 2.0, -3.0]])
    back, col = read_ply(write_ply(tmp_path / "p.ply", pts, up=True))
    assert col is None and np.allclose(back, [[1.0, -2.0, 3.0]])


def test_height_colours_run_grey_green_blue() -> None:
    c = height_colors([0.0, 1.0, 2.0])
    assert c[0].tolist() == [128, 128, 128] and c[1, 1] > max(c[1, 0], c[1, 2]) and c[2, 2] > max(c[2, :2])


def test_bad_input_is_named(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="points"):
        write_ply(tmp_path / "x.ply", np.zeros((3, 2)))
    with pytest.raises(ValueError, match="colors"):
        write_ply(tmp_path / "x.ply", np.zeros((3, 3)), np.full((3, 3), 300))
    (tmp_path / "y.ply").write_bytes(b"not a ply")
    with pytest.raises(ValueError, match="not a PLY"):
        read_ply(tmp_path / "y.ply")
