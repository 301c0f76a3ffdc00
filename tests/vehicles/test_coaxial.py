"""Tests of the coaxial helicopter model (chapter 4) against the thesis and against analysis.

``docs/airframe_report.py`` prints the figures these tests bound, using the helpers below.
"""

from __future__ import annotations

import dataclasses
import math
import pickle
from collections.abc import Callable
from functools import cache, partial
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pybullet
import pytest
import yaml
from numpy.typing import NDArray
from pybullet_utils.bullet_client import BulletClient
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import fsolve

from uav_envs.frames import C_FLIP, GRAVITY, euler_to_rotation
from uav_envs.params import ParameterError
from uav_envs.state import read_state
from uav_envs.vehicles.base import Airframe, RandomizationBounds, StickInputError, unpack_state
from uav_envs.vehicles.coaxial import (
    COLLISION_CENTRE_ABOVE_CG,
    COLLISION_HEIGHT,
    DEFAULT_PARAMS_FILE,
    DEFAULT_PHYSICS_HZ,
    PARAMETER_SETS,
    CoaxialHelicopter,
    CoaxialParams,
    coaxial_parameter_set,
    load_coaxial_params,
)
from uav_envs.world.body import kinematics_state, push_wrench

Array = NDArray[np.float64]

# Indices of the analysis state (uav_envs.vehicles.base): rigid body, then the internal states.
PHI, THETA, PSI, P, Q, R = 6, 7, 8, 9, 10, 11
OM_UP, OM_DW, PHI_SB, THETA_SB, R_FB = 12, 13, 14, 15, 16

# Identified rate/flapping model (4.21): state (p, q, a_up, b_up), inputs (ail, ele).
F_421 = np.array(
    [
        [-17.19, 0.0, 0.0, 934.1],
        [0.0, -5.360, 291.3, 0.0],
        [0.2745, -0.49, -5.0, 0.0],
        [-0.49, -0.2745, 0.0, -5.0],
    ]
)
G_421 = np.array([[-102.48, -38.08], [-11.73, 31.95], [0.0, 0.0], [0.0, 0.0]])
# Block of the inner-loop model (4.35) on (p, q, b_up, a_up), inputs (ail, ele).
F_435 = np.array(
    [
        [-35.62, 0.0, 449.95, 252.06],
        [0.0, -11.24, -79.53, 141.96],
        [-1.0, 0.0, -5.0, 0.0],
        [0.0, -1.0, 0.0, -5.0],
    ]
)
G_435 = np.array([[-100.73, -37.25], [-11.75, 31.78], [0.0, 0.0], [0.0, 0.0]])
# Table 4.1: steady yaw rate [rad/s] in a hovering turn against rudder input.
TABLE_4_1_RUDDER = np.array([0.25, 0.35, 0.40, 0.55])
TABLE_4_1_YAW_RATE = np.array([-1.50, -2.50, -2.60, -3.50])
#: Yaw gain behind (4.35): its r_fb row has B = K_a = 6.43; K_P K_a and K_I K_a keep Table 4.2's products.
K_A_OF_4_35 = 6.43
#: Table 4.2's headlock gyro as printed (the "thesis_equations" set).
TABLE_4_2_GYRO = (5.3819, 0.1239, 0.1325)
#: The fields in which the two packaged parameter sets differ.
SET_DIFFERENCES = {"a_q_up", "b_p_up", "k_a", "k_p", "k_i"}


@pytest.fixture(scope="module")
def heli() -> CoaxialHelicopter:
    return CoaxialHelicopter()


def bullet(hz: float) -> Any:
    client = BulletClient(connection_mode=pybullet.DIRECT)
    client.setGravity(0.0, 0.0, -GRAVITY)
    client.setTimeStep(1.0 / hz)
    return client


# ------------------------------------------------------------------------------- analysis
def rate_flap_subsystem(heli: CoaxialHelicopter) -> tuple[Array, Array]:
    """Linear dynamics of ``z = (p, q, phi_sb - phi, theta_sb - theta)`` from the full linearisation.

    Returns ``(A_z (4, 4), B_z (4, 2))``; inputs are ``(ail, ele)``.
    """
    a, b = heli.linearize()
    n = a.shape[0]

    def rows(v: Array) -> Array:
        return np.array([v[P], v[Q], v[PHI_SB] - v[PHI], v[THETA_SB] - v[THETA]])

    basis = []
    for k, idx in enumerate((P, Q, PHI_SB, THETA_SB)):
        x = np.zeros(n)
        x[idx] = 1.0
        basis.append(rows(a @ x))
        # The same z reached through the fuselage angle instead of the bar must give the same rate.
        if k >= 2:
            x_alt = np.zeros(n)
            x_alt[PHI if idx == PHI_SB else THETA] = -1.0
            np.testing.assert_allclose(rows(a @ x_alt), basis[-1], atol=1e-6)
    return np.array(basis).T, rows(b)[:, :2]


def flapping_coordinates(heli: CoaxialHelicopter) -> Array:
    """Map from ``(p, q, phi_sb - phi, theta_sb - theta)`` to (4.20)'s ``(p, q, a_up, b_up)``.

    ``a_up``, ``b_up`` are the stabiliser-bar parts of (4.18)-(4.19), without the rate damping.
    """
    p = heli.params
    t = np.eye(4)
    t[2:, 2:] = [[p.a_b_up, p.a_a_up], [p.b_b_up, p.b_a_up]]
    return t


