"""Outer loops and inner-loop command generators of both airframes (sections 4.6 and 5.5).

* :class:`QuadPositionController`: RPT with integral per axis, (5.9)-(5.13), with the section 5.5
  parameters, in a level navigation frame (NED or any frame with ``z`` down), the command
  generator (5.14) with the rotation from that frame to the body by the heading, and the
  stabilised-vehicle gains of (5.1)-(5.4) to turn angles, vertical speed and yaw rate into sticks.
* :class:`CoaxialOuterController`: RPT per body axis, (4.58)-(4.63), the command generator (4.64)
  from our model's steady-state gain, and the inner loop :class:`CoaxialAttitudeController`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from baselines.control.attitude import (
    CONTROL_DT,
    AttitudeModel,
    CoaxialAttitudeController,
    steady_acceleration_gain,
)
from baselines.control.linear import FloatArray
from baselines.control.rpt import (
    COAXIAL_DESIGN,
    QUAD_XY_DESIGN,
    QUAD_Z_DESIGN,
    RptAxis,
    RptDesign,
    RptHeaveAxis,
)
from baselines.geometry import wrap_angle
from uav_envs.frames import GRAVITY

if TYPE_CHECKING:
    from uav_envs.vehicles.quadrotor import QuadrotorParams


def _vec(x: ArrayLike, n: int, name: str) -> FloatArray:
    v = np.asarray(x, dtype=np.float64)
    if v.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {v.shape}")
    if not np.isfinite(v).all():
        raise ValueError(f"{name} must be finite, got {v.tolist()}")
    return v


def quad_command_generator(accel_nav: ArrayLike, yaw: float, g: float = GRAVITY) -> FloatArray:
    """(5.14): horizontal acceleration in the navigation frame -> ``(phi_c, theta_c)`` [rad].

    ``a_b = R_b/g a`` (rotation by ``-yaw`` about ``z``), then ``phi_c = a_by / g`` and
    ``theta_c = -a_bx / g``.

    Args:
        accel_nav: Commanded ``(a_x, a_y)`` in the navigation frame [m/s^2], shape ``(2,)``.
        yaw: Heading relative to the navigation frame's ``x`` axis [rad].
        g: Gravitational acceleration [m/s^2].

    Returns:
        ``(phi_c, theta_c)`` [rad], shape ``(2,)``.
    """
    a = _vec(accel_nav, 2, "accel_nav")
    c, s = math.cos(yaw), math.sin(yaw)
    a_bx = c * a[0] + s * a[1]
    a_by = -s * a[0] + c * a[1]
    # G_c = [[0, 1/g], [-1/g, 0]] of (5.14) times (a_bx, a_by): the products summed in order onto
    # a zero, as the matrix product does (the same values and signed zeros).
    g_01, g_10 = 1.0 / g, -1.0 / g
    return np.array([0.0 + 0.0 * a_bx + g_01 * a_by, 0.0 + g_10 * a_bx + 0.0 * a_by])


@dataclass(frozen=True)
class QuadStickGains:
    """Steady-state gains of the stabilised quadrotor, (5.1)-(5.4).

    Attributes:
        attitude: Roll (pitch) angle per unit aileron (elevator) stick, ``9688 / 15750`` [rad].
        yaw_rate: Yaw rate per unit rudder stick (5.3) [rad/s].
        heave: Body ``w`` per unit throttle stick at steady state, ``-13.35 / 2.32`` [m/s] (5.4).
    """

    attitude: float = 9688.0 / 15750.0
    yaw_rate: float = 3.372
    heave: float = -13.35 / 2.32

    @classmethod
    def from_params(cls, params: QuadrotorParams) -> QuadStickGains:
        """Gains of a :class:`uav_envs.vehicles.quadrotor.QuadrotorParams` set."""
        return cls(
            attitude=params.attitude_num / params.attitude_den0,
            yaw_rate=params.yaw_rate_gain,
            heave=-params.heave_gain / params.heave_pole,
        )


class QuadPositionController:
    """Position, velocity and heading tracking of the quadrotor (section 5.5, Fig. 5.10).

    The navigation frame is level with ``z`` down (NED or a local frame such as the local-wall
    frame); the heading ``yaw`` is measured from its ``x`` axis.

    Args:
        dt: Control period [s].
        xy: Design of the x and y axes (default: section 5.5).
        z: Design of the z axis (default: section 5.5).
        gains: Stick gains of (5.1)-(5.4).
        yaw_gain: Yaw-rate command per heading error [1/s] (assumption; (5.3) is a pure
            integrator, so a proportional loop of this bandwidth).
        max_tilt: Limit of the roll and pitch commands [rad].
        integral_limit: Anti-windup bound of the error integrals [m s].
    """

    def __init__(
        self,
        dt: float = CONTROL_DT,
        xy: RptDesign = QUAD_XY_DESIGN,
        z: RptDesign = QUAD_Z_DESIGN,
        gains: QuadStickGains | None = None,
        yaw_gain: float = 1.5,
        max_tilt: float = 0.35,
        integral_limit: float = 5.0,
    ) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt must be positive, got {dt}")
        self.dt = float(dt)
        self.gains = QuadStickGains() if gains is None else gains
        self.axes = (RptAxis(xy, integral_limit), RptAxis(xy, integral_limit))
        self.heave = RptHeaveAxis(z, integral_limit)
        self.yaw_gain = float(yaw_gain)
        self.max_tilt = float(max_tilt)
        #: Last commanded ``(a_x, a_y)`` [m/s^2], ``w`` [m/s], ``(phi_c, theta_c)`` [rad], yaw rate [rad/s].
        self.last_accel: FloatArray = np.zeros(2)
        self.last_velocity_z: float = 0.0
        self.last_attitude: FloatArray = np.zeros(2)
        self.last_yaw_rate: float = 0.0

    def reset(self) -> None:
        """Zero the integrals."""
        for ax in self.axes:
            ax.reset()
        self.heave.reset()

    def step(
        self,
        position: ArrayLike,
        velocity: ArrayLike,
        yaw: float,
        position_ref: ArrayLike,
        yaw_ref: float,
        velocity_ref: ArrayLike = (0.0, 0.0, 0.0),
        accel_ref: ArrayLike = (0.0, 0.0),
    ) -> FloatArray:
        """One control period.

        Args:
            position: ``(x, y, z)`` in the navigation frame [m], shape ``(3,)``.
            velocity: ``(v_x, v_y, v_z)`` in the navigation frame [m/s], shape ``(3,)``.
            yaw: Heading [rad].
            position_ref: Position reference [m], shape ``(3,)``.
            yaw_ref: Heading reference [rad].
            velocity_ref: Velocity reference [m/s], shape ``(3,)``.
            accel_ref: Horizontal acceleration reference [m/s^2], shape ``(2,)``.

        Returns:
            Sticks ``(delta_ail, delta_ele, delta_thr, delta_rud)`` in ``[-1, 1]``, shape ``(4,)``.
        """
        p = _vec(position, 3, "position")
        v = _vec(velocity, 3, "velocity")
        pr = _vec(position_ref, 3, "position_ref")
        vr = _vec(velocity_ref, 3, "velocity_ref")
        ar = _vec(accel_ref, 2, "accel_ref")
        if not (math.isfinite(yaw) and math.isfinite(yaw_ref)):
            raise ValueError(f"yaw and yaw_ref must be finite, got {yaw}, {yaw_ref}")
        acc = np.array(
            [self.axes[i].step(pr[i], vr[i], ar[i], p[i], v[i], self.dt) for i in range(2)]
        )  # (5.10)
        w_c = self.heave.step(pr[2], vr[2], p[2], self.dt)  # (5.13)
        att = quad_command_generator(acc, yaw)  # (5.14), clipped
        att = np.minimum(np.maximum(att, -self.max_tilt), self.max_tilt)
        rate = self.yaw_gain * wrap_angle(yaw_ref - yaw)
        gn = self.gains
        sticks = np.array([att[0] / gn.attitude, att[1] / gn.attitude, w_c / gn.heave, rate / gn.yaw_rate])
        self.last_accel, self.last_velocity_z, self.last_attitude, self.last_yaw_rate = acc, w_c, att, rate
        return np.minimum(np.maximum(sticks, -1.0), 1.0)  # np.clip, without its overhead


class CoaxialCommandGenerator:
    """(4.64): body acceleration command -> ``(delta_thr - trim, phi_c, theta_c)`` via ``G_a^-1``.

    Args:
        g_a: Steady-state gain ``G_a`` from ``(delta_thr, phi_c, theta_c)`` to the body acceleration,
            shape ``(3, 3)`` (see :func:`baselines.control.attitude.steady_acceleration_gain`).

    Raises:
        ValueError: If ``G_a`` is singular.
    """

    def __init__(self, g_a: ArrayLike) -> None:
        ga = np.asarray(g_a, dtype=np.float64)
        if ga.shape != (3, 3) or not np.all(np.isfinite(ga)):
            raise ValueError(f"G_a must be a finite (3, 3) matrix, got shape {ga.shape}")
        if np.linalg.cond(ga) > 1e8:
            raise ValueError("G_a is singular: the acceleration cannot be commanded (4.64)")
        self.g_a = ga
        self.g_c = np.linalg.inv(ga)

    def __call__(self, accel_body: ArrayLike) -> FloatArray:
        """``(delta_thr - trim [1], phi_c [rad], theta_c [rad])`` for ``a_c`` [m/s^2], shape ``(3,)``."""
        return np.asarray(self.g_c @ _vec(accel_body, 3, "accel_body"), dtype=np.float64)


class CoaxialOuterController:
    """Dual-loop controller of the coaxial helicopter in body axes (Figs. 4.26-4.28).

    Per body axis ``a_c = G (r, r_dot, r_ddot) + F (p, v)`` (4.63) with ``p = 0`` (the references
    are relative to the vehicle, :mod:`baselines.control.reference`); ``a_c`` goes through (4.64) to
    the throttle and the roll and pitch commands of the inner loop.

    Args:
        model: Linearised model (default: Table 4.2).
        dt: Control period [s].
        design: RPT design of every axis (default :data:`~baselines.control.rpt.COAXIAL_DESIGN`).
        max_tilt: Limit of the roll and pitch commands [rad].
        max_accel: Limit of each commanded acceleration component [m/s^2].
        height_k_i: Integral root of the body ``z`` (height) axis [1/s], the error integral of
            (5.9)-(5.11) on that axis alone; ``0`` flies (4.63) as the thesis gives it. (4.63) has
            no integral, so the throttle is the nominal trim plus the loop's command and a vehicle
            heavier or weaker than the model (``domain_randomization``'s mass, a battery sag)
            would hold a standing height error of its weight deficit over ``omega_n^2`` (0.58
            (m/s^2)/m: 10 % of the weight is 1.7 m). Default 0.5 1/s, twice the quadrotor's
            ``k_i`` (section 5.5): a vehicle off the model by up to a fifth of its weight is back
            within a few centimetres in about 10 s; the price is the integral's zero, about a
            third of overshoot on a height step (4.61 gives 4 %). The horizontal axes keep
            (4.63): an integral in body axes would swing with the heading, and the estimator
            removes the tilt bias they would integrate.
        height_integral_limit: Bound on the height axis' error integral [m s] (anti-windup; at
            the default gains 6 m s is 1.7 m/s^2, about 18 % of the weight). The integral also
            stops while the axis' command is at ``max_accel``.
    """

    def __init__(
        self,
        model: AttitudeModel | None = None,
        dt: float = CONTROL_DT,
        design: RptDesign = COAXIAL_DESIGN,
        max_tilt: float = 0.2,
        max_accel: float = 2.0,
        height_k_i: float = 0.5,
        height_integral_limit: float = 6.0,
    ) -> None:
        self.inner = CoaxialAttitudeController(model, dt)
        self.command = CoaxialCommandGenerator(steady_acceleration_gain(self.inner.model, self.inner.design))
        horizontal = RptDesign(design.omega_n, design.zeta, 0.0, design.epsilon)
        height = RptDesign(design.omega_n, design.zeta, height_k_i, design.epsilon)
        self.axes = (RptAxis(horizontal), RptAxis(horizontal), RptAxis(height, height_integral_limit))
        self.dt = float(dt)
        self.max_tilt = float(max_tilt)
        self.max_accel = float(max_accel)
        #: Last commanded body acceleration [m/s^2] and ``(thr - trim, phi_c, theta_c)``.
        self.last_accel: FloatArray = np.zeros(3)
        self.last_command: FloatArray = np.zeros(3)

    def reset(self, euler: ArrayLike | None = None) -> None:
        """Reset the inner-loop observer (see :meth:`CoaxialAttitudeController.reset`) and the
        height integral."""
        self.inner.reset(euler)
        for axis in self.axes:
            axis.reset()

    def step(
        self,
        euler: ArrayLike,
        body_rates: ArrayLike,
        velocity_body: ArrayLike,
        position_ref: ArrayLike,
        heading_ref: float,
        velocity_ref: ArrayLike = (0.0, 0.0, 0.0),
        accel_ref: ArrayLike = (0.0, 0.0, 0.0),
    ) -> FloatArray:
        """One control period.

        Args:
            euler: Measured ``(phi, theta, psi)`` [rad], shape ``(3,)``.
            body_rates: Measured ``(p, q, r)`` [rad/s], shape ``(3,)``.
            velocity_body: Velocity relative to the walls in body axes [m/s], shape ``(3,)``.
            position_ref: ``p_r`` relative to the vehicle, body axes [m], shape ``(3,)`` (4.65), (4.69).
            heading_ref: Absolute heading reference [rad] (e.g. ``psi + psi_w``).
            velocity_ref: ``v_r`` in body axes [m/s], shape ``(3,)`` (4.67).
            accel_ref: ``a_r`` in body axes [m/s^2], shape ``(3,)``.

        Returns:
            Sticks ``(delta_ail, delta_ele, delta_thr, delta_rud)`` in ``[-1, 1]``, shape ``(4,)``.
        """
        e = _vec(euler, 3, "euler")
        v = _vec(velocity_body, 3, "velocity_body")
        pr = _vec(position_ref, 3, "position_ref")
        vr = _vec(velocity_ref, 3, "velocity_ref")
        ar = _vec(accel_ref, 3, "accel_ref")
        held = self.axes[2].integral
        acc = np.array([self.axes[i].step(pr[i], vr[i], ar[i], 0.0, v[i], self.dt) for i in range(3)])
        if abs(acc[2]) > self.max_accel:  # conditional integration: no wind-up at the limit
            self.axes[2].integral = held
        acc = np.clip(acc, -self.max_accel, self.max_accel)
        cmd = self.command(acc)  # (4.64)
        phi_c, theta_c = (float(np.clip(x, -self.max_tilt, self.max_tilt)) for x in cmd[1:])
        throttle = float(self.inner.sticks_trim[2] + cmd[0])
        self.last_accel, self.last_command = acc, cmd
        return self.inner.step(e, body_rates, np.array([phi_c, theta_c, heading_ref]), throttle)
