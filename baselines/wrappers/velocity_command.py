"""Velocity and position commands for learned policies, flown by the thesis's outer loops.

A policy that outputs sticks must learn attitude and height control before it can learn to
navigate. These action wrappers let it output what the thesis's navigation layer gives its
controllers instead, and close the loop below with the classical stack at the control rate:

- :class:`OracleVelocityCommand`: the action is a velocity reference ``(v_x, v_y, v_z)`` [m/s] and
  a yaw rate [rad/s], in NED or in the heading frame;
- :class:`OraclePositionCommand`: the action is a position offset ``(dx, dy, dz)`` [m] from the
  vehicle and a heading offset [rad] (a waypoint relative to where the vehicle is).

Both are turned into sticks by :class:`baselines.control.stick.StickController`, the path the
oracle agents take (:mod:`baselines.agents.waypoints`, :mod:`baselines.agents.hover`): for the
quadrotor the RPT outer loop with integral (5.9)-(5.13) and the command generator (5.14) onto the
stabilised vehicle's sticks (5.1)-(5.4); for the coaxial helicopter the RPT outer loops in body
axes (4.58)-(4.63), the command generator (4.64) and the observer-based inner loop of section 4.5.

State source. Closing the loop needs the vehicle's position, velocity, attitude and body rates.
The ``Oracle`` wrappers read them from the ground truth ``info["state"]``: cheap and exact, which
separates what the policy learns from the estimation error; a policy trained on them is not a
sensor-only policy. :class:`EstimatedVelocityCommand` and :class:`EstimatedPositionCommand`
close the loop on a sensor-only estimate instead. With ``state="corner"`` it is the estimate of
the corner-hover agents (:func:`baselines.wrappers.estimated_state.corner_estimator`, the
estimator of ``*-hover-sensors``: robust laser fixes on the corner's two known walls and the plan's
faces along them, IMU, barometer (6.22), Kalman-filtered velocities; sections 4.6-4.7), and the
episode starts with a turn to the agents' corner heading (one wall ahead, the other on the left,
section 4.7; the commanded yaw rate moves that goal, the turn at most ``max_yaw_lead`` ahead of the
heading), where the laser sees both walls: from the hover start the coaxial's 240 deg laser has
the second wall behind it. Either sees only the sensor entries of the observation and the timing
keys of ``info`` (:class:`~baselines.agents.base.SensorInfoView`). That estimator needs the known
walls of a corner task, so that source is for ``QuadHover-v0`` and ``CoaxialHover-v0``. With
``state="map"`` it is the estimate of the sensor-only Navigate agents
(:class:`baselines.agents.navigate_sensors.MapStateEstimator`: the known-map localization of
section 9.2.1 on the episode's plan, fused with the IMU in the Kalman filter of section 6.1.4, the
barometer for the height), the estimator ``*-navigate-sensors`` flies, built from that agent's
setup (:func:`baselines.agents.registry.navigate_estimator_setup`: its settings and equipment),
rebuilt on the plan at every reset and started at the task's nominal start
(:func:`baselines.wrappers.estimated_state.map_start`: the plan's first start on Navigate, the
first waypoint on Waypoints, the named start on WallFollow); it is for tasks that start within
the localizer's gates of it (Navigate: exactly; Waypoints and WallFollow: within 0.28 m) and fly at
its height. Tasks whose start is perturbed further (Hover, 0.71 m) or that fly off it (SAFMC, from
the floor to 1.5 m) would start lost and are refused
(:func:`baselines.wrappers.estimated_state.check_map_task`).

Velocity tracking. The RPT laws track a position, velocity and acceleration reference; a pure
velocity command is given to them as a "carrot": the position reference starts at the vehicle and
moves with the commanded velocity, ``p_r <- p_r + v_c dt``, with ``v_r = v_c`` as feed-forward,
so that the integral action of (5.9) removes the steady velocity error. The carrot is kept within
``max_lead`` [m] of the vehicle (so that a blocked vehicle does not wind up a large position error),
and the heading reference within ``max_yaw_lead`` [rad] of the heading. A zero command therefore
holds the position where the command became zero (and, after the start turn of
``state="corner"``, the heading).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Literal, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from baselines.agents.base import SENSOR_OBS_KEYS, SensorInfoView
from baselines.agents.envinfo import airframe_name, control_dt
from baselines.control.stick import CONTROLLER_KINDS, StickController, heading_rotation
from baselines.geometry import wrap_angle
from uav_envs.frames import FloatArray

#: Frames an action can be given in.
CommandFrame = Literal["ned", "heading"]
FRAMES: tuple[str, ...] = ("ned", "heading")
#: Heading error at which the position command's start turn ends [rad].
_TURN_REACHED = math.radians(3.0)
#: Where the command wrappers take the state from: the ground truth, the corner estimator, or the
#: known-map localization estimator.
StateName = Literal["oracle", "corner", "map"]
STATES: tuple[str, ...] = ("oracle", "corner", "map")


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a positive finite number, got {type(value).__name__} {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return v


def _state(info: Mapping[str, Any], who: str) -> Mapping[str, Any]:
    st = info.get("state")
    if not isinstance(st, Mapping) or not all(
        k in st for k in ("position", "velocity", "euler", "body_rates")
    ):
        raise KeyError(
            f"{who} reads the ground truth info['state'] (position, velocity, euler, body_rates); "
            f"the environment's info has keys {sorted(info)}"
        )
    return st


class _TrueState:
    """The state source of the ``Oracle`` wrappers: ``info["state"]``."""

    def __init__(self, who: str) -> None:
        self.who = who

    def start_heading(self) -> float | None:
        """No heading to turn to at the start: a zero command holds the start heading."""
        return None

    def reset(self, obs: Any, info: Mapping[str, Any]) -> Mapping[str, Any]:
        return _state(info, self.who)

    def update(self, obs: Any, info: Mapping[str, Any]) -> Mapping[str, Any]:
        return _state(info, self.who)


class _CornerState:
    """The sensor-only state source: the corner-hover estimator on the sensor entries alone.

    The estimator is the ``*-hover-sensors`` agents' (robust wall fixes on the corner's walls and
    the plan's faces along them). The command starts with a turn to the corner heading
    (:attr:`heading`, the agents' heading: one wall ahead, the other on the left), where the laser
    sees both walls; from the start heading the coaxial's 240 deg laser has the second wall behind
    it and the estimate drifts along that wall's normal.
    """

    def __init__(self, env: gymnasium.Env[Any, Any], who: str) -> None:
        from baselines.wrappers.estimated_state import corner_estimator, corner_heading_of

        space = env.observation_space
        needed = {"laser", "imu", "baro"}
        if not (isinstance(space, spaces.Dict) and needed <= set(space.spaces)):
            got = sorted(space.spaces) if isinstance(space, spaces.Dict) else space
            raise ValueError(f"{who} needs Dict observations with {sorted(needed)}, got {got}")
        self.who = who
        self.estimator = corner_estimator(env, who=who)
        #: Heading the command turns to at the start [rad] (``None``: none, hold the start heading).
        self.heading: float | None = corner_heading_of(env, who=who)

    def start_heading(self) -> float | None:
        """The corner heading [rad], turned to at the start of an episode."""
        return self.heading

    def reset(self, obs: Any, info: Mapping[str, Any]) -> Mapping[str, Any]:
        self.estimator.reset()
        return self.update(obs, info)

    def update(self, obs: Any, info: Mapping[str, Any]) -> Mapping[str, Any]:
        sensors = {k: v for k, v in obs.items() if k in SENSOR_OBS_KEYS}
        est = self.estimator.update(sensors, SensorInfoView(info, self.who))
        return {
            "position": est.position,
            "velocity": est.velocity,
            "euler": est.euler,
            "body_rates": est.body_rates,
        }


class _MapState:
    """The sensor-only state source on the known plan: known-map localization, IMU and barometer.

    The estimator of the sensor-only Navigate agent of the airframe
    (:class:`~baselines.agents.navigate_sensors.MapStateEstimator`, section 9.2.1 with the filter
    of section 6.1.4, built by :func:`~baselines.wrappers.estimated_state.map_state_estimator`
    from the agent's own setup: its settings,
    :data:`~baselines.agents.navigate_sensors.NAVIGATE_RATE_STATE_CONFIG` for the coaxial's ArduIMU),
    rebuilt on the environment's plan at every reset (the Navigate tasks draw a new one) and started
    at the task's nominal start (:func:`~baselines.wrappers.estimated_state.map_start`: the plan's
    first start on Navigate), with the IMU's heading. A task that starts farther from it than the
    localizer's gates, or flies off its height, is refused
    (:func:`~baselines.wrappers.estimated_state.check_map_task`).
    :class:`~baselines.wrappers.estimated_state.MapEstimatedState` observes the same source.
    """

    def __init__(self, env: gymnasium.Env[Any, Any], who: str) -> None:
        from baselines.wrappers.estimated_state import check_map_task, map_state_estimator

        space = env.observation_space
        needed = {"laser", "imu", "baro"}
        if not (isinstance(space, spaces.Dict) and needed <= set(space.spaces)):
            got = sorted(space.spaces) if isinstance(space, spaces.Dict) else space
            raise ValueError(f"{who} needs Dict observations with {sorted(needed)}, got {got}")
        check_map_task(env, who)
        self.who = who
        self.env = env
        #: Builds the episode's estimator from the environment (after its reset).
        self.build = map_state_estimator
        self.estimator: Any = None
        #: The last estimate (:class:`~baselines.agents.navigate_sensors.MapEstimate`), with its covariance.
        self.last: Any = None

    def start_heading(self) -> float | None:
        """No heading to turn to at the start: a zero command holds the start heading."""
        return None

    def reset(self, obs: Any, info: Mapping[str, Any]) -> Mapping[str, Any]:
        self.estimator = self.build(self.env)
        return self.update(obs, info)

    def update(self, obs: Any, info: Mapping[str, Any]) -> Mapping[str, Any]:
        sensors = {k: v for k, v in obs.items() if k in SENSOR_OBS_KEYS}
        est = self.estimator.update(sensors, SensorInfoView(info, self.who))
        self.last = est
        return {
            "position": est.position,
            "velocity": est.velocity,
            "euler": est.euler,
            "body_rates": est.body_rates,
        }


class _OracleCommand(gymnasium.Wrapper[Any, Any, Any, Any], gymnasium.utils.RecordConstructorArgs):
    """Shared by the command wrappers: limits, frame, controller, the state source and its last state."""

    def __init__(
        self,
        env: gymnasium.Env[Any, Any],
        scale: FloatArray,
        frame: CommandFrame,
        controller: str,
        state: StateName = "oracle",
    ) -> None:
        super().__init__(env)
        if state not in STATES:
            raise ValueError(f"state must be one of {STATES}, got {state!r}")
        if frame not in FRAMES:
            raise ValueError(f"frame must be one of {FRAMES}, got {frame!r}")
        if controller not in CONTROLLER_KINDS:
            raise ValueError(f"controller must be one of {CONTROLLER_KINDS}, got {controller!r}")
        inner = env.action_space
        if not (isinstance(inner, spaces.Box) and inner.shape == (4,)):
            raise ValueError(f"the environment's action space must be the four sticks Box(4,), got {inner}")
        self.airframe = airframe_name(env)
        self.dt = control_dt(env)
        self.frame: CommandFrame = frame
        self.controller_kind = controller
        #: Physical value of an action of ``+1`` per component, shape ``(4,)``.
        self.scale = np.asarray(scale, dtype=np.float64)
        self.controller = StickController(self.airframe, self.dt, controller)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        #: ``"oracle"`` (``info["state"]``), ``"corner"`` (the sensor-only corner estimator) or
        #: ``"map"`` (the sensor-only known-map localization estimator).
        self.state_source: StateName = state
        who = type(self).__name__
        self._source: _TrueState | _CornerState | _MapState
        if state == "oracle":
            self._source = _TrueState(who)
        elif state == "corner":
            self._source = _CornerState(env, who)
        else:
            self._source = _MapState(env, who)
        self._state: Mapping[str, Any] | None = None
        #: Heading the episode's start turn goes to [rad] (the corner heading with
        #: ``state="corner"``), ``None`` once reached or without one.
        self.heading_goal: float | None = None
        #: Sticks sent to the environment at the last step, shape ``(4,)``.
        self.last_sticks: FloatArray = np.zeros(4)

    def _command(self, action: Any) -> FloatArray:
        try:
            if isinstance(action, str | bytes):
                raise TypeError("text")
            a = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError, OverflowError):
            raise ValueError(
                f"{type(self).__name__}: action must be 4 finite numbers, got {action!r}"
            ) from None
        if a.shape != (4,) or not np.isfinite(a).all():
            raise ValueError(f"{type(self).__name__}: action must be 4 finite numbers, got {action!r}")
        return np.minimum(np.maximum(a, -1.0), 1.0) * self.scale  # np.clip, without its overhead

    def _to_ned(self, xy: FloatArray, yaw: float) -> FloatArray:
        """Horizontal vector from the action frame to NED."""
        return xy if self.frame == "ned" else heading_rotation(yaw).T @ xy

    def _on_reset(self, state: Mapping[str, Any]) -> None:
        raise NotImplementedError

    def _references(self, cmd: FloatArray, state: Mapping[str, Any]) -> tuple[FloatArray, FloatArray, float]:
        raise NotImplementedError

    def begin(self, obs: Any, info: Mapping[str, Any]) -> None:
        """Start an episode on its first observation: the state source, the controller, the references.

        :meth:`reset` calls it; a replay of a trained policy on the raw environment
        (:class:`baselines.agents.sb3.SB3Agent`) calls it with the raw reset observation.
        """
        self._state = self._source.reset(obs, info)
        self.controller.reset()
        self.heading_goal = self._source.start_heading()
        self._on_reset(self._state)

    def _start_turn(self, yaw: float, turn: float, lead: float, reached: float) -> float | None:
        """The heading reference of the start turn [rad], or ``None`` when there is none (any more).

        The goal moves by ``turn`` [rad] (the command's part); the reference is the goal, at most
        ``lead`` from the heading ``yaw``; the turn ends once the goal is within ``reached``.
        """
        if self.heading_goal is None:
            return None
        self.heading_goal = wrap_angle(self.heading_goal + turn)
        e = wrap_angle(self.heading_goal - yaw)
        if abs(e) <= reached:
            self.heading_goal = None
        return wrap_angle(yaw + min(max(e, -lead), lead))

    def observe(self, obs: Any, info: Mapping[str, Any]) -> None:
        """Update the state source with one step's observation and ``info`` (after the step)."""
        self._state = self._source.update(obs, info)

    def sticks(self, action: Any) -> FloatArray:
        """The sticks for a command from the last state, shape ``(4,)`` (advances the references).

        Raises:
            RuntimeError: Before :meth:`begin` (or :meth:`reset`).
            ValueError: For an action that is not 4 finite numbers.
        """
        if self._state is None:
            raise RuntimeError(f"{type(self).__name__}: call reset() before step()")
        st = self._state
        pr, vr, yaw_ref = self._references(self._command(action), st)
        sticks = self.controller.command(
            st["position"], st["velocity"], st["euler"], st["body_rates"], pr, vr, (0.0, 0.0), yaw_ref
        )
        self.last_sticks = sticks
        return sticks

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the environment, the controller and the references (to the start pose)."""
        obs, info = self.env.reset(seed=seed, options=options)
        self.begin(obs, info)
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Turn the command into sticks from the last state, then step the environment."""
        sticks = self.sticks(action)
        obs, reward, terminated, truncated, info = self.env.step(sticks.astype(np.float32))
        self.observe(obs, info)
        return obs, reward, terminated, truncated, info


class OracleVelocityCommand(_OracleCommand):
    """Action: a velocity reference and a yaw rate, tracked by the thesis's outer loop on ``info["state"]``.

    The action is ``Box(-1, 1, (4,), float32)``: ``(v_x, v_y, v_z, r)`` as fractions of
    ``(max_speed, max_speed, max_vertical_speed, max_yaw_rate)``. ``v_x, v_y`` are NED
    (north, east) or, with ``frame="heading"``, forward and right of the heading; ``v_z`` is down
    (NED) in both frames; ``r`` is the yaw rate [rad/s] (positive turns right, towards east).

    Args:
        env: An environment of the suite (four-stick action, ``info["state"]``).
        max_speed: Horizontal speed of an action of ``1`` per axis [m/s].
        max_vertical_speed: Vertical speed of an action of ``1`` [m/s].
        max_yaw_rate: Yaw rate of an action of ``1`` [rad/s].
        frame: ``"ned"`` or ``"heading"``.
        max_lead: Largest distance of the moving position reference from the vehicle [m].
        max_yaw_lead: Largest heading reference error [rad].
        controller: ``"thesis"`` (the RPT loops) or ``"simple"``
            (:class:`~baselines.control.stick.StickController`).
        state: ``"oracle"`` (``info["state"]``), ``"corner"`` (sensor-only, see
            :class:`EstimatedVelocityCommand`) or ``"map"`` (sensor-only, known-map localization).

    Raises:
        ValueError: For a non-positive limit, an unknown frame or controller, or an environment
            whose action is not the four sticks.

    >>> import gymnasium, numpy as np, uav_envs
    >>> env = OracleVelocityCommand(gymnasium.make("uav_envs/QuadHover-v0", laser=None, noise=False))
    >>> env.action_space
    Box(-1.0, 1.0, (4,), float32)
    >>> obs, info = env.reset(seed=0)
    >>> for _ in range(150):  # 3 s at 0.5 m/s north
    ...     obs, reward, terminated, truncated, info = env.step(np.array([0.5, 0, 0, 0], np.float32))
    >>> bool(abs(info["state"]["velocity"][0] - 0.5) < 0.1)
    True
    """

    def __init__(
        self,
        env: gymnasium.Env[Any, Any],
        max_speed: float = 1.0,
        max_vertical_speed: float = 0.5,
        max_yaw_rate: float = 1.0,
        frame: CommandFrame = "ned",
        max_lead: float = 0.5,
        max_yaw_lead: float = 0.5,
        controller: str = "thesis",
        state: StateName = "oracle",
    ) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(
            self,
            max_speed=max_speed,
            max_vertical_speed=max_vertical_speed,
            max_yaw_rate=max_yaw_rate,
            frame=frame,
            max_lead=max_lead,
            max_yaw_lead=max_yaw_lead,
            controller=controller,
            state=state,
        )
        scale = np.array(
            [
                _positive("max_speed", max_speed),
                max_speed,
                _positive("max_vertical_speed", max_vertical_speed),
                _positive("max_yaw_rate", max_yaw_rate),
            ]
        )
        super().__init__(env, scale, frame, controller, state)
        self.max_lead = _positive("max_lead", max_lead)
        self.max_yaw_lead = _positive("max_yaw_lead", max_yaw_lead)
        #: NED position reference (the carrot) [m] and heading reference [rad].
        self.position_ref: FloatArray = np.zeros(3)
        self.yaw_ref = 0.0

    def _on_reset(self, state: Mapping[str, Any]) -> None:
        self.position_ref = np.asarray(state["position"], dtype=np.float64).copy()
        self.yaw_ref = float(state["euler"][2])

    def _references(self, cmd: FloatArray, state: Mapping[str, Any]) -> tuple[FloatArray, FloatArray, float]:
        p = np.asarray(state["position"], dtype=np.float64)
        yaw = float(state["euler"][2])
        v = np.concatenate([self._to_ned(cmd[:2], yaw), cmd[2:3]])
        pr = self.position_ref + v * self.dt
        lead = pr - p
        dist = math.sqrt(float(lead.dot(lead)))  # np.linalg.norm, the same operations
        if dist > self.max_lead:
            pr = p + lead * (self.max_lead / dist)
        self.position_ref = pr
        turning = self._start_turn(yaw, float(cmd[3]) * self.dt, self.max_yaw_lead, self.max_yaw_lead)
        if turning is not None:
            self.yaw_ref = turning
            return pr, v, self.yaw_ref
        e = wrap_angle(self.yaw_ref + float(cmd[3]) * self.dt - yaw)
        e = min(max(e, -self.max_yaw_lead), self.max_yaw_lead)
        self.yaw_ref = wrap_angle(yaw + e)
        return pr, v, self.yaw_ref


class OraclePositionCommand(_OracleCommand):
    """Action: a position offset from the vehicle and a heading offset (a relative waypoint).

    The action is ``Box(-1, 1, (4,), float32)``: ``(dx, dy, dz, dpsi)`` as fractions of
    ``(max_offset, max_offset, max_vertical_offset, max_yaw_offset)``; the reference of the
    step is the waypoint ``p + offset`` (horizontal part in NED or, with ``frame="heading"``,
    forward and right; ``dz`` down) and the heading ``psi + dpsi``. The position reference of the
    outer loop does not jump there: it moves towards the waypoint at ``max_speed`` at most, with
    that motion as velocity feed-forward (a step to a far waypoint would otherwise wind up the
    integral of (5.9) and overshoot). Holding a waypoint means giving the offset to it at each step
    (it shrinks as the vehicle approaches); an action of zero brings the reference to the vehicle.

    Args:
        env: An environment of the suite (four-stick action, ``info["state"]``).
        max_offset: Horizontal offset of an action of ``1`` per axis [m].
        max_vertical_offset: Vertical offset of an action of ``1`` [m].
        max_yaw_offset: Heading offset of an action of ``1`` [rad].
        max_speed: Largest speed of the position reference towards the waypoint [m/s].
        frame: ``"ned"`` or ``"heading"``.
        controller: ``"thesis"`` or ``"simple"``.
        state: ``"oracle"`` (``info["state"]``), ``"corner"`` (sensor-only, see
            :class:`EstimatedPositionCommand`) or ``"map"`` (sensor-only, known-map localization).

    Raises:
        ValueError: For a non-positive limit, an unknown frame or controller, or an environment
            whose action is not the four sticks.

    >>> import gymnasium, numpy as np, uav_envs
    >>> env = OraclePositionCommand(gymnasium.make("uav_envs/QuadHover-v0", laser=None, noise=False))
    >>> obs, info = env.reset(seed=0)
    >>> goal = info["state"]["position"] + np.array([1.0, 0.0, 0.0])
    >>> for _ in range(400):  # fly to 1 m north of the start
    ...     a = np.clip((goal - info["state"]["position"]) / env.scale[:3], -1, 1)
    ...     obs, reward, terminated, truncated, info = env.step(np.append(a, 0).astype(np.float32))
    >>> bool(np.linalg.norm(goal - info["state"]["position"]) < 0.1)
    True
    """

    def __init__(
        self,
        env: gymnasium.Env[Any, Any],
        max_offset: float = 1.0,
        max_vertical_offset: float = 0.5,
        max_yaw_offset: float = math.pi / 4,
        max_speed: float = 0.5,
        frame: CommandFrame = "ned",
        controller: str = "thesis",
        state: StateName = "oracle",
    ) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(
            self,
            max_offset=max_offset,
            max_vertical_offset=max_vertical_offset,
            max_yaw_offset=max_yaw_offset,
            max_speed=max_speed,
            frame=frame,
            controller=controller,
            state=state,
        )
        scale = np.array(
            [
                _positive("max_offset", max_offset),
                max_offset,
                _positive("max_vertical_offset", max_vertical_offset),
                _positive("max_yaw_offset", max_yaw_offset),
            ]
        )
        super().__init__(env, scale, frame, controller, state)
        self.max_speed = _positive("max_speed", max_speed)
        #: NED position reference [m], moving towards the waypoint.
        self.position_ref: FloatArray = np.zeros(3)

    def _on_reset(self, state: Mapping[str, Any]) -> None:
        self.position_ref = np.asarray(state["position"], dtype=np.float64).copy()

    def _references(self, cmd: FloatArray, state: Mapping[str, Any]) -> tuple[FloatArray, FloatArray, float]:
        p = np.asarray(state["position"], dtype=np.float64)
        yaw = float(state["euler"][2])
        waypoint = p + np.concatenate([self._to_ned(cmd[:2], yaw), cmd[2:3]])
        move = waypoint - self.position_ref
        dist = math.sqrt(float(move.dot(move)))  # np.linalg.norm, the same operations
        reach = self.max_speed * self.dt
        if dist > reach:
            move *= reach / dist
        self.position_ref = self.position_ref + move
        turning = self._start_turn(yaw, 0.0, float(self.scale[3]), _TURN_REACHED)
        if turning is not None:
            return self.position_ref, move / self.dt, wrap_angle(turning + float(cmd[3]))
        return self.position_ref, move / self.dt, wrap_angle(yaw + float(cmd[3]))


def _sensor_kwargs(cls: str, kwargs: dict[str, Any]) -> tuple[StateName, dict[str, Any]]:
    state = kwargs.pop("state", "corner")
    if state not in ("corner", "map"):
        raise ValueError(
            f"{cls} closes the loop on a sensor-only estimator (state='corner' or state='map'), "
            f"got state={state!r}"
        )
    return state, kwargs


class EstimatedVelocityCommand(OracleVelocityCommand):
    """:class:`OracleVelocityCommand` closed on a sensor-only estimate, never on ``info["state"]``.

    The position, velocity, attitude and body rates the outer loop flies on come from the
    estimator of the sensor-only corner-hover agents
    (:func:`baselines.wrappers.estimated_state.corner_estimator`, ``state="corner"``, for the
    corner-hover tasks ``QuadHover-v0`` and ``CoaxialHover-v0``) or of the sensor-only Navigate
    agents (:class:`~baselines.agents.navigate_sensors.MapStateEstimator`, ``state="map"``, for
    the Navigate, Waypoints and WallFollow tasks; Hover and SAFMC are refused,
    :func:`~baselines.wrappers.estimated_state.check_map_task`); either gets only the sensor entries of the
    observation and a :class:`~baselines.agents.base.SensorInfoView` of ``info``.

    Args:
        env: An environment with ``laser``, ``imu`` and ``baro`` (a corner task for ``"corner"``).
        **kwargs: Those of :class:`OracleVelocityCommand`; ``state`` is ``"corner"`` (the
            default) or ``"map"`` (the known-map estimator, for the Navigate tasks).

    Raises:
        ValueError: As :class:`OracleVelocityCommand`, and for an environment that is not a corner
            task or lacks the sensors.

    >>> import gymnasium, numpy as np, uav_envs
    >>> env = EstimatedVelocityCommand(gymnasium.make("uav_envs/QuadHover-v0"))
    >>> obs, info = env.reset(seed=0)
    >>> env.state_source
    'corner'
    """

    def __init__(self, env: gymnasium.Env[Any, Any], **kwargs: Any) -> None:
        state, rest = _sensor_kwargs(type(self).__name__, kwargs)
        super().__init__(env, state=state, **rest)


class EstimatedPositionCommand(OraclePositionCommand):
    """:class:`OraclePositionCommand` closed on a sensor-only estimate (as :class:`EstimatedVelocityCommand`).

    Args:
        env: An environment with ``laser``, ``imu`` and ``baro`` (a corner task for ``"corner"``).
        **kwargs: Those of :class:`OraclePositionCommand`; ``state`` is ``"corner"`` (the
            default) or ``"map"``.

    Raises:
        ValueError: As :class:`OraclePositionCommand`, and for an environment that is not a corner
            task or lacks the sensors.
    """

    def __init__(self, env: gymnasium.Env[Any, Any], **kwargs: Any) -> None:
        state, rest = _sensor_kwargs(type(self).__name__, kwargs)
        super().__init__(env, state=state, **rest)
