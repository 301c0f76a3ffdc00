"""The agents' sensor-only state estimates as observations.

:class:`CornerEstimatedState` (the corner-hover tasks) runs the estimator the sensor-only hover
agent flies with (:class:`baselines.estimation.wall_state.WallStateEstimator`: laser distances to
the corner's two known walls and the plan's faces along them, IMU heading corrected by the wall
directions, barometer height (6.22), Kalman-filtered velocities; thesis sections 4.6-4.7) and adds
its output to the observation as ``"estimate"``, shape ``(9,)``: NED position [m], NED velocity
[m/s], roll, pitch and corrected yaw [rad] (clipped to :data:`ESTIMATE_BOUNDS` and ``pi``, finite
bounds as the checkers ask). It never reads ``info["state"]``. It is the estimator of the agent
``quadrotor-hover-sensors`` or ``coaxial-hover-sensors`` built for the environment
(:func:`baselines.agents.registry.sensor_hover_agent`, one construction for both): the corner's
walls from the plan and the task's goal, the robust wall fixes (the dominant scan lines, gated by
their innovation; furniture, doors and corridors of a furnished corner mislead inlier-gate fits),
the laser geometry, the barometer's floor pressure, the tilt filter for a complementary-filter IMU
(the ArduIMU) and the thrust-tilt correction for the coaxial helicopter.

The estimate is only as good as what the laser sees: the coaxial's URG-04LX (240 deg, 4 m) sees
both walls only near the corner heading (:func:`corner_heading_of`), and a policy that turns the
second wall out of view leaves the position along its normal on the inertial prediction.

:class:`MapEstimatedState` (the Waypoints, WallFollow and Navigate tasks) runs the estimator the
sensor-only Navigate agents fly with
(:class:`~baselines.agents.navigate_sensors.MapStateEstimator`: the known-map localization of
section 9.2.1 on the episode's plan, fused into the IMU-driven Kalman filter of section 6.1.4
with the barometer's height; built from the agents' own setup,
:func:`baselines.agents.registry.navigate_estimator_setup`) and adds the same ``"estimate"`` entry
and ``"estimate_std"``, the filter's standard deviations of the position and velocity. The
estimator is the command wrappers' ``state="map"`` source
(:class:`~baselines.wrappers.velocity_command.EstimatedVelocityCommand`), one code path: it starts
at the task's nominal start point (:func:`map_start`), so a task must start within the
localizer's gates of it and fly at its height (:func:`check_map_task`).

:class:`OdometryEstimatedState` (any task, no map) adds the laser-odometry estimate the
sensor-only wall followers fly on (ICP scan matching fused into the chapter-6 Kalman filter), in
the episode's odometry frame, with the same two entries.

The estimators need the raw ``"laser"``, ``"imu"`` and ``"baro"`` entries, so these wrappers go
*inside* :class:`~baselines.wrappers.LaserFeatures` (which may drop the scan).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from baselines.agents import envinfo
from baselines.agents.hover import CornerHoverAgent
from baselines.agents.registry import sensor_hover_agent
from baselines.estimation.wall_state import WallStateEstimator
from uav_envs.frames import FloatArray

if TYPE_CHECKING:
    from baselines.agents.navigate_sensors import MapEstimatorConfig, MapStateEstimator

#: Bounds of the ``"estimate"`` entry: position [m] and velocity [m/s] per axis (angles: pi).
ESTIMATE_BOUNDS = (1000.0, 50.0)
#: Largest height difference between a task's start and the heights its path flies at [m] that
#: the known-map estimator accepts: its known map is the plan cut at the start's scan plane.
MAX_MAP_HEIGHT_CHANGE = 0.3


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
    if thrust_tilt is not None and not isinstance(thrust_tilt, bool | np.bool_):
        raise ValueError(f"{who}: thrust_tilt must be True, False or None, got {thrust_tilt!r}")
    plan, task = envinfo.plan(env), envinfo.task(env)
    name = getattr(task, "goal_name", None)
    if name not in getattr(plan, "goals", {}):
        raise ValueError(
            f"{who} needs a corner task whose goal is in the plan; {type(task).__name__} names goal {name!r}"
        )
    return sensor_hover_agent(env, thrust_tilt=thrust_tilt)


def _sensor_entries(space: spaces.Space[Any], who: str) -> dict[str, spaces.Space[Any]]:
    """The entries of a ``Dict`` observation space that has the estimators' sensors, else ``ValueError``."""
    needed = {"laser", "imu", "baro"}
    if not (isinstance(space, spaces.Dict) and needed <= set(space.spaces)):
        got = sorted(space.spaces) if isinstance(space, spaces.Dict) else space
        raise ValueError(f"{who} needs Dict observations with {sorted(needed)}, got {got}")
    return dict(space.spaces)


