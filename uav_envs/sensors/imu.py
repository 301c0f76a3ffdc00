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
    * attitude, by one of two models (:mod:`uav_envs.sensors.attitude`):

      - :class:`AhrsAttitudeSpec` (IG-500N): the data-sheet accuracy envelope. Each angle's error
        is a first-order Gauss-Markov process whose standard deviation runs from the static to
        the dynamic accuracy of Table 3.1 as the motion grows (the figures read as RMS values,
        :data:`IG500N_ACCURACY_READING`; ``attitude_accuracy="3sigma"`` reads them as 3-sigma
        bounds); the unit's own filter is proprietary and not modelled;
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

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_envs.frames import GRAVITY, FloatArray, rotation_to_euler
from uav_envs.sensors.attitude import (
    AhrsAttitudeModel,
    AhrsAttitudeSpec,
    AttitudeModel,
    AttitudeSpec,
    ComplementaryAttitudeModel,
    ComplementaryAttitudeSpec,
    accelerometer_weight,
    attitude_model,
    rotation_from_vector,
    tilt_from_specific_force,
    wrap_angle,
)
from uav_envs.sensors.base import Mount, Sensor, SensorContext, SensorError
from uav_envs.sensors.presets import lookup_preset

__all__ = [
    "ANGULAR_RATE",
    "ATTITUDE",
    "ATTITUDE_ACCURACY_SIGMAS",
    "IG500N_ACCURACY_READING",
    "IMU_FIELDS",
    "IMU_PRESETS",
    "SPECIFIC_FORCE",
    "STANDARD_GRAVITY",
    "AhrsAttitudeModel",
    "AhrsAttitudeSpec",
    "ComplementaryAttitudeModel",
    "ComplementaryAttitudeSpec",
    "Imu",
    "ImuSpec",
    "InertialErrorModel",
    "InertialNoiseSpec",
    "MagneticYawError",
    "accelerometer_weight",
    "imu_spec",
    "rotation_from_vector",
    "specific_force",
    "tilt_from_specific_force",
    "wrap_angle",
]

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
class ImuSpec:
    """One IMU/AHRS model.

    Attributes:
        name: Preset name.
        rate_hz: Update rate (Table 3.1) [Hz].
        accelerometer: Accelerometer errors [m/s^2].
        gyroscope: Gyroscope errors [rad/s].
        attitude: The attitude model.
        latency: Delay from a sample to its arrival at the flight computer [s].
        source: Where the figures come from.
    """

    name: str
    rate_hz: float
    accelerometer: InertialNoiseSpec
    gyroscope: InertialNoiseSpec
    attitude: AttitudeSpec
    latency: float = 0.0
    source: str = ""


