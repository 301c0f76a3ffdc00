"""Point-to-point flight through a known floor plan on the sensors only: known-map localization + IMU.

The sensor-only twin of :class:`~baselines.agents.navigate.NavigateAgent` for the Navigate tasks
(``QuadNavigate-v0``, ``CoaxialNavigate-v0``). The route is the same (grid A* on the episode's
plan, pruned by line of sight, flown with the waypoint reference and the RPT outer loops); the
state the loops fly on comes from :class:`MapStateEstimator`, which reads only the laser, the IMU
and the barometer:

- **Planar pose** from the known-map localization of section 9.2.1
  (:class:`~baselines.localization.planar.PlanarLocalizer` on
  :func:`~baselines.localization.planar.known_map_from_plan` of the episode's plan, at the scan
  height): the heading against the wall grid (9.1)-(9.3), the position from the paired corners
  (9.4)-(9.7), or from the paired walls where corners are few. Each scan the localizer starts
  from the filter's prediction, so that it associates around where the IMU says the vehicle is.
- **Position and velocity** from :class:`~baselines.estimation.kalman.NedKalmanFilter`
  (section 6.1.4, (6.23)-(6.31)), driven by the IMU's specific force turned into NED and updated
  by the localizer's position (with its covariance, gated by the normalised innovation) and by the
  barometer's height (6.22). An acceleration-bias state takes up a tilt error of the IMU.
- **Heading**: the IMU's yaw plus an offset that each valid, unambiguous localizer heading pulls
  towards itself (a low-pass, as :class:`~baselines.estimation.wall_state.WallStateEstimator`
  does with its wall directions).
- **Roll and pitch** as the IMU reports them; for a complementary-filter unit (the coaxial's
  ArduIMU) re-filtered by :class:`~baselines.estimation.tilt.TiltFilter` and corrected through the
  thrust direction (:data:`AHRS_CONFIG`: the horizontal filter takes the thrust-only acceleration,
  and its acceleration bias over the thrust is the unit's tilt error, as in
  :class:`~baselines.estimation.wall_state.WallStateEstimator`). The coaxial Navigate agent uses
  :data:`NAVIGATE_RATE_STATE_CONFIG`: :data:`NAVIGATE_AHRS_CONFIG` (the tilt filter trusts the
  gyros over 8 s, the ArduIMU's own tilt leaning to the level by about 0.7 of the true tilt in
  flight; each localizer position taken at the middle of its scan and moved to the step's time
  with the estimated velocity) with the gyro bias learnt from the fixes (below).

**Where it fails.** The coaxial's URG-04LX sees 4 m: in the larger rooms and along corridors of
the generated plans whole seconds pass without a corner or two crossing walls in range, the
estimate runs on the IMU, and once it is off by more than the localizer's gates (0.3 m for a wall,
0.5 m for a corner) the scans no longer pair. After ``recover_after`` without a fused position each
scan is also localized from a window of starts about the prediction and the pose whose points fit
the known walls best, if unambiguous, is fused as a new start (:meth:`MapStateEstimator.recover`).
Not handled either: a corner paired with its neighbour on a feature as wide as the error is a
self-consistent wrong fix the ordinary scans keep taking, so no search starts.

**One wall in view.** With 240 degrees of a 4 m laser, a start near a room's corner often has one
of its two walls in the blind sector behind the vehicle and the far walls out of range: the
localizer pairs one wall, whose distance fixes the position across it but not along it
(``position_valid`` false). Such a scan's position is fused along the wall's normal alone
(``one_direction_fixes``, the rank-one information of
:attr:`~baselines.localization.planar.LocalizationResult.information`). Along the wall the estimate
still runs on the IMU, and for the ArduIMU that is the weak axis: its tilt at rest is the
accelerometer's turn-on bias over g (0.01-0.03 rad on ``CoaxialWaypoints-v0`` seeds 0-24), which
only a fix along that axis reveals (the thrust-tilt bias), and in accelerating flight it leans
further to the level, so the outer loop, closing on the estimated velocity, tilts the vehicle more:
on ``CoaxialWaypoints-v0`` seed 23 (random command) the position along the wall fell 2 m behind
in 3.5 s at a pitch error of 0.022-0.045 rad while the vehicle sped up to 0.9 m/s. Such a
one-direction fix does not count as a fused position for ``recover_after``, and the search window
is stretched along the position covariance (``recover_sigmas``), so that once a second wall or
corner comes within range the search can reach an estimate that drifted further than
``recover_radius`` along the wall.

**Between fixes** the thrust-tilt bias (the AHRS's tilt error times the thrust) is carried on at
the rate learnt while fixes held (``bias_rate_time_constant``): a gyro bias the tilt filter has
not learnt yet (the ArduIMU's is 0.5 deg/s per axis at turn-on) makes that error a ramp, which a
held bias lets run through every stretch without fixes. On the plans of
``bench/navigate_variety.py`` (docs/evaluation.md, Navigate) the coaxial's lost flights all follow
such stretches in large rooms and halls; the carried bias gained 3 of the 12 lost (one by luck),
and handing the tilt filter the true roll and pitch saved 4 of the 8 tried.

**The gyro bias, learnt from the fixes** (:data:`NAVIGATE_RATE_STATE_CONFIG`, registered).
That ramp is the ArduIMU's turn-on gyro bias, which the tilt filter's own integral, pulled to a
unit that leans to the level in accelerating flight (section 3.6), learns over tens of seconds
if at all; meanwhile the thrust-tilt bias follows the ramp with a lag (16-19 mrad on a 1.0 m door
of ``bench/navigate_variety.py``) and, once the tilt filter's error passes ``max_tilt_correction``,
not at all. With ``tilt_rate_sigma`` the filter carries a rate state for the bias; the tilt
filter's pull to the unit and the changes of its own bias estimate, known each step, enter as
inputs, so that the rate state is the gyro bias still unlearnt (times the thrust) and not the
lean, and each step it is moved into the tilt filter's gyro bias (an error-state reset). Over the
bench's development cases (seeds 500-503) the gyro bias is known within 1.0 mrad/s after 10 s
(median; 4.9 without the rate state) and the roll and pitch the loops fly on err by 6.9 mrad RMS
(mean over the flights; 9.7). The registered agent's losses without it followed the turn-on
bias: at 15 mrad/s or more it reached the goal in 12 of 26 of the bench's cases, with it in 24 of
26; on 80 of the task's own episodes on seeds it was never flown on (``uav-evaluate --env
uav_envs/CoaxialNavigate-v0 --episodes 20 --seed S``, S = 200, 300, 400, 600) 76 against 64
(docs/evaluation.md, Navigate).

**The held heading.** The agent holds one heading along the route, and the URG-04LX's blind
sector is the 120 degrees behind it. The coaxial's registered agent (:data:`COAXIAL_NAVIGATE_CONFIG`)
does not keep the random start heading: it scores the headings by the squared lengths of the
route's stretches from which the field of view sees no two crossing walls
(:meth:`SensorNavigateAgent.choose_heading`), turns to the best before the route starts, and plans
the route again with the blind cost (``blind_weight``) where a stretch longer than
``blind_budget`` stays blind at that heading. On ``bench/navigate_variety.py`` this took the
coaxial from 21 to 25 of 30 plans, seeds 0-9 and 100-109 as before (docs/evaluation.md, Navigate).

Two further options are built and measured but not registered: one heading per leg
(``leg_headings``: :meth:`SensorNavigateAgent.choose_leg_headings`, the turns at the corners
:class:`~baselines.agents.navigate.CornerTurns`) and a hold before a long blind stretch until the
filter's acceleration bias is known (``blind_hold``, :class:`~baselines.agents.navigate.ReadyHold`).
On every lost plan of the bench the longest stretch at the held heading already is the one blind
at every heading, or within 0.1 m of it (the 4 m range, not the blind sector, is what is left),
and the filter's bias covariance reaches its floor within seconds of fixes, so neither gained a
flight that worked (docs/evaluation.md, Navigate).

With :data:`AHRS_CONFIG` (2 s tilt pull) the coaxial reached the goal on 3 of seeds 0-9 and 2 of
seeds 100-109, most collisions with the position estimate within 0.1 m of the truth and the
vehicle 0.4-0.9 m off the route: a tilt error of 0.03 rad is 0.29 m/s^2 through the outer loop.
With :data:`NAVIGATE_AHRS_CONFIG`: 8 of 10 and 10 of 10 (seeds 0-9: 10 of 10 once one-wall scans
were fused, ``one_direction_fixes``); on 20 m x 14 m plans (seeds 200-205) 3 of
6 against 2 of 6, where the range limit above remains (see docs/evaluation.md, Navigate).

The start is the mission's start point (the plan's first start, where the Navigate tasks put the
vehicle at rest, 1 m up); the heading the IMU's, since the tasks draw it at random. Nothing reads
``info["state"]``: the agent measures ``"sensors"`` and is handed a
:class:`~baselines.agents.base.SensorInfoView`.

Pure numpy and filterpy; no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from baselines.agents.base import AgentError, AirframeName, Measures
from baselines.agents.navigate import (
    CornerTurns,
    NavigateAgent,
    NavigateConfig,
    ReadyHold,
    RouteReference,
    SettleHold,
    plan_route_legs,
    route_trajectory,
    tight_legs,
)
from baselines.control.stick import StickController
from baselines.estimation.kalman import KalmanConfig, NedKalmanFilter, ned_acceleration
from baselines.estimation.position_velocity import baro_height
from baselines.estimation.samples import new_sample
from baselines.estimation.tilt import TiltFilter
from baselines.geometry import LaserGeometry, wrap_angle
from baselines.localization.planar import (
    KnownMap,
    LocalizationResult,
    PlanarLocalizer,
    PlanarLocalizerConfig,
    known_map_from_plan,
    mounted_config,
)
from baselines.planning.coverage import blind_cost, points_coverage
from baselines.planning.grid import ClearanceGrid
from uav_envs.frames import GRAVITY, FloatArray

#: The mission of a sensor-only episode: the floor plan, the goal point and the start point, NED [m].
SensorMission = Callable[[], tuple[Any, FloatArray, FloatArray]]


#: Largest rate at which :class:`MapStateEstimator` carries the acceleration bias on between fixes
#: [m/s^3]: 0.02 rad/s of tilt error at g, 2.3 times the ArduIMU's 0.5 deg/s turn-on gyro bias.
MAX_BIAS_RATE = 0.2

#: Bound on the tilt filter's gyro-bias estimate where :class:`MapStateEstimator`'s rate state moves
#: the bias into it [rad/s]: four times the ArduIMU's 0.5 deg/s turn-on bias.
MAX_GYRO_BIAS = 0.035


@dataclass(frozen=True)
class MapEstimatorConfig:
    """Settings of :class:`MapStateEstimator`.

    Attributes:
        accel_sigma: Acceleration input noise of the filter per NED axis [m/s^2] ((6.31)).
        bias_sigma: Random-walk density of the filter's acceleration bias [m/s^2/sqrt(s)];
            ``None`` for the six-state filter of the thesis.
        start_sigma: Standard deviation of the start point per axis [m].
        fix_sigma: Model error added to each localizer position, per axis [m] (the localizer's
            own covariance counts only the range noise of the features).
        max_fix_sigma: A localizer position is fused only along the directions in which its
            standard deviation is at most this [m] (a corridor's side walls fix only the
            position across it).
        baro_sigma: Standard deviation of a barometer height [m].
        gate: Probability of the chi-square gate on a localizer position's innovation.
        relock_after: Valid localizer fixes refused by the gate in a row after which the
            position covariance is widened by ``start_sigma^2`` (so that a filter that drifted
            away can take the fixes again).
        heading_gain: Fraction of a localizer heading correction applied per scan [1].
        heading_gate: Largest heading correction taken from one scan [rad].
        scan_interval: Shortest time between two scans localized [s]; ``0`` localizes every scan.
        imu_acceleration: Drive the horizontal filter with the IMU's acceleration; ``False`` makes
            it a constant-velocity filter horizontally (for a hobby AHRS whose tilt leans towards
            the level in accelerating flight, section 3.6; the vertical axis keeps the IMU).
        tilt_time_constant: Time constant of the tilt filter's pull to the IMU's attitude once
            warmed up [s] (where the tilt filter runs).
        tilt_warmup: Its warm-up at the start, during which it follows the IMU closely [s].
        thrust_tilt: Drive the horizontal filter with the thrust-only acceleration
            ``R (0, 0, f_z) + g e_3`` and correct the roll and pitch by the acceleration bias over
            the thrust (as :class:`~baselines.estimation.wall_state.WallStateEstimator` does for
            the coaxial helicopter: near hover its horizontal acceleration is its tilt times its
            thrust, so a bias the fixes reveal is a tilt error of the AHRS). Needs ``bias_sigma``.
        max_tilt_correction: Bound on each tilt correction [rad].
        tilt_bias_time_constant: ``bias_time_constant`` of the tilt filter [s].
        fix_time_offset: ``None`` fuses each localizer position as the position at the step it
            arrives. A number [s] takes it as the position at the scan's sample time (its first
            beam, ``info["sample_time"]["laser"]``) plus this offset (half the sweep, where the
            scan's middle beams leave: 0.033 s for the URG-04LX's 66.6 ms) and moves it to the
            step's time ``info["t"]`` with the estimated velocity before it is fused.
        one_direction_fixes: Where the paired features fix one direction only (one wall, or
            parallel walls, without two corners: the localizer's ``position_valid`` is false),
            fuse the position along it (variance the inverse of the information's eigenvalue,
            the same ``max_fix_sigma`` bound and innovation gate); ``False`` fuses nothing from
            such a scan (the estimator before this setting).
        recover_after: Time without a fused position after which each scan that gives none is
            also searched for over a window of start positions about the prediction [s]
            (:meth:`MapStateEstimator.recover`); ``math.inf`` never searches.
        recover_radius: Half-width of the square window of start positions [m].
        recover_step: Spacing of the start positions in the window [m] (below the localizer's
            corner gate, so that one start lies within it of the true position).
        recover_sigmas: The window is stretched along each eigen-direction of the position
            covariance to this many standard deviations where that is wider than
            ``recover_radius`` (``math.inf``: the fixed square window only).
        recover_max_radius: Largest half-width of the stretched window [m].
        recover_tolerance: A scan point within this of a known wall fits the pose [m].
        recover_min_fit: Least fraction of the scan's points a recovered pose must fit [1].
        recover_margin: The best pose must fit more points than any other pose found by at
            least this fraction of the scan's points [1] (else the search is ambiguous).
        recover_separation: Poses found from different starts closer than this are the same
            pose [m].
        recover_sigma: Standard deviation the position is given before a recovered pose is
            fused (its correlations with the rest of the state dropped) [m].
        recover_velocity_sigma: Added to the velocity's standard deviation on recovery [m/s]
            (the drift that lost the fixes was a velocity error too).
        bias_rate_time_constant: With ``thrust_tilt``: time constant [s] of the estimate of the
            acceleration bias's rate of change, learnt while fixes of both directions hold (within
            ``recover_after`` of the last; not across a recovery), by which the bias is carried on
            between them (at most :data:`MAX_BIAS_RATE`). The bias is the AHRS's tilt error times
            the thrust, and a gyro bias the tilt filter has not learnt makes it a ramp: held
            constant, the error grows through every stretch without fixes. ``0`` holds it.
            Not used with ``tilt_rate_sigma`` (the filter's rate state carries the bias instead).
        tilt_rate_sigma: With ``thrust_tilt`` and the tilt filter: random-walk density [m/s^3/sqrt(s)]
            of a bias-rate state in the filter (:class:`~baselines.estimation.kalman.KalmanConfig`'s
            ``bias_rate_sigma`` on the two horizontal axes; ``None``: no such state). The tilt
            filter's error then follows ``e' = b_g - b_hat + k_p (u - f)`` per axis: the unlearnt
            gyro bias, and the pull ``k_p (u - f)`` to the unit (which leans to the level in
            accelerating flight, section 3.6). The pull and the changes of ``b_hat`` are known each
            step and enter the bias and its rate as inputs, so that the rate state is the gyro bias
            the tilt filter has not learnt, times the thrust, and the lean is not taken for a bias.
            The rate turns with the estimated heading (a body-frame gyro bias); the bias does not.
        tilt_rate_initial_sigma: Initial standard deviation of that rate [m/s^3] (0.086: the
            ArduIMU's 0.5 deg/s turn-on gyro bias times g).
        localizer: Settings of the localizer; its mount and range are replaced by the laser's.
    """

    accel_sigma: float = 0.5
    bias_sigma: float | None = 0.05
    start_sigma: float = 0.2
    fix_sigma: float = 0.03
    max_fix_sigma: float = 0.1
    baro_sigma: float = 0.12
    gate: float = 0.9999
    relock_after: int = 10
    heading_gain: float = 0.3
    heading_gate: float = math.radians(10.0)
    scan_interval: float = 0.0
    imu_acceleration: bool = True
    tilt_time_constant: float = 2.0
    tilt_warmup: float = 0.0
    thrust_tilt: bool = False
    max_tilt_correction: float = 0.1
    tilt_bias_time_constant: float = 2.0
    fix_time_offset: float | None = None
    one_direction_fixes: bool = True
    recover_after: float = 0.5
    recover_radius: float = 0.8
    recover_step: float = 0.4
    recover_sigmas: float = 3.0
    recover_max_radius: float = 3.0
    recover_tolerance: float = 0.05
    recover_min_fit: float = 0.5
    recover_margin: float = 0.05
    recover_separation: float = 0.1
    recover_sigma: float = 1.0
    recover_velocity_sigma: float = 0.3
    bias_rate_time_constant: float = 3.0
    tilt_rate_sigma: float | None = None
    tilt_rate_initial_sigma: float = 0.086
    localizer: PlanarLocalizerConfig = field(default_factory=PlanarLocalizerConfig)

    def __post_init__(self) -> None:
        positive = (
            "accel_sigma",
            "start_sigma",
            "fix_sigma",
            "max_fix_sigma",
            "baro_sigma",
            "heading_gate",
            "recover_step",
            "recover_separation",
            "recover_tolerance",
            "recover_sigma",
        )
        for name in positive:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise AgentError(f"MapEstimatorConfig.{name} must be positive, got {v!r}")
        if self.bias_sigma is not None and not (math.isfinite(self.bias_sigma) and self.bias_sigma > 0.0):
            raise AgentError(
                f"MapEstimatorConfig.bias_sigma must be positive or None, got {self.bias_sigma!r}"
            )
        if not 0.0 < self.gate < 1.0:
            raise AgentError(f"MapEstimatorConfig.gate must be a probability in (0, 1), got {self.gate!r}")
        if not 0.0 < self.heading_gain <= 1.0:
            raise AgentError(f"MapEstimatorConfig.heading_gain must be in (0, 1], got {self.heading_gain!r}")
        if self.relock_after < 1:
            raise AgentError(f"MapEstimatorConfig.relock_after must be >= 1, got {self.relock_after!r}")
        if not self.recover_after > 0.0:  # math.inf allowed (no search), NaN refused
            raise AgentError(f"MapEstimatorConfig.recover_after must be positive, got {self.recover_after!r}")
        if not (math.isfinite(self.recover_radius) and self.recover_radius >= 0.0):
            raise AgentError(f"MapEstimatorConfig.recover_radius must be >= 0, got {self.recover_radius!r}")
        if not (math.isfinite(self.recover_velocity_sigma) and self.recover_velocity_sigma >= 0.0):
            raise AgentError(
                f"MapEstimatorConfig.recover_velocity_sigma must be >= 0, got {self.recover_velocity_sigma!r}"
            )
        if not self.recover_sigmas > 0.0:  # math.inf allowed (the fixed window), NaN refused
            raise AgentError(
                f"MapEstimatorConfig.recover_sigmas must be positive, got {self.recover_sigmas!r}"
            )
        if not (math.isfinite(self.recover_max_radius) and self.recover_max_radius >= self.recover_radius):
            raise AgentError(
                f"MapEstimatorConfig.recover_max_radius must be finite and >= recover_radius "
                f"({self.recover_radius!r}), got {self.recover_max_radius!r}"
            )
        for name in ("recover_min_fit", "recover_margin"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise AgentError(f"MapEstimatorConfig.{name} must be a fraction in [0, 1], got {v!r}")
        if self.fix_time_offset is not None and not (
            math.isfinite(self.fix_time_offset) and self.fix_time_offset >= 0.0
        ):
            raise AgentError(
                f"MapEstimatorConfig.fix_time_offset must be None or >= 0, got {self.fix_time_offset!r}"
            )
        rate_tc = self.bias_rate_time_constant
        if not (math.isfinite(rate_tc) and rate_tc >= 0.0):
            raise AgentError(f"MapEstimatorConfig.bias_rate_time_constant must be >= 0, got {rate_tc!r}")
        if not (math.isfinite(self.scan_interval) and self.scan_interval >= 0.0):
            raise AgentError(f"MapEstimatorConfig.scan_interval must be >= 0, got {self.scan_interval!r}")
        rs = self.tilt_rate_sigma
        if rs is not None:
            if not (math.isfinite(rs) and rs > 0.0):
                raise AgentError(f"MapEstimatorConfig.tilt_rate_sigma must be positive or None, got {rs!r}")
            if not self.thrust_tilt or self.bias_sigma is None:
                raise AgentError("MapEstimatorConfig.tilt_rate_sigma needs thrust_tilt and bias_sigma")
            r0 = self.tilt_rate_initial_sigma
            if not (math.isfinite(r0) and r0 > 0.0):
                raise AgentError(f"MapEstimatorConfig.tilt_rate_initial_sigma must be positive, got {r0!r}")


#: The settings for a hobby AHRS (the coaxial's ArduIMU, a complementary filter that leans its tilt
#: towards the level in accelerating flight, section 3.6): the thrust-tilt correction with a slow
#: bias, as the coaxial's wall follower (``bias_sigma`` 0.1, 0.06 rad bound). Measured on
#: ``CoaxialNavigate-v0`` seeds 9, 5, 0 with the UTM-30LX: the unit's own tilt (8 s pull, no
#: correction) kept the estimate within 0.10 m but all three flights hit a wall (the inner loop holds
#: the leaning angle); with these settings two of three reached the goal.
AHRS_CONFIG = MapEstimatorConfig(
    accel_sigma=1.0,
    bias_sigma=0.1,
    thrust_tilt=True,
    max_tilt_correction=0.06,
)

#: The coaxial Navigate agent's settings (:class:`SensorNavigateAgent` with the tilt filter):
#: :data:`AHRS_CONFIG` with the tilt filter trusting the gyros over 8 s instead of 2 s, its bias
#: integral at the damping ratio 0.707 of that pull (``ki = kp^2 / 2``, i.e. a 16 s bias time
#: constant, the rule :class:`~baselines.estimation.tilt.TiltFilter` uses after a warm-up) and the
#: filter's acceleration noise halved (0.5 m/s^2) now that its input tilt is better.
#:
#: Why (measured with the truth on ``CoaxialNavigate-v0`` seeds 3, 4 and 103): in flight the
#: ArduIMU's own roll and pitch err by -0.63 to -0.76 times the true tilt (correlation -0.81 to
#: -0.89): a helicopter's accelerometer sees its thrust, not gravity, so the unit's 0.5 s pull
#: towards the specific force leans it to the level (section 3.6). Re-filtered with a 2 s pull the
#: tilt still erred by 0.025-0.03 rad RMS (0.07 rad at worst), and through the coaxial's outer loop
#: (:data:`~baselines.control.rpt.COAXIAL_DESIGN`, ``omega_n`` 0.76 rad/s: 0.58 (m/s^2)/m, no
#: integral (4.63)) 0.03 rad is 0.29 m/s^2, a 0.5 m offset from the route. With the 8 s pull the
#: error is 0.006-0.008 rad RMS over seeds 0-9 and 100-109. The tilt filter's warm-up (the mean
#: gyro rate of the first 0.5 s as the bias) is not used: the vehicle tilts already while it holds
#: the start, and on seed 103 the bias it took drifted the tilt by 0.19 rad. A gentler route does
#: not help: with the 2 s pull, acceleration 0.2 instead of 0.4 m/s^2 reached the goal in 4 of seeds
#: 0-9 (3 of 10 as registered); with the 8 s pull and its 0.5 s warm-up, 5 of 10 at 0.2 m/s^2 and 4
#: of 10 at 0.5 m/s and 0.25 m/s^2, against 7 of 10 on the registered route.
#:
#: Each localizer position is also taken at the middle of its scan (``fix_time_offset``: the
#: URG-04LX's 66.6 ms sweep from the first beam's sample time halved) and moved to the step it is
#: fused at with the estimated velocity. Fused as the position of that step it lagged: over seeds
#: 0-9 the estimate trailed the truth along the track by 0.034 m (median, at 0.7 m/s, i.e. 0.05 s)
#: and with the shift by 0.0004 m, the velocity error 0.21 against 0.07 m/s RMS (pooled, the
#: failed flights included). With the UTM-30LX (18.75 ms sweep) the offset is 24 ms too late.
NAVIGATE_AHRS_CONFIG = replace(
    AHRS_CONFIG,
    accel_sigma=0.5,
    tilt_time_constant=8.0,
    tilt_bias_time_constant=16.0,
    fix_time_offset=0.033,
)

#: :data:`NAVIGATE_AHRS_CONFIG` with the gyro bias learnt in the filter (``tilt_rate_sigma``
#: 0.0034 m/s^3/sqrt(s): the ArduIMU's 0.02 deg/s/sqrt(s) bias walk times g), the pull to the unit
#: an input, and the filter's noise figures lowered with that model: the thrust-only acceleration
#: (6.22) at the true attitude explains the coaxial's horizontal acceleration within
#: 0.008-0.013 m/s^2 RMS on ``bench/navigate_variety.py`` 16x12/500 and 12x10/502 (measured with
#: the truth), so the input noise is 0.2 m/s^2 (0.5) and the bias walk 0.03 m/s^2/sqrt(s) (0.1; the
#: gyros' 0.1 deg/s/sqrt(Hz) noise integrated is 0.017 m/s^2/sqrt(s) at g). The coaxial's registered
#: settings. Against :data:`NAVIGATE_AHRS_CONFIG` on the bench: 40 of 46 development cases against
#: 39, 72 of 80 held-out cases against 63, and 35 of 40 on seeds 700-703 against 29; on the task's
#: own plans, ``uav-evaluate --env uav_envs/CoaxialNavigate-v0 --agent coaxial-navigate-sensors
#: --episodes 20 --seed S`` for S = 200, 300, 400, 600 (seeds neither was developed on): 76 of 80
#: against 64. On the seeds the agent was developed on it loses some: ``--seed 0`` and ``--seed
#: 100`` 9 of 10 each (seeds 6 and 108: along a corridor with one-direction fixes, its estimate
#: drifts ahead of the vehicle, which turns short of the corner; the other settings' drift the
#: other way and are recovered) and the README's row with gusts 8 of 10 (10); docs/evaluation.md,
#: Navigate.
NAVIGATE_RATE_STATE_CONFIG = replace(
    NAVIGATE_AHRS_CONFIG,
    accel_sigma=0.2,
    bias_sigma=0.03,
    tilt_rate_sigma=0.0034,
)


@dataclass
class MapEstimate:
    """One step's estimate, NED and SI.

    Attributes:
        position: ``(x, y, z)`` [m], shape ``(3,)``.
        velocity: ``(v_n, v_e, v_d)`` [m/s], shape ``(3,)``.
        euler: Roll, pitch and the corrected yaw [rad], shape ``(3,)``.
        body_rates: ``(p, q, r)`` from the gyros [rad/s], shape ``(3,)`` (less the tilt filter's
            gyro-bias estimate where it runs).
        covariance: Covariance of ``(position, velocity)``, shape ``(6, 6)``.
        fix: Whether a localizer position was fused this step.
    """

    position: FloatArray
    velocity: FloatArray
    euler: FloatArray
    body_rates: FloatArray
    covariance: FloatArray
    fix: bool


@dataclass
class MapFixStatus:
    """Counters of :class:`MapStateEstimator` since its last reset.

    Attributes:
        scans: Scans localized.
        fixes: Localizer positions fused.
        rejected: Valid localizer positions refused by the innovation gate.
        no_fix: Scans whose features fixed no position direction well.
        partial: Fused positions that fixed one direction only.
        heading_fixes: Localizer headings taken.
        relocks: Times the position covariance was widened after refused fixes.
        searches: Scans searched over the window of start positions (:meth:`MapStateEstimator.recover`).
        recoveries: Searches whose pose was fused.
        ambiguous: Searches refused because two distinct poses paired as many features.
        one_direction: Fused positions from scans whose features fixed one direction only
            (``one_direction_fixes``; also counted in ``fixes`` and ``partial``).
        inertial_s: Time since the last fused position [s].
        longest_inertial_s: Longest such time [s].
    """

    scans: int = 0
    fixes: int = 0
    rejected: int = 0
    no_fix: int = 0
    partial: int = 0
    heading_fixes: int = 0
    relocks: int = 0
    searches: int = 0
    recoveries: int = 0
    ambiguous: int = 0
    one_direction: int = 0
    inertial_s: float = 0.0
    longest_inertial_s: float = 0.0

    def as_dict(self) -> dict[str, float]:
        """The counters as a flat dictionary (``map_`` prefix), for the evaluation tool's metrics."""
        return {f"map_{k}": float(v) for k, v in self.__dict__.items()}


class MapStateEstimator:
    """Position, velocity and heading from known-map localization, the IMU and the barometer.

    See the module docstring. Call :meth:`reset` with the start point, then :meth:`update` once
    per control step with the step's observation (``imu`` (9,), ``baro`` (1,), ``laser`` (n,)) and
    ``info`` (only ``info["sample_time"]["laser"]`` is read, to localize each scan once, and with
    ``fix_time_offset`` ``info["t"]``).

    Args:
        dt: Control period [s].
        laser: The laser's beam angles, mount and range.
        known: The known corners and walls (:func:`known_map_from_plan`).
        p0: Barometer floor pressure [Pa] ((6.22)).
        tilt_filter: Re-filter the IMU's roll and pitch (for a complementary-filter IMU).
        config: Settings.

    Raises:
        AgentError: For a non-positive ``dt`` or ``p0``.
    """

    def __init__(
        self,
        dt: float,
        laser: LaserGeometry,
        known: KnownMap,
        p0: float,
        tilt_filter: bool = False,
        config: MapEstimatorConfig | None = None,
    ) -> None:
        if not (math.isfinite(dt) and dt > 0.0):
            raise AgentError(f"MapStateEstimator: dt must be positive, got {dt!r}")
        if not (math.isfinite(p0) and p0 > 0.0):
            raise AgentError(f"MapStateEstimator: p0 must be a positive pressure [Pa], got {p0!r}")
        self.dt = float(dt)
        self.laser = laser
        self.p0 = float(p0)
        self.config = config if config is not None else MapEstimatorConfig()
        c = self.config
        loc_cfg = mounted_config(c.localizer, laser)
        self.localizer = PlanarLocalizer(known, loc_cfg)
        # The recovery's start offsets, nearest first (a tie between equal fits keeps the nearest).
        k = math.floor(c.recover_radius / c.recover_step + 1e-9)
        grid = [(i * c.recover_step, j * c.recover_step) for i in range(-k, k + 1) for j in range(-k, k + 1)]
        self._offsets = sorted(grid, key=lambda o: (math.hypot(*o), o))
        self._walls = None if known.walls is None or not len(known.walls) else np.asarray(known.walls, float)
        # A recovered pose outside the walls' bounding box is a wrong pairing (the vehicle is inside).
        ends = np.zeros((1, 2)) if self._walls is None else self._walls.reshape(-1, 2)
        self._wall_box = (ends.min(axis=0), ends.max(axis=0))
        self.tilt = (
            TiltFilter(
                self.dt,
                time_constant=2.0 if c.tilt_warmup > 0.0 else c.tilt_time_constant,
                warmup=c.tilt_warmup,
                bias_time_constant=c.tilt_bias_time_constant,
                slow_time_constant=c.tilt_time_constant if c.tilt_warmup > 0.0 else None,
            )
            if tilt_filter
            else None
        )
        rs = c.tilt_rate_sigma if tilt_filter else None
        self.filter = NedKalmanFilter(
            KalmanConfig(
                accel_sigma=c.accel_sigma,
                bias_sigma=c.bias_sigma,
                bias_rate_sigma=None if rs is None else (rs, rs, 0.0),
                bias_rate_initial_sigma=(c.tilt_rate_initial_sigma, c.tilt_rate_initial_sigma, 0.0),
            )
        )
        # The gate's chi-square quantile for a fix of one and of two directions (scipy's ppf
        # costs ~0.1 ms a call).
        self._gate = {m: float(chi2.ppf(c.gate, m)) for m in (1, 2)}
        self.status = MapFixStatus()
        #: The localizer's result of the last scan localized (``None`` before the first).
        self.last_result: LocalizationResult | None = None
        #: The velocity times the age of the scan being fused [m], shape ``(2,)``, or ``None``.
        self._fix_shift: FloatArray | None = None
        self.reset(np.zeros(3))

    def reset(self, start: ArrayLike) -> None:
        """Start at rest at ``start``, NED ``(x, y, z)`` [m] (its ``z`` is replaced by the barometer's).

        Raises:
            AgentError: If ``start`` is not 3 finite numbers.
        """
        s = np.asarray(start, dtype=np.float64).reshape(-1)
        if s.shape != (3,) or not np.all(np.isfinite(s)):
            raise AgentError(f"MapStateEstimator.reset: start must be NED (x, y, z), got {start!r}")
        c = self.config
        x0 = np.zeros(self.filter.dim)
        x0[:3] = s
        self.filter.x = x0
        p = [c.start_sigma**2] * 2 + [1.0] + [0.05**2] * 3
        if self.filter.dim >= 9:
            p += [0.2**2] * 3
        if self.filter.dim == 12:
            p += [c.tilt_rate_initial_sigma**2] * 2 + [0.0]
        self.filter.P = np.diag(p)
        self.yaw_offset = 0.0
        self.laser_time = -math.inf
        self.last_scan_time = -math.inf
        self.started = False
        self.refused = 0
        self.status = MapFixStatus()
        self.last_result = None
        #: The learnt rate of the horizontal acceleration bias, NED [m/s^3] (``bias_rate_time_constant``).
        self._bias_rate = np.zeros(2)
        self._prev_bias: FloatArray | None = None
        self._prev_recoveries = 0
        #: The heading the bias and its rate were last expressed at [rad] (the rate state).
        self._bias_yaw: float | None = None
        self._bias_thrust = GRAVITY
        if self.tilt is not None:
            self.tilt.reset()

    def update(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> MapEstimate:
        """Fuse one step's observation (never reads ``info["state"]``).

        Args:
            obs: With ``imu`` (9,) and ``baro`` (1,); ``laser`` (n,) when the laser samples.
            info: The step's info (only ``sample_time`` is read).

        Raises:
            AgentError: Without ``imu`` or ``baro`` in ``obs``.
        """
        if "imu" not in obs or "baro" not in obs:
            raise AgentError(f"MapStateEstimator needs 'imu' and 'baro' observations, got {sorted(obs)}")
        c = self.config
        imu = np.asarray(obs["imu"], dtype=np.float64).reshape(-1)
        f, rates, att = imu[0:3], imu[3:6].copy(), imu[6:9].copy()
        if self.tilt is not None:
            att[0], att[1] = self.tilt.update(rates, float(att[0]), float(att[1]))
            rates[:2] -= self.tilt.bias
        roll, pitch = float(att[0]), float(att[1])
        yaw = wrap_angle(float(att[2]) + self.yaw_offset)
        kf = self.filter
        if self.started:
            acc = ned_acceleration(f, [roll, pitch, yaw])
            if c.thrust_tilt:
                acc[:2] = ned_acceleration([0.0, 0.0, f[2]], [roll, pitch, yaw])[:2]
            if not c.imu_acceleration:
                acc[:2] = 0.0
            kf.predict(acc, self.dt)
            if kf.dim == 12:
                self._tilt_error_inputs(kf, max(-float(f[2]), 0.5 * GRAVITY), yaw)
        self.started = True
        kf.update_height(baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), self.p0), c.baro_sigma)
        self.status.inertial_s += self.dt
        fix = False
        if "laser" in obs:
            is_new, self.laser_time = new_sample(info, "laser", self.laser_time)
            if is_new and self.laser_time >= self.last_scan_time + c.scan_interval - 1e-9:
                self.last_scan_time = self.laser_time
                ranges = np.asarray(obs["laser"], dtype=np.float64)
                now = info.get("t") if c.fix_time_offset is not None else None
                if now is not None and math.isfinite(self.laser_time):
                    age = float(now) - (self.laser_time + float(c.fix_time_offset or 0.0))
                    self._fix_shift = max(age, 0.0) * kf.x[3:5]
                fix = self._localize(ranges, roll, pitch, yaw)
                self._fix_shift = None
                yaw = wrap_angle(float(att[2]) + self.yaw_offset)
                if not fix and self.status.inertial_s >= c.recover_after - 1e-9:
                    fix = self.recover(ranges, roll, pitch, yaw)
        self.status.longest_inertial_s = max(self.status.longest_inertial_s, self.status.inertial_s)
        if c.thrust_tilt and c.bias_rate_time_constant > 0.0 and kf.dim == 9:
            self._carry_bias(kf)
        if kf.dim == 12:
            self._transfer_gyro_bias(kf)
        x = kf.x
        if c.thrust_tilt and kf.dim >= 9:
            # NED bias b (true acceleration = input - b) into the heading frame, over the thrust.
            cy, sy = math.cos(yaw), math.sin(yaw)
            b_x, b_y = cy * x[6] + sy * x[7], -sy * x[6] + cy * x[7]
            thrust = max(-float(f[2]), 0.5 * GRAVITY)
            corr = np.clip([-b_y / thrust, b_x / thrust], -c.max_tilt_correction, c.max_tilt_correction)
            roll, pitch = roll + float(corr[0]), pitch + float(corr[1])
        return MapEstimate(
            position=x[0:3].copy(),
            velocity=x[3:6].copy(),
            euler=np.array([roll, pitch, yaw]),
            body_rates=rates,
            covariance=kf.P[:6, :6].copy(),
            fix=fix,
        )

    def _tilt_error_inputs(self, kf: NedKalmanFilter, thrust: float, yaw: float) -> None:
        """The known part of the step's change of the tilt filter's error, into the bias and its rate.

        The horizontal bias is ``b = T R(psi) (-e_theta, e_phi)`` (NED; ``e`` the tilt filter's roll and
        pitch error, ``T`` the thrust per mass, ``R(psi)`` the heading rotation; the thrust-only
        acceleration (6.22) rotated by a tilt ``e`` off), and its rate ``r`` the same map of the
        unlearnt gyro bias ``b_g - b_hat``. Per step: ``r`` turns with the estimated heading (the
        gyro bias is the body's), ``b`` does not (through the Euler kinematics (4.2) a yaw rate
        ``r_z`` turns the roll and pitch error as ``(e_phi, e_theta)' = r_z (e_theta, -e_phi)``, which
        keeps its NED image), ``b`` takes the map of the tilt filter's pull to the unit
        (:attr:`~baselines.estimation.tilt.TiltFilter.last_pull`) and ``r`` minus the map of the
        change of its gyro-bias estimate (``last_bias_change``).
        """
        assert self.tilt is not None
        x = kf.x
        if self._bias_yaw is not None:
            d = wrap_angle(yaw - self._bias_yaw)
            if abs(d) > 1e-9:
                cd, sd = math.cos(d), math.sin(d)
                m = np.eye(kf.dim)
                m[9:11, 9:11] = [[cd, -sd], [sd, cd]]
                x = m @ x
                kf.P = m @ kf.P @ m.T
        self._bias_yaw, self._bias_thrust = yaw, thrust
        x[6:8] += _tilt_to_ned(self.tilt.last_pull, thrust, yaw)
        x[9:11] -= _tilt_to_ned(self.tilt.last_bias_change, thrust, yaw)
        kf.x = x

    def _transfer_gyro_bias(self, kf: NedKalmanFilter) -> None:
        """Move the gyro bias the rate state holds into the tilt filter's own estimate (the reset of
        an error-state filter: the rate state goes to zero, its covariance stays), so that the tilt
        filter's error stops ramping and the correction stays within ``max_tilt_correction``.
        Each bias is kept within :data:`MAX_GYRO_BIAS`; what is left stays in the rate state."""
        assert self.tilt is not None
        x = kf.x
        yaw, thrust = self._bias_yaw or 0.0, self._bias_thrust
        old = np.asarray(self.tilt.bias, dtype=np.float64)
        new = np.clip(old + _ned_to_tilt(x[9:11], thrust, yaw), -MAX_GYRO_BIAS, MAX_GYRO_BIAS)
        self.tilt.bias = new
        # The part moved, out of the rate state (the map of _tilt_error_inputs).
        x[9:11] -= _tilt_to_ned(new - old, thrust, yaw)
        kf.x = x

    def gyro_bias_estimate(self) -> FloatArray:
        """The roll and pitch gyro bias as the estimator holds it [rad/s], shape ``(2,)``: the tilt
        filter's own estimate plus, with the rate state (``tilt_rate_sigma``), the part the
        filter's rate state holds (the inverse of the map in :meth:`_tilt_error_inputs`). Zeros
        without the tilt filter."""
        if self.tilt is None:
            return np.zeros(2)
        out = np.asarray(self.tilt.bias, dtype=np.float64).copy()
        kf = self.filter
        if kf.dim == 12 and self._bias_yaw is not None:
            out += _ned_to_tilt(kf.x[9:11], self._bias_thrust, self._bias_yaw)
        return out

    def _carry_bias(self, kf: NedKalmanFilter) -> None:
        """Learn the horizontal acceleration bias's rate while fixes hold; carry the bias on with it
        between fixes (``bias_rate_time_constant``)."""
        c, st = self.config, self.status
        b = kf.x[6:8].copy()
        if st.inertial_s < c.recover_after - 1e-9:
            if self._prev_bias is not None and st.recoveries == self._prev_recoveries:
                a = min(self.dt / c.bias_rate_time_constant, 1.0)
                self._bias_rate = (1.0 - a) * self._bias_rate + a * (b - self._prev_bias) / self.dt
            self._prev_bias = b
        else:
            x = kf.x.copy()
            x[6:8] += np.clip(self._bias_rate, -MAX_BIAS_RATE, MAX_BIAS_RATE) * self.dt
            kf.x = x
            self._prev_bias = None
        self._prev_recoveries = st.recoveries

    def _inside_walls(self, pose: FloatArray) -> bool:
        """Whether ``(x, y)`` of ``pose`` lies within the bounding box of the known walls [m]."""
        if self._walls is None:
            return True
        lo, hi = self._wall_box
        return bool(lo[0] <= pose[0] <= hi[0] and lo[1] <= pose[1] <= hi[1])

    def _search_offsets(self) -> list[tuple[float, float]]:
        """The recovery's start offsets [m], nearest first: the fixed window, stretched along P.

        Each eigen-direction of the position covariance gets a half-width of
        ``recover_sigmas`` standard deviations where that exceeds ``recover_radius`` (an estimate
        that drifted along a wall while one-direction fixes held it across), capped at
        ``recover_max_radius``; the spacing stays ``recover_step``.
        """
        c = self.config
        if not math.isfinite(c.recover_sigmas):
            return self._offsets
        pp = self.filter.P[:2, :2]
        var, dirs = _observed_directions(pp, math.inf)
        half = [
            min(max(c.recover_radius, c.recover_sigmas * math.sqrt(max(v, 0.0))), c.recover_max_radius)
            for v in var
        ]
        if max(half) <= c.recover_radius + 1e-9:
            return self._offsets
        k0, k1 = (math.floor(h / c.recover_step + 1e-9) for h in half)
        (ax, ay), (bx, by) = dirs
        grid = [
            (
                i * c.recover_step * ax + j * c.recover_step * bx,
                i * c.recover_step * ay + j * c.recover_step * by,
            )
            for i in range(-k0, k0 + 1)
            for j in range(-k1, k1 + 1)
        ]
        return sorted(grid, key=lambda o: (math.hypot(*o), o))

    def recover(self, ranges: FloatArray, roll: float, pitch: float, yaw: float) -> bool:
        """Relocalize one scan from a window of start positions about the prediction and fuse it.

        The localizer (section 9.2.1) pairs features only within its gates of where it starts, so
        an estimate that drifted further than them on the IMU never pairs again. Here the scan's
        features are localized from every start of a square grid (``recover_step`` apart,
        ``recover_radius`` either side of the predicted position, the current heading), and the
        pose whose scan fits the known walls best is kept: each start's result is scored by the
        number of the scan's points (levelled, moved into the map with that pose) within
        ``recover_tolerance`` of a known wall, independently of which features the localizer
        paired (a corner paired with its neighbour on a pillar as wide as the error is a
        self-consistent wrong fix). It is fused if

        - it fixes both position directions to ``max_fix_sigma`` and fits at least
          ``recover_min_fit`` of the points, and
        - every pose found more than ``recover_separation`` from it fits fewer points by at least
          ``recover_margin`` of them (else the scan is ambiguous and nothing is fused).

        The kept pose is then fused as a new start: the position's variance set to
        ``recover_sigma^2`` with its correlations dropped, ``recover_velocity_sigma^2`` added to
        the velocity's, and the fix applied as in every scan (no innovation gate).

        Args:
            ranges: The scan [m], shape ``(n,)``.
            roll: Roll the scan is levelled with [rad].
            pitch: Pitch [rad].
            yaw: Heading the localizer starts from [rad].

        Returns:
            Whether a pose was fused.
        """
        c, kf, st = self.config, self.filter, self.status
        st.searches += 1
        loc = self.localizer
        lines, corners = loc.features(ranges, self.laser.angles, roll, pitch)
        if not lines or self._walls is None:
            return False
        pts = loc.level_points(ranges, self.laser.angles, roll, pitch)
        p = kf.x[:2]
        found: list[tuple[int, LocalizationResult]] = []
        for dx, dy in self._search_offsets():
            loc.reset([float(p[0]) + dx, float(p[1]) + dy, yaw])
            res = loc.update_features(lines, corners)
            if not res.position_valid:
                continue
            cov = res.covariance[:2, :2]
            if not np.all(np.isfinite(cov)) or len(_observed_directions(cov, c.max_fix_sigma**2)[0]) < 2:
                continue
            if not self._inside_walls(res.pose):
                continue
            found.append((_wall_fit(pts, res.pose, self._walls, c.recover_tolerance), res))
        if not found:
            return False
        fit, best = max(found, key=lambda f: f[0])  # the first (nearest start) of equal fits
        if fit < c.recover_min_fit * len(pts):
            return False
        for other, res in found:
            far = math.hypot(*(res.pose[:2] - best.pose[:2]).tolist()) > c.recover_separation
            if far and other > fit - c.recover_margin * len(pts):
                st.ambiguous += 1
                return False
        self.last_result = best
        var, d = _observed_directions(best.covariance[:2, :2], c.max_fix_sigma**2)
        pp = kf.P.copy()
        pp[:2, :] = 0.0
        pp[:, :2] = 0.0
        pp[0, 0] = pp[1, 1] = c.recover_sigma**2
        pp[3, 3] += c.recover_velocity_sigma**2
        pp[4, 4] += c.recover_velocity_sigma**2
        kf.P = pp
        rows = np.array(d)
        r = np.diag(var) + c.fix_sigma**2 * np.eye(2)
        kf.update_projection(np.column_stack([rows, np.zeros(2)]), rows @ best.pose[:2], r)
        self.refused = 0
        st.recoveries += 1
        st.fixes += 1
        st.inertial_s = 0.0
        return True

    def _localize(self, ranges: FloatArray, roll: float, pitch: float, yaw: float) -> bool:
        """Localize one scan about the prediction and fuse it; whether a position was fused."""
        c, kf = self.config, self.filter
        st = self.status
        st.scans += 1
        p = kf.x[:2]
        self.localizer.reset([float(p[0]), float(p[1]), yaw])
        res = self.localizer.update(ranges, self.laser.angles, roll, pitch)
        self.last_result = res
        if res.heading_valid:
            d_psi = wrap_angle(float(res.pose[2]) - yaw)
            if abs(d_psi) <= c.heading_gate:
                self.yaw_offset = wrap_angle(self.yaw_offset + c.heading_gain * d_psi)
                st.heading_fixes += 1
        # Fuse the position only along the directions the features fix well: along a corridor
        # seen by its side walls alone the localizer's least-squares step is unconstrained.
        cov = res.covariance[:2, :2]
        one_direction = False
        if res.position_valid and np.all(np.isfinite(cov)):
            var, d = _observed_directions(cov, c.max_fix_sigma**2)
        elif c.one_direction_fixes:
            var, d = _informed_direction(res.information, c.max_fix_sigma**2)
            one_direction = True
        else:
            var, d = [], []
        if not var:
            st.no_fix += 1
            return False
        # In the m kept directions d (rows): the innovation nu, its covariance s = D P D^T + r.
        m = len(var)
        r = np.diag(var) + c.fix_sigma**2 * np.eye(m)
        p00, p01, p10, p11 = kf.P[:2, :2].ravel().tolist()
        pose_xy = res.pose[:2] if self._fix_shift is None else res.pose[:2] + self._fix_shift
        ex, ey = float(pose_xy[0]) - float(p[0]), float(pose_xy[1]) - float(p[1])
        nu = [dx * ex + dy * ey for dx, dy in d]
        s = [
            [
                di[0] * (p00 * dj[0] + p01 * dj[1]) + di[1] * (p10 * dj[0] + p11 * dj[1]) + float(r[i, j])
                for j, dj in enumerate(d)
            ]
            for i, di in enumerate(d)
        ]
        if m == 1:
            nis = nu[0] * nu[0] / s[0][0]
        else:
            det = s[0][0] * s[1][1] - s[0][1] * s[1][0]
            nis = (
                s[1][1] * nu[0] * nu[0] - (s[0][1] + s[1][0]) * nu[0] * nu[1] + s[0][0] * nu[1] * nu[1]
            ) / det
        if nis > self._gate[m]:
            st.rejected += 1
            self.refused += 1
            if self.refused >= c.relock_after:
                pp = kf.P
                pp[:2, :2] += c.start_sigma**2 * np.eye(2)
                kf.P = pp
                self.refused = 0
                st.relocks += 1
            return False
        if m < 2:
            st.partial += 1
        self.refused = 0
        rows = np.array(d)  # (m, 2) observed directions
        kf.update_projection(np.column_stack([rows, np.zeros(m)]), rows @ pose_xy, r)
        st.fixes += 1
        if one_direction:
            # The position along the walls is still unobserved: the time without a fix of both
            # directions (and the search after recover_after) goes on.
            st.one_direction += 1
            return False
        st.inertial_s = 0.0
        return True


def _tilt_to_ned(e: FloatArray, thrust: float, yaw: float) -> FloatArray:
    """The NED horizontal acceleration bias of a roll and pitch error ``e`` [rad] (or of their
    rates): ``T R(psi) (-e_theta, e_phi)``, the thrust-only acceleration (6.22) rotated by ``e``,
    ``thrust`` ``T`` [m/s^2] and heading ``yaw`` [rad]. Shape ``(2,)``."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    hx, hy = -thrust * float(e[1]), thrust * float(e[0])
    return np.array([cy * hx - sy * hy, sy * hx + cy * hy])


def _ned_to_tilt(b: FloatArray, thrust: float, yaw: float) -> FloatArray:
    """The inverse of :func:`_tilt_to_ned`: the roll and pitch error [rad] of a NED horizontal
    bias ``b`` [m/s^2]. Shape ``(2,)``."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    hx, hy = cy * b[0] + sy * b[1], -sy * b[0] + cy * b[1]
    return np.array([hy, -hx]) / thrust


def _wall_fit(points: FloatArray, pose: FloatArray, walls: FloatArray, tolerance: float) -> int:
    """How many levelled scan points lie within ``tolerance`` [m] of a wall for the vehicle at ``pose``.

    Args:
        points: Scan points in the heading frame (x forward, y right) [m], shape ``(n, 2)``.
        pose: ``(x, y, yaw)`` in the map [m, m, rad].
        walls: Wall segments' end points [m], shape ``(k, 2, 2)``.
        tolerance: Largest point-to-segment distance that counts [m].
    """
    cy, sy = math.cos(float(pose[2])), math.sin(float(pose[2]))
    mx = float(pose[0]) + cy * points[:, 0] - sy * points[:, 1]
    my = float(pose[1]) + sy * points[:, 0] + cy * points[:, 1]
    a = walls[:, 0]
    e = walls[:, 1] - a
    length2 = np.maximum(np.einsum("ij,ij->i", e, e), 1e-12)
    rx, ry = mx[:, None] - a[None, :, 0], my[:, None] - a[None, :, 1]
    u = np.clip((rx * e[None, :, 0] + ry * e[None, :, 1]) / length2, 0.0, 1.0)
    d2 = (rx - u * e[None, :, 0]) ** 2 + (ry - u * e[None, :, 1]) ** 2
    return int(np.count_nonzero(d2.min(axis=1) <= tolerance * tolerance))


def _symmetric_entries(m: FloatArray) -> tuple[float, float, float]:
    """``(m00, off-diagonal of the symmetric part, m11)`` of a 2 x 2 matrix."""
    return float(m[0, 0]), 0.5 * (float(m[0, 1]) + float(m[1, 0])), float(m[1, 1])


def _symmetric_eigenvalues(a: float, b: float, c: float) -> tuple[float, float]:
    """Eigenvalues of ``[[a, b], [b, c]]`` in closed form, ascending."""
    half, h = 0.5 * (a + c), math.hypot(0.5 * (a - c), b)
    return half - h, half + h


def _eigenvector(a: float, b: float, c: float, lam: float) -> tuple[float, float]:
    """An (unnormalised) eigenvector of ``[[a, b], [b, c]]`` for ``lam``: the better conditioned
    row of ``(M - lam I) v = 0``; ``(0, 0)`` for a multiple of the identity."""
    v1, v2 = (b, lam - a), (lam - c, b)
    return v1 if v1[0] ** 2 + v1[1] ** 2 >= v2[0] ** 2 + v2[1] ** 2 else v2


def _informed_direction(
    information: FloatArray, max_variance: float
) -> tuple[list[float], list[tuple[float, float]]]:
    """The one direction a rank-one position information matrix fixes, if its variance is small enough.

    Args:
        information: ``N^T W N`` of the paired features [1/m^2], shape ``(2, 2)``
            (:attr:`~baselines.localization.planar.LocalizationResult.information`).
        max_variance: Largest variance kept [m^2].

    Returns:
        As :func:`_observed_directions`: ``([1 / lambda_max], [direction])`` or empty lists.
    """
    a, b, c = _symmetric_entries(information)
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return [], []
    lam = _symmetric_eigenvalues(a, b, c)[1]
    if not lam > 0.0 or 1.0 / lam > max_variance:
        return [], []
    vx, vy = _eigenvector(a, b, c, lam)
    norm = math.hypot(vx, vy)
    if not norm > 0.0:
        return [], []
    return [1.0 / lam], [(vx / norm, vy / norm)]


def _observed_directions(
    cov: FloatArray, max_variance: float
) -> tuple[list[float], list[tuple[float, float]]]:
    """The eigen-directions of a 2 x 2 position covariance whose variance is at most ``max_variance``.

    The eigenproblem of the symmetric part in closed form (ascending variances, orthonormal
    directions, as ``np.linalg.eigh`` up to each direction's sign, which no use here depends on).

    Returns:
        The kept variances [m^2] and their unit directions ``(x, y)``, in ascending variance.
    """
    a, b, c = _symmetric_entries(cov)
    lam0, lam1 = _symmetric_eigenvalues(a, b, c)
    vx, vy = _eigenvector(a, b, c, lam0)
    norm = math.hypot(vx, vy)
    vx, vy = (vx / norm, vy / norm) if norm > 0.0 else (1.0, 0.0)  # a multiple of I: any basis
    pairs = ((lam0, (vx, vy)), (lam1, (-vy, vx)))
    kept = [(lam, v) for lam, v in pairs if lam <= max_variance]
    return [lam for lam, _ in kept], [v for _, v in kept]


#: The coaxial's sensor-only Navigate settings: the route flown at the heading that sees two
#: crossing walls along most of it (``face_walls``, turning at 1 rad/s before the start), planned
#: again with the blind cost (``blind_weight`` 1) where a stretch longer than 1.5 m is still blind
#: at that heading. 1.5 m was sized as the stretch at 0.7 m/s (2.1 s; 1.5 s at the registered
#: 1.0 m/s, and kept, so the same routes are planned again) over which the drift of a start whose
#: tilt no fix has revealed (0.13 m/s^2 on ``bench/navigate_variety.py``'s blind starts) reaches
#: the localizer's 0.3 m wall gate; the ordinary routes of seeds 0-9 and 100-109 have at most
#: 1.1 m and are flown as planned (a blind cost for every route moved them to the walls: 7 of
#: seeds 0-9 with weight 2, 17 of the 20 with weight 1). The route is flown at 1.0 m/s instead of
#: the default 0.7: the estimate drifts with the square of the time without a fix, and a blind
#: stretch crossed faster drifts less (over 390 episodes of ``bench/navigate_variety.py`` and
#: ``CoaxialNavigate-v0``'s own seeds, 341 reached the goal against 334 at 0.7 m/s; 1.2 m/s gave 341
#: too). See docs/evaluation.md, Navigate.
COAXIAL_NAVIGATE_CONFIG = NavigateConfig(
    speed=1.0, face_walls=True, blind_weight=1.0, blind_budget=1.5, turn_rate=1.0, turn_settle=0.5
)


#: The quadrotor's sensor-only Navigate settings: :class:`~baselines.agents.navigate.NavigateConfig`'s
#: defaults (its 30 m UTM-30LX fixes everywhere on the plans tried: the start heading, the
#: clearance route) with a narrow passage's leg flown at 0.15 m/s instead of 0.3. A 1.0 m door
#: leaves the quadrotor (radius 0.43 m) 0.07 m either side, and on its sensors it wanders about
#: 0.06 m across its estimate (the IG-500N's attitude error through the loops). Flown slower, it
#: passes more often (measured, not traced): on ``bench/navigate_variety.py``'s door
#: cases (``--groups doors --seeds 500-511,700-703``) 48 of 48 against 45 (0.2 m/s: 46). See
#: docs/evaluation.md, Navigate.
QUADROTOR_NAVIGATE_CONFIG = NavigateConfig(narrow_speed=0.15)


def sensor_navigate_config(airframe: str) -> NavigateConfig:
    """The registered ``<airframe>-navigate-sensors`` planner settings: :data:`COAXIAL_NAVIGATE_CONFIG`
    for the coaxial (its 4 m URG-04LX), :data:`QUADROTOR_NAVIGATE_CONFIG` for the quadrotor."""
    return COAXIAL_NAVIGATE_CONFIG if airframe == "coaxial" else QUADROTOR_NAVIGATE_CONFIG


#: Spacing of the route samples scored by :meth:`SensorNavigateAgent.choose_heading` [m].
ROUTE_SPACING = 0.1

#: A hold before a blind stretch (``blind_hold``) within this after a route corner [m] is at the
#: corner, not at a corner of its own (the RPT loops overshoot a corner by about 0.14 m).
HOLD_TOLERANCE = 0.3

#: Distance [m] within which an arc along a route is at a corner (:func:`insert_corners`): above
#: the rounding of a sum of leg lengths, far below a route point's spacing.
ARC_ROUNDING = 1e-9


def route_points(corners: ArrayLike, spacing: float) -> FloatArray:
    """Points every ``spacing`` [m] along a polyline from its first corner, its last corner included.

    Args:
        corners: ``(x, y)`` [m], shape ``(k, 2)``, ``k >= 1``.
        spacing: Distance between points along the line [m], positive.

    Returns:
        Shape ``(n, 2)``.
    """
    c = np.asarray(corners, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] != 2 or len(c) < 1:
        raise AgentError(f"corners must have shape (k, 2) with k >= 1, got {c.shape}")
    if not spacing > 0.0:
        raise AgentError(f"spacing must be positive, got {spacing!r}")
    seg = np.linalg.norm(np.diff(c, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.append(np.arange(0.0, arc[-1], spacing), arc[-1])
    return np.column_stack([np.interp(s, arc, c[:, 0]), np.interp(s, arc, c[:, 1])])


def blind_stretches(blind: ArrayLike, spacing: float) -> list[float]:
    """Lengths [m] of the runs of ``True`` in a boolean sequence of samples ``spacing`` [m] apart
    (a run of ``n`` samples is ``n * spacing`` long)."""
    b = np.concatenate([[False], np.asarray(blind, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(b.astype(np.int8)))
    return [float(n) * spacing for n in (edges[1::2] - edges[0::2])]


def blind_score(lengths: ArrayLike) -> float:
    """Sum of the squared blind-stretch lengths [m^2]: the position error on the IMU grows with the
    square of the time since the last fix, so one long stretch counts more than several short ones."""
    x = np.asarray(lengths, dtype=np.float64)
    return float(np.sum(x * x))


def pick_heading(scores: Sequence[float], candidates: Sequence[float], margin: float) -> int:
    """The index of the heading to hold among ``candidates`` [rad] of blind scores ``scores``
    [m^2] (:func:`blind_score`), the held heading first (index 0), evenly spaced over the circle.

    The held heading is kept unless another scores ``margin`` [m^2] less; else, of the headings
    within half the margin of the best whose two neighbours are too (a candidate's step of spare
    view either side), the one the shortest turn away (of those, the first); if none has both
    neighbours so, of all within half the margin.

    Raises:
        AgentError: For no scores, as many candidates as scores not, a score that is not finite or
            a ``margin`` that is negative or not finite.
    """
    n = len(scores)
    if n == 0 or len(candidates) != n:
        raise AgentError(f"scores and candidates must be as many and not none, got {n} and {len(candidates)}")
    if not all(math.isfinite(sc) for sc in scores):
        raise AgentError(f"scores must be finite, got {list(scores)!r}")
    if not (math.isfinite(margin) and margin >= 0.0):
        raise AgentError(f"margin must be >= 0, got {margin!r}")
    best = min(scores)
    if not scores[0] > best + margin:
        return 0
    ok = [sc <= best + 0.5 * margin for sc in scores]
    near = [k for k in range(n) if ok[k] and ok[k - 1] and ok[(k + 1) % n]] or [k for k in range(n) if ok[k]]
    return min(near, key=lambda k: abs(wrap_angle(candidates[k] - candidates[0])))


def sample_legs(corners: ArrayLike, spacing: float) -> NDArray[np.int64]:
    """The leg of each point of :func:`route_points` ``(corners, spacing)``: the index ``i`` of the
    leg from corner ``i`` to ``i + 1`` whose arc holds it, a point on a corner counting to the leg
    that leaves it (the last corner to the last leg), shape ``(n,)``.

    Raises:
        AgentError: For fewer than 2 corners or a spacing that is not positive.
    """
    c = np.asarray(corners, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] != 2 or len(c) < 2:
        raise AgentError(f"corners must have shape (k, 2) with k >= 2, got {c.shape}")
    if not spacing > 0.0:
        raise AgentError(f"spacing must be positive, got {spacing!r}")
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))])
    s = np.append(np.arange(0.0, arc[-1], spacing), arc[-1])
    return np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(c) - 2).astype(np.int64)


