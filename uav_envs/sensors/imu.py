"""Inertial measurement unit and attitude reference (AHRS), thesis chapter 3.1 and 3.6.

The thesis flies two IMUs (Table 3.2): the **IG-500N** (SBG Systems) on the quadrotor, a
calibrated AHRS whose attitude is "precise and drift-free ... even during aggressive
maneuvers, updated at 100 Hz", and the **ArduIMU** (DIY Drones) on the coaxial helicopter, a
hobby board whose "DCM-based algorithm is inherently flawed in non-zero acceleration flight
conditions" (section 3.6). Table 3.1 gives their ranges (5 g / 300 deg/s and 3 g / 300 deg/s),
update rates (100 Hz, 50 Hz) and the IG-500N's attitude accuracy (0.5 deg static, 1.0 deg
dynamic; none given for the ArduIMU).

Reading
    A ``float32`` array of shape ``(9,)``, expressed in the sensor frame (the body FRD frame
    for the default mount)::

        index  0    1    2    3  4  5  6     7      8
               f_x  f_y  f_z  p  q  r  roll  pitch  yaw
               [m/s^2]        [rad/s]  [rad]

    ``f`` is the specific force (acceleration minus gravity; ``(0, 0, -g)`` at rest level),
    ``(p, q, r)`` the angular rate, and roll, pitch, yaw the unit's own attitude estimate
    (eq. (4.1) convention), roll and yaw in ``[-pi, pi]``, pitch in ``[-pi/2, pi/2]``. The
    slices :data:`SPECIFIC_FORCE`, :data:`ANGULAR_RATE` and :data:`ATTITUDE` pick the parts.

Error model (every random term drawn from the generator given to ``reset`` and scaled by
``noise_scale``)
    * accelerometer and gyroscope, per axis: white noise of density ``N`` (standard deviation
      ``N * sqrt(rate_hz)`` per sample), a turn-on bias drawn at reset, a bias drift that is a
      random walk of ``K * sqrt(dt)`` per sample, and saturation at the full scale of Table 3.1;
    * the lever arm of an IMU mounted away from the CG (section 3.7): ``f_s = f + dw/dt x r +
      w x (w x r)``, the angular acceleration differenced between samples;
    * attitude, by one of two models:

      - :class:`AhrsAttitudeSpec` (IG-500N): the data-sheet accuracy envelope. Each angle's error
        is a first-order Gauss-Markov process whose 3-sigma value (and bound) runs from the
        static to the dynamic accuracy of Table 3.1 as the motion grows; the unit's own filter
        is proprietary and not modelled;
      - :class:`ComplementaryAttitudeSpec` (ArduIMU): a DCM-style complementary filter that
        integrates the measured angular rate and pulls roll and pitch towards the attitude the
        *measured specific force* implies as gravity, and yaw towards the magnetometer heading.
        A sustained horizontal acceleration ``a`` therefore tilts the estimate towards
        ``atan(a / g)`` at the filter's rate: after ``n`` samples of period ``dt``, by
        ``atan(a / g) * (1 - (1 - k w dt)^n)`` with tilt gain ``k`` and the firmware's
        accelerometer weight ``w = clip(1 - 2 | |f| / g - 1 |, 0, 1)``. In a coordinated turn
        (``f`` along body ``z``) it drifts towards level.

    * yaw error inside the floor plan's magnetic-disturbance zones (section 6.1.2: "artificial
      magnetic field at that location, which badly affects the yaw measurement"), added to the
      magnetometer heading of either model. It is a property of the map, not noise, so it is not
      scaled by ``noise_scale``.

With ``noise_scale = 0`` the rates and specific force are exact (up to saturation), and so is
the IG-500N attitude; the ArduIMU attitude is exact at rest and keeps its deterministic
acceleration error.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_envs.frames import GRAVITY, FloatArray, euler_to_rotation, rotation_to_euler
from uav_envs.sensors.base import Mount, Sensor, SensorContext, SensorError
from uav_envs.sensors.presets import lookup_preset

#: Standard gravity used by data sheets to state ranges and noise in g [m/s^2].
STANDARD_GRAVITY = 9.80665

#: Names of the reading's entries, in order.
IMU_FIELDS: tuple[str, ...] = ("f_x", "f_y", "f_z", "p", "q", "r", "roll", "pitch", "yaw")
#: Specific force ``(f_x, f_y, f_z)`` [m/s^2] in the reading.
SPECIFIC_FORCE = slice(0, 3)
#: Angular rate ``(p, q, r)`` [rad/s] in the reading.
ANGULAR_RATE = slice(3, 6)
#: Attitude ``(roll, pitch, yaw)`` [rad] in the reading.
ATTITUDE = slice(6, 9)

_E3 = np.array([0.0, 0.0, 1.0])


# ------------------------------------------------------------------------------------- specs
@dataclass(frozen=True)
class InertialNoiseSpec:
    """Errors of one three-axis inertial sensor (accelerometer or gyroscope), per axis.

    Attributes:
        full_scale: Saturation of each axis (Table 3.1) [m/s^2 or rad/s].
        noise_density: White-noise density [m/s^2/sqrt(Hz) or rad/s/sqrt(Hz)].
        bias: Standard deviation of the turn-on bias, drawn at reset [m/s^2 or rad/s].
        bias_walk: Random-walk coefficient of the bias drift [m/s^2/sqrt(s) or rad/s/sqrt(s)].
    """

    full_scale: float
    noise_density: float
    bias: float
    bias_walk: float

    def __post_init__(self) -> None:
        for name in ("full_scale", "noise_density", "bias", "bias_walk"):
            v = getattr(self, name)
            if name == "full_scale" and not (math.isfinite(v) and v > 0.0):
                raise SensorError(f"InertialNoiseSpec.full_scale must be a positive finite number, got {v}")
            if not math.isfinite(v) or v < 0.0:
                raise SensorError(f"InertialNoiseSpec.{name} must be finite and non-negative, got {v}")


@dataclass(frozen=True)
class AhrsAttitudeSpec:
    """Attitude of a calibrated AHRS as its data-sheet accuracy envelope (IG-500N).

    The error of each angle is a Gauss-Markov process with standard deviation
    ``sigma = (static + (dynamic - static) * d) / 3``, reported clipped to ``+-3 sigma``: the
    accuracies are read as bounds that hold 3-sigma values, and
    ``d = min(1, |a| / reference_acceleration + |w| / reference_rate)`` measures how dynamic
    the motion is from the non-gravitational acceleration ``a`` and the angular rate ``w``.

    Attributes:
        static_accuracy: Accuracy at rest (Table 3.1) [rad].
        dynamic_accuracy: Accuracy in manoeuvres (Table 3.1) [rad].
        correlation_time: Correlation time of the error [s].
        reference_acceleration: Acceleration counted as fully dynamic [m/s^2].
        reference_rate: Angular rate counted as fully dynamic [rad/s].
    """

    static_accuracy: float
    dynamic_accuracy: float
    correlation_time: float
    reference_acceleration: float
    reference_rate: float

    def __post_init__(self) -> None:
        for name in ("static_accuracy", "dynamic_accuracy"):
            v = getattr(self, name)
            if not math.isfinite(v) or v < 0.0:
                raise SensorError(f"AhrsAttitudeSpec.{name} must be finite and non-negative, got {v}")
        for name in ("correlation_time", "reference_acceleration", "reference_rate"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0.0:
                raise SensorError(f"AhrsAttitudeSpec.{name} must be positive and finite, got {v}")


@dataclass(frozen=True)
class ComplementaryAttitudeSpec:
    """A DCM-style complementary attitude filter (ArduIMU).

    Attributes:
        tilt_gain: Rate at which roll and pitch are pulled towards the accelerometer's
            gravity direction (the inverse of the filter's time constant) [1/s].
        heading_gain: Rate at which yaw is pulled towards the magnetometer heading [1/s].
        heading_noise: Standard deviation of the magnetometer heading [rad].
        accel_weighting: Whether the accelerometer correction is weighted by
            ``clip(1 - 2 | |f| / g - 1 |, 0, 1)`` as in the open-source DCM firmware.
    """

    tilt_gain: float
    heading_gain: float
    heading_noise: float
    accel_weighting: bool = True

    def __post_init__(self) -> None:
        for name in ("tilt_gain", "heading_gain", "heading_noise"):
            v = getattr(self, name)
            if not math.isfinite(v) or v < 0.0:
                raise SensorError(
                    f"ComplementaryAttitudeSpec.{name} must be finite and non-negative, got {v}"
                )


@dataclass(frozen=True)
class ImuSpec:
    """One IMU/AHRS model.

    Attributes:
        name: Preset name.
        rate_hz: Update rate (Table 3.1) [Hz].
        accelerometer: Accelerometer errors [m/s^2].
        gyroscope: Gyroscope errors [rad/s].
        attitude: The attitude model.
        source: Where the figures come from.
    """

    name: str
    rate_hz: float
    accelerometer: InertialNoiseSpec
    gyroscope: InertialNoiseSpec
    attitude: AhrsAttitudeSpec | ComplementaryAttitudeSpec
    source: str = ""


_DEG = math.pi / 180.0
_MG = 1e-3 * STANDARD_GRAVITY

#: The thesis's IMUs. Ranges, rates and the IG-500N accuracies are Table 3.1; the noise
#: densities, biases, drifts, correlation time and filter gains are assumptions (the thesis gives
#: none), chosen as typical of each sensor class: a calibrated industrial MEMS AHRS, and a hobby
#: board with an ADXL335 accelerometer and InvenSense rate gyros calibrated at power-up.
IMU_PRESETS: dict[str, ImuSpec] = {
    "IG-500N": ImuSpec(
        name="IG-500N",
        rate_hz=100.0,
        accelerometer=InertialNoiseSpec(
            full_scale=5.0 * STANDARD_GRAVITY,  # Table 3.1
            noise_density=0.25 * _MG,  # assumption: 0.25 mg/sqrt(Hz)
            bias=2.0 * _MG,  # assumption: 2 mg turn-on
            bias_walk=0.02 * _MG,  # assumption: 0.02 mg/sqrt(s), about 1.2 mg after 1 h
        ),
        gyroscope=InertialNoiseSpec(
            full_scale=300.0 * _DEG,  # Table 3.1
            noise_density=0.05 * _DEG,  # assumption: 0.05 deg/s/sqrt(Hz)
            bias=0.1 * _DEG,  # assumption: 0.1 deg/s turn-on
            bias_walk=0.002 * _DEG,  # assumption: 0.002 deg/s/sqrt(s)
        ),
        attitude=AhrsAttitudeSpec(
            static_accuracy=0.5 * _DEG,  # Table 3.1
            dynamic_accuracy=1.0 * _DEG,  # Table 3.1
            correlation_time=2.0,  # assumption
            reference_acceleration=0.2 * STANDARD_GRAVITY,  # assumption
            reference_rate=90.0 * _DEG,  # assumption
        ),
        source="Table 3.1 (range, rate, accuracy); noise figures assumed",
    ),
    "ArduIMU": ImuSpec(
        name="ArduIMU",
        rate_hz=50.0,
        accelerometer=InertialNoiseSpec(
            full_scale=3.0 * STANDARD_GRAVITY,  # Table 3.1
            noise_density=0.3 * _MG,  # assumption: ADXL335-class, 0.3 mg/sqrt(Hz)
            bias=10.0 * _MG,  # assumption: 10 mg after power-up calibration
            bias_walk=0.2 * _MG,  # assumption: 0.2 mg/sqrt(s)
        ),
        gyroscope=InertialNoiseSpec(
            full_scale=300.0 * _DEG,  # Table 3.1
            noise_density=0.1 * _DEG,  # assumption: 0.1 deg/s/sqrt(Hz)
            bias=0.5 * _DEG,  # assumption: 0.5 deg/s after power-up calibration
            bias_walk=0.02 * _DEG,  # assumption: 0.02 deg/s/sqrt(s)
        ),
        attitude=ComplementaryAttitudeSpec(
            tilt_gain=2.0,  # assumption: 0.5 s time constant
            heading_gain=1.0,  # assumption: 1 s time constant
            heading_noise=1.0 * _DEG,  # assumption
            accel_weighting=True,
        ),
        source="Table 3.1 (range, rate), section 3.6 (DCM attitude); noise figures assumed",
    ),
}


def imu_spec(name: str) -> ImuSpec:
    """The IMU preset of that name.

    Args:
        name: ``"IG-500N"`` or ``"ArduIMU"`` (case and punctuation are ignored).

    Raises:
        UnknownPresetError: For an unknown name; the message lists the known ones.
    """
    return lookup_preset("imu", IMU_PRESETS, name)


# ------------------------------------------------------------------------------ pure helpers
def specific_force(rotation: ArrayLike, acceleration_ned: ArrayLike, gravity: float = GRAVITY) -> FloatArray:
    """Specific force in the body frame, ``f = R^T (a - g e_3)``.

    What an ideal accelerometer at the CG measures: ``(0, 0, -g)`` at rest level, and
    ``(0, 0, -g / cos(phi))`` in a level coordinated turn at bank ``phi``.

    Args:
        rotation: Body-to-NED rotation of eq. (4.1), shape ``(3, 3)``.
        acceleration_ned: Inertial acceleration, NED [m/s^2], shape ``(3,)``.
        gravity: Gravitational acceleration [m/s^2].

    Returns:
        ``(f_x, f_y, f_z)`` in FRD [m/s^2], shape ``(3,)``.
    """
    r = np.asarray(rotation, dtype=np.float64)
    a = np.asarray(acceleration_ned, dtype=np.float64)
    return r.T @ (a - gravity * _E3)


def tilt_from_specific_force(f: ArrayLike) -> tuple[float, float]:
    """Roll and pitch that make a specific force pure gravity (an accelerometer-only tilt).

    Inverts ``f = -g (-sin(theta), sin(phi) cos(theta), cos(phi) cos(theta))``.

    Args:
        f: Specific force in the sensor frame [m/s^2], shape ``(3,)``.

    Returns:
        ``(roll, pitch)`` [rad].
    """
    fx, fy, fz = (float(v) for v in np.asarray(f, dtype=np.float64))
    return math.atan2(-fy, -fz), math.atan2(fx, math.hypot(fy, fz))


def accelerometer_weight(f: ArrayLike, gravity: float = GRAVITY) -> float:
    """The DCM firmware's accelerometer weight ``clip(1 - 2 | |f| / g - 1 |, 0, 1)``.

    Args:
        f: Measured specific force [m/s^2], shape ``(3,)``.
        gravity: The filter's 1 g [m/s^2].
    """
    m = float(np.linalg.norm(np.asarray(f, dtype=np.float64))) / gravity
    return min(1.0, max(0.0, 1.0 - 2.0 * abs(m - 1.0)))


def rotation_from_vector(v: ArrayLike) -> FloatArray:
    """Rotation matrix of a rotation vector (Rodrigues' formula).

    Args:
        v: Axis times angle [rad], shape ``(3,)``.

    Returns:
        Shape ``(3, 3)``.
    """
    w = np.asarray(v, dtype=np.float64)
    angle = float(np.linalg.norm(w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if angle < 1e-12:
        return np.eye(3) + k
    k /= angle
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def wrap_angle(a: float) -> float:
    """Wrap an angle to ``[-pi, pi)`` [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _orthonormalise(r: FloatArray) -> FloatArray:
    """Re-orthonormalise a nearly orthonormal 3 x 3 matrix (a DCM after a few updates).

    The first two columns share their non-orthogonality equally, the third is their cross
    product, and each column is scaled to unit length: the usual DCM renormalisation. It differs
    from the nearest rotation (the polar factor from an SVD) by less than the drift it removes,
    which after one filter update is tiny, at a quarter of the cost.
    """
    (a0, b0, _), (a1, b1, _), (a2, b2, _) = r.tolist()
    half_err = 0.5 * (a0 * b0 + a1 * b1 + a2 * b2)
    x0, x1, x2 = a0 - half_err * b0, a1 - half_err * b1, a2 - half_err * b2
    y0, y1, y2 = b0 - half_err * a0, b1 - half_err * a1, b2 - half_err * a2
    nx = 1.0 / math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    ny = 1.0 / math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    x0, x1, x2 = x0 * nx, x1 * nx, x2 * nx
    y0, y1, y2 = y0 * ny, y1 * ny, y2 * ny
    z0, z1, z2 = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
    return np.array([[x0, y0, z0], [x1, y1, z1], [x2, y2, z2]])


# ----------------------------------------------------------------------------- error models
class InertialErrorModel:
    """White noise, turn-on bias, random-walk bias drift and saturation on three axes.

    Args:
        spec: The sensor's figures.
        rate_hz: Sample rate, which sets the white noise per sample [Hz].
        noise_scale: Multiplier on every random term (0: none).
    """

    def __init__(self, spec: InertialNoiseSpec, rate_hz: float, noise_scale: float = 1.0) -> None:
        self.spec = spec
        self.rate_hz = float(rate_hz)
        self.noise_scale = float(noise_scale)
        self.bias: FloatArray = np.zeros(3)

    def reset(self, rng: np.random.Generator) -> None:
        """Draw the turn-on bias.

        Args:
            rng: The source of randomness.
        """
        self.bias = self.noise_scale * self.spec.bias * rng.standard_normal(size=3)

    def apply(self, truth: FloatArray, dt: float, rng: np.random.Generator) -> FloatArray:
        """Corrupt one sample.

        Args:
            truth: True value, shape ``(3,)``.
            dt: Time since the previous sample, for the bias drift [s].
            rng: The source of randomness.

        Returns:
            The measured value, saturated, shape ``(3,)``.
        """
        s = self.noise_scale
        walk = rng.standard_normal(size=3)
        white = rng.standard_normal(size=3)
        self.bias = self.bias + s * self.spec.bias_walk * math.sqrt(max(dt, 0.0)) * walk
        sigma = s * self.spec.noise_density * math.sqrt(self.rate_hz)
        fs = self.spec.full_scale
        return np.clip(truth + self.bias + sigma * white, -fs, fs)


class AhrsAttitudeModel:
    """The accuracy-envelope attitude of :class:`AhrsAttitudeSpec`.

    Args:
        spec: The accuracy figures.
        noise_scale: Multiplier on the error (0: exact attitude).
    """

    def __init__(self, spec: AhrsAttitudeSpec, noise_scale: float = 1.0) -> None:
        self.spec = spec
        self.noise_scale = float(noise_scale)
        self.error: FloatArray = np.zeros(3)

    def sigma(self, dynamics: float) -> float:
        """Standard deviation of each angle's error at dynamics level ``dynamics`` in [0, 1] [rad]."""
        s = self.spec
        d = min(1.0, max(0.0, dynamics))
        return (s.static_accuracy + (s.dynamic_accuracy - s.static_accuracy) * d) / 3.0

    def dynamics(self, acceleration: float, rate: float) -> float:
        """Dynamics level from the non-gravitational acceleration [m/s^2] and the rate [rad/s]."""
        s = self.spec
        return min(1.0, acceleration / s.reference_acceleration + rate / s.reference_rate)

    def reset(self, rng: np.random.Generator) -> None:
        """Draw the initial error at the static level.

        Args:
            rng: The source of randomness.
        """
        self.error = self.noise_scale * self.sigma(0.0) * rng.standard_normal(size=3)

    def update(
        self,
        true_euler: FloatArray,
        acceleration: float,
        rate: float,
        yaw_bias: float,
        dt: float,
        rng: np.random.Generator,
    ) -> FloatArray:
        """Advance the error and return the attitude estimate.

        Args:
            true_euler: True roll, pitch, yaw of the sensor frame [rad], shape ``(3,)``.
            acceleration: Non-gravitational acceleration magnitude [m/s^2].
            rate: Angular-rate magnitude [rad/s].
            yaw_bias: Magnetic yaw error at the sensor [rad].
            dt: Time since the previous sample [s].
            rng: The source of randomness.

        Returns:
            Estimated roll, pitch, yaw [rad], shape ``(3,)``.
        """
        phi = math.exp(-max(dt, 0.0) / self.spec.correlation_time)
        sigma = self.noise_scale * self.sigma(self.dynamics(acceleration, rate))
        w = rng.standard_normal(size=3)
        # Discrete first-order Gauss-Markov: stationary standard deviation ``sigma``.
        self.error = phi * self.error + sigma * math.sqrt(1.0 - phi * phi) * w
        # The data-sheet figure is a bound: the reported error never exceeds it.
        bound = 3.0 * sigma
        est = true_euler + np.clip(self.error, -bound, bound)
        est[2] += yaw_bias
        return est


class ComplementaryAttitudeModel:
    """The DCM-style complementary filter of :class:`ComplementaryAttitudeSpec`.

    The estimate is a body-to-NED rotation ``R``. Each sample:

    1. gyro propagation ``R <- R exp([w_m dt]x)`` with the measured rate;
    2. tilt correction: the measured down direction ``d_m = -f_m / |f_m|`` and the estimated
       one ``d_e = R^T e_3`` differ by an angle ``eps`` about ``d_m x d_e``; ``R`` is rotated by
       ``min(1, k w dt) * eps`` about that axis, so a step in the gravity direction is followed
       as ``1 - (1 - k w dt)^n``;
    3. heading correction: ``R <- R_z(min(1, k_h dt) * wrap(psi_m - psi)) R`` towards the
       magnetometer heading ``psi_m``.

    Args:
        spec: The filter gains.
        gravity: The filter's 1 g [m/s^2].
        noise_scale: Multiplier on the magnetometer heading noise.
    """

    def __init__(self, spec: ComplementaryAttitudeSpec, gravity: float = GRAVITY, noise_scale: float = 1.0):
        self.spec = spec
        self.gravity = float(gravity)
        self.noise_scale = float(noise_scale)
        self.rotation: FloatArray | None = None

    def reset(self, rng: np.random.Generator) -> None:
        """Forget the estimate; the next sample aligns from the accelerometer and magnetometer.

        Args:
            rng: Unused (the filter draws only the heading noise, in :meth:`update`).
        """
        del rng
        self.rotation = None

    def update(
        self,
        f_meas: FloatArray,
        rate_meas: FloatArray,
        true_yaw: float,
        yaw_bias: float,
        dt: float,
        rng: np.random.Generator,
    ) -> FloatArray:
        """Advance the filter by one sample.

        Args:
            f_meas: Measured specific force, sensor frame [m/s^2], shape ``(3,)``.
            rate_meas: Measured angular rate, sensor frame [rad/s], shape ``(3,)``.
            true_yaw: True yaw of the sensor frame [rad] (what an undisturbed magnetometer gives).
            yaw_bias: Magnetic yaw error at the sensor [rad].
            dt: Time since the previous sample [s].
            rng: The source of randomness (magnetometer heading noise).

        Returns:
            Estimated roll, pitch, yaw [rad], shape ``(3,)``.
        """
        s = self.spec
        heading = (
            true_yaw + yaw_bias + self.noise_scale * s.heading_noise * float(rng.standard_normal(size=1)[0])
        )
        if self.rotation is None:
            # Power-up alignment: tilt from the accelerometer, heading from the magnetometer.
            roll, pitch = tilt_from_specific_force(f_meas)
            self.rotation = euler_to_rotation(roll, pitch, heading)
            return rotation_to_euler(self.rotation)
        r = self.rotation @ rotation_from_vector(rate_meas * dt)
        norm = float(np.linalg.norm(f_meas))
        if norm > 1e-9 and s.tilt_gain > 0.0:
            weight = accelerometer_weight(f_meas, self.gravity) if s.accel_weighting else 1.0
            m0, m1, m2 = (-f_meas / norm).tolist()
            e0, e1, e2 = r[2].tolist()  # d_est = R^T e_3, the third row of R
            axis = np.array([m1 * e2 - m2 * e1, m2 * e0 - m0 * e2, m0 * e1 - m1 * e0])  # d_meas x d_est
            sin_eps = math.sqrt(float(axis @ axis))
            eps = math.atan2(sin_eps, m0 * e0 + m1 * e1 + m2 * e2)
            gain = min(1.0, s.tilt_gain * weight * dt)
            if sin_eps > 1e-12 and gain > 0.0:
                r = r @ rotation_from_vector(axis / sin_eps * (gain * eps))
        if s.heading_gain > 0.0:
            yaw = math.atan2(r[1, 0], r[0, 0])
            delta = min(1.0, s.heading_gain * dt) * wrap_angle(heading - yaw)
            c, sn = math.cos(delta), math.sin(delta)
            r = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]]) @ r
        self.rotation = _orthonormalise(r)
        return rotation_to_euler(self.rotation)


