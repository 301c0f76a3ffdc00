"""Names of the thesis's sensor hardware presets, for every sensor kind.

Each sensor module keeps its own table of presets (a name -> frozen dataclass dictionary):
:data:`uav_envs.sensors.imu.IMU_PRESETS`, :data:`uav_envs.sensors.barometer.BAROMETER_PRESETS`,
:data:`uav_envs.sensors.camera.CAMERA_PRESETS` and the laser presets of
:mod:`uav_envs.sensors.laser`. This module looks names up in those tables with one clear error
and lists them all; it imports the sensor modules only when asked, so that any of them can use
:func:`lookup_preset` without an import cycle.

Example::

    >>> from uav_envs.sensors.presets import preset_names
    >>> preset_names("imu")
    ('ArduIMU', 'IG-500N')
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any, TypeVar

from uav_envs.sensors.base import SensorError

T = TypeVar("T")

#: Sensor kind -> (module, name of its preset table).
PRESET_TABLES: dict[str, tuple[str, str]] = {
    "barometer": ("uav_envs.sensors.barometer", "BAROMETER_PRESETS"),
    "camera": ("uav_envs.sensors.camera", "CAMERA_PRESETS"),
    "imu": ("uav_envs.sensors.imu", "IMU_PRESETS"),
    "laser": ("uav_envs.sensors.laser", "LASER_PRESETS"),
}


class UnknownPresetError(SensorError):
    """A preset name is not in the table of its sensor kind; the message lists the known names."""


def _normalise(name: str) -> str:
    return "".join(c for c in name.lower() if c.isalnum())


def lookup_preset(kind: str, presets: Mapping[str, T], name: str) -> T:
    """Find a preset by name.

    The match is exact first, then ignoring case, spaces, hyphens and underscores (so
    ``"ig500n"`` finds ``"IG-500N"``).

    Args:
        kind: Sensor kind, for the message (``"imu"``).
        presets: The kind's preset table.
        name: The requested name.

    Returns:
        The preset.

    Raises:
        UnknownPresetError: If no preset matches; the message lists the known names.
    """
    if not isinstance(name, str):
        raise UnknownPresetError(f"{kind} preset name must be a string, got {name!r}")
    if name in presets:
        return presets[name]
    wanted = _normalise(name)
    for key, value in presets.items():
        if _normalise(key) == wanted:
            return value
    raise UnknownPresetError(f"unknown {kind} preset {name!r}; known {kind} presets: {sorted(presets)}")


def preset_table(kind: str) -> Mapping[str, Any]:
    """The preset table of one sensor kind (imports its module).

    Args:
        kind: One of :data:`PRESET_TABLES`' keys.

    Raises:
        UnknownPresetError: For an unknown kind, or a kind whose module has no table.
    """
    if kind not in PRESET_TABLES:
        raise UnknownPresetError(f"unknown sensor kind {kind!r}; known kinds: {sorted(PRESET_TABLES)}")
    module_name, table_name = PRESET_TABLES[kind]
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise UnknownPresetError(f"sensor kind {kind!r}: module {module_name} cannot be imported") from exc
    table = getattr(module, table_name, None)
    if not isinstance(table, Mapping):
        raise UnknownPresetError(f"sensor kind {kind!r}: {module_name} has no preset table {table_name}")
    return table


def preset_names(kind: str) -> tuple[str, ...]:
    """Sorted preset names of one sensor kind.

    Args:
        kind: ``"imu"``, ``"barometer"``, ``"camera"`` or ``"laser"``.
    """
    return tuple(sorted(preset_table(kind)))


def all_preset_names() -> dict[str, tuple[str, ...]]:
    """Every sensor kind whose module is importable and has a table -> its sorted preset names."""
    out: dict[str, tuple[str, ...]] = {}
    for kind in PRESET_TABLES:
        try:
            out[kind] = preset_names(kind)
        except UnknownPresetError:
            continue
    return out
