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
* quantisation to ``resolution`` [Pa] (the converter's output step; 0 for none).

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
        source: Where the figures come from.
    """

    name: str
    rate_hz: float
    noise: float
    drift: float
    resolution: float
    min_pressure: float
    max_pressure: float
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


#: Barometer presets. MS5611 figures from its data sheet (OSR 4096), the drift assumed.
BAROMETER_PRESETS: dict[str, BarometerSpec] = {
    "MS5611": BarometerSpec(
        name="MS5611",
        rate_hz=50.0,
        noise=1.2,
        drift=0.05,  # assumption: about 0.4 Pa (3 cm) after a minute
        resolution=1.0,
        min_pressure=1000.0,
        max_pressure=120000.0,
        source="MS5611-01BA03 data sheet (noise, resolution, range); drift assumed",
    ),
}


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

    Raises:
        UnknownPresetError: For an unknown preset name.
        SensorError: For an invalid rate, noise scale, ``p0`` or resolution.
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
    ) -> None:
        spec = preset if isinstance(preset, BarometerSpec) else barometer_spec(preset)
        super().__init__(spec.rate_hz if rate_hz is None else rate_hz, mount, noise_scale)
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
        return np.array([self.quantise(p)], dtype=np.float32)
