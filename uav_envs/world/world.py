"""The simulated world: one PyBullet client, the static map, vehicles, moving boxes, ray casters.

>>> from uav_envs.world import World
>>> world = World("corner", timestep=1 / 500)
>>> float(world.cast([[2.0, 2.0, -1.0]], [[-1.0, 0.0, 0.0]])[0])  # the south wall at x = 0
2.0
>>> world.close()

Frames follow :mod:`uav_envs.frames`: every argument and result is NED (positions [m]) or
FRD, and the PyBullet z-up world appears only inside this package.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uav_envs.bullet import BulletClient, pybullet, quiet_stdout
from uav_envs.frames import (
    C_FLIP,
    GRAVITY,
    FloatArray,
    bullet_quaternion_to_ned_rotation,
    euler_to_bullet_quaternion,
    euler_to_rotation,
    ned_rotation_to_bullet_quaternion,
)
from uav_envs.maps import FloorPlan, Solid, load_floor_plan
from uav_envs.maps.geometry import Box
from uav_envs.sensors.base import PoseTrack
from uav_envs.state import VehicleState, read_state
from uav_envs.world.body import AirframeModel, push_wrench, spawn_body
from uav_envs.world.raycast import BulletCaster, EmbreeCaster, MovingBoxes, RayCaster
from uav_envs.world.scene import (
    MOVING_GROUP,
    RAY_MASK,
    STATIC_GROUP,
    VEHICLE_GROUP,
    BoxShape,
    box_collision_shape,
    create_floor_body,
    create_static_body,
    solid_colour,
)

#: Default physics rate [Hz] (PyBullet's own default sub-step, 1/240 s).
DEFAULT_PHYSICS_HZ = 240.0


class WorldError(RuntimeError):
    """The world cannot do what was asked (closed, no display for the GUI, unknown body)."""


@dataclass(frozen=True)
class Contact:
    """One contact point of a body with something else, from the last physics step.

    Attributes:
        other: Name of what was touched: a solid's name (``"walls[0] segment 1 piece 0"``,
            ``"floor"``), a moving box's name, or ``"body <id>"`` for another dynamic body.
        kind: The solid's kind (``"wall"``, ``"pillar"``, ``"obstacle"``, ``"floor"``,
            ``"ceiling"``), ``"moving"`` or ``"body"``.
        position: Contact point on the other body, NED [m], shape ``(3,)``.
        normal: Contact normal from the other body towards the queried one, NED, shape ``(3,)``.
        distance: Signed separation (negative: penetration) [m].
        normal_force: Normal force magnitude [N].
    """

    other: str
    kind: str
    position: FloatArray
    normal: FloatArray
    distance: float
    normal_force: float


@dataclass(frozen=True)
class StepResult:
    """What one control step of :meth:`World.advance` leaves.

    Attributes:
        state: Ground-truth state of the body at the end of the step.
        contacts: Its contacts with the static map, gathered after every sub-step.
        specific_force: Mean specific force over the step, FRD [m/s^2], shape ``(3,)``:
            ``f = R^T ((v_k - v_(k-1)) f_step - g e_3)`` with ``f_step`` the step rate (what an
            accelerometer measures, the IMU's input).
    """

    state: VehicleState
    contacts: list[Contact]
    specific_force: FloatArray


#: ``-g e_3`` in NED: the specific force is ``f = R^T (a - g)`` with ``g = (0, 0, +9.781)``.
_MINUS_GRAVITY = np.array([0.0, 0.0, -GRAVITY])


#: A raw pose of a body: PyBullet's z-up position and ``(x, y, z, w)`` quaternion.
PoseRecord = tuple[tuple[float, float, float], tuple[float, float, float, float]]
#: ``after_substep(t, state, pose)`` of :meth:`World.advance`.
SubstepHook = Callable[[float, Callable[[], VehicleState], Callable[[], PoseRecord]], None]
#: Signs that turn a z-up rotation ``R`` into the NED one, ``C R C`` with ``C = diag(1, -1, -1)``.
_FLIP_SIGNS = np.outer([1.0, -1.0, -1.0], [1.0, -1.0, -1.0])


class _SubstepReader:
    """Reads a body's state or pose after one sub-step, each at most once."""

    __slots__ = ("body", "cached", "world")

    def __init__(self, world: World, body: int) -> None:
        self.world = world
        self.body = body
        self.cached: VehicleState | None = None

    def state(self) -> VehicleState:
        if self.cached is None:
            self.cached = self.world.state(self.body)
        return self.cached

    def pose(self) -> PoseRecord:
        return self.world.client.getBasePositionAndOrientation(self.body)


@dataclass
class _Vehicle:
    body: int
    airframe: AirframeModel | None
    #: NED velocity at the end of the last :meth:`World.advance` (or the spawn) [m/s].
    velocity: FloatArray = field(default_factory=lambda: np.zeros(3))
    #: Body-to-NED rotation at the spawn, and the step count then.
    spawn_rotation: FloatArray = field(default_factory=lambda: np.eye(3))
    spawn_step: int = -1


def _shape_key(args: tuple[Any, ...], kwargs: dict[str, Any]) -> str:
    """A hashable key for the arguments of a ``createCollisionShape`` call."""

    def plain(v: Any) -> Any:
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, list | tuple):
            return [plain(x) for x in v]
        return v

    return repr((plain(list(args)), sorted((k, plain(v)) for k, v in kwargs.items())))


