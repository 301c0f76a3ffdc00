"""Optical-flow position hold (thesis section 6.1, Figs. 6.22-6.29): downward camera, IMU and barometer.

:class:`VisualHoverAgent` has no laser and so no wall to measure its position against. It holds
the point where it starts, as the thesis's position hold did, on dead reckoning:

* on each new camera frame, the optical flow (:class:`~baselines.odometry.optical_flow.OpticalFlowTracker`)
  and method 2 (:class:`~baselines.odometry.visual.DownwardVisualOdometry`, (6.18)-(6.21)) give
  the mean NED velocity over the frame pair, with the IMU's attitude at the two frame times and
  the filter's height at the first;
* the Kalman filter of (6.23)-(6.31) (:class:`~baselines.estimation.kalman.NedKalmanFilter`)
  predicts with the IMU's specific force rotated to NED every control step, and is updated with
  the method-2 velocity on the two horizontal axes and the barometer's height (6.22), each on
  its own sample (``info["sample_time"]``);
* its position (the integrated velocity, which drifts: nothing observes it) feeds the quadrotor's
  RPT outer loop (5.9)-(5.14) (:class:`~baselines.control.stick.StickController`), which holds
  the start point, at the mission's hover height, with the heading the IMU reads at the start.

The horizontal position is relative to the start (``(0, 0)`` is where the agent believes it
started); :attr:`VisualHoverAgent.offset` moves the held point relative to it (an out-and-back
flight on the estimate, Fig. 6.19). The agent reads only the IMU, barometer and camera entries of
the observation and the time keys of ``info``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from baselines.agents.base import Agent, AgentError, Measures
from baselines.control.stick import StickController
from baselines.estimation.kalman import KalmanConfig, NedKalmanFilter, ned_acceleration
from baselines.estimation.position_velocity import baro_height
from baselines.estimation.samples import new_sample
from baselines.odometry.optical_flow import OpticalFlowConfig, OpticalFlowTracker
from baselines.odometry.visual import DownwardVisualOdometry, DownwardVOConfig, VOResult
from uav_envs.frames import FloatArray


@dataclass(frozen=True)
class VisualHoverConfig:
    """Estimator settings of :class:`VisualHoverAgent`.

    Attributes:
        kalman: Noise figures and initial uncertainty of the Kalman filter (6.31).
        height_sigma: Standard deviation given to the barometer height (6.22) [m].
        vo_sigma: Standard deviation given to a method-2 velocity per horizontal axis [m/s].
        min_height: Lowest filter height at which method 2 is run [m] (the homography needs a
            floor below the camera; on the ground the flow is meaningless).
        flow: Optical-flow settings.
        vo: Method-2 settings (camera intrinsics and mount).
    """

    kalman: KalmanConfig = field(
        default_factory=lambda: KalmanConfig(accel_sigma=0.3, position_sigma=0.05, velocity_sigma=0.2)
    )
    height_sigma: float = 0.15
    vo_sigma: float = 0.05
    min_height: float = 0.2
    flow: OpticalFlowConfig = field(default_factory=OpticalFlowConfig)
    vo: DownwardVOConfig = field(default_factory=DownwardVOConfig)

    def __post_init__(self) -> None:
        for name in ("height_sigma", "vo_sigma", "min_height"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise AgentError(f"VisualHoverConfig: {name} must be finite and > 0, got {v}")


class VisualHoverAgent(Agent):
    """Position hold on visual odometry, IMU and barometer (no laser), quadrotor.

    Args:
        dt: Control period [s].
        p0: Barometer floor pressure of (6.22) [Pa].
        height: Hover height above the floor [m] (the mission's).
        config: Estimator settings.
        controller: Stick controller with the ``command`` method of
            :class:`~baselines.control.stick.StickController` (default: the thesis's RPT loop).

    Raises:
        AgentError: For a non-positive ``dt``, ``p0`` or ``height``.
    """

    measures: ClassVar[Measures] = "sensors"

    def __init__(
        self,
        dt: float,
        p0: float,
        height: float,
        config: VisualHoverConfig | None = None,
        controller: Any = None,
    ) -> None:
        for name, v in (("dt", dt), ("p0", p0), ("height", height)):
            if not (math.isfinite(float(v)) and float(v) > 0.0):
                raise AgentError(f"VisualHoverAgent: {name} must be finite and > 0, got {v}")
        self.airframe = "quadrotor"
        self.dt = float(dt)
        self.p0 = float(p0)
        self.height = float(height)
        self.config = config if config is not None else VisualHoverConfig()
        self.controller = controller if controller is not None else StickController("quadrotor", self.dt)
        self.tracker = OpticalFlowTracker(self.config.flow)
        self.vo = DownwardVisualOdometry(self.config.vo)
        #: Held point relative to the start, NED ``(x, y)`` [m].
        self.offset: FloatArray = np.zeros(2)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Forget the filter, the flow and the integrators; the next step is the start."""
        self.kf: NedKalmanFilter | None = None
        self.tracker.reset()
        self.controller.reset()
        self.yaw_ref = 0.0
        self._t_baro = -math.inf
        self._t_camera = -math.inf
        # Attitude [rad] and filter height [m] at the previous camera frame.
        self._frame_prev: tuple[FloatArray, float] | None = None
        #: The last method-2 result (``None`` before the first frame pair).
        self.last_vo: VOResult | None = None
        self.n_frames = 0
        self.n_valid = 0

    @property
    def position(self) -> FloatArray:
        """Estimated NED position relative to the start (height as ``z``, down) [m], shape ``(3,)``."""
        return np.zeros(3) if self.kf is None else self.kf.position.copy()

    @property
    def velocity(self) -> FloatArray:
        """Estimated NED velocity [m/s], shape ``(3,)``."""
        return np.zeros(3) if self.kf is None else self.kf.velocity.copy()

    def _start(self, obs: Mapping[str, Any], imu: FloatArray) -> NedKalmanFilter:
        h0 = baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), self.p0)
        self.yaw_ref = float(imu[8])
        return NedKalmanFilter(self.config.kalman, x0=[0.0, 0.0, -h0, 0.0, 0.0, 0.0])

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from the visual-odometry estimate (never reads ``info["state"]``).

        Raises:
            AgentError: If the observation lacks the IMU, barometer or camera entry.
        """
        missing = [k for k in ("imu", "baro", "camera") if k not in obs]
        if missing:
            raise AgentError(
                f"VisualHoverAgent needs the imu, baro and camera observations; missing {missing} "
                '(make the environment with camera="down")'
            )
        cfg = self.config
        imu = np.asarray(obs["imu"], dtype=np.float64).reshape(-1)
        euler = imu[6:9]
        if self.kf is None:
            self.kf = kf = self._start(obs, imu)
        else:
            kf = self.kf
            kf.predict(ned_acceleration(imu[0:3], euler), self.dt)  # (6.23)-(6.25)
        is_new, self._t_baro = new_sample(info, "baro", self._t_baro)
        if is_new:
            pressure = float(np.asarray(obs["baro"]).reshape(-1)[0])
            kf.update_height(baro_height(pressure, self.p0), cfg.height_sigma)  # (6.22)
        is_new, self._t_camera = new_sample(info, "camera", self._t_camera)
        if is_new:
            self._frame(obs["camera"], euler, kf)
        target = np.array([self.offset[0], self.offset[1], -self.height])
        return self.controller.command(
            kf.position, kf.velocity, euler, imu[3:6], target, yaw_ref=self.yaw_ref
        )

    def _frame(self, frame: Any, euler: FloatArray, kf: NedKalmanFilter) -> None:
        """Flow and method 2 on a new camera frame, and the filter's velocity update."""
        t = self._t_camera if math.isfinite(self._t_camera) else 0.0
        matches = self.tracker.track(frame, t)
        height = -float(kf.x[2])
        prev = self._frame_prev
        if matches is not None and prev is not None and prev[1] >= self.config.min_height:
            self.n_frames += 1
            est = self.vo.estimate(matches.prev, matches.cur, prev[0], euler, prev[1], matches.dt)
            self.last_vo = est
            if est.valid:
                self.n_valid += 1
                kf.update_velocity(est.velocity_ned[:2], self.config.vo_sigma, axes=(0, 1))
        self._frame_prev = (euler.copy(), height)


def start_offset(agent: VisualHoverAgent, offset: ArrayLike) -> None:
    """Move the point ``agent`` holds to ``offset`` from its start, NED ``(x, y)`` [m].

    Raises:
        AgentError: For anything but two finite numbers.
    """
    o = np.asarray(offset, dtype=np.float64).reshape(-1)
    if o.shape != (2,) or not np.all(np.isfinite(o)):
        raise AgentError(f"offset must be two finite numbers (x, y) [m], got {offset!r}")
    agent.offset = o
