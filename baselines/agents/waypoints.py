"""Waypoint tracking on the ground-truth state (thesis section 5.6, Figs. 5.12-5.13).

The thesis tested its quadrotor's RPT outer loop outdoors "with full position and velocity
measurement available" on a rectangular path at constant height: control quality without
estimation. :class:`WaypointAgent` does the same: it reads ``info["state"]`` (it measures
``"oracle"``) and tracks a reference that runs along the waypoint polyline with a trapezoidal
speed profile on each segment (stopping at every waypoint), giving the position, velocity and
acceleration references that the RPT law (5.10) takes.

The waypoints are the task's (``env.unwrapped.plan.waypoints[env.unwrapped.task.path_name]``, rows
``(x, y, height)``), passed at construction by the registry's factory.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from baselines.agents.base import Agent, AgentError, AirframeName, Measures
from baselines.control.stick import StickController
from uav_envs.frames import FloatArray


class WaypointTrajectory:
    """A reference along a polyline: rest at each waypoint, trapezoidal speed on each segment.

    Args:
        waypoints: Rows ``(x, y, height)`` [m], shape ``(k, 3)``, ``k >= 2``.
        speed: Cruise speed [m/s].
        acceleration: Acceleration and deceleration [m/s^2].
        start_delay: Time at the first waypoint before moving [s].
        speeds: Cruise speed of each segment [m/s], shape ``(k - 1,)`` (``None``: ``speed`` on
            every one).

    Raises:
        AgentError: For fewer than 2 waypoints, a wrong shape, or a non-positive speed or acceleration.
    """

    def __init__(
        self,
        waypoints: ArrayLike,
        speed: float = 0.6,
        acceleration: float = 0.3,
        start_delay: float = 1.0,
        speeds: ArrayLike | None = None,
    ) -> None:
        w = np.asarray(waypoints, dtype=np.float64)
        if w.ndim != 2 or w.shape[1] != 3 or len(w) < 2 or not np.all(np.isfinite(w)):
            raise AgentError(f"waypoints must be a finite (k, 3) array with k >= 2, got shape {w.shape}")
        if not (speed > 0.0 and acceleration > 0.0):
            raise AgentError(f"speed and acceleration must be positive, got {speed}, {acceleration}")
        self.points = np.column_stack([w[:, 0], w[:, 1], -w[:, 2]])  # NED
        self.speed = float(speed)
        self.acceleration = float(acceleration)
        self.start_delay = float(start_delay)
        #: Cruise speed of each segment [m/s], shape ``(k - 1,)``.
        self.speeds = np.full(len(w) - 1, self.speed)
        if speeds is not None:
            sp = np.asarray(speeds, dtype=np.float64).reshape(-1)
            if sp.shape != (len(w) - 1,) or not np.all(np.isfinite(sp) & (sp > 0.0)):
                raise AgentError(
                    f"speeds must be {len(w) - 1} positive speeds (one per segment), got {speeds!r}"
                )
            self.speeds = sp
        d = np.diff(self.points, axis=0)
        self.lengths = np.linalg.norm(d, axis=1)
        self.units = np.where(self.lengths[:, None] > 0.0, d / np.maximum(self.lengths, 1e-12)[:, None], 0.0)
        self.durations = np.array(
            [self._duration(length, v) for length, v in zip(self.lengths, self.speeds, strict=True)]
        )
        self.starts = self.start_delay + np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])
        self.total = float(self.start_delay + self.durations.sum())

    def _duration(self, length: float, v: float) -> float:
        a = self.acceleration
        if length <= v * v / a:  # triangular profile
            return 2.0 * math.sqrt(length / a)
        return length / v + v / a

    def _profile(self, length: float, tau: float, speed: float) -> tuple[float, float, float]:
        """Distance, speed and acceleration along a segment ``tau`` seconds after its start."""
        a = self.acceleration
        v = min(speed, math.sqrt(length * a))
        t_acc = v / a
        total = self._duration(length, speed)
        tau = min(max(tau, 0.0), total)
        if tau < t_acc:
            return 0.5 * a * tau * tau, a * tau, a
        if tau <= total - t_acc:
            return 0.5 * a * t_acc * t_acc + v * (tau - t_acc), v, 0.0
        r = total - tau
        return length - 0.5 * a * r * r, a * r, -a

    def at(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Reference at time ``t`` [s]: NED position (3,), velocity (3,), acceleration (3,)."""
        i = int(np.searchsorted(self.starts, t, side="right") - 1)
        if i < 0:
            return self.points[0].copy(), np.zeros(3), np.zeros(3)
        i = min(i, len(self.lengths) - 1)
        s, v, a = self._profile(float(self.lengths[i]), t - float(self.starts[i]), float(self.speeds[i]))
        u = self.units[i]
        return self.points[i] + s * u, v * u, a * u


class WaypointAgent(Agent):
    """Track a waypoint path with the ground-truth state.

    Args:
        airframe: ``"quadrotor"`` or ``"coaxial"``.
        dt: Control period [s].
        waypoints: Rows ``(x, y, height)`` [m], shape ``(k, 3)``.
        speed: Cruise speed [m/s].
        acceleration: Acceleration of the speed profile [m/s^2].
        yaw_ref: Heading to hold [rad]; ``None`` holds the direction of the first segment.
        controller: Stick controller (default the simple one of the airframe).
    """

    measures: ClassVar[Measures] = "oracle"

    def __init__(
        self,
        airframe: AirframeName,
        dt: float,
        waypoints: ArrayLike,
        speed: float = 0.6,
        acceleration: float = 0.3,
        yaw_ref: float | None = None,
        controller: Any = None,
    ) -> None:
        if airframe not in ("quadrotor", "coaxial"):
            raise AgentError(f"unknown airframe {airframe!r}")
        self.airframe = airframe
        self.dt = float(dt)
        self.trajectory = WaypointTrajectory(waypoints, speed, acceleration)
        p = self.trajectory.points
        self.yaw_ref = (
            math.atan2(float(p[1, 1] - p[0, 1]), float(p[1, 0] - p[0, 0]))
            if yaw_ref is None
            else float(yaw_ref)
        )
        self.controller = controller if controller is not None else StickController(airframe, dt)
        self.t0: float | None = None

    def reset(self, seed: int | None = None) -> None:
        """Restart the reference at the first waypoint."""
        self.controller.reset()
        self.t0 = None

    def reference(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The reference ``(position, velocity, acceleration)`` at episode time ``t`` [s] (NED)."""
        return self.trajectory.at(t)

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from ``info["state"]`` and the reference at ``info["t"]``."""
        t = float(info.get("t", 0.0))
        if self.t0 is None:
            self.t0 = t
        pr, vr, ar = self.reference(t - self.t0)
        st = info["state"]
        return self.controller.command(
            st["position"], st["velocity"], st["euler"], st["body_rates"], pr, vr, ar[:2], self.yaw_ref
        )
