"""Validation of the environments' keyword arguments and the airframes' default equipment.

Each airframe carries the thesis's avionics (Table 3.2): the quadrotor a UTM-30LX laser on top,
the IG-500N AHRS and a FireFly camera; the coaxial helicopter a URG-04LX laser upside-down
underneath, the ArduIMU and a Caspa VL camera (section 3.7). :data:`AIRFRAMES` holds those
defaults and each model's physics rate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_envs.sensors.laser import LASER_PRESETS, LaserSpec
from uav_envs.sensors.presets import lookup_preset, preset_names
from uav_envs.vehicles.base import Airframe, RandomizationBounds
from uav_envs.vehicles.coaxial import DEFAULT_PHYSICS_HZ as COAXIAL_PHYSICS_HZ
from uav_envs.vehicles.coaxial import CoaxialHelicopter
from uav_envs.vehicles.quadrotor import DEFAULT_PHYSICS_HZ as QUADROTOR_PHYSICS_HZ
from uav_envs.vehicles.quadrotor import Quadrotor

#: The value of ``laser``, ``imu`` that picks the airframe's own hardware.
DEFAULT = "default"
#: Values of ``camera``.
CAMERA_MOUNTS: tuple[None, str, str] = (None, "down", "forward")
#: Control rate of the thesis's flight computers [Hz] (section 3.6).
DEFAULT_CONTROL_HZ = 50.0
#: Domain randomisation used for ``domain_randomization=True``: +-10 % mass, +-20 % inertia,
#: +-10 % actuator and inner-loop gains.
DEFAULT_RANDOMIZATION = RandomizationBounds(mass=(0.9, 1.1), inertia=(0.8, 1.2), gains=(0.9, 1.1))


class EnvConfigError(ValueError):
    """An environment keyword has an invalid value; the message names it and what is allowed."""


@dataclass(frozen=True)
class AirframeProfile:
    """An airframe and the equipment it flies with by default.

    Attributes:
        name: ``"quadrotor"`` or ``"coaxial"``.
        factory: Builds the nominal airframe.
        laser: Default laser preset (mounted by :func:`uav_envs.sensors.laser.airframe_laser`).
        imu: Default IMU preset.
        camera: Camera preset.
        physics_hz: Default physics rate [Hz], the lowest at which the model converges (its
            module's ``DEFAULT_PHYSICS_HZ``).
    """

    name: str
    factory: Callable[[], Airframe]
    laser: str
    imu: str
    camera: str
    physics_hz: int


AIRFRAMES: dict[str, AirframeProfile] = {
    "quadrotor": AirframeProfile(
        "quadrotor", Quadrotor, "UTM-30LX", "IG-500N", "FireFly", QUADROTOR_PHYSICS_HZ
    ),
    "coaxial": AirframeProfile(
        "coaxial",
        CoaxialHelicopter,
        "URG-04LX",
        "ArduIMU",
        "CaspaVL",
        COAXIAL_PHYSICS_HZ,
    ),
}


def airframe_profile(name: str) -> AirframeProfile:
    """The profile of an airframe by name.

    Raises:
        EnvConfigError: For an unknown name; the message lists the known ones.
    """
    if name not in AIRFRAMES:
        raise EnvConfigError(f"unknown airframe {name!r}; known airframes: {sorted(AIRFRAMES)}")
    return AIRFRAMES[name]


def _is_number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float | np.integer | np.floating)


def check_rates(control_hz: Any, physics_hz: Any) -> tuple[float, float, int]:
    """Validate the control and physics rates.

    Args:
        control_hz: Control rate, one environment step [Hz].
        physics_hz: Physics rate [Hz], an integer multiple of ``control_hz``.

    Returns:
        ``(control_hz, physics_hz, substeps)`` with ``substeps = physics_hz / control_hz``.

    Raises:
        EnvConfigError: If a rate is not a positive finite number, the physics rate is below the
            control rate, or not an integer multiple of it (the message suggests the nearest).
    """
    for name, value in (("control_hz", control_hz), ("physics_hz", physics_hz)):
        if not _is_number(value) or not math.isfinite(float(value)) or float(value) <= 0.0:
            raise EnvConfigError(f"{name} must be a positive finite number of Hz, got {value!r}")
    c, p = float(control_hz), float(physics_hz)
    ratio = p / c
    n = round(ratio)
    if n < 1:
        raise EnvConfigError(
            f"physics_hz ({p:g}) must be at least control_hz ({c:g}): each environment step runs a "
            "whole number of physics sub-steps"
        )
    if abs(ratio - n) > 1e-9 * max(1.0, ratio):
        lower, upper = max(1, math.floor(ratio)) * c, math.ceil(ratio) * c
        raise EnvConfigError(
            f"physics_hz ({p:g}) must be an integer multiple of control_hz ({c:g}); "
            f"the nearest are {lower:g} and {upper:g} Hz"
        )
    return c, p, int(n)


def noise_scale(noise: Any) -> float:
    """Turn the ``noise`` keyword into a scale: ``False`` -> 0, ``True`` -> 1, a number >= 0 as is.

    Raises:
        EnvConfigError: For anything else.
    """
    if isinstance(noise, bool | np.bool_):
        return 1.0 if noise else 0.0
    if not _is_number(noise) or not math.isfinite(float(noise)) or float(noise) < 0.0:
        raise EnvConfigError(f"noise must be True, False or a finite number >= 0, got {noise!r}")
    return float(noise)


def wind_intensity(wind: Any) -> float:
    """Validate the gust intensity [m/s] (0 turns the wind off).

    Raises:
        EnvConfigError: For a negative, non-finite or non-numeric value.
    """
    if wind is None or wind is False:
        return 0.0
    if not _is_number(wind) or not math.isfinite(float(wind)) or float(wind) < 0.0:
        raise EnvConfigError(f"wind must be a gust intensity >= 0 in m/s (0 for none), got {wind!r}")
    return float(wind)


def randomization_bounds(value: Any) -> RandomizationBounds | None:
    """``domain_randomization``: ``False`` -> none, ``True`` -> :data:`DEFAULT_RANDOMIZATION`, or bounds.

    Raises:
        EnvConfigError: For anything else.
    """
    if isinstance(value, RandomizationBounds):
        return value
    if isinstance(value, bool | np.bool_):
        return DEFAULT_RANDOMIZATION if value else None
    raise EnvConfigError(f"domain_randomization must be True, False or a RandomizationBounds, got {value!r}")


def laser_preset(name: Any, profile: AirframeProfile) -> LaserSpec | None:
    """The laser of the ``laser`` keyword: a preset name, ``"default"`` or ``None`` (no laser).

    Raises:
        UnknownPresetError: For an unknown name (the message lists the presets).
    """
    if name is None:
        return None
    if name == DEFAULT:
        name = profile.laser
    return lookup_preset("laser", LASER_PRESETS, name)


def imu_preset(name: Any, profile: AirframeProfile) -> str:
    """The IMU preset of the ``imu`` keyword (``"default"``: the airframe's own).

    Raises:
        UnknownPresetError: For an unknown name (the message lists the presets).
    """
    if name == DEFAULT:
        return profile.imu
    from uav_envs.sensors.imu import IMU_PRESETS

    lookup_preset("imu", IMU_PRESETS, name)
    return str(name)


def camera_mount_name(camera: Any) -> str | None:
    """Validate the ``camera`` keyword: ``None`` (off), ``"down"`` or ``"forward"``.

    Raises:
        EnvConfigError: For anything else.
    """
    if camera in CAMERA_MOUNTS:
        return None if camera is None else str(camera)
    raise EnvConfigError(f"camera must be one of {list(CAMERA_MOUNTS)}, got {camera!r}")


def check_flag(value: Any, name: str) -> bool:
    """Validate a boolean keyword.

    Raises:
        EnvConfigError: If it is not a bool.
    """
    if not isinstance(value, bool | np.bool_):
        raise EnvConfigError(f"{name} must be True or False, got {value!r}")
    return bool(value)


__all__ = [
    "AIRFRAMES",
    "DEFAULT",
    "DEFAULT_CONTROL_HZ",
    "DEFAULT_RANDOMIZATION",
    "AirframeProfile",
    "EnvConfigError",
    "airframe_profile",
    "camera_mount_name",
    "check_flag",
    "check_rates",
    "imu_preset",
    "laser_preset",
    "noise_scale",
    "preset_names",
    "randomization_bounds",
    "wind_intensity",
]
