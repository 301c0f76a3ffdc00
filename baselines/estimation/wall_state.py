"""The sensor-only state estimate of the agents: laser walls + IMU + barometer (no ground truth).

:class:`WallStateEstimator` keeps the estimate the thesis's coaxial helicopter flew with in the
corner (sections 4.6-4.7): horizontal position from the distances to known walls
(:class:`~baselines.localization.walls.WallLocator`), heading from the IMU corrected by the wall
directions, velocity by Kalman filtering the positions with the IMU acceleration
(:class:`~baselines.estimation.position_velocity.PositionVelocityFilter`), and height and climb rate from the
barometer (6.22) filtered the same way.

For the coaxial helicopter and its ArduIMU the roll and pitch are the weak part: the unit's
attitude leans by its accelerometer bias over ``g`` and by its gyro bias over its tilt gain
(together 0.01-0.03 rad on the ArduIMU figures of ``uav_envs.sensors.imu``), and the observer of
the inner loop (section 4.5) holds the *measured* angle at the command. A tilt error ``delta``
is then a constant acceleration ``g delta`` (0.1-0.3 m/s^2) that the outer loop (4.63), which has
no integral, can only balance with a position error ``g delta / omega_n^2`` (0.2-0.5 m at
``omega_n = 0.76 rad/s``); it also enters the filter's acceleration input and biases the
velocity. With ``thrust_tilt=True`` the estimator uses what the helicopter's dynamics give
instead: its thrust acts along the body ``z`` axis, so near hover the horizontal acceleration
is ``(-T theta, T phi)`` in the heading frame (the steady-state gain ``G_a`` of (4.64)), and the
laser positions tell the true acceleration. The horizontal filter takes the thrust-only
acceleration ``R(phi, theta, psi) (0, 0, f_z) + g e_3`` as its input with an acceleration bias
state (:class:`~baselines.estimation.position_velocity.PositionVelocityFilter` with ``bias_sigma``), and the
reported roll and pitch are corrected by that bias, ``phi + b_y / T`` and ``theta - b_x / T``
(``b`` in the heading frame, ``T = -f_z``). The corrected angles are, at low frequency, the
true acceleration over ``T``; holding them at the command makes the acceleration follow the
command of (4.64) whatever the IMU's tilt bias, and the filter's velocity is unbiased.

Two more biases matter for the dual loop on the ArduIMU: the inner loop turns a gyro bias ``b``
in ``p`` or ``q`` into an angle offset of about ``0.5 s * b``, so the tilt filter's gyro-bias
estimate (learnt within about 10 s) is taken off the reported rates; and with ``thrust_tilt`` the
height filter also estimates the vertical accelerometer bias, which would otherwise bias the
climb rate (0.1 m/s per 0.2 m/s^2) and so the height held by the outer loop.

Robust wall fixes (``robust=True``, what the corner-hover agents fly). In a furnished room the
returns near a wall are not all the wall's: a cabinet against it, the far wall of a corridor seen
through a door, a pillar or a jamb. The walls are then taken only from the dominant lines of the
scan (:class:`~baselines.localization.wall_segments.SegmentWallLocator`: split-and-merge segments of
section 8.3.2, long, parallel to the known wall and near its predicted face), and every wall
distance is gated by its Kalman innovation: with ``nu = offset + d - n . p`` and ``s = n P n^T +
sigma_d^2`` the fix is fused (a scalar update along the wall's normal) only if ``nu^2 / s`` is below
the chi-square quantile ``chi2_1(gate_probability)``; otherwise the next candidate (farthest first:
furniture stands in front of a wall) is tried, and if none passes the wall is not fixed this scan.
A segment that matches faces on different lines of one wall (the wall and a cabinet front
against it, at the same distance from the scanner) goes only to the faces it can be the first hit
on, seen from where each face puts the vehicle (``visibility``,
:class:`~baselines.estimation.face_visibility.VisibleSegmentLocator`): the wall is hidden behind
the cabinet along the cabinet's span, and the cabinet front is not on the rays of a segment on
the open wall beside it.
Without a fix (an inconsistent scan, a laser blackout, a view without walls) the filter runs on the
inertial prediction alone, its covariance ``P`` grows, and the gate widens with it;
:attr:`WallStateEstimator.status` counts the fixes, the rejections and the time held on the inertial
estimate. The filter starts at ``position_guess`` with the start's uncertainty (``initial_sigma``),
so the first scan is gated too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.stats import chi2

from baselines.estimation.face_visibility import VisibleSegmentLocator
from baselines.estimation.fast_walls import CompiledWallLocator, ScanLeveller
from baselines.estimation.position_velocity import PositionVelocityFilter, baro_height
from baselines.estimation.samples import new_sample
from baselines.estimation.tilt import TiltFilter
from baselines.geometry import LaserGeometry, wrap_angle
from baselines.localization.wall_segments import SegmentLocatorConfig, SegmentWallLocator
from baselines.localization.walls import KnownWall
from uav_envs.frames import GRAVITY, FloatArray


@dataclass
class Estimate:
    """One step's estimate, NED and SI.

    Attributes:
        position: ``(x, y, z)`` [m].
        velocity: ``(v_n, v_e, v_d)`` [m/s].
        euler: Roll, pitch and the corrected yaw [rad].
        body_rates: ``(p, q, r)`` from the gyros [rad/s]; with the tilt filter, ``p`` and ``q`` less
            its gyro-bias estimate.
        laser_fix: Whether this step brought a laser position fix.
        tilt_correction: Correction added to the IMU's roll and pitch [rad], shape ``(2,)``
            (zeros unless the estimator's ``thrust_tilt`` is on).
        walls_fixed: Walls whose distance was fused this step (robust mode; 2 or 0 otherwise).
        walls_rejected: Walls seen this step whose every candidate failed the innovation gate.
    """

    position: FloatArray
    velocity: FloatArray
    euler: FloatArray
    body_rates: FloatArray
    laser_fix: bool
    tilt_correction: FloatArray = field(default_factory=lambda: np.zeros(2))
    walls_fixed: int = 0
    walls_rejected: int = 0


@dataclass
class WallFixStatus:
    """Counters of the wall fixes of an episode (the agents' ``diagnostics``).

    Attributes:
        scans: Laser scans processed.
        fix_scans: Scans that fused at least one wall distance.
        full_fix_scans: Scans that fused both walls' (or all) distances.
        rejected: Wall measurements dropped by the innovation gate.
        inertial_time: Time since the last fused wall distance [s] (the estimate runs on the
            inertial prediction alone meanwhile).
        longest_inertial_time: Longest such stretch of the episode [s].
    """

    scans: int = 0
    fix_scans: int = 0
    full_fix_scans: int = 0
    rejected: int = 0
    inertial_time: float = 0.0
    longest_inertial_time: float = 0.0

    def as_dict(self, hold_after: float) -> dict[str, Any]:
        """The counters, plus ``wall_fix``: a wall was fused within the last ``hold_after`` seconds."""
        return {
            "wall_fix": self.inertial_time <= hold_after,
            "wall_fix_scans": self.fix_scans,
            "wall_full_fix_scans": self.full_fix_scans,
            "wall_fix_rejected": self.rejected,
            "laser_scans": self.scans,
            "inertial_hold_s": self.inertial_time,
            "longest_inertial_hold_s": self.longest_inertial_time,
        }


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
        tilt_filter: Re-filter the IMU's roll and pitch with :class:`~baselines.estimation.tilt.TiltFilter`
            (for the ArduIMU); ``False`` uses them as they come (the IG-500N). The filter's gyro-bias
            estimate is then also taken off the reported roll and pitch rates (near level the
            Euler-rate biases it estimates are those of ``p`` and ``q``).
        thrust_tilt: Estimate the roll and pitch error from the laser positions through the
            thrust direction (see the module docstring); only for a vehicle whose horizontal
            acceleration near hover is its tilt times its thrust.
        bias_sigma: Random-walk density of the acceleration bias with ``thrust_tilt``
            [m/s^2/sqrt(s)]; it sets how fast the tilt correction follows.
        max_tilt_correction: Bound on each tilt correction [rad].
        gyro_bias_time_constant: ``bias_time_constant`` of the tilt filter [s]. With its 2 s pull
            the error dynamics are ``s^2 + 0.5 s + 0.25`` (0.5 rad/s, damping 0.5): a gyro bias is
            learnt within about 10 s, which matters because the inner loop turns a rate bias
            ``b`` into an angle offset of about ``0.5 b`` [s] that no tilt correction sees.
        vertical_bias_sigma: Random-walk density of the vertical accelerometer bias with
            ``thrust_tilt`` [m/s^2/sqrt(s)].
        robust: Take the walls from the dominant scan lines and gate every wall distance by its
            innovation (see the module docstring); ``False`` (default) keeps the inlier-gate
            fits of :class:`~baselines.localization.walls.WallLocator`.
        segments: Settings of the segment search in robust mode.
        gate_probability: Probability of the chi-square innovation gate in robust mode [1].
        initial_sigma: Standard deviation of ``position_guess`` per axis in robust mode [m].
        wall_sigma: Model error added to a fitted wall distance in robust mode [m].
        yaw_gate: Largest heading correction of one scan once the heading is fixed, in robust
            mode [rad]; a larger one (a scan skewed by a fast turn) leaves the heading as it is.
        fix_interval: Shortest time between two scans processed in robust mode [s]; ``0``
            (default) processes every scan (on the quadrotor's 40 Hz UTM-30LX, 20 Hz made the
            bare-corner hover 0.054 m RMS instead of 0.045 m over 20 s); a larger value bounds
            the cost of the line extraction.
        landmarks: Known faces the robust fixes are taken from, each parallel to one of
            ``walls`` (the pieces of the walls between openings, the fronts of furniture against
            them, section 9.2); a segment matched to a face of offset ``c`` measures
            ``n . p = c + d`` along that wall's normal. ``None``: the walls themselves.
        relock_scans: Processed scans in a row in which a wall's fix came from a nearer line
            while its farthest candidate failed the gate, after which the position variance
            along the wall's normal is raised by ``initial_sigma^2`` (robust mode).
        visibility: Give a segment that matches faces on different lines of one wall (a wall
            and a cabinet front against it) only to the faces it can be the first hit on, seen
            from where each face puts the vehicle
            (:class:`~baselines.estimation.face_visibility.VisibleSegmentLocator`; robust mode).
            ``False``: every matching face is a candidate and the farthest is tried first.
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
        thrust_tilt: bool = False,
        bias_sigma: float = 0.6,
        max_tilt_correction: float = 0.1,
        gyro_bias_time_constant: float = 2.0,
        vertical_bias_sigma: float = 0.05,
        robust: bool = False,
        segments: SegmentLocatorConfig | None = None,
        gate_probability: float = 0.999,
        initial_sigma: float = 0.5,
        wall_sigma: float = 0.03,
        yaw_gate: float = math.radians(5.0),
        fix_interval: float = 0.0,
        relock_scans: int = 10,
        landmarks: Sequence[KnownWall] | None = None,
        visibility: bool = True,
    ) -> None:
        if not 0.0 < gate_probability < 1.0:
            raise ValueError(f"gate_probability must be in (0, 1), got {gate_probability}")
        if not (initial_sigma > 0.0 and wall_sigma > 0.0 and yaw_gate > 0.0):
            raise ValueError(
                f"initial_sigma, wall_sigma and yaw_gate must be positive, got {initial_sigma}, "
                f"{wall_sigma}, {yaw_gate}"
            )
        self.dt = float(dt)
        self.laser = laser
        self._leveller = ScanLeveller(laser)
        self.locator = CompiledWallLocator(walls, gate=first_gate)
        self.robust = bool(robust)
        lines = list(walls) if landmarks is None or len(landmarks) == 0 else list(landmarks)
        self.landmark_owner = []
        for f in lines:
            owner = [i for i, w in enumerate(walls) if float(f.normal @ w.normal) > 0.999]
            if not owner:
                raise ValueError(f"landmark {f} is parallel to none of the walls")
            self.landmark_owner.append(owner[0])
        self.walls = list(walls)
        self.segment_locator = (
            VisibleSegmentLocator(lines, segments) if visibility else SegmentWallLocator(lines, segments)
        )
        self.gate_threshold = float(chi2.ppf(gate_probability, 1))
        self.initial_sigma = float(initial_sigma)
        self.wall_sigma = float(wall_sigma)
        self.yaw_gate = float(yaw_gate)
        self.fix_interval = float(fix_interval)
        self.relock_scans = int(relock_scans)
        self.status = WallFixStatus()
        self.first_gate = float(first_gate)
        self.gate = float(gate)
        self.p0 = float(p0)
        self.position_guess = np.asarray(position_guess, dtype=np.float64)[:2]
        self.yaw_gain = float(yaw_gain)
        self.imu_acceleration = bool(imu_acceleration)
        self.tilt = TiltFilter(self.dt, bias_time_constant=gyro_bias_time_constant) if tilt_filter else None
        self.thrust_tilt = bool(thrust_tilt)
        self.max_tilt_correction = float(max_tilt_correction)
        self.horizontal = PositionVelocityFilter(
            self.dt,
            n_axes=2,
            accel_sigma=accel_sigma,
            position_sigma=0.03,
            bias_sigma=bias_sigma if self.thrust_tilt else None,
        )
        self.vertical = PositionVelocityFilter(
            self.dt,
            n_axes=1,
            accel_sigma=0.8,
            position_sigma=0.12,
            bias_sigma=vertical_bias_sigma if self.thrust_tilt else None,
        )
        self.reset()

    def reset(self) -> None:
        """Forget everything but the configuration."""
        self.horizontal.reset()
        self.vertical.reset()
        self.yaw_offset = 0.0
        self.laser_time = -math.inf
        self.have_yaw_fix = False
        self.locator.gate = self.first_gate
        self.status = WallFixStatus()
        self.last_fix_time = -math.inf
        self._suspect = [0] * len(self.walls)
        if self.tilt is not None:
            self.tilt.reset()

    def _new_laser(self, info: Mapping[str, Any]) -> bool:
        is_new, self.laser_time = new_sample(info, "laser", self.laser_time)
        return is_new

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
        yaw = wrap_angle(float(att[2]) + self.yaw_offset)
        euler = np.array([float(att[0]), float(att[1]), yaw])
        acc = PositionVelocityFilter.ned_acceleration(f, euler)
        if self.robust and not self.horizontal.initialised:
            self.horizontal.reset(self.position_guess, self.initial_sigma**2)
        if self.horizontal.initialised:
            if self.thrust_tilt:
                # Thrust along body z only: the rest of the horizontal acceleration is the bias.
                acc_h = PositionVelocityFilter.ned_acceleration([0.0, 0.0, f[2]], euler)[:2]
            else:
                acc_h = acc[:2] if self.imu_acceleration else np.zeros(2)
            self.horizontal.predict(acc_h)
        if self.vertical.initialised:
            self.vertical.predict([-acc[2]])
        self.vertical.update([baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), self.p0)])
        fix = False
        n_fixed = n_rejected = 0
        self.status.inertial_time += self.dt
        new_scan = "laser" in obs and self._new_laser(info)
        if new_scan and self.robust and self.laser_time >= self.last_fix_time + self.fix_interval - 1e-9:
            self.last_fix_time = self.laser_time
            pts = self._leveller.level_points(obs["laser"], float(att[0]), float(att[1]))
            n_fixed, n_rejected = self._robust_fix(pts, yaw)
            fix = n_fixed > 0
        elif new_scan and not self.robust:
            pts = self._leveller.level_points(obs["laser"], float(att[0]), float(att[1]))
            guess = self.horizontal.position if self.horizontal.initialised else self.position_guess
            wf = self.locator.locate(pts, guess, yaw)
            if wf.yaw is not None:
                gain = self.yaw_gain if self.have_yaw_fix else 1.0
                self.yaw_offset = wrap_angle(self.yaw_offset + gain * wrap_angle(wf.yaw - yaw))
                self.have_yaw_fix = True
            if wf.position is not None:
                self.horizontal.update(wf.position)
                self.locator.gate = self.gate
                fix = True
                self.status.inertial_time = 0.0
            elif wf.yaw is not None and self.horizontal.initialised:
                self._partial_update(wf)
        self.status.longest_inertial_time = max(self.status.longest_inertial_time, self.status.inertial_time)
        h = float(self.vertical.position[0]) if self.vertical.initialised else 0.0
        vh = float(self.vertical.velocity[0]) if self.vertical.initialised else 0.0
        p = self.horizontal.position if self.horizontal.initialised else self.position_guess.copy()
        v = self.horizontal.velocity if self.horizontal.initialised else np.zeros(2)
        euler[2] = wrap_angle(float(att[2]) + self.yaw_offset)
        corr = self._tilt_correction(float(euler[2]), float(f[2])) if self.thrust_tilt else np.zeros(2)
        euler[:2] += corr
        rates_out = rates.copy()
        if self.tilt is not None:
            # A gyro bias left in the rates makes the observer of the inner loop (section 4.5)
            # hold the angle off its command.
            rates_out[:2] -= self.tilt.bias
        return Estimate(
            np.array([p[0], p[1], -h]),
            np.array([v[0], v[1], -vh]),
            euler,
            rates_out,
            fix,
            corr,
            n_fixed if self.robust else 2 * int(fix),
            n_rejected,
        )

    def _robust_fix(self, points: FloatArray, yaw: float) -> tuple[int, int]:
        """Gate and fuse each wall's distance from the scan's dominant lines (robust mode).

        Args:
            points: Levelled returns in the heading frame, in beam order [m], shape ``(k, 2)``.
            yaw: Predicted heading [rad].

        Returns:
            ``(walls fused, walls rejected by the gate)``.
        """
        st = self.status
        st.scans += 1
        hf = self.horizontal
        # The first scans of an episode must find the start's heading error too.
        cands = self.segment_locator.candidates(points, hf.position, yaw)
        accepted: list[tuple[KnownWall, float, float, float, int]] = []
        rejected = 0
        for i, wall in enumerate(self.walls):
            # This wall's candidates, from every known face along it, farthest first.
            options = sorted(
                (
                    (cd, self.segment_locator.walls[k].offset)
                    for k, cl in enumerate(cands)
                    if self.landmark_owner[k] == i
                    for cd in cl
                ),
                key=lambda o: -o[0].distance,
            )
            best = None
            for j, (cd, offset) in enumerate(options):
                sigma = math.sqrt(cd.variance + self.wall_sigma**2)
                nu, s = hf.projection_innovation(wall.normal, offset + cd.distance, sigma)
                if nu * nu / s <= self.gate_threshold:
                    # The pieces of the same line (a wall the extraction split) are one fix:
                    # their values weighted by their returns, so that no piece is preferred.
                    value = offset + cd.distance
                    same = [(o + c.distance, c) for c, o in options if abs(o + c.distance - value) < 0.1]
                    w_n = np.array([float(c.n_points) for _, c in same])
                    value = float(np.sum(w_n * np.array([v for v, _ in same])) / np.sum(w_n))
                    angle = float(np.sum(w_n * np.array([c.angle_error for _, c in same])) / np.sum(w_n))
                    best = (wall, value, sigma, angle, int(np.sum(w_n)))
                    # A nearer line taken while a farther one, parallel and long, is refused:
                    # the fix may be a furniture front. Held for `relock_scans`, the filter
                    # doubts its position along the wall's normal (the gate opens again).
                    self._suspect[i] = self._suspect[i] + 1 if j > 0 else 0
                    break
            if best is not None:
                accepted.append(best)
            elif options:
                rejected += 1
            if self._suspect[i] >= self.relock_scans:
                hf.inflate(wall.normal, self.initial_sigma**2)
                self._suspect[i] = 0
        st.rejected += rejected
        if not accepted:
            return 0, rejected
        w = np.array([a[4] for a in accepted], dtype=np.float64)
        dalpha = float(np.sum(w * np.array([a[3] for a in accepted])) / np.sum(w))
        # The heading from the walls, unless it jumps (a scan taken in a fast turn is skewed).
        if not self.have_yaw_fix or abs(dalpha) <= self.yaw_gate:
            gain = self.yaw_gain if self.have_yaw_fix else 1.0
            self.yaw_offset = wrap_angle(self.yaw_offset - gain * dalpha)
            self.have_yaw_fix = True
        for wall, value, sigma, _, _ in accepted:
            hf.update_projection(wall.normal, value, sigma)
        st.fix_scans += 1
        st.full_fix_scans += int(len(accepted) == len(self.walls))
        st.inertial_time = 0.0
        return len(accepted), rejected

    def _tilt_correction(self, yaw: float, specific_force_z: float) -> FloatArray:
        """``(d phi, d theta)`` [rad] from the acceleration bias, see the module docstring."""
        if not self.horizontal.initialised:
            return np.zeros(2)
        b = self.horizontal.bias
        c, s = math.cos(yaw), math.sin(yaw)
        b_x, b_y = c * b[0] + s * b[1], -s * b[0] + c * b[1]  # NED -> heading frame
        thrust = max(-specific_force_z, 0.5 * GRAVITY)  # specific force of the thrust [m/s^2]
        corr = np.array([b_y / thrust, -b_x / thrust])
        return np.asarray(np.clip(corr, -self.max_tilt_correction, self.max_tilt_correction))

    def _partial_update(self, wf: Any) -> None:
        """Fuse the distance to a single seen wall (only the position along its normal)."""
        for wall, d in zip(self.locator.walls, wf.distances, strict=True):
            if np.isfinite(d):
                self.horizontal.update_projection(wall.normal, wall.offset + float(d))