def rate_flap_model_420(heli: CoaxialHelicopter) -> tuple[Array, Array]:
    """Our model's rate/flapping dynamics in the coordinates of (4.20)."""
    a_z, b_z = rate_flap_subsystem(heli)
    t = flapping_coordinates(heli)
    return t @ a_z @ np.linalg.inv(t), t @ b_z


def hover_x_terms(heli: CoaxialHelicopter) -> tuple[float, float]:
    """``X_up = T_up l_up + K_beta`` and ``X_dw = T_dw l_dw + K_beta`` of (4.20) at hover trim."""
    p = heli.params
    _, internal = heli.trim()
    t_up = p.k_t_up * internal[0] ** 2
    t_dw = p.k_t_dw * internal[1] ** 2
    return t_up * p.l_up + p.k_beta, t_dw * p.l_dw + p.k_beta


def simulate_model(
    heli: CoaxialHelicopter,
    delta: Array,
    seconds: float,
    t_eval: Array | None = None,
    max_step: float = 2e-3,
) -> Any:
    """Integrate the full nonlinear model from hover trim with a step ``delta`` on the sticks."""
    x0, u0 = heli.trim_state()
    u = u0 + delta
    return solve_ivp(
        lambda _t, x: heli.derivative(x, u),
        (0.0, seconds),
        x0,
        t_eval=t_eval,
        rtol=1e-9,
        atol=1e-11,
        max_step=max_step,
    )


def steady_yaw_rate(heli: CoaxialHelicopter, rudder: float) -> float:
    """Yaw rate [rad/s] 10 s after a rudder step from hover (slowest yaw mode: 1.2 rad/s)."""
    sol = simulate_model(heli, np.array([0.0, 0.0, 0.0, rudder]), 10.0, max_step=np.inf)
    return float(sol.y[R, -1])


def doublet(t: float, start: float, width: float, amplitude: float) -> float:
    if start <= t < start + width:
        return amplitude
    if start + width <= t < start + 2.0 * width:
        return -amplitude
    return 0.0


def doublet_schedule(t: float) -> Array:
    """Stick deviations from trim: 0.5 s doublets on aileron, elevator, rudder, throttle in turn."""
    return np.array(
        [
            doublet(t, 0.5, 0.5, 0.1),
            doublet(t, 2.0, 0.5, 0.1),
            doublet(t, 5.0, 0.5, 0.1),
            doublet(t, 3.5, 0.5, 0.2),
        ]
    )


CONTROL_HZ = 50


def simulate_pybullet(
    heli: CoaxialHelicopter,
    physics_hz: int,
    seconds: float,
    schedule: Callable[[float], Array],
    wind_ned: Array | None = None,
) -> Array:
    """Fly trim plus ``schedule`` (held over 50 Hz control steps) in PyBullet.

    Returns one row per control step: NED displacement from the spawn point, NED velocity, Euler
    angles, body rates and the internal states less their trim, shape ``(n, 17)``.
    """
    client = bullet(physics_hz)
    try:
        heli.reset()
        start = np.array([0.0, 0.0, -10.0])
        body = heli.spawn(client, start)
        trim, trim_internal = heli.trim()
        sub = physics_hz // CONTROL_HZ
        assert sub * CONTROL_HZ == physics_hz
        rows = []
        for j in range(round(seconds * CONTROL_HZ)):
            heli.set_sticks(trim + schedule(j / CONTROL_HZ))
            for _ in range(sub):
                heli.apply(client, body, 1.0 / physics_hz, wind_ned)
                client.stepSimulation()
            s = read_state(client, body)
            rows.append(
                np.concatenate(
                    [s.position - start, s.velocity, s.euler, s.body_rates, heli.internal - trim_internal]
                )
            )
        return np.array(rows)
    finally:
        client.disconnect()


#: Groups of the rows of :func:`simulate_pybullet` compared for convergence.
GROUPS = {
    "position": slice(0, 3),
    "velocity": slice(3, 6),
    "attitude": slice(6, 9),
    "body rates": slice(9, 12),
    "rotor speeds": slice(12, 14),
    "stabiliser bar": slice(14, 16),
    "gyro state": slice(16, 17),
}


def relative_change(coarse: Array, fine: Array) -> dict[str, tuple[float, float]]:
    """Per group: (max |difference| / max |fine|, RMS difference / RMS fine)."""
    out = {}
    for name, s in GROUPS.items():
        d = coarse[:, s] - fine[:, s]
        peak = float(np.abs(d).max() / np.abs(fine[:, s]).max())
        rms = float(np.sqrt(np.mean(d**2)) / np.sqrt(np.mean(fine[:, s] ** 2)))
        out[name] = (peak, rms)
    return out


def pose_change(coarse: Array, fine: Array) -> float:
    """The quadrotor's measure: largest change of north, east, down, roll, pitch or yaw over its excursion."""
    pose = np.r_[0:3, 6:9]
    excursion = np.abs(fine[:, pose] - fine[0, pose]).max(axis=0)
    return float((np.abs(coarse[:, pose] - fine[:, pose]).max(axis=0) / excursion).max())