#: How the IG-500N's attitude accuracy (Table 3.1: 0.5 deg static, 1.0 deg dynamic) is read.
#: The thesis gives the figures without a confidence level, and the SBG data sheet's text could
#: not be consulted for this model; SBG, like the other makers of MEMS AHRS units (Xsens,
#: VectorNav, Microstrain), states attitude accuracy as an RMS value, so the figures are read as
#: one standard deviation (``attitude_accuracy="rms"``, the default). The earlier reading, a
#: bound holding 3 sigma (a third of the error), is ``attitude_accuracy="3sigma"``.
IG500N_ACCURACY_READING = "rms"
#: The readings of an AHRS accuracy figure, as standard deviations.
ATTITUDE_ACCURACY_SIGMAS: dict[str, float] = {"rms": 1.0, "3sigma": 3.0}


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
            # Read as RMS (one sigma), see IG500N_ACCURACY_READING; "3sigma" gives 3.0.
            accuracy_sigmas=1.0,
        ),
        latency=0.004,  # assumption: one 45-byte output frame at the default 115200 baud
        source="Table 3.1 (range, rate, accuracy, read as RMS); noise figures and latency assumed",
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
        latency=0.008,  # assumption: one 30-byte output frame at 38400 baud
        source="Table 3.1 (range, rate), section 3.6 (DCM attitude); noise figures and latency assumed",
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
        attitude_accuracy: How an accuracy-envelope attitude model (IG-500N) reads its figures:
            ``"rms"`` (one sigma) or ``"3sigma"`` (bounds); ``None`` for the preset's own.
        latency: Delay from a sample to its observation [s]; default the preset's.

    Raises:
        UnknownPresetError: For an unknown preset name.
        SensorError: For an invalid rate, mount, noise scale, accuracy reading or latency.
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
        attitude_accuracy: str | None = None,
        latency: float | None = None,
    ) -> None:
        spec = preset if isinstance(preset, ImuSpec) else imu_spec(preset)
        if attitude_accuracy is not None:
            if attitude_accuracy not in ATTITUDE_ACCURACY_SIGMAS:
                raise SensorError(
                    f"Imu: attitude_accuracy must be one of {list(ATTITUDE_ACCURACY_SIGMAS)}, "
                    f"got {attitude_accuracy!r}"
                )
            if isinstance(spec.attitude, AhrsAttitudeSpec):
                sigmas = ATTITUDE_ACCURACY_SIGMAS[attitude_accuracy]
                spec = dataclasses.replace(
                    spec, attitude=dataclasses.replace(spec.attitude, accuracy_sigmas=sigmas)
                )
        super().__init__(
            spec.rate_hz if rate_hz is None else rate_hz,
            mount,
            noise_scale,
            spec.latency if latency is None else latency,
        )
        self.spec = spec
        self.gravity = float(gravity)
        self.magnetic_yaw_error = magnetic_yaw_error
        self.accelerometer = InertialErrorModel(spec.accelerometer, self.rate_hz, self.noise_scale)
        self.gyroscope = InertialErrorModel(spec.gyroscope, self.rate_hz, self.noise_scale)
        self.attitude: AttitudeModel = attitude_model(spec.attitude, self.gravity, self.noise_scale)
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


# ------------------------------------------------------------------ several IMUs at once
def _batch_key(imu: Imu, ctx: SensorContext) -> tuple[Any, ...] | None:
    """What IMUs must share to be sampled together by :func:`sample_imus`; ``None``: sample alone.

    Equal keys are the same object (interned), so that the IMUs can be grouped by identity. The
    key is kept on the IMU with the attributes it was built from and built again when one of
    them is another object or value.
    """
    if type(imu) is not Imu or ctx.specific_force is not None:
        return None
    a = imu.attitude
    attrs = (
        imu.spec,
        imu.noise_scale,
        imu.rate_hz,
        imu.gravity,
        imu.mount,
        imu.accelerometer.noise_scale,
        imu.gyroscope.noise_scale,
        a,
        getattr(a, "spec", None),
        getattr(a, "noise_scale", None),
    )
    cached = imu.__dict__.get("_batch_key_cache")
    if cached is not None and cached[0] == attrs:
        return cached[1]
    key = _static_batch_key(imu)
    key = None if key is None else _INTERNED_KEYS.setdefault(key, key)
    imu.__dict__["_batch_key_cache"] = (attrs, key)
    return key


#: The batch keys seen, each kept once (``_batch_key`` returns these objects).
_INTERNED_KEYS: dict[tuple[Any, ...], tuple[Any, ...]] = {}


def _static_batch_key(imu: Imu) -> tuple[Any, ...] | None:
    """The key of :func:`_batch_key` from the IMU's figures (``None``: sample alone)."""
    if type(imu.attitude) not in (AhrsAttitudeModel, ComplementaryAttitudeModel):
        return None
    if np.any(imu.mount.position != 0.0):
        return None
    a = imu.attitude
    return (
        imu.spec,
        imu.noise_scale,
        imu.rate_hz,
        imu.gravity,
        imu.mount.rotation.tobytes(),
        imu.accelerometer.noise_scale,
        imu.gyroscope.noise_scale,
        type(a),
        a.spec,
        a.noise_scale,
    )


