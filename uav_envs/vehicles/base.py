"""What every airframe shares: stick inputs, the rigid body, analysis and the physics sub-step.

An airframe is split into a pure model and a thin adapter to PyBullet:

* the model (:meth:`Airframe.wrench` and :meth:`Airframe.internal_derivative`) maps the rigid
  state, the airframe's own internal states (rotor speeds, flapping, gyro, inner loops) and the
  four sticks to the body-frame force and torque, gravity excluded;
* :meth:`Airframe.derivative` adds the rigid body (4.1)-(4.4) with gravity, so that trim,
  linearisation and convergence checks work on the model alone, without PyBullet;
* :meth:`Airframe.substep` is one physics sub-step on the vehicle's state in the thesis frames:
  the wrench is computed and the internal states are integrated. The world
  (:mod:`uav_envs.world.body`) spawns the body from :attr:`Airframe.mass`,
  :attr:`Airframe.inertia` and :attr:`Airframe.collision`, applies the wrench each sub-step in its
  z-up frame, and lets PyBullet integrate the rigid body (with its own gravity) and resolve
  contacts. The model never calls PyBullet.

The full analysis state is ``x = (x, y, z, u, v, w, phi, theta, psi, p, q, r, internal...)``:
NED position [m], body velocity [m/s], Euler angles [rad], body rates [rad/s].
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike

from uav_envs.frames import GRAVITY, BodyKinematics, FloatArray, euler_rate_matrix
from uav_envs.state import VehicleState
from uav_envs.world.body import CollisionCylinder, Wrench, kinematics_state, push_wrench, spawn_body

N_RIGID = 12


class StickInputError(ValueError):
    """A stick input has the wrong shape or is not finite."""


def _short(value: object, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters, for messages."""
    try:
        text = repr(value)
    except ValueError:  # an integer too long to print
        text = f"<{type(value).__name__} too long to print>"
    return text if len(text) <= limit else f"{text[: limit - 3]}..."


def validate_sticks(action: ArrayLike) -> tuple[FloatArray, int]:
    """Check and clip the four normalised stick inputs.

    Args:
        action: ``(delta_ail, delta_ele, delta_thr, delta_rud)``, each nominally in ``[-1, 1]``,
            shape ``(4,)``.

    Returns:
        The inputs clipped to ``[-1, 1]`` (float64, shape ``(4,)``) and how many were clipped.

    Raises:
        StickInputError: If the input is not four real numbers (a string, a mapping, an object,
            a complex number, an integer too large for a float), the shape is not ``(4,)``, or a
            value is NaN or infinite.
    """
    if isinstance(action, str | bytes | Mapping):
        raise StickInputError(
            f"stick input must be four numbers (ail, ele, thr, rud), got {type(action).__name__} "
            f"{_short(action)}"
        )
    try:
        raw = np.asarray(action)
        if raw.dtype.kind in "USVMm":  # text ("0.5"), records, dates: not numbers
            raise TypeError(f"elements of dtype {raw.dtype} are not numbers")
        complex_input = np.iscomplexobj(raw)
        a = np.asarray(raw, dtype=np.float64) if not complex_input else raw
    except (TypeError, ValueError, OverflowError) as exc:
        raise StickInputError(
            f"stick input must be four finite numbers (ail, ele, thr, rud), got {type(action).__name__} "
            f"{_short(action)} ({type(exc).__name__}: {str(exc)[:80]})"
        ) from None
    if complex_input:
        raise StickInputError(f"stick input must be real numbers, got complex values {_short(action)}")
    if a.shape != (4,):
        raise StickInputError(f"stick input must have shape (4,) = (ail, ele, thr, rud), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = [name for name, v in zip(("ail", "ele", "thr", "rud"), a, strict=True) if not math.isfinite(v)]
        raise StickInputError(f"stick input is not finite in channel(s) {bad}: {a.tolist()}")
    clipped = np.clip(a, -1.0, 1.0)
    return clipped, int(np.count_nonzero(clipped != a))


def state_vector(state: VehicleState, internal: ArrayLike = ()) -> FloatArray:
    """Pack a :class:`VehicleState` and internal states into the analysis vector."""
    return np.concatenate(
        [state.position, state.body_velocity, state.euler, state.body_rates, np.asarray(internal, float)]
    )


def unpack_state(x: ArrayLike) -> tuple[VehicleState, FloatArray]:
    """Inverse of :func:`state_vector`."""
    x = np.asarray(x, dtype=np.float64)
    s = VehicleState.from_euler(position=x[0:3], euler=x[6:9], body_rates=x[9:12])
    s = VehicleState(
        position=s.position,
        velocity=s.rotation @ x[3:6],
        euler=s.euler,
        body_rates=s.body_rates,
        rotation=s.rotation,
    )
    return s, x[N_RIGID:].copy()


@dataclass(frozen=True)
class RandomizationBounds:
    """Bounds of the multiplicative scale factors drawn for domain randomisation.

    Each pair is ``(low, high)``; a factor is drawn uniformly in it. ``(1, 1)`` disables it.

    Attributes:
        mass: Scale of the take-off mass.
        inertia: Scale of each principal moment of inertia (drawn per axis).
        gains: Scale of the actuator/inner-loop gains of the airframe (its docstring says which).
    """

    mass: tuple[float, float] = (1.0, 1.0)
    inertia: tuple[float, float] = (1.0, 1.0)
    gains: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        for name in ("mass", "inertia", "gains"):
            pair = getattr(self, name)
            numbers = (
                isinstance(pair, tuple | list | np.ndarray)
                and len(pair) == 2
                and all(
                    isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)
                    for v in pair
                )
            )
            if not numbers:
                raise ValueError(
                    f"RandomizationBounds.{name} must be a pair of numbers (low, high), got {_short(pair)}"
                )
            try:
                lo, hi = float(pair[0]), float(pair[1])
            except OverflowError:  # an integer past the float range
                raise ValueError(f"RandomizationBounds.{name} must be finite, got {_short(pair)}") from None
            if not (0.0 < lo <= hi) or not math.isfinite(hi):
                raise ValueError(f"RandomizationBounds.{name} must satisfy 0 < low <= high, got {(lo, hi)}")