# ------------------------------------------------------------------------------ parameters
def write_params(tmp_path: Path, edit: Callable[[dict[str, Any]], None]) -> Path:
    data = yaml.safe_load(DEFAULT_PARAMS_FILE.read_text())
    edit(data)
    path = tmp_path / "coaxial.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_packaged_parameters_are_table_4_2(name: str) -> None:
    p = coaxial_parameter_set(name)
    assert p.mass == 0.977
    assert (p.j_xx, p.j_yy, p.j_zz) == (0.0059, 0.0187, 0.0030)
    assert (p.k_t_up, p.k_t_dw, p.k_q_up, p.k_q_dw) == (1.23e-4, 8.50e-5, 4.23e-6, 3.68e-6)
    # The second set of flapping rows of Table 4.2 is the lower rotor's.
    assert (p.a_a_dw, p.a_b_dw, p.b_a_dw, p.b_b_dw) == (0.1217, -0.045, -0.045, -0.1217)
    assert (p.a_q, p.b_p) == (0.0204, 0.0204)
    if name == "thesis_equations":
        # Table 4.2 as printed, the damping in both rotors' flapping (4.14)-(4.19).
        assert (p.k_a, p.k_p, p.k_i) == TABLE_4_2_GYRO
        assert (p.a_q_up, p.b_p_up) == (0.0204, 0.0204)
    else:
        # (4.20): no upper-rotor damping; Table 4.1's gain with the bench products K_P K_a, K_I K_a.
        k_a, k_p, k_i = TABLE_4_2_GYRO
        assert (p.a_q_up, p.b_p_up) == (0.0, 0.0)
        assert p.k_a == K_A_OF_4_35
        assert p.k_p * p.k_a == pytest.approx(k_p * k_a, rel=1e-4)
        assert p.k_i * p.k_a == pytest.approx(k_i * k_a, rel=1e-4)
    data = yaml.safe_load(PARAMETER_SETS[name].read_text())
    assert all(set(entry) == {"value", "unit", "source"} for entry in data.values())


def test_parameter_sets_differ_only_in_damping_and_gyro() -> None:
    new, old = coaxial_parameter_set("flight_data"), coaxial_parameter_set("thesis_equations")
    names = [f.name for f in dataclasses.fields(CoaxialParams)]
    differ = {n for n in names if getattr(new, n) != getattr(old, n)}
    assert differ == SET_DIFFERENCES
    assert load_coaxial_params() == new == CoaxialHelicopter().params
    assert CoaxialHelicopter("thesis_equations").params == old
    assert PARAMETER_SETS["flight_data"] == DEFAULT_PARAMS_FILE
    with pytest.raises(ParameterError, match=r"unknown coaxial parameter set 'table'; known sets"):
        CoaxialHelicopter("table")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("j_yy"), r"missing parameter\(s\) \['j_yy'\]"),
        (lambda d: d["mass"].update(value=-0.977), r"'mass' must be positive"),
        (lambda d: d["j_xx"].update(value=0.0), r"'j_xx' must be positive"),
        (lambda d: d["tau_sb"].update(value=float("nan")), r"'tau_sb' must be finite"),
        (lambda d: d["k_t_up"].update(value="fast"), r"'k_t_up' must be a number"),
        (lambda d: d["l_up"].update(unit="cm"), r"'l_up' is in 'cm', expected 'm'"),
        (lambda d: d.update(tail_rotor={"value": 1.0}), r"unknown parameter\(s\) \['tail_rotor'\]"),
    ],
)
def test_bad_parameter_file_is_rejected(
    tmp_path: Path, edit: Callable[[dict[str, Any]], None], message: str
) -> None:
    path = write_params(tmp_path, edit)
    with pytest.raises(ParameterError, match=message):
        CoaxialHelicopter.from_file(path)


def test_non_physical_parameters_are_rejected_in_code() -> None:
    p = load_coaxial_params()
    with pytest.raises(ParameterError, match="'j_zz' must be positive"):
        dataclasses.replace(p, j_zz=0.0)
    with pytest.raises(ParameterError, match="'mass' must be positive"):
        dataclasses.replace(p, mass=-1.0)


def test_airframe_pickles(heli: CoaxialHelicopter) -> None:
    copy = pickle.loads(pickle.dumps(heli))
    x0, u0 = heli.trim_state()
    x0[9:12] = [0.1, -0.2, 0.3]
    np.testing.assert_array_equal(copy.derivative(x0, u0), heli.derivative(x0, u0))


def test_parameters_are_frozen() -> None:
    p = load_coaxial_params()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.mass = 2.0  # type: ignore[misc]


# ----------------------------------------------------------------------------------- sticks
def test_nan_stick_raises(heli: CoaxialHelicopter) -> None:
    with pytest.raises(StickInputError, match=r"not finite in channel\(s\) \['ele'\]"):
        heli.set_sticks([0.0, math.nan, 0.0, 0.0])
    with pytest.raises(StickInputError, match=r"not finite in channel\(s\) \['thr', 'rud'\]"):
        heli.set_sticks([0.0, 0.0, math.inf, -math.inf])
    with pytest.raises(StickInputError, match="shape"):
        heli.set_sticks([0.0, 0.0, 0.0])


