"""Crash and out-of-bounds judgement, the same for every task.

A crash is

* any contact with static map geometry other than the floor (a wall, pillar, obstacle or the
  ceiling);
* a contact with the floor at a speed above :attr:`CrashRules.floor_speed`;
* tipping over: roll or pitch beyond :attr:`CrashRules.max_tilt`, in the air or on the floor.

Leaving the plan's flight volume (:meth:`uav_envs.maps.FloorPlan.in_bounds`) is judged
separately. Both end the episode as a termination, never a truncation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from uav_envs.state import VehicleState
from uav_envs.world import Contact


@dataclass(frozen=True)
class CrashRules:
    """Thresholds of a crash.

    Attributes:
        floor_speed: Highest speed at which touching the floor is a landing, not a crash [m/s].
        max_tilt: Largest roll or pitch before the vehicle counts as tipped over [rad].
    """

    floor_speed: float = 1.0
    max_tilt: float = math.radians(60.0)


def crash_reason(contacts: Sequence[Contact], state: VehicleState, rules: CrashRules) -> str | None:
    """Why the vehicle crashed, or ``None`` if it did not.

    Args:
        contacts: The vehicle's contacts with static geometry gathered over the control step's
            physics sub-steps (:meth:`uav_envs.world.World.contacts`).
        state: Its state after the step.
        rules: Thresholds.

    Returns:
        ``"collision <solid name>"``, ``"floor impact"``, ``"tipped over"`` or ``None``.
    """
    roll, pitch = float(state.euler[0]), float(state.euler[1])
    if abs(roll) > rules.max_tilt or abs(pitch) > rules.max_tilt:
        return "tipped over"
    floor = False
    for contact in contacts:
        if contact.kind in ("moving", "body"):
            continue
        if contact.kind != "floor":
            return f"collision {contact.other}"
        floor = True
    if floor:
        v = state.velocity
        if math.sqrt(float(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])) > rules.floor_speed:
            return "floor impact"
    return None