def sample_imus(imus: list[Imu], contexts: list[SensorContext]) -> list[NDArray[np.float32]]:
    """:meth:`Imu.sample` of several IMUs (one per vehicle), with the array work done once.

    IMU ``k`` is sampled in context ``k``; each result equals, to the bit, what
    ``imus[k].sample(contexts[k])`` returns, and each IMU's state (biases, attitude error,
    previous velocity and rates) and generator advance as they would. IMUs that share their
    figures, with an AHRS attitude model, a mount at the CG and no given specific force, are
    computed together: the stacked ``numpy.matmul`` calls reproduce the single ones per matrix,
    the element-wise operations are those of the single path in the same order, and what has no
    element-wise equivalent in ``numpy`` (the Euler angles, the error's decay, the angle wrap)
    is compiled with the C library's functions (:mod:`uav_envs.sensors._ahrs_kernels`). IMUs
    with the complementary filter share all but the filter itself, which each IMU updates from
    its measured rows as its own ``sample`` does. The others, and an IMU alone in its group, are
    sampled one by one.

    Args:
        imus: The IMUs, each reset.
        contexts: Their contexts, as many.

    Returns:
        The readings, shape ``(9,)``, ``float32`` each, in the order of ``imus``.
    """
    if len(imus) != len(contexts):
        raise ValueError(f"sample_imus: {len(imus)} IMUs for {len(contexts)} contexts")
    out: list[NDArray[np.float32] | None] = [None] * len(imus)
    groups: dict[int, list[int]] = {}  # by the interned key's identity
    for k, (imu, ctx) in enumerate(zip(imus, contexts, strict=True)):
        key = _batch_key(imu, ctx)
        if key is None:
            out[k] = imu.sample(ctx)
        else:
            groups.setdefault(id(key), []).append(k)
    for members in groups.values():
        if len(members) == 1:  # the single path costs less for one (about 50 against 90 us)
            out[members[0]] = imus[members[0]].sample(contexts[members[0]])
            continue
        values = _sample_group([imus[k] for k in members], [contexts[k] for k in members])
        for k, value in zip(members, values, strict=True):
            out[k] = value
    return [v for v in out if v is not None]


