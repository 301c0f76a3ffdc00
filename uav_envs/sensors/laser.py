"""The 2-D scanning laser range finder (thesis sections 3.2, 3.6, 3.7, 6.2.1, 9.2.2, 9.3).

Beams and frames. A scan is ``n_beams`` ranges at beam angles ``a`` from ``-fov / 2`` to
``+fov / 2`` inclusive, equally spaced, in the scanner frame: ``a = 0`` is the scanner's ``x``
axis (forward), positive angles turn towards its ``y`` axis (right), and a return at range ``r``
lies at ``x = r cos a``, ``y = r sin a`` (eqs. (9.10)-(9.11)). The scanner frame is carried by a
:class:`LaserMount` on the body, so the scan plane tilts with roll and pitch (section 6.2.1):
the beams are rotated scanner -> body -> NED (eqs. (9.13), (9.15)) and cast against the world.

Presets (Table 3.2 and section 3.6; 1 mm range resolution and about 1 % accuracy for both):

- ``URG-04LX``: 0.02-4 m, 683 beams 360/1024° (0.3516°, the "about 0.36°" of section 3.6)
  apart, so 682 steps span 239.77° (the "240°"), 10 Hz. Steps of exactly 0.36° over 240° would
  give 667 beams; the scanner's encoder divides the turn into 1024 steps, hence 683.
- ``UTM-30LX``: 0.1-30 m, 270°, 1081 beams (steps of 0.25°, section 9.2.1), 40 Hz.

Measurement model. For a true range ``r`` in ``[min_range, max_range]`` the reading is
``r + noise_scale * sigma(r) * N(0, 1)``, quantised to 1 mm and kept inside
``[min_range, max_range]``; ``sigma(r)`` is the data sheet's accuracy read as one standard
deviation (:data:`LASER_PRESETS`: URG-04LX 10 mm up to 1 m and 1 % of the range beyond, UTM-30LX
30 mm up to 10 m and 50 mm beyond), or with ``range_noise="thesis"`` the thesis's 1 % of the
range (section 3.6). Beams that hit nothing within ``max_range``, whose true range is
below ``min_range``, or that drop out (probability ``dropout``, independent of
``noise_scale``) read :data:`NO_RETURN` ``= 0.0``, as the Hokuyo sensors report errors by
values below their minimum range. The reading is float32 of shape ``(n_beams,)`` in
``Box(0, max_range)``, held with its sample time (:attr:`Sensor.reading`), the time of the
scan's first beam (as the Hokuyo's own time stamp).

Sweep. The mirror turns once per scan period, so the beams of a scan leave one after another
(:meth:`LaserSpec.beam_times`: 66.6 ms for the URG-04LX's 240 deg, 18.75 ms for the UTM-30LX's
270 deg). With ``sweep=True`` (the default) and a pose track in the context, each beam is cast
from the pose at its own time, interpolated between the physics sub-steps, so a moving vehicle
bends the scan (motion distortion); ``sweep=False`` casts the whole scan from one pose.

Beam order. Beam ``k`` has angle ``-fov / 2 + k * angle_increment`` in the scanner frame defined
above (``x`` forward, ``y`` right, ``z`` down for the level top mount), so beam 0 is the
leftmost beam of the top mount. The Hokuyo's own output runs from its rightmost to its leftmost
beam about its ``z``-up axis (section 9.2.1); that is the same physical order reversed, so a raw
log maps to this convention by ``ranges[::-1]``.

Mounts (section 3.7): the quadrotor carries its scanner top-centre
(:meth:`LaserMount.top_centre`), the coaxial upside-down at the bottom centre
(:meth:`LaserMount.bottom_centre_inverted`: rolled 180°, so beam angles mirror left-right);
:func:`airframe_laser` builds either with its Table 3.2 scanner (the airframe's equipment).
The height scanner of section 9.2.2 is the same laser mounted with its scan plane in the body
``x``-``z`` plane, the beam at angle 0 (the middle one, index ``n_beams // 2``) looking down
(:meth:`LaserMount.vertical`); on a servo that yaws it about the body ``z`` axis
(:class:`Servo`) it becomes the rotating 3-D scanner of section 9.3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_envs.frames import FloatArray
from uav_envs.sensors.base import Mount, PoseTrack, Sensor, SensorContext, SensorError, check_rate
from uav_envs.sensors.presets import lookup_preset
from uav_envs.state import VehicleState

#: The reading of a beam without a valid return [m].
NO_RETURN = 0.0


@dataclass(frozen=True)
class LaserSpec:
    """Hardware figures of a scanning laser.

    Attributes:
        name: Model name.
        min_range: Shortest valid range [m].
        max_range: Longest valid range [m].
        fov: Angular field of view, centred on the scanner's ``x`` axis [rad].
        n_beams: Beams per scan, first at ``-fov / 2`` and last at ``+fov / 2``.
        rate_hz: Scans per second [Hz].
        range_resolution: Quantisation step of the ranges [m].
        range_accuracy: The thesis's figure: standard deviation of the range noise as a
            fraction of the range (section 3.6, "about 1 %"), used by ``range_noise="thesis"``.
        range_bands: The data sheet's accuracy, ``((upper, absolute, relative), ...)``: for a
            true range up to ``upper`` [m] (the first band that holds it) the standard
            deviation is ``absolute + relative * r`` [m]; empty for none (then the thesis's).
        steps_per_turn: Angular steps of the mirror in one turn (the SCIP "slit division";
            the beam spacing is ``2 pi / steps_per_turn``); 0 if unknown.
        latency: Delay from the end of a scan to its arrival at the flight computer [s].
        source: Where the figures come from.
    """

    name: str
    min_range: float
    max_range: float
    fov: float
    n_beams: int
    rate_hz: float
    range_resolution: float = 0.001
    range_accuracy: float = 0.01
    range_bands: tuple[tuple[float, float, float], ...] = ()
    steps_per_turn: int = 0
    latency: float = 0.0
    source: str = ""

    def __post_init__(self) -> None:
        if not (0.0 <= self.min_range < self.max_range) or not math.isfinite(self.max_range):
            raise SensorError(
                f"LaserSpec {self.name}: need 0 <= min_range < max_range < inf, "
                f"got {self.min_range}, {self.max_range}"
            )
        if not (0.0 < self.fov <= 2.0 * math.pi):
            raise SensorError(f"LaserSpec {self.name}: fov must be in (0, 2 pi] rad, got {self.fov}")
        if int(self.n_beams) != self.n_beams or self.n_beams < 2:
            raise SensorError(f"LaserSpec {self.name}: n_beams must be an integer >= 2, got {self.n_beams}")
        check_rate(self.rate_hz, f"LaserSpec {self.name}")
        if not (self.range_resolution > 0.0 and self.range_accuracy >= 0.0):
            raise SensorError(f"LaserSpec {self.name}: range_resolution must be > 0 and range_accuracy >= 0")
        uppers = [b[0] for b in self.range_bands]
        if any(
            len(b) != 3 or min(b) < 0.0 or not all(math.isfinite(v) for v in b) for b in self.range_bands
        ) or (uppers != sorted(uppers)):
            raise SensorError(
                f"LaserSpec {self.name}: range_bands must be (upper [m], absolute [m], relative) triples, "
                f"finite, >= 0 and in increasing upper range, got {self.range_bands!r}"
            )
        if int(self.steps_per_turn) != self.steps_per_turn or self.steps_per_turn < 0:
            raise SensorError(f"LaserSpec {self.name}: steps_per_turn must be an integer >= 0")
        if self.steps_per_turn and self.steps_per_turn < (self.n_beams - 1) * 2.0 * math.pi / self.fov - 1e-6:
            raise SensorError(f"LaserSpec {self.name}: steps_per_turn is too few for n_beams over fov")
        if not (math.isfinite(self.latency) and self.latency >= 0.0):
            raise SensorError(f"LaserSpec {self.name}: latency must be finite and >= 0, got {self.latency}")

    @property
    def angle_increment(self) -> float:
        """Angle between neighbouring beams [rad]."""
        return self.fov / (self.n_beams - 1)

    def angles(self) -> FloatArray:
        """Beam angles in the scanner frame [rad], shape ``(n_beams,)``, increasing."""
        return np.linspace(-0.5 * self.fov, 0.5 * self.fov, self.n_beams)

    @property
    def step_time(self) -> float:
        """Time between neighbouring beams in the sweep [s]: one mirror turn per scan period
        ``1 / rate_hz`` divided into :attr:`steps_per_turn` steps (or ``fov`` spread over the
        same fraction of the turn when the step count is unknown)."""
        steps = self.steps_per_turn or (self.n_beams - 1) * 2.0 * math.pi / self.fov
        return 1.0 / (self.rate_hz * steps)

    @property
    def sweep_time(self) -> float:
        """Time from the first to the last beam of a scan [s] (``(n_beams - 1) * step_time``)."""
        return (self.n_beams - 1) * self.step_time

    def beam_times(self) -> FloatArray:
        """Time of each beam after the first of the sweep [s], shape ``(n_beams,)``.

        The Hokuyo mirror turns anticlockwise seen from above the scanner (SCIP 2.0
        specification, section 5), from its rightmost step to its leftmost: in the scanner frame
        here (``y`` right) from beam ``n_beams - 1`` at ``+fov / 2`` down to beam 0, which is
        read last, :attr:`sweep_time` after the first.
        """
        return (self.n_beams - 1 - np.arange(self.n_beams, dtype=np.float64)) * self.step_time

    def noise_sigma(self, ranges: ArrayLike, model: str = "datasheet") -> FloatArray:
        """Standard deviation of the range noise at true ranges [m] (before ``noise_scale``).

        Args:
            ranges: True ranges [m], any shape.
            model: ``"datasheet"`` (:attr:`range_bands`; the thesis's figure where a spec has
                none or beyond the last band) or ``"thesis"`` (``range_accuracy * r``).

        Returns:
            Standard deviations [m], the shape of ``ranges``.

        Raises:
            SensorError: For an unknown model.
        """
        if model not in RANGE_NOISE_MODELS:
            raise SensorError(f"range noise model must be one of {RANGE_NOISE_MODELS}, got {model!r}")
        r = np.asarray(ranges, dtype=np.float64)
        sigma = self.range_accuracy * r
        if model == "thesis" or not self.range_bands:
            return sigma
        for upper, absolute, relative in reversed(self.range_bands):
            sigma = np.where(r <= upper, absolute + relative * r, sigma)
        return np.asarray(sigma, dtype=np.float64)


#: Range noise models of :meth:`LaserSpec.noise_sigma` (the ``range_noise`` of :class:`Laser`).
RANGE_NOISE_MODELS: tuple[str, str] = ("datasheet", "thesis")

#: The thesis's scanners (section 3.6, Table 3.2).
#:
#: Range accuracy, from the Hokuyo data sheets: URG-04LX "+-10 mm" from 20 to 1000 mm and "1 % of
#: the measurement" from 1 to 4 m; UTM-30LX "+-30 mm" from 0.1 to 10 m and "+-50 mm" from 10 to
#: 30 m. The sheets do not say which confidence the "+-" holds; it is read here as one standard
#: deviation (the conservative reading: the noisier of the plausible ones, and the one under which
#: the thesis's "about 1 % of the range" of section 3.6 matches the URG-04LX beyond 1 m). The
#: thesis's 1 % of range stays as ``range_accuracy`` (``range_noise="thesis"``).
#:
#: Sweep: SCIP 2.0 (Hokuyo's communication protocol specification, Table 2 of section 5): the
#: URG-04LX divides a turn into 1024 steps at 600 rpm (100 ms a turn), the UTM-30LX into 1440 at
#: 2400 rpm (25 ms); the field of view is the part of the turn the beams cover, so a URG-04LX
#: scan's 682 steps take 66.6 ms and a UTM-30LX's 1080 take 18.75 ms.
#:
#: Latency (an assumption; the data sheets give none): the time to send one scan over the USB
#: link after its last beam, about 2 kB (URG-04LX) and 3.4 kB (UTM-30LX) of SCIP 2.0 three-
#: character data at the full-speed USB's about 1 MB/s: 2 ms and 3.5 ms.
LASER_PRESETS: dict[str, LaserSpec] = {
    # 683 beams, 2 pi / 1024 apart (about 0.36 deg): 682 steps span 239.77 deg (about 240 deg).
    "URG-04LX": LaserSpec(
        "URG-04LX",
        0.02,
        4.0,
        682 * 2.0 * math.pi / 1024,
        683,
        10.0,
        range_bands=((1.0, 0.010, 0.0), (4.0, 0.0, 0.01)),
        steps_per_turn=1024,
        latency=0.002,
        source="URG-04LX data sheet (accuracy); SCIP 2.0 (1024 steps, 600 rpm); latency assumed",
    ),
    "UTM-30LX": LaserSpec(
        "UTM-30LX",
        0.1,
        30.0,
        math.radians(270.0),
        1081,
        40.0,
        range_bands=((10.0, 0.030, 0.0), (30.0, 0.050, 0.0)),
        steps_per_turn=1440,
        latency=0.0035,
        source="UTM-30LX data sheet (accuracy); SCIP 2.0 (1440 steps, 2400 rpm); latency assumed",
    ),
}


def laser_spec(name: str | LaserSpec) -> LaserSpec:
    """Look up a preset by name (a :class:`LaserSpec` is returned as is).

    Names match exactly, else ignoring case and punctuation (``"utm30lx"``).

    Raises:
        SensorError: For an unknown name; the message lists the presets
            (:class:`~uav_envs.sensors.presets.UnknownPresetError`).
    """
    if isinstance(name, LaserSpec):
        return name
    return lookup_preset("laser", LASER_PRESETS, name)


def _axis_rotation(axis: FloatArray, angle: float) -> FloatArray:
    """Rotation by ``angle`` [rad] about the unit ``axis`` (Rodrigues), shape ``(3, 3)``."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


@dataclass(frozen=True)
class LaserMount(Mount):
    """A :class:`~uav_envs.sensors.base.Mount` with the laser placements of the thesis.

    Offsets are distances [m] from the CG along the body ``z`` axis (FRD: ``-offset`` is above).
    """

    @classmethod
    def top_centre(cls, offset: float = 0.1) -> LaserMount:
        """Scanner on top of the body, level, the angle-0 beam forward (the quadrotor, section 3.7).

        Args:
            offset: Height of the scan plane above the CG [m].
        """
        return cls(np.array([0.0, 0.0, -offset]), np.eye(3))

    @classmethod
    def bottom_centre_inverted(cls, offset: float = 0.1) -> LaserMount:
        """Scanner upside-down under the body (the coaxial, section 3.7).

        Rolled 180° about the body ``x`` axis: the scanner's ``y`` is the body's left, so a beam
        at angle ``a`` points towards body angle ``-a``.

        Args:
            offset: Depth of the scan plane below the CG [m].
        """
        return cls(np.array([0.0, 0.0, offset]), np.diag([1.0, -1.0, -1.0]))

    @classmethod
    def vertical(cls, position: ArrayLike = (0.0, 0.0, 0.1)) -> LaserMount:
        """The height scanner of section 9.2.2: scan plane in the body ``x``-``z`` plane.

        The scanner's ``x`` axis (the beam at angle 0, index ``n_beams // 2``) looks down along
        body ``z``, its ``y`` axis points forward along body ``x`` and its ``z`` axis to the right.
        A level floor line then has direction ``a = pi / 2 - theta`` in the scanner frame at pitch
        ``theta``, as eq. (9.8) assumes; a beam at angle ``a`` reaches a flat floor ``h`` below at
        ``h / cos(a)``.

        Args:
            position: Scanner origin in the body frame, FRD [m], shape ``(3,)`` (default 0.1 m
                below the CG).
        """
        rotation = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
        return cls(np.asarray(position, dtype=np.float64), rotation)


@dataclass(frozen=True)
class Servo:
    """A servo that turns the laser about a body axis through the scanner origin (section 9.3).

    The servo angle at time ``t`` is ``angle0 + rate t``: wrapped to ``(-pi, pi]`` when
    ``limits`` is ``None`` (continuous rotation), else swept back and forth between the limits
    at speed ``|rate|``. The mount at angle ``s`` is ``Mount(p, R_axis(s) R_mount)``.

    Attributes:
        rate: Angular speed [rad/s] (0 holds the servo at ``angle0``).
        axis: Rotation axis in the body frame (normalised), default body ``z`` ("yawing" mode).
        angle0: Angle at ``t = 0`` [rad].
        limits: ``(low, high)`` sweep limits [rad], or ``None``.
    """

    rate: float
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    angle0: float = 0.0
    limits: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not math.isfinite(self.rate):
            raise SensorError(f"Servo.rate must be finite, got {self.rate}")
        a = np.asarray(self.axis, dtype=np.float64)
        if a.shape != (3,) or not np.linalg.norm(a) > 0.0:
            raise SensorError(f"Servo.axis must be a non-zero 3-vector, got {self.axis!r}")
        object.__setattr__(self, "axis", tuple(float(v) for v in a / np.linalg.norm(a)))
        if self.limits is not None and not self.limits[0] < self.limits[1]:
            raise SensorError(f"Servo.limits must be (low, high) with low < high, got {self.limits}")

    def angle(self, t: float) -> float:
        """Servo angle at time ``t`` [s] [rad]."""
        if self.limits is None:
            s = self.angle0 + self.rate * t
            return math.pi - (math.pi - s) % (2.0 * math.pi)
        lo, hi = self.limits
        span = hi - lo
        # Triangle wave through angle0 at t = 0.
        u = (self.angle0 - lo + abs(self.rate) * t) % (2.0 * span)
        return lo + (u if u <= span else 2.0 * span - u)

    def rotation(self, t: float) -> FloatArray:
        """Body-frame rotation of the servo at time ``t``, shape ``(3, 3)``."""
        return _axis_rotation(np.asarray(self.axis), self.angle(t))


class Laser(Sensor):
    """A scanning laser range finder mounted on the body.

    Args:
        spec: A preset name (``"URG-04LX"``, ``"UTM-30LX"``) or a :class:`LaserSpec`.
        mount: Pose on the body (default :meth:`LaserMount.top_centre`).
        noise_scale: Multiplier on the 1 %-of-range noise; 0 turns the range noise off.
        dropout: Probability that a beam returns nothing, in ``[0, 1)``, drawn independently
            per beam and per scan (whatever ``noise_scale``).
        rate_hz: Scan rate [Hz] (default: the preset's).
        servo: Optional servo turning the mount (section 9.3).
        backend: Ray caster of the world to use: ``"embree"`` (fast) or ``"pybullet"``.
        range_noise: ``"datasheet"`` (the preset's :attr:`LaserSpec.range_bands`) or
            ``"thesis"`` (1 % of the range, section 3.6).
        sweep: Cast each beam from the pose at its own time in the sweep
            (:meth:`LaserSpec.beam_times`) when the context carries a
            :class:`~uav_envs.sensors.base.PoseTrack`; ``False``: the whole scan at one instant.
        latency: Delay from the scan's last beam to its observation [s]; default the preset's.

    Raises:
        SensorError: For an unknown preset, a bad rate, noise scale, dropout, noise model or latency.
    """

    def __init__(
        self,
        spec: str | LaserSpec = "UTM-30LX",
        mount: Mount | None = None,
        noise_scale: float = 1.0,
        dropout: float = 0.0,
        rate_hz: float | None = None,
        servo: Servo | None = None,
        backend: str = "embree",
        range_noise: str = "datasheet",
        sweep: bool = True,
        latency: float | None = None,
    ) -> None:
        self.spec: LaserSpec = laser_spec(spec)
        super().__init__(
            self.spec.rate_hz if rate_hz is None else rate_hz,
            LaserMount.top_centre() if mount is None else mount,
            noise_scale,
            self.spec.latency if latency is None else latency,
        )
        if range_noise not in RANGE_NOISE_MODELS:
            raise SensorError(f"Laser: range_noise must be one of {RANGE_NOISE_MODELS}, got {range_noise!r}")
        self.range_noise: str = range_noise
        if not isinstance(sweep, bool | np.bool_):
            raise SensorError(f"Laser: sweep must be True or False, got {sweep!r}")
        self.sweep: bool = bool(sweep)
        #: Time of each beam after the first of the sweep [s], shape ``(n_beams,)``.
        self.beam_times: FloatArray = self.spec.beam_times()
        self.acquisition_time = self.spec.sweep_time if self.sweep else 0.0
        if isinstance(dropout, bool) or not (
            isinstance(dropout, int | float | np.floating) and 0.0 <= dropout < 1.0
        ):
            raise SensorError(f"Laser: dropout must be a probability in [0, 1), got {dropout!r}")
        self.dropout: float = float(dropout)
        self.servo: Servo | None = servo
        self.backend: str = backend
        #: Beam angles in the scanner frame [rad], shape ``(n_beams,)``.
        self.angles: FloatArray = self.spec.angles()
        # Unit beam directions in the scanner frame, eqs. (9.10)-(9.11), one per column,
        # shape (3, n): R @ D is then a single small matrix product.
        self._dirs_sensor = np.vstack([np.cos(self.angles), np.sin(self.angles), np.zeros_like(self.angles)])
        self._space = gymnasium.spaces.Box(
            low=0.0, high=self.spec.max_range, shape=(self.spec.n_beams,), dtype=np.float32
        )
        self._last_servo_angle = math.nan
        self._beam_index = np.arange(self.spec.n_beams)
        self._cos_sin = np.column_stack([np.cos(self.angles), np.sin(self.angles)])
        self._weights_key: tuple[int, float, float] | None = None
        self._weights_cache: tuple[FloatArray, FloatArray] = (np.zeros((0, 0)), np.zeros((0, 0)))

    # ------------------------------------------------------------------------------ presets
    @classmethod
    def height_scanner(
        cls, spec: str | LaserSpec = "UTM-30LX", position: ArrayLike = (0.0, 0.0, 0.1), **kwargs: Any
    ) -> Laser:
        """The vertical laser of section 9.2.2 (:meth:`LaserMount.vertical`)."""
        return cls(spec, LaserMount.vertical(position), **kwargs)

    @classmethod
    def rotating_scanner(
        cls,
        spec: str | LaserSpec = "UTM-30LX",
        servo_rate: float = math.pi / 2,
        position: ArrayLike = (0.0, 0.0, 0.1),
        **kwargs: Any,
    ) -> Laser:
        """The servo-yawed vertical laser of section 9.3 (continuous rotation at ``servo_rate`` [rad/s])."""
        return cls(spec, LaserMount.vertical(position), servo=Servo(servo_rate), **kwargs)

    def reset(self, rng: np.random.Generator) -> None:
        """Start a new episode (see :meth:`Sensor.reset`) and forget the held servo angle."""
        super().reset(rng)
        self._last_servo_angle = math.nan

    # ----------------------------------------------------------------------------- geometry
    @property
    def n_beams(self) -> int:
        """Beams per scan."""
        return self.spec.n_beams

    @property
    def max_range(self) -> float:
        """Longest valid range [m]."""
        return self.spec.max_range

    @property
    def min_range(self) -> float:
        """Shortest valid range [m]."""
        return self.spec.min_range

    @property
    def observation_space(self) -> gymnasium.spaces.Box:
        """``Box(0, max_range, (n_beams,), float32)``; 0 means no return."""
        return self._space

    def servo_angle(self, t: float) -> float:
        """Servo angle at time ``t`` [rad] (0 without a servo)."""
        return 0.0 if self.servo is None else self.servo.angle(t)

    @property
    def last_servo_angle(self) -> float:
        """Servo angle at the held scan [rad]; NaN before the first scan."""
        return self._last_servo_angle

    def _mount_rotation(self, t: float) -> FloatArray:
        if self.servo is None:
            return self.mount.rotation
        return self.servo.rotation(t) @ self.mount.rotation

    def mount_at(self, t: float) -> Mount:
        """The mount at time ``t``, the servo's rotation included (scanner -> body, eq. (9.13))."""
        return Mount(self.mount.position, self._mount_rotation(t))

    def rays(self, state: VehicleState, t: float = 0.0) -> tuple[FloatArray, FloatArray]:
        """The beams in NED for a vehicle state.

        Args:
            state: Vehicle state.
            t: Time [s] (sets the servo angle).

        Returns:
            ``origin`` NED [m] ``(3,)`` and unit ``directions`` NED ``(n_beams, 3)`` (a transposed
            view of a ``(3, n_beams)`` array; ``np.ascontiguousarray`` it if a copy is needed).
        """
        r_nb = state.rotation
        r_ns = r_nb @ self._mount_rotation(t)  # scanner -> NED, eqs. (9.13), (9.15)
        origin = state.position + r_nb @ self.mount.position
        return origin, (r_ns @ self._dirs_sensor).T

    def true_ranges(self, world: Any, state: VehicleState, t: float = 0.0) -> FloatArray:
        """Noise-free ranges [m], shape ``(n_beams,)``, ``inf`` beyond ``max_range``."""
        origin, dirs = self.rays(state, t)
        return world.caster(self.backend).cast(origin, dirs, self.spec.max_range)

    def points(self, ranges: ArrayLike) -> FloatArray:
        """Scanner-frame points of a scan by eqs. (9.10)-(9.11); no-return beams are dropped.

        Args:
            ranges: A reading, shape ``(n_beams,)`` [m].

        Returns:
            ``(x, y)`` [m], shape ``(k, 2)``.
        """
        r = np.asarray(ranges, dtype=np.float64)
        ok = r > NO_RETURN
        return np.column_stack([r[ok] * np.cos(self.angles[ok]), r[ok] * np.sin(self.angles[ok])])

    # ------------------------------------------------------------------------------ sampling
    def measure(self, true_ranges: FloatArray) -> NDArray[np.float32]:
        """Apply the measurement model (noise, dropouts, quantisation, no-return) to true ranges.

        Draws exactly ``n_beams`` normals from :attr:`rng` when ``noise_scale > 0`` and then
        ``n_beams`` uniforms when ``dropout > 0``, whatever the scene, so that a seed fixes the
        noise of every scan.

        Args:
            true_ranges: Shape ``(n_beams,)`` [m], ``inf`` for no hit.

        Returns:
            float32 ranges [m], shape ``(n_beams,)``, :data:`NO_RETURN` where invalid.

        Raises:
            ValueError: If ``true_ranges`` does not have shape ``(n_beams,)``.
        """
        spec = self.spec
        r = np.asarray(true_ranges, dtype=np.float64)
        if r.shape != (spec.n_beams,):
            raise ValueError(f"true_ranges must have shape ({spec.n_beams},), got {r.shape}")
        valid = (r >= spec.min_range) & (r <= spec.max_range)
        r = np.where(valid, r, 0.0)
        if self.noise_scale > 0.0:
            if self.range_noise == "thesis":
                sigma = (self.noise_scale * spec.range_accuracy) * r
            else:
                sigma = self.noise_scale * spec.noise_sigma(r, self.range_noise)
            r = r + sigma * self.rng.standard_normal(len(r))
        if self.dropout > 0.0:
            valid &= self.rng.random(len(r)) >= self.dropout
        q = spec.range_resolution
        r = np.clip(np.round(r / q) * q, spec.min_range, spec.max_range)
        return np.where(valid, r, NO_RETURN).astype(np.float32)

    def swept_rays(self, track: PoseTrack, t: float) -> tuple[FloatArray, FloatArray]:
        """The beams of a scan whose first beam is at ``t``, each from the pose at its own time.

        Beam ``k`` leaves at ``t + beam_times[k]``; its origin and direction are interpolated
        linearly between the two physics sub-steps of ``track`` around that time (the
        directions renormalised), the servo's angle included.

        Args:
            track: Body poses covering ``[t, t + sweep_time]``.
            t: Time of the first beam [s].

        Returns:
            ``origins`` NED [m], shape ``(n_beams, 3)``, and unit ``directions`` NED, shape
            ``(n_beams, 3)``.
        """
        origins, dirs = self._swept_beams(track, t)
        return origins, _unit_rows(dirs)

    def _swept_beams(self, track: PoseTrack, t: float) -> tuple[FloatArray, FloatArray]:
        """:meth:`swept_rays` before the directions are normalised: the origins and the
        interpolated directions, ``(n_beams, 3)`` each (C-ordered rows, fresh arrays)."""
        m = len(track.t)
        w, a_cs = self._weights(track, t)
        if self.servo is None:
            r_ns = track.rotation @ self.mount.rotation
        else:
            r_ns = np.stack([track.rotation[j] @ self._mount_rotation(float(track.t[j])) for j in range(m)])
        origins = track.position + track.rotation @ self.mount.position
        # Beam k: sum_j w[j, k] R_j (cos a_k, sin a_k, 0), one product (n, 2m) @ (2m, 3) with
        # the rows of the first (w[j, k] cos a_k, w[j, k] sin a_k) kept from scan to scan.
        dirs = a_cs @ r_ns[:, :, :2].transpose(0, 2, 1).reshape(2 * m, 3)
        return w.T @ origins, dirs

    def _weights(self, track: PoseTrack, t: float) -> tuple[FloatArray, FloatArray]:
        """Linear-interpolation weights of the track's sub-steps for each beam, shape ``(m, n)``
        (beam ``k`` takes ``1 - a_k`` of sub-step ``i_k`` and ``a_k`` of the next), and the same
        times each beam's ``(cos a, sin a)``, shape ``(n, 2 m)``.

        The same for every scan on the same uniform grid from the same phase, so kept.
        """
        tt = track.t.tolist()
        m = len(tt)
        h = tt[1] - tt[0]
        tol = 1e-12 * max(1.0, abs(tt[-1]))
        uniform = all(abs(tt[j + 1] - tt[j] - h) <= tol for j in range(m - 1))
        key = (m, round(h, 12), round(t - tt[0], 12))
        if uniform and self._weights_key == key:
            return self._weights_cache
        i, a = track.brackets(t + self.beam_times)
        beams = self._beam_index
        w = np.zeros((m, len(beams)))
        w[i, beams] = 1.0 - a
        w[np.minimum(i + 1, m - 1), beams] += a
        a_cs = (w.T[:, :, None] * self._cos_sin[:, None, :]).reshape(len(beams), 2 * m)
        if uniform:
            self._weights_key, self._weights_cache = key, (w, a_cs)
        return w, a_cs

    def sample(self, ctx: SensorContext) -> NDArray[np.float32]:
        """One scan at ``ctx.t`` from ``ctx.state`` in ``ctx.world``; see the module docstring.

        With :attr:`sweep` on and a ``ctx.track``, the beams leave over the sweep from the
        poses along the track (:meth:`swept_rays`); otherwise all from ``ctx.state`` at ``ctx.t``.
        """
        self._last_servo_angle = self.servo_angle(ctx.t)
        if self.sweep and ctx.track is not None and len(ctx.track.t) > 1:
            origins, dirs = self.swept_rays(ctx.track, ctx.t)
            ranges = ctx.world.caster(self.backend).cast(origins, dirs, self.spec.max_range)
            return self.measure(ranges)
        return self.measure(self.true_ranges(ctx.world, ctx.state, ctx.t))


def _unit_rows(dirs: FloatArray) -> FloatArray:
    """The rows of C-ordered directions ``(n, 3)`` divided by their norms (``sqrt`` of the
    ``einsum`` of each row with itself): the directions of :meth:`Laser.swept_rays`. The rows of
    several scans stacked give each scan's rows (a row's norm and division depend on it alone)."""
    norms = np.sqrt(np.einsum("ij,ij->i", dirs, dirs))
    # The same divisions as dirs / norms[:, None], along the contiguous axis (about twice as
    # fast as the broadcast); the directions come out column-major, which the casters take.
    return (dirs.T / norms).T


def _cast_key(laser: Laser, ctx: SensorContext) -> tuple[Any, ...] | None:
    """What swept scans must share to be cast in one call by :func:`sample_lasers` (the same
    static scene, no moving boxes, the range); ``None``: sampled alone."""
    world = ctx.world
    if type(laser) is not Laser or laser.backend != "embree" or not laser.sweep:
        return None
    if ctx.track is None or len(ctx.track.t) < 2 or len(getattr(world, "moving", ())) > 0:
        return None
    scene = getattr(world.caster(laser.backend), "scene_key", None)
    return None if scene is None else (scene, laser.spec.max_range)


def sample_lasers(lasers: list[Laser], contexts: list[SensorContext]) -> list[NDArray[np.float32]]:
    """:meth:`Laser.sample` of several lasers (one per vehicle), the swept scans of vehicles in
    worlds with the same static scene (the same floor plan) cast in one Embree call.

    Each result equals ``lasers[k].sample(contexts[k])`` to the bit: the rays of each scan are
    built and measured by the laser itself, and the caster answers every ray on its own (the
    ranges of the rays of several scans in one call are those of the scans alone; casters with
    the same :attr:`~uav_envs.world.raycast.EmbreeCaster.scene_key` hold the same float32 mesh,
    and none sees the vehicles), and the scans of lasers with the same spec and measurement
    settings are measured together (:func:`_measure_many`). Worlds with moving
    boxes, other backends and scans without a track are sampled one by one.

    Args:
        lasers: The lasers, each reset.
        contexts: Their contexts, as many.

    Returns:
        The scans, ``float32`` of shape ``(n_beams,)`` each, in the order of ``lasers``.
    """
    if len(lasers) != len(contexts):
        raise ValueError(f"sample_lasers: {len(lasers)} lasers for {len(contexts)} contexts")
    out: list[NDArray[np.float32] | None] = [None] * len(lasers)
    groups: dict[tuple[Any, ...], list[int]] = {}
    for k, (laser, ctx) in enumerate(zip(lasers, contexts, strict=True)):
        key = _cast_key(laser, ctx)
        if key is None:
            out[k] = laser.sample(ctx)
        else:
            groups.setdefault(key, []).append(k)
    for members in groups.values():
        first = lasers[members[0]]
        caster = contexts[members[0]].world.caster(first.backend)
        ranges: Any
        if len(members) == 1:
            laser, ctx = first, contexts[members[0]]
            assert ctx.track is not None
            laser._last_servo_angle = laser.servo_angle(ctx.t)
            origins, dirs = laser.swept_rays(ctx.track, ctx.t)
            ranges = [caster.cast(origins, dirs, first.spec.max_range)]
        else:
            # Each scan's beams into the rows of one array (what np.concatenate of the scans
            # gives), then every direction normalised in one pass (_unit_rows, row by row as
            # swept_rays does) and every ray cast in one call.
            sizes = [lasers[k].spec.n_beams for k in members]
            origins = np.empty((sum(sizes), 3))
            dirs = np.empty((sum(sizes), 3))
            start = 0
            for k, size in zip(members, sizes, strict=True):
                laser, ctx = lasers[k], contexts[k]
                assert ctx.track is not None
                laser._last_servo_angle = laser.servo_angle(ctx.t)
                span = slice(start, start + size)
                origins[span], dirs[span] = laser._swept_beams(ctx.track, ctx.t)
                start += size
            cast = caster.cast(origins, _unit_rows(dirs), first.spec.max_range)
            if min(sizes) == max(sizes):
                ranges = cast.reshape(len(members), sizes[0])  # row j: scan j's ranges
            else:
                ranges = np.split(cast, np.cumsum(sizes)[:-1])
        by_model: dict[tuple[Any, ...], list[int]] = {}
        for j, k in enumerate(members):
            laser = lasers[k]
            by_model.setdefault(
                (id(laser.spec), laser.noise_scale, laser.range_noise, laser.dropout), []
            ).append(j)
        for rows in by_model.values():
            group = [lasers[members[j]] for j in rows]
            if len(group) == 1:
                out[members[rows[0]]] = group[0].measure(ranges[rows[0]])
                continue
            table = ranges if isinstance(ranges, np.ndarray) and len(rows) == len(ranges) else None
            if table is None:
                table = np.stack([ranges[j] for j in rows])
            for j, scan in zip(rows, _measure_many(group, table), strict=True):
                out[members[j]] = scan
    return [v for v in out if v is not None]


def _measure_many(lasers: list[Laser], true_ranges: FloatArray) -> NDArray[np.float32]:
    """:meth:`Laser.measure` of lasers with the same spec and measurement settings, one scan
    each (rows of ``true_ranges``, ``(B, n_beams)``): each laser's draws from its own generator
    in the single path's order (normals, then uniforms), then the measurement model of all rows
    in one compiled pass (:func:`uav_envs.sensors._laser_kernels.measure_rows`: the single
    path's operations per beam). Row ``k`` equals ``lasers[k].measure(true_ranges[k])`` to the
    bit."""
    from uav_envs.sensors import _laser_kernels

    first = lasers[0]
    spec = first.spec
    n = spec.n_beams
    r = np.ascontiguousarray(true_ranges, dtype=np.float64)
    b = len(lasers)
    normals, uniforms = _NO_DRAWS, _NO_DRAWS
    if first.noise_scale > 0.0:
        normals = np.empty((b, n))
        for k, laser in enumerate(lasers):
            laser.rng.standard_normal(n, out=normals[k])
    if first.dropout > 0.0:
        uniforms = np.empty((b, n))
        for k, laser in enumerate(lasers):
            laser.rng.random(n, out=uniforms[k])
    bands = _BANDS.get(spec.range_bands)
    if bands is None:
        bands = _BANDS[spec.range_bands] = np.array(spec.range_bands, dtype=np.float64).reshape(-1, 3)
    return _laser_kernels.measure_rows(
        r,
        normals,
        uniforms,
        float(spec.min_range),
        float(spec.max_range),
        float(first.noise_scale),
        first.range_noise == "thesis",
        float(spec.range_accuracy),
        bands,
        float(first.dropout),
        float(spec.range_resolution),
        float(NO_RETURN),
    )


#: No draws (a laser without noise or dropouts), shape ``(0, 0)``.
_NO_DRAWS = np.zeros((0, 0))
#: The data sheet's bands of each spec's ``range_bands``, as ``(k, 3)`` arrays.
_BANDS: dict[tuple[tuple[float, float, float], ...], FloatArray] = {}


def airframe_laser(airframe: str, offset: float | None = None, **kwargs: Any) -> Laser:
    """The horizontal scanning laser an airframe carries (its
    :class:`~uav_envs.vehicles.equipment.Equipment`).

    The quadrotor carries a UTM-30LX top-centre, the coaxial a URG-04LX upside-down at the
    bottom centre (Table 3.2, section 3.7).

    Args:
        airframe: ``"quadrotor"`` or ``"coaxial"`` (any name of
            :data:`uav_envs.vehicles.registry.AIRFRAMES`).
        offset: Distance of the scan plane from the CG along the body ``z`` axis [m]; default
            the airframe's (0.1 m).
        **kwargs: Passed to :class:`Laser` (``noise_scale``, ``dropout``, ``spec``, ...).

    Raises:
        SensorError: For an unknown airframe.
    """
    from uav_envs.vehicles.registry import UnknownAirframeError, airframe_equipment

    try:
        equipment = airframe_equipment(airframe)
    except UnknownAirframeError as exc:
        raise SensorError(str(exc)) from None
    kwargs.setdefault("spec", equipment.laser)
    mount = getattr(LaserMount, equipment.laser_mount)(equipment.laser_offset if offset is None else offset)
    return Laser(mount=mount, **kwargs)