def leg_heading_choice(
    seen: ArrayLike, legs: ArrayLike, candidates: Sequence[float], margin: float, spacing: float
) -> list[int]:
    """One heading per leg: the index into ``candidates`` [rad] (evenly spaced over the circle)
    held on each leg of a route.

    The route's first leg is entered with ``candidates[0]``; each leg keeps the heading it is
    entered with unless another scores ``margin`` [m^2] less by :func:`blind_score` of that leg's
    own blind stretches (:func:`pick_heading`, the candidates taken from the held one round), and
    the next leg is entered with the heading held on this one.

    Args:
        seen: Per candidate and route point, whether two crossing faces are in view, shape ``(n, m)``.
        legs: The leg of each point, ``0 ... L - 1`` in order (:func:`sample_legs`), shape ``(m,)``.
        candidates: The headings of the rows of ``seen`` [rad], ``n`` of them.
        margin: Least gain in a leg's blind score for a turn [m^2].
        spacing: Distance between the route points [m].

    Returns:
        The candidate index of each leg, ``L = max(legs) + 1`` of them.
    """
    ok = np.asarray(seen, dtype=bool)
    leg = np.asarray(legs, dtype=np.int64)
    n = len(candidates)
    if ok.ndim != 2 or ok.shape != (n, len(leg)) or len(leg) == 0:
        raise AgentError(f"seen must have shape ({n}, {len(leg)}) with points, got {ok.shape}")
    held, out = 0, []
    for i in range(int(leg.max()) + 1):
        mask = leg == i
        scores = [blind_score(blind_stretches(~ok[k, mask], spacing)) for k in range(n)]
        order = [(held + j) % n for j in range(n)]
        held = order[pick_heading([scores[k] for k in order], [candidates[k] for k in order], margin)]
        out.append(held)
    return out


