"""The SAFMC 2013 mission environment ``uav_envs/QuadSAFMC-v0`` and its payload-release wrapper."""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from uav_envs.envs import spec
from uav_envs.envs.base import Obs, UavEnv
from uav_envs.frames import C_FLIP, FloatArray
from uav_envs.tasks.safmc import PHASES, SAFMCTask, SAFMCWeights
from uav_envs.vehicles.base import StickInputError, validate_sticks
from uav_envs.world import World
from uav_envs.world.world import _ShapeCache

#: Time limit of the registered id [steps at 50 Hz].
MAX_EPISODE_STEPS = 6000
#: The payload: a ball of this diameter [m] and mass [kg] (a bean bag's size; its mass is part
#: of the vehicle's take-off mass while carried, so releasing it does not change the vehicle).
PAYLOAD_SIZE = 0.1
PAYLOAD_MASS = 0.2
#: Rolling and spinning friction of the ball [m] (PyBullet's coefficients).
PAYLOAD_ROLLING_FRICTION = 0.01
#: Gap between the bottom of the vehicle's collision cylinder and the top of the payload [m].
PAYLOAD_GAP = 0.01
#: The task's own end, for the spec sheet.
_ENDS = ", and when the vehicle has landed after the release with the payload at rest"


def spawn_payload(world: World, position: FloatArray, velocity: FloatArray, ignore: int | None = None) -> int:
    """Create the payload ball in a world, moving, under PyBullet's gravity and contacts.

    A ball, not a cube: PyBullet resolves a sphere on the floor's triangle mesh cleanly, where a
    cube landing flat tips and slides on the mesh's contact points by centimetres. Its rolling
    and spinning friction stop it within a few centimetres, as a bean bag would.

    Args:
        world: The world.
        position: NED position of the ball's centre [m], shape ``(3,)``.
        velocity: Its NED velocity [m/s], shape ``(3,)``.
        ignore: A body the payload does not collide with (the vehicle that drops it).

    Returns:
        The payload's body id (tracked by the world, removed by its ``reset``).
    """
    client = world.client
    # One shape per world, reused by every episode's payload (PyBullet cannot free used shapes).
    shape = _ShapeCache(client, world._shape_cache).createCollisionShape(
        client.GEOM_SPHERE, radius=0.5 * PAYLOAD_SIZE
    )
    body = client.createMultiBody(
        baseMass=PAYLOAD_MASS,
        baseCollisionShapeIndex=shape,
        basePosition=(C_FLIP @ np.asarray(position, dtype=np.float64)).tolist(),
    )
    client.changeDynamics(
        body,
        -1,
        linearDamping=0.0,
        angularDamping=0.0,
        lateralFriction=1.0,
        rollingFriction=PAYLOAD_ROLLING_FRICTION,
        spinningFriction=PAYLOAD_ROLLING_FRICTION,
        restitution=0.0,
    )
    world.add_body(int(body))
    if ignore is not None:
        client.setCollisionFilterPair(body, ignore, -1, -1, 0)
    world.set_velocity(body, velocity)
    return int(body)


