"""Occupancy grid from exact scans of a rectangular room."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.slam.occupancy import OccupancyGrid, render_occupancy


def _room_ranges(pose: np.ndarray, angles: np.ndarray, half: tuple[float, float]) -> np.ndarray:
    """Exact ranges from inside the room ``|x| <= half[0]``, ``|y| <= half[1]``."""
    d = np.stack([np.cos(angles + pose[2]), np.sin(angles + pose[2])], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(d[:, 0] != 0, (np.sign(d[:, 0]) * half[0] - pose[0]) / d[:, 0], np.inf)
        ty = np.where(d[:, 1] != 0, (np.sign(d[:, 1]) * half[1] - pose[1]) / d[:, 1], np.inf)
    return np.minimum(tx, ty)


def test_room_walls_are_occupied_inside_free_outside_unknown() -> None:
    half = (4.0, 3.0)
    angles = np.deg2rad(np.arange(-180.0, 180.0, 1.0))
    poses = np.array([[0.0, 0.0, 0.0], [1.5, 1.0, 0.7], [-2.0, -1.0, 2.0], [2.5, -1.5, -1.0]])
    ranges = np.array([_room_ranges(p, angles, half) for p in poses])
    grid = render_occupancy(poses, ranges, angles, max_range=30.0, resolution=0.1)
    prob = grid.probability
    # Points on two walls: the cells the returns end in.
    t = np.linspace(-0.9, 0.9, 60)
    walls = np.vstack(
        [
            np.stack([t * half[0], np.full_like(t, half[1])], axis=1),
            np.stack([np.full_like(t, half[0]), t * half[1]], axis=1),
        ]
    )
    i, j = grid.cell(walls)
    assert np.mean(prob[i, j] > 0.5) > 0.95
    inner = np.stack(np.meshgrid(np.linspace(-3.5, 3.5, 15), np.linspace(-2.5, 2.5, 11)), -1).reshape(-1, 2)
    i, j = grid.cell(inner)
    assert np.all(prob[i, j] < 0.5)
    i, j = grid.cell(np.array([[-4.6, 0.0], [0.0, 3.6]]))  # outside the walls: never seen
    np.testing.assert_allclose(prob[i, j], 0.5)


def test_log_odds_accumulate_and_clamp() -> None:
    grid = OccupancyGrid((-1.0, -1.0), (20, 40), resolution=0.1, clamp=2.0)
    for _ in range(10):
        grid.integrate([0.0, 0.0, 0.0], [2.0], [0.0], max_range=30.0)
    i, j = grid.cell(np.array([[2.0, 0.0], [1.0, 0.0]]))
    assert grid.log_odds[i[0], j[0]] == pytest.approx(2.0)
    assert grid.log_odds[i[1], j[1]] == pytest.approx(-2.0)


def test_no_return_beams_change_nothing_and_bad_input_is_rejected() -> None:
    grid = OccupancyGrid((-1.0, -1.0), (20, 20), resolution=0.1)
    grid.integrate([0.0, 0.0, 0.0], [30.0, 0.0, np.inf], [0.0, 0.5, 1.0], max_range=30.0)
    assert not grid.log_odds.any()
    with pytest.raises(ValueError, match="same shape"):
        grid.integrate([0.0, 0.0, 0.0], [1.0, 2.0], [0.0], max_range=30.0)
    with pytest.raises(ValueError, match="resolution"):
        OccupancyGrid((0.0, 0.0), (2, 2), resolution=0.0)
