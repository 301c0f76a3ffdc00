"""ICP (thesis 6.2): the SVD alignment with the reflection fix, recovery of known motions in a
synthetic room, the corridor degeneracy of 6.2.1, and robustness to range noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.odometry import kernels
from baselines.odometry.icp import Icp, IcpConfig, align, make_reference, rotation_2d, svd_alignment
from tests.baselines.odometry.laser_scenes import CORRIDOR, ROOM, cast, step

START = (0.3, -0.2, 0.1)
METRICS = ["point_to_line", "point_to_point"]


@pytest.mark.parametrize("dim", [2, 3])
def test_svd_alignment_recovers_a_rigid_transform(dim: int) -> None:
    rng = np.random.default_rng(1)
    p = rng.normal(size=(40, dim))
    if dim == 2:
        r_true = rotation_2d(0.7)
    else:
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        r_true = q * np.sign(np.linalg.det(q))
    t_true = rng.normal(size=dim)
    r, t = svd_alignment(p, p @ r_true.T + t_true)
    np.testing.assert_allclose(r, r_true, atol=1e-10)
    np.testing.assert_allclose(t, t_true, atol=1e-10)


def test_svd_alignment_never_returns_a_reflection() -> None:
    """A mirrored point set: plain ``V U^T`` is a reflection (det -1); (6.51) gives the best rotation."""
    rng = np.random.default_rng(2)
    p = rng.normal(size=(30, 2)) * [2.0, 0.5]
    q = p * [1.0, -1.0]
    x, y = p - p.mean(0), q - q.mean(0)
    u, _, vt = np.linalg.svd(x.T @ y)
    assert np.linalg.det(vt.T @ u.T) == pytest.approx(-1.0)  # the case (6.51) is for
    r, t = svd_alignment(p, q)
    assert np.linalg.det(r) == pytest.approx(1.0)
    # The best rotation by brute force over the angle (translation at its optimum (6.36)).
    angles = np.linspace(-math.pi, math.pi, 20001)
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    cost = np.sum(
        (c * x[:, 0] - s * x[:, 1] - y[:, 0]) ** 2 + (s * x[:, 0] + c * x[:, 1] - y[:, 1]) ** 2, axis=1
    )
    best = angles[int(np.argmin(cost))]
    assert math.atan2(r[1, 0], r[0, 0]) == pytest.approx(best, abs=1e-3)
    np.testing.assert_allclose(t, q.mean(0) - r @ p.mean(0), atol=1e-12)


def test_svd_alignment_of_collinear_points_is_a_rotation_that_fits() -> None:
    """Collinear points: a reflection about the line fits as well; the result must be the rotation."""
    p = np.column_stack([np.linspace(-2, 2, 15), np.zeros(15)])
    q = p @ rotation_2d(0.4).T + [1.0, 2.0]
    r, t = svd_alignment(p, q)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(p @ r.T + t, q, atol=1e-9)


def test_svd_alignment_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="source and target"):
        svd_alignment(np.zeros((5, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="weights"):
        svd_alignment(np.eye(2), np.eye(2), weights=[-1.0, 1.0])


@pytest.mark.parametrize("error", METRICS)
@pytest.mark.parametrize("inc", [(0.12, -0.05, 0.03), (-0.2, 0.1, -0.08), (0.0, 0.0, 0.15)])
def test_icp_recovers_a_known_motion_in_a_room(error: str, inc: tuple[float, float, float]) -> None:
    a = cast(ROOM, START)
    b = cast(ROOM, step(START, inc))
    result = align(make_reference(a), b, (0.0, 0.0, 0.0), IcpConfig(error=error, max_iterations=60))  # type: ignore[arg-type]
    assert result.ok and result.converged
    # Point-to-point pairs sampled points, not surfaces: a bias of the order of the beam spacing
    # (1-3 cm here) shrunk by the averaging; point-to-line has none.
    np.testing.assert_allclose(result.increment, inc, atol=1e-3 if error == "point_to_line" else 5e-3)
    assert result.degenerate_direction is None
    assert np.all(np.isfinite(result.covariance))


def test_icp_on_real_sized_scans_of_180_beams() -> None:
    """180 beams over 180 deg, as the Intel and ACES logs."""
    inc = (0.15, 0.04, -0.05)
    kw = {"beams": 180, "field_of_view": math.pi * 179 / 180}
    result = align(make_reference(cast(ROOM, START, **kw)), cast(ROOM, step(START, inc), **kw))
    np.testing.assert_allclose(result.increment, inc, atol=1e-3)


def test_a_corridor_is_degenerate_along_its_walls_and_a_room_is_not() -> None:
    """Section 6.2.1: between two parallel walls the motion along them is not observable."""
    cfg = IcpConfig()
    inc = (0.3, 0.1, 0.02)
    start = (0.0, 0.2, 0.05)
    corridor = align(
        make_reference(cast(CORRIDOR, start, max_range=10.0)),
        cast(CORRIDOR, step(start, inc), max_range=10.0),
        config=cfg,
    )
    assert corridor.degenerate_direction is not None
    # In the sensor frame the corridor runs at -0.05 rad: the unobservable direction is along it.
    along = np.array([math.cos(-0.05), math.sin(-0.05), 0.0])
    assert abs(float(corridor.degenerate_direction @ along)) > 0.99
    assert corridor.conditioning is not None and corridor.conditioning.ratio < cfg.degeneracy_ratio
    # The constrained directions are still recovered: across the walls and the heading.
    across = np.array([-math.sin(-0.05), math.cos(-0.05)])
    assert float(corridor.translation @ across) == pytest.approx(float(np.array(inc[:2]) @ across), abs=1e-3)
    assert corridor.increment[2] == pytest.approx(inc[2], abs=1e-3)
    # Along the walls the estimate stays at the guess (zero) instead of wandering.
    assert abs(float(corridor.translation @ along[:2])) < 1e-3
    # The information along the corridor is (near) zero, across it large.
    info = corridor.information
    assert along @ info @ along < 1e-5 * float(np.trace(info))

    room = align(make_reference(cast(ROOM, start)), cast(ROOM, step(start, inc)), config=cfg)
    assert room.degenerate_direction is None
    assert room.conditioning is not None and room.conditioning.ratio > 10 * cfg.degeneracy_ratio


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_icp_is_robust_to_range_noise(seed: int) -> None:
    """1 cm range noise (the UTM-30LX's accuracy) and a few spurious returns cost under a centimetre."""
    inc = (0.1, -0.08, 0.04)
    a = cast(ROOM, START, noise=0.01, seed=seed)
    b = cast(ROOM, step(START, inc), noise=0.01, seed=seed + 100)
    rng = np.random.default_rng(seed)
    b[rng.choice(len(b), 20, replace=False)] *= 0.6  # returns off a passer-by
    result = align(make_reference(a), b)
    assert np.hypot(*(result.translation - inc[:2])) < 0.01
    assert abs(result.increment[2] - inc[2]) < 0.004


def test_odometry_run_follows_a_path_with_the_constant_velocity_and_yaw_guesses() -> None:
    """Steps too large for a zero guess are tracked from the constant-velocity guess and the IMU yaw."""
    inc = (0.45, 0.0, 0.0)
    icp = Icp()
    pose = (-1.5, -0.5, 0.0)
    icp.register_frame(cast(ROOM, pose))
    for _ in range(4):
        pose = step(pose, inc)
        icp.register_frame(cast(ROOM, pose), initial_guess=None)
    turn = (0.0, 0.0, 0.6)  # a fast turn: the IMU's yaw increment seeds it
    pose = step(pose, turn)
    result = icp.register_frame(cast(ROOM, pose), initial_guess=(0.0, 0.0, 0.0), yaw_increment=0.6)
    np.testing.assert_allclose(result.increment, turn, atol=1e-3)
    truth = np.array(pose) - np.array([-1.5, -0.5, 0.0])
    np.testing.assert_allclose(icp.pose, truth, atol=3e-3)


def test_local_map_and_keyframes_keep_a_standing_sensor_still() -> None:
    """Scans from the same spot with independent noise: matched to a key scan, the pose stays put."""
    icp = Icp(IcpConfig(keyframe_distance=0.1, keyframe_angle=0.05, local_map_scans=3))
    for seed in range(8):
        icp.register_frame(cast(ROOM, START, noise=0.01, seed=seed))
    assert np.hypot(*icp.pose[:2]) < 0.006
    assert len(icp._keys) == 1


def test_config_rejects_bad_settings() -> None:
    with pytest.raises(ValueError, match="error"):
        IcpConfig(error="point_to_plane")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="trim_fraction"):
        IcpConfig(trim_fraction=0.0)
    with pytest.raises(ValueError, match="points"):
        Icp().register_frame(np.zeros((5, 3)))