def hold_arcs(blind: ArrayLike, spacing: float, min_length: float) -> list[float]:
    """Where to wait before each long blind stretch: the arc [m] along the route of the last point
    seen before each run of blind points longer than ``min_length`` [m] (a run of ``n`` points
    ``spacing`` [m] apart is ``n * spacing`` long, as :func:`blind_stretches`), the points at
    arcs ``0, spacing, 2 spacing, ...``; a run from the first point (nothing seen before it) has
    none.

    Raises:
        AgentError: For a ``spacing`` that is not positive and finite.
    """
    if not (math.isfinite(spacing) and spacing > 0.0):
        raise AgentError(f"spacing must be positive, got {spacing!r}")
    b = np.concatenate([[False], np.asarray(blind, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(b.astype(np.int8)))
    starts, ends = edges[0::2], edges[1::2]
    return [
        float(i - 1) * spacing
        for i, j in zip(starts, ends, strict=True)
        if i > 0 and (j - i) * spacing > min_length
    ]


def insert_corners(
    route: ArrayLike, arcs: Sequence[float], tolerance: float
) -> tuple[FloatArray, NDArray[np.int64], list[int]]:
    """A route with corners added at arcs along it, for holds there.

    An arc within ``tolerance`` [m] after a corner (or at it, to :data:`ARC_ROUNDING`) is that
    corner; elsewhere a corner is put on the leg at the arc (its height interpolated), splitting the
    leg in two. An arc before the start is at the start; one at or past the end holds nowhere.

    Args:
        route: Rows ``(x, y, height)`` [m], shape ``(k, 3)``, ``k >= 2``.
        arcs: Distances along the route's horizontal path from its start [m].
        tolerance: See above [m], ``>= 0``.

    Returns:
        The new route, shape ``(k', 3)``; for each of its legs the leg of ``route`` it lies on,
        shape ``(k' - 1,)``; and the indices of the new route's corners at the arcs, sorted.

    Raises:
        AgentError: For a route of another shape, an arc that is not finite or a negative tolerance.
    """
    r = np.asarray(route, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != 3 or len(r) < 2:
        raise AgentError(f"route must have shape (k, 3) with k >= 2, got {r.shape}")
    if not (math.isfinite(tolerance) and tolerance >= 0.0):
        raise AgentError(f"tolerance must be >= 0, got {tolerance!r}")
    if not all(math.isfinite(float(x)) for x in arcs):
        raise AgentError(f"arcs must be finite, got {list(arcs)!r}")
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(r[:, :2], axis=0), axis=1))])
    split: dict[int, list[float]] = {}
    at_corner: set[int] = set()
    for a in sorted(float(x) for x in arcs):
        a = max(a, 0.0)
        if a >= float(arc[-1]) - ARC_ROUNDING:
            continue  # at or past the end: nothing left to fly after a hold
        # An arc a rounding short of a corner (a route point's k * spacing against the corners'
        # sum of lengths) is at it, not on a leg of no length before it.
        i = min(int(np.searchsorted(arc, a + ARC_ROUNDING, side="right") - 1), len(r) - 2)
        if a - arc[i] <= tolerance:
            at_corner.add(i)
        else:
            split.setdefault(i, []).append(a)
    rows, parent, holds = [r[0]], [], [0] if 0 in at_corner else []
    for i in range(len(r) - 1):
        for a in split.get(i, []):
            f = (a - arc[i]) / (arc[i + 1] - arc[i])
            rows.append(r[i] + f * (r[i + 1] - r[i]))
            parent.append(i)
            holds.append(len(rows) - 1)
        rows.append(r[i + 1])
        parent.append(i)
        if i + 1 in at_corner:
            holds.append(len(rows) - 1)
    return np.array(rows), np.array(parent, dtype=np.int64), sorted(set(holds))