def test_out_of_range_sticks_are_clipped_and_counted() -> None:
    h = CoaxialHelicopter()
    h.reset()
    assert np.array_equal(h.set_sticks([2.0, -3.0, 0.5, 1.0]), [1.0, -1.0, 0.5, 1.0])
    h.set_sticks([0.0, 0.0, 1.5, 0.0])
    assert h.clipped_count == 3
    assert np.array_equal(h.sticks, [0.0, 0.0, 1.0, 0.0])
    h.reset()
    assert h.clipped_count == 0


# ------------------------------------------------------------------------------------- trim
def test_hover_trim_balances_force_and_torque(heli: CoaxialHelicopter) -> None:
    x0, u0 = heli.trim_state()
    np.testing.assert_allclose(heli.derivative(x0, u0), 0.0, atol=1e-9)
    sticks, internal = heli.trim()
    assert sticks[0] == sticks[1] == sticks[3] == 0.0
    assert np.all(np.abs(sticks) <= 1.0)
    # Table 4.2's trimming speeds, within 5 %.
    assert internal[0] == pytest.approx(203.3769, rel=0.05)
    assert internal[1] == pytest.approx(217.8807, rel=0.05)
    # Closed form: k_T,up W_up^2 + k_T,dw W_dw^2 = m g, k_Q,up W_up^2 = k_Q,dw W_dw^2.
    p = heli.params
    w_up = math.sqrt(p.mass * GRAVITY / (p.k_t_up + p.k_t_dw * p.k_q_up / p.k_q_dw))
    assert internal[0] == pytest.approx(w_up, rel=1e-12)
    assert internal[1] == pytest.approx(w_up * math.sqrt(p.k_q_up / p.k_q_dw), rel=1e-12)


def test_hover_trim_agrees_with_a_numerical_root_find(heli: CoaxialHelicopter) -> None:
    """A second trim: solve heave, yaw, both motor and gyro equations from Table 4.2's Omega*."""
    x_trim, u_trim = heli.trim_state()

    def residual(z: Array) -> Array:
        w_up, w_dw, r_fb, thr = z
        x = x_trim.copy()
        x[OM_UP], x[OM_DW], x[R_FB] = w_up, w_dw, r_fb
        dx = heli.derivative(x, [0.0, 0.0, thr, 0.0])
        return np.array([dx[5], dx[R], dx[OM_UP], dx[OM_DW]])  # dw/dt, dr/dt, dOmega/dt

    z, _info, ok, msg = fsolve(residual, [203.3769, 217.8807, 0.0, 0.0], full_output=True, xtol=1e-13)
    assert ok == 1, msg
    np.testing.assert_allclose(z, [x_trim[OM_UP], x_trim[OM_DW], x_trim[R_FB], u_trim[2]], rtol=1e-8)


def test_trim_holds_in_pybullet() -> None:
    rows = simulate_pybullet(CoaxialHelicopter(), DEFAULT_PHYSICS_HZ, 2.0, lambda t: np.zeros(4))
    np.testing.assert_allclose(rows[:, 0:12], 0.0, atol=1e-6)


def test_wind_enters_through_air_relative_velocity(heli: CoaxialHelicopter) -> None:
    _, internal = heli.trim()
    sticks, _ = heli.trim()
    wind = np.array([3.0, -2.0, 0.5])
    still, _ = unpack_state(np.concatenate([np.zeros(12), internal]))
    moving = dataclasses.replace(still, velocity=wind.copy())
    f_still, m_still = heli.wrench(internal, still, sticks)
    f_drift, m_drift = heli.wrench(internal, moving, sticks, wind)
    np.testing.assert_allclose(f_drift, f_still, atol=1e-12)
    np.testing.assert_allclose(m_drift, m_still, atol=1e-12)
    # Facing north in a 5 m/s headwind, the air-relative u = +5 m/s is above v_i: (4.22) is quadratic.
    f_wind, _ = heli.wrench(internal, still, sticks, np.array([-5.0, 0.0, 0.0]))
    p = heli.params
    assert f_wind[0] - f_still[0] == pytest.approx(-0.5 * p.rho * p.s_fx * 25.0, rel=1e-12)


# -------------------------------------------------------------------------------------- yaw
def test_steady_yaw_rate_follows_headlock_gyro(heli: CoaxialHelicopter) -> None:
    rates = np.array([steady_yaw_rate(heli, d) for d in TABLE_4_1_RUDDER])
    # (4.33): the gyro's integral state settles only where r = K_a delta_rud; positive rudder yaws right.
    np.testing.assert_allclose(rates, heli.params.k_a * TABLE_4_1_RUDDER, rtol=2e-3)


