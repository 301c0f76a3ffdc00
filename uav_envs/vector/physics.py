"""The physics sub-steps of several vehicles' control steps, interleaved and batched.

:func:`advance_together` is :meth:`uav_envs.world.World.advance` of several single-vehicle
worlds at once, sub-step by sub-step: every vehicle's wrench of a sub-step is computed in one
set of ``numpy`` calls, then each world applies it and runs PyBullet's ``stepSimulation``, and
the sensors' hooks get the vehicles' states from one batched conversion. The vehicles share no
physics (each still has its own world); what is shared is the Python arithmetic around the
engine:

* one read of each body's pose and velocity per sub-step (after ``stepSimulation``) serves the
  sensors' hook of that sub-step, the next sub-step's wrench and the step's end state; a single
  environment reads them again for each of these (:func:`~uav_envs.world.body.push_wrench`,
  :func:`~uav_envs.state.read_state`), and gets the same floats, since nothing moves the body
  in between;
* :func:`batched_kinematics` is :func:`uav_envs.frames.bullet_to_ned_kinematics` over ``N``
  vehicles and :func:`batched_states` is :func:`uav_envs.state.read_state` over ``N`` vehicles,
  both to the bit: element-wise operations in the scalar code's order, stacked ``matmul`` where
  the single code multiplies 3 x 3 matrices (the same kernel per matrix), and ``math``'s
  ``asin`` / ``atan2`` per vehicle (``numpy``'s differ from them in the last bit);
* :class:`QuadrotorBatch` is :meth:`uav_envs.vehicles.quadrotor.Quadrotor.substep` over ``N``
  quadrotors, to the bit (the same element-wise arithmetic in the same order; the clamps as
  ``where``). Other airframes (the coaxial, whose model calls ``math.sin`` / ``remainder``)
  keep their own scalar ``substep`` inside the batched loop.

Nothing else changes: the contacts, the sensors' hooks and the step's end run the single
environment's code per vehicle, in each vehicle's own order, so every vehicle's numbers equal
those of its own :meth:`~uav_envs.world.World.advance`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from uav_envs.frames import C_FLIP, GRAVITY, FloatArray, bullet_to_ned_kinematics, frd_to_bullet_world
from uav_envs.state import VehicleState
from uav_envs.vehicles.quadrotor.model import MIN_TILT_COSINE, Quadrotor
from uav_envs.world.world import Contact, PoseRecord, StepResult, SubstepHook, World

#: PyBullet's raw reads of one body: ``((position, quaternion), (linear, angular))``, z-up world.
RawRead = tuple[PoseRecord, tuple[tuple[float, float, float], tuple[float, float, float]]]


def read_raw(client: Any, body: int) -> RawRead:
    """A body's pose and velocity as PyBullet returns them (the two calls of ``read_state``)."""
    return client.getBasePositionAndOrientation(body), client.getBaseVelocity(body)


