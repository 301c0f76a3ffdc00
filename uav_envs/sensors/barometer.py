"""Barometric pressure sensor and the height formula (6.22), thesis section 6.1.3.

The thesis turns a pressure ``P`` [Pa] into the NED ``z`` of the vehicle relative to a
reference pressure ``P0`` (measured right before take-off) with

.. math::  z_g = -44307 \\left[1 - (P / P_0)^{0.1902}\\right]            (6.22)

:func:`pressure_to_z` is (6.22) exactly, :func:`pressure_to_height` its height ``-z_g``, and
:func:`height_to_pressure` the inverse, which the sensor uses to turn the true height of its
port into the true pressure. The reading then gets:

* white Gaussian noise of standard deviation ``noise`` [Pa] per sample,
* a slow drift, a random walk of ``drift`` [Pa/sqrt(s)] (room ventilation, doors, temperature;
  the thesis: the barometer's "accuracy does not meet the requirement for a UAV to fly in
  confined indoor environments", section 9.2.2),
* quantisation to ``resolution`` [Pa] (the converter's output step; 0 for none),
* optionally (``disturbance``, off by default) the indoor disturbances of
  :class:`IndoorPressureDisturbance`: ventilation, doors and the rotor downwash near the floor.

The thesis does not name its barometer. The default preset ``"MS5611"`` is a common MEMS
barometer of that era: at its highest oversampling its data sheet gives 0.012 mbar = 1.2 Pa RMS
noise (about 10 cm) and an output step of 0.01 mbar = 1 Pa; the drift figure is an assumption.

Reading
    ``float32`` array of shape ``(1,)``: the pressure [Pa]. Its ``float32`` step near 1 bar is
    about 0.008 Pa (under 1 mm of height).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_envs.frames import FloatArray
from uav_envs.sensors.base import Mount, Sensor, SensorContext, SensorError
from uav_envs.sensors.presets import lookup_preset

#: Constants of (6.22): height scale [m] and exponent [-].
HEIGHT_SCALE = 44307.0
EXPONENT = 0.1902
#: Standard sea-level pressure, the default reference ``P0`` at the floor [Pa].
SEA_LEVEL_PRESSURE = 101325.0


def pressure_to_z(pressure: ArrayLike, p0: float = SEA_LEVEL_PRESSURE) -> FloatArray:
    """NED ``z`` from pressure, eq. (6.22): ``z_g = -44307 [1 - (P / P0)^0.1902]``.

    Args:
        pressure: Measured pressure ``P`` [Pa], any shape.
        p0: Reference pressure ``P0`` at ``z = 0`` [Pa].

    Returns:
        ``z_g`` [m] (negative above the reference), the shape of ``pressure``.
    """
    p = np.asarray(pressure, dtype=np.float64)
    return -HEIGHT_SCALE * (1.0 - np.power(p / p0, EXPONENT))


def pressure_to_height(pressure: ArrayLike, p0: float = SEA_LEVEL_PRESSURE) -> FloatArray:
    """Height above the reference from pressure, ``-z_g`` of eq. (6.22).

    Args:
        pressure: Measured pressure ``P`` [Pa], any shape.
        p0: Reference pressure ``P0`` [Pa].

    Returns:
        ``44307 [1 - (P / P0)^0.1902]`` [m], the shape of ``pressure``.
    """
    return -pressure_to_z(pressure, p0)


def height_to_pressure(height: ArrayLike, p0: float = SEA_LEVEL_PRESSURE) -> FloatArray:
    """Inverse of (6.22): ``P = P0 (1 - h / 44307)^(1 / 0.1902)``.

    Args:
        height: Height above the reference, ``-z_g`` [m], any shape, below 44307 m.
        p0: Reference pressure ``P0`` [Pa].

    Returns:
        Pressure [Pa], the shape of ``height``.
    """
    h = np.asarray(height, dtype=np.float64)
    return p0 * np.power(1.0 - h / HEIGHT_SCALE, 1.0 / EXPONENT)


@dataclass(frozen=True)
class BarometerSpec:
    """One barometer model.

    Attributes:
        name: Preset name.
        rate_hz: Default sample rate [Hz].
        noise: White-noise standard deviation per sample [Pa].
        drift: Random-walk coefficient of the slow drift [Pa/sqrt(s)].
        resolution: Output quantisation step [Pa]; 0 for none.
        min_pressure: Lower end of the measuring range [Pa].
        max_pressure: Upper end of the measuring range [Pa].
        latency: Delay from the pressure a reading measures to its arrival [s].
        source: Where the figures come from.
    """

    name: str
    rate_hz: float
    noise: float
    drift: float
    resolution: float
    min_pressure: float
    max_pressure: float
    latency: float = 0.0
    source: str = ""

    def __post_init__(self) -> None:
        for name in ("noise", "drift", "resolution"):
            v = getattr(self, name)
            if not math.isfinite(v) or v < 0.0:
                raise SensorError(f"BarometerSpec.{name} must be finite and non-negative, got {v}")
        if not 0.0 < self.min_pressure < self.max_pressure < math.inf:
            raise SensorError(
                "BarometerSpec: need 0 < min_pressure < max_pressure, "
                f"got {self.min_pressure}, {self.max_pressure}"
            )


#: Barometer presets. MS5611 figures from its data sheet (OSR 4096), the drift assumed; the
#: latency is the data sheet's longest pressure conversion at OSR 4096 (9.04 ms): a reading is
#: the pressure at the start of a conversion that ends that much later.
BAROMETER_PRESETS: dict[str, BarometerSpec] = {
    "MS5611": BarometerSpec(
        name="MS5611",
        rate_hz=50.0,
        noise=1.2,
        drift=0.05,  # assumption: about 0.4 Pa (3 cm) after a minute
        resolution=1.0,
        min_pressure=1000.0,
        max_pressure=120000.0,
        latency=0.00904,
        source="MS5611-01BA03 data sheet (noise, resolution, range, conversion time); drift assumed",
    ),
}


@dataclass(frozen=True)
class IndoorPressureDisturbance:
    """Pressure changes a barometer sees indoors that are not height (sections 6.1.3 and 9.2.2:
    the barometer's "accuracy does not meet the requirement ... in confined indoor
    environments"). Added to the true pressure at every sample; the figures are assumptions of
    typical magnitude, not measurements from the thesis.

    * Ventilation: a first-order Gauss-Markov pressure of standard deviation
      ``ventilation_sigma`` and correlation time ``ventilation_time`` (air handling and drafts;
      1 Pa is about 8 cm of height).
    * Doors: events arriving at ``door_rate`` (Poisson), each a step of ``+-door_step`` (random
      sign; ventilated rooms are kept a few pascal apart, 2.5-10 Pa, and an opened door
      equalises them) that decays exponentially with ``door_time`` as the ventilation restores
      the difference.
    * Rotor downwash near the floor: ``downwash_pressure * exp(-h / downwash_height)`` at a port
      ``h`` above the floor (the wake stagnating on the floor raises the static pressure around
      the airframe; 6 Pa is about 8 % of the quadrotor's disk loading of about 75 Pa), so the
      barometer reads low close to the floor. Deterministic, not scaled by ``noise_scale``.

    Attributes:
        ventilation_sigma: Standard deviation of the ventilation pressure [Pa].
        ventilation_time: Its correlation time [s].
        door_rate: Door events per second [1/s].
        door_step: Pressure step of one door event [Pa].
        door_time: Decay time of a door step [s].
        downwash_pressure: Downwash pressure at the floor [Pa].
        downwash_height: Height over which it falls by ``1/e`` [m].
    """

    ventilation_sigma: float = 1.0
    ventilation_time: float = 5.0
    door_rate: float = 1.0 / 60.0
    door_step: float = 5.0
    door_time: float = 20.0
    downwash_pressure: float = 6.0
    downwash_height: float = 0.5

    def __post_init__(self) -> None:
        for name in ("ventilation_sigma", "door_rate", "door_step", "downwash_pressure"):
            v = getattr(self, name)
            if not math.isfinite(v) or v < 0.0:
                raise SensorError(f"IndoorPressureDisturbance.{name} must be finite and >= 0, got {v}")
        for name in ("ventilation_time", "door_time", "downwash_height"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0.0:
                raise SensorError(f"IndoorPressureDisturbance.{name} must be positive and finite, got {v}")

    def downwash(self, height: float) -> float:
        """Downwash pressure at a port ``height`` above the floor [Pa] (0 below the floor too)."""
        return self.downwash_pressure * math.exp(-max(0.0, height) / self.downwash_height)


def barometer_spec(name: str) -> BarometerSpec:
    """The barometer preset of that name.

    Raises:
        UnknownPresetError: For an unknown name; the message lists the known ones.
    """
    return lookup_preset("barometer", BAROMETER_PRESETS, name)


class Barometer(Sensor):
    """Static-pressure sensor: the height of its port through the inverse of (6.22), plus errors.

    Example::

        >>> baro = Barometer()
        >>> round(float(pressure_to_height(baro.true_pressure(1.5), baro.p0)), 9)
        1.5

    Args:
        preset: Preset name (:data:`BAROMETER_PRESETS`) or a :class:`BarometerSpec`.
        rate_hz: Sample rate [Hz]; default the preset's (50 Hz).
        mount: Pose of the pressure port on the body; default at the CG.
        noise_scale: Multiplier on the noise and drift; 0 turns them off.
        p0: Pressure at the floor (height 0), the ``P0`` of (6.22) [Pa].
        resolution: Quantisation step [Pa]; default the preset's; 0 for none.
        disturbance: Indoor pressure disturbances (:class:`IndoorPressureDisturbance`), ``True``
            for the default figures, or ``None`` / ``False`` for none (the default).
        latency: Delay from a sample to its observation [s]; default the preset's.

    Raises:
        UnknownPresetError: For an unknown preset name.
        SensorError: For an invalid rate, noise scale, ``p0``, resolution, disturbance or latency.
    """

    def __init__(
        self,
        preset: str | BarometerSpec = "MS5611",
        *,
        rate_hz: float | None = None,
        mount: Mount | None = None,
        noise_scale: float = 1.0,
        p0: float = SEA_LEVEL_PRESSURE,
        resolution: float | None = None,
        disturbance: IndoorPressureDisturbance | bool | None = None,
        latency: float | None = None,
    ) -> None:
        spec = preset if isinstance(preset, BarometerSpec) else barometer_spec(preset)
        super().__init__(
            spec.rate_hz if rate_hz is None else rate_hz,
            mount,
            noise_scale,
            spec.latency if latency is None else latency,
        )
        if disturbance is True:
            disturbance = IndoorPressureDisturbance()
        elif disturbance is False:
            disturbance = None
        if disturbance is not None and not isinstance(disturbance, IndoorPressureDisturbance):
            raise SensorError(
                "Barometer: disturbance must be an IndoorPressureDisturbance, True, False or None, "
                f"got {disturbance!r}"
            )
        self.disturbance: IndoorPressureDisturbance | None = disturbance
        #: Current ventilation and door pressures [Pa].
        self.ventilation: float = 0.0
        self.door: float = 0.0
        self.spec = spec
        if (
            isinstance(p0, bool)
            or not isinstance(p0, int | float | np.integer | np.floating)
            or not spec.min_pressure <= p0 <= spec.max_pressure
        ):
            raise SensorError(
                f"Barometer: p0 must be a pressure in [{spec.min_pressure}, {spec.max_pressure}] Pa, "
                f"got {p0!r}"
            )
        self.p0 = float(p0)
        res = spec.resolution if resolution is None else resolution
        if (
            isinstance(res, bool)
            or not isinstance(res, int | float | np.integer | np.floating)
            or not math.isfinite(res)
            or res < 0.0
        ):
            raise SensorError(f"Barometer: resolution must be finite and >= 0, got {res}")
        self.resolution = float(res)
        self.drift: float = 0.0
        self._space = gymnasium.spaces.Box(
            low=np.float32(spec.min_pressure),
            high=np.float32(spec.max_pressure),
            shape=(1,),
            dtype=np.float32,
        )

    @property
    def observation_space(self) -> gymnasium.spaces.Box:
        """``Box`` of shape ``(1,)``, ``float32``, the measuring range [Pa]."""
        return self._space

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode with zero drift (``P0`` is taken right before take-off).

        Args:
            rng: The only source of randomness.
        """
        super().reset(rng)
        self.drift = 0.0
        self.ventilation = 0.0
        self.door = 0.0
        d = self.disturbance
        if d is not None:
            self.ventilation = self.noise_scale * d.ventilation_sigma * float(rng.standard_normal())

    def true_pressure(self, height: float) -> float:
        """Pressure at a height above the floor by the inverse of (6.22) [Pa].

        Args:
            height: Height of the port above the floor [m].
        """
        return float(height_to_pressure(height, self.p0))

    def quantise(self, pressure: float) -> float:
        """Round to the output step and clip to the measuring range [Pa]."""
        p = pressure
        if self.resolution > 0.0:
            p = self.resolution * round(p / self.resolution)
        return min(self.spec.max_pressure, max(self.spec.min_pressure, p))

    def sample(self, ctx: SensorContext) -> NDArray[np.float32]:
        """Take one reading.

        Args:
            ctx: Time and true state (the port's height is ``-z`` of its NED position).

        Returns:
            Pressure [Pa], shape ``(1,)``, ``float32``.
        """
        last = self.last_time
        dt = self.period if math.isnan(last) or ctx.t <= last else ctx.t - last
        z = self.rng.standard_normal(size=2)
        s = self.noise_scale
        self.drift += s * self.spec.drift * math.sqrt(dt) * float(z[0])
        pos, _ = self.mount.world_pose(ctx.state)
        p = self.true_pressure(-float(pos[2])) + self.drift + s * self.spec.noise * float(z[1])
        if self.disturbance is not None:
            p += self.disturbed(dt, -float(pos[2]))
        return np.array([self.quantise(p)], dtype=np.float32)

    def disturbed(self, dt: float, height: float) -> float:
        """Advance the indoor disturbances by ``dt`` and return their pressure [Pa].

        Draws two normals and two uniforms from :attr:`rng` whatever happens.

        Args:
            dt: Time since the previous sample [s].
            height: Height of the port above the floor [m].
        """
        d = self.disturbance
        if d is None:
            return 0.0
        rng = self.rng
        z = rng.standard_normal()
        u = rng.random(2)
        s = self.noise_scale
        phi = math.exp(-dt / d.ventilation_time)
        kick = s * d.ventilation_sigma * math.sqrt(1.0 - phi * phi) * float(z)
        self.ventilation = phi * self.ventilation + kick
        self.door *= math.exp(-dt / d.door_time)
        if float(u[0]) < -math.expm1(-d.door_rate * dt):
            self.door += s * d.door_step * (1.0 if float(u[1]) < 0.5 else -1.0)
        return self.ventilation + self.door + d.downwash(height)


# -------------------------------------------------------------- several barometers at once
#: The fewest barometers :func:`sample_barometers` computes together (fewer: one by one, where
#: the array calls would cost more than the scalar code).
MIN_GROUP = 3


def _batch_key(barometer: Barometer) -> tuple[Any, ...] | None:
    """What barometers must share to be sampled together by :func:`sample_barometers` (the
    figures the arithmetic takes as constants); ``None``: sampled alone (a subclass, indoor
    disturbances, a port away from the CG).

    The key is kept on the barometer with the attributes it was built from and built again when
    one of them is another object or value (the mount's check costs more than a sample)."""
    b = barometer
    attrs: tuple[Any, ...] = (type(b), b.disturbance, b.spec, b.noise_scale, b.p0, b.resolution)
    mount = barometer.mount  # compared by identity (its arrays have no truth value)
    cached = barometer.__dict__.get("_batch_key_cache")
    if cached is not None and cached[1] is mount and cached[0] == attrs:
        return cached[2]
    key = _static_batch_key(barometer)
    barometer.__dict__["_batch_key_cache"] = (attrs, mount, key)
    return key


def _static_batch_key(barometer: Barometer) -> tuple[Any, ...] | None:
    """The key of :func:`_batch_key` from the barometer's figures."""
    if type(barometer) is not Barometer or barometer.disturbance is not None:
        return None
    if np.any(barometer.mount.position != 0.0):
        return None
    return (barometer.spec, barometer.noise_scale, barometer.p0, barometer.resolution)


def sample_barometers(
    barometers: list[Barometer], contexts: list[SensorContext]
) -> list[NDArray[np.float32]]:
    """:meth:`Barometer.sample` of several barometers (one per vehicle), the arithmetic done once.

    Barometer ``k`` is sampled in context ``k``; each result equals, to the bit, what
    ``barometers[k].sample(contexts[k])`` returns, and each barometer's drift and generator
    advance as they would. Barometers of the same figures without disturbances and with the
    port at the CG are computed together: each draws its two normals from its own generator as
    the single path does, and the single path's scalar operations become the same element-wise
    operations in the same order (its ``round`` and ``min`` / ``max`` as ``numpy.round`` and
    comparisons). The others, and groups of fewer than :data:`MIN_GROUP`, are sampled one by
    one.

    Args:
        barometers: The barometers, each reset.
        contexts: Their contexts, as many.

    Returns:
        The readings, pressure [Pa] of shape ``(1,)``, ``float32`` each, in the order of
        ``barometers``.

    Raises:
        ValueError: For a different number of barometers and contexts.
    """
    if len(barometers) != len(contexts):
        raise ValueError(f"sample_barometers: {len(barometers)} barometers for {len(contexts)} contexts")
    out: list[NDArray[np.float32] | None] = [None] * len(barometers)
    groups: dict[tuple[Any, ...], list[int]] = {}
    for k, (barometer, ctx) in enumerate(zip(barometers, contexts, strict=True)):
        key = _batch_key(barometer)
        if key is None:
            out[k] = barometer.sample(ctx)
        else:
            groups.setdefault(key, []).append(k)
    for members in groups.values():
        if len(members) < MIN_GROUP:
            for k in members:
                out[k] = barometers[k].sample(contexts[k])
            continue
        values = _sample_group([barometers[k] for k in members], [contexts[k] for k in members])
        for k, value in zip(members, values, strict=True):
            out[k] = value
    return [v for v in out if v is not None]


def _sample_group(barometers: list[Barometer], contexts: list[SensorContext]) -> NDArray[np.float32]:
    """The readings ``(B, 1)`` of barometers of one :func:`_batch_key` (see :func:`sample_barometers`)."""
    first = barometers[0]
    spec, s = first.spec, first.noise_scale
    dts = []
    for barometer, ctx in zip(barometers, contexts, strict=True):
        last = barometer.last_time
        dts.append(barometer.period if math.isnan(last) or ctx.t <= last else ctx.t - last)
    z = np.empty((len(barometers), 2))
    for k, barometer in enumerate(barometers):
        rng = barometer._rng if barometer._rng is not None else barometer.rng  # raises before reset()
        rng.standard_normal(2, out=z[k])
    drift = np.array([barometer.drift for barometer in barometers], dtype=np.float64)
    drift = drift + s * spec.drift * np.sqrt(np.array(dts, dtype=np.float64)) * z[:, 0]
    # The port at the CG: Mount.world_pose's position is the state's (adding R @ 0 changes at
    # most the sign of a zero height, which the pressure does not see).
    height = -np.array([ctx.state.position[2] for ctx in contexts], dtype=np.float64)
    p = first.p0 * np.power(1.0 - height / HEIGHT_SCALE, 1.0 / EXPONENT) + drift + s * spec.noise * z[:, 1]
    if first.resolution > 0.0:
        p = first.resolution * np.round(p / first.resolution)
    # min(max_pressure, max(min_pressure, p)), NaN included.
    p = np.where(p > spec.min_pressure, p, spec.min_pressure)
    p = np.where(p < spec.max_pressure, p, spec.max_pressure)
    for barometer, value in zip(barometers, drift.tolist(), strict=True):
        barometer.drift = value
    return p.reshape(-1, 1).astype(np.float32)
