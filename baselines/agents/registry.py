"""Names of the classical agents, what each measures, and how each is built from its environment.

Each :class:`AgentSpec` says which airframe and task kind the agent flies, what it measures
(``"sensors"`` or ``"oracle"``), which registered environment it belongs to by default, and how it
is built from an environment (:func:`make_agent`). The factories read only configuration and the
mission from ``env.unwrapped`` (see :mod:`baselines.agents.envinfo`), never the vehicle state.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from baselines.agents import envinfo
from baselines.agents.base import Agent, AgentError, AirframeName, Measures
from baselines.agents.hover import (
    CornerHoverAgent,
    OracleHoverAgent,
    corner_heading,
    corner_landmarks,
    corner_walls,
)
from baselines.agents.visual_hover import VisualHoverAgent
from baselines.agents.waypoints import WaypointAgent
from baselines.control.stick import StickController

if TYPE_CHECKING:  # the factories import the agents' modules when they are called
    from baselines.agents.navigate_sensors import MapEstimatorConfig, MapEstimatorSetup, SensorNavigateAgent


@dataclass(frozen=True)
class AgentSpec:
    """A registered agent.

    Attributes:
        name: Registry name.
        airframe: ``"quadrotor"`` or ``"coaxial"``.
        task: Task kind it flies: ``"hover"``, ``"waypoints"``, ``"wall_follow"`` or ``"navigate"``.
        measures: ``"sensors"`` or ``"oracle"``.
        env_id: Its default registered environment.
        description: One line.
        factory: Builds the agent for an environment.
        env_kwargs: Keyword arguments of ``gymnasium.make`` the agent needs (``uav-evaluate``
            adds them, and refuses ``--env-kwargs`` that set them otherwise); empty for most.
    """

    name: str
    airframe: AirframeName
    task: str
    measures: Measures
    env_id: str
    description: str
    factory: Callable[[Any], Agent]
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)


def _uses_complementary_imu(env: Any) -> bool:
    from uav_envs.sensors.imu import ComplementaryAttitudeSpec

    imu = envinfo.sensor(env, "imu")
    return isinstance(getattr(getattr(imu, "spec", None), "attitude", None), ComplementaryAttitudeSpec)


def _hover_mission(env: Any) -> tuple[np.ndarray, Any]:
    """Hover point (NED) and the corner's two walls from the task's goal in the plan."""
    task = envinfo.task(env)
    plan = envinfo.plan(env)
    name = getattr(task, "goal_name", None)
    if name not in plan.goals:
        raise AgentError(f"the task names no goal of plan {plan.name!r} (goal_name={name!r})")
    gx, gy, gh = plan.goals[name]
    walls = corner_walls(plan.wall_lines(gh), (gx, gy))
    return np.array([gx, gy, -gh], dtype=np.float64), walls


def _controller(env: Any, kind: str) -> StickController:
    return StickController(envinfo.airframe_name(env), envinfo.control_dt(env), kind)


def sensor_hover_agent(env: Any, kind: str = "thesis", thrust_tilt: bool | None = None) -> CornerHoverAgent:
    """The agent ``<airframe>-hover-sensors`` for a corner-hover environment (one construction).

    The hover point and the corner's walls from the task's goal in the plan
    (:func:`~baselines.agents.hover.corner_walls`), the plan's faces along them as landmarks
    (:func:`~baselines.agents.hover.corner_landmarks`), the laser geometry, the barometer's floor
    pressure (6.22), the tilt filter for a complementary-filter IMU (the ArduIMU) and the robust
    wall fixes. The command wrappers' corner estimate is this agent's estimator
    (:func:`baselines.wrappers.estimated_state.corner_estimator`).

    Args:
        env: A corner-hover environment (``QuadHover-v0``, ``CoaxialHover-v0``).
        kind: Stick controller kind (``"thesis"`` or ``"simple"``).
        thrust_tilt: ``thrust_tilt`` of :class:`~baselines.agents.hover.CornerHoverAgent`
            (``None``: on for the coaxial helicopter).

    Raises:
        AgentError: If the task names no goal of its plan, or the plan has no corner there.
    """
    target, walls = _hover_mission(env)
    lines = envinfo.plan(env).wall_lines(-float(target[2]))
    return CornerHoverAgent(
        envinfo.airframe_name(env),  # type: ignore[arg-type]
        envinfo.control_dt(env),
        envinfo.laser_geometry(env),
        walls,
        target,
        envinfo.baro_p0(env),
        controller=_controller(env, kind),
        tilt_filter=_uses_complementary_imu(env),
        thrust_tilt=thrust_tilt,
        landmarks=corner_landmarks(lines, walls, target[:2]),
    )


def _sensor_hover(env: Any, kind: str = "thesis") -> Agent:
    return sensor_hover_agent(env, kind)


def _oracle_hover(env: Any, kind: str = "thesis") -> Agent:
    target, walls = _hover_mission(env)
    return OracleHoverAgent(
        envinfo.airframe_name(env),  # type: ignore[arg-type]
        envinfo.control_dt(env),
        target,
        corner_heading(walls),
        controller=_controller(env, kind),
    )


def _visual_hover(env: Any, kind: str = "thesis") -> Agent:
    envinfo.sensor(env, "camera")  # a clear error without the downward camera
    plan = envinfo.plan(env)
    name = getattr(envinfo.task(env), "goal_name", None)
    if name not in plan.goals:
        raise AgentError(f"the task names no goal of plan {plan.name!r} (goal_name={name!r})")
    height = float(plan.goals[name][2])
    return VisualHoverAgent(
        envinfo.control_dt(env), envinfo.baro_p0(env), height, controller=_controller(env, kind)
    )


def _waypoints(env: Any, kind: str = "thesis") -> Agent:
    task = envinfo.task(env)
    plan = envinfo.plan(env)
    name = getattr(task, "path_name", None)
    if name not in plan.waypoints:
        raise AgentError(f"the task names no waypoint path of plan {plan.name!r} (path_name={name!r})")
    return WaypointAgent(
        envinfo.airframe_name(env),  # type: ignore[arg-type]
        envinfo.control_dt(env),
        plan.waypoints[name],
        controller=_controller(env, kind),
    )


def _wall_follow(env: Any, kind: str = "thesis") -> Agent:
    from baselines.agents.wall_follow import make_wall_follower

    return make_wall_follower(env, controller=_controller(env, kind))


def _navigate(env: Any, kind: str = "thesis") -> Agent:
    from baselines.agents.navigate import NavigateAgent

    base = envinfo.unwrapped(env)
    radius = getattr(getattr(getattr(base, "airframe", None), "collision", None), "radius", None)
    if radius is None:
        raise AgentError(f"{type(base).__name__} does not say its collision radius (airframe.collision)")

    def mission() -> tuple[Any, np.ndarray]:  # read after each reset: Navigate draws a new plan
        goal = envinfo.task(env).goal_point()
        if goal is None:
            raise AgentError(f"the task of {type(base).__name__} has no goal point")
        return envinfo.plan(env), np.asarray(goal, dtype=np.float64)

    return NavigateAgent(
        envinfo.airframe_name(env),  # type: ignore[arg-type]
        envinfo.control_dt(env),
        float(radius),
        mission,
        controller=_controller(env, kind),
    )


def navigate_estimator_setup(env: Any, estimator: MapEstimatorConfig | None = None) -> MapEstimatorSetup:
    """What the agent ``<airframe>-navigate-sensors`` builds its known-map estimator from (one construction).

    The control period, the laser geometry, the barometer's floor pressure (6.22), the tilt filter
    for a complementary-filter IMU (the ArduIMU) and the estimator settings that go with it
    (:func:`~baselines.agents.navigate_sensors.navigate_estimator_config`:
    :data:`~baselines.agents.navigate_sensors.NAVIGATE_RATE_STATE_CONFIG` with the tilt filter, else
    :class:`~baselines.agents.navigate_sensors.MapEstimatorConfig`'s). An environment made with
    sensor noise above the data sheet's (``noise`` over 1) has the localizer's range accuracy
    (Table 3.2's 1 %) scaled by it, as a scanner's calibration would give it: with the features'
    covariances at the nominal noise, the coaxial at ``noise=2`` took a wrong fix near a door for
    a precise one and refused the right ones after it (2 of 6 episodes reached, 6 of 6 scaled). The agent
    (:func:`sensor_navigate_agent`) and the command wrappers' ``state="map"`` source
    (:func:`baselines.agents.navigate_sensors.map_estimator`) both build their estimators from it.

    Args:
        env: An environment of the suite with a laser, an IMU and a barometer.
        estimator: Settings instead of the agent's (``None``: the agent's).

    Raises:
        AgentError: If the environment lacks the laser or the barometer.
    """
    from baselines.agents.navigate_sensors import MapEstimatorSetup, navigate_estimator_config

    tilt = _uses_complementary_imu(env)
    config = navigate_estimator_config(tilt) if estimator is None else estimator
    noise = envinfo.noise_scale(env)
    if noise > 1.0:  # a laser noisier than its data sheet: its features weighted as they are
        localizer = replace(config.localizer, range_accuracy=config.localizer.range_accuracy * noise)
        config = replace(config, localizer=localizer)
    dt, p0 = envinfo.control_dt(env), envinfo.baro_p0(env)
    return MapEstimatorSetup(dt, envinfo.laser_geometry(env), p0, tilt, config)


def sensor_navigate_agent(env: Any, kind: str = "thesis") -> SensorNavigateAgent:
    """The agent ``<airframe>-navigate-sensors`` for an environment with a plan.

    The collision radius of the airframe, the mission read after each reset (the plan, the task's
    goal point and the plan's first start point) and the estimator's equipment and settings of
    :func:`navigate_estimator_setup`, which the command wrappers' ``state="map"`` estimate is
    built from as well.

    Args:
        env: An environment of the suite with a floor plan, a laser, an IMU and a barometer.
        kind: Stick controller kind (``"thesis"`` or ``"simple"``).

    Raises:
        AgentError: If the airframe does not say its collision radius, or the environment lacks
            the laser or the barometer.
    """
    from baselines.agents.navigate_sensors import SensorNavigateAgent, sensor_navigate_config

    base = envinfo.unwrapped(env)
    radius = getattr(getattr(getattr(base, "airframe", None), "collision", None), "radius", None)
    if radius is None:
        raise AgentError(f"{type(base).__name__} does not say its collision radius (airframe.collision)")

    def mission() -> tuple[Any, np.ndarray, np.ndarray]:  # after each reset: Navigate draws a new plan
        goal = envinfo.task(env).goal_point()
        if goal is None:
            raise AgentError(f"the task of {type(base).__name__} has no goal point")
        plan = envinfo.plan(env)
        return plan, np.asarray(goal, dtype=np.float64), np.asarray(plan.start().ned, dtype=np.float64)

    setup = navigate_estimator_setup(env)
    airframe = envinfo.airframe_name(env)
    return SensorNavigateAgent(
        airframe,  # type: ignore[arg-type]
        setup.dt,
        float(radius),
        mission,
        setup.laser,
        setup.p0,
        config=sensor_navigate_config(airframe),
        tilt_filter=setup.tilt_filter,
        estimator=setup.config,
        controller=_controller(env, kind),
    )


def _simple(factory: Callable[..., Agent]) -> Callable[[Any], Agent]:
    def build(env: Any) -> Agent:
        return factory(env, "simple")

    return build


_SPECS: list[AgentSpec] = []


def _add(*args: Any, **kwargs: Any) -> None:
    _SPECS.append(AgentSpec(*args, **kwargs))


_THESIS_COAX = "thesis dual loop (4.5-4.6)"
_THESIS_QUAD = "thesis RPT (5.9)-(5.14)"
_LQR = "simple hover LQR, not the thesis's"
#: (airframe, agent-name prefix, env-id prefix, controller) of the thesis agents' registrations.
_AIRFRAMES = (
    ("coaxial", "coaxial", "Coaxial", _THESIS_COAX),
    ("quadrotor", "quadrotor", "Quad", _THESIS_QUAD),
)
for _af, _prefix, _env, _ctl in _AIRFRAMES:
    _add(
        f"{_prefix}-hover-sensors",
        _af,
        "hover",
        "sensors",
        f"uav_envs/{_env}Hover-v0",
        f"corner hover on laser wall fits, IMU and barometer; {_ctl}",
        _sensor_hover,
    )
    _add(
        f"{_prefix}-hover-oracle",
        _af,
        "hover",
        "oracle",
        f"uav_envs/{_env}Hover-v0",
        f"corner hover on the ground-truth state (control quality alone); {_ctl}",
        _oracle_hover,
    )
    _add(
        f"{_prefix}-wallfollow-sensors",
        _af,
        "wall_follow",
        "sensors",
        f"uav_envs/{_env}WallFollow-v0",
        f"left wall at 1.4 m, potential field (7.1)-(7.4) and local-wall reference, laser odometry; {_ctl}",
        _wall_follow,
        # The quadrotor's scan plane is 0.1 m above its CG and its body reaches 0.175 m below:
        # the vertical laser of section 9.2.2 sees what lies between (baselines/agents/low_obstacles.py).
        env_kwargs={"height_laser": True} if _af == "quadrotor" else {},
    )
for _af, _prefix, _env, _ctl in _AIRFRAMES:
    _add(
        f"{_prefix}-waypoints-oracle",
        _af,
        "waypoints",
        "oracle",
        f"uav_envs/{_env}Waypoints-v0",
        f"tracking of the rectangular waypoint path on the ground-truth state (section 5.6); {_ctl}",
        _waypoints,
    )
for _af, _prefix, _env, _ctl in _AIRFRAMES:
    _add(
        f"{_prefix}-navigate-oracle",
        _af,
        "navigate",
        "oracle",
        f"uav_envs/{_env}Navigate-v0",
        f"grid A* on the episode's plan, walls inflated by the radius, waypoint path, true state; {_ctl}",
        _navigate,
    )
for _af, _prefix, _env, _ctl in _AIRFRAMES:
    _add(
        f"{_prefix}-navigate-sensors",
        _af,
        "navigate",
        "sensors",
        f"uav_envs/{_env}Navigate-v0",
        f"grid A* on the episode's plan, flown on known-map localization (9.1)-(9.7), IMU, barometer; {_ctl}",
        sensor_navigate_agent,
    )
_add(
    "quadrotor-hover-vo",
    "quadrotor",
    "hover",
    "sensors",
    "uav_envs/QuadHover-v0",
    f"position hold at the start on downward-camera visual odometry, IMU and barometer (6.1); {_THESIS_QUAD}",
    _visual_hover,
    env_kwargs={"camera": "down"},  # QuadHover-v0 has no camera unless asked for one
)
_add(
    "coaxial-hover-sensors-lqr",
    "coaxial",
    "hover",
    "sensors",
    "uav_envs/CoaxialHover-v0",
    f"as coaxial-hover-sensors with a {_LQR}",
    _simple(_sensor_hover),
)
_add(
    "coaxial-hover-oracle-lqr",
    "coaxial",
    "hover",
    "oracle",
    "uav_envs/CoaxialHover-v0",
    f"as coaxial-hover-oracle with a {_LQR}",
    _simple(_oracle_hover),
)
_add(
    "coaxial-wallfollow-sensors-lqr",
    "coaxial",
    "wall_follow",
    "sensors",
    "uav_envs/CoaxialWallFollow-v0",
    f"as coaxial-wallfollow-sensors with a {_LQR}",
    _simple(_wall_follow),
)


def _safmc(env: Any, measures: str, kind: str = "thesis") -> Agent:
    from baselines.agents.safmc import (
        OracleSAFMCAgent,
        ReleaseRule,
        SAFMCReference,
        SAFMCStateEstimator,
        SensorSAFMCAgent,
    )
    from baselines.geometry import LaserGeometry

    task = envinfo.task(env)
    plan = envinfo.plan(env)
    start, path = getattr(task, "start_name", None), getattr(task, "path_name", None)
    if start not in plan.starts or path not in plan.waypoints:
        raise AgentError(
            f"the task names no start and mission path of plan {plan.name!r} "
            f"(start_name={start!r}, path_name={path!r})"
        )
    if getattr(task, "payload_release", None) != "action":
        raise AgentError(
            f"the SAFMC agents release the payload themselves: make the environment with "
            f"payload_release='action' (got {getattr(task, 'payload_release', None)!r}, in which the "
            "environment would release it from the true state); uav-evaluate does so"
        )
    target = plan.goals.get(getattr(task, "target_name", ""))
    if target is None:
        raise AgentError(f"the task names no target goal of plan {plan.name!r}")
    release = ReleaseRule(
        (float(target[0]), float(target[1])),
        float(getattr(task, "release_radius", 0.15)),
        float(getattr(task, "release_speed", 0.1)),
    )
    pose = plan.starts[start]
    landing = plan.goals.get(getattr(task, "landing_name", ""))
    touchdown = None if landing is None else landing[:2]
    reference = SAFMCReference(pose.ned, plan.waypoints[path], landing=touchdown)
    airframe = envinfo.airframe_name(env)
    dt = envinfo.control_dt(env)
    if measures == "oracle":
        return OracleSAFMCAgent(
            airframe,  # type: ignore[arg-type]
            dt,
            reference,
            pose.yaw,
            controller=_controller(env, kind),
            release=release,
        )
    sensors = getattr(getattr(envinfo.unwrapped(env), "suite", None), "sensors", {})
    height = None
    if "height_laser" in sensors:
        laser = sensors["height_laser"]
        height = LaserGeometry(
            angles=np.asarray(laser.angles, dtype=np.float64),
            mount_rotation=np.asarray(laser.mount.rotation, dtype=np.float64),
            mount_position=np.asarray(laser.mount.position, dtype=np.float64),
            max_range=float(laser.max_range),
        )
    estimator = SAFMCStateEstimator(dt, envinfo.laser_geometry(env), height, plan, envinfo.baro_p0(env))
    return SensorSAFMCAgent(
        airframe,  # type: ignore[arg-type]
        dt,
        reference,
        estimator,
        pose.yaw,
        controller=_controller(env, kind),
        release=release,
    )


#: The SAFMC agents decide the drop themselves (``Agent.release_requested``).
_SAFMC_RELEASE: dict[str, Any] = {"payload_release": "action"}
_add(
    "quadrotor-safmc-sensors",
    "quadrotor",
    "safmc",
    "sensors",
    "uav_envs/QuadSAFMC-v0",
    f"SAFMC 2013 mission on known-map localization (9.1)-(9.7), height laser (9.8)-(9.9), "
    f"drop decided on the estimate; {_THESIS_QUAD}",
    lambda env: _safmc(env, "sensors"),
    env_kwargs=_SAFMC_RELEASE,
)
_add(
    "quadrotor-safmc-oracle",
    "quadrotor",
    "safmc",
    "oracle",
    "uav_envs/QuadSAFMC-v0",
    f"SAFMC 2013 mission (climb, window, drop, land) on the ground-truth state; {_THESIS_QUAD}",
    lambda env: _safmc(env, "oracle"),
    env_kwargs=_SAFMC_RELEASE,
)

#: Agent name -> spec, in listing order.
AGENTS: dict[str, AgentSpec] = {s.name: s for s in _SPECS}


def agent_spec(name: str) -> AgentSpec:
    """The spec of a registered agent.

    Raises:
        AgentError: For an unknown name; the message lists the known ones.
    """
    if name not in AGENTS:
        raise AgentError(f"unknown agent {name!r}; known agents: {', '.join(AGENTS)}")
    return AGENTS[name]


def make_agent(name: str, env: Any, *, algo: str = "ppo") -> Agent:
    """Build a registered agent, or a saved learned policy, for an environment.

    Args:
        name: Registry name (:data:`AGENTS`), or ``sb3:PATH.zip`` for a saved stable-baselines3
            policy (:func:`baselines.agents.sb3.load_sb3_agent`; it unpickles the file, so only
            name files you trust).
        env: The environment (a ``gymnasium.Env``, wrapped or not), created but not necessarily reset.
        algo: Algorithm of an ``sb3:`` policy (``ppo``, ``sac``, ``a2c``, ``td3``); ignored otherwise.

    Raises:
        AgentError: For an unknown name, or an environment of another airframe than the agent's.
    """
    if name.startswith("sb3:"):
        from baselines.agents.sb3 import load_sb3_agent

        return load_sb3_agent(name[len("sb3:") :], env, algo)
    spec = agent_spec(name)
    airframe = envinfo.airframe_name(env)
    if airframe != spec.airframe:
        raise AgentError(
            f"agent {name!r} flies the {spec.airframe} but the environment is a {airframe}; "
            f"pick a {airframe} agent (see --list-agents)"
        )
    agent = spec.factory(env)
    agent.name = name
    if agent.measures != spec.measures:
        raise AgentError(f"agent {name!r} is registered as {spec.measures!r} but measures {agent.measures!r}")
    return agent


def default_agent(env_id: str) -> str:
    """The first registered agent whose default environment is ``env_id``.

    Raises:
        AgentError: If none is registered for it.
    """
    for spec in AGENTS.values():
        if spec.env_id == env_id:
            return spec.name
    raise AgentError(f"no agent is registered for environment {env_id!r}; pass --agent")


__all__ = ["AGENTS", "AgentSpec", "agent_spec", "default_agent", "make_agent"]