# ------------------------------------------------------------------------------------ sensor
MagneticYawError = Callable[[float, float], float]


def _world_yaw_error(world: Any) -> MagneticYawError | None:
    """The floor plan's ``magnetic_yaw_error`` reachable from a world, if any."""
    for owner in (world, getattr(world, "plan", None), getattr(world, "floor_plan", None)):
        fn = getattr(owner, "magnetic_yaw_error", None)
        if callable(fn):
            return fn
    return None


class Imu(Sensor):
    """An IMU/AHRS: specific force, angular rate and attitude estimate (chapter 3.1, 3.6).

    Example::

        >>> imu = Imu("ArduIMU")
        >>> imu.rate_hz, imu.observation_space.shape
        (50.0, (9,))

    Args:
        preset: Preset name (:data:`IMU_PRESETS`: ``"IG-500N"``, ``"ArduIMU"``) or an
            :class:`ImuSpec`.
        rate_hz: Sample rate [Hz]; default the preset's.
        mount: Pose on the body; default at the CG, aligned with the body axes.
        noise_scale: Multiplier on every random error; 0 turns them off.
        magnetic_yaw_error: ``(x, y) -> yaw error [rad]`` at an NED position [m]; default the
            world's floor plan's :meth:`~uav_envs.maps.model.FloorPlan.magnetic_yaw_error`
            (none if the world has no plan).
        gravity: Gravitational acceleration, for the specific force when the context gives none
            and for the attitude filters [m/s^2].

    Raises:
        UnknownPresetError: For an unknown preset name.
        SensorError: For an invalid rate, mount or noise scale.
    """

    def __init__(
        self,
        preset: str | ImuSpec = "IG-500N",
        *,
        rate_hz: float | None = None,
        mount: Mount | None = None,
        noise_scale: float = 1.0,
        magnetic_yaw_error: MagneticYawError | None = None,
        gravity: float = GRAVITY,
    ) -> None:
        spec = preset if isinstance(preset, ImuSpec) else imu_spec(preset)
        super().__init__(spec.rate_hz if rate_hz is None else rate_hz, mount, noise_scale)
        self.spec = spec
        self.gravity = float(gravity)
        self.magnetic_yaw_error = magnetic_yaw_error
        self.accelerometer = InertialErrorModel(spec.accelerometer, self.rate_hz, self.noise_scale)
        self.gyroscope = InertialErrorModel(spec.gyroscope, self.rate_hz, self.noise_scale)
        self.attitude: AhrsAttitudeModel | ComplementaryAttitudeModel
        if isinstance(spec.attitude, AhrsAttitudeSpec):
            self.attitude = AhrsAttitudeModel(spec.attitude, self.noise_scale)
        else:
            self.attitude = ComplementaryAttitudeModel(spec.attitude, self.gravity, self.noise_scale)
        a, w = spec.accelerometer.full_scale, spec.gyroscope.full_scale
        low = np.array([-a, -a, -a, -w, -w, -w, -math.pi, -math.pi / 2, -math.pi], dtype=np.float32)
        self._space = gymnasium.spaces.Box(low=low, high=-low, shape=(9,), dtype=np.float32)
        self._prev_rates: FloatArray | None = None
        self._prev_velocity: FloatArray | None = None

    @property
    def observation_space(self) -> gymnasium.spaces.Box:
        """``Box`` of shape ``(9,)``, ``float32``: the full scales, ``[-pi, pi]`` and ``[-pi/2, pi/2]``."""
        return self._space

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: new turn-on biases and attitude errors from ``rng``.

        Args:
            rng: The only source of randomness.
        """
        super().reset(rng)
        self.accelerometer.reset(rng)
        self.gyroscope.reset(rng)
        self.attitude.reset(rng)
        self._prev_rates = None
        self._prev_velocity = None

    def _dt(self, t: float) -> float:
        last = self.last_time
        if math.isnan(last) or t <= last:
            return self.period
        return t - last

    def true_values(self, ctx: SensorContext, dt: float | None = None) -> tuple[FloatArray, FloatArray]:
        """True specific force and angular rate at the sensor, in the sensor frame.

        Uses ``ctx.specific_force`` when given, else differences the NED velocity between
        samples (zero acceleration at the first one). Does not change the sensor's state.

        Args:
            ctx: The sensing context.
            dt: Time since the previous sample [s]; default from the sample times.

        Returns:
            ``(f, w)``: specific force [m/s^2] and rate [rad/s], each shape ``(3,)``.
        """
        dt = self._dt(ctx.t) if dt is None else dt
        st = ctx.state
        if ctx.specific_force is not None:
            f = np.asarray(ctx.specific_force, dtype=np.float64).copy()
        else:
            acc = np.zeros(3) if self._prev_velocity is None else (st.velocity - self._prev_velocity) / dt
            f = specific_force(st.rotation, acc, self.gravity)
        w = np.asarray(st.body_rates, dtype=np.float64)
        r = self.mount.position
        if np.any(r != 0.0):
            # Lever arm (section 3.7): f_s = f + dw/dt x r + w x (w x r).
            w_dot = np.zeros(3) if self._prev_rates is None else (w - self._prev_rates) / dt
            f = f + np.cross(w_dot, r) + np.cross(w, np.cross(w, r))
        rb = self.mount.rotation
        return rb.T @ f, rb.T @ w

    def sample(self, ctx: SensorContext) -> NDArray[np.float32]:
        """Take one reading (see the module docstring for the layout).

        Args:
            ctx: Time, world, true state and true specific force.

        Returns:
            Shape ``(9,)``, ``float32``.
        """
        rng = self.rng
        dt = self._dt(ctx.t)
        f_true, w_true = self.true_values(ctx, dt)
        st = ctx.state
        self._prev_rates = np.asarray(st.body_rates, dtype=np.float64).copy()
        self._prev_velocity = np.asarray(st.velocity, dtype=np.float64).copy()
        f_meas = self.accelerometer.apply(f_true, dt, rng)
        w_meas = self.gyroscope.apply(w_true, dt, rng)
        pos, r_ns = self.mount.world_pose(st)
        fn = self.magnetic_yaw_error if self.magnetic_yaw_error is not None else _world_yaw_error(ctx.world)
        yaw_bias = float(fn(float(pos[0]), float(pos[1]))) if fn is not None else 0.0
        true_euler = rotation_to_euler(r_ns)
        if isinstance(self.attitude, AhrsAttitudeModel):
            # Non-gravitational acceleration: f minus the specific force at rest, -g R^T e3.
            a_ng = float(np.linalg.norm(f_true + self.gravity * (r_ns.T @ _E3)))
            euler = self.attitude.update(true_euler, a_ng, float(np.linalg.norm(w_true)), yaw_bias, dt, rng)
        else:
            euler = self.attitude.update(f_meas, w_meas, float(true_euler[2]), yaw_bias, dt, rng)
        euler[0] = wrap_angle(float(euler[0]))
        euler[1] = min(math.pi / 2, max(-math.pi / 2, float(euler[1])))
        euler[2] = wrap_angle(float(euler[2]))
        return np.concatenate([f_meas, w_meas, euler]).astype(np.float32)
