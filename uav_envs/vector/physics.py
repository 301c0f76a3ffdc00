"""The physics sub-steps of several vehicles' control steps, interleaved and batched.

:func:`advance_together` is :meth:`uav_envs.world.World.advance` of several single-vehicle
worlds at once, sub-step by sub-step: every vehicle's wrench of a sub-step is computed in one
compiled call, then each world applies it and runs PyBullet's ``stepSimulation``, and the
sensors' hooks get the vehicles' states from one batched conversion. The vehicles share no
physics (each still has its own world); what is shared is the Python arithmetic around the
engine:

* one read of each body's pose and velocity per sub-step (after ``stepSimulation``) serves the
  sensors' hook of that sub-step, the next sub-step's wrench and the step's end state; a single
  environment reads them again for each of these (:func:`~uav_envs.world.body.push_wrench`,
  :func:`~uav_envs.state.read_state`), and gets the same floats, since nothing moves the body
  in between;
* :func:`batched_states` is :func:`uav_envs.state.read_state` over ``N`` vehicles, to the bit:
  element-wise operations in the scalar code's order, stacked ``matmul`` where the single code
  multiplies 3 x 3 matrices (the same kernel per matrix), and the C library's ``asin`` /
  ``atan2`` that ``math`` calls, compiled (``numpy``'s differ from them in the last bit);
* :class:`AirframeBatch` is :func:`uav_envs.world.body.push_wrench`'s arithmetic (the
  kinematics, the airframe's ``substep`` and the frame change of the wrench) for ``N``
  quadrotors or ``N`` coaxial helicopters in one compiled call, to the bit: the scalar code's
  operations in its order, compiled by ``numba`` without fast-math (no fused multiply-adds, no
  reordering), with the C library's ``asin``, ``atan2``, ``sin``, ``cos`` and ``sqrt``, which
  ``math`` calls too, and ``math.remainder`` as CPython computes it. (The quadrotor's arithmetic
  in ``numpy`` columns was bit-equal as well, but at 16 vehicles cost more than the scalar
  code: some 60 array calls of about a microsecond each.) Other or mixed airframes keep their
  own scalar ``substep`` inside the batched loop.

Nothing else changes: the contacts, the sensors' hooks and the step's end run the single
environment's code per vehicle, in each vehicle's own order, so every vehicle's numbers equal
those of its own :meth:`~uav_envs.world.World.advance`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numba
import numpy as np

from uav_envs.frames import C_FLIP, GRAVITY, FloatArray, bullet_to_ned_kinematics, frd_to_bullet_world
from uav_envs.sensors._ahrs_kernels import euler_rows as _euler_rows
from uav_envs.state import VehicleState
from uav_envs.vehicles.coaxial.model import CoaxialHelicopter
from uav_envs.vehicles.quadrotor.model import MIN_TILT_COSINE, Quadrotor
from uav_envs.world.world import Contact, PoseRecord, StepResult, SubstepHook, World

#: PyBullet's raw reads of one body: ``((position, quaternion), (linear, angular))``, z-up world.
RawRead = tuple[PoseRecord, tuple[tuple[float, float, float], tuple[float, float, float]]]


def read_raw(client: Any, body: int) -> RawRead:
    """A body's pose and velocity as PyBullet returns them (the two calls of ``read_state``)."""
    return client.getBasePositionAndOrientation(body), client.getBaseVelocity(body)


def _flat(raws: Sequence[RawRead]) -> FloatArray:
    """Raw reads as rows ``(N, 13)``: position, quaternion, linear and angular velocity."""
    return np.array([(*p, *q, *v, *w) for (p, q), (v, w) in raws], dtype=np.float64).reshape(-1, 13)


def batched_states(raws: Sequence[RawRead]) -> list[VehicleState]:
    """:func:`uav_envs.state.read_state` of ``N`` raw reads, to the bit.

    Args:
        raws: ``N`` reads of :func:`read_raw`.

    Returns:
        The ``N`` states (their arrays are rows of batch arrays built for this call).
    """
    return _states_of(_flat(raws))


