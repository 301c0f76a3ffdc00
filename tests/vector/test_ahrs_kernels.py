"""The compiled scalar parts of the batched IMU sample against the single path's ``math`` code."""

from __future__ import annotations

import math

import numpy as np

from uav_envs.frames import euler_to_rotation, rotation_to_euler
from uav_envs.sensors._ahrs_kernels import (
    ahrs_errors,
    euler_and_decay,
    inertial_errors,
    python_mod,
    wrap_attitude,
)
from uav_envs.sensors.attitude import wrap_angle


def _bits(x: float) -> bytes:
    return np.float64(x).tobytes()


def test_python_mod_equals_cpython_float_modulo() -> None:
    rng = np.random.default_rng(0)
    two_pi = 2.0 * math.pi
    values = np.concatenate(
        [
            rng.uniform(-50.0, 50.0, 4000),
            rng.normal(0.0, 1e6, 500),
            np.arange(-8, 9) * two_pi,  # exact multiples: a zero remainder of either sign
            np.arange(-8, 9) * math.pi,
            [0.0, -0.0, 1e-300, -1e-300, math.pi, -math.pi, math.nextafter(two_pi, 0.0), math.inf, math.nan],
        ]
    )
    for x in values.tolist():
        for y in (two_pi, -two_pi, 1.0):
            got, want = python_mod(x, y), x % y
            if math.isnan(want):  # inf or NaN: a NaN either way (its sign bit is the FPU's)
                assert math.isnan(got), (x, y)
            else:
                assert _bits(got) == _bits(want), (x, y)


def test_wrap_attitude_equals_wrap_angle_and_the_pitch_clip() -> None:
    rng = np.random.default_rng(1)
    rows = np.concatenate(
        [
            rng.uniform(-10.0, 10.0, (3000, 3)),
            [[math.pi, math.pi / 2, -math.pi], [-math.pi, -math.pi / 2, math.pi], [0.0, -0.0, -0.0]],
            [[math.nan, math.nan, 3 * math.pi], [1.0, 2.0, -3 * math.pi]],
        ]
    )
    got = wrap_attitude(rows)
    half_pi = math.pi / 2
    for k, (roll, pitch, yaw) in enumerate(rows.tolist()):
        want = np.array([wrap_angle(roll), min(half_pi, max(-half_pi, pitch)), wrap_angle(yaw)])
        nan = np.isnan(want)
        assert np.array_equal(nan, np.isnan(got[k])), (roll, pitch, yaw)
        assert want[~nan].tobytes() == got[k][~nan].tobytes(), (roll, pitch, yaw)


def test_euler_and_decay_equal_rotation_to_euler_and_math_exp() -> None:
    rng = np.random.default_rng(2)
    n = 2000
    rotation = np.stack([euler_to_rotation(*rng.uniform(-3.2, 3.2, 3)) for _ in range(n)])
    rotation[:5, 2, 0] = [1.0, -1.0, 1.0 + 1e-15, -1.0 - 1e-15, 0.0]  # the clip of asin's argument
    dts = np.concatenate([rng.uniform(-0.01, 0.05, n - 3), [0.0, -0.0, -1e-3]])
    tau = 0.7
    angles, decay = euler_and_decay(rotation, dts, tau)
    for k in range(n):
        assert rotation_to_euler(rotation[k]).tobytes() == angles[k].tobytes(), k
        assert _bits(decay[k]) == _bits(math.exp(-max(float(dts[k]), 0.0) / tau)), k


def _special_rows(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    """Rows ``(n, 3)`` of normals times ``scale`` with exact and signed zeros, NaNs and huge
    values mixed in (what the clips and comparisons must treat as numpy does)."""
    x = rng.normal(0.0, scale, (n, 3))
    x[::17] = 0.0
    x[5::19] = -0.0
    x[7::23, 1] = math.nan
    x[3::29, 2] = 1e300
    x[11::31, 0] = -1e300
    return x


def test_inertial_errors_equal_the_numpy_bias_walk_and_clip() -> None:
    # The batched InertialErrorModel.apply before it was compiled: numpy element-wise, np.clip.
    rng = np.random.default_rng(3)
    n = 4000
    truth, bias = _special_rows(rng, n, 20.0), _special_rows(rng, n, 0.1)
    walk, white = rng.standard_normal((n, 3)), rng.standard_normal((n, 3))
    dts = rng.uniform(0.0, 0.02, n)
    dts[::13] = 0.0
    dts[1::13] = -0.0
    dts[2::13] = -1e-3  # max(dt, 0): no walk
    s_walk, sigma, fs = 0.7 * 1.3e-3, 0.7 * 2.1e-3 * math.sqrt(100.0), 18.0
    step = np.array([s_walk * math.sqrt(max(dt, 0.0)) for dt in dts.tolist()])
    want_bias = bias + step[:, None] * walk
    want = np.clip(truth + want_bias + sigma * white, -fs, fs)
    got_bias, got = inertial_errors(truth, bias, dts, walk, white, s_walk, sigma, fs)
    assert got_bias.tobytes() == want_bias.tobytes()
    assert got.tobytes() == want.tobytes()


def test_ahrs_errors_equal_the_numpy_spread_error_and_clip() -> None:
    # The batched AhrsAttitudeModel.update before it was compiled: numpy element-wise,
    # np.where for the level's min / max, np.clip, then wrap_attitude.
    rng = np.random.default_rng(4)
    n = 4000
    a_ng = np.abs(rng.normal(0.0, 8.0, n))
    w_norm = np.abs(rng.normal(0.0, 2.0, n))
    a_ng[::37] = math.nan
    w_norm[::41] = 0.0
    phi = rng.uniform(0.9, 1.0, n)
    phi[::43] = 1.0
    errors, draws = _special_rows(rng, n, 0.02), rng.standard_normal((n, 3))
    true_euler = rng.uniform(-3.2, 3.2, (n, 3))
    yaw = rng.normal(0.0, 0.1, n)
    yaw[::7] = 0.0
    ref_acc, ref_rate, scale, static, dynamic, sigmas = 9.81, 3.0, 0.8, 0.004, 0.02, 2.0
    constants = np.array([ref_acc, ref_rate, scale, static, dynamic - static, sigmas])
    level = a_ng / ref_acc + w_norm / ref_rate
    level = np.where(level < 1.0, level, 1.0)
    level = np.where(level > 0.0, level, 0.0)
    level = np.where(level < 1.0, level, 1.0)
    sigma = scale * ((static + (dynamic - static) * level) / sigmas)
    noise = sigma * np.sqrt(1.0 - phi * phi)
    bounds = (3.0 * sigma)[:, None]
    want_error = phi[:, None] * errors + noise[:, None] * draws
    euler = true_euler + np.clip(want_error, -bounds, bounds)
    euler[:, 2] += yaw
    want = wrap_attitude(euler)
    got_error, got = ahrs_errors(a_ng, w_norm, phi, errors, draws, true_euler, yaw, constants)
    assert got_error.tobytes() == want_error.tobytes()
    assert np.array_equal(np.isnan(got), np.isnan(want))
    assert got[~np.isnan(want)].tobytes() == want[~np.isnan(want)].tobytes()