class SAFMCEnv(UavEnv):
    __doc__ = f"""Take off, fly through the window, drop the payload on the target, land (section 9.4).

    ## Description

    The 2013 Singapore Amazing Flying Machine Competition, category D2, that the thesis's
    quadrotor won (Figs. 9.10-9.12), on the packaged plan ``safmc2013``: an arena of walls at
    multiples of 45 deg, split by a partition whose only passage is a window 1.5 m wide (sill
    0.9 m, lintel 2.1 m). The vehicle starts on the floor at the take-off point (start
    ``takeoff``), climbs to 1.5 m, follows the plan's ``mission`` path through the window and
    round a diagonal baffle to the release point 1.5 m above the target mat (1 m across), drops
    the payload and lands beside the mat at the plan's ``landing`` goal (the mat is an
    obstacle: touching it is a crash). The goal entry is the next waypoint; after the release,
    the point ``land_height`` above the floor at the landing goal.

    The payload is a ball {PAYLOAD_SIZE:g} m across of {PAYLOAD_MASS:g} kg. While carried it is part of the
    airframe (its mass is in the take-off mass); released, it becomes a PyBullet body that
    starts right below the vehicle's collision cylinder with the vehicle's velocity and falls
    under gravity and contacts (it does not collide with the vehicle). How it is released is the
    ``payload_release`` keyword, so that the action stays the four sticks:

    * ``"auto_over_target"`` (default): when the vehicle, having reached the last waypoint, is
      within ``release_radius`` (0.15 m) of the target's centre horizontally and slower than
      ``release_speed`` (0.1 m/s), as the competition's release servo fired on the flight
      computer's position estimate;
    * ``"action"``: only on request, by ``env.unwrapped.release_payload()`` or through the
      :class:`PayloadReleaseAction` wrapper, whose ``Box(-1, 1, (5,))`` action releases the
      payload when its fifth entry exceeds 0.5.

    The phase (``info["phase"]``): {", ".join(f"``{p}``" for p in PHASES)}
    (:mod:`uav_envs.tasks.safmc`). The registered id carries the vertical height laser
    (``height_laser=True``) of section 9.2.2.

    ## Action Space

{spec.ACTION_SPACE}

    ## Observation Space

{spec.OBSERVATION_SPACE}
{spec.GOAL_ENTRY.format(what="the current aim (waypoint, then landing point)")}

    ## Rewards

    A sum of named terms (each also ``info["reward_<term>"]``), per step of ``dt`` seconds, with
    ``D`` the distance to the current aim: ``alive = alive_bonus dt``;
    ``progress = progress_weight (D_prev - D)``; ``waypoint = waypoint_bonus`` per waypoint
    reached; ``window = window_bonus`` when the window is passed;
    ``drop = drop_bonus max(0, 1 - e / success_radius)`` when the payload comes to rest, ``e``
    the drop error; ``land = land_bonus`` on landing after the release;
    ``action = -action_weight |a - a_prev|^2``; ``crash = -crash_penalty``
    (see :mod:`uav_envs.tasks.safmc`).

    ## Starting State

    On the floor at the ``takeoff`` start, perturbed uniformly by up to 0.1 m horizontally and
    0.1 rad in heading; level, at rest, at the airframe's hover trim.

    ## Episode End

{spec.episode_end(_ENDS, MAX_EPISODE_STEPS)}

    ``info["is_success"]``: the payload at rest within ``success_radius`` (0.5 m, the mat's
    radius) of the target's centre, and the vehicle landed after the release without a crash.

{spec.INFO.format(success=", ``is_success`` (False on a step that crashed or left the bounds)")}
    Also ``phase`` (str), ``window_passed``, ``payload_released``, ``payload_landed`` (bools),
    ``payload_position`` (NED [m]; while carried, right below the vehicle) and ``drop_error_m``
    (the horizontal distance of the payload at rest from the target's centre [m]; ``inf`` until
    it rests, so that the info holds no NaN).

    ## Arguments

    ``gymnasium.make("uav_envs/QuadSAFMC-v0", **kwargs)`` forwards these keywords:

{spec.common_arguments("safmc2013")}
    payload_release: ``"auto_over_target"`` (default) or ``"action"`` (above).
    reach_radius: Distance at which a waypoint is reached [m] (0.3).
    release_radius: Horizontal distance from the target's centre of the automatic release [m] (0.15).
    release_speed: Highest vehicle speed of the automatic release [m/s] (0.1).
    success_radius: Largest drop error of a success [m] (0.5).
    land_height: CG height below which a vehicle slower than ``land_speed`` has landed [m] (0.3).
    land_speed: Highest speed of a landed vehicle [m/s] (0.1).
{spec.weight_arguments(SAFMCWeights)}

{spec.ERRORS}

    ## Version History

{spec.VERSION_HISTORY}
    """

    weights_type = SAFMCWeights
    default_floor_plan = "safmc2013"

    def make_task(
        self,
        weights: SAFMCWeights,
        *,
        payload_release: str = "auto_over_target",
        reach_radius: float = 0.3,
        release_radius: float = 0.15,
        release_speed: float = 0.1,
        success_radius: float = 0.5,
        land_height: float = 0.3,
        land_speed: float = 0.1,
    ) -> SAFMCTask:
        """The mission task (:class:`~uav_envs.tasks.safmc.SAFMCTask`)."""
        task = SAFMCTask(
            weights,
            payload_release=payload_release,
            reach_radius=reach_radius,
            release_radius=release_radius,
            release_speed=release_speed,
            success_radius=success_radius,
            land_height=land_height,
            land_speed=land_speed,
        )
        task.payload_state = self._payload_state
        self.payload = -1
        return task

    # --------------------------------------------------------------------------- payload
    @property
    def safmc(self) -> SAFMCTask:
        """The task, typed."""
        assert isinstance(self.task, SAFMCTask)
        return self.task

    def _payload_state(self) -> tuple[FloatArray, FloatArray] | None:
        if self.payload < 0:
            return None
        s = self._world().state(self.payload)
        return s.position, s.velocity

    def _payload_offset(self) -> float:
        """NED ``z`` of the carried payload's centre below the vehicle's CG [m]."""
        return 0.5 * float(self.airframe.collision.height) + PAYLOAD_GAP + 0.5 * PAYLOAD_SIZE

    def release_payload(self) -> bool:
        """Release the payload now, below the vehicle (mode ``"action"``; in either mode it
        releases a payload still carried).

        Returns:
            Whether it was released now (``False`` if already released).

        Raises:
            RuntimeError: Before :meth:`reset`.
        """
        if self._state is None:
            raise RuntimeError(f"{type(self).__name__}: call reset() before release_payload()")
        if self.safmc.released:
            return False
        world = self._world()
        state = self._state
        # Right below the collision cylinder, but not into the floor (a release on the ground).
        z = min(float(state.position[2]) + self._payload_offset(), -0.5 * PAYLOAD_SIZE)
        position = np.array([state.position[0], state.position[1], z])
        self.payload = spawn_payload(world, position, state.velocity, ignore=self.body)
        self.safmc.mark_released(state.position)
        return True

    def _mission_info(self, info: dict[str, Any]) -> dict[str, Any]:
        task = self.safmc
        payload = self._payload_state()
        info["phase"] = task.phase
        info["window_passed"] = bool(task.window_passed)
        info["payload_released"] = bool(task.released)
        info["payload_landed"] = bool(task.payload_landed)
        if payload is None:  # carried, right below the vehicle
            carried = self._state.position if self._state is not None else np.zeros(3)
            info["payload_position"] = carried + np.array([0.0, 0.0, self._payload_offset()])
        else:
            info["payload_position"] = payload[0].copy()
        info["drop_error_m"] = float(task.drop_error) if task.payload_landed else math.inf
        return info

    # ------------------------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Start an episode on the floor (see the class docstring); the payload is carried."""
        self.payload = -1
        obs, info = super().reset(seed=seed, options=options)
        return obs, self._mission_info(info)

    def step(self, action: NDArray[np.float32]) -> tuple[Obs, SupportsFloat, bool, bool, dict[str, Any]]:
        """One control step; in mode ``"auto_over_target"`` the payload is released at its end
        when :meth:`~uav_envs.tasks.safmc.SAFMCTask.wants_release` says so."""
        obs, reward, terminated, truncated, info = super().step(action)
        if not terminated and self._state is not None and self.safmc.wants_release(self._state):
            self.release_payload()
        return obs, reward, terminated, truncated, self._mission_info(info)


