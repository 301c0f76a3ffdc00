"""The scoring of the wall-following sweep (``bench/wallfollow_variety.py``) against geometry."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import bench.wallfollow_variety as variety
from uav_envs.maps import FloorPlan


def room(width: float = 10.0, depth: float = 6.0, extra: dict | None = None) -> FloorPlan:
    """A closed room with inner faces x = 0 .. width, y = 0 .. depth."""
    doc = {
        "name": "room",
        "bounds": {"x": [0.2, width - 0.2], "y": [0.2, depth - 0.2], "height": [0.0, 2.8]},
        "walls": [
            {
                "points": [
                    [-0.1, -0.1],
                    [width + 0.1, -0.1],
                    [width + 0.1, depth + 0.1],
                    [-0.1, depth + 0.1],
                    [-0.1, -0.1],
                ],
                "thickness": 0.2,
                "height": 3.0,
            }
        ],
        "starts": {"default": {"position": [width / 2, depth / 2], "height": 1.0, "yaw_deg": 0}},
    }
    doc.update(extra or {})
    return FloorPlan.from_dict(doc)


def test_loop_of_a_rectangular_room_is_the_room_inset_by_the_distance() -> None:
    path, (x, y, yaw) = variety.wall_loop(room(), 1.0)
    xy = path[:, :2]
    # Every point 1.4 m from the nearest face, and the corners of the inset rectangle on it.
    d = np.minimum.reduce([xy[:, 0], 10.0 - xy[:, 0], xy[:, 1], 6.0 - xy[:, 1]])
    np.testing.assert_allclose(d, 1.4, atol=1e-9)
    for corner in ([1.4, 1.4], [8.6, 1.4], [8.6, 4.6], [1.4, 4.6]):
        assert np.min(np.hypot(*(xy - corner).T)) < 1e-9
    # Closed, starting in the middle of a long side, with the wall on the left: the left of the
    # heading (NED, z down) is (sin yaw, -cos yaw), and the nearest wall lies that way.
    np.testing.assert_allclose(xy[0], xy[-1])
    assert (x, y) == pytest.approx(tuple(xy[0]))
    assert abs(x - 5.0) < 1e-9 and y in (pytest.approx(1.4), pytest.approx(4.6))
    left = np.array([math.sin(yaw), -math.cos(yaw)])
    probe = np.array([x, y]) + 1.5 * left
    assert min(probe[0], 10 - probe[0], probe[1], 6 - probe[1]) < 0.0  # beyond the wall
    length = float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
    assert length == pytest.approx(2 * (7.2 + 3.2))


def test_loop_goes_round_a_pillar_near_the_wall_at_the_distance() -> None:
    # A 0.4 m pillar 1.0 m out from the south wall: the gap is too narrow to pass at 1.4 m, so the
    # route keeps 1.4 m from the pillar's far faces and corners.
    plan = room(
        extra={
            "pillars": [
                {"name": "p", "shape": "box", "center": [5.0, 1.2], "size": [0.4, 0.4], "height": 3.0}
            ]
        }
    )
    path, _ = variety.wall_loop(plan, 1.0, tolerance=0.001)
    xy = path[:, :2]
    dense = np.vstack([np.linspace(a, b, 20) for a, b in itertools.pairwise(xy)])
    to_pillar = np.hypot(
        np.maximum(np.abs(dense[:, 0] - 5.0) - 0.2, 0.0), np.maximum(np.abs(dense[:, 1] - 1.2) - 0.2, 0.0)
    )
    to_walls = np.minimum.reduce([dense[:, 0], 10.0 - dense[:, 0], dense[:, 1], 6.0 - dense[:, 1]])
    np.testing.assert_allclose(np.minimum(to_pillar, to_walls), 1.4, atol=2e-3)
    assert np.min(to_pillar) == pytest.approx(1.4, abs=2e-3)


def test_no_loop_where_the_set_distance_does_not_fit() -> None:
    with pytest.raises(variety.RouteError, match=r"1\.4 m"):
        variety.wall_loop(room(10.0, 2.5), 1.0)


def test_drift_of_an_odometry_in_a_turned_frame() -> None:
    yaw0 = 0.7
    s = np.linspace(0.0, 5.0, 11)
    truth = np.column_stack([2.0 + s * math.cos(yaw0), 1.0 + s * math.sin(yaw0)])
    odo = np.column_stack([s, np.zeros_like(s)])  # perfect, in its own frame
    d = variety.odometry_drift(truth, yaw0, odo)
    assert d["final_m"] == pytest.approx(0.0, abs=1e-12) and d["flown_m"] == pytest.approx(5.0)
    odo[:, 1] = 0.1 * s  # 0.1 m per metre across the track
    d = variety.odometry_drift(truth, yaw0, odo)
    assert d["final_m"] == pytest.approx(0.5) and d["per_metre"] == pytest.approx(0.1)


def test_score_counts_the_crash_time_and_the_clearance_error() -> None:
    t = np.arange(0.0, 10.0, 0.5)
    xy = np.column_stack([t, np.full_like(t, 1.5)])
    walls = np.array([[[-5.0, 0.0], [20.0, 0.0]]])
    r = variety.score_run(t, xy, walls, np.empty((0, 3)), np.full(t.shape, 1.5), collided=True)
    assert r["wall_rms_m"] == pytest.approx(0.1) and r["clear_rms_m"] == pytest.approx(0.1)
    assert r["flown_s"] == pytest.approx(9.5) and r["collision"] == 1.0


def test_route_rms_is_the_distance_from_the_path_after_the_settling() -> None:
    import shapely

    route = shapely.LineString([(0.0, 0.0), (10.0, 0.0), (10.0, 5.0)])
    t = np.arange(0.0, 10.0, 0.5)
    # 0.3 m beside the first leg after 5 s, 2 m off before (left out), then 0.4 m off the second.
    xy = np.column_stack([t, np.where(t < 5.0, 2.0, 0.3)])
    xy[t >= 8.0] = [10.4, 2.0]
    late = t >= 5.0
    want = math.sqrt(np.mean(np.where(t[late] >= 8.0, 0.4, 0.3) ** 2))
    assert variety.route_rms(t, xy, route) == pytest.approx(want, abs=1e-12)
    assert math.isnan(variety.route_rms(t[:3], xy[:3], route))
