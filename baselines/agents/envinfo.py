"""What an agent is told about its environment at construction: specs and the mission, never the state.

An agent factory receives the environment and reads from ``env.unwrapped`` only configuration
that a flight crew would know before take-off:

- ``equipment.name``: the airframe (``"quadrotor"`` or ``"coaxial"``, :mod:`uav_envs.vehicles.equipment`);
- ``dt``: the control period [s];
- ``suite.sensors["laser"]``: the laser's beam angles, mount and range (:mod:`uav_envs.sensors.laser`);
- ``suite.sensors["baro"].p0``: the barometer's floor pressure (taken before take-off, (6.22));
- ``plan``: the floor plan (wall lines and their directions: the mission's map);
- ``task``: the task object, for its goal point (hover), waypoint path (waypoints) and target
  speed (wall following), after ``reset``.

Nothing here reads the vehicle's state.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from baselines.agents.base import AgentError
from baselines.geometry import LaserGeometry


def unwrapped(env: Any) -> Any:
    """``env.unwrapped`` (or ``env`` itself for objects without wrappers)."""
    return getattr(env, "unwrapped", env)


def airframe_name(env: Any) -> str:
    """The airframe of an environment: ``"quadrotor"`` or ``"coaxial"``.

    Raises:
        AgentError: If the environment does not say.
    """
    base = unwrapped(env)
    equipment = getattr(base, "equipment", None)
    name = getattr(equipment, "name", None)
    if name not in ("quadrotor", "coaxial"):
        raise AgentError(f"cannot tell the airframe of {type(base).__name__} (no equipment.name)")
    return str(name)


def control_dt(env: Any) -> float:
    """Control period of the environment [s]."""
    base = unwrapped(env)
    dt = getattr(base, "dt", None)
    if dt is None:
        raise AgentError(f"{type(base).__name__} has no control period dt")
    return float(dt)


def sensor(env: Any, key: str) -> Any:
    """The environment's sensor behind observation ``key``.

    Raises:
        AgentError: If it carries none.
    """
    base = unwrapped(env)
    sensors = getattr(getattr(base, "suite", None), "sensors", {})
    if key not in sensors:
        raise AgentError(
            f"{type(base).__name__} has no {key!r} sensor (it has {sorted(sensors)}); this agent needs one"
        )
    return sensors[key]


def laser_geometry(env: Any) -> LaserGeometry:
    """Beam angles and mount of the environment's laser."""
    laser = sensor(env, "laser")
    return LaserGeometry(
        angles=np.asarray(laser.angles, dtype=np.float64),
        mount_rotation=np.asarray(laser.mount.rotation, dtype=np.float64),
        mount_position=np.asarray(laser.mount.position, dtype=np.float64),
        max_range=float(laser.max_range),
    )


def baro_p0(env: Any) -> float:
    """The barometer's floor pressure ``P0`` of (6.22) [Pa]."""
    return float(sensor(env, "baro").p0)


def noise_scale(env: Any) -> float:
    """The factor on every sensor's data-sheet noise the environment was made with (its ``noise``
    keyword: 1 nominal, 0 none); 1 for an environment that does not say."""
    scale = getattr(unwrapped(env), "noise_scale", 1.0)
    return float(scale) if isinstance(scale, int | float) and math.isfinite(scale) else 1.0


def task(env: Any) -> Any:
    """The environment's task object."""
    base = unwrapped(env)
    t = getattr(base, "task", None)
    if t is None:
        raise AgentError(f"{type(base).__name__} has no task")
    return t


def plan(env: Any) -> Any:
    """The environment's floor plan."""
    base = unwrapped(env)
    p = getattr(base, "plan", None)
    if p is None:
        raise AgentError(f"{type(base).__name__} has no floor plan")
    return p