def test_too_few_pairs_fail_and_keep_the_guess() -> None:
    a = cast(ROOM, START)
    far = a + np.array([50.0, 0.0])
    result = align(make_reference(a), far, (0.1, 0.0, 0.0))
    assert not result.ok
    np.testing.assert_allclose(result.increment, (0.1, 0.0, 0.0))


def test_closed_form_eigenvalues_match_numpy() -> None:
    """The compiled step's trigonometric eigenvalues (``kernels._extremes``, its degeneracy test)
    against LAPACK, including near-degenerate matrices."""
    rng = np.random.default_rng(3)
    for k in range(200):
        v, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        ev = np.sort(rng.uniform(0.0, 10.0, 3))
        if k % 4 == 0:
            ev[0] = 1e-9 * ev[2]  # a corridor: one direction unconstrained
        h = (v * ev) @ v.T
        lo, hi = kernels._extremes(h[0, 0], h[0, 1], h[0, 2], h[1, 1], h[1, 2], h[2, 2])
        ref = np.linalg.eigvalsh(h)
        assert lo == pytest.approx(ref[0], abs=1e-9 * ref[2])
        assert hi == pytest.approx(ref[2], rel=1e-9)


def test_moment_matrix_hessian_equals_the_jacobian_form() -> None:
    """The compiled moments ``A^T W A`` and ``H = Q^T (A^T W A) Q`` (``kernels._moments``,
    ``kernels.conditioning``) against numpy's moments and ``J^T W J`` built per point by
    :func:`line_hessian`, and the conditioning's eigenvalues against ``numpy.linalg.eigvalsh``."""
    from baselines.odometry.icp import _line_moments, _line_terms, line_hessian

    ref = make_reference(cast(ROOM, START))
    src = np.ascontiguousarray(cast(ROOM, step(START, (0.05, 0.02, 0.03)))[::4])
    idx = ref.tree.query(src)[1]
    theta, tx, ty = 0.03, 0.05, 0.02
    c, s = np.cos(theta), np.sin(theta)
    res, w, m = _line_moments(_line_terms(ref, src, idx), (c, s, tx, ty), 10.0)
    rp = src @ rotation_2d(theta).T
    nrm = ref.normals[idx]
    moved = rp + np.array([tx, ty])
    np.testing.assert_allclose(res, np.einsum("ij,ij->i", nrm, moved - ref.points[idx]), atol=1e-12)
    np.testing.assert_allclose(w, 1.0 / (1.0 + (res / 0.1) ** 2), rtol=1e-12)
    # The compiled moments of the same pairs (every source point, its nearest reference point).
    compiled = np.full((5, 5), np.nan)
    pairs = np.arange(len(src), dtype=np.int64)
    sw, swr = kernels._moments(
        src, ref.line_data, pairs, idx.astype(np.int64), len(src), c, s, tx, ty, 10.0, compiled
    )
    np.testing.assert_allclose(compiled, m, rtol=1e-12, atol=1e-12)
    assert sw == pytest.approx(float(w.sum()), rel=1e-12)
    assert swr == pytest.approx(float(w @ res**2), rel=1e-12)
    inv_l = 0.5  # the rotation scaled by a 2 m radius
    h, eigenvalues, _, ratio = kernels.conditioning(compiled, c, s, inv_l)
    expected = line_hessian(rp, nrm, w)
    np.testing.assert_allclose(h, expected, rtol=1e-9, atol=1e-9)
    d = np.diag([1.0, 1.0, inv_l])
    want = np.linalg.eigvalsh(d @ expected @ d)
    np.testing.assert_allclose(eigenvalues, want, rtol=1e-9, atol=1e-9 * want[2])
    assert ratio == pytest.approx(want[0] / want[2], rel=1e-6)
