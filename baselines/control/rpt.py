"""Outer-loop robust and perfect tracking (RPT) controllers, one per axis (sections 4.6 and 5.5).

Each axis is a chain of integrators from the commanded acceleration (or, for the quadrotor's
heave, the commanded velocity) to the position; the gains come from the ATEA assignment of the
infinite-zero structure of the augmented systems (4.59), (5.9) and (5.12):

* :func:`rpt_gains`, (4.61)-(4.63): ``a_c = w^2 (p_r - p) + 2 z w (v_r - v) + a_r``, closed loop
  ``s^2 + 2 zeta w_n s + w_n^2``;
* :func:`rpt_integral_gains`, (5.10)-(5.11): the same with the error integral; closed loop
  ``(s + k_i)(s^2 + 2 zeta w_n s + w_n^2)``;
* :func:`rpt_heave_gains`, (5.12)-(5.13): ``w_c = v_r + 2 z w (p_r - p) + w^2 int(p_r - p)``,
  closed loop ``s^2 + 2 zeta w_n s + w_n^2``.

``epsilon`` scales the time: every closed-loop root is divided by it. (5.13) prints the powers of
``epsilon`` of its two gains swapped relative to that rule (``w^2 / eps`` and ``2 z w / eps^2``);
with the thesis's ``epsilon = 1`` both read the same, and the code keeps the consistent scaling.
The sign of the first row of (5.12) (``p - p_r``) and ``p_e = p_r - p`` of (5.9) disagree in the
thesis; the gains here integrate ``p_e = p_r - p`` with a positive gain, the stable choice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from baselines.control.linear import FloatArray


def _check_design(omega_n: float, zeta: float, epsilon: float) -> None:
    for name, v in (("omega_n", omega_n), ("zeta", zeta), ("epsilon", epsilon)):
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"{name} must be positive and finite, got {v}")


def rpt_gains(omega_n: float, zeta: float, epsilon: float = 1.0) -> tuple[FloatArray, FloatArray]:
    """Feedforward ``G`` and feedback ``F`` of (4.63).

    Args:
        omega_n: Natural frequency of (4.61) [rad/s].
        zeta: Damping ratio of (4.61) [1].
        epsilon: Time-scale parameter [1].

    Returns:
        ``G`` on ``(r, r_dot, r_ddot)``, shape ``(3,)``, and ``F`` on ``(p, v)``, shape ``(2,)``;
        ``u = G x_0 + F x``.
    """
    _check_design(omega_n, zeta, epsilon)
    w = omega_n / epsilon
    g = np.array([w * w, 2.0 * zeta * w, 1.0])
    return g, -g[:2].copy()


def rpt_integral_gains(omega_n: float, zeta: float, k_i: float, epsilon: float = 1.0) -> FloatArray:
    """``F_xy`` of (5.10) on ``(int p_e, p_r, v_r, a_r, p, v)``, shape ``(6,)``.

    Args:
        omega_n: Natural frequency of (5.11) [rad/s].
        zeta: Damping ratio of (5.11) [1].
        k_i: Real root of (5.11) [1/s].
        epsilon: Time-scale parameter [1].
    """
    _check_design(omega_n, zeta, epsilon)
    if not (math.isfinite(k_i) and k_i >= 0.0):
        raise ValueError(f"k_i must be non-negative and finite, got {k_i}")
    k0 = k_i * omega_n**2 / epsilon**3
    k1 = (omega_n**2 + 2.0 * zeta * omega_n * k_i) / epsilon**2
    k2 = (2.0 * zeta * omega_n + k_i) / epsilon
    return np.array([k0, k1, k2, 1.0, -k1, -k2])


def rpt_heave_gains(omega_n: float, zeta: float, epsilon: float = 1.0) -> FloatArray:
    """``F_z`` of (5.13) on ``(int p_e, p_r, v_r, p)``, shape ``(4,)`` (see the module docstring)."""
    _check_design(omega_n, zeta, epsilon)
    kp = 2.0 * zeta * omega_n / epsilon
    ki = omega_n**2 / epsilon**2
    return np.array([ki, kp, 1.0, -kp])


@dataclass(frozen=True)
class RptDesign:
    """Parameters of one RPT axis (section 5.5's table for the quadrotor).

    Attributes:
        omega_n: Natural frequency [rad/s].
        zeta: Damping ratio [1].
        k_i: Integral root [1/s] (0: no integral action).
        epsilon: Time-scale parameter [1].
    """

    omega_n: float
    zeta: float
    k_i: float = 0.0
    epsilon: float = 1.0

    def __post_init__(self) -> None:
        _check_design(self.omega_n, self.zeta, self.epsilon)
        if not (math.isfinite(self.k_i) and self.k_i >= 0.0):
            raise ValueError(f"k_i must be non-negative and finite, got {self.k_i}")


#: Quadrotor x and y axes, section 5.5.
QUAD_XY_DESIGN = RptDesign(omega_n=0.99, zeta=0.707, k_i=0.25, epsilon=1.0)
#: Quadrotor z axis, section 5.5.
QUAD_Z_DESIGN = RptDesign(omega_n=0.559, zeta=2.0, epsilon=1.0)
#: Coaxial outer loop (section 4.6 gives no numbers). Assumption: a fifth of the slowest attitude
#: chain root (3.8 1/s), the rule of section 5.5, and the quadrotor's damping.
COAXIAL_DESIGN = RptDesign(omega_n=0.76, zeta=0.707, epsilon=1.0)


def _clip(value: float, limit: float) -> float:
    """``np.clip(value, -limit, limit)`` of one finite float (the same value, without numpy's call)."""
    return float(min(max(value, -limit), limit))


class RptAxis:
    """RPT controller of one acceleration-driven axis, (4.58)-(4.63), optionally with (5.9)-(5.11).

    Args:
        design: Gains; ``k_i > 0`` adds the error integral of (5.9).
        integral_limit: Bound on ``|int p_e|`` [m s] (anti-windup); ``inf`` for none.
    """

    def __init__(self, design: RptDesign, integral_limit: float = math.inf) -> None:
        self.design = design
        self.f = rpt_integral_gains(design.omega_n, design.zeta, design.k_i, design.epsilon)
        if not integral_limit > 0.0:
            raise ValueError(f"integral_limit must be positive, got {integral_limit}")
        self.integral_limit = float(integral_limit)
        #: Error integral ``int (p_r - p) dt`` [m s].
        self.integral = 0.0

    def reset(self) -> None:
        """Zero the error integral."""
        self.integral = 0.0

    def step(self, p_r: float, v_r: float, a_r: float, p: float, v: float, dt: float) -> float:
        """Commanded acceleration [m/s^2] (5.10); the integral then advances by ``dt`` [s].

        Args:
            p_r: Position reference [m].
            v_r: Velocity reference [m/s].
            a_r: Acceleration reference [m/s^2].
            p: Position [m].
            v: Velocity [m/s].
            dt: Period [s].
        """
        x = np.array([self.integral, p_r, v_r, a_r, p, v], dtype=np.float64)
        if not (all(map(math.isfinite, x.tolist())) and dt > 0.0):
            raise ValueError(f"RptAxis.step needs finite inputs and dt > 0, got {x.tolist()}, dt={dt}")
        u = float(self.f @ x)
        if self.design.k_i > 0.0:
            self.integral = _clip(self.integral + (p_r - p) * dt, self.integral_limit)
        return u


class RptHeaveAxis:
    """RPT controller of a velocity-driven axis with integral, (5.12)-(5.13).

    Args:
        design: ``omega_n``, ``zeta``, ``epsilon`` (``k_i`` is not used).
        integral_limit: Bound on ``|int p_e|`` [m s].
    """

    def __init__(self, design: RptDesign, integral_limit: float = math.inf) -> None:
        self.design = design
        self.f = rpt_heave_gains(design.omega_n, design.zeta, design.epsilon)
        if not integral_limit > 0.0:
            raise ValueError(f"integral_limit must be positive, got {integral_limit}")
        self.integral_limit = float(integral_limit)
        self.integral = 0.0

    def reset(self) -> None:
        """Zero the error integral."""
        self.integral = 0.0

    def step(self, p_r: float, v_r: float, p: float, dt: float) -> float:
        """Commanded velocity [m/s] (5.13); the integral then advances by ``dt`` [s]."""
        x = np.array([self.integral, p_r, v_r, p], dtype=np.float64)
        if not (all(map(math.isfinite, x.tolist())) and dt > 0.0):
            raise ValueError(f"RptHeaveAxis.step needs finite inputs and dt > 0, got {x.tolist()}, dt={dt}")
        u = float(self.f @ x)
        self.integral = _clip(self.integral + (p_r - p) * dt, self.integral_limit)
        return u
