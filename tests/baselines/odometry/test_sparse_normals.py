"""Normals of sparse returns (coarse beams, long range) from the scan's own beam spacing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.datasets import LaserLog
from baselines.odometry.icp import Icp, relative, scan_normals
from baselines.odometry.laser_run import SPARSE_INCIDENCE, SparseNormalsIcp, run_icp, sparse_scan_normals
from tests.baselines.odometry.laser_scenes import box, cast, step


def _wall_scan(distance: float, spacing_deg: float, beams: int) -> np.ndarray:
    """Returns of a wall ``x = distance`` seen from the origin, beams ``spacing_deg`` apart around 0."""
    angles = np.radians(spacing_deg) * (np.arange(beams) - (beams - 1) / 2)
    return np.column_stack([np.full(beams, distance), distance * np.tan(angles)])


def test_far_returns_of_coarse_beams_get_the_walls_normal() -> None:
    # A wall 10 m ahead seen with 4 deg beams: returns 0.7 m apart, none within the 0.3 m gap.
    p = _wall_scan(10.0, 4.0, 9)
    fixed_normals, fixed_spread = scan_normals(p, 7, 0.3)
    assert np.all(fixed_spread == 1.0)  # no line fit: alone in its window
    np.testing.assert_allclose(
        fixed_normals, np.tile([0.0, 1.0], (9, 1))
    )  # an arbitrary axis, not the wall's
    normals, spread = sparse_scan_normals(p, 7, 0.3)
    np.testing.assert_allclose(np.abs(normals[:, 0]), 1.0, atol=1e-9)  # the wall's normal, +-x
    np.testing.assert_allclose(spread, 0.0, atol=1e-12)  # a straight line


def test_dense_returns_keep_their_normals_and_jumps_stay_apart() -> None:
    # 1 deg beams at 3 m: 5 cm apart, all within the gap: exactly scan_normals.
    dense = _wall_scan(3.0, 1.0, 31)
    for got, want in zip(sparse_scan_normals(dense), scan_normals(dense, 7, 0.3), strict=True):
        np.testing.assert_array_equal(got, want)
    # A far wall return next to near clutter: 10 m wall (4 deg beams) and one return 3 m in front of
    # it. For the wall's returns one and two beams over (4 and 8 deg of bearing), the clutter lies
    # 3.1 and 3.3 m away, beyond r d / cos(60 deg) = 1.4 and 2.8 m: their normals ignore it.
    p = _wall_scan(10.0, 4.0, 9)
    p[4] = [7.0, 0.0]
    normals, _ = sparse_scan_normals(p)
    assert 1.0 / math.cos(SPARSE_INCIDENCE) == pytest.approx(2.0)
    for i in (2, 3, 5, 6):
        assert abs(normals[i, 0]) == pytest.approx(1.0, abs=1e-9)


def test_sparse_normals_register_a_coarse_scan_pair_that_fixed_normals_get_wrong() -> None:
    """A 20 x 12 m hall seen with 45 beams of 4 deg (a quarter of a 180-beam scanner).

    Between the two scans the sensor moved 0.5 m and turned 0.05 rad. With the fixed gap the far
    walls' returns, alone in their windows, carry an arbitrary normal; fitted over the beam spacing
    they constrain the motion, and the registration comes out closer.
    """
    hall = [*box(-10.0, -6.0, 10.0, 6.0), *box(2.0, 1.0, 3.0, 2.0), (-6.0, -4.0, -4.0, -5.5)]
    angles = np.radians(-90.0 + 4.0 * np.arange(45))
    start = (-4.0, 0.5, 0.1)
    inc = (0.5, 0.05, 0.05)
    a = cast(hall, start, angles=angles, noise=0.005, seed=1)
    b = cast(hall, step(start, inc), angles=angles, noise=0.005, seed=2)
    errors = {}
    for name, icp in (("fixed", Icp()), ("sparse", SparseNormalsIcp())):
        icp.register_frame(a)
        got = icp.register_frame(b, initial_guess=(0.3, 0.0, 0.0)).increment
        errors[name] = float(np.hypot(*relative(inc, got)[:2]))
    assert errors["sparse"] < 0.01
    assert errors["sparse"] < errors["fixed"]


@pytest.mark.parametrize(("cls", "fit"), [(Icp, scan_normals), (SparseNormalsIcp, sparse_scan_normals)])
def test_every_key_of_a_local_map_carries_its_classes_normals(cls: type[Icp], fit: object) -> None:
    """Four coarse scans in the hall, a local map of three keys: the key hook fits each key's normals.

    Each key's cloud is its scan with the normals and spread of the class's fit
    (:func:`scan_normals` for :class:`Icp`, :func:`sparse_scan_normals` for
    :class:`SparseNormalsIcp`), bit for bit; the merged reference holds the last three keys, each
    moved into the last key's frame by the estimated poses (normals rotated, spread kept).
    """
    from baselines.odometry.icp import IcpConfig, rotation_2d

    hall = [*box(-10.0, -6.0, 10.0, 6.0), *box(2.0, 1.0, 3.0, 2.0)]
    angles = np.radians(-90.0 + 4.0 * np.arange(45))
    scans = [
        cast(hall, (-4.0 + 0.4 * k, 0.5, 0.1 + 0.05 * k), angles=angles, max_range=80.0) for k in range(4)
    ]
    icp = cls(IcpConfig(local_map_scans=3))
    for scan in scans:
        icp.register_frame(scan)
    assert len(icp._keys) == 3
    assert callable(fit)
    for (_, key), scan in zip(icp._keys, scans[1:], strict=True):
        normals, spread = fit(scan, 7, 0.3)
        np.testing.assert_array_equal(key.points, scan)
        np.testing.assert_array_equal(key.normals, normals)
        np.testing.assert_array_equal(key.spread, spread)
    ref = icp._reference
    assert ref is not None
    sizes = np.cumsum([0] + [len(s) for s in scans[1:]])
    for (pose, key), a, b in zip(icp._keys, sizes[:-1], sizes[1:], strict=True):
        rel = relative(icp._reference_pose, pose)
        rot = rotation_2d(rel[2])
        np.testing.assert_allclose(ref.points[a:b], key.points @ rot.T + rel[:2], atol=1e-12)
        np.testing.assert_allclose(ref.normals[a:b], key.normals @ rot.T, atol=1e-12)
        np.testing.assert_array_equal(ref.spread[a:b], key.spread)


def test_run_icp_uses_the_sparse_normals_only_when_asked() -> None:
    """Six scans 0.4 m apart in the hall with 4 deg beams, from the constant-velocity guess.

    The default run is plain :class:`Icp` (the same registrations); with the fixed gap the walls'
    returns have no usable normal and the run stays where it started, 2 m short at the end; with
    the sparse normals it follows the motion to a few centimetres (the 4 deg beams' sampling).
    """
    hall = [*box(-10.0, -6.0, 10.0, 6.0), *box(2.0, 1.0, 3.0, 2.0)]
    angles = np.radians(-90.0 + 4.0 * np.arange(45))
    poses = np.array([(-4.0 + 0.4 * k, 0.5, 0.1 + 0.02 * k) for k in range(6)])
    ranges = np.array([np.hypot(*cast(hall, tuple(p), angles=angles, max_range=80.0).T) for p in poses])
    log = LaserLog("hall", np.arange(6.0), ranges, angles, 80.0, reference=poses)
    fixed = run_icp(log)
    plain = Icp()
    want = [plain.register_frame(log.points(i)) for i in range(len(log))]
    for got, expected in zip(fixed.results, want, strict=True):
        np.testing.assert_array_equal(got.increment, expected.increment)
    sparse = run_icp(log, sparse_normals=True)
    assert np.hypot(*(fixed.poses[-1, :2] - poses[-1, :2])) > 1.5
    np.testing.assert_allclose(sparse.poses[:, :2], poses[:, :2], atol=0.1)


def test_window_points_across_no_return_beams_are_left_out() -> None:
    """A corridor 4 m wide seen with 1 deg beams and a 6 m range cap: the walls' far ends meet the
    gap of no-return beams ahead (bearings -19 to +19 deg). The end returns, 0.3 m and more apart
    along the grazed walls, are sparse; the other wall's returns lie 38 deg of bearing away, past
    the window's 3.5 beams, and stay out of their windows: each keeps its own wall's normal."""
    bearings = np.radians(np.r_[np.arange(-70, -19), np.arange(20, 71)])
    ranges = 2.0 / np.abs(np.sin(bearings))
    assert ranges.max() < 6.0
    # The corridor turned by 0.3 rad in the sensor frame, so that its normal is no coordinate axis.
    turn = 0.3
    p = np.column_stack([ranges * np.cos(bearings + turn), ranges * np.sin(bearings + turn)])
    wall_normal = np.array([-np.sin(turn), np.cos(turn)])
    _, fixed_spread = scan_normals(p, 7, 0.3)
    ends = [50, 51]  # the last return of the right wall, the first of the left one
    assert np.all(fixed_spread[ends] == 1.0)  # sparse: no line fit within the fixed gap
    normals, _ = sparse_scan_normals(p)
    np.testing.assert_allclose(np.abs(normals @ wall_normal), 1.0, atol=1e-9)  # each across its wall


def test_the_guess_gate_per_metre_admits_the_odometry_error_of_a_long_step() -> None:
    """Two scans 2 m apart in the room, the odometry 0.3 m off sideways (15 cm a metre).

    The constant gate (0.25 m) takes the correct registration for a false minimum and keeps the
    odometry; read per metre (0.5 m for a 2 m step) it keeps the registration. Steps under 1 m
    are gated as before.
    """
    from baselines.odometry.icp import IcpConfig
    from tests.baselines.odometry.laser_scenes import ROOM

    angles = np.radians(-90.0 + np.arange(181))
    poses = np.array([(-2.0, 0.0, 0.0), (0.0, 0.2, 0.05)])
    ranges = np.array([np.hypot(*cast(ROOM, tuple(p), angles=angles, max_range=80.0).T) for p in poses])
    odometry = poses + np.array([[0.0, 0.0, 0.0], [0.0, 0.3, 0.0]])
    log = LaserLog("room", np.arange(2.0), ranges, angles, 80.0, odometry=odometry, reference=poses)
    cfg = IcpConfig(guess_gate=(0.25, 0.2))
    fixed = run_icp(log, cfg)
    assert not fixed.results[1].ok
    np.testing.assert_allclose(fixed.poses[1], odometry[1], atol=1e-9)
    scaled = run_icp(log, cfg, gate_per_metre=True)
    assert scaled.results[1].ok
    np.testing.assert_allclose(scaled.poses[1], poses[1], atol=0.01)
    short = LaserLog(
        "room", np.arange(2.0), ranges, angles, 80.0, odometry=odometry * [0.4, 1, 1], reference=poses
    )
    assert [r.ok for r in run_icp(short, cfg, gate_per_metre=True).results] == [
        r.ok for r in run_icp(short, cfg).results
    ]


@pytest.mark.parametrize(
    ("truth", "odometry_error", "fixed_ok", "per_metre_ok"),
    [
        # A 2 m step whose odometry heading is 0.3 rad off: the rotation gate widens with the
        # translation too (0.2 -> 0.4 rad), so the registration is kept.
        ((0.0, 0.2, 0.05), (0.0, 0.0, 0.3), False, True),
        # A turn on the spot (1.2 rad, no translation): no widening, in either mode. Odometry 0.15 rad
        # off (12 % of the turn) is within the 0.2 rad gate; 0.3 rad off (25 %) is rejected.
        ((-2.0, 0.0, 1.2), (0.0, 0.0, 0.15), True, True),
        ((-2.0, 0.0, 1.2), (0.0, 0.0, 0.3), False, False),
    ],
)
def test_the_guess_gate_per_metre_widens_the_rotation_gate_with_the_translation_only(
    truth: tuple[float, float, float],
    odometry_error: tuple[float, float, float],
    fixed_ok: bool,
    per_metre_ok: bool,
) -> None:
    from baselines.odometry.icp import IcpConfig
    from tests.baselines.odometry.laser_scenes import ROOM

    angles = np.radians(-90.0 + np.arange(181))
    poses = np.array([(-2.0, 0.0, 0.0), truth])
    ranges = np.array([np.hypot(*cast(ROOM, tuple(p), angles=angles, max_range=80.0).T) for p in poses])
    odometry = poses + np.array([(0.0, 0.0, 0.0), odometry_error])
    log = LaserLog("room", np.arange(2.0), ranges, angles, 80.0, odometry=odometry, reference=poses)
    cfg = IcpConfig(guess_gate=(0.25, 0.2))
    for per_metre, ok in ((False, fixed_ok), (True, per_metre_ok)):
        run = run_icp(log, cfg, gate_per_metre=per_metre)
        assert run.results[1].ok == ok
        # Kept: the true motion; rejected: the odometry's.
        np.testing.assert_allclose(run.poses[1], poses[1] if ok else odometry[1], atol=0.01)