class _EstimatedState(gymnasium.Wrapper[Any, Any, Any, Any], gymnasium.utils.RecordConstructorArgs):
    """Shared part of the estimate wrappers: the ``"estimate"`` (and ``"estimate_std"``) entries.

    A subclass records its constructor arguments, calls :meth:`_add_spaces` and provides
    :meth:`_update` (each step: fuse the sample) and :meth:`_reset_estimator` (at reset, before the
    first sample is fused; or overrides :meth:`_restart`). Both return the estimate's 9 values
    (position [m], velocity [m/s], roll, pitch, yaw [rad]) and the variances of the position and
    velocity, ``(6,)`` (``None`` for no ``"estimate_std"``).
    """

    _high: np.ndarray[Any, np.dtype[np.float32]]

    def _add_spaces(self, entries: dict[str, spaces.Space[Any]], with_std: bool) -> None:
        high = np.repeat(np.array([*ESTIMATE_BOUNDS, np.pi], np.float32), 3)  # position, velocity, angles
        entries["estimate"] = spaces.Box(-high, high, dtype=np.float32)
        if with_std:
            entries["estimate_std"] = spaces.Box(0.0, high[:6], dtype=np.float32)
        self.observation_space = spaces.Dict(entries)
        self._high = high

    def _restart(
        self, obs: dict[str, Any], info: dict[str, Any], seed: int | None
    ) -> tuple[FloatArray, FloatArray | None]:
        self._reset_estimator(seed)
        return self._update(obs, info)

    def _reset_estimator(self, seed: int | None) -> None:
        raise NotImplementedError

    def _update(self, obs: dict[str, Any], info: dict[str, Any]) -> tuple[FloatArray, FloatArray | None]:
        raise NotImplementedError

    def _add(self, obs: dict[str, Any], estimate: tuple[FloatArray, FloatArray | None]) -> dict[str, Any]:
        values, variances = estimate
        high = self._high
        out = dict(obs)
        out["estimate"] = np.minimum(np.maximum(values, -high), high).astype(np.float32)
        if variances is not None:
            std = np.sqrt(np.maximum(variances, 0.0))
            out["estimate_std"] = np.minimum(std, high[:6]).astype(np.float32)
        return out

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the environment and the estimator; fuse the first sample."""
        obs, info = self.env.reset(seed=seed, options=options)
        return self._add(obs, self._restart(obs, info, seed)), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the environment and fuse its observation."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._add(obs, self._update(obs, info)), reward, terminated, truncated, info


class CornerEstimatedState(_EstimatedState):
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
        entries = _sensor_entries(env.observation_space, "CornerEstimatedState")
        self.estimator = corner_estimator(env, thrust_tilt, who="CornerEstimatedState")
        self._add_spaces(entries, with_std=False)

    def _reset_estimator(self, seed: int | None) -> None:
        self.estimator.reset()

    def _update(self, obs: dict[str, Any], info: dict[str, Any]) -> tuple[FloatArray, FloatArray | None]:
        est = self.estimator.update(obs, info)
        return np.concatenate([est.position, est.velocity, est.euler]), None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the environment and the estimator; the first estimate is from the first sample."""
        return super().reset(seed=seed, options=options)


