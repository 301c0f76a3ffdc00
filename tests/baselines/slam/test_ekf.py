"""KF, EKF and UKF SLAM on synthetic worlds with exact ground truth."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from scipy.stats import chi2

from baselines.geometry import wrap_angles
from baselines.slam.ekf import EkfSlam, KfSlam, SlamNoise, UkfSlam
from baselines.slam.geometry import compose, rotation, to_robot_frame
from tests.baselines.slam.simulation import simulate_points

NOISE = SlamNoise(odometry_std=(0.02, 0.02, np.deg2rad(0.5)), observation_std=0.03)


def _run(filt: EkfSlam, run, known: bool = True) -> EkfSlam:
    for u, (z, ids) in zip(run.odometry, run.observations, strict=True):
        filt.predict(u)
        filt.update(z, labels=list(ids) if known else None)
    return filt


def _pose_error(filt: EkfSlam, truth: np.ndarray) -> np.ndarray:
    e = filt.pose - truth
    e[2] = wrap_angles(e[2])
    return e


def test_kf_slam_matches_filterpy_kalman_filter() -> None:
    """With the heading known the model is linear: the same steps as filterpy's KalmanFilter."""
    rng = np.random.default_rng(1)
    lm = np.array([[1.0, 1.0], [2.0, -1.0], [3.0, 0.5]])
    slam = KfSlam(noise=NOISE, association="known")
    slam.update(lm - 0.0 + rng.normal(0, 0.03, (3, 2)), labels=[0, 1, 2])
    kf = KalmanFilter(dim_x=8, dim_z=6, dim_u=2)
    kf.x, kf.P = slam.x.copy(), slam.P.copy()
    kf.F = np.eye(8)
    kf.R = np.eye(6) * NOISE.observation_std**2
    heading = 0.0
    for _ in range(10):
        u = np.array([0.1, 0.05])
        b = rotation(heading)
        kf.B = np.vstack([b, np.zeros((6, 2))])
        kf.Q = np.zeros((8, 8))
        kf.Q[:2, :2] = b @ NOISE.Q[:2, :2] @ b.T
        new_heading = heading + 0.1
        slam.predict(u, heading=new_heading)
        kf.predict(u=u)
        heading = new_heading
        rt = rotation(heading).T
        kf.H = np.hstack([np.vstack([-rt] * 3), np.kron(np.eye(3), rt)])
        z = rng.normal(0.0, 1.0, (3, 2))
        slam.update(z, labels=[0, 1, 2])
        kf.update(z.reshape(-1))
        np.testing.assert_allclose(slam.x, kf.x.reshape(-1), atol=1e-10)
        np.testing.assert_allclose(slam.P, kf.P, atol=1e-10)


def test_ekf_nees_is_consistent_over_monte_carlo_runs() -> None:
    """Short horizon, known association: the mean NEES of the pose lies in its 95 % chi-square band."""
    runs, steps = 40, 15
    nees = []
    for seed in range(runs):
        run = simulate_points(np.random.default_rng(seed), steps, NOISE.odometry_std, NOISE.observation_std)
        filt = _run(EkfSlam(noise=NOISE, association="known"), run)
        e = _pose_error(filt, run.poses[-1])
        nees.append(e @ np.linalg.solve(filt.pose_cov, e))
    lo, hi = chi2.ppf([0.025, 0.975], 3 * runs) / runs
    assert lo < np.mean(nees) < hi, (lo, np.mean(nees), hi)


@pytest.mark.parametrize("cls", [EkfSlam, UkfSlam])
def test_final_pose_and_landmarks_within_their_covariance(cls: type[EkfSlam]) -> None:
    run = simulate_points(np.random.default_rng(7), 60, NOISE.odometry_std, NOISE.observation_std)
    filt = _run(cls(noise=NOISE, association="known"), run)
    e = _pose_error(filt, run.poses[-1])
    assert e @ np.linalg.solve(filt.pose_cov, e) < chi2.ppf(0.999, 3)
    ids = np.array(filt.labels)
    for j, lab in enumerate(ids):
        d = filt.landmarks[j] - run.landmarks[lab]
        assert d @ np.linalg.solve(filt.landmark_cov(j), d) < chi2.ppf(0.9999, 2)