def test_steady_yaw_rate_against_table_4_1() -> None:
    heli = CoaxialHelicopter("thesis_equations")
    # Table 4.1 logs the yaw rate with the opposite sign to (4.9)/(4.31): compare magnitudes.
    table = -TABLE_4_1_YAW_RATE
    slope = float(table @ TABLE_4_1_RUDDER / (TABLE_4_1_RUDDER @ TABLE_4_1_RUDDER))
    scatter = float(np.sqrt(np.mean((table - slope * TABLE_4_1_RUDDER) ** 2)))
    assert slope == pytest.approx(6.51, abs=0.01)
    assert scatter == pytest.approx(0.13, abs=0.01)
    # Table 4.2's K_a = 5.3819 sits 17 % below the table's own gain: the model under-predicts every point.
    ours = np.array([steady_yaw_rate(heli, d) for d in TABLE_4_1_RUDDER])
    ratio = ours / table
    assert np.all((ratio > 0.75) & (ratio < 0.90))
    assert np.sqrt(np.mean((ours - table) ** 2)) > 3.0 * scatter
    # With the gain that (4.35) was built with, the model lies within the table's scatter.
    retuned = CoaxialHelicopter(dataclasses.replace(heli.params, k_a=K_A_OF_4_35))
    ours = np.array([steady_yaw_rate(retuned, d) for d in TABLE_4_1_RUDDER])
    assert np.sqrt(np.mean((ours - table) ** 2)) < 1.2 * scatter
    # The default set flies Table 4.1's least-squares gradient: within the table's scatter.
    slope_ls = float(np.polyfit(TABLE_4_1_RUDDER, table, 1)[0])
    assert slope_ls == pytest.approx(K_A_OF_4_35, abs=0.005)
    ours = np.array([steady_yaw_rate(CoaxialHelicopter(), d) for d in TABLE_4_1_RUDDER])
    assert np.sqrt(np.mean((ours - table) ** 2)) < 1.2 * scatter
    assert np.all(np.abs(ours / table - 1.0) < 0.10)


def test_yaw_block_matches_4_35() -> None:
    heli = CoaxialHelicopter("thesis_equations")
    a, b = heli.linearize()
    # Entries not involving the gyro gains: reaction and drag torques (4.9)-(4.10), motor lag (4.29).
    assert a[R, OM_UP] == pytest.approx(-1.32, rel=0.01)
    assert a[R, OM_DW] == pytest.approx(0.367, rel=0.01)
    assert a[OM_UP, OM_UP] == pytest.approx(-8.33, rel=0.01)
    assert a[OM_DW, OM_DW] == pytest.approx(-8.33, rel=0.01)
    assert a[R_FB, R] == pytest.approx(-1.0, rel=1e-6)
    assert b[R, 3] == pytest.approx(200.82, rel=0.01)
    assert b[OM_UP, 3] == pytest.approx(594.27, rel=0.01)
    assert b[OM_DW, 3] == pytest.approx(-591.74, rel=0.01)
    # The gyro entries match once K_a = 6.43 with K_P K_a and K_I K_a kept at Table 4.2's products.
    # That is the default set's gyro.
    p = heli.params
    scale = p.k_a / K_A_OF_4_35
    new = CoaxialHelicopter().params
    assert (new.k_a, new.k_p, new.k_i) == pytest.approx((K_A_OF_4_35, p.k_p * scale, p.k_i * scale), rel=1e-4)
    a, b = CoaxialHelicopter().linearize()
    expected = {
        (R, R): -31.25,
        (R, R_FB): 33.39,
        (OM_UP, R): -92.47,
        (OM_UP, R_FB): 98.79,
        (OM_DW, R): 92.08,
        (OM_DW, R_FB): -98.37,
    }
    for (i, j), value in expected.items():
        assert a[i, j] == pytest.approx(value, rel=0.01), (i, j)
    assert b[R_FB, 3] == pytest.approx(6.43, rel=1e-6)
    assert b[OM_UP, 3] == pytest.approx(594.27, rel=0.01)


# ------------------------------------------------------------------------ rates and flapping
@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_rate_flapping_linearisation_has_structure_of_4_20(name: str) -> None:
    heli = CoaxialHelicopter(name)
    f, g = rate_flap_model_420(heli)
    # Zeros where (4.20) has zeros, signs of (4.21) elsewhere.
    zero = F_421 == 0.0
    assert np.all(np.abs(f[zero]) < 1e-6)
    assert np.all(np.sign(f[~zero]) == np.sign(F_421[~zero]))
    assert np.all(np.abs(g[2:]) < 1e-6)
    assert np.all(np.sign(g[:2]) == np.sign(G_421[:2]))
    # Analytic entries of (4.20) with Table 4.2 and the trim.
    p = heli.params
    x_up, x_dw = hover_x_terms(heli)
    assert f[0, 3] == pytest.approx(x_up / p.j_xx, rel=1e-5)
    assert f[1, 2] == pytest.approx(x_up / p.j_yy, rel=1e-5)
    np.testing.assert_allclose(f[2:, :2], [[-p.a_b_up, -p.a_a_up], [-p.b_b_up, -p.b_a_up]], rtol=1e-6)
    np.testing.assert_allclose(np.diag(f)[2:], -1.0 / p.tau_sb, rtol=1e-6)
    np.testing.assert_allclose(
        g[:2], np.array([[p.b_b_dw, p.b_a_dw], [p.a_b_dw, p.a_a_dw]]) * x_dw / [[p.j_xx], [p.j_yy]], rtol=1e-5
    )
    # Rate damping: each rotor's term of (4.14)-(4.19); (4.20) has only the lower rotor's.
    assert f[0, 0] == pytest.approx(-(x_up * p.b_p_up + x_dw * p.b_p) / p.j_xx, rel=1e-5)
    assert f[1, 1] == pytest.approx(-(x_up * p.a_q_up + x_dw * p.a_q) / p.j_yy, rel=1e-5)