def map_start(env: gymnasium.Env[Any, Any], who: str = "the known-map estimator") -> tuple[Any, FloatArray]:
    """The floor plan and the task's nominal start point, where the known-map estimator begins.

    The start the task perturbs: its named start (``start_name``: Hover, WallFollow, SAFMC and
    Waypoints with a start), else the first point of its waypoint path (Waypoints), else the
    plan's first start (Navigate, which perturbs the heading only). Read after the environment's
    ``reset`` (the Navigate tasks draw a new plan there).

    Returns:
        The plan (:class:`uav_envs.maps.FloorPlan`) and the start, NED ``(x, y, z)`` [m], shape ``(3,)``.

    Raises:
        ValueError: If the plan has no such start (or none at all).
    """
    plan, task = envinfo.plan(env), envinfo.task(env)
    name = getattr(task, "start_name", None)
    path = getattr(task, "path_name", None)
    if name is None and path is not None and path in getattr(plan, "waypoints", {}):
        x, y, h = np.asarray(plan.waypoints[path], dtype=np.float64)[0]
        return plan, np.array([x, y, -h])
    if not getattr(plan, "starts", None):
        raise ValueError(f"{who} needs a plan with a start; {plan.name!r} has none")
    try:
        pose = plan.start(name)
    except KeyError as exc:
        raise ValueError(f"{who}: {exc.args[0]}") from None
    return plan, np.asarray(pose.ned, dtype=np.float64)


def check_map_task(
    env: gymnasium.Env[Any, Any],
    who: str = "the known-map estimator",
    config: MapEstimatorConfig | None = None,
) -> None:
    """Refuse a task the known-map estimator would start lost on, naming why.

    The estimator starts at :func:`map_start` with the plan's map cut at that point's scan plane
    and pairs the first scans' lines with the known walls within the localizer's ``wall_gate``
    (0.3 m). So the task's perturbed start must lie within that gate of it (a square
    perturbation of ``start_position_noise`` per axis reaches ``sqrt(2)`` times it: Hover's 0.5 m
    is refused, Waypoints' and WallFollow's 0.2 m are not), and its path must fly within
    :data:`MAX_MAP_HEIGHT_CHANGE` of the start's height (SAFMC takes off from the floor and flies
    at 1.5 m through the windows of its walls: refused).

    Args:
        env: An environment of the suite with a floor plan and a task.
        who: Name for the error message.
        config: The estimator's settings (``None``: the Navigate agent's, whose localizer gates count).

    Raises:
        ValueError: For such a task (the message names the task, the figures and the limit).
    """
    from baselines.agents.registry import navigate_estimator_setup

    gate = float((config or navigate_estimator_setup(env).config).localizer.wall_gate)
    task = envinfo.task(env)
    kind = type(task).__name__
    noise = float(getattr(task, "start_position_noise", 0.0) or 0.0)
    if math.sqrt(2.0) * noise > gate:
        raise ValueError(
            f"{who}: {kind} perturbs its start by up to {math.sqrt(2.0) * noise:.2f} m horizontally "
            f"(start_position_noise {noise} m per axis), farther than the known-map localizer's wall gate "
            f"({gate} m) from the start the estimator begins at; the estimate would start lost"
            + (" (the corner tasks have CornerEstimatedState)" if kind == "HoverTask" else "")
        )
    plan, start = map_start(env, who)
    path = getattr(task, "path_name", None)
    if path is not None and path in getattr(plan, "waypoints", {}):
        heights = np.asarray(plan.waypoints[path], dtype=np.float64)[:, 2]
        change = float(np.max(np.abs(heights + start[2])))
        if change > MAX_MAP_HEIGHT_CHANGE:
            raise ValueError(
                f"{who}: {kind} starts at height {-start[2]:.2f} m and its path {path!r} flies up to "
                f"{change:.2f} m above or below it; the known map is the plan cut at the start's "
                f"height, so the task must fly within {MAX_MAP_HEIGHT_CHANGE} m of it"
            )


