"""The SAFMC 2013 mission flown by the thesis's stack (section 9.4, Figs. 9.10-9.12).

The mission of ``uav_envs/QuadSAFMC-v0``: take off, fly through the window, stop over the target
so that the payload is released onto it, land. :class:`SAFMCReference` is the flight plan, all
from the floor plan known before take-off: a vertical climb from the take-off point to the first
waypoint of the plan's ``mission`` path, the path itself with a trapezoidal speed profile that
stops at each waypoint (:class:`~baselines.agents.waypoints.WaypointTrajectory`), a hold over the
release point, the way to the plan's ``landing`` goal beside the target mat and a slow vertical
descent to the floor, after which the throttle stick is held fully down.

The agents decide the drop themselves (:class:`ReleaseRule`): during the hold, at the first step
at which their own state (the estimate, or the truth for the oracle) puts them within
``radius`` of the target's centre horizontally and slower than ``speed``, :meth:`Agent.act
<baselines.agents.base.Agent.act>` returns the four sticks as always and
:meth:`~baselines.agents.base.Agent.release_requested` turns ``True`` for that step; the
evaluation loop forwards it to the environment's ``release_payload()``
(:func:`baselines.evaluate.forward_release`), in the environment's ``payload_release="action"``
mode, so that nothing is released from the true state. The hold lasts until the agent has asked.

Two agents fly it with the RPT outer loop of (5.9)-(5.14)
(:class:`~baselines.control.stick.StickController`):

- :class:`SensorSAFMCAgent` (measures ``"sensors"``) on :class:`SAFMCStateEstimator`:

  * the planar pose from the known-map localization of section 9.2.1
    (:class:`~baselines.localization.planar.PlanarLocalizer`) against the plan's corners and walls
    at the scan plane's height (:func:`~baselines.localization.planar.known_map_from_plan`; the
    map below the window's sill has no window, so the estimator keeps one map per height band
    and picks it by the estimated height); each localized scan starts from the filter's
    prediction;
  * the height from the vertical laser (section 9.2.2,
    :class:`~baselines.localization.height.HeightEstimator`: the furthest level line is the floor,
    (9.8)-(9.9)), the barometer's (6.22) where the laser finds no floor;
  * position and velocity from :class:`~baselines.estimation.kalman.NedKalmanFilter` (6.23)-(6.31)
    driven by the IMU's specific force, updated by both;
  * the heading from the localizer (the IMU's yaw plus an offset pulled towards each valid
    localizer heading), roll, pitch and rates from the IMU.

- :class:`OracleSAFMCAgent` (measures ``"oracle"``) on ``info["state"]``: control quality alone.

Pure numpy, scipy and filterpy; no I/O.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import chi2

from baselines.agents.base import Agent, AgentError, AirframeName, Measures
from baselines.agents.waypoints import WaypointTrajectory
from baselines.control.stick import StickController
from baselines.estimation.kalman import KalmanConfig, NedKalmanFilter, ned_acceleration
from baselines.estimation.position_velocity import baro_height
from baselines.estimation.samples import new_sample
from baselines.geometry import LaserGeometry, wrap_angle
from baselines.localization.height import HeightConfig, HeightEstimator
from baselines.localization.planar import (
    KnownMap,
    PlanarLocalizer,
    PlanarLocalizerConfig,
    known_map_from_plan,
    mounted_config,
)
from uav_envs.frames import FloatArray

#: The throttle stick held after touch-down (the quadrotor's climb-rate reference fully down).
MOTORS_DOWN: FloatArray = np.array([0.0, 0.0, -1.0, 0.0])


class SAFMCReference:
    """The mission's reference: climb, path, hold over the release point, descent.

    Args:
        start: Take-off point, NED ``(x, y, z)`` [m], shape ``(3,)``.
        waypoints: The mission path, rows ``(x, y, height)`` [m], shape ``(k, 3)``; the last row is
            the release point.
        speed: Cruise speed along the path [m/s].
        acceleration: Acceleration of the speed profile [m/s^2].
        hold: Time held over the release point [s].
        landing: ``(x, y)`` of the landing point [m]; ``None`` lands below the release point.
        descent_speed: Speed of the way to the landing point and of the descent [m/s].
        touchdown_height: Height of the descent's end [m] (a little below the CG's height on the
            floor, so that the vehicle settles).
        start_delay: Time on the floor before the climb [s].

    Raises:
        AgentError: For a malformed path or a non-positive speed, acceleration or hold.
    """

    def __init__(
        self,
        start: ArrayLike,
        waypoints: ArrayLike,
        speed: float = 0.5,
        acceleration: float = 0.3,
        hold: float = 5.0,
        landing: ArrayLike | None = None,
        descent_speed: float = 0.3,
        touchdown_height: float = 0.1,
        start_delay: float = 1.0,
    ) -> None:
        s = np.asarray(start, dtype=np.float64).reshape(-1)
        w = np.asarray(waypoints, dtype=np.float64)
        if s.shape != (3,) or not np.all(np.isfinite(s)):
            raise AgentError(f"SAFMCReference: start must be NED (x, y, z), got {start!r}")
        if w.ndim != 2 or w.shape[1] != 3 or len(w) < 1:
            raise AgentError(f"SAFMCReference: waypoints must have shape (k, 3), got {w.shape}")
        if not (hold > 0.0 and descent_speed > 0.0):
            raise AgentError(
                f"SAFMCReference: hold and descent_speed must be positive, got {hold}, {descent_speed}"
            )
        rows = np.vstack([[s[0], s[1], -s[2]], w])
        self.path = WaypointTrajectory(rows, speed, acceleration, start_delay)
        release = w[-1]
        self.release = np.array([release[0], release[1], -release[2]])
        lx, ly = (release[0], release[1]) if landing is None else np.asarray(landing, dtype=np.float64)[:2]
        if landing is None:
            down = np.array([release, [lx, ly, touchdown_height]])
        else:
            down = np.array([release, [lx, ly, release[2]], [lx, ly, touchdown_height]])
        #: The way to the landing point at the release height, then the vertical descent.
        self.descent = WaypointTrajectory(down, descent_speed, acceleration, 0.0)
        self.hold = float(hold)
        #: When the hold over the release point begins and ends, and the descent ends [s].
        self.hold_start = self.path.total
        self.hold_end = self.hold_start + self.hold
        self.total = self.hold_end + self.descent.total

    def at(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Reference at mission time ``t`` [s]: NED position, velocity, acceleration, each ``(3,)``."""
        if t < self.hold_start:
            return self.path.at(t)
        if t < self.hold_end:
            return self.release.copy(), np.zeros(3), np.zeros(3)
        return self.descent.at(t - self.hold_end)

    def finished(self, t: float) -> bool:
        """Whether the descent has ended (one second after its reference reaches the floor)."""
        return t >= self.total + 1.0