class Airframe(ABC):
    """Base class of the airframe models.

    Subclasses define the parameters, the internal states and the wrench. Instances hold the
    internal state of one simulated vehicle and are not shared between environments.
    """

    #: Short name used in registries and file names.
    name: ClassVar[str]
    #: Names of the internal states, in order.
    internal_names: ClassVar[tuple[str, ...]]

    def __init__(self) -> None:
        self.internal: FloatArray = np.zeros(len(self.internal_names))
        self.sticks: FloatArray = np.zeros(4)
        #: Number of stick components clipped to [-1, 1] since the last :meth:`reset`.
        self.clipped_count: int = 0

    # ----------------------------------------------------------------------------- the model
    @property
    @abstractmethod
    def mass(self) -> float:
        """Take-off mass [kg]."""

    @property
    @abstractmethod
    def inertia(self) -> FloatArray:
        """Principal moments of inertia ``(J_xx, J_yy, J_zz)`` [kg m^2], shape ``(3,)``."""

    @abstractmethod
    def internal_derivative(
        self, internal: FloatArray, state: VehicleState, sticks: FloatArray
    ) -> FloatArray:
        """Time derivative of the internal states, shape ``(n_internal,)``."""

    @abstractmethod
    def wrench(
        self,
        internal: FloatArray,
        state: VehicleState,
        sticks: FloatArray,
        wind_ned: FloatArray | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """Body-frame force [N] and torque [N m] (FRD, shape ``(3,)`` each), gravity excluded.

        Args:
            internal: Internal states, shape ``(n_internal,)``.
            state: Rigid-body state.
            sticks: Validated stick inputs, shape ``(4,)``.
            wind_ned: Air velocity relative to the ground, NED [m/s], shape ``(3,)``.
        """

    @abstractmethod
    def trim(self) -> tuple[FloatArray, FloatArray]:
        """Hover trim: ``(sticks (4,), internal (n_internal,))`` with zero net force and torque."""

    @abstractmethod
    def randomized(self, rng: np.random.Generator, bounds: RandomizationBounds) -> Self:
        """A new airframe with parameters scaled by factors drawn from ``rng`` within ``bounds``."""

    @property
    @abstractmethod
    def collision(self) -> CollisionCylinder:
        """The body's collision shape (real size), which the world creates."""

    # -------------------------------------------------------------------------- the analysis
    def derivative(self, x: ArrayLike, sticks: ArrayLike, wind_ned: FloatArray | None = None) -> FloatArray:
        """Full state derivative: the rigid body (4.1)-(4.4) with gravity plus the internal states.

        Args:
            x: Analysis state ``(x, y, z, u, v, w, phi, theta, psi, p, q, r, internal...)``.
            sticks: Stick inputs, shape ``(4,)`` (not clipped here).
            wind_ned: Wind velocity, NED [m/s].

        Returns:
            ``dx/dt``, same shape as ``x``.
        """
        xv = np.asarray(x, dtype=np.float64)
        u = np.asarray(sticks, dtype=np.float64)
        state, internal = unpack_state(xv)
        force, torque = self.wrench(internal, state, u, wind_ned)
        uvw = xv[3:6]
        pqr = xv[9:12]
        gravity_body = state.rotation.T @ np.array([0.0, 0.0, self.mass * GRAVITY])  # (4.6)
        j = self.inertia
        dpos = state.rotation @ uvw  # (4.1)
        duvw = (force + gravity_body) / self.mass - np.cross(pqr, uvw)  # (4.3)
        deuler = euler_rate_matrix(float(xv[6]), float(xv[7])) @ pqr  # (4.2)
        dpqr = (torque - np.cross(pqr, j * pqr)) / j  # (4.4), diagonal J
        dint = self.internal_derivative(internal, state, u)
        return np.concatenate([dpos, duvw, deuler, dpqr, dint])

    def trim_state(self) -> tuple[FloatArray, FloatArray]:
        """Hover trim as an analysis state at the origin and the trim sticks."""
        sticks, internal = self.trim()
        x = np.concatenate([np.zeros(N_RIGID), internal])
        return x, sticks

    def linearize(
        self, x0: ArrayLike | None = None, u0: ArrayLike | None = None, eps: float = 1e-6
    ) -> tuple[FloatArray, FloatArray]:
        """Numerical linearisation ``dx/dt ~ A (x - x0) + B (u - u0)`` by central differences.

        Args:
            x0: Operating point (defaults to hover trim).
            u0: Operating sticks (defaults to hover trim).
            eps: Relative perturbation.

        Returns:
            ``A`` of shape ``(n, n)`` and ``B`` of shape ``(n, 4)``.
        """
        if x0 is None or u0 is None:
            xt, ut = self.trim_state()
            x0 = xt if x0 is None else x0
            u0 = ut if u0 is None else u0
        x0 = np.asarray(x0, dtype=np.float64)
        u0 = np.asarray(u0, dtype=np.float64)
        n = x0.size
        a = np.zeros((n, n))
        b = np.zeros((n, 4))
        for i in range(n):
            h = eps * max(1.0, abs(x0[i]))
            dx = np.zeros(n)
            dx[i] = h
            a[:, i] = (self.derivative(x0 + dx, u0) - self.derivative(x0 - dx, u0)) / (2 * h)
        for i in range(4):
            h = eps * max(1.0, abs(u0[i]))
            du = np.zeros(4)
            du[i] = h
            b[:, i] = (self.derivative(x0, u0 + du) - self.derivative(x0, u0 - du)) / (2 * h)
        return a, b

    # ---------------------------------------------------------------------- simulation
    def reset(self, internal: ArrayLike | None = None) -> None:
        """Set the internal states (default: hover trim) and zero the clip counter."""
        sticks, trim_internal = self.trim()
        self.internal = np.array(trim_internal if internal is None else internal, dtype=np.float64)
        self.sticks = sticks.copy()
        self.clipped_count = 0

    def set_sticks(self, action: ArrayLike) -> FloatArray:
        """Validate, clip and hold the stick inputs until the next call.

        Raises:
            StickInputError: For a wrong shape or a non-finite value.
        """
        sticks, n = validate_sticks(action)
        self.clipped_count += n
        self.sticks = sticks
        return sticks

    def substep(self, kinematics: BodyKinematics, dt: float, wind_ned: FloatArray | None = None) -> Wrench:
        """This physics sub-step's body wrench, and integrate the internal states by ``dt``.

        The world (:func:`uav_envs.world.body.push_wrench`) calls it once per sub-step, before
        ``stepSimulation``, and applies the wrench. This generic version goes through
        :meth:`wrench` and :meth:`internal_derivative`; the airframes override it with the same
        arithmetic in scalars.

        Args:
            kinematics: The body's state at the start of the sub-step.
            dt: Physics sub-step [s].
            wind_ned: Air velocity over the ground, NED [m/s], shape ``(3,)``.

        Returns:
            FRD force [N] and torque [N m], gravity excluded.
        """
        state = kinematics_state(kinematics)
        force, torque = self.wrench(self.internal, state, self.sticks, wind_ned)
        self.internal = self.internal + dt * self.internal_derivative(self.internal, state, self.sticks)
        fx, fy, fz = (float(v) for v in force)
        mx, my, mz = (float(v) for v in torque)
        return fx, fy, fz, mx, my, mz

    def spawn(self, client: Any, position: ArrayLike, euler: ArrayLike = (0.0, 0.0, 0.0)) -> int:
        """Create the vehicle body in a bare client (:func:`uav_envs.world.body.spawn_body`).

        Environments spawn through :meth:`uav_envs.world.World.add_vehicle` instead.

        Args:
            client: A ``BulletClient``.
            position: NED position of the CG [m], shape ``(3,)``.
            euler: Roll, pitch, yaw [rad], shape ``(3,)``.

        Returns:
            The PyBullet body id.
        """
        return spawn_body(client, self, position, euler)

    def apply(self, client: Any, body_id: int, dt: float, wind_ned: FloatArray | None = None) -> VehicleState:
        """One sub-step on a body in a bare client (:func:`uav_envs.world.body.push_wrench`).

        Call before ``stepSimulation``; a :class:`~uav_envs.world.World` does this itself.

        Returns:
            The state the wrench was computed from.
        """
        return kinematics_state(push_wrench(client, body_id, self, dt, wind_ned))