def test_thesis_equations_rate_flapping_linearisation_against_4_21_and_4_35() -> None:
    heli = CoaxialHelicopter("thesis_equations")
    f, g = rate_flap_model_420(heli)
    # Against the identified (4.21): everything within 3 % except the two rate-damping entries.
    damping = np.zeros((4, 4), dtype=bool)
    damping[0, 0] = damping[1, 1] = True
    nonzero = (F_421 != 0.0) & ~damping
    np.testing.assert_allclose(f[nonzero], F_421[nonzero], rtol=0.03)
    np.testing.assert_allclose(g[:2], G_421[:2], rtol=0.03)
    # The damping entries are about twice (4.21)'s: the lower rotor's share alone matches it.
    p = heli.params
    _, x_dw = hover_x_terms(heli)
    assert f[0, 0] / F_421[0, 0] == pytest.approx(2.07, abs=0.05)
    assert f[1, 1] / F_421[1, 1] == pytest.approx(2.10, abs=0.05)
    assert -x_dw * p.b_p / p.j_xx == pytest.approx(F_421[0, 0], rel=0.03)
    assert -x_dw * p.a_q / p.j_yy == pytest.approx(F_421[1, 1], rel=0.03)
    # (4.35) linearises the same model with (b_up, a_up) = (phi_sb - phi, theta_sb - theta).
    a_z, b_z = rate_flap_subsystem(heli)
    np.testing.assert_allclose(a_z, F_435, rtol=0.01, atol=1e-6)
    np.testing.assert_allclose(b_z, G_435, rtol=0.01, atol=1e-6)


def mode_errors(f: Array) -> Array:
    """``|lambda - lambda_(4.21)| / |lambda_(4.21)|`` of each eigenvalue, paired by sorting."""
    ours = np.sort_complex(np.linalg.eigvals(f))
    ref = np.sort_complex(np.linalg.eigvals(F_421))
    return np.abs(ours - ref) / np.abs(ref)


def roll_rate_gain_db(f: Array, g: Array, omega: float) -> float:
    """``|p / delta_ail|`` at ``omega`` [rad/s] of a rate/flapping model, in dB."""
    h = np.linalg.solve(1j * omega * np.eye(4) - f, g[:, 0])[0]
    return float(20.0 * np.log10(abs(h)))


def test_flight_data_rate_flapping_linearisation_against_4_21() -> None:
    f, g = rate_flap_model_420(CoaxialHelicopter())
    # Every entry of the identified (4.21), the damping included, within 2.2 %.
    nonzero = F_421 != 0.0
    np.testing.assert_allclose(f[nonzero], F_421[nonzero], rtol=0.022)
    np.testing.assert_allclose(g[:2], G_421[:2], rtol=0.022)
    assert np.all(np.abs(f[~nonzero]) < 1e-6)
    # Its modes within 1 %, its roll-rate response within 0.5 dB at 1 to 20 rad/s; the set as
    # printed is off by about 6 dB at 20 rad/s.
    assert mode_errors(f).max() < 0.01
    for omega in (1.0, 5.0, 10.0, 20.0):
        reference = roll_rate_gain_db(F_421, G_421, omega)
        assert roll_rate_gain_db(f, g, omega) == pytest.approx(reference, abs=0.5)
    f_old, g_old = rate_flap_model_420(CoaxialHelicopter("thesis_equations"))
    assert mode_errors(f_old).max() > 0.3
    low = roll_rate_gain_db(f_old, g_old, 20.0) - roll_rate_gain_db(F_421, G_421, 20.0)
    assert -7.0 < low < -5.0


@cache
def _step_response_421(step: float) -> tuple[Array, Array]:
    """Times ``t`` (0 to 1 s, 2001) and the (4.21) response ``(p, q, a_up, b_up, ail, ele)`` to
    an aileron step held from 0, one matrix exponential per time (the same for every parameter
    set, so computed once)."""
    t = np.linspace(0.0, 1.0, 2001)
    # State (p, q, a_up, b_up) augmented with the held input.
    m = np.zeros((6, 6))
    m[:4, :4], m[:4, 4:] = F_421, G_421
    lin = expm(m[None] * t[:, None, None]) @ [0.0, 0.0, 0.0, 0.0, step, 0.0]
    # Shared by the parametrised tests through the cache: read-only, so that none can change it.
    t.setflags(write=False)
    lin.setflags(write=False)
    return t, lin


