"""The sensor-only estimators as they were before their speed-up (commit 904608e), kept as the reference.

:mod:`baselines.estimation` (the wall, tilt and Kalman filters) and the wall fits the corner
estimator calls were rewritten for speed: the per-beam association and line fits compiled, the
filters' small-matrix algebra written out instead of filterpy's general calls. This module is the
earlier implementation of what changed, copied unchanged except that the modules are one file
here; the known-map estimator's fusion of a localizer pose (``MapStateEstimator._localize`` of
:mod:`baselines.agents.navigate_sensors`: numpy's ``eigh`` and ``solve``, scipy's ``chi2.ppf``
per scan) is a subclass of the current estimator. What is still the 904608e text, and binds to
nothing that changed, is imported from the package: :class:`baselines.localization.walls.WallLocator`
(with :func:`baselines.geometry.fit_line`),
``LaserGeometry.level_points``, ``_sigma3`` of :mod:`baselines.estimation.kalman` and five methods
of :class:`baselines.estimation.wall_state.WallStateEstimator`, which the reference estimator
inherits (it keeps its own ``__init__`` and ``update``). :data:`UNCHANGED` holds a hash of each
one's 904608e source; ``tests/baselines/test_frozen_references.py`` fails when the package's text
moves away from it (then copy the 904608e text here instead of importing it): so
:class:`~baselines.estimation.tilt.TiltFilter` and :class:`~baselines.estimation.kalman.KalmanConfig`
are copied, since the package's gained the map estimator's bias-rate state and its inputs.
``tests/baselines/estimation/test_fast_estimators.py`` checks that both give the same estimates,
sticks and flights. Do not optimise this file: it is the yardstick.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from filterpy.kalman import KalmanFilter
from numpy.typing import ArrayLike
from scipy.stats import chi2

from baselines.agents.navigate_sensors import MapStateEstimator
from baselines.estimation import wall_state
from baselines.estimation.kalman import KalmanError, _sigma3  # unchanged
from baselines.estimation.position_velocity import baro_height
from baselines.estimation.wall_state import Estimate, WallFixStatus
from baselines.geometry import LaserGeometry, wrap_angle
from baselines.localization.wall_segments import SegmentLocatorConfig, SegmentWallLocator
from baselines.localization.walls import KnownWall, WallLocator  # unchanged since 904608e
from uav_envs.frames import GRAVITY, FloatArray, euler_to_rotation

#: The commit this module keeps.
UNCHANGED_SINCE = "904608e"
#: ``module:qualified name`` of each package object this module imports or inherits -> the first
#: 16 hex digits of the SHA-256 of its source text at :data:`UNCHANGED_SINCE` (``textwrap.dedent(
#: inspect.getsource(obj))``, UTF-8); the module globals these bind to are the ones imported here.
#: What they call in turn is not covered: ``SegmentWallLocator`` fits its lines with
#: ``baselines.features.lines``, whose speed-up has its own reference
#: (``tests/baselines/features/reference_extraction.py``).
UNCHANGED: dict[str, str] = {
    "baselines.localization.walls:WallLocator": "892129eb38668cc0",
    "baselines.geometry:fit_line": "f1ff22f7de4a85b2",
    "baselines.geometry:LaserGeometry": "050fb3da677eb345",
    "baselines.estimation.kalman:_sigma3": "bc3b4ef277c0ebd6",
    "baselines.estimation.wall_state:WallStateEstimator.reset": "294fa2a9bce8546c",
    "baselines.estimation.wall_state:WallStateEstimator._new_laser": "d0603b7847e46f0a",
    "baselines.estimation.wall_state:WallStateEstimator._robust_fix": "e0c2bf2c2dbf0a24",
    "baselines.estimation.wall_state:WallStateEstimator._tilt_correction": "0c4c6d04a8d3a1e7",
    "baselines.estimation.wall_state:WallStateEstimator._partial_update": "37169d0fc7c50c34",
    "baselines.estimation.position_velocity:baro_height": "81a077887f8b8afb",
    "baselines.estimation.kalman:KalmanError": "303bd964fa4ac4ba",
    "baselines.localization.walls:KnownWall": "d2caa983961114c7",
    "baselines.localization.wall_segments:SegmentWallLocator": "b493b9d0fa5a7b21",
    "baselines.localization.wall_segments:SegmentLocatorConfig": "ff37f7fbd244c252",
    "baselines.geometry:wrap_angle": "53bd8f91c06348ac",
    "baselines.estimation.wall_state:Estimate": "1106fc23094b18ff",
    "baselines.estimation.wall_state:WallFixStatus": "32acb592e685aa94",
    "baselines.estimation.samples:new_sample": "796872d4bd76a6f2",
    "uav_envs.frames:euler_to_rotation": "6202c71b6df92439",
}


# ======================================== estimation/tilt.py (TiltFilter)
class TiltFilter:
    """Roll and pitch from the gyros, pulled slowly to the IMU's own attitude, with gyro-bias estimation.

    A hobby AHRS such as the ArduIMU pulls its tilt towards the direction of the measured specific
    force within about half a second (section 3.6: "inherently flawed in non-zero acceleration
    flight conditions"), so in accelerating flight its roll and pitch lean towards making the
    acceleration look like gravity. This filter integrates the body rates through the Euler
    kinematics (4.2) and corrects towards the unit's attitude (a complementary filter), with the
    gyro biases estimated. During an optional warm-up (the vehicle holding still) it follows the
    unit closely and takes the mean gyro reading as the bias; afterwards it trusts the gyros over
    ``slow_time_constant``.

    Args:
        dt: Step [s].
        time_constant: Time constant of the pull to the unit's attitude [s] (after the warm-up
            when ``slow_time_constant`` is given).
        bias_time_constant: Time constant of the bias integral [s].
        warmup: Duration of the warm-up [s] (0: none).
        slow_time_constant: Time constant after the warm-up [s] (``None``: ``time_constant``).
    """

    def __init__(
        self,
        dt: float,
        time_constant: float = 2.0,
        bias_time_constant: float = 10.0,
        warmup: float = 0.0,
        slow_time_constant: float | None = None,
    ) -> None:
        self.dt = float(dt)
        self.kp = 1.0 / float(time_constant)
        self.ki = self.kp / float(bias_time_constant)
        self.warmup = float(warmup)
        self.kp_slow = self.kp if slow_time_constant is None else 1.0 / float(slow_time_constant)
        # After the warm-up the bias integral is slowed with the pull so that the error dynamics
        # s^2 + kp s + ki keep a damping ratio of 0.707 (ki = kp^2 / 2).
        self.ki_slow = min(self.ki, 0.5 * self.kp_slow**2)
        self.reset()

    def reset(self) -> None:
        """Forget the state (the next :meth:`update` starts from the unit's attitude)."""
        self.tilt: FloatArray | None = None
        self.bias = np.zeros(2)
        self.elapsed = 0.0
        self._rate_sum = np.zeros(2)
        self._warm_start = np.zeros(2)
        self._n = 0

    def update(self, body_rates: ArrayLike, unit_roll: float, unit_pitch: float) -> tuple[float, float]:
        """One step: returns the filtered ``(roll, pitch)`` [rad].

        Args:
            body_rates: ``(p, q, r)`` [rad/s].
            unit_roll: The IMU's roll [rad].
            unit_pitch: The IMU's pitch [rad].
        """
        w = np.asarray(body_rates, dtype=np.float64)
        self.elapsed += self.dt
        if self.tilt is None:
            self.tilt = np.array([unit_roll, unit_pitch], dtype=np.float64)
            return float(self.tilt[0]), float(self.tilt[1])
        phi, theta = float(self.tilt[0]), float(self.tilt[1])
        # Roll and pitch rows of the Euler kinematics (4.2).
        dphi = w[0] + math.tan(theta) * (math.sin(phi) * w[1] + math.cos(phi) * w[2])
        dtheta = math.cos(phi) * w[1] - math.sin(phi) * w[2]
        err = np.array([wrap_angle(unit_roll - phi), wrap_angle(unit_pitch - theta)])
        kp = self.kp
        if self.warmup > 0.0:
            if self.elapsed <= self.warmup:
                if self._n == 0:
                    self._warm_start = np.array([unit_roll, unit_pitch], dtype=np.float64)
                self._rate_sum += np.array([dphi, dtheta])
                self._n += 1
                self.tilt = np.array([unit_roll, unit_pitch], dtype=np.float64)
                return unit_roll, unit_pitch
            if self._n:
                # Mean gyro Euler rate minus the mean true one (the unit's tilt change, right on
                # average when the vehicle holds still).
                change = (np.asarray(self.tilt) - self._warm_start) / (self._n * self.dt)
                self.bias = self._rate_sum / self._n - change
                self._n = 0
            kp = self.kp_slow
        ki = self.ki_slow if self.warmup > 0.0 else self.ki
        self.bias -= ki * err * self.dt
        self.tilt = self.tilt + self.dt * (np.array([dphi, dtheta]) - self.bias + kp * err)
        return float(self.tilt[0]), float(self.tilt[1])


# ======================================== estimation/kalman.py (KalmanConfig)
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
    """

    accel_sigma: float | tuple[float, float, float] = 0.2
    bias_sigma: float | tuple[float, float, float] | None = None
    position_sigma: float = 1.0
    velocity_sigma: float = 1.0
    bias_initial_sigma: float | tuple[float, float, float] = 0.2
    gate: float | None = None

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


# ======================================== estimation/position_velocity.py
class PositionVelocityFilter:
    """Kalman filter of position and velocity per axis, acceleration in, position fixes out.

    State per axis ``(p, v)``; :meth:`predict` integrates a known acceleration (the IMU's
    specific force turned into NED, :meth:`ned_acceleration`, the structure of (6.23)),
    :meth:`update` fuses a position fix (laser walls, barometer height). The axes share one
    filterpy :class:`~filterpy.kalman.KalmanFilter` with state ``(p_1, v_1, p_2, v_2, ...)``.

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
        kf = KalmanFilter(dim_x=self.stride * self.n, dim_z=self.n, dim_u=self.n)
        kf.F = np.kron(eye, f_axis)
        kf.B = np.kron(eye, b_axis)
        kf.H = np.kron(eye, h_axis)
        kf.Q = np.kron(eye, q_axis)
        kf.R = eye * position_sigma**2
        self.kf = kf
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
        self.kf.x = np.zeros((self.stride * self.n, 1))
        self.kf.P = self._initial_covariance(1.0)
        self.initialised = position is not None
        if position is not None:
            p = np.asarray(position, dtype=np.float64).reshape(self.n)
            self.kf.x[0 :: self.stride, 0] = p
            self.kf.P = self._initial_covariance(float(position_variance))

    @staticmethod
    def ned_acceleration(specific_force: ArrayLike, euler: ArrayLike) -> FloatArray:
        """NED acceleration ``R(euler) f + g e_3`` [m/s^2], shape ``(3,)`` (eq. (4.3) at the CG)."""
        e = np.asarray(euler, dtype=np.float64)
        r = euler_to_rotation(float(e[0]), float(e[1]), float(e[2]))
        return np.asarray(r @ np.asarray(specific_force, dtype=np.float64) + np.array([0.0, 0.0, GRAVITY]))

    def predict(self, acceleration: ArrayLike) -> None:
        """Propagate one ``dt`` with the acceleration [m/s^2], shape ``(n_axes,)``."""
        a = np.asarray(acceleration, dtype=np.float64).reshape(self.n, 1)
        self.kf.predict(u=a)

    def update(self, position: ArrayLike | None) -> None:
        """Fuse a position fix [m], shape ``(n_axes,)``; ``None`` when there is none this step."""
        if position is None:
            return
        p = np.asarray(position, dtype=np.float64).reshape(self.n)
        if not self.initialised:
            self.reset(p)
            return
        self.kf.update(p.reshape(self.n, 1))

    def update_projection(self, direction: ArrayLike, value: float, sigma: float | None = None) -> None:
        """Fuse one scalar fix of ``direction . p`` [m] (e.g. the distance to a single wall).

        Args:
            direction: Unit vector of the measured component, shape ``(n_axes,)``.
            value: Measured ``direction . p`` [m].
            sigma: Its standard deviation [m] (default: that of a position fix).
        """
        u = np.asarray(direction, dtype=np.float64).reshape(self.n)
        kf = self.kf
        h = np.zeros((1, self.stride * self.n))
        h[0, 0 :: self.stride] = u
        r = float(kf.R[0, 0]) if sigma is None else float(sigma) ** 2
        innovation = float(value) - float((h @ kf.x)[0, 0])
        s = float((h @ kf.P @ h.T)[0, 0]) + r
        k = (kf.P @ h.T) / s  # Kalman gain of a scalar measurement
        kf.x = kf.x + k * innovation
        i_kh = np.eye(self.stride * self.n) - k @ h
        kf.P = i_kh @ kf.P @ i_kh.T + r * (k @ k.T)  # Joseph form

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
        u = np.asarray(direction, dtype=np.float64).reshape(self.n)
        h = np.zeros((1, self.stride * self.n))
        h[0, 0 :: self.stride] = u
        nu = float(value) - float((h @ self.kf.x)[0, 0])
        return nu, float((h @ self.kf.P @ h.T)[0, 0]) + float(sigma) ** 2

    def inflate(self, direction: ArrayLike, variance: float) -> None:
        """Add ``variance`` [m^2] to the position uncertainty along a unit ``direction``, shape ``(n_axes,)``.

        For a filter that has to doubt its position along one direction (a fix it had
        taken may have been wrong), so that the next fixes are weighed and gated afresh.
        """
        u = np.asarray(direction, dtype=np.float64).reshape(self.n)
        h = np.zeros((self.stride * self.n, 1))
        h[0 :: self.stride, 0] = u
        self.kf.P = self.kf.P + float(variance) * (h @ h.T)

    @property
    def position(self) -> FloatArray:
        """Estimated position [m], shape ``(n_axes,)``."""
        return np.asarray(self.kf.x[0 :: self.stride, 0].copy())

    @property
    def velocity(self) -> FloatArray:
        """Estimated velocity [m/s], shape ``(n_axes,)``."""
        return np.asarray(self.kf.x[1 :: self.stride, 0].copy())

    @property
    def bias(self) -> FloatArray:
        """Estimated acceleration bias (true minus input) [m/s^2], shape ``(n_axes,)`` (zeros without it)."""
        if not self.has_bias:
            return np.zeros(self.n)
        return np.asarray(self.kf.x[2 :: self.stride, 0].copy())


# ======================================== estimation/wall_state.py (WallStateEstimator)
class WallStateEstimator(wall_state.WallStateEstimator):
    """904608e's estimator: its ``__init__`` and ``update`` as they were (the numpy
    :class:`~baselines.localization.walls.WallLocator`, ``LaserGeometry.level_points`` and the
    filterpy :class:`PositionVelocityFilter` above); ``reset``, ``_new_laser``, ``_robust_fix``,
    ``_tilt_correction`` and ``_partial_update``, unchanged since, are inherited (see
    :data:`UNCHANGED`). The arguments: :class:`baselines.estimation.wall_state.WallStateEstimator`.
    """

    def __init__(
        self,
        dt: float,
        laser: LaserGeometry,
        walls: Sequence[KnownWall],
        p0: float,
        position_guess: Sequence[float],
        yaw_gain: float = 0.3,
        first_gate: float = 1.0,
        gate: float = 0.35,
        imu_acceleration: bool = True,
        accel_sigma: float = 0.8,
        tilt_filter: bool = False,
        thrust_tilt: bool = False,
        bias_sigma: float = 0.6,
        max_tilt_correction: float = 0.1,
        gyro_bias_time_constant: float = 2.0,
        vertical_bias_sigma: float = 0.05,
        robust: bool = False,
        segments: SegmentLocatorConfig | None = None,
        gate_probability: float = 0.999,
        initial_sigma: float = 0.5,
        wall_sigma: float = 0.03,
        yaw_gate: float = math.radians(5.0),
        fix_interval: float = 0.0,
        relock_scans: int = 10,
        landmarks: Sequence[KnownWall] | None = None,
    ) -> None:
        if not 0.0 < gate_probability < 1.0:
            raise ValueError(f"gate_probability must be in (0, 1), got {gate_probability}")
        if not (initial_sigma > 0.0 and wall_sigma > 0.0 and yaw_gate > 0.0):
            raise ValueError(
                f"initial_sigma, wall_sigma and yaw_gate must be positive, got {initial_sigma}, "
                f"{wall_sigma}, {yaw_gate}"
            )
        self.dt = float(dt)
        self.laser = laser
        self.locator = WallLocator(walls, gate=first_gate)
        self.robust = bool(robust)
        lines = list(walls) if landmarks is None or len(landmarks) == 0 else list(landmarks)
        self.landmark_owner = []
        for f in lines:
            owner = [i for i, w in enumerate(walls) if float(f.normal @ w.normal) > 0.999]
            if not owner:
                raise ValueError(f"landmark {f} is parallel to none of the walls")
            self.landmark_owner.append(owner[0])
        self.walls = list(walls)
        self.segment_locator = SegmentWallLocator(lines, segments)
        self.gate_threshold = float(chi2.ppf(gate_probability, 1))
        self.initial_sigma = float(initial_sigma)
        self.wall_sigma = float(wall_sigma)
        self.yaw_gate = float(yaw_gate)
        self.fix_interval = float(fix_interval)
        self.relock_scans = int(relock_scans)
        self.status = WallFixStatus()
        self.first_gate = float(first_gate)
        self.gate = float(gate)
        self.p0 = float(p0)
        self.position_guess = np.asarray(position_guess, dtype=np.float64)[:2]
        self.yaw_gain = float(yaw_gain)
        self.imu_acceleration = bool(imu_acceleration)
        self.tilt = TiltFilter(self.dt, bias_time_constant=gyro_bias_time_constant) if tilt_filter else None
        self.thrust_tilt = bool(thrust_tilt)
        self.max_tilt_correction = float(max_tilt_correction)
        self.horizontal = PositionVelocityFilter(
            self.dt,
            n_axes=2,
            accel_sigma=accel_sigma,
            position_sigma=0.03,
            bias_sigma=bias_sigma if self.thrust_tilt else None,
        )
        self.vertical = PositionVelocityFilter(
            self.dt,
            n_axes=1,
            accel_sigma=0.8,
            position_sigma=0.12,
            bias_sigma=vertical_bias_sigma if self.thrust_tilt else None,
        )
        self.reset()

    def update(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> Estimate:
        """Fuse one step's observation.

        Args:
            obs: With ``imu`` (9,), ``baro`` (1,) and ``laser`` (n,).
            info: The step's info (only ``sample_time`` is read).
        """
        imu = np.asarray(obs["imu"], dtype=np.float64)
        f, rates, att = imu[0:3], imu[3:6], imu[6:9].copy()
        if self.tilt is not None:
            att[0], att[1] = self.tilt.update(rates, float(att[0]), float(att[1]))
        yaw = wrap_angle(float(att[2]) + self.yaw_offset)
        euler = np.array([float(att[0]), float(att[1]), yaw])
        acc = PositionVelocityFilter.ned_acceleration(f, euler)
        if self.robust and not self.horizontal.initialised:
            self.horizontal.reset(self.position_guess, self.initial_sigma**2)
        if self.horizontal.initialised:
            if self.thrust_tilt:
                # Thrust along body z only: the rest of the horizontal acceleration is the bias.
                acc_h = PositionVelocityFilter.ned_acceleration([0.0, 0.0, f[2]], euler)[:2]
            else:
                acc_h = acc[:2] if self.imu_acceleration else np.zeros(2)
            self.horizontal.predict(acc_h)
        if self.vertical.initialised:
            self.vertical.predict([-acc[2]])
        self.vertical.update([baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), self.p0)])
        fix = False
        n_fixed = n_rejected = 0
        self.status.inertial_time += self.dt
        new_scan = "laser" in obs and self._new_laser(info)
        if new_scan and self.robust and self.laser_time >= self.last_fix_time + self.fix_interval - 1e-9:
            self.last_fix_time = self.laser_time
            pts = self.laser.level_points(obs["laser"], float(att[0]), float(att[1]))
            n_fixed, n_rejected = self._robust_fix(pts, yaw)
            fix = n_fixed > 0
        elif new_scan and not self.robust:
            pts = self.laser.level_points(obs["laser"], float(att[0]), float(att[1]))
            guess = self.horizontal.position if self.horizontal.initialised else self.position_guess
            wf = self.locator.locate(pts, guess, yaw)
            if wf.yaw is not None:
                gain = self.yaw_gain if self.have_yaw_fix else 1.0
                self.yaw_offset = wrap_angle(self.yaw_offset + gain * wrap_angle(wf.yaw - yaw))
                self.have_yaw_fix = True
            if wf.position is not None:
                self.horizontal.update(wf.position)
                self.locator.gate = self.gate
                fix = True
                self.status.inertial_time = 0.0
            elif wf.yaw is not None and self.horizontal.initialised:
                self._partial_update(wf)
        self.status.longest_inertial_time = max(self.status.longest_inertial_time, self.status.inertial_time)
        h = float(self.vertical.position[0]) if self.vertical.initialised else 0.0
        vh = float(self.vertical.velocity[0]) if self.vertical.initialised else 0.0
        p = self.horizontal.position if self.horizontal.initialised else self.position_guess.copy()
        v = self.horizontal.velocity if self.horizontal.initialised else np.zeros(2)
        euler[2] = wrap_angle(float(att[2]) + self.yaw_offset)
        corr = self._tilt_correction(float(euler[2]), float(f[2])) if self.thrust_tilt else np.zeros(2)
        euler[:2] += corr
        rates_out = rates.copy()
        if self.tilt is not None:
            # A gyro bias left in the rates makes the observer of the inner loop (section 4.5)
            # hold the angle off its command.
            rates_out[:2] -= self.tilt.bias
        return Estimate(
            np.array([p[0], p[1], -h]),
            np.array([v[0], v[1], -vh]),
            euler,
            rates_out,
            fix,
            corr,
            n_fixed if self.robust else 2 * int(fix),
            n_rejected,
        )