class _ShapeCache:
    """Wraps a client so that identical ``createCollisionShape`` calls share one shape.

    PyBullet cannot free a collision shape once a body has used it (``removeCollisionShape``
    refuses even after ``removeBody``), so re-spawning a vehicle on every reset would pile up
    shapes. Spawning through this wrapper reuses the shape made by the first spawn instead.
    """

    def __init__(self, client: Any, cache: dict[str, int]) -> None:
        self._client = client
        self._cache = cache

    def __getattr__(self, name: str) -> Any:
        return getattr(self._client, name)

    def createCollisionShape(self, *args: Any, **kwargs: Any) -> int:
        key = _shape_key(args, kwargs)
        if key not in self._cache:
            self._cache[key] = int(self._client.createCollisionShape(*args, **kwargs))
        return self._cache[key]


class CachedBulletClient(BulletClient):
    """A ``BulletClient`` that binds each PyBullet function to its client once.

    ``BulletClient.__getattr__`` builds a new ``functools.partial`` (after an ``inspect`` check)
    on every attribute access; a physics step makes dozens of such calls. Here the bound function
    is stored on the instance the first time, so later accesses are plain attribute lookups.
    ``disconnect`` is not cached, so that it still marks the client as gone.
    """

    def __getattr__(self, name: str) -> Any:
        attribute = super().__getattr__(name)
        if name != "disconnect" and not name.startswith("__"):
            self.__dict__[name] = attribute
        return attribute