def test_ukf_agrees_with_ekf_when_nearly_linear() -> None:
    """Small heading noise: the two filters' estimates agree to far below their standard deviations."""
    run = simulate_points(np.random.default_rng(3), 30, NOISE.odometry_std, NOISE.observation_std)
    ekf = _run(EkfSlam(noise=NOISE, association="known"), run)
    ukf = _run(UkfSlam(noise=NOISE, association="known"), run)
    sd = np.sqrt(np.diag(ekf.pose_cov))
    assert np.all(np.abs(_pose_error(ukf, ekf.pose)) < 0.2 * sd)
    np.testing.assert_allclose(ukf.pose_cov, ekf.pose_cov, rtol=0.1, atol=1e-8)


@pytest.mark.parametrize("method", ["jcbb", "nn"])
def test_unknown_association_recovers_the_true_landmark_identities(method: str) -> None:
    run = simulate_points(np.random.default_rng(5), 60, NOISE.odometry_std, NOISE.observation_std)
    filt = EkfSlam(noise=NOISE, association=method)  # type: ignore[arg-type]
    first_id: dict[int, int] = {}
    wrong = 0
    for u, (z, ids) in zip(run.odometry, run.observations, strict=True):
        filt.predict(u)
        used = filt.update(z)
        for j, lab in zip(used, ids, strict=True):
            if j < 0:
                continue
            if first_id.setdefault(int(j), int(lab)) != lab:
                wrong += 1
    assert wrong == 0
    assert filt.n_landmarks == len(first_id) == len(set(first_id.values()))
    e = _pose_error(filt, run.poses[-1])
    assert e @ np.linalg.solve(filt.pose_cov, e) < chi2.ppf(0.999, 3)


def test_ekf_beats_dead_reckoning() -> None:
    errs, dr_errs = [], []
    for seed in range(5):
        run = simulate_points(np.random.default_rng(100 + seed), 120, NOISE.odometry_std, 0.03)
        filt = _run(EkfSlam(noise=NOISE, association="known"), run)
        dr = np.zeros(3)
        for u in run.odometry:
            dr = compose(dr, u)
        errs.append(np.linalg.norm(filt.pose[:2] - run.poses[-1, :2]))
        dr_errs.append(np.linalg.norm(dr[:2] - run.poses[-1, :2]))
    assert np.mean(errs) < 0.5 * np.mean(dr_errs)


def test_bad_input_is_rejected() -> None:
    with pytest.raises(ValueError, match="association"):
        EkfSlam(association="best")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="u must have 3"):
        EkfSlam().predict([0.1, 0.0])
    with pytest.raises(ValueError, match="one label per observation"):
        EkfSlam(association="known").update(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="odometry_std"):
        SlamNoise(odometry_std=(0.1, 0.0, 0.1))


@pytest.mark.parametrize("cls", [KfSlam, EkfSlam])
def test_sparse_prediction_blocks_equal_the_dense_h_p_ht(cls: type[EkfSlam]) -> None:
    """The blocks of ``H P H^T`` formed per landmark equal the dense product, diagonal and joint."""
    rng = np.random.default_rng(11)
    run = simulate_points(rng, 25, NOISE.odometry_std, NOISE.observation_std)
    filt = cls(noise=NOISE, association="jcbb")
    for u, (z, _) in zip(run.odometry, run.observations, strict=True):
        if isinstance(filt, KfSlam):
            filt.predict(u[:2], heading=filt.heading + u[2])
        else:
            filt.predict(u)
        filt.update(z)
    assert filt.n_landmarks >= 10
    obs = rng.normal(0.0, 2.0, (4, 2))
    innov, dense, _ = filt._all_predictions(obs)
    sub = np.array([1, 4, 7, filt.n_landmarks - 1])
    zhat, diag, joint = filt._predictions(sub)
    n = filt.n_landmarks
    np.testing.assert_allclose(obs[:, None, :] - zhat[None], innov, atol=1e-12)
    np.testing.assert_allclose(diag, dense[np.arange(n), :, np.arange(n), :], atol=1e-12)
    np.testing.assert_allclose(joint, dense[sub][:, :, sub, :], atol=1e-12)
    # JCBB over the individually compatible landmarks pairs as JCBB over all of them does.
    from baselines.slam.association import jcbb

    z = to_robot_frame(filt.pose, filt.landmarks[sub]) + rng.normal(0.0, 0.03, (len(sub), 2))
    r = np.broadcast_to(NOISE.R, (len(z), 2, 2)).copy()
    innov_z, dense_z, _ = filt._all_predictions(z)
    expected = jcbb(innov_z, dense_z, r, filt.confidence)
    got = filt.associate(z)
    np.testing.assert_array_equal(got.pairs, expected.pairs)
    assert got.distance == pytest.approx(expected.distance, rel=1e-9)
    assert got.n_pairs == len(sub)
