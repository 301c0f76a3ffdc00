"""Compiled scalar parts of the batched IMU sample (:func:`uav_envs.sensors.imu.sample_imus`).

The AHRS attitude of :class:`~uav_envs.sensors.attitude.AhrsAttitudeModel` needs, per IMU, the
true Euler angles (``rotation_to_euler``'s ``atan2`` / ``asin``), the error's decay
``exp(-dt / tau)`` and, after the error, the angle wrap of ``wrap_angle``; ``numpy``'s versions
of these functions may differ from ``math``'s in the last bit. These loops compute them with
the C library's functions, which ``math`` calls too, compiled by ``numba`` without fast-math,
in the scalar code's operations and order, ``min`` / ``max`` as Python evaluates them and the
float ``%`` as CPython computes it, so every float equals the single path's.

Imported only by the batched sample, so that a single environment does not load ``numba``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from uav_envs.frames import FloatArray


@numba.njit(cache=True, nogil=True)
def euler_rows(rotation: FloatArray) -> FloatArray:
    """:func:`uav_envs.frames.rotation_to_euler` of rotations ``(N, 3, 3)``, to the bit: the
    same ``asin`` / ``atan2`` calls of the C library, ``max(-1.0, min(1.0, r20))`` as Python
    evaluates it. Returns ``(N, 3)``: roll, pitch, yaw [rad]."""
    n = rotation.shape[0]
    out = np.empty((n, 3))
    for k in range(n):
        r20 = rotation[k, 2, 0]
        x = r20 if r20 < 1.0 else 1.0  # min(1.0, r20)
        x = x if x > -1.0 else -1.0  # max(-1.0, x)
        out[k, 0] = math.atan2(rotation[k, 2, 1], rotation[k, 2, 2])
        out[k, 1] = -math.asin(x)
        out[k, 2] = math.atan2(rotation[k, 1, 0], rotation[k, 0, 0])
    return out


@numba.njit(cache=True, nogil=True)
def euler_and_decay(
    rotation: FloatArray, dts: FloatArray, correlation_time: float
) -> tuple[FloatArray, FloatArray]:
    """The true Euler angles of sensor-to-NED rotations and the attitude error's decay.

    Args:
        rotation: Rotations ``(B, 3, 3)``.
        dts: Time since each IMU's previous sample ``(B,)`` [s].
        correlation_time: The error's correlation time [s].

    Returns:
        ``(B, 3)``: ``rotation_to_euler`` of each (roll, pitch, yaw [rad]), and ``(B,)``:
        ``exp(-max(dt, 0) / correlation_time)``.
    """
    b = rotation.shape[0]
    angles = euler_rows(rotation)
    decay = np.empty(b)
    for k in range(b):
        dt = dts[k]
        dt = 0.0 if dt < 0.0 else dt  # max(dt, 0.0)
        decay[k] = math.exp(-dt / correlation_time)
    return angles, decay


@numba.njit(cache=True, nogil=True)
def python_mod(a: float, b: float) -> float:
    """``a % b`` of two floats as CPython computes it (``fmod``, then the sign of ``b``)."""
    mod = np.fmod(a, b)  # exact: any correct fmod gives these bits
    if mod != 0.0:
        if (b < 0.0) != (mod < 0.0):
            mod += b
    else:
        mod = math.copysign(0.0, b)
    return mod


@numba.njit(cache=True, nogil=True)
def wrap_attitude(euler: FloatArray) -> FloatArray:
    """Rows ``(roll, pitch, yaw)`` with the roll and yaw wrapped to ``[-pi, pi)``
    (``wrap_angle``) and the pitch clipped to ``[-pi/2, pi/2]`` (``min(pi/2, max(-pi/2, .))``)."""
    b = euler.shape[0]
    out = np.empty((b, 3))
    pi = math.pi
    two_pi = 2.0 * math.pi
    half_pi = math.pi / 2
    for k in range(b):
        out[k, 0] = python_mod(euler[k, 0] + pi, two_pi) - pi
        p = euler[k, 1]
        p = p if p > -half_pi else -half_pi
        out[k, 1] = p if p < half_pi else half_pi
        out[k, 2] = python_mod(euler[k, 2] + pi, two_pi) - pi
    return out


@numba.njit(cache=True, nogil=True)
def _clip(x: float, lo: float, hi: float) -> float:
    """``numpy.clip`` of one float: its ``min(max(x, lo), hi)``, each keeping a NaN ``x``."""
    if not math.isnan(x):
        x = x if x > lo else lo
    if not math.isnan(x):
        x = x if x < hi else hi
    return x


@numba.njit(cache=True, nogil=True)
def inertial_errors(
    truth: FloatArray,
    bias: FloatArray,
    dts: FloatArray,
    walk: FloatArray,
    white: FloatArray,
    walk_scale: float,
    sigma: float,
    full_scale: float,
) -> tuple[FloatArray, FloatArray]:
    """``InertialErrorModel.apply`` of ``B`` models with the same figures, element-wise in its
    order: the bias ``bias + (walk_scale * sqrt(max(dt, 0))) * walk``, then
    ``clip(truth + bias + sigma * white, -full_scale, full_scale)``.

    Args:
        truth: True values ``(B, 3)``.
        bias: The models' biases ``(B, 3)``.
        dts: Each model's time since its previous sample ``(B,)`` [s].
        walk: The bias walk's draws ``(B, 3)``.
        white: The white noise's draws ``(B, 3)``.
        walk_scale: ``noise_scale * bias_walk``.
        sigma: ``noise_scale * noise_density * sqrt(rate_hz)``.
        full_scale: The saturation.

    Returns:
        The new biases ``(B, 3)`` and the measured values ``(B, 3)``.
    """
    b = truth.shape[0]
    new_bias = np.empty((b, 3))
    out = np.empty((b, 3))
    for k in range(b):
        dt = dts[k]
        dt = 0.0 if dt < 0.0 else dt  # max(dt, 0.0): NaN kept
        step = walk_scale * math.sqrt(dt)
        for i in range(3):
            nb = bias[k, i] + step * walk[k, i]
            new_bias[k, i] = nb
            out[k, i] = _clip(truth[k, i] + nb + sigma * white[k, i], -full_scale, full_scale)
    return new_bias, out


@numba.njit(cache=True, nogil=True)
def ahrs_errors(
    a_ng: FloatArray,
    w_norm: FloatArray,
    phi: FloatArray,
    errors: FloatArray,
    draws: FloatArray,
    true_euler: FloatArray,
    yaw_bias: FloatArray,
    constants: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """``AhrsAttitudeModel.update`` of ``B`` models with the same figures after the decay, then
    the reading's wrap, element-wise in its order: the spread's level ``min(1, max(0, min(1,
    a / a_ref + w / w_ref)))``, ``sigma = noise_scale * ((static + (dynamic - static) * level) /
    sigmas)``, the error ``phi * error + sigma * sqrt(1 - phi^2) * draw`` clipped to
    ``+-3 sigma`` and added to the true angles, the yaw bias added, then :func:`wrap_attitude`.

    Args:
        a_ng: Non-gravitational accelerations ``(B,)`` [m/s^2].
        w_norm: Angular rate magnitudes ``(B,)`` [rad/s].
        phi: The error's decays ``(B,)``.
        errors: The models' errors ``(B, 3)`` [rad].
        draws: Their draws ``(B, 3)``.
        true_euler: True angles ``(B, 3)`` [rad].
        yaw_bias: Yaw biases ``(B,)`` [rad].
        constants: ``(reference_acceleration, reference_rate, noise_scale, static_accuracy,
            dynamic_accuracy - static_accuracy, accuracy_sigmas)``.

    Returns:
        The new errors ``(B, 3)`` and the attitude readings ``(B, 3)``.
    """
    ref_acc, ref_rate, noise_scale, static, spread, sigmas = (
        constants[0],
        constants[1],
        constants[2],
        constants[3],
        constants[4],
        constants[5],
    )
    b = a_ng.shape[0]
    error = np.empty((b, 3))
    euler = np.empty((b, 3))
    for k in range(b):
        level = a_ng[k] / ref_acc + w_norm[k] / ref_rate
        level = level if level < 1.0 else 1.0
        level = level if level > 0.0 else 0.0
        level = level if level < 1.0 else 1.0
        sigma = noise_scale * ((static + spread * level) / sigmas)
        p = phi[k]
        noise = sigma * math.sqrt(1.0 - p * p)
        bound = 3.0 * sigma
        for i in range(3):
            e = p * errors[k, i] + noise * draws[k, i]
            error[k, i] = e
            euler[k, i] = true_euler[k, i] + _clip(e, -bound, bound)
        euler[k, 2] += yaw_bias[k]
    return error, wrap_attitude(euler)
