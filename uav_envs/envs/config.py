"""The environments' shared keywords, declared once, and their validation.

:class:`CommonKeywords` names and types the keywords every environment takes;
:data:`COMMON_DEFAULTS` holds their defaults (each environment adds its own default
``floor_plan``). An airframe's default equipment (laser, IMU, camera, barometer, physics rate)
is declared with its model, in ``uav_envs/vehicles/<airframe>/equipment.py``; the sensors are
built from it by :mod:`uav_envs.sensors.registry`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, TypedDict

import numpy as np

from uav_envs.errors import EnvConfigError
from uav_envs.maps import FloorPlan
from uav_envs.sensors.presets import preset_names
from uav_envs.sensors.registry import (
    CAMERA_MOUNTS,
    DEFAULT,
    camera_mount_name,
    check_flag,
    imu_preset,
    laser_preset,
)
from uav_envs.vehicles.base import RandomizationBounds
from uav_envs.vehicles.equipment import Equipment
from uav_envs.vehicles.registry import UnknownAirframeError
from uav_envs.vehicles.registry import airframe_equipment as _lookup_airframe

#: Control rate of the thesis's flight computers [Hz] (section 3.6).
DEFAULT_CONTROL_HZ = 50.0
#: Domain randomisation used for ``domain_randomization=True``: +-10 % mass, +-20 % inertia,
#: +-10 % actuator and inner-loop gains.
DEFAULT_RANDOMIZATION = RandomizationBounds(mass=(0.9, 1.1), inertia=(0.8, 1.2), gains=(0.9, 1.1))


class CommonKeywords(TypedDict, total=False):
    """The constructor keywords every environment takes (documented in
    :data:`uav_envs.envs.spec.COMMON_ARGUMENTS`)."""

    airframe: str
    floor_plan: str | Path | FloorPlan | None
    laser: str | None
    camera: str | None
    imu: str
    height_laser: bool
    noise: bool | float
    wind: float
    domain_randomization: bool | RandomizationBounds
    control_hz: float
    physics_hz: float | None
    render_mode: str | None


#: The defaults of :class:`CommonKeywords` (``floor_plan``: each environment's own).
COMMON_DEFAULTS: CommonKeywords = {
    "airframe": "quadrotor",
    "floor_plan": None,
    "laser": DEFAULT,
    "camera": None,
    "imu": DEFAULT,
    "height_laser": False,
    "noise": True,
    "wind": 0.0,
    "domain_randomization": False,
    "control_hz": DEFAULT_CONTROL_HZ,
    "physics_hz": None,
    "render_mode": None,
}


def airframe_equipment(name: str) -> Equipment:
    """The equipment of an airframe by name (:mod:`uav_envs.vehicles.registry`).

    Raises:
        EnvConfigError: For an unknown name; the message lists the known ones.
    """
    try:
        return _lookup_airframe(name)
    except UnknownAirframeError as exc:
        raise EnvConfigError(str(exc)) from None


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


__all__ = [
    "CAMERA_MOUNTS",
    "COMMON_DEFAULTS",
    "DEFAULT",
    "DEFAULT_CONTROL_HZ",
    "DEFAULT_RANDOMIZATION",
    "CommonKeywords",
    "EnvConfigError",
    "airframe_equipment",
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