class World:
    """One PyBullet world holding a floor plan's static geometry and the bodies flying in it.

    The world owns a ``BulletClient`` (never the global ``pybullet`` state), so several worlds
    can live in one process. Gravity is ``(0, 0, -g)`` in PyBullet's z-up frame, i.e. ``+g``
    along NED ``z``, with ``g = 9.781 m/s^2`` (Table 4.2).

    Args:
        plan: A :class:`~uav_envs.maps.FloorPlan`, a packaged plan name or a path to a YAML file.
        timestep: Physics sub-step [s] (default ``1 / 240``).
        gui: Open PyBullet's GUI instead of the headless DIRECT mode (needs a display).
        box_shape: PyBullet collision shape of box solids and moving boxes: ``"mesh"`` (their exact
            triangle mesh, the default: PyBullet's ray test then agrees with the fast caster to
            float precision) or ``"box"`` (``GEOM_BOX``, whose iterative ray test is off by up to
            about 1 mm on a few per cent of rays; see :mod:`uav_envs.world.scene`). Mesh shapes
            built from vertices are never freed by PyBullet (about 100 kB per world), so code
            that builds many worlds, one per episode, should use ``"box"``.
        floor_texture: Texture the floor (for cameras and the GUI); without it the world
            builds several times faster.

    Raises:
        WorldError: If ``gui`` is requested without a display, or PyBullet cannot connect.
        ValueError: For a non-positive or non-finite timestep.

    Attributes:
        plan: The floor plan.
        client: The ``BulletClient``.
        timestep: Physics sub-step [s].
        t: Simulated time since the last :meth:`reset` [s].
        moving: The moving boxes, as the fast caster sees them.
        casters: ``{"embree": EmbreeCaster, "pybullet": BulletCaster}``.
    """

    def __init__(
        self,
        plan: FloorPlan | str | Path,
        timestep: float = 1.0 / DEFAULT_PHYSICS_HZ,
        gui: bool = False,
        box_shape: BoxShape = "mesh",
        floor_texture: bool = True,
    ) -> None:
        if isinstance(timestep, bool) or not isinstance(timestep, int | float) or not math.isfinite(timestep):
            raise ValueError(f"timestep must be a finite number of seconds, got {timestep!r}")
        if timestep <= 0.0:
            raise ValueError(f"timestep must be positive, got {timestep}")
        if box_shape not in ("mesh", "box"):
            raise ValueError(f"box_shape must be 'mesh' or 'box', got {box_shape!r}")
        self.box_shape: BoxShape = box_shape
        self.plan: FloorPlan = plan if isinstance(plan, FloorPlan) else load_floor_plan(plan)
        self.timestep: float = float(timestep)
        self.client: Any = self._connect(gui)
        self._closed = False
        self.t: float = 0.0
        self.step_count: int = 0
        self.client.setGravity(0.0, 0.0, -GRAVITY)
        self.client.setTimeStep(self.timestep)
        # Static geometry: one fixed body per solid, so contacts name the solid.
        self._solid_of_body: dict[int, Solid] = {}
        for solid in self.plan.solids:
            if solid.kind == "floor" and isinstance(solid, Box):
                body, self.floor_texture_id = create_floor_body(
                    self.client, solid, self.plan, box_shape, textured=floor_texture
                )
            else:
                body = create_static_body(self.client, solid, solid_colour(solid, self.plan), box_shape)
            self._solid_of_body[body] = solid
        self._vehicles: dict[int, _Vehicle] = {}
        self._shape_cache: dict[str, int] = {}
        self.moving = MovingBoxes()
        self._moving_body: dict[str, int] = {}
        self._moving_initial: dict[str, tuple[FloatArray, FloatArray]] = {}
        self.casters: dict[str, RayCaster] = {
            "embree": EmbreeCaster(self.plan.solids, self.moving),
            "pybullet": BulletCaster(self.client, collision_mask=RAY_MASK),
        }

    @staticmethod
    def _connect(gui: bool) -> Any:
        if gui:
            display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
            if sys.platform.startswith("linux") and not display:
                raise WorldError("World(gui=True) needs a display (DISPLAY is not set); use gui=False")
            mode = pybullet.GUI
        else:
            mode = pybullet.DIRECT
        try:
            with quiet_stdout():
                client = CachedBulletClient(connection_mode=mode)
        except pybullet.error as exc:  # pragma: no cover - depends on the machine
            raise WorldError(f"cannot connect to PyBullet ({'GUI' if gui else 'DIRECT'}): {exc}") from exc
        if client._client < 0:  # pragma: no cover - depends on the machine
            raise WorldError(f"cannot connect to PyBullet ({'GUI' if gui else 'DIRECT'})")
        return client

    # ------------------------------------------------------------------------------ lifetime
    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closed

    def _check_open(self) -> None:
        if self._closed:
            raise WorldError("the world is closed")

    def close(self) -> None:
        """Disconnect from PyBullet. Safe to call more than once."""
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(pybullet.error):
            self.client.disconnect()

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        # At interpreter shutdown the attributes or PyBullet may already be gone.
        with contextlib.suppress(Exception):
            self.close()

    def reset(self) -> None:
        """Start over: remove every vehicle body, put the moving boxes
        back at their initial poses and set the time to zero. The static map stays.

        Add the vehicles again with :meth:`add_vehicle` or :meth:`add_body`.
        """
        self._check_open()
        for body in list(self._vehicles):
            self.remove_body(body)
        for name, (centre, rotation) in self._moving_initial.items():
            self.set_moving_pose(name, centre, rotation=rotation)
        self.t = 0.0
        self.step_count = 0

    # ------------------------------------------------------------------------------ vehicles
    def add_vehicle(
        self, airframe: AirframeModel, position: ArrayLike, euler: ArrayLike = (0.0, 0.0, 0.0)
    ) -> int:
        """Spawn an airframe's body and track it; :meth:`step` then applies its wrench.

        Vehicle bodies are invisible to the lasers (their own scanner would otherwise hit them);
        the environments fly one vehicle at a time.

        Args:
            airframe: A :class:`uav_envs.vehicles.base.Airframe` (any
                :class:`~uav_envs.world.body.AirframeModel`).
            position: NED position of the CG [m], shape ``(3,)``.
            euler: Roll, pitch, yaw [rad], shape ``(3,)``.

        Returns:
            The body id.
        """
        self._check_open()
        body = spawn_body(_ShapeCache(self.client, self._shape_cache), airframe, position, euler)
        self._track(body, airframe)
        vehicle = self._vehicles[body]
        vehicle.velocity = self.state(body).velocity
        vehicle.spawn_rotation = euler_to_rotation(*(float(e) for e in np.asarray(euler, dtype=np.float64)))
        vehicle.spawn_step = self.step_count
        return body

    def set_pose(self, body: int, position_ned: ArrayLike, euler: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Move a tracked body, at rest (PyBullet zeroes its velocity; :meth:`set_velocity` after).

        Args:
            body: A tracked vehicle body.
            position_ned: NED position of the CG [m], shape ``(3,)``.
            euler: Roll, pitch, yaw [rad], shape ``(3,)``.

        Raises:
            WorldError: If the body is not tracked.
        """
        self._check_open()
        vehicle = self._vehicle(body)
        e = np.asarray(euler, dtype=np.float64)
        self.client.resetBasePositionAndOrientation(
            body,
            (C_FLIP @ np.asarray(position_ned, dtype=np.float64)).tolist(),
            euler_to_bullet_quaternion(*e).tolist(),
        )
        vehicle.spawn_step = -1  # set_velocity now reads the attitude back

    def set_velocity(
        self, body: int, velocity_ned: ArrayLike, body_rates: ArrayLike = (0.0, 0.0, 0.0)
    ) -> None:
        """Set a tracked body's velocity and body rates (a start in motion).

        The body rates are turned into the world frame with the body's attitude: right after
        :meth:`add_vehicle` exactly the one it was spawned with, later the current one.

        Args:
            body: A tracked vehicle body.
            velocity_ned: NED velocity [m/s], shape ``(3,)``.
            body_rates: ``(p, q, r)`` [rad/s], shape ``(3,)``.

        Raises:
            WorldError: If the body is not tracked.
        """
        self._check_open()
        vehicle = self._vehicle(body)
        rotation = (
            vehicle.spawn_rotation if vehicle.spawn_step == self.step_count else self.state(body).rotation
        )
        v = np.asarray(velocity_ned, dtype=np.float64)
        w = np.asarray(body_rates, dtype=np.float64)
        self.client.resetBaseVelocity(body, (C_FLIP @ v).tolist(), (C_FLIP @ (rotation @ w)).tolist())
        vehicle.velocity = self.state(body).velocity

    def add_body(self, body: int) -> int:
        """Track a dynamic body created directly in :attr:`client` (no airframe model).

        Create its collision shape once and reuse it across resets: PyBullet cannot free a
        shape that a body has used.

        Args:
            body: Its PyBullet id.

        Returns:
            ``body``.
        """
        self._check_open()
        self._track(int(body), None)
        return int(body)

    def add_simple_body(
        self,
        mass: float = 1.0,
        half_extents: ArrayLike = (0.1, 0.1, 0.05),
        position: ArrayLike = (0.0, 0.0, -1.0),
        euler: ArrayLike = (0.0, 0.0, 0.0),
    ) -> int:
        """Create and track a plain box body (tests and benchmarks without an airframe).

        Like the vehicles, such a body is in the vehicle collision group, which the lasers do not
        see (a scanner must not see its own airframe). Obstacles that move and must be seen are
        moving boxes (:meth:`add_moving_box`), which both ray casters intersect.

        Args:
            mass: [kg].
            half_extents: Half sizes along FRD ``(x, y, z)`` [m].
            position: NED position [m].
            euler: Roll, pitch, yaw [rad].
        """
        self._check_open()
        half = [float(h) for h in np.asarray(half_extents, dtype=np.float64)]
        shape = _ShapeCache(self.client, self._shape_cache).createCollisionShape(
            self.client.GEOM_BOX, halfExtents=half
        )
        e = np.asarray(euler, dtype=np.float64)
        body = self.client.createMultiBody(
            baseMass=float(mass),
            baseCollisionShapeIndex=shape,
            basePosition=(C_FLIP @ np.asarray(position, dtype=np.float64)).tolist(),
            baseOrientation=ned_rotation_to_bullet_quaternion(euler_to_rotation(*e)).tolist(),
        )
        # No artificial damping, as for the airframes: drag belongs to the vehicle models.
        self.client.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0)
        return self.add_body(int(body))

    def _vehicle(self, body: int) -> _Vehicle:
        vehicle = self._vehicles.get(body)
        if vehicle is None:
            raise WorldError(
                f"body {body} is not a vehicle of this world; vehicles: {sorted(self._vehicles)}"
            )
        return vehicle

    def _track(self, body: int, airframe: AirframeModel | None) -> None:
        # Vehicles collide with everything but are invisible to the lasers' rays.
        self.client.setCollisionFilterGroupMask(body, -1, VEHICLE_GROUP, -1)
        self._vehicles[body] = _Vehicle(body, airframe)

    def remove_body(self, body: int) -> None:
        """Remove a tracked vehicle body (its collision shape stays cached for the next spawn).

        Raises:
            WorldError: If the body is not tracked.
        """
        self._check_open()
        if body not in self._vehicles:
            raise WorldError(
                f"body {body} is not a vehicle of this world; vehicles: {sorted(self._vehicles)}"
            )
        del self._vehicles[body]
        self.client.removeBody(body)

    @property
    def vehicles(self) -> tuple[int, ...]:
        """Ids of the tracked vehicle bodies."""
        return tuple(self._vehicles)

    def state(self, body: int) -> VehicleState:
        """Ground-truth NED/FRD state of a body (:func:`uav_envs.state.read_state`)."""
        self._check_open()
        return read_state(self.client, body)

    # --------------------------------------------------------------------------- moving boxes
    def add_moving_box(
        self,
        name: str,
        size: ArrayLike,
        position: ArrayLike,
        euler: ArrayLike = (0.0, 0.0, 0.0),
        rgba: tuple[float, float, float, float] = (0.3, 0.5, 0.8, 1.0),
    ) -> int:
        """Add a box whose pose can be set at any time (a door, a person, a moving target).

        It is a kinematic body: it does not fall or get pushed, vehicles collide with it and
        lasers see it. :meth:`reset` returns it to the pose given here.

        Args:
            name: Unique name (contacts report it).
            size: Full extents along its axes ``(x, y, z)`` [m], shape ``(3,)``.
            position: NED centre [m], shape ``(3,)``.
            euler: Roll, pitch, yaw of its axes (eq. (4.1)) [rad], shape ``(3,)``.
            rgba: Visual colour.

        Returns:
            The body id.
        """
        self._check_open()
        if name in self._moving_body or any(s.name == name for s in self.plan.solids):
            raise WorldError(f"the name {name!r} is already used in this world")
        half = 0.5 * np.asarray(size, dtype=np.float64)
        if half.shape != (3,) or not np.all(half > 0.0):
            raise ValueError(f"size must be 3 positive numbers, got {size!r}")
        centre = np.asarray(position, dtype=np.float64)
        rotation = euler_to_rotation(*np.asarray(euler, dtype=np.float64))
        collision = box_collision_shape(self.client, half.tolist(), self.box_shape)
        visual = int(
            self.client.createVisualShape(
                self.client.GEOM_BOX, halfExtents=half.tolist(), rgbaColor=list(rgba)
            )
        )
        body = int(
            self.client.createMultiBody(
                baseMass=0.0,
                baseCollisionShapeIndex=collision,
                baseVisualShapeIndex=visual,
                basePosition=(C_FLIP @ centre).tolist(),
                baseOrientation=ned_rotation_to_bullet_quaternion(rotation).tolist(),
            )
        )
        self.client.setCollisionFilterGroupMask(body, -1, MOVING_GROUP, -1)
        self.moving.add(name, half, centre, rotation)
        self._moving_body[name] = body
        self._moving_initial[name] = (centre.copy(), rotation.copy())
        return body

    def set_moving_pose(
        self,
        name: str,
        position: ArrayLike,
        euler: ArrayLike | None = None,
        rotation: ArrayLike | None = None,
    ) -> None:
        """Move a moving box (seen at once by both casters and by contacts after the next step).

        Args:
            name: The box.
            position: NED centre [m], shape ``(3,)``.
            euler: Roll, pitch, yaw [rad] (or give ``rotation``; default: keep the orientation).
            rotation: Box-to-NED rotation, shape ``(3, 3)``.
        """
        self._check_open()
        if name not in self._moving_body:
            raise WorldError(f"no moving box {name!r}; moving boxes: {sorted(self._moving_body)}")
        centre = np.asarray(position, dtype=np.float64)
        if rotation is not None:
            rot = np.asarray(rotation, dtype=np.float64)
        elif euler is not None:
            rot = euler_to_rotation(*np.asarray(euler, dtype=np.float64))
        else:
            rot = self.moving.pose(name)[1]
        self.client.resetBasePositionAndOrientation(
            self._moving_body[name],
            (C_FLIP @ centre).tolist(),
            ned_rotation_to_bullet_quaternion(rot).tolist(),
        )
        self.moving.set_pose(name, centre, rot)

    def remove_moving_box(self, name: str) -> None:
        """Remove a moving box."""
        self._check_open()
        if name not in self._moving_body:
            raise WorldError(f"no moving box {name!r}; moving boxes: {sorted(self._moving_body)}")
        self.client.removeBody(self._moving_body.pop(name))
        self._moving_initial.pop(name)
        self.moving.remove(name)

    # -------------------------------------------------------------------------------- physics
    def step(self, wind_ned: FloatArray | None = None) -> None:
        """Advance one physics sub-step: apply each airframe's wrench, then ``stepSimulation``.

        Args:
            wind_ned: Wind velocity NED [m/s], shape ``(3,)``, passed to the airframes.
        """
        self._check_open()
        client, dt = self.client, self.timestep
        for v in self._vehicles.values():
            if v.airframe is not None:
                push_wrench(client, v.body, v.airframe, dt, wind_ned)
        client.stepSimulation()
        self.step_count += 1
        self.t = self.step_count * self.timestep

    def advance(
        self,
        body: int,
        substeps: int,
        wind_ned: FloatArray | None = None,
        step_hz: float | None = None,
        after_substep: SubstepHook | None = None,
    ) -> StepResult:
        """Run one control step of ``substeps`` physics sub-steps and report on ``body``.

        Args:
            body: A tracked vehicle body.
            substeps: Physics sub-steps in the step.
            wind_ned: Wind velocity NED [m/s], shape ``(3,)``, held for the whole step.
            step_hz: The step rate for the specific force's finite difference [Hz]; default
                ``1 / (substeps * timestep)``.
            after_substep: Called after every sub-step as ``after_substep(t, state, pose)``
                with the time [s] and two readers of the body: ``state()`` its
                :class:`~uav_envs.state.VehicleState` (read at most once a sub-step), ``pose()``
                a raw pose record, cheap to take, that :meth:`pose_track` turns into NED poses
                (the sensors' sampling on the physics grid).

        Returns:
            The state, the contacts with the static map and the mean specific force.

        Raises:
            WorldError: If the body is not tracked or the world is closed.
        """
        self._vehicle(body)
        rate = 1.0 / (substeps * self.timestep) if step_hz is None else step_hz
        contacts: list[Contact] = []
        read: _SubstepReader | None = None
        for _ in range(substeps):
            self.step(wind_ned)
            if self.touches_static(body):
                contacts.extend(self.contacts(body))
            if after_substep is not None:
                read = _SubstepReader(self, body)
                after_substep(self.t, read.state, read.pose)
        state = read.cached if read is not None and read.cached is not None else self.state(body)
        return self.finish_advance(body, state, contacts, rate)

    def substep_reader(self, body: int) -> _SubstepReader:
        """The readers ``state()`` / ``pose()`` of ``body`` that :meth:`advance` hands its
        ``after_substep`` hook (one per sub-step; the state is read at most once)."""
        return _SubstepReader(self, body)

    def finish_advance(
        self, body: int, state: VehicleState, contacts: list[Contact], rate: float
    ) -> StepResult:
        """The end of a control step of :meth:`advance`, for a caller that ran its sub-steps itself.

        Args:
            body: A tracked vehicle body.
            state: Its state after the last sub-step.
            contacts: Its contacts with the static map gathered after the sub-steps.
            rate: The step rate of the specific force's finite difference [Hz].

        Returns:
            The step's :class:`StepResult` (the specific force differences the velocity against
            the one at the end of the previous step, which this then records).
        """
        vehicle = self._vehicle(body)
        specific_force = state.rotation.T @ ((state.velocity - vehicle.velocity) * rate + _MINUS_GRAVITY)
        vehicle.velocity = state.velocity
        return StepResult(state, contacts, specific_force)

    def pose(self, body: int) -> tuple[FloatArray, FloatArray]:
        """NED position [m] ``(3,)`` and body-to-NED rotation ``(3, 3)`` of a body (no velocities)."""
        self._check_open()
        pos, quat = self.client.getBasePositionAndOrientation(body)
        return C_FLIP @ np.asarray(pos, dtype=np.float64), bullet_quaternion_to_ned_rotation(quat)

    def pose_track(self, times: ArrayLike, records: list[PoseRecord]) -> PoseTrack:
        """The NED poses of raw pose records (``pose()`` of :meth:`advance`), all at once.

        Args:
            times: Their times [s], shape ``(m,)``.
            records: The records, ``m`` of them.

        Returns:
            The :class:`~uav_envs.sensors.base.PoseTrack`: NED positions ``(m, 3)`` and
            body-to-NED rotations ``(m, 3, 3)`` (those of :meth:`pose`).
        """
        matrix = self.client.getMatrixFromQuaternion
        pos = np.array([r[0] for r in records], dtype=np.float64) * _FLIP_SIGNS[0]
        rot = np.array([matrix(r[1]) for r in records], dtype=np.float64).reshape(-1, 3, 3)
        return PoseTrack(np.asarray(times, dtype=np.float64), pos, rot * _FLIP_SIGNS)

    def observe(self, body: int) -> StepResult:
        """The body's state without stepping, with the specific force of an unaccelerated body
        (``R^T (-g e_3)``, what the IMU reads at a start) and no contacts.

        Raises:
            WorldError: If the body is not tracked or the world is closed.
        """
        vehicle = self._vehicle(body)
        state = self.state(body)
        vehicle.velocity = state.velocity
        return StepResult(state, [], state.rotation.T @ _MINUS_GRAVITY)

    def look_at(
        self, target_ned: ArrayLike, distance: float = 3.0, yaw_deg: float = 0.0, pitch_deg: float = -45.0
    ) -> None:
        """Point the GUI's camera at an NED point (``render_mode="human"``).

        Args:
            target_ned: The point the view is centred on [m], shape ``(3,)``.
            distance: Camera distance from it [m].
            yaw_deg: Camera yaw [deg].
            pitch_deg: Camera pitch [deg] (negative: looking down).
        """
        self._check_open()
        target = (C_FLIP @ np.asarray(target_ned, dtype=np.float64)).tolist()
        self.client.resetDebugVisualizerCamera(distance, yaw_deg, pitch_deg, target)

    # ------------------------------------------------------------------------------- contacts
    def solid_of(self, body: int) -> Solid | None:
        """The static solid a PyBullet body id stands for, or ``None``."""
        return self._solid_of_body.get(body)

    def name_of(self, body: int) -> str:
        """What contacts call a body: a solid's or moving box's name, else ``"body <id>"``."""
        solid = self._solid_of_body.get(body)
        if solid is not None:
            return solid.name
        for name, b in self._moving_body.items():
            if b == body:
                return name
        return f"body {body}"

    def _kind_of(self, body: int) -> str:
        solid = self._solid_of_body.get(body)
        if solid is not None:
            return solid.kind
        return "moving" if body in self._moving_body.values() else "body"

    def contacts(self, body: int) -> list[Contact]:
        """Contact points of ``body`` found in the last physics step.

        Args:
            body: A PyBullet body id (usually a vehicle).
        """
        self._check_open()
        out: list[Contact] = []
        for c in self.client.getContactPoints(bodyA=body):
            other = int(c[2])
            out.append(
                Contact(
                    other=self.name_of(other),
                    kind=self._kind_of(other),
                    position=C_FLIP @ np.asarray(c[6], dtype=np.float64),
                    normal=C_FLIP @ np.asarray(c[7], dtype=np.float64),
                    distance=float(c[8]),
                    normal_force=float(c[9]),
                )
            )
        return out

    def touched(self, body: int, static_only: bool = False) -> set[str]:
        """Names of everything ``body`` touched in the last physics step.

        Args:
            body: A PyBullet body id.
            static_only: Only static solids of the map (not moving boxes or other bodies).
        """
        return {c.other for c in self.contacts(body) if not static_only or c.kind not in ("moving", "body")}

    def touches_static(self, body: int) -> bool:
        """Whether ``body`` touched the static map geometry in the last physics step."""
        self._check_open()
        return any(int(c[2]) in self._solid_of_body for c in self.client.getContactPoints(bodyA=body))

    @property
    def static_bodies(self) -> dict[int, Solid]:
        """PyBullet body id -> static solid (a copy)."""
        return dict(self._solid_of_body)

    # ---------------------------------------------------------------------------- ray casting
    def caster(self, backend: str = "embree") -> RayCaster:
        """A ray caster by name: ``"embree"`` (fast) or ``"pybullet"`` (reference).

        Raises:
            KeyError: For an unknown name (the message lists the known ones).
        """
        try:
            return self.casters[backend]
        except KeyError:
            raise KeyError(f"unknown ray caster {backend!r}; known: {sorted(self.casters)}") from None

    def cast(
        self, origins: ArrayLike, directions: ArrayLike, max_range: float = math.inf, backend: str = "embree"
    ) -> FloatArray:
        """Cast rays against the static map and the moving boxes (vehicles are not seen).

        Args:
            origins: NED [m], shape ``(n, 3)`` or ``(3,)``.
            directions: Unit NED vectors, shape ``(n, 3)``.
            max_range: [m].
            backend: ``"embree"`` or ``"pybullet"``.

        Returns:
            Distances [m], shape ``(n,)``, ``inf`` where nothing is hit within ``max_range``.
        """
        self._check_open()
        return self.caster(backend).cast(origins, directions, max_range)


__all__ = ["DEFAULT_PHYSICS_HZ", "STATIC_GROUP", "Contact", "StepResult", "World", "WorldError"]