def _sample_group(imus: list[Imu], contexts: list[SensorContext]) -> NDArray[np.float32]:
    """The readings ``(B, 9)`` of IMUs of one :func:`_batch_key` (see :func:`sample_imus`)."""
    from uav_envs.sensors import _ahrs_kernels

    first = imus[0]
    b = len(imus)
    g = first.gravity
    # Imu._dt of each (the IMUs are of the class Imu itself, the batch key asks for it), and
    # the rows to stack: the states' arrays and the previous velocities (zeros at the first
    # sample, whose acceleration is zero).
    period = 1.0 / first._rate_hz
    dts = []
    velocity_rows, rate_rows, rotation_rows, position_rows, prev_rows = [], [], [], [], []
    fresh = []
    for k, (imu, ctx) in enumerate(zip(imus, contexts, strict=True)):
        t, last = ctx.t, imu._last_time
        dts.append(period if math.isnan(last) or t <= last else t - last)
        st = ctx.state
        velocity_rows.append(st.velocity)
        rate_rows.append(st.body_rates)
        rotation_rows.append(st.rotation)
        position_rows.append(st.position)
        previous = imu._prev_velocity
        if previous is None:
            fresh.append(k)
            prev_rows.append(_ZERO3)
        else:
            prev_rows.append(previous)
    velocity = np.array(velocity_rows, dtype=np.float64)
    rates = np.array(rate_rows, dtype=np.float64)
    rotation = np.array(rotation_rows, dtype=np.float64)
    dt_array = np.array(dts, dtype=np.float64)
    # True values (Imu.true_values): acceleration by differencing, zero at the first sample.
    acc = (velocity - np.array(prev_rows, dtype=np.float64)) / dt_array[:, None]
    if fresh:
        acc[fresh] = 0.0
    f = (rotation.transpose(0, 2, 1) @ (acc - g * _E3)[:, :, None])[:, :, 0]
    rb_t = _broadcast(first.mount.rotation, (b, 3, 3), transpose=True)
    f_true = (rb_t @ f[:, :, None])[:, :, 0]
    w_true = (rb_t @ rates[:, :, None])[:, :, 0]
    # Per IMU: the state to difference next (rows of this call's fresh arrays, which nothing
    # else holds), the random draws (the single path's order: the accelerometer's walk and
    # white noise, the gyroscope's, the attitude error's), drawn into the IMU's row; the
    # inertial sensors' and the attitude's current errors.
    # (The complementary filter draws its heading noise itself, after these.)
    ahrs = type(first.attitude) is AhrsAttitudeModel
    draws = np.empty((b, 15 if ahrs else 12))
    acc_bias, gyro_bias, att_error = [], [], []
    for k, imu in enumerate(imus):
        imu._prev_rates = rates[k]
        imu._prev_velocity = velocity[k]
        rng = imu._rng if imu._rng is not None else imu.rng  # the property raises before reset()
        rng.standard_normal(draws.shape[1], out=draws[k])
        acc_bias.append(imu.accelerometer.bias)
        gyro_bias.append(imu.gyroscope.bias)
        if ahrs:
            att_error.append(imu.attitude.error)  # type: ignore[union-attr]  # AHRS (the batch key)
    f_meas = _apply_errors([imu.accelerometer for imu in imus], acc_bias, f_true, dt_array, draws[:, 0:6])
    w_meas = _apply_errors([imu.gyroscope for imu in imus], gyro_bias, w_true, dt_array, draws[:, 6:12])
    # Mount.world_pose, then the attitude (AhrsAttitudeModel.update).
    position = np.array(position_rows, dtype=np.float64)
    pos = position + (rotation @ _broadcast(first.mount.position, (b, 3))[:, :, None])[:, :, 0]
    r_ns = rotation @ _broadcast(first.mount.rotation, (b, 3, 3))
    down = (r_ns.transpose(0, 2, 1) @ _broadcast(_E3, (b, 3))[:, :, None])[:, :, 0]
    non_grav = f_true + g * down
    a_ng = np.sqrt((non_grav[:, None, :] @ non_grav[:, :, None])[:, 0, 0])
    w_norm = np.sqrt((w_true[:, None, :] @ w_true[:, :, None])[:, 0, 0])
    # The yaw bias per IMU (a function of the plan or of the IMU); the true Euler angles
    # (rotation_to_euler's math calls) and the error's decay compiled with the C library's
    # functions, then the error's spread (AhrsAttitudeModel.dynamics and .sigma), the error,
    # its clip and the angle wrap in one compiled pass in the single path's order
    # (_ahrs_kernels.ahrs_errors).
    pos_x, pos_y = pos[:, 0].tolist(), pos[:, 1].tolist()
    yaw_bias: list[float] = []
    for k, (imu, ctx) in enumerate(zip(imus, contexts, strict=True)):
        fn = imu.magnetic_yaw_error if imu.magnetic_yaw_error is not None else _world_yaw_error(ctx.world)
        yaw_bias.append(float(fn(pos_x[k], pos_y[k])) if fn is not None else 0.0)
    if not ahrs:
        return _complementary_rows(imus, f_meas, w_meas, r_ns, dt_array, yaw_bias)
    model = first.attitude
    assert isinstance(model, AhrsAttitudeModel)  # the batch key asks for it
    true_euler, phi = _ahrs_kernels.euler_and_decay(r_ns, dt_array, model.spec.correlation_time)
    error, euler = _ahrs_kernels.ahrs_errors(
        a_ng,
        w_norm,
        phi,
        np.array(att_error, dtype=np.float64),
        draws[:, 12:15],
        true_euler,
        np.array(yaw_bias, dtype=np.float64),
        _ahrs_constants(model),
    )
    for k, imu in enumerate(imus):
        imu.attitude.error = error[k]  # type: ignore[union-attr]  # a row of this call's fresh array
    return np.concatenate([f_meas, w_meas, euler], axis=1).astype(np.float32)