# ======================================== estimation/kalman.py (NedKalmanFilter)
def _covariance(sigma: float | ArrayLike, m: int, what: str) -> FloatArray:
    """A measurement covariance ``R`` (6.30) from a scalar or per-axis sigma, or a full matrix."""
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
    if not (np.all(np.isfinite(s)) and np.allclose(s, s.T)):
        raise KalmanError(f"{what}: covariance must be finite and symmetric")
    try:
        np.linalg.cholesky(s)
    except np.linalg.LinAlgError:
        raise KalmanError(f"{what}: measurement covariance must be positive definite") from None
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
        x0: Initial state, shape ``(6,)`` (``(9,)`` with the bias state); zeros by default.
    """

    def __init__(self, config: KalmanConfig | None = None, x0: ArrayLike | None = None) -> None:
        self.config = config if config is not None else KalmanConfig()
        c = self.config
        self.dim = 6 if c.bias_sigma is None else 9
        self.kf = KalmanFilter(dim_x=self.dim, dim_z=1, dim_u=3)
        if x0 is not None:
            x = np.asarray(x0, dtype=np.float64).reshape(-1)
            if x.shape != (self.dim,) or not np.all(np.isfinite(x)):
                raise KalmanError(
                    f"NedKalmanFilter: x0 must be {self.dim} finite numbers, got shape {x.shape}"
                )
            self.kf.x = x.reshape(-1, 1)
        p = [c.position_sigma**2] * 3 + [c.velocity_sigma**2] * 3
        if self.dim == 9:
            p += list(_sigma3(c.bias_initial_sigma, "bias_initial_sigma") ** 2)
        self.kf.P = np.diag(p)
        #: The thesis's input-noise covariance ``Q = E{w w^T}`` (6.31), 3 x 3 [m^2/s^4].
        self.Q: FloatArray = np.diag(_sigma3(c.accel_sigma, "accel_sigma") ** 2)
        self.F: FloatArray = np.eye(self.dim)
        self.B: FloatArray = np.zeros((self.dim, 3))
        #: Measurement matrix (the thesis's ``C``) and covariance of the last update.
        self.H: FloatArray = np.zeros((0, self.dim))
        self.R: FloatArray = np.zeros((0, 0))
        #: Normalised innovation squared of the last update attempt (NaN before any).
        self.last_nis = math.nan

    # ------------------------------------------------------------------------------ state
    @property
    def x(self) -> FloatArray:
        """State estimate ``(x_g, y_g, z_g, u_g, v_g, w_g[, b])``, shape ``(6,)`` or ``(9,)``."""
        return np.asarray(self.kf.x, dtype=np.float64).reshape(-1).copy()

    @x.setter
    def x(self, value: ArrayLike) -> None:
        v = np.asarray(value, dtype=np.float64).reshape(-1)
        if v.shape != (self.dim,):
            raise KalmanError(f"NedKalmanFilter: x must have {self.dim} elements, got {v.shape}")
        self.kf.x = v.reshape(-1, 1)

    @property
    def P(self) -> FloatArray:
        """State covariance (6.29), shape ``(dim, dim)``."""
        return np.asarray(self.kf.P, dtype=np.float64)

    @P.setter
    def P(self, value: ArrayLike) -> None:
        p = np.asarray(value, dtype=np.float64)
        if p.shape != (self.dim, self.dim):
            raise KalmanError(f"NedKalmanFilter: P must be {self.dim} x {self.dim}, got {p.shape}")
        self.kf.P = p.copy()

    @property
    def K(self) -> FloatArray:
        """Gain of the last update, the thesis's ``H(k)`` (6.26)."""
        return np.asarray(self.kf.K, dtype=np.float64)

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
        return self.x[6:9] if self.dim == 9 else np.zeros(3)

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
        if u.shape != (3,) or not np.all(np.isfinite(u)):
            raise KalmanError(
                f"NedKalmanFilter.predict: acceleration must be 3 finite numbers, got {acceleration_ned!r}"
            )
        i3 = np.eye(3)
        f = np.eye(self.dim)
        f[0:3, 3:6] = dt * i3  # A of (6.23)
        b = np.zeros((self.dim, 3))
        b[0:3] = 0.5 * dt * dt * i3  # B of (6.23)
        b[3:6] = dt * i3
        q = b @ self.Q @ b.T  # B Q B^T of (6.25)
        if self.dim == 9:
            f[0:3, 6:9] = -0.5 * dt * dt * i3  # the bias enters like the input, with a minus sign
            f[3:6, 6:9] = -dt * i3
            sb = _sigma3(self.config.bias_sigma or 0.0, "bias_sigma")
            q[6:9, 6:9] = np.diag(sb * sb * dt)  # bias random walk
        self.F, self.B = f, b
        self.kf.predict(u=u.reshape(3, 1), B=b, F=f, Q=q)  # (6.24), (6.25)

    # ------------------------------------------------------------------- measurement updates
    def _update(self, z: FloatArray, h: FloatArray, r: FloatArray) -> bool:
        gate = self.config.gate
        if gate is not None:
            innovation = z - (h @ self.kf.x).reshape(-1)
            s = h @ self.kf.P @ h.T + r
            self.last_nis = float(innovation @ np.linalg.solve(s, innovation))
            if self.last_nis > chi2.ppf(gate, df=z.shape[0]):
                return False
        self.H, self.R = h, r
        self.kf.update(z.reshape(-1, 1), R=r, H=h)  # (6.26)-(6.28)
        y = np.asarray(self.kf.y).reshape(-1)
        self.last_nis = float(y @ np.asarray(self.kf.SI) @ y)
        return True

    def _rows(self, offset: int, axes: Sequence[int]) -> FloatArray:
        ax = [int(a) for a in axes]
        if not ax or any(a not in (0, 1, 2) for a in ax) or len(set(ax)) != len(ax):
            raise KalmanError(f"NedKalmanFilter: axes must be distinct values of 0, 1, 2, got {axes!r}")
        h = np.zeros((len(ax), self.dim))
        for i, a in enumerate(ax):
            h[i, offset + a] = 1.0
        return h

    @staticmethod
    def _values(value: ArrayLike, m: int, what: str) -> FloatArray:
        z = np.asarray(value, dtype=np.float64).reshape(-1)
        if z.shape != (m,) or not np.all(np.isfinite(z)):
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
        if d.ndim != 2 or d.shape[1] != 3 or not np.all(np.isfinite(d)):
            raise KalmanError(
                f"NedKalmanFilter.update_projection: direction must have shape (3,) or (m, 3), got {d.shape}"
            )
        norms = np.linalg.norm(d, axis=1)
        if np.any(norms <= 0.0):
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


