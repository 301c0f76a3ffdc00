"""The sensor-only state estimate of the agents: laser walls + IMU + barometer (no ground truth).

:class:`WallStateEstimator` keeps the estimate the thesis's coaxial helicopter flew with in the
corner (sections 4.6-4.7): horizontal position from the distances to known walls
(:class:`~baselines.agents.sensing.WallLocator`), heading from the IMU corrected by the wall
directions, velocity by Kalman filtering the positions with the IMU acceleration
(:class:`~baselines.agents.sensing.PositionVelocityFilter`), and height and climb rate from the
barometer (6.22) filtered the same way.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines.agents.sensing import (
    KnownWall,
    LaserGeometry,
    PositionVelocityFilter,
    TiltFilter,
    WallLocator,
    baro_height,
    wrap,
)
from uav_envs.frames import FloatArray


@dataclass
class Estimate:
    """One step's estimate, NED and SI.

    Attributes:
        position: ``(x, y, z)`` [m].
        velocity: ``(v_n, v_e, v_d)`` [m/s].
        euler: Roll, pitch and the corrected yaw [rad].
        body_rates: ``(p, q, r)`` from the gyros [rad/s].
        laser_fix: Whether this step brought a laser position fix.
    """

    position: FloatArray
    velocity: FloatArray
    euler: FloatArray
    body_rates: FloatArray
    laser_fix: bool


class WallStateEstimator:
    """Position, velocity and heading from a laser that sees known walls, the IMU and the barometer.

    Args:
        dt: Control period [s].
        laser: The laser's geometry.
        walls: Known wall faces used for the position fix.
        p0: Barometer floor pressure [Pa].
        position_guess: Where the episode is expected to start, ``(x, y)`` [m] (gates the first fit).
        yaw_gain: Fraction of the laser heading correction applied per scan (a low-pass) [1].
        first_gate: Inlier gate of the first scan [m] (the start is uncertain); later scans use
            ``gate``.
        gate: Inlier gate once tracking [m].
        imu_acceleration: Drive the horizontal filter with the IMU acceleration; ``False`` makes it a
            constant-velocity filter (for IMUs whose attitude is poor in accelerating flight, such
            as the ArduIMU, section 3.6, whose tilt error would bias the acceleration).
        accel_sigma: Acceleration uncertainty of the horizontal filter [m/s^2].
        tilt_filter: Re-filter the IMU's roll and pitch with :class:`~baselines.agents.sensing.TiltFilter`
            (for the ArduIMU); ``False`` uses them as they come (the IG-500N).
    """

    def __init__(
        self,
        dt: float,
        laser: LaserGeometry,
        walls: Sequence[KnownWall],
        p0: float,
        position_guess: Sequence[float],
        yaw_gain: float = 0.3,
        first_gate: float = 1.0,
        gate: float = 0.35,
        imu_acceleration: bool = True,
        accel_sigma: float = 0.8,
        tilt_filter: bool = False,
    ) -> None:
        self.dt = float(dt)
        self.laser = laser
        self.locator = WallLocator(walls, gate=first_gate)
        self.first_gate = float(first_gate)
        self.gate = float(gate)
        self.p0 = float(p0)
        self.position_guess = np.asarray(position_guess, dtype=np.float64)[:2]
        self.yaw_gain = float(yaw_gain)
        self.imu_acceleration = bool(imu_acceleration)
        self.tilt = TiltFilter(self.dt) if tilt_filter else None
        self.horizontal = PositionVelocityFilter(
            self.dt, n_axes=2, accel_sigma=accel_sigma, position_sigma=0.03
        )
        self.vertical = PositionVelocityFilter(self.dt, n_axes=1, accel_sigma=0.8, position_sigma=0.12)
        self.reset()

    def reset(self) -> None:
        """Forget everything but the configuration."""
        self.horizontal.reset()
        self.vertical.reset()
        self.yaw_offset = 0.0
        self.laser_time = -math.inf
        self.have_yaw_fix = False
        self.locator.gate = self.first_gate
        if self.tilt is not None:
            self.tilt.reset()

    def _new_laser(self, info: Mapping[str, Any]) -> bool:
        times = info.get("sample_time", {})
        t = float(times.get("laser", math.nan)) if isinstance(times, Mapping) else math.nan
        if math.isnan(t):
            return True
        if t > self.laser_time + 1e-9:
            self.laser_time = t
            return True
        return False

    def update(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> Estimate:
        """Fuse one step's observation.

        Args:
            obs: With ``imu`` (9,), ``baro`` (1,) and ``laser`` (n,).
            info: The step's info (only ``sample_time`` is read).
        """
        imu = np.asarray(obs["imu"], dtype=np.float64)
        f, rates, att = imu[0:3], imu[3:6], imu[6:9].copy()
        if self.tilt is not None:
            att[0], att[1] = self.tilt.update(rates, float(att[0]), float(att[1]))
        yaw = wrap(float(att[2]) + self.yaw_offset)
        euler = np.array([float(att[0]), float(att[1]), yaw])
        acc = PositionVelocityFilter.ned_acceleration(f, euler)
        if self.horizontal.initialised:
            self.horizontal.predict(acc[:2] if self.imu_acceleration else np.zeros(2))
        if self.vertical.initialised:
            self.vertical.predict([-acc[2]])
        self.vertical.update([baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), self.p0)])
        fix = False
        if "laser" in obs and self._new_laser(info):
            pts = self.laser.level_points(obs["laser"], float(att[0]), float(att[1]))
            guess = self.horizontal.position if self.horizontal.initialised else self.position_guess
            wf = self.locator.locate(pts, guess, yaw)
            if wf.yaw is not None:
                gain = self.yaw_gain if self.have_yaw_fix else 1.0
                self.yaw_offset = wrap(self.yaw_offset + gain * wrap(wf.yaw - yaw))
                self.have_yaw_fix = True
            if wf.position is not None:
                self.horizontal.update(wf.position)
                self.locator.gate = self.gate
                fix = True
            elif wf.yaw is not None and self.horizontal.initialised:
                self._partial_update(wf)
        h = float(self.vertical.position[0]) if self.vertical.initialised else 0.0
        vh = float(self.vertical.velocity[0]) if self.vertical.initialised else 0.0
        p = self.horizontal.position if self.horizontal.initialised else self.position_guess.copy()
        v = self.horizontal.velocity if self.horizontal.initialised else np.zeros(2)
        euler[2] = wrap(float(att[2]) + self.yaw_offset)
        return Estimate(np.array([p[0], p[1], -h]), np.array([v[0], v[1], -vh]), euler, rates.copy(), fix)

    def _partial_update(self, wf: Any) -> None:
        """Fuse the distance to a single seen wall (only the position along its normal)."""
        for wall, d in zip(self.locator.walls, wf.distances, strict=True):
            if not np.isfinite(d):
                continue
            kf = self.horizontal.kf
            h = np.array([[wall.normal[0], 0.0, wall.normal[1], 0.0]])
            r = float(kf.R[0, 0])
            innovation = wall.offset + float(d) - float((h @ kf.x)[0, 0])
            s = float((h @ kf.P @ h.T)[0, 0]) + r
            k = (kf.P @ h.T) / s  # Kalman gain of a scalar measurement
            kf.x = kf.x + k * innovation
            i_kh = np.eye(4) - k @ h
            kf.P = i_kh @ kf.P @ i_kh.T + r * (k @ k.T)  # Joseph form
