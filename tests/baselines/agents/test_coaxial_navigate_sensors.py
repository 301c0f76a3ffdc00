"""The coaxial Navigate agent's estimator settings (``NAVIGATE_RATE_STATE_CONFIG``, built on
``NAVIGATE_AHRS_CONFIG``): which agents get them, the tilt filter's response to the ArduIMU's lean
against the closed-form complementary filter, and a flight."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
from scipy.linalg import expm

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import AgentError, make_agent
from baselines.agents.navigate_sensors import (
    AHRS_CONFIG,
    NAVIGATE_AHRS_CONFIG,
    NAVIGATE_RATE_STATE_CONFIG,
    MapEstimatorConfig,
    MapStateEstimator,
    SensorNavigateAgent,
    map_estimator,
)
from baselines.geometry import LaserGeometry
from baselines.localization.planar import KnownMap
from uav_envs.frames import GRAVITY


def test_only_the_coaxial_navigate_agent_takes_the_new_settings() -> None:
    """The coaxial's sensor agent flies on ``NAVIGATE_RATE_STATE_CONFIG`` (``NAVIGATE_AHRS_CONFIG``
    with the gyro-bias rate state); the quadrotor's keeps the defaults, and the map estimator of the
    command wrappers is the agent's (``AHRS_CONFIG`` before the wrappers took the agent's
    construction)."""
    coaxial = gymnasium.make("uav_envs/CoaxialNavigate-v0", plan_size=(8.0, 6.0))
    quad = gymnasium.make("uav_envs/QuadNavigate-v0", plan_size=(8.0, 6.0))
    try:
        pilot = make_agent("coaxial-navigate-sensors", coaxial)
        assert isinstance(pilot, SensorNavigateAgent) and pilot.tilt_filter
        assert pilot.estimator_config is NAVIGATE_RATE_STATE_CONFIG
        other = make_agent("quadrotor-navigate-sensors", quad)
        assert isinstance(other, SensorNavigateAgent) and not other.tilt_filter
        default = MapEstimatorConfig()
        scalars = [k for k in default.__dataclass_fields__ if k != "localizer"]
        assert [getattr(other.estimator_config, k) for k in scalars] == [getattr(default, k) for k in scalars]
        coaxial.reset(seed=0)
        assert map_estimator(coaxial).config is NAVIGATE_RATE_STATE_CONFIG
    finally:
        coaxial.close()
        quad.close()
    # What changed, and nothing else.
    assert NAVIGATE_AHRS_CONFIG.localizer is AHRS_CONFIG.localizer
    changed = {
        k
        for k in AHRS_CONFIG.__dataclass_fields__
        if k != "localizer" and getattr(AHRS_CONFIG, k) != getattr(NAVIGATE_AHRS_CONFIG, k)
    }
    assert changed == {"accel_sigma", "tilt_time_constant", "tilt_bias_time_constant", "fix_time_offset"}
    assert NAVIGATE_RATE_STATE_CONFIG.localizer is AHRS_CONFIG.localizer
    rate = {
        k
        for k in AHRS_CONFIG.__dataclass_fields__
        if k != "localizer" and getattr(NAVIGATE_AHRS_CONFIG, k) != getattr(NAVIGATE_RATE_STATE_CONFIG, k)
    }
    assert rate == {"accel_sigma", "bias_sigma", "tilt_rate_sigma"}
    # The model's figures (navigate_sensors, NAVIGATE_RATE_STATE_CONFIG): the ArduIMU's gyro bias
    # walk, 0.02 deg/s/sqrt(s), times g.
    assert NAVIGATE_RATE_STATE_CONFIG.tilt_rate_sigma == pytest.approx(math.radians(0.02) * 9.81, rel=0.01)


def _after_a_pitch_step(
    config: MapEstimatorConfig, step: float, lean: float, dt: float
) -> tuple[MapStateEstimator, np.ndarray, np.ndarray]:
    """An estimator with a tilt filter, aligned level without fixes, after one IMU sample in which
    the gyro sees a pitch step of ``step`` [rad] and the unit shows ``lean`` of it; returns it with
    the IMU sample that holds the step (the unit still leaning) and the barometer sample."""
    laser = LaserGeometry(np.linspace(-1.0, 1.0, 5), np.eye(3), np.zeros(3), 4.0)
    known = KnownMap(np.zeros((0, 2)), math.pi / 2)
    est = MapStateEstimator(dt, laser, known, 101325.0, tilt_filter=True, config=config)
    est.reset([0.0, 0.0, -1.0])
    level = np.array([0.0, 0.0, -GRAVITY, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    baro = np.array([101313.0])
    est.update({"imu": level, "baro": baro}, {})  # aligns on the unit: level
    kick = level.copy()
    kick[4] = step / dt  # the gyro's pitch rate of the step, over one sample
    kick[7] = lean * step
    est.update({"imu": kick, "baro": baro}, {})
    held = level.copy()
    held[7] = lean * step
    return est, held, baro


def _leaning_unit_errors(config: MapEstimatorConfig, step: float, lean: float) -> dict[float, float]:
    """Pitch error [rad] of the estimator each second for 4 s after a true pitch step of ``step`` [rad]
    that the gyro sees and the unit shows ``lean`` of, checked against the closed-form filter."""
    dt = 0.02
    est, held, baro = _after_a_pitch_step(config, step, lean, dt)
    kp = 1.0 / config.tilt_time_constant
    ki = kp / config.tilt_bias_time_constant
    a = np.array([[-kp, -1.0], [ki, 0.0]])
    forcing = np.array([kp * lean * step, -ki * lean * step])
    x0 = np.array([step, 0.0])  # after the kick: on the truth, no gyro bias
    x_eq = np.linalg.solve(a, -forcing)
    errors = {}
    for k in range(1, 201):
        out = est.update({"imu": held, "baro": baro}, {})
        if k % 50 == 0:
            t = k * dt
            expected = x_eq + expm(a * t) @ (x0 - x_eq)
            assert out.euler[1] == pytest.approx(expected[0], abs=0.02 * step), t  # [rad]
            assert abs(out.euler[0]) < 1e-9  # roll untouched
            errors[round(t)] = float(out.euler[1]) - step
    return errors


def test_tilt_error_under_a_leaning_unit_follows_the_complementary_filter() -> None:
    """The true pitch steps by 0.05 rad (the gyro sees it) while the unit, as the ArduIMU in flight,
    shows 0.3 of it. Without fixes the estimator's pitch error is the solution of the tilt filter's
    linear error dynamics ``(theta, b)' = [[-kp, -1], [ki, 0]] (theta, b) + (kp u, -ki u)``, with
    ``kp = 1 / tilt_time_constant`` and ``ki = kp / tilt_bias_time_constant`` (by the matrix
    exponential, to 2 % of the step), for both settings; the Navigate settings' 8 s pull keeps the
    error within 40 % of the 2 s pull's over the 4 s (whose bias integral, at a damping ratio of 0.35,
    overshoots the unit's lean)."""
    step, lean = 0.05, 0.3
    fast = _leaning_unit_errors(AHRS_CONFIG, step, lean)
    slow = _leaning_unit_errors(NAVIGATE_AHRS_CONFIG, step, lean)
    for t in (1, 2, 3, 4):
        assert slow[t] < 0.0 and fast[t] < 0.0  # both lean with the unit
        assert abs(slow[t]) < 0.4 * abs(fast[t]), (t, slow[t], fast[t])


