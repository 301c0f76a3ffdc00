"""The coaxial inner loop of section 4.5 against the thesis's eigenvalue lists and the model."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from baselines.control import (
    CHAIN_EIGENVALUES,
    OBSERVER_EIGENVALUES,
    OBSERVER_EIGENVALUES_4_44,
    CoaxialAttitudeController,
    coaxial_attitude_model,
    design_attitude_controller,
    discretize_attitude_design,
    observer_based_closed_loop,
    steady_acceleration_gain,
)
from baselines.control.linear import invariant_zeros, match_eigenvalues
from uav_envs.frames import GRAVITY
from uav_envs.vehicles.coaxial import CoaxialHelicopter

DT = 0.02


@pytest.fixture(scope="module")
def model():
    return coaxial_attitude_model()


@pytest.fixture(scope="module")
def design(model):
    return design_attitude_controller(model.a, model.b, model.c, model.d)


@pytest.fixture(scope="module")
def controller():
    return CoaxialAttitudeController()


def _rosenbrock_smallest_sv(model, s: complex) -> float:
    c2 = model.c[:3]
    n = model.a.shape[0]
    m = np.block([[model.a - s * np.eye(n), model.b], [c2, np.zeros((3, 3))]])
    sv = np.linalg.svd(m, compute_uv=False)
    return float(sv[-1] / sv[0])


def test_model_has_the_structure_of_4_35(model):
    # Kinematic rows phi' = p, theta' = q, psi' = r and the bar rows of (4.35): -p - 5 b_up, -q - 5 a_up.
    for i in range(3):
        expected = np.zeros(11)
        expected[3 + i] = 1.0
        np.testing.assert_allclose(model.a[i], expected, atol=1e-6)
    np.testing.assert_allclose(model.a[6, [3, 6]], [-1.0, -5.0], rtol=1e-4)
    np.testing.assert_allclose(model.a[7, [4, 7]], [-1.0, -5.0], rtol=1e-4)
    # Input entries of (4.35): B[p, ail] = -100.73, B[r, rud] = 200.82 (docs/coaxial_model.md, < 0.1 %).
    assert model.b[3, 0] == pytest.approx(-100.73, rel=2e-3)
    assert model.b[5, 2] == pytest.approx(200.82, rel=2e-3)


def test_invariant_zeros_five_stable_three_chains_of_order_two(model, design):
    # Section 4.5: invertible, minimum phase, 5 stable invariant zeros, infinite zeros of order 2.
    assert design.relative_degrees == (2, 2, 2)
    assert design.zeros.size == 11 - 6 == 5
    assert np.all(design.zeros.real < 0.0)
    for z in design.zeros:
        assert _rosenbrock_smallest_sv(model, z) < 1e-9  # the pencil loses rank there
    assert _rosenbrock_smallest_sv(model, -2.0) > 1e-6  # and not elsewhere
    # One zero is the motor pole -1/tau_mt, the rotor-speed mode the three inputs cannot move.
    tau_mt = CoaxialHelicopter().params.tau_mt
    assert np.min(np.abs(design.zeros + 1.0 / tau_mt)) < 1e-6


def test_state_feedback_eigenvalues_are_the_4_39_pairs_and_the_zeros(model, design):
    closed = np.linalg.eigvals(model.a + model.b @ design.f_s)
    expected = np.concatenate([np.ravel(CHAIN_EIGENVALUES), design.zeros])
    assert expected.size == 11
    assert match_eigenvalues(closed, expected) < 1e-6
    # The six assigned eigenvalues read off the thesis text after (4.39).
    chain = [-49.0, -3.8, -11.8, -4.9, -37.8, -4.9]
    for lam in chain:
        assert np.min(np.abs(closed - lam)) < 1e-6


def test_state_feedback_decouples_the_channels(model, design):
    # z_i'' + a_i1 z_i' + a_i2 z_i = 0: the rows of C2 (A + B F)^k span only z, z'.
    a_cl = model.a + model.b @ design.f_s
    c2 = model.c[:3]
    for i, (l1, l2) in enumerate(CHAIN_EIGENVALUES):
        row_z, row_dz = c2[i], c2[i] @ a_cl
        np.testing.assert_allclose(row_dz @ a_cl, -(l1 * l2) * row_z + (l1 + l2) * row_dz, atol=1e-6)


def test_observer_eigenvalues_are_those_of_4_44(model, design):
    observer = np.linalg.eigvals(model.a + design.f_m @ model.c)
    tau_mt = CoaxialHelicopter().params.tau_mt
    expected = np.concatenate([np.concatenate(OBSERVER_EIGENVALUES), [-1.0 / tau_mt]])
    assert match_eigenvalues(observer, expected) < 1e-5
    # Every assigned value comes from the printed list, group by group (roll, pitch, yaw).
    for used, printed in zip(OBSERVER_EIGENVALUES, OBSERVER_EIGENVALUES_4_44, strict=True):
        assert set(used) <= set(printed)
    assert OBSERVER_EIGENVALUES[2] == OBSERVER_EIGENVALUES_4_44[2]
    # The fixed eigenvalue is the unobservable motor mode.
    np.testing.assert_allclose(design.fixed_observer_eigenvalues.real, [-1.0 / tau_mt], rtol=1e-6)


def test_observer_based_closed_loop_separates(model, design):
    a_cl = observer_based_closed_loop(model.a, model.b, model.c, design)  # (4.48)
    expected = np.concatenate([design.state_feedback_eigenvalues, design.observer_eigenvalues])
    assert match_eigenvalues(np.linalg.eigvals(a_cl), expected) < 1e-4
    # Unit DC gain of (4.48) from r to z.
    n = model.a.shape[0]
    b_cl = np.vstack([model.b, model.b]) @ design.g_i
    c_cl = np.hstack([model.c[:3], np.zeros((3, n))])
    np.testing.assert_allclose(-c_cl @ np.linalg.solve(a_cl, b_cl), np.eye(3), atol=1e-8)


def test_discrete_loop_is_stable_with_the_mapped_spectrum(controller):
    gains = controller.gains
    z = np.linalg.eigvals(gains.closed_loop_matrix())
    assert np.max(np.abs(z)) < 1.0
    d = controller.design
    expected = np.exp(DT * np.concatenate([d.state_feedback_eigenvalues, d.observer_eigenvalues]))
    assert match_eigenvalues(z, expected) < 1e-5


def _simulate_linear(controller, refs, seconds, sub=20):
    """Continuous linear plant (4.35) integrated exactly between samples, sticks held for DT."""
    mdl = controller.model
    n = mdl.a.shape[0]
    h = DT / sub
    big = sla.expm(np.block([[mdl.a, mdl.b], [np.zeros((3, n + 3))]]) * h)
    phi_h, gam_h = big[:n, :n], big[:n, n:]
    x = np.zeros(n)
    trim = mdl.sticks_trim
    out = []
    for k in range(round(seconds / DT)):
        s = controller.step(x[:3], x[3:6], refs(k * DT))
        u = np.array([s[0] - trim[0], s[1] - trim[1], s[3] - trim[3]])
        for _ in range(sub):
            x = phi_h @ x + gam_h @ u
        out.append(x.copy())
    return np.array(out)


def test_attitude_step_tracked_on_the_linearised_plant():
    ctrl = CoaxialAttitudeController()
    ref = np.array([0.1, -0.05, 0.3])
    x = _simulate_linear(ctrl, lambda t: ref, 4.0)
    np.testing.assert_allclose(x[-1, :3], ref, atol=2e-3 * np.abs(ref).max())
    # The slowest chain root of (4.39) is -3.8 1/s: 1.5 s is more than five of its time constants.
    i = round(1.5 / DT)
    assert np.max(np.abs(x[i:, :3] - ref)) < 0.05 * np.abs(ref).max()
    # The roll channel alone: a roll step barely moves pitch and yaw (decoupled chains).
    ctrl.reset()
    x = _simulate_linear(ctrl, lambda t: np.array([0.1, 0.0, 0.0]), 3.0)
    assert np.max(np.abs(x[:, 1:3])) < 0.1 * 0.1


def test_yaw_reference_takes_the_short_way_round():
    ctrl = CoaxialAttitudeController()
    start = -math.pi + 0.05
    ctrl.reset([0.0, 0.0, start])
    # Yaw reference on the other side of the +-pi cut, 0.1 rad away.
    mdl = ctrl.model
    n = mdl.a.shape[0]
    phi_d, gam_d = ctrl.gains.ad, ctrl.gains.bd
    x = np.zeros(n)
    x[2] = start
    trim = mdl.sticks_trim
    ys = []
    for _ in range(150):
        s = ctrl.step(x[:3], x[3:6], [0.0, 0.0, math.pi - 0.05])
        x = phi_d @ x + gam_d @ np.array([s[0] - trim[0], s[1] - trim[1], s[3] - trim[3]])
        ys.append(x[2])
    assert np.max(np.abs(np.array(ys) - start)) < 0.2  # never swings through the long way
    assert math.remainder(ys[-1] - (math.pi - 0.05), 2 * math.pi) == pytest.approx(0.0, abs=2e-3)


def test_hover_hold_on_the_nonlinear_model():
    heli = CoaxialHelicopter()
    ctrl = CoaxialAttitudeController(coaxial_attitude_model(heli))
    x, _ = heli.trim_state()
    x[6] = 0.05  # start rolled 0.05 rad
    ctrl.reset()
    sub = 8
    for _ in range(100):
        s = ctrl.step(x[6:9], x[9:12], [0.0, 0.0, 0.0])
        for _ in range(sub):
            k1 = heli.derivative(x, s)
            x = x + DT / sub * heli.derivative(x + DT / sub / 2 * k1, s)
    assert np.max(np.abs(x[6:9])) < 2e-3
    assert np.max(np.abs(x[9:12])) < 2e-2


def test_acceleration_gain_is_the_tilted_weight(model, design):
    # With the attitude held, the body acceleration is g times the tilt (4.3): a_x = -g theta, a_y = g phi.
    g_a = steady_acceleration_gain(model, design)
    assert g_a[0, 2] == pytest.approx(-GRAVITY, rel=1e-4)
    assert g_a[1, 1] == pytest.approx(GRAVITY, rel=1e-4)
    # Throttle: the mixer (4.31)-(4.32) raises both motor inputs and the headlock gyro adds the
    # differential input that keeps the drag torques balanced, k_Q,up W_up^2 = k_Q,dw W_dw^2, so that
    # dW_dw = c dW_up with c = W_dw / W_up; the thrust (4.12) then changes by 2 k_T W dW per rotor.
    heli = CoaxialHelicopter()
    p = heli.params
    _, internal = heli.trim()
    w_up, w_dw = internal[0], internal[1]
    c = w_dw / w_up
    d_rud = (p.m_dw - c * p.m_up) / (p.m_dw + c * p.m_up)
    dw_up = p.m_up * (1.0 + d_rud)
    dthrust = 2 * p.k_t_up * w_up * dw_up + 2 * p.k_t_dw * w_dw * c * dw_up
    assert g_a[2, 0] == pytest.approx(-dthrust / p.mass, rel=1e-3)
    assert abs(g_a[2, 1]) < 1e-6 and abs(g_a[0, 0]) < 1e-6


def test_design_of_a_double_integrator_is_analytic():
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    c = np.eye(2)
    d = design_attitude_controller(a, b, c, np.zeros((2, 1)), [(-2.0, -3.0)], [(-5.0, -6.0)], controlled=(0,))
    np.testing.assert_allclose(d.f_s, [[-6.0, -5.0]], atol=1e-9)  # s^2 + 5 s + 6
    assert d.zeros.size == 0
    np.testing.assert_allclose(d.g_i, [[6.0]], atol=1e-9)
    np.testing.assert_allclose(np.sort(d.observer_eigenvalues.real), [-6.0, -5.0], atol=1e-9)


def test_bad_inputs_raise(model):
    with pytest.raises(ValueError, match="D = 0"):
        design_attitude_controller(model.a, model.b, model.c, np.ones((6, 3)))
    with pytest.raises(ValueError, match="shape"):
        design_attitude_controller(model.a, model.b[:5], model.c, model.d)
    # (s - 1) / (s + 1)^2 as a chain with a zero in the right half plane.
    a = np.array([[0.0, 1.0], [-1.0, -2.0]])
    b = np.array([[0.0], [1.0]])
    c = np.array([[-1.0, 1.0]])
    with pytest.raises(ValueError, match="minimum phase"):
        design_attitude_controller(a, b, c, np.zeros((1, 1)), [(-1.0,)], [(-3.0, -4.0)], controlled=(0,))
    with pytest.raises(ValueError, match="observer eigenvalues given"):
        design_attitude_controller(
            model.a, model.b, model.c, model.d, observer_eigenvalues=OBSERVER_EIGENVALUES_4_44
        )
    ctrl = CoaxialAttitudeController(model)
    with pytest.raises(ValueError, match="euler"):
        ctrl.step([0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="reference"):
        ctrl.step([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, math.nan, 0.0])


def test_invariant_zeros_of_a_known_transfer_function():
    # (s + 2) / ((s + 1)(s + 3)) in controllable canonical form: one zero at -2.
    a = np.array([[0.0, 1.0], [-3.0, -4.0]])
    b = np.array([[0.0], [1.0]])
    c = np.array([[2.0, 1.0]])
    np.testing.assert_allclose(invariant_zeros(a, b, c).real, [-2.0], atol=1e-12)


def test_discretisation_rejects_bad_period(model, design):
    with pytest.raises(ValueError, match="dt"):
        discretize_attitude_design(model.a, model.b, model.c, design, dt=0.0)