# ======================================== agents/navigate_sensors.py (MapStateEstimator._localize)
class ReferenceMapStateEstimator(MapStateEstimator):
    """:class:`~baselines.agents.navigate_sensors.MapStateEstimator` with the fusion of each scan's
    localizer pose as it was (numpy's ``eigh`` and ``solve``, scipy's ``chi2.ppf`` per scan)."""

    def _localize(self, ranges: FloatArray, roll: float, pitch: float, yaw: float) -> bool:
        """Localize one scan about the prediction and fuse it; whether a position was fused."""
        c, kf = self.config, self.filter
        st = self.status
        st.scans += 1
        p = kf.x[:2]
        self.localizer.reset([float(p[0]), float(p[1]), yaw])
        res = self.localizer.update(ranges, self.laser.angles, roll, pitch)
        self.last_result = res
        if res.heading_valid:
            d_psi = wrap_angle(float(res.pose[2]) - yaw)
            if abs(d_psi) <= c.heading_gate:
                self.yaw_offset = wrap_angle(self.yaw_offset + c.heading_gain * d_psi)
                st.heading_fixes += 1
        # Fuse the position only along the directions the features fix well: along a corridor
        # seen by its side walls alone the localizer's least-squares step is unconstrained.
        cov = res.covariance[:2, :2]
        if not (res.position_valid and np.all(np.isfinite(cov))):
            st.no_fix += 1
            return False
        var, vec = np.linalg.eigh(0.5 * (cov + cov.T))
        keep = var <= c.max_fix_sigma**2
        if not np.any(keep):
            st.no_fix += 1
            return False
        d = vec[:, keep].T  # (m, 2) observed directions
        r = np.diag(var[keep]) + c.fix_sigma**2 * np.eye(len(d))
        nu = d @ (res.pose[:2] - p)
        s = d @ kf.P[:2, :2] @ d.T + r
        if float(nu @ np.linalg.solve(s, nu)) > chi2.ppf(c.gate, len(d)):
            st.rejected += 1
            self.refused += 1
            if self.refused >= c.relock_after:
                pp = kf.P
                pp[:2, :2] += c.start_sigma**2 * np.eye(2)
                kf.P = pp
                self.refused = 0
                st.relocks += 1
            return False
        if len(d) < 2:
            st.partial += 1
        self.refused = 0
        kf.update_projection(np.column_stack([d, np.zeros(len(d))]), d @ res.pose[:2], r)
        st.fixes += 1
        st.inertial_s = 0.0
        return True
