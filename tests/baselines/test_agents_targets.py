"""Hover targets of the thesis's coaxial dual loop on sensors, and the estimator parts they rest on.

The targets (docs/evaluation.md): corner hover within RMS 0.15 m and max 0.35 m of horizontal
error after the 5 s settling time, with sensor noise and gusts. The filter tests compare with the
error recursion of the filter written out independently; the estimator test with the ground truth
that the environment reports (read by the test, never by the agent).
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents import make_agent, run_agent_step
from baselines.estimation import PositionVelocityFilter
from baselines.evaluate import evaluate

DT = 0.02


def _fly_filter(kf: PositionVelocityFilter, bias: float, steps: int, fix_every: int) -> None:
    """Truth at rest at 0; the acceleration input reads ``bias`` instead of 0; exact fixes."""
    kf.update([0.0])
    for k in range(1, steps + 1):
        kf.predict([bias])
        if k % fix_every == 0:
            kf.update([0.0])


def test_bias_state_removes_a_constant_input_error_from_the_velocity() -> None:
    bias, fix_every = 0.2, 5  # 0.2 m/s^2 of input error, fixes at 10 Hz
    plain = PositionVelocityFilter(DT, n_axes=1, accel_sigma=0.8, position_sigma=0.03)
    with_bias = PositionVelocityFilter(DT, n_axes=1, accel_sigma=0.8, position_sigma=0.03, bias_sigma=0.6)
    _fly_filter(plain, bias, 5000, fix_every)
    _fly_filter(with_bias, bias, 5000, fix_every)
    # With the bias state: the bias is learnt (true minus input = -0.2) and the velocity is right.
    assert with_bias.bias == pytest.approx([-bias], abs=1e-6)
    assert with_bias.velocity == pytest.approx([0.0], abs=1e-6)
    # Without it the error settles where the filter's own recursion puts it. Written out: over
    # one fix period the error e = (p, v) goes e <- (I - K H) (F^n e + c) with the converged gain
    # K, F^n the n-step transition and c the effect of n steps of the input error.
    f = np.array([[1.0, DT], [0.0, 1.0]])
    g = np.array([0.5 * DT * DT, DT]) * bias
    fn = np.linalg.matrix_power(f, fix_every)
    c = sum(np.linalg.matrix_power(f, j) @ g for j in range(fix_every))
    h = np.array([[1.0, 0.0]])
    p = plain.P_prior  # prior covariance at the last fix (converged)
    k = p @ h.T / (h @ p @ h.T + plain.R)
    m = np.eye(2) - k @ h
    e = np.linalg.solve(np.eye(2) - m @ fn, m @ c)
    assert plain.velocity[0] == pytest.approx(e[1], rel=1e-3)
    assert abs(plain.velocity[0]) > 0.01  # a real bias, which the bias state removes


def test_projection_fix_equals_a_full_fix_of_that_component() -> None:
    # A fix of x alone by update_projection((1, 0)) is the Kalman update with H = the x row.
    a = PositionVelocityFilter(DT, n_axes=2, bias_sigma=0.5)
    a.reset(np.array([0.3, -0.2]))
    for _ in range(7):
        a.predict([0.1, -0.05])
    x0, p0 = a.x.copy(), a.P.copy()
    a.update_projection(np.array([1.0, 0.0]), 0.45)
    h = np.zeros((1, 6))
    h[0, 0] = 1.0
    k = p0 @ h.T / (h @ p0 @ h.T + 0.03**2)
    x1 = x0 + k * (0.45 - float((h @ x0)[0, 0]))
    assert a.x == pytest.approx(x1, abs=1e-12)
    p1 = a.P
    assert p1 == pytest.approx((np.eye(6) - k @ h) @ p0, abs=1e-12)


def test_filter_rejects_bad_bias_settings() -> None:
    with pytest.raises(ValueError, match="bias_sigma"):
        PositionVelocityFilter(DT, bias_sigma=-1.0)
    with pytest.raises(ValueError, match="bias_initial"):
        PositionVelocityFilter(DT, bias_sigma=0.5, bias_initial=0.0)


def _tilt_and_velocity_errors(thrust_tilt: bool, seed: int, seconds: float) -> tuple[float, float]:
    """Mean |roll, pitch error| [rad] and mean |horizontal velocity error| [m/s] after 10 s."""
    env = gymnasium.make("uav_envs/CoaxialHover-v0", wind=0.3, max_episode_steps=round(seconds / DT))
    try:
        agent = make_agent("coaxial-hover-sensors", env)
        agent.estimator.thrust_tilt = thrust_tilt  # type: ignore[attr-defined]
        if not thrust_tilt:
            agent.estimator.horizontal = PositionVelocityFilter(  # type: ignore[attr-defined]
                DT, n_axes=2, accel_sigma=0.8, position_sigma=0.03
            )
        obs, info = env.reset(seed=seed)
        agent.reset(seed=seed)
        tilt_err, vel_err = [], []
        done = False
        while not done:
            truth = info["state"]
            action = run_agent_step(agent, obs, info)
            est = agent.last_estimate  # type: ignore[attr-defined]
            if info["t"] >= 10.0:
                tilt_err.append(np.asarray(est.euler[:2]) - np.asarray(truth["euler"][:2]))
                vel_err.append(np.asarray(est.velocity[:2]) - np.asarray(truth["velocity"][:2]))
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
    finally:
        env.close()
    return float(np.abs(np.mean(tilt_err, axis=0)).max()), float(np.abs(np.mean(vel_err, axis=0)).max())


@pytest.mark.slow
def test_thrust_direction_removes_the_arduimu_tilt_bias() -> None:
    # Seed 2 draws the largest IMU biases of the first three: the unit's roll and pitch lean by
    # about 0.01-0.03 rad. Through the thrust direction the estimate's mean tilt error falls
    # below 0.003 rad and the mean velocity error below 1 cm/s.
    tilt_raw, vel_raw = _tilt_and_velocity_errors(False, 2, 20.0)
    tilt, vel = _tilt_and_velocity_errors(True, 2, 20.0)
    assert tilt_raw > 0.006
    assert tilt < 0.003
    assert vel < 0.01
    assert vel < vel_raw


@pytest.mark.slow
@pytest.mark.parametrize("wind", [0.0, 0.3])
def test_thesis_coaxial_dual_loop_meets_the_hover_target_on_sensors(wind: float) -> None:
    report, *_ = evaluate(
        "uav_envs/CoaxialHover-v0",
        "coaxial-hover-sensors",
        episodes=1,
        duration=30.0,
        env_kwargs={"wind": wind},
    )
    for ep in report["episodes"]:
        assert not ep["collision"]
        assert ep["rms_position_error_m"] <= 0.15
        assert ep["max_position_error_m"] <= 0.35
        assert ep["success"]


@pytest.mark.parametrize("height_k_i", [0.0, 0.5])
def test_coaxial_hover_holds_height_on_a_lighter_airframe(height_k_i: float) -> None:
    # A take-off mass 5 % under the model's: the throttle trim lifts 0.05 g too much. The thesis's
    # outer loop (4.63) answers with a standing error of that push over omega_n^2 (0.58 1/s^2):
    # 0.85 m high; the height axis' integral (the default) brings the vehicle back.
    from baselines.control import COAXIAL_DESIGN, CoaxialOuterController
    from uav_envs.vehicles.base import RandomizationBounds

    lighter = RandomizationBounds(mass=(0.95, 0.95))
    env = gymnasium.make("uav_envs/CoaxialHover-v0", domain_randomization=lighter, max_episode_steps=1500)
    agent = make_agent("coaxial-hover-oracle", env.unwrapped)
    agent.controller.impl = CoaxialOuterController(dt=DT, height_k_i=height_k_i)  # type: ignore[attr-defined]
    obs, info = env.reset(seed=0)
    agent.reset(seed=0)
    height_ref = -float(agent.target[2])  # type: ignore[attr-defined]
    heights = []
    for _ in range(1500):  # 30 s
        obs, _, terminated, _, info = env.step(run_agent_step(agent, obs, info))
        heights.append(-float(info["state"]["position"][2]))
        assert not terminated
    env.close()
    error = np.mean(heights[-250:]) - height_ref  # the last 5 s
    push = 0.05 * 9.81  # the trim's thrust less the weight, over the model's mass [m/s^2]
    if height_k_i == 0.0:
        assert error == pytest.approx(push / COAXIAL_DESIGN.omega_n**2, rel=0.03)
    else:
        assert abs(error) < 0.02
