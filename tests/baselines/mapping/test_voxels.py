"""Voxel grid with occupancy log-odds (section 9.3.2): updates, rasterisation and IoU of scanned rooms."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy import ndimage

from baselines.mapping import (
    OrientedBox,
    VoxelGrid,
    VoxelGridConfig,
    boxes_to_voxels,
    iou,
    scan_to_world,
    scanner_rotation,
    surface_voxels,
)
from tests.baselines.mapping import room


def test_config_rejects_what_the_thesis_rules_out() -> None:
    with pytest.raises(ValueError, match="resolution"):
        VoxelGridConfig((0.0, 0.0, 0.0), (10, 10, 10), resolution=0.02)
    with pytest.raises(ValueError, match="l_miss"):
        VoxelGridConfig((0.0, 0.0, 0.0), (10, 10, 10), l_miss=0.1)
    with pytest.raises(ValueError, match="shape"):
        VoxelGridConfig((0.0, 0.0, 0.0), (10, 0, 10))


def test_covering_aligns_voxel_centres() -> None:
    cfg = VoxelGridConfig.covering((-0.2, -0.2, -2.7), (4.2, 3.2, 0.2), 0.1, align=0.05)
    grid = VoxelGrid(cfg)
    c = grid.centers(np.argwhere(np.ones(cfg.shape, dtype=bool)))
    np.testing.assert_allclose(c / 0.1, np.round(c / 0.1), atol=1e-9)
    assert c.min(axis=0) == pytest.approx([-0.2, -0.2, -2.7]) and c.max(axis=0) == pytest.approx(
        [4.2, 3.2, 0.2]
    )
    idx, inside = grid.index_of([[0.0, 0.0, 0.0], [0.049, -0.049, 0.0], [9.0, 0.0, 0.0]])
    assert (idx[0] == idx[1]).all() and inside.tolist() == [True, True, False]


def test_one_ray_hits_its_end_and_clears_its_path_with_clamping() -> None:
    grid = VoxelGrid(VoxelGridConfig((0.0, 0.0, 0.0), (30, 5, 5), resolution=0.1))
    origin, end = np.array([0.05, 0.25, 0.25]), np.array([2.55, 0.25, 0.25])
    grid.update(origin, end[None])
    lo = grid.log_odds[:, 2, 2]
    assert lo[25] == pytest.approx(0.85)
    np.testing.assert_allclose(lo[:25], -0.4)  # every voxel crossed, exactly once
    assert np.count_nonzero(grid.log_odds) == 26  # nothing off the ray
    for _ in range(20):
        grid.update(origin, end[None])
    assert lo[25] == pytest.approx(3.5) and lo[0] == pytest.approx(-2.0)
    assert grid.occupied().sum() == 1 and np.allclose(grid.occupied_points(), [[2.55, 0.25, 0.25]])
    assert grid.probability()[25, 2, 2] == pytest.approx(1.0 - 1.0 / (1.0 + math.exp(3.5)), rel=1e-6)


def test_hits_win_over_misses_of_the_same_scan() -> None:
    grid = VoxelGrid(VoxelGridConfig((0.0, 0.0, 0.0), (30, 5, 5), resolution=0.1))
    # The second beam ends at 1.05, in a voxel the first beam crosses.
    grid.update(np.array([0.05, 0.25, 0.25]), np.array([[2.55, 0.25, 0.25], [1.05, 0.25, 0.25]]))
    assert grid.log_odds[10, 2, 2] == pytest.approx(0.85) and grid.log_odds[9, 2, 2] == pytest.approx(-0.4)


def test_box_rasterisation_and_surface() -> None:
    cfg = VoxelGridConfig((0.0, 0.0, -1.0), (20, 20, 10), resolution=0.1)
    # A 0.6 x 0.4 x 0.3 m box whose faces lie between voxel centres: 6 x 4 x 3 voxels.
    solid = boxes_to_voxels([OrientedBox((1.0, 1.0), 0.6, 0.4, 0.0, -0.7, -0.4)], cfg)
    assert solid.sum() == 6 * 4 * 3
    assert surface_voxels(solid).sum() == 6 * 4 * 3 - 4 * 2 * 1  # a 1-voxel-thick shell
    # Rotated by 90 deg the footprint swaps.
    rot = boxes_to_voxels([OrientedBox((1.0, 1.0), 0.6, 0.4, math.pi / 2, -0.7, -0.4)], cfg)
    assert rot.sum() == 4 * 6 * 3 and int(np.ptp(np.argwhere(rot)[:, 0])) + 1 == 4
    assert iou(solid, solid) == 1.0 and iou(solid, rot) == pytest.approx(16 * 3 / (2 * 72 - 16 * 3))


def _scan_room(
    resolution: float, poses: list[tuple[float, float, float, float]], servo_steps: int
) -> VoxelGrid:
    cfg = VoxelGridConfig.covering(
        room.ROOM_LO - room.WALL, room.ROOM_HI + room.WALL, resolution, align=0.5 * resolution
    )
    grid = VoxelGrid(cfg)
    mount, t_bs = room.vertical_mount(), np.array([0.0, 0.0, 0.1])
    for x, y, h, yaw in poses:
        pos, euler = np.array([x, y, -h]), np.array([0.03, -0.02, yaw])
        for s in np.linspace(0.0, math.pi, servo_steps, endpoint=False):
            r_bs = scanner_rotation(mount, s)
            # Exact ranges from the analytic room (no simulator).
            _, origin, _ = scan_to_world(np.zeros(1), np.zeros(1), r_bs, t_bs, pos, euler)
            dirs, _, _ = scan_to_world(
                np.ones_like(room.ANGLES), room.ANGLES, r_bs, np.zeros(3), np.zeros(3), euler
            )
            ranges = room.cast(origin, dirs)
            pts, origin, _ = scan_to_world(ranges, room.ANGLES, r_bs, t_bs, pos, euler, max_range=30.0)
            grid.update(origin, pts)
    return grid


POSES = [(1.0, 0.8, 1.2, 0.3), (3.2, 2.3, 1.5, 2.0), (0.8, 2.4, 0.9, -1.0)]


def test_box_room_scanned_from_known_poses_matches_its_surfaces() -> None:
    grid = _scan_room(0.1, POSES, 90)
    truth = surface_voxels(boxes_to_voxels(room.solids(), grid.config))
    occ = grid.occupied()
    score = iou(occ, truth)
    precision = (occ & truth).sum() / occ.sum()
    # Every return lies on a face through voxel centres, so what is mapped is true surface
    # (precision 1 up to grazing beams that clear a surface voxel's free half). What one pose
    # cannot see is the 90 deg blind cone above the scanner (a disc of radius 1.1-1.6 m on the
    # ceiling, up to 8 m^2 of the 12 m^2 ceiling, 13 % of the 61 m^2 of surface) and the floor
    # behind the block; the three poses see each other's blind spots, and with a half-turn of
    # the servo in 2 deg steps the beams are at most 0.14 m apart at 4 m, so only voxels
    # grazed at the edges of the fan's coverage may be missed: 0.95 leaves margin for those
    # (0.99 measured).
    print(f"box room IoU {score:.3f}, precision {precision:.3f}")
    assert precision > 0.98
    assert score > 0.95


@pytest.mark.slow
def test_lab_room_map_from_the_simulator_scanner() -> None:
    import gymnasium

    import uav_envs  # noqa: F401
    from uav_envs.frames import euler_to_rotation
    from uav_envs.sensors.laser import Laser
    from uav_envs.state import VehicleState

    env = gymnasium.make("uav_envs/QuadWaypoints-v0", floor_plan="lab_room")
    env.reset(seed=0)
    world, plan = env.unwrapped.world, env.unwrapped.plan
    laser = Laser.rotating_scanner(servo_rate=math.pi / 2)
    laser.reset(np.random.default_rng(0))
    cfg = VoxelGridConfig.covering((-0.2, -0.2, -3.2), (9.2, 7.2, 0.2), 0.1, align=0.05)
    grid = VoxelGrid(cfg)
    poses = [(2.0, 1.5, 1.2), (6.5, 5.5, 1.2), (4.9, 3.5, 1.6)]
    cost = 0.0
    for x, y, h in poses:
        euler = np.array([0.02, -0.03, 0.5])
        pos = np.array([x, y, -h])
        state = VehicleState(pos, np.zeros(3), euler, np.zeros(3), euler_to_rotation(*euler))
        for t in np.arange(
            0.0, 2.0, 1.0 / 40.0
        ):  # half a servo turn (the 270 deg fan then sweeps all round) at 40 Hz
            ranges = laser.measure(laser.true_ranges(world, state, t))
            mount = laser.mount_at(t)
            t0 = time.perf_counter()
            pts, origin, _ = scan_to_world(
                ranges,
                laser.angles,
                mount.rotation,
                mount.position,
                pos,
                euler,
                laser.min_range,
                laser.max_range,
            )
            grid.update(origin, pts)
            cost += time.perf_counter() - t0
    env.close()
    boxes = [OrientedBox(s.center, s.length, s.width, s.yaw, -s.z_max, -s.z_min) for s in plan.solids]
    truth = surface_voxels(boxes_to_voxels(boxes, cfg))
    occ = grid.occupied()
    score = iou(occ, truth)
    near = ndimage.binary_dilation(truth, structure=np.ones((3, 3, 3), dtype=bool))
    precision = (occ & near).sum() / occ.sum()
    print(
        f"lab_room IoU {score:.3f}, precision within a voxel {precision:.3f}, "
        f"{cost / grid.scans * 1e3:.1f} ms a scan"
    )
    # The 1 % range noise (3-8 cm at these ranges, against 10 cm voxels) spreads a face over two
    # voxel layers in places: precision within one voxel stays near 1, the IoU near 0.7
    # (0.73 measured from five poses); three poses leave more of the far walls unseen.
    assert precision > 0.97
    assert score > 0.55
