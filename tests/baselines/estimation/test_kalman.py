"""NED Kalman filter (section 6.1.4, (6.23)-(6.31)) on simulated constant-acceleration flights."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

from baselines.estimation.kalman import (
    KalmanConfig,
    KalmanError,
    NedKalmanFilter,
    ned_acceleration,
    nees,
    nees_bounds,
)
from uav_envs.frames import GRAVITY, euler_to_rotation

DT = 0.02  # the thesis's 50 Hz filter
ACCEL = np.array([0.3, -0.2, 0.05])  # true constant NED acceleration [m/s^2]
V0 = np.array([0.2, 0.1, 0.0])
P0 = np.array([1.0, 2.0, -1.5])
SIGMA_A, SIGMA_H, SIGMA_V = 0.15, 0.05, 0.05


def truth(t: float) -> np.ndarray:
    return np.concatenate([P0 + V0 * t + 0.5 * ACCEL * t * t, V0 + ACCEL * t])


def fly(
    rng: np.random.Generator, steps: int, config: KalmanConfig, r_scale: float = 1.0
) -> tuple[NedKalmanFilter, np.ndarray, list[float]]:
    """Run the filter: IMU at 50 Hz, height at 25 Hz, horizontal VO velocity at 10 Hz (the thesis's y).

    The simulated noise has the standard deviations of the module constants; the filter is told
    ``config.accel_sigma`` for the IMU and ``r_scale`` times the true figures for the measurements.
    """
    p_sigma, v_sigma = 0.3, 0.2
    x0 = truth(0.0) + np.concatenate([rng.normal(0, p_sigma, 3), rng.normal(0, v_sigma, 3)])
    kf = NedKalmanFilter(
        KalmanConfig(
            accel_sigma=config.accel_sigma, position_sigma=p_sigma, velocity_sigma=v_sigma, gate=config.gate
        ),
        x0=x0,
    )
    errors = []
    for k in range(1, steps + 1):
        kf.predict(ACCEL + rng.normal(0.0, SIGMA_A, 3), DT)
        x = truth(k * DT)
        height = -x[2] + rng.normal(0.0, SIGMA_H) if k % 2 == 0 else None
        kf.update_height(height, r_scale * SIGMA_H)
        vo = x[3:5] + rng.normal(0.0, SIGMA_V, 2) if k % 5 == 0 else None
        kf.update_velocity(vo, r_scale * SIGMA_V, axes=(0, 1))
        errors.append(float(np.linalg.norm(kf.x[3:6] - x[3:6])))
    return kf, truth(steps * DT), errors


def test_matrices_are_the_thesis_double_integrator() -> None:
    kf = NedKalmanFilter(KalmanConfig(accel_sigma=(0.1, 0.2, 0.3)))
    kf.predict([0.0, 0.0, 0.0], 0.02)
    # The numbers printed under (6.31) for the 50 Hz loop.
    np.testing.assert_allclose(kf.F[0:3, 3:6], 0.02 * np.eye(3))
    np.testing.assert_allclose(kf.B[0:3], 0.0002 * np.eye(3))  # dt^2 / 2 (the thesis prints 0.005)
    np.testing.assert_allclose(kf.B[3:6], 0.02 * np.eye(3))
    np.testing.assert_allclose(kf.Q, np.diag([0.01, 0.04, 0.09]))


def test_prediction_integrates_a_constant_acceleration_exactly() -> None:
    kf = NedKalmanFilter(x0=truth(0.0))
    for _ in range(100):
        kf.predict(ACCEL, DT)
    np.testing.assert_allclose(kf.x, truth(100 * DT), atol=1e-12)
    # P grows as the propagated input noise: the velocity variance by n dt^2 sigma^2 per axis.
    assert kf.P[3, 3] == pytest.approx(1.0 + 100 * DT**2 * 0.2**2)


def test_noisy_flight_stays_within_three_sigma() -> None:
    rng = np.random.default_rng(4)
    kf, x_true, errors = fly(rng, 500, KalmanConfig(accel_sigma=SIGMA_A))
    err = kf.x - x_true
    sigma = np.sqrt(np.diag(kf.P))
    assert np.all(np.abs(err) < 3.0 * sigma)
    # Height and horizontal velocity are measured: the estimate is much better than the initial spread.
    assert sigma[2] < 0.03 and np.all(sigma[3:5] < 0.05)
    assert np.mean(errors[-100:]) < 0.1


def monte_carlo_nees(config: KalmanConfig, runs: int = 50, steps: int = 100, r_scale: float = 1.0) -> float:
    rng = np.random.default_rng(11)
    values = []
    for _ in range(runs):
        kf, x_true, _ = fly(rng, steps, config, r_scale)
        values.append(nees(x_true, kf.x, kf.P))
    return float(np.mean(values))


@pytest.mark.slow
def test_monte_carlo_nees_is_consistent_and_detects_a_wrong_q_or_r() -> None:
    lo, hi = nees_bounds(6, runs=50)
    good = monte_carlo_nees(KalmanConfig(accel_sigma=SIGMA_A))
    assert lo < good < hi
    lo20, hi20 = nees_bounds(6, runs=20)
    # A filter that trusts the IMU 5 times too much (Q too small) is overconfident ...
    assert monte_carlo_nees(KalmanConfig(accel_sigma=SIGMA_A / 5.0), runs=20) > hi20
    # ... as is one that trusts the height and VO 5 times too much (R too small) ...
    assert monte_carlo_nees(KalmanConfig(accel_sigma=SIGMA_A), runs=20, r_scale=0.2) > hi20
    # ... and one that distrusts them 5 times too much is underconfident.
    assert monte_carlo_nees(KalmanConfig(accel_sigma=SIGMA_A), runs=20, r_scale=5.0) < lo20


def test_nees_bounds_are_the_chi_square_quantiles() -> None:
    assert nees_bounds(6, 1) == pytest.approx((chi2.ppf(0.025, 6), chi2.ppf(0.975, 6)))
    lo, hi = nees_bounds(6, 50)
    assert lo == pytest.approx(chi2.ppf(0.025, 300) / 50) and hi == pytest.approx(chi2.ppf(0.975, 300) / 50)
    assert lo < 6.0 < hi
    assert nees([1.0, 2.0], [0.0, 0.0], np.diag([1.0, 4.0])) == pytest.approx(2.0)


def test_projection_update_leaves_the_unobserved_direction_alone() -> None:
    kf = NedKalmanFilter(KalmanConfig(position_sigma=1.0))
    wall_normal = np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)
    along = np.array([-1.0, 1.0, 0.0]) / np.sqrt(2.0)
    assert kf.update_projection(wall_normal, [0.7], 0.01)
    p = kf.position
    assert float(p @ wall_normal) == pytest.approx(0.7, abs=1e-3)
    assert float(p @ along) == pytest.approx(0.0, abs=1e-12)
    assert float(along @ kf.P[0:3, 0:3] @ along) == pytest.approx(1.0)
    assert float(wall_normal @ kf.P[0:3, 0:3] @ wall_normal) < 2e-4
    # Velocity across a corridor.
    assert kf.update_projection([[0.0, 1.0, 0.0]], [0.3], 0.01, quantity="velocity")
    assert kf.velocity[1] == pytest.approx(0.3, abs=1e-3) and kf.velocity[0] == 0.0


def test_missing_samples_are_no_ops() -> None:
    kf = NedKalmanFilter()
    kf.predict(None, DT)
    x, p = kf.x, kf.P.copy()
    assert not kf.update_height(None, 0.1)
    assert not kf.update_velocity(None, 0.1)
    assert not kf.update_velocity([np.nan, np.nan, np.nan], 0.1)  # an invalid VO frame
    assert not kf.update_position(None, 0.1)
    assert not kf.update_projection([1.0, 0.0, 0.0], None, 0.1)
    np.testing.assert_array_equal(kf.x, x)
    np.testing.assert_array_equal(kf.P, p)


def test_gate_rejects_an_outlier() -> None:
    kf = NedKalmanFilter(KalmanConfig(velocity_sigma=0.1, gate=0.999))
    assert not kf.update_velocity([5.0, 0.0, 0.0], 0.05)
    assert kf.last_nis > chi2.ppf(0.999, 3)
    assert kf.update_velocity([0.1, 0.0, 0.0], 0.05)
    # The same outlier without a gate is taken, and its NIS is recorded.
    ungated = NedKalmanFilter(KalmanConfig(velocity_sigma=0.1))
    assert ungated.update_velocity([5.0, 0.0, 0.0], 0.05)
    assert ungated.last_nis == pytest.approx(25.0 / (0.1**2 + 0.05**2))


def test_bias_state_learns_an_accelerometer_bias() -> None:
    rng = np.random.default_rng(2)
    bias = np.array([0.2, -0.1, 0.15])
    kf = NedKalmanFilter(
        KalmanConfig(accel_sigma=0.05, bias_sigma=0.001, position_sigma=0.1, velocity_sigma=0.1)
    )
    for k in range(1, 1501):
        kf.predict(bias + rng.normal(0.0, 0.05, 3), DT)  # hovering: the true acceleration is zero
        if k % 5 == 0:
            kf.update_velocity(rng.normal(0.0, 0.03, 3), 0.03)
            kf.update_position(rng.normal(0.0, 0.05, 3), 0.05)
    assert kf.dim == 9
    np.testing.assert_allclose(kf.bias, bias, atol=0.03)


def test_per_axis_bias_walks_only_where_asked() -> None:
    # Bias walk only north and east, none down: after a long prediction the covariance of the
    # horizontal biases grows by sigma^2 t (worked out: 0.1^2 * 10 s = 0.1 m^2/s^4 on 0.3^2),
    # while the down bias, with no walk and no initial doubt, stays exactly zero and certain.
    kf = NedKalmanFilter(KalmanConfig(bias_sigma=(0.1, 0.1, 0.0), bias_initial_sigma=(0.3, 0.3, 0.0)))
    for _ in range(500):
        kf.predict([0.0, 0.0, 0.5], DT)
    np.testing.assert_allclose(np.diag(kf.P)[6:8], 0.3**2 + 0.1**2 * 500 * DT, rtol=1e-9)
    assert kf.P[8, 8] == 0.0 and kf.bias[2] == 0.0
    kf.update_height(1.0, 0.1)
    assert kf.bias[2] == 0.0
    with pytest.raises(KalmanError, match="bias_initial_sigma"):
        KalmanConfig(bias_sigma=(0.1, 0.1, 0.1), bias_initial_sigma=(0.3, 0.3, 0.0))
    with pytest.raises(KalmanError, match="bias_sigma"):
        KalmanConfig(bias_sigma=(0.1, -0.1, 0.0))


def test_ned_acceleration_of_a_hovering_and_a_tilted_imu() -> None:
    np.testing.assert_allclose(ned_acceleration([0.0, 0.0, -GRAVITY], [0.0, 0.0, 1.0]), 0.0, atol=1e-12)
    # Tilted by pitch theta with thrust T along -z_body: horizontal acceleration -T sin(theta) north.
    theta, thrust = 0.1, GRAVITY / np.cos(0.1)
    a = ned_acceleration([0.0, 0.0, -thrust], [0.0, theta, 0.0])
    np.testing.assert_allclose(a, [-thrust * np.sin(theta), 0.0, 0.0], atol=1e-12)
    f = euler_to_rotation(0.1, 0.2, 0.3).T @ np.array([1.0, 2.0, 3.0 - GRAVITY])
    np.testing.assert_allclose(ned_acceleration(f, [0.1, 0.2, 0.3]), [1.0, 2.0, 3.0], atol=1e-12)


def test_bad_input_is_named() -> None:
    kf = NedKalmanFilter()
    with pytest.raises(KalmanError, match="dt"):
        kf.predict([0, 0, 0], 0.0)
    with pytest.raises(KalmanError, match="acceleration"):
        kf.predict([0, 0], DT)
    with pytest.raises(KalmanError, match="axes"):
        kf.update_velocity([0.0], 0.1, axes=(3,))
    with pytest.raises(KalmanError, match="2 finite values"):
        kf.update_velocity([0.0, 0.0, 0.0], 0.1, axes=(0, 1))
    with pytest.raises(KalmanError, match="positive definite"):
        kf.update_position([0.0, 0.0, 0.0], 0.0)
    with pytest.raises(KalmanError, match="accel_sigma"):
        KalmanConfig(accel_sigma=-1.0)
    with pytest.raises(KalmanError, match="x0"):
        NedKalmanFilter(x0=np.zeros(4))