def scan_height(height: float, laser: LaserGeometry) -> float:
    """Height of the laser's scan plane above the floor for the vehicle at ``height`` [m] (level)."""
    return float(height) - float(np.asarray(laser.mount_position)[2])  # FRD z is down


def navigate_estimator_config(tilt_filter: bool) -> MapEstimatorConfig:
    """The sensor-only Navigate agent's estimator settings for its IMU.

    :data:`NAVIGATE_RATE_STATE_CONFIG` where the tilt filter runs (a complementary-filter IMU, the
    coaxial's ArduIMU: the gyro bias learnt from the fixes), else :class:`MapEstimatorConfig`'s
    defaults.
    """
    return NAVIGATE_RATE_STATE_CONFIG if tilt_filter else MapEstimatorConfig()


@dataclass(frozen=True)
class MapEstimatorSetup:
    """What a :class:`MapStateEstimator` is built from besides the plan: the equipment and settings.

    The sensor-only Navigate agent and the command wrappers' ``state="map"`` source take theirs from
    :func:`baselines.agents.registry.navigate_estimator_setup` (one construction) and build each
    episode's estimator with :meth:`build`, so that a wrapper flies the agent's estimator.

    Attributes:
        dt: Control period [s].
        laser: The laser's beam angles, mount and range.
        p0: Barometer floor pressure [Pa] ((6.22)).
        tilt_filter: Re-filter the IMU's roll and pitch (a complementary-filter IMU).
        config: Settings (:func:`navigate_estimator_config` for the agent's).
    """

    dt: float
    laser: LaserGeometry
    p0: float
    tilt_filter: bool
    config: MapEstimatorConfig

    def build(self, plan: Any, start: ArrayLike, height: float) -> MapStateEstimator:
        """The estimator on a plan's known map, reset at ``start``.

        Args:
            plan: The floor plan (:class:`uav_envs.maps.FloorPlan`).
            start: Start point, NED ``(x, y, z)`` [m].
            height: Flight height above the floor [m]; the known map is the plan's corners and
                walls at the laser's scan plane for it (:func:`scan_height`, :func:`known_map_from_plan`).
        """
        est = MapStateEstimator(
            self.dt,
            self.laser,
            known_map_from_plan(plan, scan_height(height, self.laser)),
            self.p0,
            self.tilt_filter,
            self.config,
        )
        est.reset(start)
        return est


