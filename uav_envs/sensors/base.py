"""The common sensor base: rate, mounting pose, noise scale and sample-and-hold timing.

Every sensor (laser, IMU/AHRS, camera, barometer) is a :class:`Sensor`. The environment calls
:meth:`Sensor.update` once per control step with a :class:`SensorContext`; a sensor that is due
(its next sample time on the grid ``t0 + k / rate_hz`` has arrived) takes a new sample, one
that is not due holds its last one (sample and hold, see docs/environments.md). All randomness
comes from the
``numpy.random.Generator`` passed to :meth:`Sensor.reset`.

A minimal subclass::

    class Altimeter(Sensor):
        def __init__(self, rate_hz=20.0, noise_scale=1.0):
            super().__init__(rate_hz, Mount.identity(), noise_scale)
            self._space = gymnasium.spaces.Box(0.0, 10.0, (1,), np.float32)

        @property
        def observation_space(self):
            return self._space

        def sample(self, ctx):
            h = ctx.state.height + self.noise_scale * 0.01 * self.rng.standard_normal()
            return np.array([h], dtype=np.float32)
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import gymnasium
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_envs.frames import FloatArray, euler_to_rotation
from uav_envs.state import VehicleState

if TYPE_CHECKING:
    from uav_envs.world.world import World

#: Relative tolerance on the sample grid, so that ``t = k * dt`` summed in floating point
#: still counts as due at ``k / rate_hz``.
_TIME_EPS = 1e-9


class SensorError(ValueError):
    """A sensor is configured with an invalid value; the message names it."""


def check_rate(rate_hz: float, owner: str = "sensor") -> float:
    """Validate a sample rate.

    Args:
        rate_hz: Sample rate [Hz].
        owner: Name used in the message.

    Returns:
        The rate as a float.

    Raises:
        SensorError: If it is not a positive finite number.
    """
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, int | float | np.floating | np.integer):
        raise SensorError(f"{owner}: rate_hz must be a number, got {rate_hz!r}")
    r = float(rate_hz)
    if not math.isfinite(r) or r <= 0.0:
        raise SensorError(f"{owner}: rate_hz must be positive and finite, got {r}")
    return r


def check_noise_scale(noise_scale: float, owner: str = "sensor") -> float:
    """Validate a noise scale (0 turns noise off, 1 is the hardware's nominal noise).

    Raises:
        SensorError: If it is negative, non-finite or not a number.
    """
    return _nonnegative(noise_scale, owner, "noise_scale", "a number", "")


def _nonnegative(value: float, owner: str, name: str, kind: str, unit: str) -> float:
    """``value`` as a float if it is a finite, non-negative real number, else a ``SensorError``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise SensorError(f"{owner}: {name} must be {kind}, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < 0.0:
        raise SensorError(f"{owner}: {name} must be finite and >= 0{unit}, got {v}")
    return v


@dataclass(frozen=True)
class Mount:
    """Where a sensor sits on the body: position and orientation in the FRD body frame.

    A vector ``v_s`` in the sensor frame is ``v_b = rotation @ v_s`` in the body frame, and a
    point ``p_s`` is ``p_b = position + rotation @ p_s`` (the scanner -> body step of eq. (9.12)).

    Attributes:
        position: Sensor origin in the body frame, FRD [m], shape ``(3,)``.
        rotation: Sensor-to-body rotation matrix, shape ``(3, 3)``, orthonormal, det +1.
    """

    position: FloatArray = field(default_factory=lambda: np.zeros(3))
    rotation: FloatArray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        p = np.array(self.position, dtype=np.float64).reshape(-1)
        r = np.array(self.rotation, dtype=np.float64)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise SensorError(f"Mount.position must be 3 finite numbers, got {self.position!r}")
        if r.shape != (3, 3) or not np.all(np.isfinite(r)):
            raise SensorError(f"Mount.rotation must be a finite 3x3 matrix, got shape {r.shape}")
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0.0:
            raise SensorError("Mount.rotation must be a proper rotation (orthonormal, det +1)")
        p.flags.writeable = False
        r.flags.writeable = False
        object.__setattr__(self, "position", p)
        object.__setattr__(self, "rotation", r)

    @staticmethod
    def identity() -> Mount:
        """A sensor at the CG with its axes along the body axes."""
        return Mount()

    @staticmethod
    def from_euler(
        position: ArrayLike = (0.0, 0.0, 0.0), roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0
    ) -> Mount:
        """A mount from a position and the roll, pitch, yaw of the sensor relative to the body.

        The angles compose as in eq. (4.1) (z-y-x), sensor-to-body.

        Args:
            position: Sensor origin, FRD [m], shape ``(3,)``.
            roll: Mount roll about the body x axis [rad].
            pitch: Mount pitch [rad].
            yaw: Mount yaw [rad].
        """
        return Mount(np.asarray(position, dtype=np.float64), euler_to_rotation(roll, pitch, yaw))

    def rotated(self, rotation: ArrayLike) -> Mount:
        """The same mount with an extra body-frame rotation applied about its origin.

        Used for a servo: ``Mount(p, R_servo @ R)``.

        Args:
            rotation: Body-frame rotation, shape ``(3, 3)``.
        """
        return Mount(self.position, np.asarray(rotation, dtype=np.float64) @ self.rotation)

    def to_body(self, points: ArrayLike) -> FloatArray:
        """Sensor-frame points to body-frame points, shape ``(..., 3)`` -> ``(..., 3)`` [m]."""
        return np.asarray(points, dtype=np.float64) @ self.rotation.T + self.position

    def world_pose(self, state: VehicleState) -> tuple[FloatArray, FloatArray]:
        """The sensor's NED origin [m] ``(3,)`` and sensor-to-NED rotation ``(3, 3)`` for a state.

        ``R_ns = R_nb R_bs`` and ``p_n = p_cg + R_nb p_b`` (eqs. (4.1), (9.13)).
        """
        r_nb = state.rotation
        return state.position + r_nb @ self.position, r_nb @ self.rotation


def check_latency(latency: float, owner: str = "sensor") -> float:
    """Validate a latency (delay from a sample's end to its observation) [s].

    Raises:
        SensorError: If it is negative, non-finite or not a number.
    """
    return _nonnegative(latency, owner, "latency", "a number of seconds", " s")


@dataclass(frozen=True)
class PoseTrack:
    """Body poses at the physics sub-steps of a recent interval, for sensors that sample over time.

    Attributes:
        t: Sub-step times [s], shape ``(m,)``, increasing.
        position: NED positions of the CG [m], shape ``(m, 3)``.
        rotation: Body-to-NED rotations, shape ``(m, 3, 3)``.
    """

    t: FloatArray
    position: FloatArray
    rotation: FloatArray

    def brackets(self, times: ArrayLike) -> tuple[NDArray[np.intp], FloatArray]:
        """Where each time falls between two sub-steps, for linear interpolation.

        Args:
            times: Times [s], shape ``(n,)``.

        Returns:
            ``(i, a)``: the earlier sub-step's index, shape ``(n,)``, and the fraction
            ``(t - t_i) / (t_(i+1) - t_i)`` in ``[0, 1]`` (times outside the track are held at
            its ends).
        """
        t = np.asarray(times, dtype=np.float64)
        m = len(self.t)
        if m < 2:
            return np.zeros(t.shape, dtype=np.intp), np.zeros(t.shape)
        i = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, m - 2)
        t0 = self.t[i]
        a = np.clip((t - t0) / (self.t[i + 1] - t0), 0.0, 1.0)
        return i, a


@dataclass(frozen=True)
class SensorContext:
    """What a sensor may look at when it samples.

    Attributes:
        t: Simulated time [s] of the sample (for a sweeping laser, the time of its first beam).
        world: The world (its PyBullet client for cameras, its ray caster for lasers).
        state: Ground-truth vehicle state, NED/FRD.
        specific_force: Specific force at the CG (acceleration minus gravity), FRD [m/s^2],
            shape ``(3,)``; what an ideal accelerometer measures. ``None`` if not computed.
        track: The body's poses at the physics sub-steps since ``t`` (for a laser that casts
            each beam from the pose at its own time in the sweep); ``None`` if not recorded.
    """

    t: float
    world: World | Any
    state: VehicleState
    specific_force: FloatArray | None = None
    track: PoseTrack | None = None


@dataclass(frozen=True)
class SensorReading:
    """One held sample.

    Attributes:
        value: The measurement, fixed shape and dtype (those of the sensor's observation space).
        t: Time it was taken [s]; NaN before the first sample.
    """

    value: NDArray[Any]
    t: float


class Sensor(ABC):
    """Base class of all sensors: rate, mount, noise scale and sample-and-hold timing.

    Subclasses implement :attr:`observation_space` and :meth:`sample`; :meth:`sample` must draw
    any noise only from :attr:`rng` and scale it by :attr:`noise_scale`.

    Args:
        rate_hz: Sample rate [Hz], positive and finite.
        mount: Pose on the body (default: at the CG, aligned with the body axes).
        noise_scale: Multiplier on the hardware's nominal noise; 0 turns noise off.
        latency: Delay from the end of a sample to its observation [s] (the
            :class:`~uav_envs.envs.suite.SensorSuite` holds the sample back this long).

    Raises:
        SensorError: For a non-positive or non-finite rate, a negative noise scale or latency.
    """

    #: Time from a sample's stamp (:attr:`last_time`) to its end [s]: 0 for an instantaneous
    #: sample; a sweeping laser's sweep (:class:`~uav_envs.sensors.laser.Laser`).
    acquisition_time: float = 0.0

    def __init__(
        self, rate_hz: float, mount: Mount | None = None, noise_scale: float = 1.0, latency: float = 0.0
    ) -> None:
        name = type(self).__name__
        self.latency: float = check_latency(latency, name)
        self._t0: float = math.nan
        self._count: int = 0
        self.rate_hz = check_rate(rate_hz, name)
        self.mount: Mount = mount if mount is not None else Mount.identity()
        if not isinstance(self.mount, Mount):
            raise SensorError(f"{name}: mount must be a Mount, got {type(mount).__name__}")
        self.noise_scale: float = check_noise_scale(noise_scale, name)
        self._rng: np.random.Generator | None = None
        self._last: NDArray[Any] | None = None
        self._last_time: float = math.nan

    # ---------------------------------------------------------------------------- interface
    @property
    @abstractmethod
    def observation_space(self) -> gymnasium.spaces.Box:
        """Space of :meth:`sample`'s output (fixed shape and dtype)."""

    @abstractmethod
    def sample(self, ctx: SensorContext) -> NDArray[Any]:
        """Take one measurement now (noise from :attr:`rng`), in the observation space's dtype."""

    # ------------------------------------------------------------------------------- timing
    @property
    def rate_hz(self) -> float:
        """Sample rate [Hz]."""
        return self._rate_hz

    @rate_hz.setter
    def rate_hz(self, value: float) -> None:
        self._rate_hz = float(value)
        self._refresh_due()

    @property
    def period(self) -> float:
        """Sample period ``1 / rate_hz`` [s]."""
        return 1.0 / self.rate_hz

    @property
    def rng(self) -> np.random.Generator:
        """The generator given to :meth:`reset`.

        Raises:
            RuntimeError: Before the first :meth:`reset`.
        """
        if self._rng is None:
            raise RuntimeError(f"{type(self).__name__}: call reset(rng) before sampling")
        return self._rng

    def reset(self, rng: np.random.Generator) -> None:
        """Start a new episode: take the generator and forget the held sample.

        Args:
            rng: The only source of randomness this sensor uses.
        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"{type(self).__name__}.reset needs a numpy.random.Generator, got {type(rng)}")
        self._rng = rng
        self._last = None
        self._last_time = math.nan
        self._t0 = math.nan
        self._count = 0
        self._refresh_due()

    def next_time(self) -> float:
        """Time of the next due sample [s] (``-inf`` before the first one)."""
        if math.isnan(self._t0):
            return -math.inf
        return self._t0 + self._count * self.period

    def due(self, t: float) -> bool:
        """Whether a new sample is due at time ``t`` [s].

        Samples fall on the grid ``t0 + k / rate_hz`` anchored at the first sample, so the
        average rate is right even when control steps do not divide the period.
        """
        return t >= self._due_from

    def _refresh_due(self) -> None:
        """Keep the threshold of :meth:`due`, ``next_time() - eps * max(1, |next_time()|)``,
        which changes only when the grid does (:meth:`reset`, :meth:`schedule`, the rate)."""
        nt = self.next_time()
        self._due_from = nt - _TIME_EPS * max(1.0, abs(nt))

    def update(self, ctx: SensorContext) -> bool:
        """Sample if due, otherwise hold.

        Args:
            ctx: Time, world and vehicle state.

        Returns:
            True if a new sample was taken.
        """
        if not self.due(ctx.t):
            return False
        self.record(ctx.t, self.sample(ctx))
        return True

    def record(self, t: float, value: NDArray[Any]) -> None:
        """Hold ``value`` as the sample taken at ``t`` [s] (what :meth:`update` does after
        :meth:`sample`; for a caller that took the sample itself): :meth:`schedule` then
        :meth:`hold`."""
        self.schedule(t)
        self.hold(t, value)

    def schedule(self, t: float) -> None:
        """Count a sample at ``t`` [s] on the sampling grid, so that :meth:`due` looks past it.

        With :meth:`hold` of the value afterwards, a caller can take a sensor's samples later
        than their times (several sensors' at once), as long as each is held before the next
        one of the same sensor is taken.
        """
        if math.isnan(self._t0):
            self._t0 = float(t)
        # Skip grid points already passed (a step longer than the period gives one sample).
        self._count = math.floor((t - self._t0) * self.rate_hz + _TIME_EPS) + 1
        self._refresh_due()

    def hold(self, t: float, value: NDArray[Any]) -> None:
        """Hold ``value`` as the last sample, taken at ``t`` [s] (after :meth:`schedule`)."""
        self._last = value
        self._last_time = float(t)

    # ------------------------------------------------------------------------------ readings
    def default_value(self) -> NDArray[Any]:
        """The value held before the first sample: zeros of the observation space."""
        space = self.observation_space
        return np.zeros(space.shape, dtype=space.dtype)

    @property
    def last(self) -> NDArray[Any]:
        """The held sample (a copy); :meth:`default_value` before the first one."""
        return (self._last if self._last is not None else self.default_value()).copy()

    @property
    def last_time(self) -> float:
        """Time of the held sample [s]; NaN before the first one."""
        return self._last_time

    @property
    def reading(self) -> SensorReading:
        """The held sample and its time."""
        return SensorReading(self.last, self._last_time)
