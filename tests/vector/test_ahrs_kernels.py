"""The compiled scalar parts of the batched IMU sample against the single path's ``math`` code."""

from __future__ import annotations

import math

import numpy as np

from uav_envs.frames import euler_to_rotation, rotation_to_euler
from uav_envs.sensors._ahrs_kernels import euler_and_decay, python_mod, wrap_attitude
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