def map_estimator(env: Any, config: MapEstimatorConfig | None = None) -> MapStateEstimator:
    """The sensor-only Navigate agent's estimator on an environment's current plan, at its first start.

    Built from the setup the agent ``<airframe>-navigate-sensors`` is built from
    (:func:`baselines.agents.registry.navigate_estimator_setup`, the one construction): the same
    settings (:data:`NAVIGATE_RATE_STATE_CONFIG` for a complementary-filter IMU, the coaxial's ArduIMU,
    else :class:`MapEstimatorConfig`'s, unless ``config`` is given), the laser's geometry, the
    barometer's floor pressure and the tilt filter. Reads only the mission and the equipment
    (:mod:`baselines.agents.envinfo`): the plan (after the environment's ``reset``, as the Navigate
    tasks draw a new one) and its first start point, where it is reset. The known map is the plan's
    faces at the scan height of the start; the agent takes the goal's height, which on the
    generated plans of the Navigate tasks is the start's (both at the plan's flight height).

    Raises:
        AgentError: If the environment lacks a plan with a start, a laser or a barometer.
    """
    from baselines.agents import envinfo
    from baselines.agents.registry import navigate_estimator_setup

    plan = envinfo.plan(env)
    if not getattr(plan, "starts", None):
        raise AgentError(f"the known-map estimator needs a plan with a start; {plan.name!r} has none")
    start = np.asarray(plan.start().ned, dtype=np.float64)
    return navigate_estimator_setup(env, config).build(plan, start, -float(start[2]))


