"""Scanner -> body -> world transforms (9.10)-(9.16) against hand-computed rotations and the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.mapping import (
    axis_rotation,
    body_to_world,
    euler_matrix,
    polar_to_scanner,
    scan_to_world,
    scanner_rotation,
    scanner_to_body,
)
from uav_envs.frames import euler_to_rotation


def test_euler_matrix_is_eq_4_1_of_the_simulator() -> None:
    rng = np.random.default_rng(0)
    for roll, pitch, yaw in rng.uniform(-3, 3, size=(20, 3)):
        np.testing.assert_allclose(
            euler_matrix(roll, pitch, yaw), euler_to_rotation(roll, pitch, yaw), atol=1e-15
        )


def test_hand_computed_rotations() -> None:
    # Yaw 90 deg: body forward is east, body right is south.
    r = euler_matrix(0.0, 0.0, math.pi / 2)
    np.testing.assert_allclose(r @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(r @ [0, 1, 0], [-1, 0, 0], atol=1e-15)
    # Pitch 90 deg (nose up): body forward points up (-z).
    np.testing.assert_allclose(euler_matrix(0.0, math.pi / 2, 0.0) @ [1, 0, 0], [0, 0, -1], atol=1e-15)
    # Roll 90 deg (right wing down): body right points down.
    np.testing.assert_allclose(euler_matrix(math.pi / 2, 0.0, 0.0) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    # Rodrigues about z by 90 deg equals yaw by 90 deg.
    np.testing.assert_allclose(axis_rotation((0, 0, 2), math.pi / 2), r, atol=1e-15)


def test_polar_and_rigid_steps() -> None:
    p = polar_to_scanner([2.0, 1.0], [0.0, math.pi / 2], h_scanner=0.05)
    np.testing.assert_allclose(p, [[2.0, 0.0, -0.05], [0.0, 1.0, -0.05]], atol=1e-15)
    # A vertical mount (scanner x down, y forward) on a servo yawed 90 deg: the beam at
    # angle +90 deg (scanner y, body forward at servo 0) points to the body right.
    mount = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    r_bs = scanner_rotation(mount, math.pi / 2)
    b = scanner_to_body([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]], r_bs, [0.0, 0.0, 0.1])
    np.testing.assert_allclose(b, [[0.0, 1.0, 0.1], [0.0, 0.0, 1.1]], atol=1e-15)
    # Then a vehicle at (1, 2, -3) yawed 90 deg: body right is south.
    g = body_to_world(b, euler_matrix(0.0, 0.0, math.pi / 2), [1.0, 2.0, -3.0])
    np.testing.assert_allclose(g, [[0.0, 2.0, -2.9], [1.0, 2.0, -1.9]], atol=1e-15)


def test_scan_to_world_composes_the_steps_and_drops_no_returns() -> None:
    rng = np.random.default_rng(1)
    angles = np.linspace(-2.0, 2.0, 50)
    ranges = rng.uniform(0.5, 5.0, 50)
    ranges[[3, 7]] = 0.0
    ranges[9] = 40.0
    mount = euler_matrix(0.3, -0.2, 1.0)
    r_bs, t_bs, pos, eul = (
        scanner_rotation(mount, 0.7),
        np.array([0.1, -0.05, 0.1]),
        np.array([1, 2, -1.0]),
        [0.05, -0.1, 2.0],
    )
    pts, origin, ok = scan_to_world(ranges, angles, r_bs, t_bs, pos, eul, max_range=30.0)
    assert ok.sum() == 47 and not ok[[3, 7, 9]].any()
    steps = body_to_world(
        scanner_to_body(polar_to_scanner(ranges, angles), r_bs, t_bs), euler_matrix(*eul), pos
    )
    np.testing.assert_allclose(pts, steps[ok], atol=1e-12)
    np.testing.assert_allclose(origin, body_to_world(t_bs[None], euler_matrix(*eul), pos)[0], atol=1e-12)


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match="rotation"):
        scanner_to_body(np.zeros((2, 3)), np.diag([1.0, 1.0, -1.0]), np.zeros(3))
    with pytest.raises(ValueError, match="shape"):
        body_to_world(np.zeros((2, 2)), np.eye(3), np.zeros(3))
    with pytest.raises(ValueError, match="same length"):
        polar_to_scanner([1.0, 2.0], [0.0])
    with pytest.raises(ValueError, match="euler"):
        scan_to_world([1.0], [0.0], np.eye(3), np.zeros(3), np.zeros(3), [0.0, math.nan, 0.0])


def _box_surface_distance(points: np.ndarray, solids: list) -> np.ndarray:
    """Distance from each NED point to the nearest face of any plan box [m]."""
    best = np.full(len(points), np.inf)
    for s in solids:
        c, sn = math.cos(s.yaw), math.sin(s.yaw)
        dx, dy = points[:, 0] - s.center[0], points[:, 1] - s.center[1]
        local = np.column_stack(
            [c * dx + sn * dy, -sn * dx + c * dy, -points[:, 2] - 0.5 * (s.z_min + s.z_max)]
        )
        half = np.array([0.5 * s.length, 0.5 * s.width, 0.5 * (s.z_max - s.z_min)])
        q = np.abs(local) - half
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(np.max(q, axis=1), 0.0)
        best = np.minimum(best, np.abs(outside + inside))
    return best


@pytest.mark.slow
def test_simulator_rotating_scanner_points_land_on_the_plan_faces() -> None:
    import gymnasium

    import uav_envs  # noqa: F401
    from uav_envs.maps.geometry import Box
    from uav_envs.sensors.laser import Laser
    from uav_envs.state import VehicleState

    env = gymnasium.make("uav_envs/QuadWaypoints-v0", floor_plan="lab_room", noise=False)
    env.reset(seed=0)
    world = env.unwrapped.world
    plan = env.unwrapped.plan
    assert all(isinstance(s, Box) for s in plan.solids)
    laser = Laser.rotating_scanner(noise_scale=0.0)
    n_points = 0
    for t, (x, y, h), euler in [
        (0.0, (2.0, 1.5, 1.2), (0.05, -0.03, 0.4)),
        (0.37, (4.2, 2.6, 1.4), (-0.04, 0.06, -2.0)),
        (1.1, (7.0, 5.5, 0.9), (0.0, 0.1, 3.0)),
    ]:
        pos = np.array([x, y, -h])
        state = VehicleState(pos, np.zeros(3), np.array(euler), np.zeros(3), euler_to_rotation(*euler))
        ranges = laser.true_ranges(world, state, t)
        mount = laser.mount_at(t)
        pts, origin, ok = scan_to_world(
            ranges, laser.angles, mount.rotation, mount.position, pos, euler, max_range=laser.max_range
        )
        sim_origin, dirs = laser.rays(state, t)
        np.testing.assert_allclose(origin, sim_origin, atol=1e-12)
        np.testing.assert_allclose(pts, sim_origin + dirs[ok] * ranges[ok, None], atol=1e-9)
        # Independent of the simulator's rays: every return lies on a face of one of the plan's boxes.
        assert np.max(_box_surface_distance(pts, list(plan.solids))) < 1e-4
        n_points += len(pts)
    env.close()
    assert n_points > 2000
