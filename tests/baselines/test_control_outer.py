"""Outer loops: RPT gains (4.63), (5.10), (5.13), command generators (4.64), (5.14), and step
responses on the linear models (5.1)-(5.4) and on the linearised coaxial helicopter."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal as ssig

from baselines.control import (
    COAXIAL_DESIGN,
    QUAD_XY_DESIGN,
    QUAD_Z_DESIGN,
    CoaxialCommandGenerator,
    CoaxialOuterController,
    QuadPositionController,
    QuadStickGains,
    RptAxis,
    RptDesign,
    quad_command_generator,
    rpt_gains,
    rpt_heave_gains,
    rpt_integral_gains,
)
from baselines.control.linear import zoh
from uav_envs.frames import GRAVITY
from uav_envs.vehicles.coaxial import CoaxialHelicopter
from uav_envs.vehicles.quadrotor import load_quadrotor_params

DT = 0.02


# ------------------------------------------------------------------------------------ the gains
def test_rpt_gains_are_4_63():
    g, f = rpt_gains(0.8, 0.6)
    np.testing.assert_allclose(g, [0.64, 0.96, 1.0])
    np.testing.assert_allclose(f, [-0.64, -0.96])


def _closed_loop_char(f_xy):
    # e = p_r - p with p'' = u: e''' = -(k2 e'' + k1 e' + k0 e) for the integrated error.
    return np.array([1.0, f_xy[2], f_xy[1], f_xy[0]])


def test_integral_gains_place_5_11():
    f = rpt_integral_gains(0.99, 0.707, 0.25)
    roots = np.sort_complex(np.roots(_closed_loop_char(f)))
    w, z = 0.99, 0.707
    expected = np.sort_complex(
        np.array([-0.25, -z * w + 1j * w * math.sqrt(1 - z * z), -z * w - 1j * w * math.sqrt(1 - z * z)])
    )
    np.testing.assert_allclose(roots, expected, atol=1e-9)
    # Reference gains are the negatives of the state gains and the acceleration feeds through (5.10).
    assert f[3] == 1.0 and f[4] == -f[1] and f[5] == -f[2]
    # epsilon divides every root.
    f2 = rpt_integral_gains(0.99, 0.707, 0.25, epsilon=0.5)
    np.testing.assert_allclose(np.sort_complex(np.roots(_closed_loop_char(f2))), 2 * expected, atol=1e-9)


def test_heave_gains_place_two_real_roots():
    # zeta = 2 of section 5.5: roots -w (2 +- sqrt 3).
    ki, kp, one, mkp = rpt_heave_gains(0.559, 2.0)
    assert one == 1.0 and mkp == -kp
    np.testing.assert_allclose(
        np.sort(np.roots([1.0, kp, ki])), np.sort(-0.559 * (2 + np.array([1, -1]) * math.sqrt(3)))
    )


def test_bad_designs_raise():
    with pytest.raises(ValueError, match="omega_n"):
        RptDesign(omega_n=0.0, zeta=0.7)
    with pytest.raises(ValueError, match="k_i"):
        rpt_integral_gains(1.0, 0.7, -1.0)
    with pytest.raises(ValueError, match="singular"):
        CoaxialCommandGenerator(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="position"):
        QuadPositionController().step([0.0, 0.0], [0.0, 0.0, 0.0], 0.0, [0.0, 0.0, 0.0], 0.0)


# ------------------------------------------------------------------------ command generators
def test_command_generator_5_14_rotates_into_the_body():
    # Heading north: a forward acceleration needs nose down (theta < 0), a rightward one roll right.
    np.testing.assert_allclose(quad_command_generator([1.0, 0.0], 0.0), [0.0, -1.0 / 9.781])
    np.testing.assert_allclose(quad_command_generator([0.0, 1.0], 0.0), [1.0 / 9.781, 0.0])
    # Heading east: north is on the left, so a north acceleration needs a left roll.
    np.testing.assert_allclose(
        quad_command_generator([1.0, 0.0], math.pi / 2), [-1.0 / 9.781, 0.0], atol=1e-15
    )


def test_stick_gains_match_the_quadrotor_parameters():
    g = QuadStickGains.from_params(load_quadrotor_params())
    assert g.attitude == pytest.approx(0.6151, abs=1e-4)  # section 5.2: steady-state gain 0.6151
    assert g.yaw_rate == 3.372
    assert g.heave == pytest.approx(-13.35 / 2.32)
    assert g == QuadStickGains()


# ------------------------------------------------------------------ quadrotor linear models
def _quad_x_plant():
    """delta_ele -> theta (5.1) -> u (5.2, -8.661 / (s + 0.09508) for pitch) -> x; second input: an
    acceleration disturbance on u."""
    a1, b1, c1, _ = ssig.tf2ss([9688.0], [1.0, 27.68, 485.9, 5691.0, 15750.0])
    n = a1.shape[0]
    a = np.zeros((n + 2, n + 2))
    a[:n, :n] = a1
    a[n, :n] = -8.661 * c1[0]
    a[n, n] = -0.09508
    a[n + 1, n] = 1.0
    b = np.zeros((n + 2, 2))
    b[:n, 0] = b1[:, 0]
    b[n, 1] = 1.0
    ad, bd = zoh(a, b, DT)
    return ad, bd, n


def _run_quad_x(design: RptDesign, seconds: float, disturbance: float = 0.0) -> np.ndarray:
    ad, bd, n = _quad_x_plant()
    ctrl = QuadPositionController(xy=design)
    x = np.zeros(n + 2)
    out = []
    for _ in range(round(seconds / DT)):
        s = ctrl.step([x[n + 1], 0.0, 0.0], [x[n], 0.0, 0.0], 0.0, [1.0, 0.0, 0.0], 0.0)
        x = ad @ x + bd @ np.array([s[1], disturbance])
        out.append(x[n + 1])
    return np.array(out)


def _step(tf: tuple[list[float], list[float]], t: np.ndarray) -> np.ndarray:
    """Unit-step response of ``tf`` at the times ``t`` [s] (from rest at 0)."""
    _, y = ssig.step(tf, T=np.concatenate([[0.0], t]))
    return np.asarray(y[1:])


def _settling_time(t: np.ndarray, y: np.ndarray, band: float) -> float:
    return float(t[np.nonzero(np.abs(y - 1.0) > band)[0][-1]])


def test_quad_position_step_follows_the_design():
    y = _run_quad_x(QUAD_XY_DESIGN, 40.0)
    t = DT * np.arange(1, y.size + 1)
    # The design's own closed loop: p / r = (a2 s + a0) / (s^3 + a1 s^2 + a2 s + a0) (5.10)-(5.11).
    w, z, ki = QUAD_XY_DESIGN.omega_n, QUAD_XY_DESIGN.zeta, QUAD_XY_DESIGN.k_i
    a1, a2, a0 = 2 * z * w + ki, w * w + 2 * z * w * ki, ki * w * w
    ideal = _step(([a2, a0], [1.0, a1, a2, a0]), t)
    assert abs(y[-1] - 1.0) < 1e-3
    # The inner loop (5.1) and the gain 8.661 / g of (5.2) add some overshoot to the design's 25 %.
    assert ideal.max() - 1.0 == pytest.approx(0.246, abs=0.005)
    assert abs((y.max() - 1.0) - (ideal.max() - 1.0)) < 0.1
    assert np.max(np.abs(y - ideal)) < 0.2
    assert _settling_time(t, y, 0.02) == pytest.approx(_settling_time(t, ideal, 0.02), rel=0.15)


def test_quad_integral_removes_a_constant_disturbance():
    d = 0.3  # m/s^2 on the body acceleration, e.g. a steady wind force
    with_integral = _run_quad_x(QUAD_XY_DESIGN, 80.0, d)
    assert abs(with_integral[-1] - 1.0) < 1e-4
    # Without the integral the error is what the proportional gain leaves: the acceleration command
    # w^2 e reaches the body through theta_c = -a / g and (5.2)'s 8.661 per rad.
    no_integral = RptDesign(QUAD_XY_DESIGN.omega_n, QUAD_XY_DESIGN.zeta, 0.0)
    y = _run_quad_x(no_integral, 80.0, d)
    expected = d / ((8.661 / 9.781) * QUAD_XY_DESIGN.omega_n**2)
    assert y[-1] - 1.0 == pytest.approx(expected, rel=1e-3)


def test_quad_height_step_on_5_4():
    # delta_thr -> w: -13.35 / (s + 2.32) (5.4); z' = w. Step 1 m up (z_ref = -1).
    a = np.array([[-2.32, 0.0], [1.0, 0.0]])
    b = np.array([[-13.35], [0.0]])
    ad, bd = zoh(a, b, DT)
    ctrl = QuadPositionController()
    x = np.zeros(2)
    zs = []
    for _ in range(round(40.0 / DT)):
        s = ctrl.step([0.0, 0.0, x[1]], [0.0, 0.0, x[0]], 0.0, [0.0, 0.0, -1.0], 0.0)
        x = ad @ x + bd @ s[2:3]
        zs.append(x[1])
    z = -np.array(zs)
    t = DT * np.arange(1, z.size + 1)
    w, zeta = QUAD_Z_DESIGN.omega_n, QUAD_Z_DESIGN.zeta
    kp, ki = 2 * zeta * w, w * w
    design = _step(([kp, ki], [1.0, kp, ki]), t)
    # With (5.4)'s lag tau = 1 / 2.32 s in the loop: p / r = (kp s + ki) / (tau s^3 + s^2 + kp s + ki).
    tau = 1.0 / 2.32
    lagged = _step(([kp, ki], [tau, 1.0, kp, ki]), t)
    assert abs(z[-1] - 1.0) < 2e-3
    assert np.max(np.abs(z - lagged)) < 0.02  # only the 50 Hz sampling differs
    # The tail is the design's slow root -w (2 - sqrt 3) = -0.150 1/s of (5.13) with zeta = 2.
    tail = (t > 15.0) & (t < 30.0)
    slope = np.polyfit(t[tail], np.log(np.abs(z[tail] - 1.0)), 1)[0]
    assert slope == pytest.approx(-w * (2.0 - math.sqrt(3.0)), rel=0.03)
    assert np.max(np.abs(z - design)) < 0.35  # the identified lag delays only the first second


def test_quad_heading_step_on_5_3():
    # psi' = 3.372 delta_rud (5.3): the proportional heading loop gives psi = 1 - (1 - k dt)^n.
    ctrl = QuadPositionController(yaw_gain=1.5)
    psi = 0.0
    for n in range(1, 101):
        s = ctrl.step([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], psi, [0.0, 0.0, 0.0], 0.5)
        psi += DT * 3.372 * s[3]
        assert psi == pytest.approx(0.5 * (1 - (1 - 1.5 * DT) ** n), rel=1e-9)


def test_quad_commands_respect_the_tilt_limit():
    ctrl = QuadPositionController(max_tilt=0.2)
    s = ctrl.step([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.0, [100.0, 0.0, 0.0], 0.0)
    assert s[1] == pytest.approx(-0.2 / QuadStickGains().attitude)


# --------------------------------------------------------------- coaxial on its linearisation
@pytest.fixture(scope="module")
def coaxial_linear():
    heli = CoaxialHelicopter()
    x0, u0 = heli.trim_state()
    a, b = heli.linearize(x0, u0)
    ad, bd = zoh(a, b, DT)
    return ad, bd, u0


def _coaxial_linear_run(coaxial_linear, ctrl, target, seconds, heave_push=0.0):
    """Positions ``(steps, 3)`` of the linearised helicopter under ``ctrl`` stepped to ``target``
    (NED, from hover at the origin), with a constant downward acceleration ``heave_push`` [m/s^2]
    added to ``w``."""
    ad, bd, u0 = coaxial_linear
    x = np.zeros(17)
    pos = []
    for _ in range(round(seconds / DT)):
        psi = x[8]
        rot = np.array(
            [[math.cos(psi), math.sin(psi), 0.0], [-math.sin(psi), math.cos(psi), 0.0], [0.0, 0.0, 1.0]]
        )
        s = ctrl.step(x[6:9], x[9:12], x[3:6], rot @ (target - x[0:3]), 0.0)
        x = ad @ x + bd @ (s - u0)
        x[5] += heave_push * DT
        pos.append(x[0:3].copy())
    return np.array(pos)


def test_coaxial_height_step_with_its_integral(coaxial_linear):
    # The height axis' RPT with integral (5.9)-(5.11), fed the error as the reference (p = 0):
    # z / z_ref = (k1 s + k0) / (s^3 + k2 s^2 + k1 s + k0) with (k0, k1, k2) of (5.10).
    ctrl = CoaxialOuterController()
    target = np.array([0.0, 0.0, -0.3])
    p = _coaxial_linear_run(coaxial_linear, ctrl, target, 30.0)[:, 2] / target[2]
    t = DT * np.arange(1, p.shape[0] + 1)
    k0, k1, k2 = rpt_integral_gains(COAXIAL_DESIGN.omega_n, COAXIAL_DESIGN.zeta, ctrl.axes[2].design.k_i)[:3]
    ideal = _step(([k1, k0], [1.0, k2, k1, k0]), t)
    assert ctrl.axes[2].design.k_i == 0.5  # the default root [1/s]
    assert abs(p[-1] - 1.0) < 1e-3
    assert np.max(np.abs(p - ideal)) < 0.1
    assert abs(p.max() - ideal.max()) < 0.05  # the integral's zero: about a third over


def test_coaxial_height_integral_removes_a_steady_push(coaxial_linear):
    # A constant 0.5 m/s^2 downward push (a vehicle 5 % heavier than the model): (4.63) without
    # the integral holds the height low by push / omega_n^2 (the loop's stiffness, 0.58 1/s^2),
    # the default integral removes it.
    push = 0.5
    hold = np.zeros(3)
    thesis = _coaxial_linear_run(coaxial_linear, CoaxialOuterController(height_k_i=0.0), hold, 40.0, push)
    assert thesis[-1, 2] == pytest.approx(push / COAXIAL_DESIGN.omega_n**2, rel=0.03)
    with_integral = _coaxial_linear_run(coaxial_linear, CoaxialOuterController(), hold, 40.0, push)
    assert abs(with_integral[-1, 2]) < 1e-3
    # The horizontal axes keep (4.63): the model's coupling of the throttle into them leaves 1 mm.
    assert np.abs(with_integral[:, :2]).max() < 0.005


def test_coaxial_height_integral_is_reset_and_bounded():
    ctrl = CoaxialOuterController(height_integral_limit=0.5)
    for _ in range(200):  # 0.2 m too high, at rest, for 4 s: the integral runs to its bound
        ctrl.step(np.zeros(3), np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 0.2]), 0.0)
    assert ctrl.axes[2].integral == pytest.approx(0.5)
    ctrl.reset()
    assert ctrl.axes[2].integral == 0.0
    for _ in range(50):  # far off: the command sits at max_accel and the integral stays
        ctrl.step(np.zeros(3), np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 10.0]), 0.0)
    assert ctrl.axes[2].integral == 0.0
    assert ctrl.last_accel[2] == ctrl.max_accel


def test_coaxial_position_step_on_the_linearised_model(coaxial_linear):
    ad, bd, u0 = coaxial_linear
    ctrl = CoaxialOuterController(height_k_i=0.0)  # (4.61) on every axis
    target = np.array([1.0, 0.5, -0.3])
    x = np.zeros(17)
    pos = []
    for _ in range(round(20.0 / DT)):
        psi = x[8]
        rot = np.array(
            [[math.cos(psi), math.sin(psi), 0.0], [-math.sin(psi), math.cos(psi), 0.0], [0.0, 0.0, 1.0]]
        )
        s = ctrl.step(x[6:9], x[9:12], x[3:6], rot @ (target - x[0:3]), 0.0)
        x = ad @ x + bd @ (s - u0)
        pos.append(x[0:3].copy())
    p = np.array(pos) / target
    t = DT * np.arange(1, p.shape[0] + 1)
    w, z = COAXIAL_DESIGN.omega_n, COAXIAL_DESIGN.zeta
    ideal = _step(([w * w], [1.0, 2 * z * w, w * w]), t)  # (4.61)
    for i in range(3):
        assert abs(p[-1, i] - 1.0) < 1e-3
        assert np.max(np.abs(p[:, i] - ideal)) < 0.1
        assert p[:, i].max() - 1.0 < 0.1  # (4.61) with zeta = 0.707: 4.3 %
    assert abs(x[8]) < 1e-3  # heading held


def test_coaxial_command_generator_inverts_the_gain():
    ctrl = CoaxialOuterController()
    gen = ctrl.command
    cmd = gen([0.0, GRAVITY * 0.1, 0.0])  # right acceleration of 0.1 g: roll right 0.1 rad
    assert cmd[1] == pytest.approx(0.1, rel=1e-3)
    assert abs(cmd[2]) < 1e-6


def test_rpt_axis_integral_is_bounded():
    ax = RptAxis(QUAD_XY_DESIGN, integral_limit=0.5)
    for _ in range(1000):
        ax.step(10.0, 0.0, 0.0, 0.0, 0.0, DT)
    assert ax.integral == 0.5


def test_coaxial_dual_loop_on_the_nonlinear_model():
    # The whole stack (4.35)-(4.64) around the nonlinear model of chapter 4 (no PyBullet): a 1 m,
    # 0.5 m, 0.3 m up step from hover settles like the design (4.61) on the linearisation.
    heli = CoaxialHelicopter()
    x, _ = heli.trim_state()
    ctrl = CoaxialOuterController()
    target = np.array([1.0, 0.5, -0.3])
    sub = 8
    h = DT / sub
    for _ in range(round(12.0 / DT)):
        psi = x[8]
        rot = np.array(
            [[math.cos(psi), math.sin(psi), 0.0], [-math.sin(psi), math.cos(psi), 0.0], [0.0, 0.0, 1.0]]
        )
        s = ctrl.step(x[6:9], x[9:12], x[3:6], rot @ (target - x[0:3]), 0.0)
        for _ in range(sub):
            x = x + h * heli.derivative(x + 0.5 * h * heli.derivative(x, s), s)
    np.testing.assert_allclose(x[0:3], target, atol=0.01)
    assert np.max(np.abs(x[6:9])) < 0.01