class SensorNavigateAgent(NavigateAgent):
    """:class:`~baselines.agents.navigate.NavigateAgent` flown on :class:`MapStateEstimator`, sensors only.

    At the first step of an episode the agent asks the mission for the plan, the goal and the
    start point, builds the known map at the scan height (the goal's height less the laser's
    mount offset), starts the estimator at the start point, plans the route from there and holds
    the heading the IMU reports at that step.

    Args:
        airframe: ``"quadrotor"`` or ``"coaxial"``.
        dt: Control period [s].
        radius: Collision radius of the vehicle [m].
        mission: Returns the episode's floor plan, goal point and start point (NED) after ``reset``.
        laser: Geometry of the laser.
        p0: Barometer floor pressure [Pa].
        tilt_filter: Re-filter the IMU's roll and pitch (a complementary-filter IMU, the ArduIMU).
        config: Planner and reference settings.
        estimator: Estimator settings (default :func:`navigate_estimator_config`:
            :data:`NAVIGATE_RATE_STATE_CONFIG` with ``tilt_filter``, else :class:`MapEstimatorConfig`'s).
        controller: Stick controller (default the thesis's of the airframe).

    Attributes:
        diagnostics: The estimator's counters after the last step (:meth:`MapFixStatus.as_dict`).
    """

    measures: ClassVar[Measures] = "sensors"

    def __init__(
        self,
        airframe: AirframeName,
        dt: float,
        radius: float,
        mission: SensorMission,
        laser: LaserGeometry,
        p0: float,
        tilt_filter: bool = False,
        config: NavigateConfig | None = None,
        estimator: MapEstimatorConfig | None = None,
        controller: StickController | None = None,
    ) -> None:
        super().__init__(airframe, dt, radius, lambda: mission()[:2], config, controller)
        self.sensor_mission = mission
        self.laser = laser
        self.p0 = float(p0)
        self.tilt_filter = bool(tilt_filter)
        if estimator is None:
            estimator = navigate_estimator_config(self.tilt_filter)
        self.estimator_config = estimator
        #: What each episode's estimator is built from (:meth:`MapEstimatorSetup.build`).
        self.estimator_setup = MapEstimatorSetup(self.dt, laser, self.p0, self.tilt_filter, estimator)
        self.estimator: MapStateEstimator | None = None
        self.last_estimate: MapEstimate | None = None
        self.diagnostics: dict[str, float] = MapFixStatus().as_dict()
        #: The heading at the first step and the turn to the held heading (``face_walls``) [rad].
        self.yaw_start = 0.0
        self.turn = 0.0
        self.turn_t0 = 0.0
        #: The route's longest stretch without two crossing walls in view at the held heading [m]
        #: (``face_walls``; NaN without).
        self.route_blind_stretch = math.nan
        #: The turns at the route's corners (``leg_headings``; ``None`` without, or none to turn).
        self.corner_turns: CornerTurns | None = None
        #: The holds before the long blind stretches (``blind_hold``; ``None`` without, or none).
        self.ready_hold: ReadyHold | None = None

    def reset(self, seed: int | None = None) -> None:
        """Forget the route, the estimator and the controller (the next step builds them on the new plan)."""
        super().reset(seed)
        self.estimator = None
        self.last_estimate = None
        self.corner_turns = None
        self.ready_hold = None
        self.diagnostics = MapFixStatus().as_dict()

    def _begin(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> None:
        plan, goal, start = self.sensor_mission()
        self.estimator = self.estimator_setup.build(plan, start, -float(goal[2]))
        est = self.estimator.update(obs, info)
        position = np.array([start[0], start[1], est.position[2]])
        c = self.config
        self.yaw_start = float(est.euler[2])
        if c.face_walls:
            # The heading is chosen on the clearance-only route; a route that still has a blind
            # stretch longer than blind_budget at it is planned again with the blind cost.
            route, legs = plan_route_legs(plan, position, goal, self.radius, c, None)
            heading, longest = self.choose_heading(plan, goal, route, self.yaw_start)
            blind = self._blind_cost(plan, goal, heading) if longest > c.blind_budget else None
            if blind is not None:
                route, legs = plan_route_legs(plan, position, goal, self.radius, c, blind)
                heading, longest = self.choose_heading(plan, goal, route, heading)
        else:
            blind = self._blind_cost(plan, goal, self.yaw_start)
            route, legs = plan_route_legs(plan, position, goal, self.radius, c, blind)
            heading, longest = self.yaw_start, math.nan
        headings = np.full(len(route) - 1, float(heading))
        if c.leg_headings:
            # On the route as planned, one heading per leg: the first is the start's turn.
            headings, longest = self.choose_leg_headings(plan, goal, route, heading)
            heading = float(headings[0])
        holds: list[int] = []
        tight = tight_legs(legs, self.radius, c)
        if c.face_walls and c.blind_hold > 0.0:
            # A corner before each stretch still blind past blind_budget, to wait at for the bias.
            arcs = hold_arcs(self.blind_along(plan, goal, route, headings), ROUTE_SPACING, c.blind_budget)
            if arcs:
                route, parent, holds = insert_corners(route, arcs, HOLD_TOLERANCE)
                # Each part of a split leg keeps the leg's clearance and narrowness (a split first
                # or last leg is no inner leg of the route flown).
                legs, headings, tight = np.asarray(legs)[parent], headings[parent], tight[parent]
        self.route = route
        self.route_blind_stretch = longest
        self.trajectory = route_trajectory(self.route, legs, self.radius, c, tight)
        self.hold = SettleHold(self.trajectory, tight, c)
        reference: RouteReference = self.hold
        self.ready_hold = None
        if holds:
            self.ready_hold = ReadyHold(self.hold, holds, c.blind_hold)
            reference = self.ready_hold
        self.corner_turns = None
        turns = CornerTurns(reference, headings, c.turn_rate, c.turn_settle)
        if turns.turns or self.ready_hold is not None:
            self.corner_turns = turns
        self.yaw_ref = self.yaw_start
        self.turn = wrap_angle(heading - self.yaw_start)
        self.turn_t0 = float(info.get("t", 0.0))
        self.t0 = self.turn_t0
        if self.turn != 0.0:
            self.t0 += abs(self.turn) / c.turn_rate + c.turn_settle
        self.last_estimate = est

    def heading_coverage(
        self, plan: Any, goal: FloatArray, route: FloatArray, heading: float
    ) -> tuple[list[float], NDArray[np.bool_]] | None:
        """Where along ``route`` the laser's view about each candidate heading sees two crossing
        faces: the ``heading_candidates`` headings from ``heading`` [rad] round (``heading`` first)
        and, per heading and point of the route sampled every :data:`ROUTE_SPACING` from its start
        (:func:`route_points`; rows ``(x, y, height)`` [m]), whether faces of two directions of the
        plan at the scan height are within ``sight_fraction`` of the range in the field of view
        (:func:`baselines.planning.coverage.points_coverage`), shape ``(n, m)``. ``None`` for a
        laser without a range limit (seen everywhere) or a plan without faces (nowhere)."""
        c = self.config
        if not math.isfinite(self.laser.max_range):
            return None
        sight = self._sight(plan, goal)
        if sight is None:
            return None
        walls, reach, fov = sight
        points = route_points(np.asarray(route, dtype=np.float64)[:, :2], ROUTE_SPACING)
        n = c.heading_candidates
        candidates = [wrap_angle(heading + 2.0 * math.pi * k / n) for k in range(n)]
        seen = np.array(
            [points_coverage(walls, points, reach, h, fov, min_hits=c.coverage_min_hits) for h in candidates]
        )
        return candidates, seen.reshape(n, len(points))

    def choose_heading(
        self, plan: Any, goal: FloatArray, route: FloatArray, heading: float
    ) -> tuple[float, float]:
        """The heading to hold along ``route`` for the most laser fixes (``face_walls``) [rad], and
        the longest blind stretch left at it [m].

        Each of the headings of :meth:`heading_coverage` (the given ``heading`` [rad] first) is
        scored by :func:`blind_score` of the stretches of the route where its view sees no two
        crossing faces. Between fixes the position error grows with the square of the time on the
        IMU (a tilt error is a constant acceleration error in (6.23)-(6.31)), so a stretch counts
        with the square of its length. The pick is :func:`pick_heading`'s with ``heading_margin``:
        ``heading`` is kept unless another scores the margin less.
        """
        cov = self.heading_coverage(plan, goal, route, heading)
        if cov is None:
            return heading, (0.0 if not math.isfinite(self.laser.max_range) else math.inf)
        candidates, seen = cov
        stretches = [blind_stretches(~row, ROUTE_SPACING) for row in seen]
        pick = pick_heading([blind_score(st) for st in stretches], candidates, self.config.heading_margin)
        return candidates[pick], max(stretches[pick], default=0.0)

    def choose_leg_headings(
        self, plan: Any, goal: FloatArray, route: FloatArray, heading: float
    ) -> tuple[FloatArray, float]:
        """One heading per leg of ``route`` (``leg_headings``) [rad], shape ``(k - 1,)`` for ``k``
        corners, and the longest blind stretch of the route flown at them [m].

        The first leg is entered with ``heading`` (the route's, :meth:`choose_heading`) and each
        leg keeps the heading it is entered with unless another of the headings of
        :meth:`heading_coverage` scores ``leg_margin`` less on that leg alone
        (:func:`leg_heading_choice`): a turn costs a stop at the corner, so only a blind stretch
        of about ``sqrt(leg_margin)`` or more seen away pays for it. The longest stretch counts
        the points of each leg at its own heading, runs across a corner joined.
        """
        route = np.asarray(route, dtype=np.float64)
        cov = self.heading_coverage(plan, goal, route, heading)
        if cov is None:
            longest = 0.0 if not math.isfinite(self.laser.max_range) else math.inf
            return np.full(len(route) - 1, float(heading)), longest
        candidates, seen = cov
        legs = sample_legs(route[:, :2], ROUTE_SPACING)
        pick = leg_heading_choice(seen, legs, candidates, self.config.leg_margin, ROUTE_SPACING)
        flown = seen[np.asarray(pick)[legs], np.arange(len(legs))]
        longest = max(blind_stretches(~flown, ROUTE_SPACING), default=0.0)
        return np.array([candidates[k] for k in pick]), longest

    def blind_along(
        self, plan: Any, goal: FloatArray, route: FloatArray, headings: ArrayLike
    ) -> NDArray[np.bool_]:
        """Where along ``route`` (its :func:`route_points`, every :data:`ROUTE_SPACING`) the laser's
        view at each leg's heading ``headings`` [rad] (shape ``(k - 1,)``) sees no two crossing faces
        (:func:`baselines.planning.coverage.points_coverage`, as :meth:`heading_coverage`), shape ``(m,)``;
        nowhere for a laser without a range limit, everywhere on a plan without faces."""
        c = self.config
        route = np.asarray(route, dtype=np.float64)
        points = route_points(route[:, :2], ROUTE_SPACING)
        if not math.isfinite(self.laser.max_range):
            return np.zeros(len(points), dtype=bool)
        sight = self._sight(plan, goal)
        if sight is None:
            return np.ones(len(points), dtype=bool)
        walls, reach, fov = sight
        h = np.asarray(headings, dtype=np.float64)[sample_legs(route[:, :2], ROUTE_SPACING)]
        seen = np.zeros(len(points), dtype=bool)
        for heading in np.unique(h):
            at = h == heading
            seen[at] = points_coverage(
                walls, points[at], reach, float(heading), fov, min_hits=c.coverage_min_hits
            )
        return ~seen

    def bias_known(self) -> bool:
        """Whether the estimator's horizontal acceleration bias is known (``blind_hold``): the larger
        standard deviation of its estimate (the covariance of the bias states that extend the
        position and velocity filter of (6.23)-(6.31)) within ``blind_hold_sigma`` [m/s^2], and a
        position fixed within the last ``scan_interval`` and step; ``True`` for a filter without a
        bias state; ``False`` before the estimator is built. With fixes of both directions that
        deviation settles within seconds at the floor its random walk (``bias_sigma``) leaves:
        0.109 m/s^2 by 2.3 s for :data:`NAVIGATE_AHRS_CONFIG` (the coaxial on open/503:
        ``python -m bench.navigate_variety --airframes coaxial --groups open --seeds 503
        --bias-trace``)."""
        est = self.estimator
        if est is None:
            return False
        sigma = self.bias_deviation()
        if sigma is None:
            return True
        fixed = est.status.inertial_s <= est.config.scan_interval + self.dt
        return fixed and sigma <= self.config.blind_hold_sigma

    def bias_deviation(self) -> float | None:
        """The larger standard deviation of the estimator's horizontal acceleration-bias estimate
        [m/s^2] (the root of the largest eigenvalue of its bias states' 2 x 2 covariance block);
        ``None`` before the estimator is built or for a filter without a bias state."""
        if self.estimator is None or self.estimator.filter.dim < 9:
            return None
        p = np.asarray(self.estimator.filter.P, dtype=np.float64)[6:8, 6:8]
        return math.sqrt(max(float(np.max(np.linalg.eigvalsh(0.5 * (p + p.T)))), 0.0))

    def heading_reference(self, t: float) -> float:
        """The heading reference at ``t`` [s]: the start heading turned towards the chosen one at
        ``turn_rate`` from the first step [rad]."""
        if self.turn == 0.0:
            return self.yaw_start
        done = min(self.config.turn_rate * max(t - self.turn_t0, 0.0), abs(self.turn))
        return wrap_angle(self.yaw_start + math.copysign(done, self.turn))

    def _sight(self, plan: Any, goal: FloatArray) -> tuple[FloatArray, float, tuple[float, float]] | None:
        """What the laser's view is scored on for a route at ``goal``'s height: the plan's faces at
        the scan height (those the estimator pairs; end points ``(x, y)`` [m], shape ``(k, 2, 2)``),
        the reach within which they count (``sight_fraction`` of the range) [m] and the beams' span
        in the heading frame (positive to the right, as the map's angles) [rad]; ``None`` for a plan
        without faces. The laser's range must be finite."""
        walls = known_map_from_plan(plan, scan_height(-float(goal[2]), self.laser)).walls
        if walls is not None:  # (k, 2, 2) float64; the faces a line can be fitted to
            walls = walls[np.hypot(*(walls[:, 1] - walls[:, 0]).T) >= self.config.sight_min_face]
        if walls is None or not len(walls):
            return None
        reach = self.config.sight_fraction * float(self.laser.max_range)
        fov = (float(np.min(self.laser.angles)), float(np.max(self.laser.angles)))
        return walls, reach, fov

    def _blind_cost(
        self, plan: Any, goal: FloatArray, heading: float
    ) -> Callable[[ClearanceGrid], FloatArray] | None:
        """The route's extra cost where the laser fixes no position (``None`` with ``blind_weight`` 0).

        The plan's faces at the scan height (those the estimator pairs) within
        ``sight_fraction`` of the laser's range must include two crossing ones
        (:func:`baselines.planning.coverage.blind_cost`), seen over the laser's beams about
        ``heading`` [rad], the heading the agent holds; elsewhere a step costs
        ``1 + blind_weight`` times more. The beams are taken as mounted level and forward (their
        scanner-frame angles).
        """
        c = self.config
        if c.blind_weight <= 0.0 or not math.isfinite(self.laser.max_range):
            return None
        sight = self._sight(plan, goal)
        if sight is None:
            return None
        walls, reach, fov = sight

        def cost(grid: ClearanceGrid) -> FloatArray:
            return blind_cost(grid, walls, reach, c.blind_weight, heading, fov)

        return cost

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from the sensor estimate and the route's reference at ``info["t"]``."""
        t = float(info.get("t", 0.0))
        if self.estimator is None:
            self._begin(obs, info)
            est = self.last_estimate
        else:
            est = self.estimator.update(obs, info)
            self.last_estimate = est
        assert est is not None and self.trajectory is not None and self.estimator is not None
        self.diagnostics = self.estimator.status.as_dict()
        assert self.hold is not None
        if self.corner_turns is None:
            pr, vr, ar = self.hold.reference(t - self.t0, self.dt, est.position, est.velocity)
            self.yaw_ref = self.heading_reference(t)
        else:
            if self.ready_hold is not None:
                self.ready_hold.ready = self.bias_known()
            pr, vr, ar, yaw = self.corner_turns.reference(t - self.t0, self.dt, est.position, est.velocity)
            self.yaw_ref = self.heading_reference(t) if t < self.t0 else yaw
        return self.controller.command(
            est.position, est.velocity, est.euler, est.body_rates, pr, vr, ar[:2], self.yaw_ref
        )


__all__ = [
    "AHRS_CONFIG",
    "ARC_ROUNDING",
    "COAXIAL_NAVIGATE_CONFIG",
    "HOLD_TOLERANCE",
    "MAX_BIAS_RATE",
    "NAVIGATE_AHRS_CONFIG",
    "NAVIGATE_RATE_STATE_CONFIG",
    "QUADROTOR_NAVIGATE_CONFIG",
    "ROUTE_SPACING",
    "MapEstimate",
    "MapEstimatorConfig",
    "MapEstimatorSetup",
    "MapFixStatus",
    "MapStateEstimator",
    "SensorMission",
    "SensorNavigateAgent",
    "blind_score",
    "blind_stretches",
    "hold_arcs",
    "insert_corners",
    "leg_heading_choice",
    "map_estimator",
    "navigate_estimator_config",
    "pick_heading",
    "route_points",
    "sample_legs",
    "scan_height",
    "sensor_navigate_config",
]