@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_aileron_step_couples_into_pitch_rate_as_4_21(name: str) -> None:
    heli = CoaxialHelicopter(name)
    step = 0.1
    # (4.21) response to the same step.
    t, lin = _step_response_421(step)
    sol = simulate_model(heli, np.array([step, 0.0, 0.0, 0.0]), 3.0, np.concatenate([t, [3.0]]))
    p_rate, q_rate = sol.y[P, :-1], sol.y[Q, :-1]
    # Positive aileron rolls left and, through B_q,ail < 0 and the upper rotor's off-axis
    # flapping (A_b,up < 0), pitches down as well: q < 0 throughout, as in (4.21).
    assert np.all(p_rate[1:50] < 0.0) and np.all(q_rate[1:] < 0.0) and np.all(lin[1:, 1] < 0.0)
    # Initial off-axis response: the lower rotor's coupling X_dw A_b,dw / J_yy.
    k = 10  # 5 ms
    assert q_rate[k] == pytest.approx(lin[k, 1], rel=0.05)
    assert q_rate[k] / p_rate[k] == pytest.approx(lin[k, 1] / lin[k, 0], rel=0.1)
    # Pitch-rate peak lags the roll-rate peak by about a quarter period of the coupled mode.
    lag = t[np.argmin(q_rate)] - t[np.argmin(p_rate)]
    lag_421 = t[np.argmin(lin[:, 1])] - t[np.argmin(lin[:, 0])]
    assert lag == pytest.approx(lag_421, rel=0.1)
    assert 0.08 < lag < 0.13
    # In phase of the coupled roll-pitch mode: a quarter period (the 90 deg between roll and pitch
    # that section 4.7 sees in flight) in the set as printed; 120 deg in (4.21) and in the
    # flight-data set, whose mode is less damped.
    omega_d = float(np.abs(np.linalg.eigvals(rate_flap_subsystem(heli)[0]).imag).max())
    omega_d_421 = float(np.abs(np.linalg.eigvals(F_421).imag).max())
    if name == "thesis_equations":
        assert lag * omega_d == pytest.approx(math.pi / 2.0, rel=0.1)
    else:
        assert lag * omega_d == pytest.approx(lag_421 * omega_d_421, rel=0.05)
    # Steady rate response (a rate-command system): off-axis to on-axis ratio of (4.21).
    ss_421 = -np.linalg.solve(F_421, G_421 @ [step, 0.0])
    assert sol.y[Q, -1] == pytest.approx(ss_421[1], rel=0.25)
    assert sol.y[Q, -1] / sol.y[P, -1] == pytest.approx(ss_421[1] / ss_421[0], rel=0.1)


# ----------------------------------------------------------------------------- PyBullet glue
def fd_accelerations(heli: Airframe, euler: Array, internal: Array, sticks: Array) -> tuple[Array, Array]:
    """One PyBullet sub-step from rest: NED linear and body angular accelerations by finite difference."""
    hz = 1000.0
    client = bullet(hz)
    try:
        body = heli.spawn(client, [1.0, -2.0, -3.0], euler)
        heli.reset(internal)
        heli.set_sticks(sticks)
        heli.apply(client, body, 1.0 / hz)
        client.stepSimulation()
        lin, ang = client.getBaseVelocity(body)
        rot = euler_to_rotation(*euler)
        acc_ned = C_FLIP @ np.asarray(lin) * hz
        dpqr = rot.T @ (C_FLIP @ np.asarray(ang)) * hz
        return acc_ned, dpqr
    finally:
        client.disconnect()


class FixedWrench(CoaxialHelicopter):
    """The helicopter with a prescribed body wrench, for checking the PyBullet frames."""

    def __init__(self, wrench: tuple[float, float, float, float, float, float]) -> None:
        self.fixed = wrench
        super().__init__()

    def _wrench(self, *args: float) -> tuple[float, float, float, float, float, float]:
        return self.fixed


EULER = np.array([0.4, -0.2, 1.0])


def test_body_z_thrust_accelerates_along_body_z() -> None:
    thrust = 12.0
    h = FixedWrench((0.0, 0.0, -thrust, 0.0, 0.0, 0.0))
    sticks, internal = h.trim()
    acc, dpqr = fd_accelerations(h, EULER, internal, sticks)
    body_z = euler_to_rotation(*EULER)[:, 2]
    np.testing.assert_allclose(acc, -thrust / h.mass * body_z + [0.0, 0.0, GRAVITY], atol=1e-9)
    np.testing.assert_allclose(dpqr, 0.0, atol=1e-9)