def map_state_estimator(
    env: gymnasium.Env[Any, Any],
    config: MapEstimatorConfig | None = None,
    who: str = "the known-map estimator",
) -> MapStateEstimator:
    """The sensor-only Navigate agents' estimator on the environment's current plan, at the task's start.

    Built from the setup the agent ``<airframe>-navigate-sensors`` is built from
    (:func:`baselines.agents.registry.navigate_estimator_setup`: control period, laser geometry,
    barometer floor pressure, tilt filter, settings), on the plan's map at the scan plane of
    :func:`map_start`'s point and reset there; on the Navigate tasks that is the plan's first
    start, as :func:`baselines.agents.navigate_sensors.map_estimator` and the agent build it.
    Call it after the environment's ``reset``.

    Raises:
        ValueError: For a task :func:`check_map_task` refuses, or an environment without a laser,
            a barometer or a plan with the start.
    """
    from baselines.agents.registry import navigate_estimator_setup

    setup = navigate_estimator_setup(env, config)
    check_map_task(env, who, setup.config)
    plan, start = map_start(env, who)
    return setup.build(plan, start, -float(start[2]))


class MapEstimatedState(_EstimatedState):
    """Observation: adds the known-map estimate ``"estimate"`` ``(9,)`` and its ``"estimate_std"`` ``(6,)``.

    The estimator of the sensor-only Navigate agents
    (:class:`~baselines.agents.navigate_sensors.MapStateEstimator`, built by
    :func:`map_state_estimator`; the one the command wrappers' ``state="map"`` source runs), rebuilt
    on the plan at every reset and fed the sensor entries of each observation and a
    :class:`~baselines.agents.base.SensorInfoView` of ``info`` (never ``info["state"]``):

    - ``"estimate"``, float32: NED position ``(x, y, z)`` [m], NED velocity ``(v_n, v_e, v_d)``
      [m/s], roll, pitch and yaw [rad] (the IMU's roll and pitch, re-filtered for the coaxial's
      ArduIMU; the IMU's yaw plus the offset the localizer's headings pull, wrapped to +-pi),
      clipped to +-1000 m, +-50 m/s and +-pi, the layout of :class:`CornerEstimatedState`;
    - ``"estimate_std"``, float32: the Kalman filter's standard deviations of the same position
      [m] and velocity [m/s], NED, the square roots of its covariance's diagonal (clipped to
      1000 m and 50 m/s). The heading has none: the estimator keeps no heading variance.

    Args:
        env: A Waypoints, WallFollow or Navigate environment with ``laser``, ``imu`` and ``baro``.

    Raises:
        ValueError: If the observation lacks those entries, or the task starts farther from its
            nominal start than the localizer's gates or flies off its start's height
            (:func:`check_map_task`: Hover and SAFMC are refused).

    >>> import gymnasium, numpy as np, uav_envs
    >>> env = MapEstimatedState(gymnasium.make("uav_envs/QuadWaypoints-v0"))
    >>> obs, info = env.reset(seed=0)
    >>> obs["estimate"].shape, obs["estimate_std"].shape
    ((9,), (6,))
    >>> bool(np.linalg.norm(obs["estimate"][:2] - info["state"]["position"][:2]) < 0.3)
    True
    """

    def __init__(self, env: gymnasium.Env[Any, Any]) -> None:
        from baselines.wrappers.velocity_command import _MapState

        gymnasium.utils.RecordConstructorArgs.__init__(self)
        gymnasium.Wrapper.__init__(self, env)
        #: The state source (:class:`~baselines.wrappers.velocity_command._MapState`).
        self.source = _MapState(env, "MapEstimatedState")
        self._add_spaces(dict(env.observation_space.spaces), with_std=True)  # type: ignore[attr-defined]

    @property
    def estimator(self) -> MapStateEstimator | None:
        """The episode's estimator (``None`` before the first reset)."""
        return self.source.estimator

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the environment and build the estimator on its plan; fuse the first sample."""
        return super().reset(seed=seed, options=options)

    def _restart(
        self, obs: dict[str, Any], info: dict[str, Any], seed: int | None
    ) -> tuple[FloatArray, FloatArray | None]:
        self.source.reset(obs, info)
        return self._last()

    def _update(self, obs: dict[str, Any], info: dict[str, Any]) -> tuple[FloatArray, FloatArray | None]:
        self.source.update(obs, info)
        return self._last()

    def _last(self) -> tuple[FloatArray, FloatArray]:
        est = self.source.last
        assert est is not None
        return np.concatenate([est.position, est.velocity, est.euler]), np.diagonal(est.covariance)


class OdometryEstimatedState(_EstimatedState):
    """Observation: the sensor-only wall followers' laser-odometry estimate, for tasks without a map.

    The estimate the agents ``quadrotor-wallfollow-sensors`` and ``coaxial-wallfollow-sensors``
    fly on (:class:`baselines.agents.wall_follow.WallFollowAgent`, built by
    :func:`~baselines.agents.wall_follow.make_wall_follower` for the environment): each scan
    levelled and registered by the point-to-line ICP of chapter 6 against a keyframe, the match
    fused along the directions the scene constrains into the IMU-driven Kalman filter of
    (6.23)-(6.31), the barometer's height (6.22), the heading integrated from the gyros (4.2) and
    corrected by the scan matches' turns, the tilt filter and thrust-tilt correction for the
    coaxial's ArduIMU. No map is used, so the
    frame is the *odometry frame* of the episode: origin at the start's horizontal position, ``x``
    along the start heading, ``y`` to its right, ``z`` down from the floor (the barometer's
    height). The estimator's part of the agent's step runs each control step
    (:meth:`~baselines.agents.wall_follow.WallFollowAgent.update_estimate`: the guidance and the
    stick law, which the estimate does not depend on, are left out), fed the sensor entries and a
    :class:`~baselines.agents.base.SensorInfoView` of ``info`` (never ``info["state"]``):

    - ``"estimate"``, float32 ``(9,)``: position [m] and velocity [m/s] in the odometry frame, roll,
      pitch [rad] as the agent flies them (tilt-filtered and corrected on the coaxial) and the
      heading from the start heading [rad], wrapped to +-pi; clipped as :class:`CornerEstimatedState`'s;
    - ``"estimate_std"``, float32 ``(6,)``: the filter's standard deviations of that position [m]
      and velocity [m/s] (the square roots of its covariance's diagonal). The horizontal position's
      grows without bound along what the scans do not constrain (dead reckoning).

    Args:
        env: An environment of the suite with ``laser``, ``imu`` and ``baro``.

    Raises:
        ValueError: If the observation lacks those entries.

    >>> import gymnasium, numpy as np, uav_envs
    >>> env = OdometryEstimatedState(gymnasium.make("uav_envs/QuadWallFollow-v0"))
    >>> obs, info = env.reset(seed=0)
    >>> obs["estimate"][:2].tolist()  # the start is the odometry frame's origin
    [0.0, 0.0]
    >>> bool(abs(obs["estimate"][8]) < 0.01)  # and its heading the frame's x axis [rad]
    True
    """

    def __init__(self, env: gymnasium.Env[Any, Any]) -> None:
        from baselines.agents.wall_follow import make_wall_follower

        gymnasium.utils.RecordConstructorArgs.__init__(self)
        gymnasium.Wrapper.__init__(self, env)
        entries = _sensor_entries(env.observation_space, "OdometryEstimatedState")
        #: The wall follower whose estimator runs (:class:`~baselines.agents.wall_follow.WallFollowAgent`).
        # The held height only sets the agent's reference (a Waypoints path gives it none).
        self.agent = make_wall_follower(env, height=1.0)
        self._add_spaces(entries, with_std=True)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the environment and the estimator; the odometry frame starts here."""
        return super().reset(seed=seed, options=options)

    def _reset_estimator(self, seed: int | None) -> None:
        self.agent.reset(seed)

    def _update(self, obs: dict[str, Any], info: dict[str, Any]) -> tuple[FloatArray, FloatArray | None]:
        from baselines.agents.base import SENSOR_OBS_KEYS, SensorInfoView

        agent = self.agent
        corr = agent.update_estimate(
            {k: v for k, v in obs.items() if k in SENSOR_OBS_KEYS},
            SensorInfoView(info, "OdometryEstimatedState"),
        )
        kf = agent.kf
        if agent.tilt is not None and agent.tilt.tilt is not None:
            roll, pitch = float(agent.tilt.tilt[0]), float(agent.tilt.tilt[1])
        else:
            roll, pitch = (float(a) for a in np.asarray(obs["imu"], dtype=np.float64)[6:8])
        angles = [roll + float(corr[0]), pitch + float(corr[1]), float(agent.yaw)]
        return np.concatenate([kf.position, kf.velocity, angles]), np.diagonal(kf.P)[:6]