@dataclass(frozen=True)
class ReleaseRule:
    """When an agent asks for the payload's release: over the target and slow, by its own state.

    The same test as the environment's automatic release (its ``release_radius`` and
    ``release_speed``), applied to the state the agent flies on.

    Attributes:
        target: ``(x, y)`` of the target's centre [m], shape ``(2,)``.
        radius: Largest horizontal distance from the target's centre [m].
        speed: Highest speed [m/s].

    Raises:
        AgentError: For a target that is not two finite numbers, or a non-positive radius or speed.
    """

    target: tuple[float, float]
    radius: float = 0.15
    speed: float = 0.1

    def __post_init__(self) -> None:
        t = np.asarray(self.target, dtype=np.float64).reshape(-1)
        if t.shape != (2,) or not np.all(np.isfinite(t)):
            raise AgentError(f"ReleaseRule: target must be (x, y) [m], got {self.target!r}")
        for name in ("radius", "speed"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise AgentError(f"ReleaseRule.{name} must be positive, got {v!r}")

    def offset(self, position: ArrayLike) -> float:
        """Horizontal distance of an NED ``position`` [m] from the target's centre [m]."""
        p = np.asarray(position, dtype=np.float64).reshape(-1)
        return math.hypot(float(p[0]) - float(self.target[0]), float(p[1]) - float(self.target[1]))

    def fires(self, position: ArrayLike, velocity: ArrayLike) -> bool:
        """Whether NED ``position`` [m] and ``velocity`` [m/s], each ``(3,)``, are over the
        target and slow."""
        v = np.asarray(velocity, dtype=np.float64).reshape(-1)
        return self.offset(position) <= self.radius and float(np.linalg.norm(v)) <= self.speed


class _SAFMCBase(Agent):
    """The reference, the release decision and the loop shared by the two agents.

    Attributes:
        release_time: ``info["t"]`` of the step at which the agent asked for the release [s], or ``None``.
        release_state: The agent's NED position [m] and velocity [m/s] there (the estimate, for
            the sensor agent), or ``None``.
    """

    def __init__(
        self,
        airframe: AirframeName,
        dt: float,
        reference: SAFMCReference,
        yaw_ref: float = 0.0,
        controller: StickController | None = None,
        release: ReleaseRule | None = None,
    ) -> None:
        if airframe not in ("quadrotor", "coaxial"):
            raise AgentError(f"unknown airframe {airframe!r}")
        self.airframe = airframe
        self.dt = float(dt)
        self.reference = reference
        self.yaw_ref = float(yaw_ref)
        self.controller = controller if controller is not None else StickController(airframe, dt)
        self.release = release
        self.t0: float | None = None
        self.release_time: float | None = None
        self.release_state: tuple[FloatArray, FloatArray] | None = None
        self._release_now = False

    def reset(self, seed: int | None = None) -> None:
        """Restart the mission."""
        self.controller.reset()
        self.t0 = None
        self.release_time = None
        self.release_state = None
        self._release_now = False

    def release_requested(self) -> bool:
        """Whether the last :meth:`act` asks for the payload's release (on one step only; always
        ``False`` without a :class:`ReleaseRule`)."""
        return self._release_now

    def _sticks(self, t: float, position: Any, velocity: Any, euler: Any, rates: Any) -> FloatArray:
        if self.t0 is None:
            self.t0 = t
        tau = t - self.t0
        self._release_now = False
        if self.release is not None and self.release_time is None and tau >= self.reference.hold_start:
            if self.release.fires(position, velocity):
                self._release_now = True
                self.release_time = t
                self.release_state = (
                    np.array(position, dtype=np.float64),
                    np.array(velocity, dtype=np.float64),
                )
            elif tau >= self.reference.hold_end - 0.5 * self.dt:  # hold on until the agent has asked
                self.t0 = t - (self.reference.hold_end - 0.5 * self.dt)
                tau = t - self.t0
        if self.reference.finished(tau):
            return MOTORS_DOWN.copy()
        pr, vr, ar = self.reference.at(tau)
        return self.controller.command(position, velocity, euler, rates, pr, vr, ar[:2], self.yaw_ref)


class OracleSAFMCAgent(_SAFMCBase):
    """Fly the mission on the ground-truth state ``info["state"]`` (control quality alone).

    Args:
        airframe: ``"quadrotor"`` or ``"coaxial"``.
        dt: Control period [s].
        reference: The mission's reference.
        yaw_ref: Heading held [rad].
        controller: Stick controller (default the airframe's thesis loop).
        release: When to ask for the release, tested on the true state; ``None`` never asks
            (for the environment's automatic release).
    """

    measures: ClassVar[Measures] = "oracle"

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from ``info["state"]`` and the reference at ``info["t"]``."""
        st = info["state"]
        return self._sticks(
            float(info.get("t", 0.0)), st["position"], st["velocity"], st["euler"], st["body_rates"]
        )


@dataclass(frozen=True)
class SAFMCEstimatorConfig:
    """Settings of :class:`SAFMCStateEstimator`.

    Attributes:
        accel_sigma: Acceleration input noise of the filter per NED axis [m/s^2] ((6.31)).
        bias_sigma: Random-walk density of the filter's acceleration bias [m/s^2/sqrt(s)].
        start_sigma: Standard deviation of the take-off point per axis [m].
        fix_sigma: Model error added to each localizer position per axis [m].
        height_sigma: Model error added to each height-laser height [m].
        baro_sigma: Standard deviation of a barometer height [m].
        gate: Probability of the chi-square gate on a localizer position's innovation.
        relock_after: Refused fixes in a row after which the position covariance is widened.
        heading_gain: Fraction of a localizer heading correction applied per scan [1].
        heading_gate: Largest heading correction taken from one scan [rad].
        scan_interval: Shortest time between two scans localized, and between two height scans [s].
        band_edges: Heights of the scan plane [m] at which the known map changes (the window's
            sill and lintel); one map is built in the middle of each band.
        localizer: Settings of the localizer; its mount and range are replaced by the laser's.
        height: Settings of the height estimator.
    """

    accel_sigma: float = 0.5
    bias_sigma: float | None = 0.05
    start_sigma: float = 0.15
    fix_sigma: float = 0.03
    height_sigma: float = 0.02
    baro_sigma: float = 0.12
    gate: float = 0.9999
    relock_after: int = 10
    heading_gain: float = 0.3
    heading_gate: float = math.radians(10.0)
    scan_interval: float = 0.09
    band_edges: tuple[float, ...] = (0.9, 2.1)
    localizer: PlanarLocalizerConfig = field(default_factory=PlanarLocalizerConfig)
    height: HeightConfig = field(default_factory=HeightConfig)

    def __post_init__(self) -> None:
        for name in ("accel_sigma", "start_sigma", "fix_sigma", "height_sigma", "baro_sigma", "heading_gate"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise AgentError(f"SAFMCEstimatorConfig.{name} must be positive, got {v!r}")
        if not 0.0 < self.gate < 1.0:
            raise AgentError(f"SAFMCEstimatorConfig.gate must be in (0, 1), got {self.gate!r}")
        if not 0.0 < self.heading_gain <= 1.0:
            raise AgentError(
                f"SAFMCEstimatorConfig.heading_gain must be in (0, 1], got {self.heading_gain!r}"
            )
        if not (math.isfinite(self.scan_interval) and self.scan_interval >= 0.0):
            raise AgentError(f"SAFMCEstimatorConfig.scan_interval must be >= 0, got {self.scan_interval!r}")
        if list(self.band_edges) != sorted(self.band_edges):
            raise AgentError(f"SAFMCEstimatorConfig.band_edges must increase, got {self.band_edges!r}")


@dataclass
class SAFMCEstimate:
    """One step's estimate, NED and SI.

    Attributes:
        position: ``(x, y, z)`` [m], ``(3,)``.
        velocity: ``(v_n, v_e, v_d)`` [m/s], ``(3,)``.
        euler: Roll, pitch, corrected yaw [rad], ``(3,)``.
        body_rates: ``(p, q, r)`` [rad/s], ``(3,)``.
    """

    position: FloatArray
    velocity: FloatArray
    euler: FloatArray
    body_rates: FloatArray


@dataclass
class SAFMCFixStatus:
    """Counters since the last reset: scans localized, fixes fused, refused and missing; height
    scans with and without a floor line."""

    scans: int = 0
    fixes: int = 0
    rejected: int = 0
    no_fix: int = 0
    height_fixes: int = 0
    height_missing: int = 0

    def as_dict(self) -> dict[str, float]:
        """The counters with a ``safmc_`` prefix, for the evaluation tool's metrics."""
        return {f"safmc_{k}": float(v) for k, v in self.__dict__.items()}


class SAFMCStateEstimator:
    """Pose and velocity from the known map, the height laser, the barometer and the IMU.

    See the module docstring. :meth:`reset` with the take-off point, then :meth:`update` once a
    control step with the observation (``imu`` (9,), ``baro`` (1,), ``laser`` (n,),
    ``height_laser`` (m,)) and ``info`` (only ``sample_time`` is read).

    Args:
        dt: Control period [s].
        laser: The horizontal laser's beam angles, mount and range.
        height_laser: The vertical laser's, or ``None`` (barometer only).
        plan: The floor plan (its corners and walls, at the heights of the bands).
        p0: Barometer floor pressure [Pa] ((6.22)).
        config: Settings.

    Raises:
        AgentError: For a non-positive ``dt`` or ``p0``.
    """

    def __init__(
        self,
        dt: float,
        laser: LaserGeometry,
        height_laser: LaserGeometry | None,
        plan: Any,
        p0: float,
        config: SAFMCEstimatorConfig | None = None,
    ) -> None:
        if not (math.isfinite(dt) and dt > 0.0):
            raise AgentError(f"SAFMCStateEstimator: dt must be positive, got {dt!r}")
        if not (math.isfinite(p0) and p0 > 0.0):
            raise AgentError(f"SAFMCStateEstimator: p0 must be a positive pressure [Pa], got {p0!r}")
        self.dt = float(dt)
        self.laser = laser
        self.p0 = float(p0)
        self.config = config if config is not None else SAFMCEstimatorConfig()
        c = self.config
        loc_cfg = mounted_config(c.localizer, laser)
        (_, _), (_, _), (h0, h1) = plan.bounds
        edges = [h0, *c.band_edges, max(h1, c.band_edges[-1] + 0.1 if c.band_edges else h1)]
        self.bands = [(lo, hi) for lo, hi in itertools.pairwise(edges) if hi > lo]
        self.maps: list[KnownMap] = [known_map_from_plan(plan, 0.5 * (lo + hi)) for lo, hi in self.bands]
        self.localizers = [PlanarLocalizer(m, loc_cfg) for m in self.maps]
        #: Scan plane above the CG [m] (FRD z of the mount is negative upwards).
        self.scan_offset = -float(np.asarray(laser.mount_position)[2])
        self.height: HeightEstimator | None = None
        if height_laser is not None:
            self.height = HeightEstimator(
                height_laser.angles, height_laser.mount_rotation, height_laser.mount_position, c.height
            )
        self.gate_threshold = float(chi2.ppf(c.gate, 2))
        self.filter = NedKalmanFilter(KalmanConfig(accel_sigma=c.accel_sigma, bias_sigma=c.bias_sigma))
        self.status = SAFMCFixStatus()
        self.reset(np.zeros(3))

    def reset(self, start: ArrayLike, yaw: float = 0.0) -> None:
        """Start at rest at NED ``start`` [m] with the map heading ``yaw`` [rad].

        Raises:
            AgentError: If ``start`` is not 3 finite numbers.
        """
        s = np.asarray(start, dtype=np.float64).reshape(-1)
        if s.shape != (3,) or not np.all(np.isfinite(s)):
            raise AgentError(f"SAFMCStateEstimator.reset: start must be NED (x, y, z), got {start!r}")
        c = self.config
        x0 = np.zeros(self.filter.dim)
        x0[:3] = s
        self.filter.x = x0
        p = [c.start_sigma**2] * 2 + [0.05**2] + [0.05**2] * 3
        if self.filter.dim == 9:
            p += [0.2**2] * 3
        self.filter.P = np.diag(p)
        self.start_yaw = float(yaw)
        self.yaw_offset: float | None = None
        self.laser_time = -math.inf
        self.height_time = -math.inf
        self.last_scan = -math.inf
        self.last_height = -math.inf
        self.started = False
        self.refused = 0
        self.status = SAFMCFixStatus()

    def _band(self, scan_height: float) -> int:
        for i, (_, hi) in enumerate(self.bands):
            if scan_height < hi:
                return i
        return len(self.bands) - 1

    def update(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> SAFMCEstimate:
        """Fuse one step's observation (never reads ``info["state"]``).

        Raises:
            AgentError: Without ``imu``, ``baro`` or ``laser`` in ``obs``.
        """
        for key in ("imu", "baro", "laser"):
            if key not in obs:
                raise AgentError(f"SAFMCStateEstimator needs the {key!r} observation, got {sorted(obs)}")
        c, kf = self.config, self.filter
        imu = np.asarray(obs["imu"], dtype=np.float64).reshape(-1)
        f, rates, att = imu[0:3], imu[3:6].copy(), imu[6:9].copy()
        roll, pitch = float(att[0]), float(att[1])
        if self.yaw_offset is None:  # the IMU's yaw has its own zero: tie it to the start heading
            self.yaw_offset = wrap_angle(self.start_yaw - float(att[2]))
        yaw = wrap_angle(float(att[2]) + self.yaw_offset)
        if self.started:
            kf.predict(ned_acceleration(f, [roll, pitch, yaw]), self.dt)
        self.started = True
        fused_height = False
        if self.height is not None and "height_laser" in obs:
            is_new, self.height_time = new_sample(info, "height_laser", self.height_time)
            if is_new and self.height_time >= self.last_height + c.scan_interval - 1e-9:
                self.last_height = self.height_time
                est = self.height.estimate(np.asarray(obs["height_laser"], dtype=np.float64), roll, pitch)
                if est.valid:
                    sigma = math.hypot(est.sigma, c.height_sigma)
                    fused_height = kf.update_height(est.height, sigma)
                    self.status.height_fixes += 1
                else:
                    self.status.height_missing += 1
        if not fused_height and self.height is None:
            kf.update_height(
                baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), self.p0), c.baro_sigma
            )
        is_new, self.laser_time = new_sample(info, "laser", self.laser_time)
        if is_new and self.laser_time >= self.last_scan + c.scan_interval - 1e-9:
            self.last_scan = self.laser_time
            self._localize(np.asarray(obs["laser"], dtype=np.float64), roll, pitch, yaw)
            yaw = wrap_angle(float(att[2]) + self.yaw_offset)
        x = kf.x
        return SAFMCEstimate(x[0:3].copy(), x[3:6].copy(), np.array([roll, pitch, yaw]), rates)

    def _localize(self, ranges: FloatArray, roll: float, pitch: float, yaw: float) -> None:
        c, kf, st = self.config, self.filter, self.status
        assert self.yaw_offset is not None
        st.scans += 1
        p = kf.x[:3]
        loc = self.localizers[self._band(-float(p[2]) + self.scan_offset)]
        loc.reset([float(p[0]), float(p[1]), yaw])
        res = loc.update(ranges, self.laser.angles, roll, pitch)
        if res.heading_valid:
            d_psi = wrap_angle(float(res.pose[2]) - yaw)
            if abs(d_psi) <= c.heading_gate:
                self.yaw_offset = wrap_angle(self.yaw_offset + c.heading_gain * d_psi)
        if not res.position_valid:
            st.no_fix += 1
            return
        r = res.covariance[:2, :2] + c.fix_sigma**2 * np.eye(2)
        nu = res.pose[:2] - p[:2]
        if float(nu @ np.linalg.solve(kf.P[:2, :2] + r, nu)) > self.gate_threshold:
            st.rejected += 1
            self.refused += 1
            if self.refused >= c.relock_after:
                pp = kf.P
                pp[:2, :2] += c.start_sigma**2 * np.eye(2)
                kf.P = pp
                self.refused = 0
            return
        self.refused = 0
        kf.update_position(res.pose[:2], r, axes=(0, 1))
        st.fixes += 1