def test_body_x_torque_accelerates_roll_rate_only() -> None:
    torque = 0.02
    h = FixedWrench((0.0, 0.0, 0.0, torque, 0.0, 0.0))
    sticks, internal = h.trim()
    acc, dpqr = fd_accelerations(h, EULER, internal, sticks)
    np.testing.assert_allclose(dpqr, [torque / h.params.j_xx, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(acc, [0.0, 0.0, GRAVITY], atol=1e-9)


def test_pybullet_accelerations_match_derivative() -> None:
    h = CoaxialHelicopter()
    sticks, internal = h.trim()
    internal[PHI_SB - 12] = EULER[0] + 0.05  # stabiliser bar off the fuselage: upper flapping
    internal[THETA_SB - 12] = EULER[1] - 0.03
    sticks = sticks + np.array([0.3, -0.2, 0.1, 0.2])
    acc, dpqr = fd_accelerations(h, EULER, internal, sticks)
    x = np.concatenate([[1.0, -2.0, -3.0], np.zeros(3), EULER, np.zeros(3), internal])
    dx = h.derivative(x, sticks)
    np.testing.assert_allclose(acc, euler_to_rotation(*EULER) @ dx[3:6], rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(dpqr, dx[9:12], rtol=1e-7, atol=1e-9)
    assert np.linalg.norm(dpqr) > 10.0  # a real torque was exercised


def test_fast_substep_equals_base_substep() -> None:
    """The scalar ``substep`` override is the base's generic one (same wrench, same Euler step)."""
    rng = np.random.default_rng(7)
    sticks = rng.uniform(-0.3, 0.3, size=(100, 4))
    wind = np.array([1.0, -0.5, 0.2])
    traces = []
    for use_base in (False, True):
        h = CoaxialHelicopter()
        model = SimpleNamespace(substep=partial(Airframe.substep, h)) if use_base else h
        client = bullet(DEFAULT_PHYSICS_HZ)
        body = h.spawn(client, [0.0, 0.0, -5.0], [0.1, -0.05, 0.3])
        rows = []
        for u in sticks:
            h.set_sticks(h.trim()[0] + u)
            state = kinematics_state(push_wrench(client, body, model, 1.0 / DEFAULT_PHYSICS_HZ, wind))
            client.stepSimulation()
            rows.append(np.concatenate([state.position, state.velocity, state.euler, state.body_rates]))
            rows.append(h.internal.copy())
        client.disconnect()
        traces.append(np.concatenate(rows))
    np.testing.assert_allclose(traces[0], traces[1], rtol=1e-12, atol=1e-12)


def test_collision_shape_has_real_size() -> None:
    h = CoaxialHelicopter()
    client = bullet(DEFAULT_PHYSICS_HZ)
    try:
        body = h.spawn(client, [0.0, 0.0, -2.0])
        (shape,) = client.getCollisionShapeData(body, -1)
        assert shape[2] == pybullet.GEOM_CYLINDER
        height, radius = shape[3][0], shape[3][1]
        assert (radius, height) == pytest.approx((0.25, COLLISION_HEIGHT))
        lo, hi = client.getAABB(body, -1)
        np.testing.assert_allclose(np.subtract(hi, lo)[:2], 0.5, atol=0.05)
        assert 0.5 * (lo[2] + hi[2]) == pytest.approx(2.0 + COLLISION_CENTRE_ABOVE_CG, abs=0.01)
        info = client.getDynamicsInfo(body, -1)
        assert info[0] == pytest.approx(0.977)
        np.testing.assert_allclose(info[2], [0.0059, 0.0187, 0.0030])
    finally:
        client.disconnect()


def test_open_loop_response_converges_at_default_rate() -> None:
    coarse = simulate_pybullet(CoaxialHelicopter(), DEFAULT_PHYSICS_HZ, 10.0, doublet_schedule)
    fine = simulate_pybullet(CoaxialHelicopter(), 2 * DEFAULT_PHYSICS_HZ, 10.0, doublet_schedule)
    # The response stays bounded: attitude is neutral and the doublets cancel (see the docs).
    assert np.abs(fine[:, 6:8]).max() < 0.1 and np.abs(fine[:, 3:6]).max() < 1.0
    # The quadrotor's measure: the pose changes by under 1.2 % (1.15 % in roll; the set as
    # printed, twice as damped in roll and pitch, under 1 %; see docs/coaxial_model.md).
    assert pose_change(coarse, fine) < 0.012
    change = relative_change(coarse, fine)
    for name, (peak, rms) in change.items():
        if name == "body rates":
            # The fastest states: first-order error, under 2 % at the peaks of the doublets
            # (the yaw rate at the rudder reversal; see docs/coaxial_model.md).
            assert peak < 0.02 and rms < 0.01, (name, peak, rms)
        else:
            assert peak < 0.01, (name, peak)
    # First-order convergence: doubling the rate again halves the change.
    finer = simulate_pybullet(CoaxialHelicopter(), 4 * DEFAULT_PHYSICS_HZ, 10.0, doublet_schedule)
    again = relative_change(fine, finer)
    for name in ("attitude", "body rates", "velocity"):
        assert change[name][0] / again[name][0] == pytest.approx(2.0, rel=0.15), name


# ---------------------------------------------------------------------------- randomisation
BOUNDS = RandomizationBounds(mass=(0.9, 1.1), inertia=(0.8, 1.2), gains=(0.85, 1.15))


def test_randomisation_is_seeded_and_bounded(heli: CoaxialHelicopter) -> None:
    np.random.seed(123)  # noqa: NPY002 - to check below that the legacy global generator is not drawn from
    a = heli.randomized(np.random.default_rng(3), BOUNDS)
    b = heli.randomized(np.random.default_rng(3), BOUNDS)
    c = heli.randomized(np.random.default_rng(4), BOUNDS)
    assert np.random.random() == np.random.RandomState(123).random()  # noqa: NPY002
    assert a.params == b.params and a.params != c.params
    nominal = heli.params
    assert 0.9 <= a.params.mass / nominal.mass <= 1.1
    for name in ("j_xx", "j_yy", "j_zz"):
        assert 0.8 <= getattr(a.params, name) / getattr(nominal, name) <= 1.2
    scaled = ("k_t_up", "k_t_dw", "k_q_up", "k_q_dw", "k_beta", "k_a")
    factors = [getattr(a.params, n) / getattr(nominal, n) for n in scaled]
    assert all(0.85 <= f <= 1.15 for f in factors) and len(set(factors)) == len(factors)
    unchanged = (
        {f.name for f in dataclasses.fields(CoaxialParams)} - set(scaled) - {"mass", "j_xx", "j_yy", "j_zz"}
    )
    assert all(getattr(a.params, n) == getattr(nominal, n) for n in unchanged)
    # Each draw is its own hover trim.
    x0, u0 = a.trim_state()
    np.testing.assert_allclose(a.derivative(x0, u0), 0.0, atol=1e-9)


def test_unit_bounds_reproduce_the_nominal_airframe(heli: CoaxialHelicopter) -> None:
    assert heli.randomized(np.random.default_rng(0), RandomizationBounds()).params == heli.params