@numba.njit(cache=True, nogil=True)
def _quaternion_matrices(flat: FloatArray) -> FloatArray:
    """:func:`uav_envs.frames.quaternion_to_matrix` of the quaternions of raw-read rows
    ``(N, 13)`` (columns 3-6, ``x, y, z, w``), entry by entry: ``1 - 2 * (...)`` and
    ``2 * (...)`` in the scalar code's order, compiled without fast-math (the same floats as
    the element-wise ``numpy`` operations). Returns ``(N, 3, 3)``."""
    n = flat.shape[0]
    q = np.empty((n, 3, 3))
    for k in range(n):
        x, y, z, w = flat[k, 3], flat[k, 4], flat[k, 5], flat[k, 6]
        q[k, 0, 0] = 1.0 - 2.0 * (y * y + z * z)
        q[k, 0, 1] = 2.0 * (x * y - z * w)
        q[k, 0, 2] = 2.0 * (x * z + y * w)
        q[k, 1, 0] = 2.0 * (x * y + z * w)
        q[k, 1, 1] = 1.0 - 2.0 * (x * x + z * z)
        q[k, 1, 2] = 2.0 * (y * z - x * w)
        q[k, 2, 0] = 2.0 * (x * z - y * w)
        q[k, 2, 1] = 2.0 * (y * z + x * w)
        q[k, 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return q


def _states_of(flat: FloatArray) -> list[VehicleState]:
    """:func:`batched_states` of raw reads as rows ``(N, 13)`` (:func:`_flat`)."""
    pos, ang, lin = flat[:, 0:3], flat[:, 10:13], flat[:, 7:10]
    # uav_envs.frames.quaternion_to_matrix of each (compiled, element-wise), then the frames'
    # products as stacked matmul (the same kernel per matrix as the scalar code's).
    q = _quaternion_matrices(flat)
    rotation = C_FLIP @ q @ C_FLIP
    omega = (C_FLIP @ ang[:, :, None])[:, :, 0]
    position = (C_FLIP @ pos[:, :, None])[:, :, 0]
    velocity = (C_FLIP @ lin[:, :, None])[:, :, 0]
    body_rates = (rotation.transpose(0, 2, 1) @ omega[:, :, None])[:, :, 0]
    # uav_envs.frames.rotation_to_euler with the C library's asin / atan2, which math calls
    # (numpy's differ in the last bit), compiled.
    euler = _euler_rows(rotation)
    new, states = object.__new__, []
    for p, v, e, w, r in zip(position, velocity, euler, body_rates, rotation, strict=True):
        # VehicleState(p, v, e, w, r): the same fields, without the frozen dataclass's
        # __init__ (one object.__setattr__ a field; a state is built per vehicle and sub-step).
        state = new(VehicleState)
        state.__dict__.update(position=p, velocity=v, euler=e, body_rates=w, rotation=r)
        states.append(state)
    return states


#: The per-vehicle constants of :func:`_quadrotor_substeps`, in its order (attribute readers).
_QUAD_CONSTANTS: tuple[Callable[[Quadrotor], float], ...] = (
    lambda a: a._g_ail,
    lambda a: a._g_ele,
    lambda a: a._g_thr,
    lambda a: a._g_rud,
    lambda a: a.params.heave_pole,
    lambda a: a.params.heave_ki,
    lambda a: a.params.heave_kp,
    lambda a: a.params.heave_integral_limit,
    lambda a: a._mass_board,
    lambda a: a.params.max_thrust,
    lambda a: a.apparent_mass,
    lambda a: a._tau_am,
    lambda a: a.drag_horizontal,
    lambda a: a.params.drag_vertical,
    lambda a: a._kp_x,
    lambda a: a._kd_x,
    lambda a: a._kp_y,
    lambda a: a._kd_y,
    lambda a: a._kr,
    lambda a: a.params.max_roll_pitch_torque,
    lambda a: a.params.max_yaw_torque,
    lambda a: a._a,
    lambda a: a._b,
    lambda a: a._b_yaw,
)


@numba.njit(cache=True, nogil=True)
def _kinematics(raw: FloatArray, k: int) -> tuple[float, ...]:
    """Row ``k`` of ``raw`` as :func:`uav_envs.frames.bullet_to_ned_kinematics` computes it, to the bit.

    Returns the body-to-PyBullet-world rotation's entries ``b00 .. b22`` (the NED rotation's are
    these with the signs of :data:`uav_envs.frames.C_FLIP`), the FRD body rates ``p, q, r``
    [rad/s], pitch and roll [rad].
    """
    qx, qy, qz, qw = raw[k, 3], raw[k, 4], raw[k, 5], raw[k, 6]
    b00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    b01 = 2.0 * (qx * qy - qz * qw)
    b02 = 2.0 * (qx * qz + qy * qw)
    b10 = 2.0 * (qx * qy + qz * qw)
    b11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    b12 = 2.0 * (qy * qz - qx * qw)
    b20 = 2.0 * (qx * qz - qy * qw)
    b21 = 2.0 * (qy * qz + qx * qw)
    b22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    on, oe, od = raw[k, 10], -raw[k, 11], -raw[k, 12]
    p_rate = b00 * on + -b10 * oe + -b20 * od
    q_rate = -b01 * on + b11 * oe + b21 * od
    r_rate = -b02 * on + b12 * oe + b22 * od
    r20 = -b20
    theta = -math.asin(1.0 if r20 > 1.0 else -1.0 if r20 < -1.0 else r20)
    phi = math.atan2(b21, b22)
    return b00, b01, b02, b10, b11, b12, b20, b21, b22, p_rate, q_rate, r_rate, theta, phi


@numba.njit(cache=True, nogil=True)
def _quadrotor_substeps(
    raw: FloatArray, internal: FloatArray, sticks: FloatArray, wind: FloatArray, c: FloatArray, dt: float
) -> FloatArray:
    """Push of ``N`` quadrotors for one sub-step, compiled: row ``k`` is, to the bit,
    :func:`uav_envs.world.body.push_wrench`'s force and torque in PyBullet's world frame
    (:func:`~uav_envs.frames.bullet_to_ned_kinematics`, :meth:`Quadrotor.substep
    <uav_envs.vehicles.quadrotor.Quadrotor.substep>`, :func:`~uav_envs.frames.frd_to_bullet_world`:
    the same scalar operations in the same order, ``math``'s functions, no fast-math). The
    internal states ``(N, 9)`` are stepped in place.

    Args:
        raw: PyBullet reads ``(N, 13)``: position, quaternion ``(x, y, z, w)``, linear and
            angular velocity (z-up world).
        internal: Internal states ``(N, 9)``.
        sticks: Held sticks ``(N, 4)``.
        wind: Air velocity NED ``(N, 3)`` (zeros for still air: ``v - 0`` is ``v``).
        c: The constants ``(N, 24)`` of :data:`_QUAD_CONSTANTS`.
        dt: Physics sub-step [s].

    Returns:
        ``(N, 6)``: force [N] then torque [N m], PyBullet world frame.
    """
    n = raw.shape[0]
    out = np.empty((n, 6))
    for k in range(n):
        b00, b01, b02, b10, b11, b12, b20, b21, b22, p_rate, q_rate, r_rate, theta, phi = _kinematics(raw, k)
        r10, r20, r01, r02 = -b10, -b20, -b01, -b02
        r00, r11, r12, r21, r22 = b00, b11, b12, b21, b22
        vn, ve, vd = raw[k, 7], -raw[k, 8], -raw[k, 9]
        i0, i1, i2, i3, i4 = internal[k, 0], internal[k, 1], internal[k, 2], internal[k, 3], internal[k, 4]
        i5, i6, i7, i8 = internal[k, 5], internal[k, 6], internal[k, 7], internal[k, 8]
        s0, s1, s2, s3 = sticks[k, 0], sticks[k, 1], sticks[k, 2], sticks[k, 3]
        g_ail, g_ele, g_thr, g_rud = c[k, 0], c[k, 1], c[k, 2], c[k, 3]
        heave_pole, heave_ki, heave_kp, lim = c[k, 4], c[k, 5], c[k, 6], c[k, 7]
        mass_board, max_thrust, apparent_mass, tau_am = c[k, 8], c[k, 9], c[k, 10], c[k, 11]
        drag_h, drag_v = c[k, 12], c[k, 13]
        kp_x, kd_x, kp_y, kd_y, kr = c[k, 14], c[k, 15], c[k, 16], c[k, 17], c[k, 18]
        lrp, lyaw, a, b, b_yaw = c[k, 19], c[k, 20], c[k, 21], c[k, 22], c[k, 23]
        # Quadrotor._thrust
        dw_ref = -heave_pole * i5 + g_thr * s2
        integral = heave_ki * i6
        integral = lim if integral > lim else -lim if integral < -lim else integral
        accel = GRAVITY - dw_ref + heave_kp * (vd - i5) + integral
        thrust = mass_board * accel / (r22 if r22 > MIN_TILT_COSINE else MIN_TILT_COSINE)
        thrust = 0.0 if thrust < 0.0 else max_thrust if thrust > max_thrust else thrust
        # Quadrotor._force
        an, ae, ad = vn - wind[k, 0], ve - wind[k, 1], vd - wind[k, 2]
        kam = apparent_mass / tau_am
        fn = -kam * (vn - i7)
        fe = -kam * (ve - i8)
        ub = r00 * an + r10 * ae + r20 * ad
        vb = r01 * an + r11 * ae + r21 * ad
        wb = r02 * an + r12 * ae + r22 * ad
        fx = -drag_h * ub + r00 * fn + r10 * fe
        fy = -drag_h * vb + r01 * fn + r11 * fe
        fz = -drag_v * wb + r02 * fn + r12 * fe - thrust
        # Quadrotor._internal_rates
        lc = kp_x * (i0 - phi) - kd_x * p_rate
        mc = kp_y * (i1 - theta) - kd_y * q_rate
        nc = kr * (g_rud * s3 - r_rate)
        lc = lrp if lc > lrp else -lrp if lc < -lrp else lc
        mc = lrp if mc > lrp else -lrp if mc < -lrp else mc
        nc = lyaw if nc > lyaw else -lyaw if nc < -lyaw else nc
        err = vd - i5
        integral = heave_ki * i6
        if (integral >= lim and err > 0.0) or (integral <= -lim and err < 0.0):
            err = 0.0
        inv_tau = 1.0 / tau_am
        internal[k, 0] = i0 + dt * (a * (g_ail * s0 - i0))
        internal[k, 1] = i1 + dt * (a * (g_ele * s1 - i1))
        internal[k, 2] = i2 + dt * (b * (lc - i2))
        internal[k, 3] = i3 + dt * (b * (mc - i3))
        internal[k, 4] = i4 + dt * (b_yaw * (nc - i4))
        internal[k, 5] = i5 + dt * (-heave_pole * i5 + g_thr * s2)
        internal[k, 6] = i6 + dt * err
        internal[k, 7] = i7 + dt * (inv_tau * (vn - i7))
        internal[k, 8] = i8 + dt * (inv_tau * (ve - i8))
        # frd_to_bullet_world of the force and of the torque (i2, i3, i4 before the step)
        out[k, 0] = r00 * fx + r01 * fy + r02 * fz
        out[k, 1] = -r10 * fx - r11 * fy - r12 * fz
        out[k, 2] = -r20 * fx - r21 * fy - r22 * fz
        out[k, 3] = r00 * i2 + r01 * i3 + r02 * i4
        out[k, 4] = -r10 * i2 - r11 * i3 - r12 * i4
        out[k, 5] = -r20 * i2 - r21 * i3 - r22 * i4
    return out


class AirframeBatch:
    """:func:`uav_envs.world.body.push_wrench` of ``N`` airframes of one kind for one sub-step,
    in one compiled call (the same bits as each airframe's own).

    Args:
        airframes: The airframes, all :class:`~uav_envs.vehicles.quadrotor.Quadrotor` or all
            :class:`~uav_envs.vehicles.coaxial.CoaxialHelicopter` (their gains and parameters are
            read once, here).

    Raises:
        TypeError: For another mix (:func:`batch_for` tells whether there is a batch).
    """

    def __init__(self, airframes: Sequence[Any]) -> None:
        self.airframes = tuple(airframes)
        kinds = {type(a) for a in self.airframes}
        rows: list[list[float]]
        if kinds == {Quadrotor}:
            rows = [[f(a) for f in _QUAD_CONSTANTS] for a in self.airframes]
            self._kernel = _quadrotor_substeps
        elif kinds == {CoaxialHelicopter}:
            rows = [_coaxial_constants(a) for a in self.airframes]
            self._kernel = _coaxial_substeps
        else:
            raise TypeError(f"AirframeBatch: no compiled push for {sorted(k.__name__ for k in kinds)}")
        self.constants = np.array(rows, dtype=np.float64)

    def matches(self, airframes: Sequence[Any]) -> bool:
        """Whether this batch was built for exactly these airframe objects."""
        return len(airframes) == len(self.airframes) and all(
            a is b for a, b in zip(airframes, self.airframes, strict=True)
        )

    def push(
        self,
        raws: Sequence[RawRead] | FloatArray,
        internal: FloatArray,
        sticks: FloatArray,
        dt: float,
        wind: FloatArray,
    ) -> FloatArray:
        """One sub-step of every airframe.

        Args:
            raws: The bodies' reads at the sub-step's start (:func:`read_raw`), or those reads
                as rows ``(N, 13)`` (:meth:`SubstepReads.flat`).
            internal: Internal states ``(N, n_internal)``, stepped in place.
            sticks: Held sticks ``(N, 4)``.
            dt: Physics sub-step [s].
            wind: Air velocity NED ``(N, 3)`` [m/s] (zeros for still air).

        Returns:
            ``(N, 6)``: each body's force [N] and torque [N m] in PyBullet's world frame, what
            ``push_wrench`` applies.
        """
        flat = raws if isinstance(raws, np.ndarray) else _flat(raws)
        return self._kernel(flat, internal, sticks, wind, self.constants, dt)


def batch_for(airframes: Sequence[Any], previous: AirframeBatch | None = None) -> AirframeBatch | None:
    """The compiled batch of these airframes: ``previous`` if it was built for them, a new one
    if they are all quadrotors or all coaxial helicopters, else ``None``."""
    if previous is not None and previous.matches(airframes):
        return previous
    kinds = {type(a) for a in airframes}
    return AirframeBatch(airframes) if kinds in ({Quadrotor}, {CoaxialHelicopter}) else None


@numba.njit(cache=True, nogil=True)
def _ieee_remainder(x: float, y: float) -> float:
    """``math.remainder(x, y)`` for finite ``x`` and ``y > 0``: CPython's own algorithm
    (``m_remainder`` of ``Modules/mathmodule.c``; ``fmod`` is exact)."""
    absx, absy = abs(x), abs(y)
    m = np.fmod(absx, absy)
    c = absy - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:
        r = m - 2.0 * np.fmod(0.5 * (absx - m), absy)
    return math.copysign(1.0, x) * r


@numba.njit(cache=True, nogil=True)
def _coaxial_substeps(
    raw: FloatArray, internal: FloatArray, sticks: FloatArray, wind: FloatArray, c: FloatArray, dt: float
) -> FloatArray:
    """:func:`_quadrotor_substeps` for ``N`` coaxial helicopters: row ``k`` is, to the bit,
    :func:`uav_envs.world.body.push_wrench`'s force and torque with
    :meth:`CoaxialHelicopter.substep <uav_envs.vehicles.coaxial.CoaxialHelicopter.substep>`
    (``_flapping``, ``_rates``, ``_wrench`` in their order; ``math.sin``, ``cos``, ``sqrt`` from
    the C library, ``remainder`` as CPython computes it; Python's ``min`` / ``max`` written out
    as it evaluates them). ``internal`` ``(N, 5)`` is stepped in place; ``c`` ``(N, 35)`` holds
    :data:`_COAXIAL_CONSTANTS`.
    """
    two_pi = 2.0 * math.pi
    n = raw.shape[0]
    out = np.empty((n, 6))
    for k in range(n):
        b00, b01, b02, b10, b11, b12, b20, b21, b22, p_rate, q_rate, r_rate, theta, phi = _kinematics(raw, k)
        r10, r20, r01, r02 = -b10, -b20, -b01, -b02
        r00, r11, r12, r21, r22 = b00, b11, b12, b21, b22
        an, ae, ad = raw[k, 7] - wind[k, 0], -raw[k, 8] - wind[k, 1], -raw[k, 9] - wind[k, 2]
        u_air = r00 * an + r10 * ae + r20 * ad
        v_air = r01 * an + r11 * ae + r21 * ad
        w_air = r02 * an + r12 * ae + r22 * ad
        om_up, om_dw, phi_sb, theta_sb, r_fb = (
            internal[k, 0],
            internal[k, 1],
            internal[k, 2],
            internal[k, 3],
            internal[k, 4],
        )
        ail, ele, thr, rud = sticks[k, 0], sticks[k, 1], sticks[k, 2], sticks[k, 3]
        (k_a, k_p, k_i, m_up, om_up_star, m_dw, om_dw_star, inv_tau_mt, inv_tau_sb) = (
            c[k, 0], c[k, 1], c[k, 2], c[k, 3], c[k, 4], c[k, 5], c[k, 6], c[k, 7], c[k, 8],
        )  # fmt: skip
        (a_a_up, a_b_up, a_q_up, b_b_up, b_a_up, b_p_up, a_a_dw, a_b_dw, a_q, b_b_dw, b_a_dw, b_p) = (
            c[k, 9], c[k, 10], c[k, 11], c[k, 12], c[k, 13], c[k, 14],
            c[k, 15], c[k, 16], c[k, 17], c[k, 18], c[k, 19], c[k, 20],
        )  # fmt: skip
        (k_t_up, k_t_dw, vi_scale, h, s_fx, s_fy, s_fz, l_up, l_dw, k_beta, k_q_up, k_q_dw, j_up, j_dw) = (
            c[k, 21], c[k, 22], c[k, 23], c[k, 24], c[k, 25], c[k, 26], c[k, 27],
            c[k, 28], c[k, 29], c[k, 30], c[k, 31], c[k, 32], c[k, 33], c[k, 34],
        )  # fmt: skip
        # CoaxialHelicopter._rates
        yaw_error = k_a * rud - r_rate
        rud_bar = k_p * yaw_error + k_i * r_fb
        x = thr + rud_bar
        x = x if x > -1.0 else -1.0
        d_up = x if x < 1.0 else 1.0
        x = thr - rud_bar
        x = x if x > -1.0 else -1.0
        d_dw = x if x < 1.0 else 1.0
        domega_up = (m_up * d_up + om_up_star - om_up) * inv_tau_mt
        domega_dw = (m_dw * d_dw + om_dw_star - om_dw) * inv_tau_mt
        dphi_sb = _ieee_remainder(phi - phi_sb, two_pi) * inv_tau_sb
        dtheta_sb = (theta - theta_sb) * inv_tau_sb
        # CoaxialHelicopter._flapping
        e_phi = _ieee_remainder(phi_sb - phi, two_pi)
        e_theta = theta_sb - theta
        a_up = a_a_up * e_theta + a_b_up * e_phi - a_q_up * q_rate
        b_up = b_b_up * e_phi + b_a_up * e_theta - b_p_up * p_rate
        a_dw = a_a_dw * ele + a_b_dw * ail - a_q * q_rate
        b_dw = b_b_dw * ail + b_a_dw * ele - b_p * p_rate
        # CoaxialHelicopter._wrench
        t_up = k_t_up * om_up * om_up
        t_dw = k_t_dw * om_dw * om_dw
        sa_up, ca_up = math.sin(a_up), math.cos(a_up)
        sb_up, cb_up = math.sin(b_up), math.cos(b_up)
        sa_dw, ca_dw = math.sin(a_dw), math.cos(a_dw)
        sb_dw, cb_dw = math.sin(b_dw), math.cos(b_dw)
        v_i = math.sqrt(t_dw * vi_scale)
        ca_cb_up, ca_cb_dw = ca_up * cb_up, ca_dw * cb_dw
        mu = abs(u_air)
        mu = mu if mu > v_i else v_i
        mv = abs(v_air)
        mv = mv if mv > v_i else v_i
        mw = abs(w_air)
        mw = mw if mw > v_i else v_i
        fx = -t_up * sa_up - t_dw * sa_dw - h * s_fx * u_air * mu
        fy = t_up * sb_up + t_dw * sb_dw - h * s_fy * v_air * mv
        fz = -t_up * ca_cb_up - t_dw * ca_cb_dw - h * s_fz * w_air * mw
        mx = l_up * t_up * sb_up + l_dw * t_dw * sb_dw + k_beta * (b_up + b_dw)
        my = l_up * t_up * sa_up + l_dw * t_dw * sa_dw + k_beta * (a_up + a_dw)
        mz = k_q_up * om_up * om_up - k_q_dw * om_dw * om_dw + j_up * domega_up - j_dw * domega_dw
        internal[k, 0] = om_up + dt * domega_up
        internal[k, 1] = om_dw + dt * domega_dw
        internal[k, 2] = phi_sb + dt * dphi_sb
        internal[k, 3] = theta_sb + dt * dtheta_sb
        internal[k, 4] = r_fb + dt * yaw_error
        out[k, 0] = r00 * fx + r01 * fy + r02 * fz
        out[k, 1] = -r10 * fx - r11 * fy - r12 * fz
        out[k, 2] = -r20 * fx - r21 * fy - r22 * fz
        out[k, 3] = r00 * mx + r01 * my + r02 * mz
        out[k, 4] = -r10 * mx - r11 * my - r12 * mz
        out[k, 5] = -r20 * mx - r21 * my - r22 * mz
    return out


#: The per-vehicle constants of :func:`_coaxial_substeps`, in its order: entries of the
#: parameters, or (a leading ``_``) the airframe's derived constants.
_COAXIAL_CONSTANTS: tuple[str, ...] = (
    "k_a", "k_p", "k_i", "m_up", "omega_up_star", "m_dw", "omega_dw_star", "_inv_tau_mt", "_inv_tau_sb",
    "a_a_up", "a_b_up", "a_q_up", "b_b_up", "b_a_up", "b_p_up",
    "a_a_dw", "a_b_dw", "a_q", "b_b_dw", "b_a_dw", "b_p",
    "k_t_up", "k_t_dw", "_vi_scale", "_half_rho", "s_fx", "s_fy", "s_fz",
    "l_up", "l_dw", "k_beta", "k_q_up", "k_q_dw", "j_up", "j_dw",
)  # fmt: skip


def _coaxial_constants(airframe: CoaxialHelicopter) -> list[float]:
    """One row of :data:`_COAXIAL_CONSTANTS`."""
    return [
        float(getattr(airframe, name) if name.startswith("_") else getattr(airframe.params, name))
        for name in _COAXIAL_CONSTANTS
    ]


class _Reader:
    """The ``state()`` / ``pose()`` readers of one vehicle's sub-step, served from the sub-step's
    raw reads (the states of all vehicles converted together on the first request)."""

    __slots__ = ("index", "shared")

    def __init__(self, shared: SubstepReads, index: int) -> None:
        self.shared = shared
        self.index = index

    def state(self) -> VehicleState:
        return self.shared.converted(self.index)

    def pose(self) -> PoseRecord:
        return self.shared.raws[self.index][0]


class SubstepReads:
    """The raw reads of all vehicles after one sub-step, and their states, converted for all
    vehicles at once on the first request."""

    __slots__ = ("_flat", "_states", "raws")

    def __init__(self, raws: list[RawRead]) -> None:
        self.raws = raws
        self._flat: FloatArray | None = None
        self._states: list[VehicleState] | None = None

    def flat(self) -> FloatArray:
        """The reads as rows ``(N, 13)`` (position, quaternion, linear and angular velocity),
        built once for the wrench of the next sub-step and the states."""
        if self._flat is None:
            self._flat = _flat(self.raws)
        return self._flat

    def converted(self, i: int) -> VehicleState:
        """Vehicle ``i``'s state (:func:`uav_envs.state.read_state` of its read, to the bit)."""
        if self._states is None:
            self._states = _states_of(self.flat())
        return self._states[i]

    def pose(self, i: int) -> PoseRecord:
        """Vehicle ``i``'s raw pose record (the ``pose()`` of ``World.advance``'s hook)."""
        return self.raws[i][0]


def _direct(bound: Any) -> tuple[Callable[..., Any], int]:
    """A client's PyBullet function as ``(function, client id)``, to be called with the client
    id as its last positional argument: for the client's own binding
    (``functools.partial(pybullet.f, physicsClientId=id)``) the ``pybullet`` function itself,
    which parses a positional id faster than the binding merges its keyword (about 0.4 us of a
    2 us read); for any other callable, one that drops the id again."""
    if isinstance(bound, functools.partial) and not bound.args and set(bound.keywords) == {"physicsClientId"}:
        return bound.func, int(bound.keywords["physicsClientId"])
    return (lambda *args: bound(*args[:-1])), -1


def can_advance_together(world: World, body: int) -> bool:
    """Whether :func:`advance_together` reproduces ``world.advance(body, ...)``: ``body`` is the
    world's only tracked body with an airframe (:meth:`World.step` pushes every airframe's), and
    the world's class builds its contacts as :class:`~uav_envs.world.World` does."""
    vehicles = world._vehicles
    return (
        len(vehicles) == 1
        and body in vehicles
        and vehicles[body].airframe is not None
        and type(world).contacts is World.contacts
    )


def advance_together(
    worlds: Sequence[World],
    bodies: Sequence[int],
    substeps: Sequence[int],
    winds: Sequence[FloatArray | None],
    rates: Sequence[float],
    hooks: Sequence[SubstepHook | None],
    batch: AirframeBatch | None = None,
    record: list[SubstepReads] | None = None,
) -> tuple[list[StepResult], AirframeBatch | None]:
    """``[w.advance(b, n, wind, rate, hook) for ...]`` of single-vehicle worlds, interleaved
    sub-step by sub-step with the arithmetic batched (see the module docstring).

    Args:
        worlds: The worlds, each with one airframe vehicle (:func:`can_advance_together`).
        bodies: Each world's vehicle body.
        substeps: Each world's sub-steps in the step (the same for all).
        winds: Each vehicle's wind NED [m/s] ``(3,)`` for the step, or ``None``.
        rates: Each step's rate for the specific force [Hz].
        hooks: Each vehicle's ``after_substep`` hook, or ``None``.
        batch: The :class:`AirframeBatch` of the previous call (reused while it
            :meth:`~AirframeBatch.matches` the airframes).
        record: A list that gets each sub-step's reads of all the vehicles, in order
            (:class:`SubstepReads`: :meth:`~SubstepReads.converted` and :meth:`~SubstepReads.pose`
            of vehicle ``i``), for the sensors' scheduling after the sub-steps
            (:func:`uav_envs.vector.schedule.schedule_step`) of the vehicles without a hook.

    Returns:
        Each world's :class:`~uav_envs.world.world.StepResult` (equal to its own ``advance``'s
        to the bit), and the airframe batch used (``None`` for airframes of mixed or other kinds,
        which push their own wrenches).

    Raises:
        ValueError: For worlds with different sub-step counts or time steps.
    """
    if len(set(substeps)) > 1 or len({w.timestep for w in worlds}) > 1:
        raise ValueError("advance_together: the worlds must share the sub-step count and time step")
    count, dt = int(substeps[0]), float(worlds[0].timestep)
    for w in worlds:
        w._check_open()
    vehicles = [w._vehicle(b) for w, b in zip(worlds, bodies, strict=True)]
    airframes = [v.airframe for v in vehicles]
    batch = batch_for(airframes, batch)
    compiled = batch is not None
    if compiled:
        internal = np.array([a.internal for a in airframes], dtype=np.float64)  # type: ignore[union-attr]
        sticks = np.array([a.sticks for a in airframes], dtype=np.float64)  # type: ignore[union-attr]
        wind = np.array([(0.0, 0.0, 0.0) if w is None else w for w in winds], dtype=np.float64)
    # Each vehicle's PyBullet functions, bound once for the step (the client binds them once;
    # this saves the attribute lookups of every sub-step), and its contact list.
    calls: list[tuple[Any, ...]] = []
    contacts: list[list[Any]] = []
    for w, b in zip(worlds, bodies, strict=True):
        c = w.client
        found: list[Any] = []  # raw points, then Contact objects (_contacts_of)
        contacts.append(found)
        force, cid = _direct(c.applyExternalForce)
        calls.append(
            (
                w,
                b,
                force,
                _direct(c.applyExternalTorque)[0],
                _direct(c.stepSimulation)[0],
                _direct(c.getBasePositionAndOrientation)[0],
                _direct(c.getBaseVelocity)[0],
                _direct(c.getContactPoints)[0],
                c.WORLD_FRAME,
                w._solid_of_body,
                found,
                cid,
            )
        )
    raws = [(pose(b, cid), velocity(b, cid)) for _, b, _, _, _, pose, velocity, *_, cid in calls]
    hooked = any(hook is not None for hook in hooks)
    shared: SubstepReads | None = None
    for _ in range(count):
        if compiled:
            assert batch is not None
            # The reads as rows: the previous sub-step's, shared with its states when asked.
            flat = _flat(raws) if shared is None else shared.flat()
            wrenches = batch.push(flat, internal, sticks, dt, wind).tolist()
        else:
            wrenches = []
            for raw, airframe, wind_i in zip(raws, airframes, winds, strict=True):
                # uav_envs.world.body.push_wrench from the shared read.
                (pos, quat), (lin, ang) = raw
                k = bullet_to_ned_kinematics(pos, quat, lin, ang)
                fx, fy, fz, mx, my, mz = airframe.substep(k, dt, wind_i)  # type: ignore[union-attr]
                wrenches.append(
                    (frd_to_bullet_world(k.rotation, fx, fy, fz), frd_to_bullet_world(k.rotation, mx, my, mz))
                )
        new_raws = []
        # Vehicle by vehicle (their worlds share nothing): the wrench, World.step's end, the
        # reads after it, and World.touches_static's check (then World.contacts, as advance).
        for entry, raw, w6 in zip(calls, raws, wrenches, strict=True):
            w, b, force, torque, step, pose, velocity, points, frame, solids, found, cid = entry
            if compiled:
                force(b, -1, w6[0:3], raw[0][0], frame, cid)
                torque(b, -1, w6[3:6], frame, cid)
            else:
                force(b, -1, w6[0], raw[0][0], frame, cid)
                torque(b, -1, w6[1], frame, cid)
            step(cid)
            w.step_count += 1
            w.t = w.step_count * w.timestep
            new_raws.append((pose(b, cid), velocity(b, cid)))
            touching = points(b, -1, -2, -2, cid)  # bodyA=b; bodyB and the links unfiltered
            if touching and any(int(c[2]) in solids for c in touching):
                # World.contacts(b) would read these points again (nothing has moved since);
                # they are converted for all vehicles and sub-steps at once (_contacts_of).
                found.extend(touching)
        raws = new_raws
        shared = SubstepReads(raws)
        if record is not None:
            record.append(shared)
        if hooked:
            for i, (w, hook) in enumerate(zip(worlds, hooks, strict=True)):
                if hook is not None:
                    reader = _Reader(shared, i)
                    hook(w.t, reader.state, reader.pose)
    if compiled:
        for a, row in zip(airframes, internal, strict=True):
            a.internal = row.copy()  # type: ignore[union-attr]
    if shared is None:
        shared = SubstepReads(raws)
    _contacts_of(worlds, contacts)
    return [
        w.finish_advance(b, shared.converted(i), contacts[i], rate)
        for i, (w, b, rate) in enumerate(zip(worlds, bodies, rates, strict=True))
    ], batch


def _contacts_of(worlds: Sequence[World], points: list[list[Any]]) -> None:
    """Turn each world's raw contact points (``getContactPoints`` rows, in the order found) into
    :class:`~uav_envs.world.world.Contact` objects in place: what ``World.contacts`` builds
    from them, to the bit. The positions and normals of all the points are turned to NED by one
    stacked ``matmul`` each (``C_FLIP @ v`` per row, the same matrix-vector product as the
    single code's); a world whose class has its own ``contacts`` builds them itself."""
    rows = [c for found in points for c in found]
    if not rows:
        return
    position = (C_FLIP @ np.array([c[6] for c in rows], dtype=np.float64)[:, :, None])[:, :, 0]
    normal = (C_FLIP @ np.array([c[7] for c in rows], dtype=np.float64)[:, :, None])[:, :, 0]
    k = 0
    new = object.__new__
    for w, found in zip(worlds, points, strict=True):
        if not found:
            continue
        if type(w).contacts is not World.contacts:
            raise TypeError(f"advance_together: {type(w).__name__} has its own contacts()")
        names: dict[int, tuple[str, str]] = {}
        for j, c in enumerate(found):
            other = int(c[2])
            named = names.get(other)
            if named is None:
                named = names[other] = (w.name_of(other), w._kind_of(other))
            # Contact(...): the same fields, without the frozen dataclass's __init__.
            contact = new(Contact)
            contact.__dict__.update(
                other=named[0],
                kind=named[1],
                position=position[k],
                normal=normal[k],
                distance=float(c[8]),
                normal_force=float(c[9]),
            )
            found[j] = contact
            k += 1


__all__ = [
    "AirframeBatch",
    "RawRead",
    "SubstepReads",
    "advance_together",
    "batched_states",
    "can_advance_together",
    "read_raw",
]