class _FixedFix:
    """A localizer stub returning one pose with a 1 cm covariance, whatever the scan."""

    def __init__(self, pose: list[float]) -> None:
        from baselines.localization.planar import LocalizationResult

        cov = np.diag([0.01**2, 0.01**2, math.inf])
        self.result = LocalizationResult(np.array(pose), cov, 0, 2, False, False, True)

    def reset(self, pose: object) -> None:
        pass

    def update(self, *args: object) -> object:
        return self.result


def test_a_fix_is_moved_from_its_scan_middle_to_the_step_with_the_estimated_velocity() -> None:
    """With ``fix_time_offset`` a fix from a scan whose first beam left at 1.00 s, fused at the step of
    1.08 s, is the position at 1.033 s: the filter must end exactly where one without the offset ends
    when given the fix moved by the estimated velocity times 0.047 s."""
    laser = LaserGeometry(np.linspace(-1.0, 1.0, 5), np.eye(3), np.zeros(3), 4.0)
    known = KnownMap(np.zeros((0, 2)), math.pi / 2)
    imu = np.array([0.0, 0.0, -GRAVITY, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    obs = {"imu": imu, "baro": np.array([101313.0]), "laser": np.ones(5)}
    pose, velocity, age = [2.0, 1.0, 0.0], np.array([0.6, -0.3]), 1.08 - (1.00 + 0.033)

    def fused(config: MapEstimatorConfig, fix: list[float]) -> np.ndarray:
        est = MapStateEstimator(0.02, laser, known, 101325.0, config=config)
        est.reset([2.05, 0.95, -1.0])
        x = est.filter.x.copy()
        x[3:5] = velocity
        est.filter.x = x
        est.localizer = _FixedFix(fix)  # type: ignore[assignment]
        est.update(obs, {"t": 1.08, "sample_time": {"laser": 1.00}})
        assert est.status.fixes == 1
        return est.filter.x.copy()

    shifted = fused(MapEstimatorConfig(fix_time_offset=0.033), pose)
    moved = [pose[0] + velocity[0] * age, pose[1] + velocity[1] * age, 0.0]
    np.testing.assert_allclose(shifted, fused(MapEstimatorConfig(), moved), rtol=0, atol=1e-12)
    # And the shift matters: without it the filter ends elsewhere by about the Kalman gain times it.
    assert np.linalg.norm(shifted[:2] - fused(MapEstimatorConfig(), pose)[:2]) > 0.5 * age * 0.6
    with pytest.raises(AgentError, match="fix_time_offset"):
        MapEstimatorConfig(fix_time_offset=-0.01)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [2, 3])
def test_coaxial_reaches_the_goal_where_the_two_second_pull_crashed(seed: int) -> None:
    """Seeds 2 and 3 on an 8 m x 6 m plan (about 5 s each): with ``AHRS_CONFIG`` the coaxial hit a wall
    after 8.6 s and 10.9 s; on ``NAVIGATE_AHRS_CONFIG`` it reaches the goal (within the task's 0.5 m)
    without a collision. (Seeds 1-8 there: 7 of 8 reach the goal, against 3 of 8 before.)"""
    from baselines.evaluate import run_episode

    env = gymnasium.make("uav_envs/CoaxialNavigate-v0", plan_size=(8.0, 6.0), max_episode_steps=900)
    pilot = make_agent("coaxial-navigate-sensors", env)
    log = run_episode(env, pilot, seed=seed)
    env.close()
    assert log.success and not log.collision
    assert log.goal is not None and np.linalg.norm(np.array(log.position[-1]) - log.goal) <= 0.5


def test_the_rate_state_takes_the_leaning_unit_out_of_the_output_without_fixes() -> None:
    """The same pitch step with ``NAVIGATE_RATE_STATE_CONFIG``: the tilt filter still leans with the
    unit, with no integral (its bias steps go back out through the rate state:
    ``(theta)' = -kp (theta - u)``, 2 % of the step), but the pull is a known input of the
    thrust-tilt bias, so without fixes the roll and pitch flown on stay on the gyros' integral,
    here the true step, within 0.1 % of it (``NAVIGATE_AHRS_CONFIG`` flies the leaning tilt)."""
    from baselines.agents.navigate_sensors import NAVIGATE_RATE_STATE_CONFIG

    step, lean, dt = 0.05, 0.3, 0.02
    est, held, baro = _after_a_pitch_step(NAVIGATE_RATE_STATE_CONFIG, step, lean, dt)
    kp = 1.0 / NAVIGATE_RATE_STATE_CONFIG.tilt_time_constant
    for k in range(1, 201):
        out = est.update({"imu": held, "baro": baro}, {})
        if k % 50 == 0:
            t = k * dt
            assert est.tilt is not None
            expected = lean * step + (1.0 - lean) * step * math.exp(-kp * t)
            assert est.tilt.tilt[1] == pytest.approx(expected, abs=0.02 * step), t  # [rad]
            assert abs(float(out.euler[1]) - step) < 1e-3 * step, (t, out.euler[1])