def _complementary_rows(
    imus: list[Imu],
    f_meas: FloatArray,
    w_meas: FloatArray,
    r_ns: FloatArray,
    dts: FloatArray,
    yaw_bias: list[float],
) -> NDArray[np.float32]:
    """The readings ``(B, 9)`` of a group of IMUs with the complementary filter, from their
    measured rows: each filter updated by :meth:`ComplementaryAttitudeModel.update` (its own
    heading draw, branches and products), then the reading's wrap, as :meth:`Imu.sample` does.
    The true yaw is that of ``rotation_to_euler`` of each sensor-to-NED rotation (compiled with
    the C library's ``atan2`` / ``asin``, :func:`uav_envs.sensors._ahrs_kernels.euler_rows`)."""
    from uav_envs.sensors import _ahrs_kernels

    true_yaw = _ahrs_kernels.euler_rows(r_ns)[:, 2].tolist()
    dt_list = dts.tolist()
    half_pi = math.pi / 2
    rows = np.empty((len(imus), 9), dtype=np.float32)
    for k, imu in enumerate(imus):
        rng = imu._rng if imu._rng is not None else imu.rng
        model = imu.attitude
        assert isinstance(model, ComplementaryAttitudeModel)  # the batch key asks for it
        euler = model.update(f_meas[k], w_meas[k], true_yaw[k], yaw_bias[k], dt_list[k], rng)
        euler[0] = wrap_angle(float(euler[0]))
        euler[1] = min(half_pi, max(-half_pi, float(euler[1])))
        euler[2] = wrap_angle(float(euler[2]))
        rows[k] = np.concatenate([f_meas[k], w_meas[k], euler]).astype(np.float32)
    return rows


def _ahrs_constants(model: AhrsAttitudeModel) -> FloatArray:
    """The figures of :func:`uav_envs.sensors._ahrs_kernels.ahrs_errors` of ``model``: the
    spread's references, its noise scale, static accuracy and dynamic-minus-static accuracy,
    and the accuracies' sigmas (kept for the spec and noise scale)."""
    spec = model.spec
    key = (spec, model.noise_scale)
    kept = _AHRS_CONSTANTS.get(id(spec))
    if kept is None or kept[0] != key:
        if len(_AHRS_CONSTANTS) >= 64:
            _AHRS_CONSTANTS.clear()
        row = (
            spec.reference_acceleration,
            spec.reference_rate,
            model.noise_scale,
            spec.static_accuracy,
            spec.dynamic_accuracy - spec.static_accuracy,
            spec.accuracy_sigmas,
        )
        kept = _AHRS_CONSTANTS[id(spec)] = (key, np.array(row, dtype=np.float64))
    return kept[1]


#: The arrays of :func:`_ahrs_constants`, by the spec's identity, with the spec and noise scale.
_AHRS_CONSTANTS: dict[int, tuple[tuple[Any, float], FloatArray]] = {}

#: The previous velocity of an IMU's first sample (its acceleration is set to zero after).
_ZERO3 = np.zeros(3)


def _broadcast(array: FloatArray, shape: tuple[int, ...], transpose: bool = False) -> FloatArray:
    """``np.broadcast_to(array.T if transpose else array, shape)``, kept for the array object,
    shape and transposition (the same view: the same strides and data; building one costs
    about as much as a small product)."""
    key = (id(array), shape, transpose)
    kept = _BROADCASTS.get(key)
    if kept is None or kept[0] is not array:
        if len(_BROADCASTS) >= 64:
            _BROADCASTS.clear()
        kept = _BROADCASTS[key] = (array, np.broadcast_to(array.T if transpose else array, shape))
    return kept[1]


#: The views of :func:`_broadcast`, with the array each was made from (so that a new array
#: at a reused address is not taken for it).
_BROADCASTS: dict[tuple[int, tuple[int, ...], bool], tuple[FloatArray, FloatArray]] = {}


def _apply_errors(
    models: list[InertialErrorModel],
    biases: list[FloatArray],
    truth: FloatArray,
    dts: FloatArray,
    draws: FloatArray,
) -> FloatArray:
    """:meth:`InertialErrorModel.apply` of models with the same figures, rows of ``(B, 3)``:
    ``biases`` their current biases, ``draws`` ``(B, 6)`` their walk and white-noise draws;
    compiled, element-wise in the single path's order
    (:func:`uav_envs.sensors._ahrs_kernels.inertial_errors`)."""
    from uav_envs.sensors import _ahrs_kernels

    m = models[0]
    s = m.noise_scale
    bias, measured = _ahrs_kernels.inertial_errors(
        truth,
        np.array(biases, dtype=np.float64),
        dts,
        draws[:, 0:3],
        draws[:, 3:6],
        s * m.spec.bias_walk,
        s * m.spec.noise_density * math.sqrt(m.rate_hz),
        m.spec.full_scale,
    )
    for k, model in enumerate(models):
        model.bias = bias[k]  # a row of this call's fresh array
    return measured