class SensorSAFMCAgent(_SAFMCBase):
    """Fly the mission on the sensors only (see the module docstring).

    Args:
        airframe: ``"quadrotor"`` or ``"coaxial"``.
        dt: Control period [s].
        reference: The mission's reference (its start is the take-off point the estimator starts at).
        estimator: The state estimator.
        yaw_ref: Heading held [rad] (also the start heading the estimator takes).
        controller: Stick controller (default the airframe's thesis loop).
        release: When to ask for the release, tested on the estimate; ``None`` never asks.

    Attributes:
        last_estimate: The estimate of the last step (``None`` before the first).
        diagnostics: The estimator's counters after the last step.
    """

    measures: ClassVar[Measures] = "sensors"

    def __init__(
        self,
        airframe: AirframeName,
        dt: float,
        reference: SAFMCReference,
        estimator: SAFMCStateEstimator,
        yaw_ref: float = 0.0,
        controller: StickController | None = None,
        release: ReleaseRule | None = None,
    ) -> None:
        super().__init__(airframe, dt, reference, yaw_ref, controller, release)
        self.estimator = estimator
        self.last_estimate: SAFMCEstimate | None = None
        self.diagnostics: dict[str, float] = estimator.status.as_dict()

    def reset(self, seed: int | None = None) -> None:
        """Restart the mission and the estimator at the take-off point."""
        super().reset(seed)
        p0 = self.reference.path.points[0]
        self.estimator.reset(p0, self.yaw_ref)
        self.last_estimate = None

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from the sensor estimate (never reads ``info["state"]``); the release decision
        (:meth:`release_requested`) is taken on the estimate too."""
        est = self.estimator.update(obs, info)
        self.last_estimate = est
        t = float(info.get("t", 0.0))
        sticks = self._sticks(t, est.position, est.velocity, est.euler, est.body_rates)
        self.diagnostics = self.estimator.status.as_dict()
        if self.release is not None and self.release_state is not None:
            # Where the estimate put the vehicle when it asked: its offset from the target [m].
            self.diagnostics["release_estimate_offset_m"] = self.release.offset(self.release_state[0])
        return sticks