def _columns(raws: Sequence[RawRead]) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(position (N, 3), quaternion (N, 4), linear (N, 3), angular (N, 3))`` of raw reads."""
    flat = np.array([(*p, *q, *v, *w) for (p, q), (v, w) in raws], dtype=np.float64).reshape(-1, 13)
    return flat[:, 0:3], flat[:, 3:7], flat[:, 7:10], flat[:, 10:13]


def batched_states(raws: Sequence[RawRead]) -> list[VehicleState]:
    """:func:`uav_envs.state.read_state` of ``N`` raw reads, to the bit.

    Args:
        raws: ``N`` reads of :func:`read_raw`.

    Returns:
        The ``N`` states (their arrays are rows of batch arrays built for this call).
    """
    pos, quat, lin, ang = _columns(raws)
    n = len(raws)
    x, y, z, w = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    # uav_envs.frames.quaternion_to_matrix, entry by entry (1 - 2 * (...) in the same order).
    q = np.empty((n, 3, 3))
    q[:, 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    q[:, 0, 1] = 2.0 * (x * y - z * w)
    q[:, 0, 2] = 2.0 * (x * z + y * w)
    q[:, 1, 0] = 2.0 * (x * y + z * w)
    q[:, 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    q[:, 1, 2] = 2.0 * (y * z - x * w)
    q[:, 2, 0] = 2.0 * (x * z - y * w)
    q[:, 2, 1] = 2.0 * (y * z + x * w)
    q[:, 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    rotation = C_FLIP @ q @ C_FLIP
    omega = (C_FLIP @ ang[:, :, None])[:, :, 0]
    position = (C_FLIP @ pos[:, :, None])[:, :, 0]
    velocity = (C_FLIP @ lin[:, :, None])[:, :, 0]
    body_rates = (rotation.transpose(0, 2, 1) @ omega[:, :, None])[:, :, 0]
    # uav_envs.frames.rotation_to_euler with math's functions (numpy's differ in the last bit).
    asin, atan2 = math.asin, math.atan2
    euler = np.array(
        [
            (atan2(r21, r22), -asin(max(-1.0, min(1.0, r20))), atan2(r10, r00))
            for r00, r10, r20, r21, r22 in zip(
                rotation[:, 0, 0].tolist(),
                rotation[:, 1, 0].tolist(),
                rotation[:, 2, 0].tolist(),
                rotation[:, 2, 1].tolist(),
                rotation[:, 2, 2].tolist(),
                strict=True,
            )
        ],
        dtype=np.float64,
    ).reshape(n, 3)
    return [VehicleState(position[i], velocity[i], euler[i], body_rates[i], rotation[i]) for i in range(n)]


class Kinematics:
    """:class:`~uav_envs.frames.BodyKinematics` of ``N`` bodies as columns ``(N,)``.

    Attributes:
        velocity: NED ground velocity ``(vn, ve, vd)`` [m/s].
        rotation: Body-to-NED rotation entries ``(r00, r01, ..., r22)``, row-major.
        phi: Roll [rad].
        theta: Pitch [rad].
        rates: Body rates ``(p, q, r)`` [rad/s].
    """

    __slots__ = ("phi", "rates", "rotation", "theta", "velocity")

    def __init__(
        self,
        velocity: tuple[FloatArray, FloatArray, FloatArray],
        rotation: tuple[FloatArray, ...],
        phi: FloatArray,
        theta: FloatArray,
        rates: tuple[FloatArray, FloatArray, FloatArray],
    ) -> None:
        self.velocity = velocity
        self.rotation = rotation
        self.phi = phi
        self.theta = theta
        self.rates = rates


def batched_kinematics(raws: Sequence[RawRead]) -> Kinematics:
    """:func:`uav_envs.frames.bullet_to_ned_kinematics` of ``N`` raw reads, to the bit (yaw and
    position left out: the wrenches do not use them)."""
    _, quat, lin, ang = _columns(raws)
    qx, qy, qz, qw = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    b00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    b01 = 2.0 * (qx * qy - qz * qw)
    b02 = 2.0 * (qx * qz + qy * qw)
    b10 = 2.0 * (qx * qy + qz * qw)
    b11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    b12 = 2.0 * (qy * qz - qx * qw)
    b20 = 2.0 * (qx * qz - qy * qw)
    b21 = 2.0 * (qy * qz + qx * qw)
    b22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    r10, r20, r01, r02 = -b10, -b20, -b01, -b02
    on, oe, od = ang[:, 0], -ang[:, 1], -ang[:, 2]
    p_rate = b00 * on + r10 * oe + r20 * od
    q_rate = r01 * on + b11 * oe + b21 * od
    r_rate = r02 * on + b12 * oe + b22 * od
    asin, atan2 = math.asin, math.atan2
    theta = np.array(
        [-asin(1.0 if r > 1.0 else -1.0 if r < -1.0 else r) for r in r20.tolist()], dtype=np.float64
    )
    phi = np.array([atan2(a, b) for a, b in zip(b21.tolist(), b22.tolist(), strict=True)], dtype=np.float64)
    return Kinematics(
        (lin[:, 0], -lin[:, 1], -lin[:, 2]),
        (b00, r01, r02, r10, b11, b12, r20, b21, b22),
        phi,
        theta,
        (p_rate, q_rate, r_rate),
    )


def _clamp(x: FloatArray, lim: FloatArray) -> FloatArray:
    """``lim if x > lim else -lim if x < -lim else x``, element-wise (NaN stays NaN)."""
    return np.where(x > lim, lim, np.where(x < -lim, -lim, x))


class QuadrotorBatch:
    """:meth:`Quadrotor.substep <uav_envs.vehicles.quadrotor.Quadrotor.substep>` of ``N``
    quadrotors in element-wise ``numpy`` (the same operations in the same order: the same bits).

    Args:
        airframes: The quadrotors (their gains, parameters and internal states).
    """

    def __init__(self, airframes: Sequence[Quadrotor]) -> None:
        self.airframes = tuple(airframes)

        def col(f: Any) -> FloatArray:
            return np.array([f(a) for a in self.airframes], dtype=np.float64)

        self.g_ail, self.g_ele = col(lambda a: a._g_ail), col(lambda a: a._g_ele)
        self.g_thr, self.g_rud = col(lambda a: a._g_thr), col(lambda a: a._g_rud)
        self.heave_pole = col(lambda a: a.params.heave_pole)
        self.heave_ki = col(lambda a: a.params.heave_ki)
        self.heave_kp = col(lambda a: a.params.heave_kp)
        self.int_lim = col(lambda a: a.params.heave_integral_limit)
        self.mass_board = col(lambda a: a._mass_board)
        self.max_thrust = col(lambda a: a.params.max_thrust)
        self.k_am = col(lambda a: a.apparent_mass / a._tau_am)
        self.inv_tau = col(lambda a: 1.0 / a._tau_am)
        self.drag_h = col(lambda a: a.drag_horizontal)
        self.drag_v = col(lambda a: a.params.drag_vertical)
        self.kp_x, self.kd_x = col(lambda a: a._kp_x), col(lambda a: a._kd_x)
        self.kp_y, self.kd_y = col(lambda a: a._kp_y), col(lambda a: a._kd_y)
        self.kr = col(lambda a: a._kr)
        self.lrp = col(lambda a: a.params.max_roll_pitch_torque)
        self.lyaw = col(lambda a: a.params.max_yaw_torque)
        self.a, self.b, self.b_yaw = col(lambda a: a._a), col(lambda a: a._b), col(lambda a: a._b_yaw)

    def matches(self, airframes: Sequence[Any]) -> bool:
        """Whether this batch was built for exactly these airframe objects."""
        return len(airframes) == len(self.airframes) and all(
            a is b for a, b in zip(airframes, self.airframes, strict=True)
        )

    def substep(
        self, internal: FloatArray, sticks: FloatArray, kin: Kinematics, dt: float, wind: FloatArray
    ) -> tuple[tuple[FloatArray, ...], FloatArray]:
        """One sub-step of every quadrotor.

        Args:
            internal: Internal states ``(N, 9)`` (:attr:`Quadrotor.internal_names`).
            sticks: Held sticks ``(N, 4)``.
            kin: The bodies' kinematics at the sub-step's start.
            dt: Physics sub-step [s].
            wind: Air velocity NED ``(N, 3)`` [m/s] (zeros for still air: ``v - 0`` is ``v``).

        Returns:
            ``((f_x, f_y, f_z, m_x, m_y, m_z), internal')``: the FRD body wrench columns [N],
            [N m] and the internal states after the sub-step ``(N, 9)``.
        """
        i = [internal[:, k] for k in range(9)]
        s0, s1, s2, s3 = sticks[:, 0], sticks[:, 1], sticks[:, 2], sticks[:, 3]
        vn, ve, vd = kin.velocity
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = kin.rotation
        # Quadrotor._thrust
        dw_ref = -self.heave_pole * i[5] + self.g_thr * s2
        integral = _clamp(self.heave_ki * i[6], self.int_lim)
        accel = GRAVITY - dw_ref + self.heave_kp * (vd - i[5]) + integral
        thrust = self.mass_board * accel / np.where(r22 > MIN_TILT_COSINE, r22, MIN_TILT_COSINE)
        thrust = np.where(thrust < 0.0, 0.0, np.where(thrust > self.max_thrust, self.max_thrust, thrust))
        # Quadrotor._force
        an, ae, ad = vn - wind[:, 0], ve - wind[:, 1], vd - wind[:, 2]
        k = self.k_am
        fn = -k * (vn - i[7])
        fe = -k * (ve - i[8])
        ub = r00 * an + r10 * ae + r20 * ad
        vb = r01 * an + r11 * ae + r21 * ad
        wb = r02 * an + r12 * ae + r22 * ad
        ch = self.drag_h
        fx = -ch * ub + r00 * fn + r10 * fe
        fy = -ch * vb + r01 * fn + r11 * fe
        fz = -self.drag_v * wb + r02 * fn + r12 * fe - thrust
        # Quadrotor._internal_rates
        p_rate, q_rate, r_rate = kin.rates
        lc = _clamp(self.kp_x * (i[0] - kin.phi) - self.kd_x * p_rate, self.lrp)
        mc = _clamp(self.kp_y * (i[1] - kin.theta) - self.kd_y * q_rate, self.lrp)
        nc = _clamp(self.kr * (self.g_rud * s3 - r_rate), self.lyaw)
        err = vd - i[5]
        held = ((integral_raw := self.heave_ki * i[6]) >= self.int_lim) & (err > 0.0)
        held |= (integral_raw <= -self.int_lim) & (err < 0.0)
        err = np.where(held, 0.0, err)
        rates = np.stack(
            [
                self.a * (self.g_ail * s0 - i[0]),
                self.a * (self.g_ele * s1 - i[1]),
                self.b * (lc - i[2]),
                self.b * (mc - i[3]),
                self.b_yaw * (nc - i[4]),
                -self.heave_pole * i[5] + self.g_thr * s2,
                err,
                self.inv_tau * (vn - i[7]),
                self.inv_tau * (ve - i[8]),
            ],
            axis=1,
        )
        return (fx, fy, fz, i[2], i[3], i[4]), internal + dt * rates


def _to_bullet(rot: tuple[FloatArray, ...], x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray:
    """:func:`uav_envs.frames.frd_to_bullet_world` of ``N`` vectors: shape ``(N, 3)``."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    return np.stack(
        [r00 * x + r01 * y + r02 * z, -r10 * x - r11 * y - r12 * z, -r20 * x - r21 * y - r22 * z], 1
    )


