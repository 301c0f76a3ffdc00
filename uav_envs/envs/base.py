"""The shared environment machinery: world, airframe, sensors and task put together.

:class:`UavEnv` is the ``gymnasium.Env`` every task environment derives from. It does the
composition and the multi-rate loop only; what the vehicle is asked to do lives in a
:class:`~uav_envs.tasks.base.Task`, the sensors in a :class:`~uav_envs.envs.suite.SensorSuite`,
the drawing in :class:`~uav_envs.envs.render.TopDownRenderer`. A subclass is a thin class that
builds its task and documents the result (the spec sheets live on the subclasses).

One step (:meth:`UavEnv.step`) of ``1 / control_hz`` seconds:

1. the four sticks are validated and held by the airframe (a NaN or a wrong shape raises);
2. the wind velocity is drawn once for the step (if ``wind > 0``; stronger near the walls,
   :meth:`~uav_envs.maps.FloorPlan.wall_distance`);
3. the world runs ``physics_hz / control_hz`` physics sub-steps (:meth:`World.advance
   <uav_envs.world.World.advance>`): the airframe's wrench, PyBullet's integration, the contacts
   with static geometry after every sub-step; it returns the state and the specific force for
   the IMU, the mean over the step, ``f = R^T ((v_k - v_(k-1)) / dt - g e_3)``;
4. due sensors sample, the others hold;
5. the task prices the step; a crash or leaving the bounds terminates, as does the task's own
   end (a final goal); the time limit (the registration's ``max_episode_steps``) truncates.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import os
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from uav_envs.envs import config
from uav_envs.envs.config import COMMON_DEFAULTS
from uav_envs.envs.render import TopDownRenderer
from uav_envs.envs.suite import SensorSuite
from uav_envs.frames import FloatArray
from uav_envs.maps import FloorPlan, load_floor_plan
from uav_envs.maps.schema import POINT_CLEARANCE
from uav_envs.sensors.base import SensorContext
from uav_envs.sensors.fidelity import SensorModel
from uav_envs.sensors.laser import Laser
from uav_envs.sensors.registry import SENSORS, SensorOptions, build_sensors
from uav_envs.state import VehicleState
from uav_envs.tasks.base import RewardWeights, StartState, StepContext, Task
from uav_envs.tasks.crash import CrashRules, crash_reason
from uav_envs.vehicles.base import Airframe
from uav_envs.vehicles.wind import GustModel
from uav_envs.world import StepResult, World, WorldError
from uav_envs.world.scene import BoxShape

Obs = dict[str, NDArray[Any]]

#: Draws of a perturbed start before a plan whose start keeps landing near a solid is refused.
START_DRAWS = 100

#: Observation keys of the sensors, in the order of the observation (the sensor registry's).
SENSOR_KEYS: tuple[str, ...] = tuple(SENSORS)


def has_display() -> bool:
    """Whether a window can be opened here (the PyBullet GUI of ``render_mode="human"`` needs one)."""
    return not sys.platform.startswith("linux") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    )


def step_success(task: Any, state: VehicleState, reason: str | None, out_of_bounds: bool) -> bool:
    """``info["is_success"]`` of a step: the task's success, never on a step that crashed
    (``reason``) or left the bounds. The task's call always runs (a task may keep state)."""
    return bool(task.success(state)) and reason is None and not out_of_bounds


