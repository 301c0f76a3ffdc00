"""NED position and velocity Kalman filter driven by the IMU, thesis section 6.1.4, eqs. (6.23)-(6.31).

The thesis fuses the IMU's acceleration with the visual-odometry velocity and the barometer's
height in a linear Kalman filter over a point-mass model (6.23),

    x(k+1) = A x(k) + B (u(k) + w(k)),   y(k) = C x(k) + v(k),

with the state ``x = (x_g, y_g, z_g, u_g, v_g, w_g)`` (NED position [m] and velocity [m/s]), the
input ``u = (ax_g, ay_g, az_g)`` (NED acceleration [m/s^2], the IMU's specific force rotated to NED
plus gravity, :func:`ned_acceleration`), ``A`` and ``B`` the double integrator over the step
``dt`` (0.02 s in the thesis: ``B = (dt^2 / 2 I, dt I)``), and ``Q = E{w w^T}`` (6.31) the
covariance of the acceleration noise. Each sensor enters with its own measurement matrix ``C``
and covariance ``R`` (6.30) when it has a sample, at its own rate; the thesis's
``y = (z_g, u_g, v_g)`` is :meth:`NedKalmanFilter.update_height` plus
:meth:`NedKalmanFilter.update_velocity` on the two horizontal axes.

Names: the filter follows filterpy's :class:`~filterpy.kalman.KalmanFilter` (the same predict and
Joseph-form update, written out on the small matrices here because that general class's per-call
overhead was most of the cost), whose names differ from the thesis's: ``F`` is the thesis's ``A``,
``H`` its ``C`` (the measurement matrix), and ``K`` its gain ``H(k)`` of (6.26).
:attr:`NedKalmanFilter.Q` is the thesis's input-noise covariance (3 x 3, (6.31)); the state-space
process noise propagated is ``B Q B^T`` (6.25), plus the bias random walk when the optional
accelerometer-bias state is on.

With ``bias_sigma`` set, the state has three more components, a NED acceleration bias ``b`` [m/s^2]
that is subtracted from the input (``v(k+1) = v(k) + (u(k) - b(k)) dt``) and walks randomly with
density ``bias_sigma`` [m/s^2/sqrt(s)].

With ``bias_rate_sigma`` set as well, three more: the bias's rate of change ``r`` [m/s^3]
(``b(k+1) = b(k) + r(k) dt``, and ``r`` walks randomly with density ``bias_rate_sigma``): an
integrated random walk, the model of a bias that ramps. A tilt estimate whose gyro bias has not
been learnt gives a thrust-tilt acceleration bias that grows at the gyro bias times the thrust;
held as a plain random walk it lags such a ramp by its rate times the bias's response time.

:func:`nees` and :func:`nees_bounds` give the normalised estimation error squared and its
chi-square interval, the standard consistency test of a filter (Bar-Shalom, Li and Kirubarajan,
*Estimation with Applications to Tracking and Navigation*, section 5.4).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import chi2

from baselines.estimation import kernels
from uav_envs.frames import GRAVITY, FloatArray, euler_to_rotation


class KalmanError(ValueError):
    """A configuration or measurement the filter cannot use."""


def ned_acceleration(specific_force: ArrayLike, euler: ArrayLike, gravity: float = GRAVITY) -> FloatArray:
    """The filter's input ``u``: NED acceleration from the IMU's specific force and attitude.

    Args:
        specific_force: ``(f_x, f_y, f_z)`` in the body frame [m/s^2], shape ``(3,)``
            (``(0, 0, -g)`` at rest level).
        euler: ``(roll, pitch, yaw)`` [rad], shape ``(3,)``.
        gravity: ``g`` [m/s^2].

    Returns:
        ``R_nb f + (0, 0, g)`` [m/s^2], shape ``(3,)``.
    """
    f = np.asarray(specific_force, dtype=np.float64).reshape(3)
    e = np.asarray(euler, dtype=np.float64).reshape(3)
    a = euler_to_rotation(float(e[0]), float(e[1]), float(e[2])) @ f
    a[2] += gravity
    return a


def _sigma3(value: float | Sequence[float], what: str) -> FloatArray:
    s = np.broadcast_to(np.asarray(value, dtype=np.float64), (3,)).copy()
    if not np.all(np.isfinite(s)) or np.any(s < 0.0):
        raise KalmanError(f"KalmanConfig: {what} must be finite and >= 0, got {value!r}")
    return s


@dataclass(frozen=True)
class KalmanConfig:
    """Noise figures and initial uncertainty of :class:`NedKalmanFilter`.

    Attributes:
        accel_sigma: Standard deviation of the acceleration input noise ``w`` per axis, NED
            [m/s^2]; ``Q = diag(accel_sigma^2)`` (6.31). A scalar applies to all three axes.
        bias_sigma: Random-walk density of the accelerometer-bias state [m/s^2/sqrt(s)], one for all
            axes or one per NED axis (``0`` on an axis holds its bias constant); ``None`` for the
            thesis's six-state filter without bias.
        position_sigma: Initial standard deviation of the position [m].
        velocity_sigma: Initial standard deviation of the velocity [m/s].
        bias_initial_sigma: Initial standard deviation of the bias [m/s^2], one for all axes or
            one per NED axis; ``0`` on an axis whose ``bias_sigma`` is ``0`` too keeps that axis
            without bias (its bias stays at zero).
        gate: Probability of the chi-square gate on each update's normalised innovation; an
            update whose innovation lies outside is rejected (an outlier). ``None`` for no gate.
        bias_rate_sigma: Random-walk density of the bias-rate state [m/s^3/sqrt(s)], one for all
            axes or one per NED axis; ``None`` (the default) for no rate state. Needs ``bias_sigma``.
        bias_rate_initial_sigma: Initial standard deviation of the bias rate [m/s^3], one for
            all axes or one per NED axis (``0`` on an axis whose ``bias_rate_sigma`` is ``0`` too
            keeps that axis's rate at zero).
    """

    accel_sigma: float | tuple[float, float, float] = 0.2
    bias_sigma: float | tuple[float, float, float] | None = None
    position_sigma: float = 1.0
    velocity_sigma: float = 1.0
    bias_initial_sigma: float | tuple[float, float, float] = 0.2
    gate: float | None = None
    bias_rate_sigma: float | tuple[float, float, float] | None = None
    bias_rate_initial_sigma: float | tuple[float, float, float] = 0.1

    def __post_init__(self) -> None:
        _sigma3(self.accel_sigma, "accel_sigma")
        for name in ("position_sigma", "velocity_sigma"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise KalmanError(f"KalmanConfig: {name} must be finite and > 0, got {v}")
        initial = _sigma3(self.bias_initial_sigma, "bias_initial_sigma")
        if self.bias_sigma is None:
            if np.any(initial <= 0.0):
                raise KalmanError(
                    f"KalmanConfig: bias_initial_sigma must be > 0, got {self.bias_initial_sigma}"
                )
        else:
            walk = _sigma3(self.bias_sigma, "bias_sigma")
            if np.any((initial <= 0.0) & (walk > 0.0)):
                raise KalmanError(
                    "KalmanConfig: bias_initial_sigma must be > 0 on every axis whose bias walks "
                    f"(bias_sigma > 0), got {self.bias_initial_sigma} with bias_sigma {self.bias_sigma}"
                )
        if self.gate is not None and not 0.0 < self.gate < 1.0:
            raise KalmanError(f"KalmanConfig: gate must be a probability in (0, 1), got {self.gate}")
        if self.bias_rate_sigma is not None:
            if self.bias_sigma is None:
                raise KalmanError("KalmanConfig: bias_rate_sigma needs the bias state (bias_sigma)")
            rate_walk = _sigma3(self.bias_rate_sigma, "bias_rate_sigma")
            rate_initial = _sigma3(self.bias_rate_initial_sigma, "bias_rate_initial_sigma")
            if np.any((rate_initial <= 0.0) & (rate_walk > 0.0)):
                raise KalmanError(
                    "KalmanConfig: bias_rate_initial_sigma must be > 0 on every axis whose bias rate "
                    f"walks, got {self.bias_rate_initial_sigma} with bias_rate_sigma {self.bias_rate_sigma}"
                )


def _covariance(sigma: float | ArrayLike, m: int, what: str) -> FloatArray:
    """A measurement covariance ``R`` (6.30) from a scalar or per-axis sigma, or a full matrix."""
    if isinstance(sigma, float | int) and not isinstance(sigma, bool):
        if not (math.isfinite(sigma) and sigma > 0.0):
            raise KalmanError(
                f"{what}: sigma must be finite and > 0 (a positive definite covariance), got {sigma!r}"
            )
        return np.diag(np.full(m, float(sigma) * float(sigma)))
    s = np.asarray(sigma, dtype=np.float64)
    if s.ndim == 0 or s.shape == (m,):
        if not (np.all(np.isfinite(s)) and np.all(s > 0.0)):
            raise KalmanError(
                f"{what}: sigma must be finite and > 0 (a positive definite covariance), got {sigma!r}"
            )
        return np.diag(np.broadcast_to(s * s, (m,)))
    if s.shape != (m, m):
        raise KalmanError(
            f"{what}: sigma must be a scalar, shape ({m},) or a ({m}, {m}) covariance, got {s.shape}"
        )
    # np.allclose(s, s.T) written out (its default tolerances), without its per-call overhead.
    if not (np.isfinite(s).all() and (np.abs(s - s.T) <= 1e-8 + 1e-5 * np.abs(s.T)).all()):
        raise KalmanError(f"{what}: covariance must be finite and symmetric")
    if m == 1:
        definite = s[0, 0] > 0.0
    elif m == 2:  # Sylvester's criterion, as Cholesky would decide it
        definite = s[0, 0] > 0.0 and s[0, 0] * s[1, 1] - s[0, 1] * s[1, 0] > 0.0
    else:
        try:
            np.linalg.cholesky(s)
            definite = True
        except np.linalg.LinAlgError:
            definite = False
    if not definite:
        raise KalmanError(f"{what}: measurement covariance must be positive definite")
    return s.copy()


class NedKalmanFilter:
    """IMU-driven NED position/velocity filter with multi-rate measurement updates (section 6.1.4).

    Example::

        >>> kf = NedKalmanFilter(KalmanConfig(accel_sigma=0.1))
        >>> for _ in range(50):
        ...     kf.predict([0.0, 0.0, 0.0], 0.02)
        >>> kf.update_velocity([0.5, 0.0], sigma=0.05, axes=(0, 1))
        True
        >>> kf.update_height(None, 0.1)  # no barometer sample this step
        False
        >>> bool(abs(kf.velocity[0] - 0.5) < 0.05)
        True

    Args:
        config: Noise figures.
        x0: Initial state, shape ``(6,)`` (``(9,)`` with the bias state, ``(12,)`` with its rate
            too); zeros by default.
    """

    def __init__(self, config: KalmanConfig | None = None, x0: ArrayLike | None = None) -> None:
        self.config = config if config is not None else KalmanConfig()
        c = self.config
        self.dim = 6 if c.bias_sigma is None else (9 if c.bias_rate_sigma is None else 12)
        self._x = np.zeros((self.dim, 1))
        if x0 is not None:
            x = np.asarray(x0, dtype=np.float64).reshape(-1)
            if x.shape != (self.dim,) or not np.all(np.isfinite(x)):
                raise KalmanError(
                    f"NedKalmanFilter: x0 must be {self.dim} finite numbers, got shape {x.shape}"
                )
            self._x = x.reshape(-1, 1).copy()
        p = [c.position_sigma**2] * 3 + [c.velocity_sigma**2] * 3
        if self.dim >= 9:
            p += list(_sigma3(c.bias_initial_sigma, "bias_initial_sigma") ** 2)
        if self.dim == 12:
            p += list(_sigma3(c.bias_rate_initial_sigma, "bias_rate_initial_sigma") ** 2)
        self._P: FloatArray = np.diag(p)
        #: The thesis's input-noise covariance ``Q = E{w w^T}`` (6.31), 3 x 3 [m^2/s^4].
        self.Q: FloatArray = np.diag(_sigma3(c.accel_sigma, "accel_sigma") ** 2)
        self.F: FloatArray = np.eye(self.dim)
        self.B: FloatArray = np.zeros((self.dim, 3))
        #: Measurement matrix (the thesis's ``C``) and covariance of the last update.
        self.H: FloatArray = np.zeros((0, self.dim))
        self.R: FloatArray = np.zeros((0, 0))
        #: Normalised innovation squared of the last update attempt (NaN before any).
        self.last_nis = math.nan
        self._K: FloatArray = np.zeros((self.dim, 1))
        self._eye = np.eye(self.dim)
        # The step's F, B, F^T and state-space process noise, for the last dt (see predict).
        self._model_dt = math.nan
        self._ft: FloatArray = self.F
        self._q: FloatArray = np.zeros((self.dim, self.dim))
        self._gates: dict[int, float] = {}
        self._row_cache: dict[tuple[int, ...], FloatArray] = {}

    # ------------------------------------------------------------------------------ state
    @property
    def x(self) -> FloatArray:
        """State estimate ``(x_g, y_g, z_g, u_g, v_g, w_g[, b])``, shape ``(6,)`` or ``(9,)``."""
        return self._x.reshape(-1).copy()

    @x.setter
    def x(self, value: ArrayLike) -> None:
        v = np.asarray(value, dtype=np.float64).reshape(-1)
        if v.shape != (self.dim,):
            raise KalmanError(f"NedKalmanFilter: x must have {self.dim} elements, got {v.shape}")
        self._x = v.reshape(-1, 1).copy()

    @property
    def P(self) -> FloatArray:
        """State covariance (6.29), shape ``(dim, dim)``."""
        return self._P

    @P.setter
    def P(self, value: ArrayLike) -> None:
        p = np.asarray(value, dtype=np.float64)
        if p.shape != (self.dim, self.dim):
            raise KalmanError(f"NedKalmanFilter: P must be {self.dim} x {self.dim}, got {p.shape}")
        self._P = p.copy()

    @property
    def K(self) -> FloatArray:
        """Gain of the last update, the thesis's ``H(k)`` (6.26)."""
        return self._K

    @property
    def position(self) -> FloatArray:
        """NED position [m], shape ``(3,)``."""
        return self.x[0:3]

    @property
    def velocity(self) -> FloatArray:
        """NED velocity [m/s], shape ``(3,)``."""
        return self.x[3:6]

    @property
    def bias(self) -> FloatArray:
        """NED acceleration bias [m/s^2], shape ``(3,)`` (zeros without the bias state)."""
        return self.x[6:9] if self.dim >= 9 else np.zeros(3)

    @property
    def bias_rate(self) -> FloatArray:
        """NED rate of the acceleration bias [m/s^3], shape ``(3,)`` (zeros without the rate state)."""
        return self.x[9:12] if self.dim == 12 else np.zeros(3)

    # ------------------------------------------------------------------------ time update
    def predict(self, acceleration_ned: ArrayLike | None, dt: float) -> None:
        """Time update over ``dt`` with the IMU's NED acceleration as input, (6.24)-(6.25).

        Args:
            acceleration_ned: ``u = (ax_g, ay_g, az_g)`` [m/s^2], shape ``(3,)``
                (:func:`ned_acceleration`); ``None`` propagates with zero acceleration.
            dt: Step [s], > 0.

        Raises:
            KalmanError: For a non-positive ``dt`` or an input of the wrong shape.
        """
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise KalmanError(f"NedKalmanFilter.predict: dt must be finite and > 0, got {dt}")
        u = (
            np.zeros(3)
            if acceleration_ned is None
            else np.asarray(acceleration_ned, dtype=np.float64).reshape(-1)
        )
        if u.shape != (3,) or not np.isfinite(u).all():
            raise KalmanError(
                f"NedKalmanFilter.predict: acceleration must be 3 finite numbers, got {acceleration_ned!r}"
            )
        if dt != self._model_dt:
            i3 = np.eye(3)
            f = np.eye(self.dim)
            f[0:3, 3:6] = dt * i3  # A of (6.23)
            b = np.zeros((self.dim, 3))
            b[0:3] = 0.5 * dt * dt * i3  # B of (6.23)
            b[3:6] = dt * i3
            q = b @ self.Q @ b.T  # B Q B^T of (6.25)
            if self.dim >= 9:
                f[0:3, 6:9] = -0.5 * dt * dt * i3  # the bias enters like the input, with a minus sign
                f[3:6, 6:9] = -dt * i3
                sb = _sigma3(self.config.bias_sigma or 0.0, "bias_sigma")
                q[6:9, 6:9] = np.diag(sb * sb * dt)  # bias random walk
            if self.dim == 12:
                # b(t) = b + r t over the step, integrated into v and p like the bias itself.
                f[0:3, 9:12] = -(dt**3) / 6.0 * i3
                f[3:6, 9:12] = -0.5 * dt * dt * i3
                f[6:9, 9:12] = dt * i3
                sr = _sigma3(self.config.bias_rate_sigma or 0.0, "bias_rate_sigma")
                q[9:12, 9:12] = np.diag(sr * sr * dt)  # rate random walk
            self.F, self.B, self._q, self._ft = f, b, q, np.ascontiguousarray(f.T)
            self._model_dt = dt
        # (6.24), (6.25): x <- F x + B u, P <- F P F^T + B Q B^T.
        self._x, self._P = kernels.predict(self._x, self._P, self.F, self.B, u.reshape(3, 1), self._q)

    # ------------------------------------------------------------------- measurement updates
    def _update(self, z: FloatArray, h: FloatArray, r: FloatArray) -> bool:
        """The update (6.26)-(6.28) of ``z = h x + v``, ``E{v v^T} = r``; Joseph form for ``P``."""
        gate = self.config.gate
        m = z.shape[0]
        threshold = math.inf
        if gate is not None:
            threshold = self._gates.get(m, math.nan)
            if math.isnan(threshold):
                threshold = self._gates[m] = float(chi2.ppf(gate, df=m))
        applied, nis, x, p, k = kernels.update(self._x, self._P, h, z.reshape(m, 1), r, threshold)
        self.last_nis = nis
        if not applied:
            return False
        self.H, self.R, self._K, self._x, self._P = h, r, k, x, p
        return True

    def _rows(self, offset: int, axes: Sequence[int]) -> FloatArray:
        key = (offset, *axes) if isinstance(axes, tuple) else None
        h = self._row_cache.get(key) if key is not None else None
        if h is not None:
            return h
        ax = [int(a) for a in axes]
        if not ax or any(a not in (0, 1, 2) for a in ax) or len(set(ax)) != len(ax):
            raise KalmanError(f"NedKalmanFilter: axes must be distinct values of 0, 1, 2, got {axes!r}")
        h = np.zeros((len(ax), self.dim))
        for i, a in enumerate(ax):
            h[i, offset + a] = 1.0
        if key is not None:
            self._row_cache[key] = h  # shared by the updates: never written to
        return h

    @staticmethod
    def _values(value: ArrayLike, m: int, what: str) -> FloatArray:
        if m == 1 and isinstance(value, float | int) and math.isfinite(value):
            return np.array([float(value)])
        z = np.asarray(value, dtype=np.float64).reshape(-1)
        if z.shape != (m,) or not np.isfinite(z).all():
            raise KalmanError(f"NedKalmanFilter.{what}: expected {m} finite values, got {value!r}")
        return z

    def update_height(self, height: float | None, sigma: float) -> bool:
        """Height above the floor (barometer (6.22) or height laser): ``z_g = -height``.

        Args:
            height: Height [m] (positive up); ``None`` when the sensor has no sample this step.
            sigma: Its standard deviation [m].

        Returns:
            Whether the update was applied (False for ``None`` or a gated outlier).
        """
        if height is None:
            return False
        h = self._rows(0, (2,))
        return self._update(
            -self._values(height, 1, "update_height"), h, _covariance(sigma, 1, "update_height")
        )

    def update_velocity(
        self, velocity_ned: ArrayLike | None, sigma: float | ArrayLike, axes: Sequence[int] = (0, 1, 2)
    ) -> bool:
        """NED velocity (visual odometry), all or some axes.

        Args:
            velocity_ned: Measured velocity on ``axes`` [m/s], shape ``(len(axes),)``; ``None`` (or
                any NaN, as an invalid VO frame gives) skips the update.
            sigma: Standard deviation [m/s] (scalar or per axis) or covariance ``(m, m)`` [m^2/s^2].
            axes: Which NED axes are measured (the thesis: ``(0, 1)``, ``u_g`` and ``v_g``).

        Returns:
            Whether the update was applied.
        """
        if velocity_ned is None or not np.all(np.isfinite(np.asarray(velocity_ned, dtype=np.float64))):
            return False
        h = self._rows(3, axes)
        m = h.shape[0]
        return self._update(
            self._values(velocity_ned, m, "update_velocity"), h, _covariance(sigma, m, "update_velocity")
        )

    def update_position(
        self, position_ned: ArrayLike | None, sigma: float | ArrayLike, axes: Sequence[int] = (0, 1, 2)
    ) -> bool:
        """NED position (a laser fix, known-map localization), all or some axes.

        Args:
            position_ned: Measured position on ``axes`` [m], shape ``(len(axes),)``; ``None`` skips.
            sigma: Standard deviation [m] (scalar or per axis) or covariance ``(m, m)`` [m^2].
            axes: Which NED axes are measured.

        Returns:
            Whether the update was applied.
        """
        if position_ned is None:
            return False
        h = self._rows(0, axes)
        m = h.shape[0]
        return self._update(
            self._values(position_ned, m, "update_position"), h, _covariance(sigma, m, "update_position")
        )

    def update_projection(
        self,
        direction: ArrayLike,
        value: ArrayLike | None,
        sigma: float | ArrayLike,
        quantity: str = "position",
    ) -> bool:
        """Position or velocity along given directions only, ``z = D p`` (or ``D v``).

        For a measurement that constrains some directions and not others: the distance to one wall
        fixes the position along its normal only, laser odometry in a corridor fixes the velocity
        across it but not along it. Give only the observable directions; the others keep the
        prediction.

        Args:
            direction: Unit NED direction(s), shape ``(3,)`` or ``(m, 3)`` (normalised here).
            value: The measured projection(s) [m or m/s], shape ``(m,)``; ``None`` skips.
            sigma: Standard deviation (scalar or per row) or covariance ``(m, m)``.
            quantity: ``"position"`` or ``"velocity"``.

        Returns:
            Whether the update was applied.
        """
        if value is None:
            return False
        d = np.atleast_2d(np.asarray(direction, dtype=np.float64))
        if d.ndim != 2 or d.shape[1] != 3 or not np.isfinite(d).all():
            raise KalmanError(
                f"NedKalmanFilter.update_projection: direction must have shape (3,) or (m, 3), got {d.shape}"
            )
        norms = np.sqrt(np.add.reduce(d * d, axis=1))  # np.linalg.norm(d, axis=1), without its overhead
        if (norms <= 0.0).any():
            raise KalmanError("NedKalmanFilter.update_projection: a direction is zero")
        d = d / norms[:, None]
        if quantity not in ("position", "velocity"):
            raise KalmanError(
                f"NedKalmanFilter.update_projection: quantity must be 'position' or 'velocity', "
                f"got {quantity!r}"
            )
        offset = 0 if quantity == "position" else 3
        m = d.shape[0]
        h = np.zeros((m, self.dim))
        h[:, offset : offset + 3] = d
        return self._update(
            self._values(value, m, "update_projection"), h, _covariance(sigma, m, "update_projection")
        )


def nees(x_true: ArrayLike, x_est: ArrayLike, covariance: ArrayLike) -> float:
    """Normalised estimation error squared ``e^T P^-1 e``, ``e = x_true - x_est``.

    For a consistent filter it is chi-square distributed with ``n = len(e)`` degrees of freedom.

    Args:
        x_true: True state, shape ``(n,)``.
        x_est: Estimate, shape ``(n,)``.
        covariance: The filter's covariance ``P``, shape ``(n, n)``.
    """
    e = np.asarray(x_true, dtype=np.float64).reshape(-1) - np.asarray(x_est, dtype=np.float64).reshape(-1)
    p = np.asarray(covariance, dtype=np.float64)
    if p.shape != (e.size, e.size):
        raise KalmanError(f"nees: covariance of shape {p.shape} for an error of {e.size} elements")
    return float(e @ np.linalg.solve(p, e))


def nees_bounds(dof: int, runs: int = 1, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided chi-square interval of the NEES averaged over ``runs`` Monte Carlo runs.

    ``runs`` times the average of ``runs`` independent NEES values of ``dof`` degrees of freedom is
    chi-square with ``runs * dof`` degrees of freedom.

    Args:
        dof: State dimension ``n``.
        runs: Number of independent runs averaged.
        confidence: Probability inside the interval (0.95: the 2.5 % and 97.5 % points).

    Returns:
        ``(lower, upper)`` of the average NEES.
    """
    if dof < 1 or runs < 1 or not 0.0 < confidence < 1.0:
        raise KalmanError(
            f"nees_bounds: need dof >= 1, runs >= 1, 0 < confidence < 1; got {dof}, {runs}, {confidence}"
        )
    tail = 0.5 * (1.0 - confidence)
    k = dof * runs
    return float(chi2.ppf(tail, k) / runs), float(chi2.ppf(1.0 - tail, k) / runs)