class PayloadReleaseAction(
    gymnasium.ActionWrapper[Obs, NDArray[np.float32], NDArray[np.float32]],
    gymnasium.utils.RecordConstructorArgs,
):
    """The four sticks plus a release entry: ``Box(-1, 1, (5,), float32)``.

    The fifth entry above ``threshold`` releases the payload before the step
    (:meth:`SAFMCEnv.release_payload`); the first four are the sticks. The whole action is
    checked before anything happens: a bad stick leaves the payload where it was. Wrap an
    environment made with ``payload_release="action"``: with the automatic release the task
    decides, and a release entry would fight it.

    Args:
        env: A :class:`SAFMCEnv` made with ``payload_release="action"``, wrapped or not.
        threshold: Release level of the fifth entry, finite and in ``[-1, 1)`` (the entry's
            range; at 1 or above nothing could release).

    Raises:
        TypeError: If ``env.unwrapped`` is not a :class:`SAFMCEnv`, or ``threshold`` is not a
            real number.
        ValueError: If ``threshold`` is out of range or the environment releases on its own.
    """

    def __init__(self, env: gymnasium.Env[Obs, NDArray[np.float32]], threshold: float = 0.5) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(self, threshold=threshold)
        super().__init__(env)
        base = env.unwrapped
        if not isinstance(base, SAFMCEnv):
            raise TypeError(f"PayloadReleaseAction wraps a SAFMCEnv, got {type(base).__name__}")
        if base.safmc.payload_release != "action":
            raise ValueError(
                "PayloadReleaseAction needs an environment made with payload_release='action', "
                f"got payload_release={base.safmc.payload_release!r}"
            )
        if isinstance(threshold, bool) or not isinstance(threshold, int | float):
            raise TypeError(f"PayloadReleaseAction: threshold must be a number, got {threshold!r}")
        if not (math.isfinite(threshold) and -1.0 <= threshold < 1.0):
            raise ValueError(
                f"PayloadReleaseAction: threshold must be finite and in [-1, 1), got {threshold!r}"
            )
        self.threshold = float(threshold)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(5,), dtype=np.float32)

    def action(self, action: NDArray[np.float32]) -> NDArray[np.float32]:
        """Release on the fifth entry, pass the four sticks on.

        Raises:
            StickInputError: For an action that is not 5 finite real numbers of shape ``(5,)``,
                before the payload is touched.
        """
        if isinstance(action, str | bytes):
            raise StickInputError(f"PayloadReleaseAction: the action must be 5 numbers, got {action!r}")
        raw = np.asarray(action)
        if raw.shape != (5,):
            raise StickInputError(
                f"PayloadReleaseAction: the action must have shape (5,), got shape {raw.shape}"
            )
        validate_sticks(raw[:4])  # raises for a bad stick, before any release
        with np.errstate(over="ignore"):  # an overflow gives inf, which the check refuses
            sticks = np.asarray(raw[:4], dtype=np.float32)
        validate_sticks(sticks)  # and for one that overflows float32
        try:
            release = float(raw[4])
        except (TypeError, ValueError) as exc:
            raise StickInputError(
                f"PayloadReleaseAction: the release entry must be a number, got {raw[4]!r}"
            ) from exc
        if not math.isfinite(release):
            raise StickInputError(f"PayloadReleaseAction: the release entry is not finite ({release})")
        base = self.env.unwrapped
        assert isinstance(base, SAFMCEnv)
        if release > self.threshold:
            base.release_payload()
        return sticks
