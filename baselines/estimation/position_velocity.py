"""Kalman filtering of position and velocity, and the barometer height (thesis section 6.1, (6.22)-(6.31)).

:class:`PositionVelocityFilter` is a linear Kalman filter per axis, position and velocity,
driven by the IMU's specific force turned into NED acceleration (the structure of (6.23)) and
updated by position fixes (laser walls, barometer height), optionally with an acceleration-bias
state per axis. :func:`baro_height` is the barometer height of (6.22).

Pure numpy; takes no ground truth. The filter's steps are written out on the small matrices
(the equations of filterpy's ``KalmanFilter``, which it used until the per-call overhead of that
general class, about 50 us an update, was more than the rest of the estimator).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from baselines.estimation import kernels
from uav_envs.frames import GRAVITY, FloatArray, euler_to_rotation


class PositionVelocityFilter:
    """Kalman filter of position and velocity per axis, acceleration in, position fixes out.

    State per axis ``(p, v)``; :meth:`predict` integrates a known acceleration (the IMU's
    specific force turned into NED, :meth:`ned_acceleration`, the structure of (6.23)),
    :meth:`update` fuses a position fix (laser walls, barometer height). The axes share one
    filter with state ``(p_1, v_1, p_2, v_2, ...)``.

    With ``bias_sigma`` the state of each axis is ``(p, v, b)``: the true acceleration is the
    input plus a slowly varying bias ``b`` (a random walk), which the position fixes make
    observable. A constant error of the acceleration input then biases neither the velocity
    nor the position (without it the velocity is off by ``L1 / L2`` times the input error, with
    ``L1``, ``L2`` the filter's steady position and velocity gains).

    Args:
        dt: Prediction step [s].
        n_axes: Number of axes (2 for the horizontal plane, 1 for height).
        accel_sigma: Standard deviation of the acceleration input error [m/s^2].
        position_sigma: Standard deviation of a position fix [m].
        bias_sigma: Random-walk density of the acceleration bias [m/s^2/sqrt(s)]; ``None`` (the
            default) for no bias state.
        bias_initial: Standard deviation of the bias at the first fix [m/s^2].
    """

    def __init__(
        self,
        dt: float,
        n_axes: int = 2,
        accel_sigma: float = 0.6,
        position_sigma: float = 0.03,
        bias_sigma: float | None = None,
        bias_initial: float = 0.3,
    ) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt must be positive, got {dt}")
        if n_axes < 1:
            raise ValueError(f"n_axes must be >= 1, got {n_axes}")
        if bias_sigma is not None and not (math.isfinite(bias_sigma) and bias_sigma > 0.0):
            raise ValueError(f"bias_sigma must be positive and finite or None, got {bias_sigma}")
        if not (math.isfinite(bias_initial) and bias_initial > 0.0):
            raise ValueError(f"bias_initial must be positive and finite, got {bias_initial}")
        self.dt = float(dt)
        self.n = int(n_axes)
        self.has_bias = bias_sigma is not None
        #: States per axis (2, or 3 with the bias).
        self.stride = 3 if self.has_bias else 2
        self.bias_initial = float(bias_initial)
        eye = np.eye(self.n)
        q_pv = accel_sigma**2 * np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]])
        if self.has_bias:
            f_axis = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
            b_axis = np.array([[0.5 * dt * dt], [dt], [0.0]])
            h_axis = np.array([[1.0, 0.0, 0.0]])
            q_axis = np.zeros((3, 3))
            q_axis[:2, :2] = q_pv
            q_axis[2, 2] = float(bias_sigma) ** 2 * dt  # type: ignore[arg-type]
        else:
            f_axis = np.array([[1.0, dt], [0.0, 1.0]])
            b_axis = np.array([[0.5 * dt * dt], [dt]])
            h_axis = np.array([[1.0, 0.0]])
            q_axis = q_pv
        dim = self.stride * self.n
        #: Transition, input, measurement, process-noise and fix covariance matrices (filterpy's
        #: names: ``F``, ``B``, ``H``, ``Q``, ``R``).
        self.F: FloatArray = np.kron(eye, f_axis)
        self.B: FloatArray = np.kron(eye, b_axis)
        self.H: FloatArray = np.kron(eye, h_axis)
        self.Q: FloatArray = np.asarray(np.kron(eye, q_axis), dtype=np.float64)
        self.R: FloatArray = eye * position_sigma**2
        #: State ``(p_1, v_1[, b_1], p_2, ...)``, shape ``(dim, 1)``, and its covariance ``(dim, dim)``.
        self.x: FloatArray = np.zeros((dim, 1))
        self.P: FloatArray = np.eye(dim)
        #: Covariance after the last :meth:`predict` (before any fix of that step).
        self.P_prior: FloatArray = self.P
        self.initialised = False

    def _initial_covariance(self, position_variance: float) -> FloatArray:
        diag = [position_variance, 0.25] + ([self.bias_initial**2] if self.has_bias else [])
        return np.asarray(np.kron(np.eye(self.n), np.diag(diag)))

    def reset(self, position: ArrayLike | None = None, position_variance: float = 0.01) -> None:
        """Forget the state; start at ``position`` (shape ``(n_axes,)``) [m] at rest if given.

        Args:
            position: Initial position [m], shape ``(n_axes,)``; ``None``: not initialised.
            position_variance: Its variance per axis [m^2] (0.01: a fix; larger for a guess).
        """
        self.x = np.zeros((self.stride * self.n, 1))
        self.P = self._initial_covariance(1.0)
        self.initialised = position is not None
        if position is not None:
            p = np.asarray(position, dtype=np.float64).reshape(self.n)
            self.x[0 :: self.stride, 0] = p
            self.P = self._initial_covariance(float(position_variance))

    @staticmethod
    def ned_acceleration(specific_force: ArrayLike, euler: ArrayLike) -> FloatArray:
        """NED acceleration ``R(euler) f + g e_3`` [m/s^2], shape ``(3,)`` (eq. (4.3) at the CG)."""
        e = np.asarray(euler, dtype=np.float64)
        r = euler_to_rotation(float(e[0]), float(e[1]), float(e[2]))
        return np.asarray(r @ np.asarray(specific_force, dtype=np.float64) + np.array([0.0, 0.0, GRAVITY]))

    def predict(self, acceleration: ArrayLike) -> None:
        """Propagate one ``dt`` with the acceleration [m/s^2], shape ``(n_axes,)``.

        ``x <- F x + B a``, ``P <- F P F^T + Q``.
        """
        a = np.asarray(acceleration, dtype=np.float64).reshape(self.n, 1)
        self.x, self.P = kernels.predict(self.x, self.P, self.F, self.B, a, self.Q)
        self.P_prior = self.P

    def update(self, position: ArrayLike | None) -> None:
        """Fuse a position fix [m], shape ``(n_axes,)``; ``None`` when there is none this step.

        The Kalman update with the Joseph form of the covariance,
        ``P <- (I - K H) P (I - K H)^T + K R K^T``.
        """
        if position is None:
            return
        p = np.asarray(position, dtype=np.float64).reshape(self.n)
        if not self.initialised:
            self.reset(p)
            return
        _, _, self.x, self.P, _ = kernels.update(self.x, self.P, self.H, p.reshape(self.n, 1), self.R)

    def _row(self, direction: ArrayLike) -> FloatArray:
        u = np.asarray(direction, dtype=np.float64).reshape(self.n)
        h = np.zeros((1, self.stride * self.n))
        h[0, 0 :: self.stride] = u
        return h

    def update_projection(self, direction: ArrayLike, value: float, sigma: float | None = None) -> None:
        """Fuse one scalar fix of ``direction . p`` [m] (e.g. the distance to a single wall).

        Args:
            direction: Unit vector of the measured component, shape ``(n_axes,)``.
            value: Measured ``direction . p`` [m].
            sigma: Its standard deviation [m] (default: that of a position fix).
        """
        h = self._row(direction)
        r = float(self.R[0, 0]) if sigma is None else float(sigma) ** 2
        # The scalar Kalman update in Joseph form.
        z = np.array([[float(value)]])
        _, _, self.x, self.P, _ = kernels.update(self.x, self.P, h, z, np.array([[r]]))

    def projection_innovation(self, direction: ArrayLike, value: float, sigma: float) -> tuple[float, float]:
        """Innovation of a scalar fix of ``direction . p`` and its variance, before fusing it.

        The normalised innovation squared ``nu^2 / s`` is chi-square with one degree of
        freedom when the fix is consistent with the filter; a gate on it drops an outlier.

        Args:
            direction: Unit vector of the measured component, shape ``(n_axes,)``.
            value: Measured ``direction . p`` [m].
            sigma: Standard deviation of the fix [m].

        Returns:
            ``(nu, s)``: innovation [m] and its variance ``h P h^T + sigma^2`` [m^2].
        """
        u = np.asarray(direction, dtype=np.float64).reshape(self.n).tolist()
        k, x, p = self.stride, self.x, self.P
        idx = range(self.n)
        nu = float(value) - sum(u[i] * float(x[i * k, 0]) for i in idx)
        s = sum(u[i] * u[j] * float(p[i * k, j * k]) for i in idx for j in idx)
        return nu, s + float(sigma) ** 2

    def inflate(self, direction: ArrayLike, variance: float) -> None:
        """Add ``variance`` [m^2] to the position uncertainty along a unit ``direction``, shape ``(n_axes,)``.

        For a filter that has to doubt its position along one direction (a fix it had
        taken may have been wrong), so that the next fixes are weighed and gated afresh.
        """
        h = self._row(direction)
        self.P = self.P + float(variance) * (h.T @ h)

    @property
    def position(self) -> FloatArray:
        """Estimated position [m], shape ``(n_axes,)``."""
        return np.asarray(self.x[0 :: self.stride, 0].copy())

    @property
    def velocity(self) -> FloatArray:
        """Estimated velocity [m/s], shape ``(n_axes,)``."""
        return np.asarray(self.x[1 :: self.stride, 0].copy())

    @property
    def bias(self) -> FloatArray:
        """Estimated acceleration bias (true minus input) [m/s^2], shape ``(n_axes,)`` (zeros without it)."""
        if not self.has_bias:
            return np.zeros(self.n)
        return np.asarray(self.x[2 :: self.stride, 0].copy())


def baro_height(pressure: float, p0: float) -> float:
    """Height above the floor from pressure by (6.22) [m].

    Args:
        pressure: Reading [Pa].
        p0: Pressure at the floor [Pa].
    """
    return 44307.0 * (1.0 - (float(pressure) / float(p0)) ** 0.1902)