class UavEnv(gymnasium.Env[Obs, NDArray[np.float32]]):
    """A UAV in a floor plan, observed through its sensors and flown by four sticks.

    Not registered itself: see the task environments (:class:`uav_envs.envs.HoverEnv` and the
    others) for the full specification and the keyword arguments. A task environment is a
    subclass that sets :attr:`weights_type` and :attr:`default_floor_plan` and builds its task
    in :meth:`make_task`; its keywords are :class:`~uav_envs.envs.config.CommonKeywords`, the
    fields of :attr:`weights_type` and the keyword-only parameters of its :meth:`make_task`,
    each with its default, and nothing else (an unknown keyword raises ``TypeError``).

    Keyword Args:
        airframe: ``"quadrotor"`` or ``"coaxial"`` (:data:`uav_envs.vehicles.registry.AIRFRAMES`).
        params: The airframe's parameter set, ``"flight_data"`` or ``"thesis_equations"``.
        floor_plan: Packaged plan name or path to a YAML file.
        laser: Laser preset, ``"default"`` (the airframe's) or ``None`` (no laser).
        camera: ``None``, ``"down"`` or ``"forward"``.
        imu: IMU preset or ``"default"``.
        height_laser: Add the vertical height laser of section 9.2.2.
        noise: ``False`` turns all sensor noise off, ``True`` is nominal, a number scales it.
        sensor_model: ``"datasheet"`` (the hardware's figures, timing, sweep and latency),
            ``"thesis"`` (the behaviour before them) or a
            :class:`~uav_envs.sensors.fidelity.SensorModel`.
        wind: Gust intensity [m/s] of :class:`~uav_envs.vehicles.wind.GustModel`; 0 turns it off.
        domain_randomization: ``False``, ``True`` (default bounds) or a
            :class:`~uav_envs.vehicles.base.RandomizationBounds`.
        control_hz: Control rate, one step [Hz].
        physics_hz: Physics rate [Hz], an integer multiple of ``control_hz`` and at least half the
            airframe's converged rate; ``None`` for the airframe's default.
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.

    Attributes:
        keywords: Every constructor keyword with its value (defaults filled in); the
            environment is rebuilt from them when it is unpickled or deep-copied.
        plan_use: The starts, goals and waypoint paths of the plan that the task flies
            (:class:`~uav_envs.tasks.PlanUse`), checked on construction: a plan that lacks one
            raises :class:`~uav_envs.tasks.TaskError` naming its file.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 50}  # noqa: RUF012
    #: PyBullet collision shape of the plan's boxes (see :class:`~uav_envs.world.World`).
    box_shape: BoxShape = "mesh"
    #: The task's reward weights (a frozen dataclass whose fields are keywords).
    weights_type: ClassVar[type[RewardWeights]] = RewardWeights
    #: The ``floor_plan`` keyword's default.
    default_floor_plan: ClassVar[str | None] = None
    #: Keyword-only parameters of :meth:`make_task` -> defaults (set for each subclass).
    _task_defaults: ClassVar[dict[str, Any]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls._task_defaults = {
            name: p.default
            for name, p in inspect.signature(cls.make_task).parameters.items()
            if p.kind is inspect.Parameter.KEYWORD_ONLY
        }
        if "weights_type" in cls.__dict__ or "make_task" in cls.__dict__:
            # ``help()``, ``inspect.signature`` and editors see every keyword with its default,
            # although ``__init__`` takes them as ``**kwargs`` from the one declaration.
            cls.__signature__ = inspect.Signature(  # type: ignore[attr-defined]
                [
                    inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=default)
                    for name, default in cls.keyword_defaults().items()
                ]
            )

    @classmethod
    def keyword_defaults(cls) -> dict[str, Any]:
        """Every keyword of this environment with its default: the common ones, the reward
        weights, then the task's own."""
        common: dict[str, Any] = {**COMMON_DEFAULTS, "floor_plan": cls.default_floor_plan}
        weights = {f.name: f.default for f in dataclasses.fields(cls.weights_type)}
        return {**common, **weights, **cls._task_defaults}

    def make_task(self, weights: Any) -> Task:
        """Build the task from its weights and the keyword-only task keywords (subclasses)."""
        raise NotImplementedError(f"{type(self).__name__} does not define its task")

    def __init__(self, **kwargs: Any) -> None:
        defaults = self.keyword_defaults()
        unknown = [k for k in kwargs if k not in defaults]
        if unknown:
            raise TypeError(f"{type(self).__name__}() got an unexpected keyword argument {unknown[0]!r}")
        kw = {**defaults, **kwargs}
        self.keywords: dict[str, Any] = kw
        self.world: World | None = None
        weights = self.weights_type(**{f.name: kw[f.name] for f in dataclasses.fields(self.weights_type)})
        task = self.make_task(weights, **{k: kw[k] for k in self._task_defaults})
        floor_plan = self.initial_plan(kw["floor_plan"])
        render_mode = kw["render_mode"]
        if render_mode not in (None, "human", "rgb_array"):
            raise config.EnvConfigError(
                f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}"
            )
        self.render_mode = render_mode
        airframe = kw["airframe"]
        self.equipment = config.airframe_equipment(airframe)
        physics_hz = kw["physics_hz"]
        self.control_hz, self.physics_hz, self.substeps = config.check_rates(
            kw["control_hz"], self.equipment.physics_hz if physics_hz is None else physics_hz
        )
        floor = 0.5 * self.equipment.physics_hz
        if self.physics_hz < floor:
            raise config.EnvConfigError(
                f"physics_hz ({self.physics_hz:g}) is too low for the {airframe}: below {floor:g} Hz "
                f"(half its converged {self.equipment.physics_hz} Hz) the model's response is wrong"
            )
        self.dt = 1.0 / self.control_hz
        self.noise_scale = config.noise_scale(kw["noise"])
        self.wind_intensity = config.wind_intensity(kw["wind"])
        self.randomization = config.randomization_bounds(kw["domain_randomization"])
        self.task = task
        # The sensors in the registry's order (construction, observation and seeding order).
        options = SensorOptions(self.equipment, kw, self.noise_scale)
        #: The sensor-fidelity choices (the ``sensor_model`` keyword).
        self.sensor_model: SensorModel = options.model
        self.suite = SensorSuite(build_sensors(options))
        self.height_laser = "height_laser" in self.suite.sensors
        self.plan = floor_plan if isinstance(floor_plan, FloorPlan) else load_floor_plan(floor_plan)
        # A plan lacking a start, goal or path the task needs fails here, not at the first reset.
        self.plan_use = task.plan_use(self.plan)
        self.crash_rules = CrashRules()

        obs_spaces: dict[str, spaces.Space[Any]] = dict(self.suite.spaces)
        self._goal_limit = 0.0
        self._term_keys = tuple((term, f"reward_{term}") for term in task.terms)
        if task.has_goal:
            reach = self._goal_bound(self.plan)
            self._goal_limit = float(np.float32(reach))
            obs_spaces["goal"] = spaces.Box(-reach, reach, shape=(3,), dtype=np.float32)
        self.observation_space: spaces.Dict = spaces.Dict(obs_spaces)  # type: ignore[assignment]
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.metadata = {**self.metadata, "render_fps": self.control_hz}

        self._nominal: Airframe = self.equipment.factory(config.parameter_set(kw["params"], self.equipment))
        self.airframe: Airframe = self._nominal
        self.body = -1
        self._state: VehicleState | None = None
        self._prev_action = np.zeros(4)
        self._wind: GustModel | None = None
        self._wind_velocity = np.zeros(3)
        self._trail: list[tuple[float, float]] = []
        self._renderer: TopDownRenderer | None = None
        self._open_world(self.plan)

    def initial_plan(self, floor_plan: str | Path | FloorPlan | None) -> str | Path | FloorPlan:
        """The plan of the ``floor_plan`` keyword that the environment is built with.

        Raises:
            EnvConfigError: For ``None`` (only environments that generate plans accept it).
        """
        if floor_plan is None:
            raise config.EnvConfigError(f"{type(self).__name__} needs a floor_plan, got None")
        return floor_plan

    # ----------------------------------------------------------------------------- building
    def _goal_bound(self, plan: FloorPlan) -> float:
        """Bound ``L`` of the goal entry's ``Box(-L, L)``: the flight volume's diagonal + 1 m [m]."""
        (x0, x1), (y0, y1), (h0, h1) = plan.bounds
        return float(math.ceil(math.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2 + (h1 - h0) ** 2) + 1.0))

    def _open_world(self, plan: FloorPlan) -> None:
        if self.world is not None:
            self.world.close()
        try:
            gui = self.render_mode == "human"
            self.world = World(
                plan,
                timestep=1.0 / self.physics_hz,
                gui=gui,
                box_shape=self.box_shape,
                floor_texture=gui or "camera" in self.suite.sensors,
            )
        except WorldError as exc:
            if self.render_mode == "human":
                raise WorldError(
                    f'render_mode="human" opens the PyBullet GUI, which needs a display: {exc}. '
                    'Use render_mode="rgb_array" (e.g. with gymnasium.wrappers.RecordVideo) instead.'
                ) from exc
            raise
        self.plan = plan
        self._renderer = None
        self.body = -1

    def _episode_plan(self, rng: np.random.Generator) -> FloorPlan:
        """The floor plan of the next episode (default: the same one every episode)."""
        return self.plan

    def _free_start(self, rng: np.random.Generator) -> StartState:
        """The task's perturbed start, drawn again while it lies within a rotor radius of a solid.

        A start that the plan places clear of every solid (the loader asks
        :data:`~uav_envs.maps.schema.POINT_CLEARANCE`) can still be perturbed into a wall, pillar
        or piece of furniture standing near it, where the vehicle would touch no surface and no
        crash would fire. Such a draw is replaced by the next one from the same generator, so a
        plan whose starts are all clear draws exactly as before.

        Raises:
            EnvConfigError: If :data:`START_DRAWS` draws in a row all land in or near a solid,
                naming the plan and the solid.
        """
        kind = ""
        for _ in range(START_DRAWS):
            start = self.task.reset(self.plan, rng)
            solid = self.plan.obstacle_at(start.position, POINT_CLEARANCE, floor_and_ceiling=False)
            if solid is None:
                return start
            kind = solid.kind
        raise config.EnvConfigError(
            f"floor plan {self.plan.name!r}: {START_DRAWS} perturbed starts in a row came within "
            f"{POINT_CLEARANCE} m of a {kind} (last at "
            f"{np.array2string(start.position, precision=2)} NED); move the start away from it "
            "or lower the task's start noise"
        )

    # ------------------------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Start an episode; ``seed`` seeds everything (start, sensors, wind, randomisation).

        Returns:
            The first observation and ``info`` (see the task environment's spec sheet).
        """
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(
                f"reset: options must be a dict or None, got {type(options).__name__} {options!r:.80}"
            )
        super().reset(seed=seed)
        rng = self.np_random
        world = self._world()
        plan = self._episode_plan(rng)
        if plan is not self.plan:
            self._open_world(plan)
            world = self._world()
        self.airframe = (
            self._nominal if self.randomization is None else self._nominal.randomized(rng, self.randomization)
        )
        self.airframe.reset()
        world.reset()
        start = self._free_start(rng)
        self.body = world.add_vehicle(self.airframe, start.position, start.euler)
        if np.any(start.velocity) or np.any(start.body_rates):
            world.set_velocity(self.body, start.velocity, start.body_rates)
        trim_sticks = self.airframe.sticks.copy()
        self._prev_action = trim_sticks
        seeds = rng.integers(0, 2**63 - 1, size=2)
        self._wind = (
            GustModel(self.wind_intensity, np.random.default_rng(int(seeds[0])))
            if self.wind_intensity > 0.0
            else None
        )
        self._wind_velocity = np.zeros(3)
        self.suite.reset(np.random.default_rng(int(seeds[1])))
        first = world.observe(self.body)
        state = first.state
        self._state = state
        if self.sensor_model.timing == "control":
            self.suite.update(SensorContext(0.0, world, state, first.specific_force))
        else:
            self.suite.start(SensorContext(0.0, world, state, first.specific_force))
        self._trail = [(float(state.position[0]), float(state.position[1]))]
        info = self._info(state, 0.0, {}, None, False)
        return self._observation(state), info

    def step(self, action: NDArray[np.float32]) -> tuple[Obs, SupportsFloat, bool, bool, dict[str, Any]]:
        """Advance one control step of ``1 / control_hz`` seconds.

        Args:
            action: Sticks ``(delta_ail, delta_ele, delta_thr, delta_rud)``, shape ``(4,)``;
                values outside ``[-1, 1]`` are clipped.

        Raises:
            StickInputError: For a wrong shape or a NaN / infinite value.
            RuntimeError: Before :meth:`reset`.
        """
        world = self._world()
        if self._state is None:
            raise RuntimeError(f"{type(self).__name__}: call reset() before step()")
        sticks, wind = self._begin_step(action)
        if self.sensor_model.timing == "control":
            result = world.advance(self.body, self.substeps, wind, self.control_hz)
            self.suite.update(SensorContext(world.t, world, result.state, result.specific_force))
        else:
            # Each sensor samples at its own times on the physics grid (SensorSuite.substep).
            result = world.advance(self.body, self.substeps, wind, self.control_hz, self._sample_substep)
            self.suite.deliver(world.t)
        return self._end_step(sticks, result)

    def _begin_step(self, action: NDArray[np.float32]) -> tuple[FloatArray, FloatArray | None]:
        """A step's start: hold the checked sticks and draw the wind; ``(sticks, wind)``."""
        assert self._state is not None
        sticks = self.airframe.set_sticks(action)
        return sticks, self._draw_wind(self._state)

    def _end_step(
        self, sticks: FloatArray, result: StepResult
    ) -> tuple[Obs, SupportsFloat, bool, bool, dict[str, Any]]:
        """A step's end after the physics (and the sensors' delivery): rewards, flags, ``info``."""
        state, contacts = result.state, result.contacts
        t = self._world().t
        self._state = state
        reason = crash_reason(contacts, state, self.crash_rules) if contacts or self._tilted(state) else None
        crashed = reason is not None
        out_of_bounds = not self.plan.in_bounds(state.position)
        terms = self.task.rewards(
            StepContext(state, sticks, self._prev_action, self.dt, crashed, out_of_bounds)
        )
        self._prev_action = sticks
        reward = float(sum(terms.values()))
        terminated = crashed or out_of_bounds or self.task.done(state)
        if self.render_mode == "rgb_array":
            self._trail.append((float(state.position[0]), float(state.position[1])))
        info = self._info(state, t, terms, reason, out_of_bounds)
        if self.render_mode == "human":
            self.render()
        return self._observation(state), reward, terminated, False, info

    def render(self) -> NDArray[np.uint8] | None:
        """``rgb_array``: the top-down view, ``uint8`` of shape ``(H, W, 3)``; ``human``: ``None``
        (the PyBullet GUI shows the world, its view centred on the vehicle; called by
        :meth:`step`); no render mode: ``None``."""
        if self.render_mode == "human":
            if self._state is not None and self.world is not None and not self.world.closed:
                # Keep the vehicle in the middle of the view (3 m away, 45 deg down).
                self.world.look_at(self._state.position)
            return None
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = TopDownRenderer(self.plan)
        state = self._state
        if state is None:
            return self._renderer.background.copy()
        return self._renderer.draw(
            state.position,
            float(state.euler[2]),
            self._trail,
            self._laser_points(state),
            self.task.goal_point(),
            self.task.path(),
        )

    def close(self) -> None:
        """Release the PyBullet world. Safe to call more than once."""
        if self.world is not None:
            self.world.close()
        self._renderer = None

    # ------------------------------------------------------------------------- pickling
    def __getstate__(self) -> dict[str, Any]:
        """Only the constructor keywords: the PyBullet world cannot be pickled and is rebuilt."""
        return {"keywords": dict(self.keywords)}

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild from the constructor keywords (a fresh environment: call :meth:`reset`)."""
        type(self).__init__(self, **state["keywords"])

    # -------------------------------------------------------------------------- internals
    def _world(self) -> World:
        if self.world is None or self.world.closed:
            raise WorldError(f"{type(self).__name__} is closed")
        return self.world

    def _sample_substep(
        self,
        t: float,
        state: Callable[[], VehicleState],
        pose: Callable[[], Any],
    ) -> None:
        self.suite.substep(t, self.world, state, pose)

    def _tilted(self, state: VehicleState) -> bool:
        m = self.crash_rules.max_tilt
        return abs(float(state.euler[0])) > m or abs(float(state.euler[1])) > m

    def _draw_wind(self, state: VehicleState) -> FloatArray | None:
        if self._wind is None:
            return None
        self._wind_velocity = self._wind.velocity(
            self._world().t, state.position, self.plan.wall_distance(state.position)
        )
        return self._wind_velocity

    def _observation(self, state: VehicleState) -> Obs:
        obs: Obs = {}
        self.suite.observation(obs)
        if self.task.has_goal:
            g = self.task.goal(state)
            b = self._goal_limit
            obs["goal"] = np.array(
                [min(b, max(-b, float(g[0]))), min(b, max(-b, float(g[1]))), min(b, max(-b, float(g[2])))],
                dtype=np.float32,
            )
        return obs

    def _info(
        self,
        state: VehicleState,
        t: float,
        terms: dict[str, float],
        reason: str | None,
        out_of_bounds: bool,
    ) -> dict[str, Any]:
        info: dict[str, Any] = {
            "t": float(t),
            "state": state.as_info(),
            "sample_time": dict(self.suite.sample_time),
            "collision": reason is not None and reason != "tipped over",
            "crash_reason": reason or "",
            "out_of_bounds": bool(out_of_bounds),
            "wind": self._wind_velocity.copy(),
        }
        for term, key in self._term_keys:
            info[key] = float(terms.get(term, 0.0))
        if self.task.has_success:
            info["is_success"] = step_success(self.task, state, reason, out_of_bounds)
        return info

    def _laser_points(self, state: VehicleState) -> FloatArray | None:
        laser = self.suite.sensors.get("laser")
        if not isinstance(laser, Laser):
            return None
        ranges = self.suite.values["laser"].astype(np.float64)
        origin, dirs = laser.rays(state)
        ok = ranges > 0.0
        return (origin[:2] + dirs[ok, :2] * ranges[ok, None]).reshape(-1, 2)
