"""Roll and pitch re-filtered from the gyros for a hobby AHRS (thesis sections 3.6 and 4.2).

:class:`TiltFilter` is a complementary filter: the body rates integrated through the Euler
kinematics (4.2), pulled slowly towards the IMU unit's own attitude, with the gyro biases
estimated.

Pure numpy; takes no ground truth.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from baselines.geometry import wrap_angle
from uav_envs.frames import FloatArray


class TiltFilter:
    """Roll and pitch from the gyros, pulled slowly to the IMU's own attitude, with gyro-bias estimation.

    A hobby AHRS such as the ArduIMU pulls its tilt towards the direction of the measured specific
    force within about half a second (section 3.6: "inherently flawed in non-zero acceleration
    flight conditions"), so in accelerating flight its roll and pitch lean towards making the
    acceleration look like gravity. This filter integrates the body rates through the Euler
    kinematics (4.2) and corrects towards the unit's attitude (a complementary filter), with the
    gyro biases estimated. During an optional warm-up (the vehicle holding still) it follows the
    unit closely and takes the mean gyro reading as the bias; afterwards it trusts the gyros over
    ``slow_time_constant``.

    Args:
        dt: Step [s].
        time_constant: Time constant of the pull to the unit's attitude [s] (after the warm-up
            when ``slow_time_constant`` is given).
        bias_time_constant: Time constant of the bias integral [s].
        warmup: Duration of the warm-up [s] (0: none).
        slow_time_constant: Time constant after the warm-up [s] (``None``: ``time_constant``).
    """

    def __init__(
        self,
        dt: float,
        time_constant: float = 2.0,
        bias_time_constant: float = 10.0,
        warmup: float = 0.0,
        slow_time_constant: float | None = None,
    ) -> None:
        self.dt = float(dt)
        self.kp = 1.0 / float(time_constant)
        self.ki = self.kp / float(bias_time_constant)
        self.warmup = float(warmup)
        self.kp_slow = self.kp if slow_time_constant is None else 1.0 / float(slow_time_constant)
        # After the warm-up the bias integral is slowed with the pull so that the error dynamics
        # s^2 + kp s + ki keep a damping ratio of 0.707 (ki = kp^2 / 2).
        self.ki_slow = min(self.ki, 0.5 * self.kp_slow**2)
        self.reset()

    def reset(self) -> None:
        """Forget the state (the next :meth:`update` starts from the unit's attitude)."""
        self.tilt: FloatArray | None = None
        self.bias = np.zeros(2)
        self.elapsed = 0.0
        self._rate_sum = np.zeros(2)
        self._warm_start = np.zeros(2)
        self._n = 0
        #: The last step's change of the tilt beyond the gyros' integration with the bias then
        #: estimated (the pull to the unit, or the jump to it during the warm-up) [rad], shape ``(2,)``.
        self.last_pull = np.zeros(2)
        #: The last step's change of the gyro-bias estimate [rad/s], shape ``(2,)``.
        self.last_bias_change = np.zeros(2)

    def update(self, body_rates: ArrayLike, unit_roll: float, unit_pitch: float) -> tuple[float, float]:
        """One step: returns the filtered ``(roll, pitch)`` [rad].

        Args:
            body_rates: ``(p, q, r)`` [rad/s].
            unit_roll: The IMU's roll [rad].
            unit_pitch: The IMU's pitch [rad].
        """
        w = np.asarray(body_rates, dtype=np.float64)
        self.elapsed += self.dt
        self.last_pull = np.zeros(2)
        self.last_bias_change = np.zeros(2)
        if self.tilt is None:
            self.tilt = np.array([unit_roll, unit_pitch], dtype=np.float64)
            return float(self.tilt[0]), float(self.tilt[1])
        phi, theta = float(self.tilt[0]), float(self.tilt[1])
        # Roll and pitch rows of the Euler kinematics (4.2).
        dphi = w[0] + math.tan(theta) * (math.sin(phi) * w[1] + math.cos(phi) * w[2])
        dtheta = math.cos(phi) * w[1] - math.sin(phi) * w[2]
        err = np.array([wrap_angle(unit_roll - phi), wrap_angle(unit_pitch - theta)])
        kp = self.kp
        if self.warmup > 0.0:
            if self.elapsed <= self.warmup:
                if self._n == 0:
                    self._warm_start = np.array([unit_roll, unit_pitch], dtype=np.float64)
                self._rate_sum += np.array([dphi, dtheta])
                self._n += 1
                new = np.array([unit_roll, unit_pitch], dtype=np.float64)
                self.last_pull = new - self.tilt - self.dt * (np.array([dphi, dtheta]) - self.bias)
                self.tilt = new
                return unit_roll, unit_pitch
            if self._n:
                # Mean gyro Euler rate minus the mean true one (the unit's tilt change, right on
                # average when the vehicle holds still).
                change = (np.asarray(self.tilt) - self._warm_start) / (self._n * self.dt)
                before = self.bias.copy()
                self.bias = self._rate_sum / self._n - change
                self.last_bias_change = self.bias - before
                self._n = 0
            kp = self.kp_slow
        ki = self.ki_slow if self.warmup > 0.0 else self.ki
        step = ki * err * self.dt
        self.bias = self.bias - step
        self.last_bias_change = self.last_bias_change - step
        self.last_pull = self.dt * kp * err
        self.tilt = self.tilt + self.dt * (np.array([dphi, dtheta]) - self.bias + kp * err)
        return float(self.tilt[0]), float(self.tilt[1])
