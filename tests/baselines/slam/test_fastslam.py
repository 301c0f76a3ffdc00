"""FastSLAM with line and corner features: its parts against closed forms, the whole on a hall."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.geometry import wrap_angles
from baselines.slam.association import jcbb_independent
from baselines.slam.fastslam import (
    FastSlam,
    FastSlamConfig,
    FeatureFrame,
    corner_motion,
    fused_motion,
    line_motion,
    lines_to_world,
)
from baselines.slam.geometry import compose, relative, to_robot_frame, to_world_frame
from tests.baselines.slam.simulation import hall_world, simulate_features

LINE_STD = (np.deg2rad(0.5), 0.01)
CORNER_STD = 0.02


def _frame(lines: np.ndarray, corners: np.ndarray) -> FeatureFrame:
    lc = np.broadcast_to(np.diag(np.square(LINE_STD)), (len(lines), 2, 2))
    cc = np.broadcast_to(np.eye(2) * CORNER_STD**2, (len(corners), 2, 2))
    return FeatureFrame(lines, lc, corners, cc)


def test_corner_motion_recovers_an_exact_rigid_motion() -> None:
    rng = np.random.default_rng(0)
    world = rng.uniform(-5.0, 5.0, (6, 2))
    a, b = np.array([0.3, -0.2, 0.4]), np.array([0.9, 0.1, 0.65])
    got = corner_motion(to_robot_frame(a, world), to_robot_frame(b, world))
    np.testing.assert_allclose(got, relative(a, b), atol=1e-12)


def test_corner_motion_equals_the_icp_svd_alignment_on_noisy_corners() -> None:
    icp = pytest.importorskip("baselines.odometry.icp")
    rng = np.random.default_rng(2)
    prev = rng.uniform(-4.0, 4.0, (5, 2))
    cur = to_robot_frame([0.2, 0.1, 0.3], prev) + rng.normal(0.0, 0.05, (5, 2))
    rot, t = icp.svd_alignment(cur, prev)
    got = corner_motion(prev, cur)
    np.testing.assert_allclose(got, [t[0], t[1], np.arctan2(rot[1, 0], rot[0, 0])], atol=1e-12)


def test_line_motion_recovers_an_exact_motion_and_refuses_parallel_lines() -> None:
    _, lines, _ = hall_world()
    a, b = np.array([1.0, 0.5, 0.2]), np.array([1.3, 0.4, 0.35])

    def observe(pose: np.ndarray) -> np.ndarray:
        al = lines[:, 0] - pose[2]
        r = lines[:, 1] - (pose[0] * np.cos(lines[:, 0]) + pose[1] * np.sin(lines[:, 0]))
        return np.stack([wrap_angles(np.where(r < 0, al + np.pi, al)), np.abs(r)], axis=1)

    # Lines 0 and 1 are perpendicular walls of the hall.
    got = line_motion(observe(a)[:2], observe(b)[:2])
    assert got is not None
    np.testing.assert_allclose(got, relative(a, b), atol=1e-12)
    assert line_motion(observe(a)[[0, 2]], observe(b)[[0, 2]]) is None  # two parallel walls


def test_fused_motion_follows_exact_features_over_a_weak_prior_and_the_prior_alone() -> None:
    _, lines, corners = hall_world()
    a, b = np.array([1.0, 0.5, 0.2]), np.array([1.3, 0.4, 0.35])

    def observe(pose: np.ndarray) -> np.ndarray:
        al = lines[:, 0] - pose[2]
        r = lines[:, 1] - (pose[0] * np.cos(lines[:, 0]) + pose[1] * np.sin(lines[:, 0]))
        return np.stack([wrap_angles(np.where(r < 0, al + np.pi, al)), np.abs(r)], axis=1)

    truth = relative(a, b)
    lc = np.broadcast_to(np.diag([1e-6, 1e-6]), (len(lines), 2, 2))
    cc = np.broadcast_to(np.eye(2) * 1e-6, (len(corners), 2, 2))
    feats = (observe(a), observe(b), lc)
    pts = (to_robot_frame(a, corners), to_robot_frame(b, corners), cc)
    got = fused_motion(truth + np.array([0.2, -0.1, 0.05]), (10.0, 1.0), feats, pts)
    np.testing.assert_allclose(got, truth, atol=1e-5)
    np.testing.assert_allclose(fused_motion(truth, (0.1, 0.1)), truth, atol=1e-12)


def test_lines_to_world_maps_points_on_the_line_and_its_jacobian() -> None:
    pose = np.array([[1.5, -0.7, 0.9]])
    line = np.array([[0.3, 2.0]])
    cov = np.array([[[1e-4, 2e-5], [2e-5, 4e-4]]])
    world, wcov = lines_to_world(pose, line, cov)
    t = np.linspace(-3, 3, 5)
    pts = line[0, 1] * np.array([np.cos(0.3), np.sin(0.3)]) + t[:, None] * np.array(
        [-np.sin(0.3), np.cos(0.3)]
    )
    wp = to_world_frame(pose[0], pts)
    np.testing.assert_allclose(
        wp @ np.array([np.cos(world[0, 0, 0]), np.sin(world[0, 0, 0])]), world[0, 0, 1]
    )
    eps = 1e-6
    jac = np.zeros((2, 2))
    for k in range(2):
        dl = line.copy()
        dl[0, k] += eps
        jac[:, k] = (lines_to_world(pose, dl, cov)[0][0, 0] - world[0, 0]) / eps
    np.testing.assert_allclose(wcov[0, 0], jac @ cov[0] @ jac.T, rtol=1e-4)


def test_vectorised_association_equals_jcbb_per_particle() -> None:
    rng = np.random.default_rng(4)
    slam = FastSlam(FastSlamConfig(particles=300))
    d = rng.chisquare(2, (300, 5, 6)) * rng.choice([0.3, 3.0, 30.0], (300, 5, 6))
    d[rng.random((300, 5, 6)) < 0.5] = np.inf
    got = slam._associate(d)
    for p in range(300):
        np.testing.assert_array_equal(got[p], jcbb_independent(d[p], 2).pairs)


def test_coarse_gate_keeps_every_triple_inside_the_new_feature_gate() -> None:
    # The dense distances of all (particle, measurement, feature) triples, computed directly.
    rng = np.random.default_rng(5)
    slam = FastSlam(FastSlamConfig(particles=40))
    for fm, angular in ((slam.lines, True), (slam.corners, False)):
        n, k = 30, 12
        fm.reserve(n)
        fm.valid[:, :n] = rng.random((40, n)) < 0.8
        fm.mean[:, :n] = rng.uniform([-np.pi, 0.0], [np.pi, 3.0], (40, n, 2))
        meas = rng.uniform([-np.pi, 0.0], [np.pi, 3.0], (40, k, 2))
        meas[:, :4] = fm.mean[:, :4] + rng.normal(0.0, 0.05, (40, 4, 2))  # some close ones
        a = rng.normal(0.0, 0.04, (40, 60, 2, 2))
        fm.cov[:] = a[:, : fm.cov.shape[1]] @ np.swapaxes(a[:, : fm.cov.shape[1]], -1, -2) + 1e-4 * np.eye(2)
        mcov = a[:, 40:52] @ np.swapaxes(a[:, 40:52], -1, -2) + 1e-4 * np.eye(2)
        v = meas[:, :, None, :] - fm.mean[:, None, :, :]
        if angular:
            v[..., 0] = wrap_angles(v[..., 0])
        z = fm.cov[:, None] + mcov[:, :, None]
        d = np.einsum("mkni,mknij,mknj->mkn", v, np.linalg.inv(z), v)
        inside = (d < slam._gate_new) & fm.valid[:, None, :]
        pm, pk, pn = slam._coarse_gate(fm, meas, mcov)
        kept = np.zeros_like(inside)
        kept[pm, pk, pn] = True
        assert inside.sum() > 20
        assert not np.any(inside & ~kept)  # nothing inside the gate is left out
        assert kept.sum() < 0.5 * fm.valid[:, None, :].repeat(k, 1).sum()  # and it does prune


def test_low_variance_resampling_gives_each_particle_floor_or_ceil_of_m_w() -> None:
    slam = FastSlam(FastSlamConfig(particles=50, seed=3))
    w = np.random.default_rng(1).dirichlet(np.ones(50))
    slam.log_weights = np.log(w)
    slam.poses = np.arange(50.0)[:, None] * np.ones(3)
    slam._history, slam._parents = [slam.poses.copy()], [np.arange(50)]
    slam._resample()
    counts = np.bincount(slam.poses[:, 0].astype(int), minlength=50)
    assert np.all(counts >= np.floor(50 * w) - 1e-9) and np.all(counts <= np.ceil(50 * w) + 1e-9)
    assert counts.sum() == 50


def test_duplicate_features_are_fused_in_information_form() -> None:
    slam = FastSlam(FastSlamConfig(particles=2))
    fm = slam.corners
    fm.reserve(3)
    cov_a, cov_b = np.diag([0.01, 0.02]), np.diag([0.03, 0.01])
    fm.mean[:, :3] = [[1.0, 1.0], [1.05, 0.98], [3.0, 0.0]]
    fm.cov[:, 0], fm.cov[:, 1], fm.cov[:, 2] = cov_a, cov_b, np.eye(2) * 0.01
    fm.valid[:, :3] = True
    fm.valid[1, 1] = False  # particle 1 has no duplicate
    assert slam.merge_duplicates() == 1
    mean, cov = slam.feature_map(0)["corners"]
    assert len(mean) == 2 and len(slam.feature_map(1)["corners"][0]) == 2
    info = np.linalg.inv(cov_a) + np.linalg.inv(cov_b)
    np.testing.assert_allclose(cov[0], np.linalg.inv(info))
    expect = np.linalg.solve(info, np.linalg.inv(cov_a) @ [1.0, 1.0] + np.linalg.inv(cov_b) @ [1.05, 0.98])
    np.testing.assert_allclose(mean[0], expect)


@pytest.mark.parametrize("motion", ["features", "odometry"])
def test_fastslam_beats_dead_reckoning_and_maps_the_hall(motion: str) -> None:
    rng = np.random.default_rng(0)
    odo_std = (0.01, 0.01, np.deg2rad(1.0))
    run = simulate_features(rng, 120, odo_std, LINE_STD, CORNER_STD)
    # With odometry as the proposal mean, the proposal's additive noise is the odometry's own.
    alpha = (0.1, np.deg2rad(0.5), 0.1, 0.01) if motion == "features" else (0.0, odo_std[2], 0.0, odo_std[0])
    # The simulated features have no model error: only a small inflation is needed.
    cfg = FastSlamConfig(
        particles=30,
        motion=motion,  # type: ignore[arg-type]
        alpha=alpha,
        line_sigma=(np.deg2rad(0.5), 0.01),
        corner_sigma=0.02,
    )
    slam = FastSlam(cfg, initial_pose=run.poses[0])
    dr = run.poses[0].copy()
    for i, (lines, corners) in enumerate(run.frames):
        odo = None if i == 0 else run.odometry[i - 1]
        if odo is not None:
            dr = compose(dr, odo)
        slam.update(_frame(lines, corners), odo)
    traj = slam.trajectory()
    err = np.linalg.norm(traj[:, :2] - run.poses[:, :2], axis=1)
    dr_err = np.linalg.norm(dr[:2] - run.poses[-1, :2])
    assert err[-1] < dr_err / 5.0, (err[-1], dr_err)
    assert err.max() < 0.1
    # Every true corner mapped once, within a few sigma (feature covariance plus pose error).
    _, _, true_corners = hall_world()
    mean, cov = slam.feature_map()["corners"]
    seen = np.unique(np.concatenate(run.corner_ids))
    assert len(mean) == len(seen)
    for m, c in zip(mean, cov, strict=True):
        e = np.min(np.linalg.norm(true_corners - m, axis=1))
        assert e < 4.0 * np.sqrt(np.max(np.linalg.eigvalsh(c)) + err.max() ** 2)


def test_bad_configuration_and_frames_are_rejected() -> None:
    with pytest.raises(ValueError, match="particles"):
        FastSlamConfig(particles=0)
    with pytest.raises(ValueError, match="motion"):
        FastSlamConfig(motion="imu")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="2 lines but 1 covariances"):
        FeatureFrame(np.zeros((2, 2)), np.zeros((1, 2, 2)))
