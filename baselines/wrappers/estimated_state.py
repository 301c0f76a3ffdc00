"""The agents' sensor-only state estimate as an observation, for the corner-hover tasks.

:class:`CornerEstimatedState` runs the estimator the sensor-only hover agent flies with
(:class:`baselines.estimation.wall_state.WallStateEstimator`: laser distances to the corner's two
known walls and the plan's faces along them, IMU heading corrected by the wall directions,
barometer height (6.22), Kalman-filtered velocities; thesis sections 4.6-4.7) and adds its output
to the observation as ``"estimate"``, shape ``(9,)``: NED position [m], NED velocity [m/s], roll,
pitch and corrected yaw [rad] (clipped to :data:`ESTIMATE_BOUNDS` and ``pi``, finite bounds as the
checkers ask). It never reads ``info["state"]``. It is the estimator of the agent
``quadrotor-hover-sensors`` or ``coaxial-hover-sensors`` built for the environment
(:func:`baselines.agents.registry.sensor_hover_agent`, one construction for both): the corner's
walls from the plan and the task's goal, the robust wall fixes (the dominant scan lines, gated by
their innovation; furniture, doors and corridors of a furnished corner mislead inlier-gate fits),
the laser geometry, the barometer's floor pressure, the tilt filter for a complementary-filter IMU
(the ArduIMU) and the thrust-tilt correction for the coaxial helicopter.

The estimate is only as good as what the laser sees: the coaxial's URG-04LX (240 deg, 4 m) sees
both walls only near the corner heading (:func:`corner_heading_of`), and a policy that turns the
second wall out of view leaves the position along its normal on the inertial prediction.

The estimator needs the raw ``"laser"``, ``"imu"`` and ``"baro"`` entries, so this wrapper goes
*inside* :class:`~baselines.wrappers.LaserFeatures` (which may drop the scan).
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from baselines.agents import envinfo
from baselines.agents.hover import CornerHoverAgent
from baselines.agents.registry import sensor_hover_agent
from baselines.estimation.wall_state import WallStateEstimator

#: Bounds of the ``"estimate"`` entry: position [m] and velocity [m/s] per axis (angles: pi).
ESTIMATE_BOUNDS = (1000.0, 50.0)


def corner_estimator(
    env: gymnasium.Env[Any, Any], thrust_tilt: bool | None = None, who: str = "the corner estimator"
) -> WallStateEstimator:
    """The sensor-only hover agents' estimator, configured from an environment's mission only.

    It is the estimator of the agent ``quadrotor-hover-sensors`` or ``coaxial-hover-sensors``
    built for the environment (:func:`baselines.agents.registry.sensor_hover_agent`, the one
    construction): the corner's two walls from the plan and the task's goal, the plan's faces along
    them as landmarks, the robust wall fixes (dominant scan lines, innovation gate), the laser
    geometry, the barometer's floor pressure (6.22), the tilt filter for a complementary-filter IMU
    (the ArduIMU) and, for the coaxial helicopter, the thrust-tilt correction.

    Args:
        env: A corner-hover environment (``QuadHover-v0``, ``CoaxialHover-v0``).
        thrust_tilt: Correct roll and pitch through the thrust direction (``None``: on for the coaxial).
        who: Name for the error message.

    Raises:
        ValueError: If its task names no goal of its plan (not a corner task).
    """
    return _corner_agent(env, thrust_tilt, who).estimator


def corner_heading_of(env: gymnasium.Env[Any, Any], who: str = "the corner estimator") -> float:
    """The heading the corner estimator needs: one wall ahead, the other on the left (section 4.7) [rad].

    The heading the ``*-hover-sensors`` agents hold (:func:`baselines.agents.hover.corner_heading`).
    A laser with less than a full turn of view (the coaxial's URG-04LX, 240 deg) sees both walls
    only near it; from the hover start (heading 0 +-0.3 rad, the corner heading -pi/2 on the
    packaged corner) the wall behind is out of view and the position along its normal unobserved.

    Raises:
        ValueError: If its task names no goal of its plan (not a corner task).
    """
    return float(_corner_agent(env, None, who).yaw_ref)


def _corner_agent(env: gymnasium.Env[Any, Any], thrust_tilt: bool | None, who: str) -> CornerHoverAgent:
    plan, task = envinfo.plan(env), envinfo.task(env)
    name = getattr(task, "goal_name", None)
    if name not in getattr(plan, "goals", {}):
        raise ValueError(
            f"{who} needs a corner task whose goal is in the plan; {type(task).__name__} names goal {name!r}"
        )
    return sensor_hover_agent(env, thrust_tilt=thrust_tilt)


class CornerEstimatedState(gymnasium.Wrapper[Any, Any, Any, Any], gymnasium.utils.RecordConstructorArgs):
    """Observation: adds the sensor-only estimate ``"estimate"`` ``(9,)`` of the corner-hover estimator.

    Args:
        env: A corner-hover environment (``QuadHover-v0``, ``CoaxialHover-v0``) with a laser.
        thrust_tilt: Correct roll and pitch through the thrust direction (``None``: on for the
            coaxial helicopter, as the sensor-only agent does).

    Raises:
        ValueError: If the environment has no ``Dict`` observation with ``laser``, ``imu`` and
            ``baro``, or its task names no goal of its plan (not a corner task).

    >>> import gymnasium, numpy as np, uav_envs
    >>> env = CornerEstimatedState(gymnasium.make("uav_envs/QuadHover-v0"))
    >>> obs, info = env.reset(seed=0)
    >>> obs["estimate"].shape
    (9,)
    >>> bool(np.isfinite(obs["estimate"]).all())
    True
    """

    def __init__(self, env: gymnasium.Env[Any, Any], thrust_tilt: bool | None = None) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(self, thrust_tilt=thrust_tilt)
        gymnasium.Wrapper.__init__(self, env)
        space = env.observation_space
        needed = {"laser", "imu", "baro"}
        if not (isinstance(space, spaces.Dict) and needed <= set(space.spaces)):
            got = sorted(space.spaces) if isinstance(space, spaces.Dict) else space
            raise ValueError(f"CornerEstimatedState needs Dict observations with {sorted(needed)}, got {got}")
        self.estimator = corner_estimator(env, thrust_tilt, who="CornerEstimatedState")
        entries = dict(space.spaces)
        high = np.repeat(np.array([*ESTIMATE_BOUNDS, np.pi], np.float32), 3)  # position, velocity, angles
        entries["estimate"] = spaces.Box(-high, high, dtype=np.float32)
        self.observation_space = spaces.Dict(entries)

    def _add(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        est = self.estimator.update(obs, info)
        out = dict(obs)
        space = self.observation_space["estimate"]  # type: ignore[index]
        values = np.concatenate([est.position, est.velocity, est.euler])
        out["estimate"] = np.clip(values, space.low, space.high).astype(np.float32)
        return out

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the environment and the estimator; the first estimate is from the first sample."""
        obs, info = self.env.reset(seed=seed, options=options)
        self.estimator.reset()
        return self._add(obs, info), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the environment and fuse its observation."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._add(obs, info), reward, terminated, truncated, info
