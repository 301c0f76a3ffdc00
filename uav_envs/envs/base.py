"""The shared environment machinery: world, airframe, sensors and task put together.

:class:`UavEnv` is the ``gymnasium.Env`` every task environment derives from. It does the
composition and the multi-rate loop only; what the vehicle is asked to do lives in a
:class:`~uav_envs.tasks.base.Task`, the sensors in a :class:`~uav_envs.envs.suite.SensorSuite`,
the drawing in :class:`~uav_envs.envs.render.TopDownRenderer`. A subclass is a thin class that
builds its task and documents the result (the spec sheets live on the subclasses).

One step (:meth:`UavEnv.step`) of ``1 / control_hz`` seconds:

1. the four sticks are validated and held by the airframe (a NaN or a wrong shape raises);
2. the wind velocity is drawn once for the step (if ``wind > 0``);
3. ``physics_hz / control_hz`` physics sub-steps run: the airframe applies its wrench, PyBullet
   integrates; contacts with static geometry are gathered after every sub-step;
4. the state is read; the specific force for the IMU is the mean over the step,
   ``f = R^T ((v_k - v_(k-1)) / dt - g e_3)``;
5. due sensors sample, the others hold;
6. the task prices the step; a crash or leaving the bounds terminates, as does the task's own
   end (a final goal); the time limit (the registration's ``max_episode_steps``) truncates.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from uav_envs.envs import config
from uav_envs.envs.render import TopDownRenderer
from uav_envs.envs.suite import SensorSuite
from uav_envs.frames import C_FLIP, GRAVITY, FloatArray
from uav_envs.maps import FloorPlan, load_floor_plan
from uav_envs.sensors.barometer import Barometer
from uav_envs.sensors.base import Sensor, SensorContext
from uav_envs.sensors.camera import Camera
from uav_envs.sensors.imu import Imu
from uav_envs.sensors.laser import Laser, airframe_laser
from uav_envs.state import VehicleState
from uav_envs.tasks.base import StepContext, Task
from uav_envs.tasks.crash import CrashRules, crash_reason
from uav_envs.vehicles.base import Airframe
from uav_envs.vehicles.wind import GustModel
from uav_envs.world import Contact, World, WorldError
from uav_envs.world.scene import BoxShape

Obs = dict[str, NDArray[Any]]

#: Observation keys in the order of the documentation.
SENSOR_KEYS = ("laser", "imu", "baro", "camera", "height_laser")


def _wall_segments(plan: FloorPlan) -> FloatArray:
    lines = plan.wall_lines(height=1.0)
    return np.asarray(lines, dtype=np.float64).reshape(-1, 2, 2)


#: The constructor keywords every environment shares; :class:`UavEnv` takes them by name.
COMMON_KEYWORDS: tuple[str, ...] = (
    "airframe",
    "floor_plan",
    "laser",
    "camera",
    "imu",
    "height_laser",
    "noise",
    "wind",
    "domain_randomization",
    "control_hz",
    "physics_hz",
    "render_mode",
)


def constructor_keywords(frame_locals: dict[str, Any]) -> dict[str, Any]:
    """A task environment's constructor keywords, from ``locals()`` at the top of its ``__init__``
    (kept for pickling and copying)."""
    return {k: v for k, v in frame_locals.items() if k not in ("self", "__class__")}


def common_keywords(init_kwargs: dict[str, Any], **overrides: Any) -> dict[str, Any]:
    """The :data:`COMMON_KEYWORDS` of ``init_kwargs`` for :class:`UavEnv`, with ``overrides``."""
    return {**{k: init_kwargs[k] for k in COMMON_KEYWORDS}, **overrides}


def has_display() -> bool:
    """Whether a window can be opened here (the PyBullet GUI of ``render_mode="human"`` needs one)."""
    return not sys.platform.startswith("linux") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    )


class UavEnv(gymnasium.Env[Obs, NDArray[np.float32]]):
    """A UAV in a floor plan, observed through its sensors and flown by four sticks.

    Not registered itself: see the task environments (:class:`uav_envs.envs.HoverEnv` and the
    others) for the full specification and the keyword arguments.

    Args:
        task: What the vehicle is asked to do.
        init_kwargs: The subclass's constructor keywords (to rebuild the environment when it is
            unpickled or deep-copied).
        airframe: ``"quadrotor"`` or ``"coaxial"``.
        floor_plan: Packaged plan name or path to a YAML file.
        laser: Laser preset, ``"default"`` (the airframe's) or ``None`` (no laser).
        camera: ``None``, ``"down"`` or ``"forward"``.
        imu: IMU preset or ``"default"``.
        height_laser: Add the vertical height laser of section 9.2.2.
        noise: ``False`` turns all sensor noise off, ``True`` is nominal, a number scales it.
        wind: Gust intensity [m/s] of :class:`~uav_envs.vehicles.wind.GustModel`; 0 turns it off.
        domain_randomization: ``False``, ``True`` (default bounds) or a
            :class:`~uav_envs.vehicles.base.RandomizationBounds`.
        control_hz: Control rate, one step [Hz].
        physics_hz: Physics rate [Hz], an integer multiple of ``control_hz`` and at least half the
            airframe's converged rate; ``None`` for the airframe's default.
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 50}  # noqa: RUF012
    #: PyBullet collision shape of the plan's boxes (see :class:`~uav_envs.world.World`).
    box_shape: BoxShape = "mesh"

    def __init__(
        self,
        task: Task,
        init_kwargs: dict[str, Any],
        *,
        airframe: str,
        floor_plan: str | Path | FloorPlan,
        laser: str | None,
        camera: str | None,
        imu: str,
        height_laser: bool,
        noise: bool | float,
        wind: float,
        domain_randomization: Any,
        control_hz: float,
        physics_hz: float | None,
        render_mode: str | None,
    ) -> None:
        self._init_kwargs = dict(init_kwargs)
        self.world: World | None = None
        if render_mode not in (None, "human", "rgb_array"):
            raise config.EnvConfigError(
                f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.profile = config.airframe_profile(airframe)
        self.control_hz, self.physics_hz, self.substeps = config.check_rates(
            control_hz, self.profile.physics_hz if physics_hz is None else physics_hz
        )
        floor = 0.5 * self.profile.physics_hz
        if self.physics_hz < floor:
            raise config.EnvConfigError(
                f"physics_hz ({self.physics_hz:g}) is too low for the {airframe}: below {floor:g} Hz "
                f"(half its converged {self.profile.physics_hz} Hz) the model's response is wrong"
            )
        self.dt = 1.0 / self.control_hz
        self.noise_scale = config.noise_scale(noise)
        self.wind_intensity = config.wind_intensity(wind)
        self.randomization = config.randomization_bounds(domain_randomization)
        self.task = task
        laser_spec = config.laser_preset(laser, self.profile)
        imu_name = config.imu_preset(imu, self.profile)
        camera_mount = config.camera_mount_name(camera)
        self.height_laser = config.check_flag(height_laser, "height_laser")
        self.plan = floor_plan if isinstance(floor_plan, FloorPlan) else load_floor_plan(floor_plan)
        self.crash_rules = CrashRules()

        sensors: dict[str, Sensor] = {}
        s = self.noise_scale
        if laser_spec is not None:
            sensors["laser"] = airframe_laser(self.profile.name, spec=laser_spec, noise_scale=s)
        sensors["imu"] = Imu(imu_name, noise_scale=s)
        sensors["baro"] = Barometer(noise_scale=s)
        if camera_mount is not None:
            sensors["camera"] = Camera(self.profile.camera, mount=camera_mount, noise_scale=s)
        if self.height_laser:
            spec = laser_spec if laser_spec is not None else config.laser_preset(config.DEFAULT, self.profile)
            assert spec is not None
            sensors["height_laser"] = Laser.height_scanner(spec, noise_scale=s)
        self.suite = SensorSuite(sensors)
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

        self._nominal: Airframe = self.profile.factory()
        self.airframe: Airframe = self._nominal
        self.body = -1
        self._state: VehicleState | None = None
        self._prev_velocity = np.zeros(3)
        self._prev_action = np.zeros(4)
        self._wind: GustModel | None = None
        self._wind_velocity = np.zeros(3)
        self._walls: FloatArray | None = None
        self._trail: list[tuple[float, float]] = []
        self._renderer: TopDownRenderer | None = None
        # The specific force is f = R^T (a - g), with g = (0, 0, +9.781) in NED.
        self._minus_gravity = np.array([0.0, 0.0, -GRAVITY])
        self._open_world(self.plan)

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
        self._walls = None
        self._renderer = None
        self.body = -1

    def _episode_plan(self, rng: np.random.Generator) -> FloorPlan:
        """The floor plan of the next episode (default: the same one every episode)."""
        return self.plan

    # ------------------------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Start an episode; ``seed`` seeds everything (start, sensors, wind, randomisation).

        Returns:
            The first observation and ``info`` (see the task environment's spec sheet).
        """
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
        start = self.task.reset(self.plan, rng)
        self.body = world.add_vehicle(self.airframe, start.position, start.euler)
        if np.any(start.velocity) or np.any(start.body_rates):
            rot = VehicleState.from_euler(euler=start.euler).rotation
            world.client.resetBaseVelocity(
                self.body, (C_FLIP @ start.velocity).tolist(), (C_FLIP @ (rot @ start.body_rates)).tolist()
            )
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
        state = world.state(self.body)
        self._state = state
        self._prev_velocity = state.velocity
        self.suite.update(SensorContext(0.0, world, state, state.rotation.T @ self._minus_gravity))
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
        sticks = self.airframe.set_sticks(action)
        wind = self._draw_wind(self._state)
        body = self.body
        contacts: list[Contact] = []
        for _ in range(self.substeps):
            world.step(wind)
            if world.touches_static(body):
                contacts.extend(world.contacts(body))
        state = world.state(body)
        t = world.t
        specific_force = state.rotation.T @ (
            (state.velocity - self._prev_velocity) * self.control_hz + self._minus_gravity
        )
        self._prev_velocity = state.velocity
        self._state = state
        self.suite.update(SensorContext(t, world, state, specific_force))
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
                target = (C_FLIP @ self._state.position).tolist()
                self.world.client.resetDebugVisualizerCamera(3.0, 0.0, -45.0, target)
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
        return {"init_kwargs": self._init_kwargs}

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild from the constructor keywords (a fresh environment: call :meth:`reset`)."""
        type(self).__init__(self, **state["init_kwargs"])

    # -------------------------------------------------------------------------- internals
    def _world(self) -> World:
        if self.world is None or self.world.closed:
            raise WorldError(f"{type(self).__name__} is closed")
        return self.world

    def _tilted(self, state: VehicleState) -> bool:
        m = self.crash_rules.max_tilt
        return abs(float(state.euler[0])) > m or abs(float(state.euler[1])) > m

    def _wall_distance(self, position: FloatArray) -> float | None:
        if self._walls is None:
            self._walls = _wall_segments(self.plan)
        if len(self._walls) == 0:
            return None
        a = self._walls[:, 0]
        d = self._walls[:, 1] - a
        q = position[:2]
        t = np.clip(np.einsum("ij,ij->i", q - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
        foot = a + d * t[:, None]
        return float(np.min(np.hypot(q[0] - foot[:, 0], q[1] - foot[:, 1])))

    def _draw_wind(self, state: VehicleState) -> FloatArray | None:
        if self._wind is None:
            return None
        self._wind_velocity = self._wind.velocity(
            self._world().t, state.position, self._wall_distance(state.position)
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
            info["is_success"] = bool(self.task.success(state))
        return info

    def _laser_points(self, state: VehicleState) -> FloatArray | None:
        laser = self.suite.sensors.get("laser")
        if not isinstance(laser, Laser):
            return None
        ranges = self.suite.values["laser"].astype(np.float64)
        origin, dirs = laser.rays(state)
        ok = ranges > 0.0
        return (origin[:2] + dirs[ok, :2] * ranges[ok, None]).reshape(-1, 2)