class _Reader:
    """The ``state()`` / ``pose()`` readers of one vehicle's sub-step, served from the sub-step's
    raw reads (the states of all vehicles converted together on the first request)."""

    __slots__ = ("index", "shared")

    def __init__(self, shared: _SubstepStates, index: int) -> None:
        self.shared = shared
        self.index = index

    def state(self) -> VehicleState:
        return self.shared.converted(self.index)

    def pose(self) -> PoseRecord:
        return self.shared.raws[self.index][0]


class _SubstepStates:
    """The raw reads of a sub-step and their states, converted for all vehicles at once."""

    __slots__ = ("_states", "raws")

    def __init__(self, raws: list[RawRead]) -> None:
        self.raws = raws
        self._states: list[VehicleState] | None = None

    def converted(self, i: int) -> VehicleState:
        if self._states is None:
            self._states = batched_states(self.raws)
        return self._states[i]


def can_advance_together(world: World, body: int) -> bool:
    """Whether :func:`advance_together` reproduces ``world.advance(body, ...)``: ``body`` is the
    world's only tracked body with an airframe (:meth:`World.step` pushes every airframe's)."""
    vehicles = world._vehicles
    return len(vehicles) == 1 and body in vehicles and vehicles[body].airframe is not None


def advance_together(
    worlds: Sequence[World],
    bodies: Sequence[int],
    substeps: Sequence[int],
    winds: Sequence[FloatArray | None],
    rates: Sequence[float],
    hooks: Sequence[SubstepHook | None],
    batch: QuadrotorBatch | None = None,
) -> tuple[list[StepResult], QuadrotorBatch | None]:
    """``[w.advance(b, n, wind, rate, hook) for ...]`` of single-vehicle worlds, interleaved
    sub-step by sub-step with the arithmetic batched (see the module docstring).

    Args:
        worlds: The worlds, each with one airframe vehicle (:func:`can_advance_together`).
        bodies: Each world's vehicle body.
        substeps: Each world's sub-steps in the step (the same for all).
        winds: Each vehicle's wind NED [m/s] ``(3,)`` for the step, or ``None``.
        rates: Each step's rate for the specific force [Hz].
        hooks: Each vehicle's ``after_substep`` hook, or ``None``.
        batch: The :class:`QuadrotorBatch` of the previous call (reused while it
            :meth:`~QuadrotorBatch.matches` the airframes).

    Returns:
        Each world's :class:`~uav_envs.world.world.StepResult` (equal to its own ``advance``'s
        to the bit), and the quadrotor batch used (``None`` if not all airframes are quadrotors).

    Raises:
        ValueError: For worlds with different sub-step counts or time steps.
    """
    n = len(worlds)
    if len(set(substeps)) > 1 or len({w.timestep for w in worlds}) > 1:
        raise ValueError("advance_together: the worlds must share the sub-step count and time step")
    count, dt = int(substeps[0]), float(worlds[0].timestep)
    for w in worlds:
        w._check_open()
    vehicles = [w._vehicle(b) for w, b in zip(worlds, bodies, strict=True)]
    airframes = [v.airframe for v in vehicles]
    quads = all(type(a) is Quadrotor for a in airframes)
    if quads:
        if batch is None or not batch.matches(airframes):
            batch = QuadrotorBatch(airframes)  # type: ignore[arg-type]
        internal = np.array([a.internal for a in airframes], dtype=np.float64)  # type: ignore[union-attr]
        sticks = np.array([a.sticks for a in airframes], dtype=np.float64)  # type: ignore[union-attr]
        wind = np.array([(0.0, 0.0, 0.0) if w is None else w for w in winds], dtype=np.float64)
    else:
        batch = None
    clients = [w.client for w in worlds]
    raws = [read_raw(c, b) for c, b in zip(clients, bodies, strict=True)]
    contacts: list[list[Contact]] = [[] for _ in range(n)]
    shared: _SubstepStates | None = None
    for _ in range(count):
        if quads:
            assert batch is not None
            kin = batched_kinematics(raws)
            wrench, internal = batch.substep(internal, sticks, kin, dt, wind)
            forces = _to_bullet(kin.rotation, wrench[0], wrench[1], wrench[2]).tolist()
            torques = _to_bullet(kin.rotation, wrench[3], wrench[4], wrench[5]).tolist()
            for c, b, raw, f, m in zip(clients, bodies, raws, forces, torques, strict=True):
                frame = c.WORLD_FRAME
                c.applyExternalForce(b, -1, f, raw[0][0], frame)
                c.applyExternalTorque(b, -1, m, frame)
        else:
            for c, b, raw, airframe, wind_i in zip(clients, bodies, raws, airframes, winds, strict=True):
                # uav_envs.world.body.push_wrench from the shared read.
                (pos, quat), (lin, ang) = raw
                k = bullet_to_ned_kinematics(pos, quat, lin, ang)
                fx, fy, fz, mx, my, mz = airframe.substep(k, dt, wind_i)  # type: ignore[union-attr]
                frame = c.WORLD_FRAME
                c.applyExternalForce(b, -1, frd_to_bullet_world(k.rotation, fx, fy, fz), pos, frame)
                c.applyExternalTorque(b, -1, frd_to_bullet_world(k.rotation, mx, my, mz), frame)
        for w, c in zip(worlds, clients, strict=True):
            # World.step's end.
            c.stepSimulation()
            w.step_count += 1
            w.t = w.step_count * w.timestep
        raws = [read_raw(c, b) for c, b in zip(clients, bodies, strict=True)]
        shared = _SubstepStates(raws)
        for i, (w, b, hook) in enumerate(zip(worlds, bodies, hooks, strict=True)):
            if w.touches_static(b):
                contacts[i].extend(w.contacts(b))
            if hook is not None:
                reader = _Reader(shared, i)
                hook(w.t, reader.state, reader.pose)
    if quads:
        for a, row in zip(airframes, internal, strict=True):
            a.internal = row.copy()  # type: ignore[union-attr]
    if shared is None:
        shared = _SubstepStates(raws)
    return [
        w.finish_advance(b, shared.converted(i), contacts[i], rate)
        for i, (w, b, rate) in enumerate(zip(worlds, bodies, rates, strict=True))
    ], batch


__all__ = [
    "Kinematics",
    "QuadrotorBatch",
    "RawRead",
    "advance_together",
    "batched_kinematics",
    "batched_states",
    "can_advance_together",
    "read_raw",
]
