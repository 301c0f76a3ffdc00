"""The airframes by name, each with its :class:`~uav_envs.vehicles.equipment.Equipment`.

A new airframe is its folder in ``vehicles/`` (model, parameters, ``equipment.py``), one line
here, and its ids in :data:`uav_envs.ENVIRONMENTS`.
"""

from __future__ import annotations

from uav_envs.vehicles.coaxial.equipment import EQUIPMENT as COAXIAL
from uav_envs.vehicles.equipment import Equipment
from uav_envs.vehicles.quadrotor.equipment import EQUIPMENT as QUADROTOR

#: Airframe name -> its equipment.
AIRFRAMES: dict[str, Equipment] = {e.name: e for e in (QUADROTOR, COAXIAL)}


class UnknownAirframeError(ValueError):
    """No airframe of that name; the message lists the known ones."""


def airframe_equipment(name: str) -> Equipment:
    """The equipment of an airframe by name.

    Raises:
        UnknownAirframeError: For an unknown name; the message lists the known ones.
    """
    try:
        return AIRFRAMES[name]
    except (KeyError, TypeError):
        raise UnknownAirframeError(
            f"unknown airframe {name!r}; known airframes: {sorted(AIRFRAMES)}"
        ) from None


__all__ = ["AIRFRAMES", "Equipment", "UnknownAirframeError", "airframe_equipment"]
