"""FastSlamConfig.pose_correction: the proposal corrected by each particle's map (FastSLAM 2.0).

One corner mapped from the first scan, a translation-only second step: the pose posterior is the
linear-Gaussian one, ``mu_p + Sigma_p (Sigma_p + Z)^-1 (x_obs - mu_p)``, with ``x_obs`` the position
at which the second measurement lands on the mapped corner and ``Z`` the corner's covariance plus
the measurement's. The corrected proposal draws from it exactly (so the weights stay equal); the
plain proposal reaches the same weighted mean only through its weights.
"""

from __future__ import annotations

import numpy as np

from baselines.slam.fastslam import FastSlam, FastSlamConfig, FeatureFrame

CORNER_STD = 0.02  # measured corner covariance, per coordinate [m]
STEP_STD = 0.04  # additive translation noise of the proposal (alpha_4) [m]


def _config(correct: bool, particles: int = 4000) -> FastSlamConfig:
    return FastSlamConfig(
        particles=particles,
        motion="odometry",
        alpha=(0.0, 1e-7, 0.0, STEP_STD),
        corner_sigma=0.01,
        confidence=0.99999,  # a wide gate: every particle pairs, the likelihood stays Gaussian
        merge_every=0,
        prune_after=0,
        resample_fraction=1e-9,
        pose_correction=correct,
        seed=4,
    )


def _frame(corner: tuple[float, float]) -> FeatureFrame:
    return FeatureFrame(corners=np.array([corner]), corner_cov=np.eye(2)[None] * CORNER_STD**2)


def _run(correct: bool) -> tuple[FastSlam, np.ndarray, np.ndarray]:
    """The filter after two scans; the analytic posterior mean and covariance of the position."""
    slam = FastSlam(_config(correct))
    landmark = np.array([3.0, 1.0])
    slam.update(_frame((3.0, 1.0)))  # mapped from the origin
    true_step, odometry = np.array([0.8, 0.1]), np.array([0.83, 0.08, 0.0])  # odometry 3.6 cm off
    slam.update(_frame(tuple(landmark - true_step)), odometry)
    inflated = CORNER_STD**2 + slam.config.corner_sigma**2
    z = 2.0 * inflated * np.eye(2)  # the mapped corner's covariance plus the measurement's
    prior = STEP_STD**2 * np.eye(2)
    mean = odometry[:2] + prior @ np.linalg.solve(prior + z, true_step - odometry[:2])
    cov = prior - prior @ np.linalg.solve(prior + z, prior)
    return slam, mean, cov


def _weighted(slam: FastSlam) -> tuple[np.ndarray, float]:
    w = np.exp(slam.log_weights)
    return w @ slam.poses[:, :2], float(1.0 / np.sum(w * w))


def test_the_corrected_proposal_draws_from_the_analytic_posterior() -> None:
    slam, mean, cov = _run(correct=True)
    drawn = slam.poses[:, :2]
    np.testing.assert_allclose(drawn.mean(axis=0), mean, atol=3e-3)
    np.testing.assert_allclose(np.cov(drawn.T), cov, atol=0.15 * cov[0, 0])
    # An exact draw from the posterior leaves the weights equal.
    _, ess = _weighted(slam)
    assert ess > 0.99 * slam.config.particles


def test_plain_and_corrected_proposals_agree_on_the_weighted_mean() -> None:
    plain, mean, cov = _run(correct=False)
    corrected, _, _ = _run(correct=True)
    m_plain, ess_plain = _weighted(plain)
    m_corr, _ = _weighted(corrected)
    # The plain draws spread with the step noise, and only the weights pull them to the posterior.
    assert np.std(plain.poses[:, 0]) > 1.4 * np.sqrt(cov[0, 0])
    assert ess_plain < 0.8 * plain.config.particles
    np.testing.assert_allclose(m_plain, mean, atol=4e-3)
    np.testing.assert_allclose(m_corr, mean, atol=3e-3)


def test_without_map_features_the_correction_is_the_plain_proposal() -> None:
    slam = FastSlam(_config(correct=True, particles=3000))
    slam.update(FeatureFrame())  # nothing mapped
    before = slam.log_weights.copy()
    slam.update(FeatureFrame(), np.array([0.5, 0.0, 0.0]))
    np.testing.assert_allclose(slam.log_weights, before, atol=1e-9)
    assert abs(slam.poses[:, 0].mean() - 0.5) < 4e-3
    assert abs(np.std(slam.poses[:, 0]) - STEP_STD) < 0.05 * STEP_STD
