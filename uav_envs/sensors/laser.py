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
``r + noise_scale * 0.01 r * N(0, 1)``, quantised to 1 mm and kept inside
``[min_range, max_range]``. Beams that hit nothing within ``max_range``, whose true range is
below ``min_range``, or that drop out (probability ``dropout``, independent of
``noise_scale``) read :data:`NO_RETURN` ``= 0.0``, as the Hokuyo sensors report errors by
values below their minimum range. The reading is float32 of shape ``(n_beams,)`` in
``Box(0, max_range)``, held with its sample time (:attr:`Sensor.reading`). A scan is taken at
one instant (the mirror's sweep time is not modelled).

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
from uav_envs.sensors.base import Mount, Sensor, SensorContext, SensorError, check_rate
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
        range_accuracy: Standard deviation of the range noise as a fraction of the range.
    """

    name: str
    min_range: float
    max_range: float
    fov: float
    n_beams: int
    rate_hz: float
    range_resolution: float = 0.001
    range_accuracy: float = 0.01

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

    @property
    def angle_increment(self) -> float:
        """Angle between neighbouring beams [rad]."""
        return self.fov / (self.n_beams - 1)

    def angles(self) -> FloatArray:
        """Beam angles in the scanner frame [rad], shape ``(n_beams,)``, increasing."""
        return np.linspace(-0.5 * self.fov, 0.5 * self.fov, self.n_beams)


#: The thesis's scanners (section 3.6, Table 3.2).
LASER_PRESETS: dict[str, LaserSpec] = {
    # 683 beams, 2 pi / 1024 apart (about 0.36 deg): 682 steps span 239.77 deg (about 240 deg).
    "URG-04LX": LaserSpec("URG-04LX", 0.02, 4.0, 682 * 2.0 * math.pi / 1024, 683, 10.0),
    "UTM-30LX": LaserSpec("UTM-30LX", 0.1, 30.0, math.radians(270.0), 1081, 40.0),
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

    Raises:
        SensorError: For an unknown preset, a bad rate, noise scale or dropout.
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
    ) -> None:
        self.spec: LaserSpec = laser_spec(spec)
        super().__init__(
            self.spec.rate_hz if rate_hz is None else rate_hz,
            LaserMount.top_centre() if mount is None else mount,
            noise_scale,
        )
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
            sigma = (self.noise_scale * spec.range_accuracy) * r
            r = r + sigma * self.rng.standard_normal(len(r))
        if self.dropout > 0.0:
            valid &= self.rng.random(len(r)) >= self.dropout
        q = spec.range_resolution
        r = np.clip(np.round(r / q) * q, spec.min_range, spec.max_range)
        return np.where(valid, r, NO_RETURN).astype(np.float32)

    def sample(self, ctx: SensorContext) -> NDArray[np.float32]:
        """One scan at ``ctx.t`` from ``ctx.state`` in ``ctx.world``; see the module docstring."""
        self._last_servo_angle = self.servo_angle(ctx.t)
        return self.measure(self.true_ranges(ctx.world, ctx.state, ctx.t))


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
