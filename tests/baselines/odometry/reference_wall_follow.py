"""The wall follower's per-scan steps as they were before they were compiled (commit f9e2387), the reference.

The package's :class:`~baselines.agents.wall_follow.WallFollowAgent` now levels the scan with the
compiled :class:`~baselines.estimation.fast_walls.ScanLeveller`, finds the nearest structure in a
compiled loop, takes the planner's velocity without its unused line fit, fuses a match with its
small algebra written out, and registers the scans with the compiled ICP.
:class:`ReferenceWallFollowAgent` is the agent with those methods as they were (``act``,
``guidance``, ``_fuse``, ``reset`` and :func:`nearest_structure` copied unchanged) on the earlier ICP of
:mod:`.reference_icp`. ``_odometry`` is still the f9e2387 text in the package but calls
``relative``, which changed: here it is the package's code run on this module's globals, with the
reference ICP's ``relative`` (:func:`tests.baselines.frozen.rebound`). The methods still the
f9e2387 text that bind to nothing that changed are inherited from the package class, and the
package functions this module calls are imported. :data:`UNCHANGED` holds a hash of the f9e2387
source of each one, and ``tests/baselines/test_frozen_references.py`` fails when the package's
text moves away from it (then copy the f9e2387 text here instead). Inherited although changed, by
design (see :data:`CURRENT`): ``__init__`` (:func:`as_reference` turns an agent the package
built), ``_turn_bias`` and the new ``_planner_velocity``, which no method here calls. What
``__init__`` builds (the controller, planner, tilt filter and laser geometry) and the compiled
kernels the Kalman filter calls are the package's current ones: this module freezes the agent's
own steps and the ICP. ``tests/baselines/odometry/test_fast_icp.py`` flies both and compares them
step by step. Do not optimise this file: it is the yardstick.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import chi2

from baselines.agents import wall_follow
from baselines.agents.base import AgentError
from baselines.agents.wall_follow import rot2  # unchanged since f9e2387
from baselines.control.reference import wall_following_reference
from baselines.estimation.kalman import ned_acceleration
from baselines.estimation.position_velocity import baro_height
from baselines.geometry import Line, wrap_angle
from tests.baselines.frozen import rebound
from tests.baselines.odometry import reference_icp
from tests.baselines.odometry.reference_icp import relative  # noqa: F401  (read by _odometry)
from uav_envs.frames import FloatArray

#: The commit this module keeps.
UNCHANGED_SINCE = "f9e2387"
#: ``module:qualified name`` of each package object this module imports, inherits or rebinds, or
#: that those call -> the first 16 hex digits of the SHA-256 of its source text at :data:`UNCHANGED_SINCE`
#: (``textwrap.dedent(inspect.getsource(obj))``, UTF-8).
UNCHANGED: dict[str, str] = {
    "baselines.agents.base:AgentError": "48be45ca91c148cd",
    "baselines.agents.wall_follow:WallFollowAgent._speed_now": "dc3637cb5bd84038",
    "baselines.agents.wall_follow:WallFollowAgent._new_laser": "d0603b7847e46f0a",
    "baselines.agents.wall_follow:WallFollowAgent.diagnostics": "5ba3a9fdff1eb3dd",
    "baselines.agents.wall_follow:WallFollowAgent._tilt_correction": "02da82e5cf4b63b8",
    "baselines.agents.wall_follow:WallFollowAgent._new_key": "5c62a3f2fcafdd40",
    "baselines.agents.wall_follow:WallFollowAgent._odometry": "4ea3cdbfc99c4fae",
    "baselines.agents.wall_follow:rot2": "9e989b2bf73ea18e",
    "baselines.control.reference:OuterReference": "16a1be7ccd2d7268",
    "baselines.control.reference:_height_term": "048028d23eb6f216",
    "baselines.control.reference:wall_following_reference": "e45c79727b7a547e",
    "baselines.estimation.kalman:KalmanError": "303bd964fa4ac4ba",
    "baselines.estimation.kalman:_covariance": "b61a40356d737e3d",
    "baselines.estimation.kalman:_sigma3": "bc3b4ef277c0ebd6",
    "baselines.estimation.kalman:ned_acceleration": "457b00a4ccd214be",
    "baselines.estimation.position_velocity:baro_height": "81a077887f8b8afb",
    "baselines.estimation.samples:new_sample": "796872d4bd76a6f2",
    "baselines.geometry:Line": "c705f0e7bf1e49e1",
    "baselines.geometry:wrap_angle": "53bd8f91c06348ac",
    "uav_envs.frames:euler_to_rotation": "6202c71b6df92439",
}
#: Methods the reference inherits although their text is not f9e2387's -> why that is so.
CURRENT: dict[str, str] = {
    "baselines.estimation.kalman:KalmanConfig": (
        "the filter the inherited __init__ builds is the package's; since 202d4d0 it takes an "
        "optional bias-rate state (bias_rate_sigma, None for the wall follower), without which "
        "its state and numbers are f9e2387's"
    ),
    "baselines.estimation.kalman:NedKalmanFilter": (
        "the same: the package's filter, whose 6- and 9-state steps are f9e2387's; only the "
        "12-state rate model was added"
    ),
    "baselines.agents.wall_follow:WallFollowAgent.__init__": (
        "as_reference turns an agent the package built; f9e2387's __init__ sets the same attributes "
        "less the compiled leveller, the planner's beam directions and ``squeeze``, which nothing here reads"
    ),
    "baselines.agents.wall_follow:WallFollowAgent._turn_bias": (
        "since e227938 the bias turn rotates only the bias rows and columns instead of two 9 x 9 "
        "products (equal to about 1e-13); the reference has inherited it since"
    ),
    "baselines.agents.wall_follow:WallFollowAgent._planner_velocity": "new since f9e2387; not called here",
    "baselines.agents.wall_follow:WallFollowAgent._held_distance": (
        "new since f9e2387 (the middle of a passage narrower than twice the set distance); not "
        "called here: the reference's guidance holds the set distance, as f9e2387's did"
    ),
    "baselines.agents.wall_follow:WallFollowAgent._correct_heading": (
        "new since f9e2387 (the heading corrected by the scan matches' turns); called from the "
        "package's _fuse only, not from the reference's"
    ),
    "baselines.agents.wall_follow:WallFollowAgent._reset_heading": (
        "new since f9e2387; the inherited __init__ calls it to set the learnt yaw-rate bias, "
        "which nothing here reads"
    ),
    "baselines.agents.wall_follow:WallFollowAgent._estimate": (
        "new since f9e2387 (the estimator's part of the package's act, split out); the reference "
        "keeps its own act, which does not call it"
    ),
    "baselines.agents.wall_follow:WallFollowAgent.update_estimate": (
        "new since f9e2387 (the estimator alone, for OdometryEstimatedState); not called here"
    ),
    "baselines.agents.wall_follow:WallFollowAgent._guide": (
        "new since f9e2387 (the package's guidance in the travel frame, for look_angle); not "
        "called here: the reference keeps its own guidance"
    ),
    "baselines.agents.wall_follow:WallFollowAgent._in_passage": (
        "new since f9e2387 (whether the vehicle is in a passage narrower than min_passage, for "
        "the package's bridges); not called here: the reference keeps its own guidance"
    ),
    "baselines.agents.wall_follow:WallFollowAgent._reset_low": (
        "new since f9e2387; the inherited __init__ calls it to clear the memory of obstacles "
        "under the scan plane, which nothing here reads"
    ),
    "baselines.agents.wall_follow:WallFollowAgent._see_low": (
        "new since f9e2387 (the vertical laser's obstacles under the scan plane); called from "
        "the package's act only, not from the reference's"
    ),
}

#: Chi-square gate of an odometry fix with ``m`` directions: the probability of 4 sigma in one.
_GATE_PROBABILITY = float(chi2.cdf(16.0, 1))
#: Its chi-square quantile for a fix of one and of two directions (scipy's ppf costs ~0.1 ms a call).
_GATE_THRESHOLD = {m: float(chi2.ppf(_GATE_PROBABILITY, m)) for m in (1, 2)}


def nearest_structure(
    points: ArrayLike, side: str = "left", sector: tuple[float, float] = (-2.8, 0.35), softness: float = 0.15
) -> tuple[float, FloatArray] | None:
    """Distance and unit direction of the nearest structure on the followed side.

    A soft minimum: returns within ``0.6 m`` of the nearest one are weighted by
    ``exp(-(r - r_min) / softness)``, so that at a corner the direction turns smoothly from the
    wall beside to the wall ahead.

    Args:
        points: Levelled returns, heading frame ``(x, y)`` [m], shape ``(k, 2)``.
        side: ``"left"`` or ``"right"``; for ``"right"`` the sector is mirrored.
        sector: Bearings considered for the left side, ``(low, high)`` [rad] (``atan2(y, x)``).
        softness: Length scale of the soft minimum [m].

    Returns:
        ``(d, n)`` with ``d`` [m] and ``n`` (2,) the unit vector towards the structure, or ``None``
        without returns in the sector.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if side not in ("left", "right"):
        raise AgentError(f"side must be 'left' or 'right', got {side!r}")
    if side == "right":
        p = p * np.array([1.0, -1.0])
    b = np.arctan2(p[:, 1], p[:, 0])
    r = np.hypot(p[:, 0], p[:, 1])
    sel = (b >= sector[0]) & (b <= sector[1]) & (r > 0.05)
    if not np.any(sel):
        return None
    p, r = p[sel], r[sel]
    r_min = float(np.min(r))
    near = r < r_min + 0.6
    w = np.exp(-(r[near] - r_min) / softness)
    n = (w[:, None] * (p[near] / r[near, None])).sum(axis=0)
    n = n / max(float(np.hypot(*n)), 1e-9)
    # Distance along n (the perpendicular distance for a straight wall, whatever the bearings).
    d = float(np.sum(w * (p[near] @ n)) / np.sum(w))
    if side == "right":
        n = n * np.array([1.0, -1.0])
    return d, n


class ReferenceWallFollowAgent(wall_follow.WallFollowAgent):
    """The package's :class:`~baselines.agents.wall_follow.WallFollowAgent` with its per-scan steps and ICP
    as at commit f9e2387 (see the module's docstring for what it inherits)."""

    def reset(self, seed: int | None = None) -> None:
        """Forget the filters and the last scan."""
        self.controller.reset()
        if self.tilt is not None:
            self.tilt.reset()
        #: The chapter-6 Kalman filter (6.23)-(6.31): NED position and velocity in the odometry
        #: frame (its x axis the heading at the start), plus the acceleration bias with thrust_tilt.
        # (f9e2387's text reads the class from its module's globals; here from the package module,
        # the filter CURRENT records as the package's.)
        self.kf = wall_follow.NedKalmanFilter(self.filter_config)
        self.height_initialised = False
        self.icp.reset()
        self.yaw = 0.0  # gyro-integrated heading of the odometry frame [rad]
        self.laser_time = -math.inf
        self.key_points: FloatArray | None = None
        self.key_yaw = 0.0
        self.key_position = np.zeros(2)
        self.key_time = 0.0
        self.rejections = 0
        #: Laser-odometry counters of the episode: scans fused (all or some directions), of
        #: which degenerate (only the direction across fused), gated out, and failed matches.
        self.degenerate_scans = 0
        self.fused_scans = 0
        self.gated_scans = 0
        self.failed_matches = 0
        self.t = 0.0
        self.t0: float | None = None
        self.reference = (np.zeros(2), np.zeros(2), 0.0)
        self.last: dict[str, Any] = {}

    def guidance(self, points: FloatArray, ranges: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """Position reference relative to the vehicle, velocity reference and heading change.

        Args:
            points: Levelled returns, heading frame [m], shape ``(k, 2)``.
            ranges: The raw scan [m] (for the planner).

        Returns:
            ``(p_r (2,), v_r (2,), dpsi)`` in the heading frame [m, m/s, rad].
        """
        sign = -1.0 if self.side == "left" else 1.0
        # The structure as seen from the look-ahead point (the vehicle once the speed is up).
        lead = self.lookahead * (self._speed_now() / self.speed if self.speed > 0.0 else 0.0)
        found = nearest_structure(points - np.array([lead, 0.0]), self.side)
        travel: FloatArray | None = None
        if self.planner is not None:
            cmd = self.planner.plan(ranges, self.body_angles, 0.0)
            v = np.asarray(cmd.velocity, dtype=np.float64)
            if float(np.hypot(*v)) > 1e-6:
                travel = v / float(np.hypot(*v))
        if found is None:
            # Nothing on the wall's side: head for it, diagonally forward.
            direction = travel if travel is not None else np.array([1.0, sign]) / math.sqrt(2.0)
            heading = math.atan2(float(direction[1]), float(direction[0]))
            return np.zeros(2), self._speed_now() * direction, float(np.clip(heading, -0.6, 0.6))
        d, n = found
        # Along the structure, keeping it on the followed side (left: n turned by +90 deg in (x, y)).
        t = np.array([-n[1], n[0]]) if self.side == "left" else np.array([n[1], -n[0]])
        if d > self.distance + 1.0 and travel is not None:
            t = travel  # far from everything: the potential field leads back to a wall
        turn = math.atan2(float(t[1]), float(t[0]))
        slow = 0.5 + 0.5 * max(0.0, math.cos(turn))
        # Slow down before a wall ahead, so that the turn at an inside corner starts in time.
        ahead = points[(points[:, 0] > 0.0) & (np.abs(points[:, 1]) < 0.5)]
        if len(ahead):
            gap = float(np.min(ahead[:, 0])) - self.distance
            slow = min(slow, float(np.clip(gap / self.slow_distance, 0.3, 1.0)))
        # The local-wall reference of (4.65)-(4.67) on the nearest structure, as a wall line with
        # normal n at distance d and direction t (no look-ahead: the speed enters as v_r).
        near = Line(n, d, t, math.atan2(float(t[1]), float(t[0])), 0.0, len(points))
        ref = wall_following_reference(near, self.distance, self._speed_now() * slow, 0.0)
        offset = float(np.clip(d - self.distance, -0.6, 0.6)) - (d - self.distance)
        p_ref = np.asarray(ref.position[:2]) + offset * n  # the distance error limited to 0.6 m
        return p_ref, np.asarray(ref.velocity[:2]), float(np.clip(turn, -0.6, 0.6))

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> FloatArray:
        """Sticks from laser, IMU and barometer (never reads ``info["state"]``)."""
        imu = np.asarray(obs["imu"], dtype=np.float64)
        f, rates, att = imu[0:3], imu[3:6], imu[6:9].copy()
        if self.tilt is not None:
            att[0], att[1] = self.tilt.update(rates, float(att[0]), float(att[1]))
        roll, pitch = float(att[0]), float(att[1])
        self.t = float(info.get("t", self.t + self.dt))
        if self.t0 is None:
            self.t0 = self.t
        # Heading of the odometry frame from the gyros, (4.2).
        d_yaw = self.dt * (math.sin(roll) * rates[1] + math.cos(roll) * rates[2]) / max(math.cos(pitch), 0.1)
        self.yaw = wrap_angle(self.yaw + d_yaw)
        if self.thrust_tilt:
            self._turn_bias(d_yaw)
        euler = np.array([roll, pitch, self.yaw])
        acc = ned_acceleration(f, euler)
        if self.thrust_tilt:  # horizontally the thrust along body z only: the rest is the bias state's
            acc[:2] = ned_acceleration([0.0, 0.0, f[2]], euler)[:2]
        height = baro_height(float(np.asarray(obs["baro"]).reshape(-1)[0]), self.p0)
        if self.height_initialised:
            self.kf.predict(acc, self.dt)
        else:  # the first barometer sample sets the height
            x = self.kf.x
            x[2] = -height
            self.kf.x = x
            p = self.kf.P
            p[2, 2] = self.baro_sigma**2
            self.kf.P = p
            self.height_initialised = True
        self.kf.update_height(height, self.baro_sigma)
        if "laser" not in obs:
            raise AgentError("the wall follower needs a laser observation")
        if self._new_laser(info):
            ranges = np.asarray(obs["laser"], dtype=np.float64)
            points = self.laser.level_points(ranges, roll, pitch)
            self._odometry(points)
            self.reference = self.guidance(points, ranges)
        p_ref, v_ref, dpsi = self.reference
        v_h = rot2(-self.yaw) @ self.kf.velocity[:2]  # odometry frame -> heading frame
        h = -float(self.kf.position[2])
        vh = -float(self.kf.velocity[2])
        corr = self._tilt_correction(float(f[2])) if self.thrust_tilt else np.zeros(2)
        if self.tilt is not None:  # a gyro bias in p, q makes the inner loop hold the angle off
            rates = rates.copy()
            rates[:2] -= self.tilt.bias
        self.last = {
            "p_ref": p_ref,
            "v_ref": v_ref,
            "dpsi": dpsi,
            "velocity": v_h,
            "height": h,
            "tilt_correction": corr,
        }
        return self.controller.command(
            np.array([0.0, 0.0, -h]),
            np.array([v_h[0], v_h[1], -vh]),
            np.array([roll + corr[0], pitch + corr[1], 0.0]),
            rates,
            np.array([p_ref[0], p_ref[1], -self.height]),
            np.array([v_ref[0], v_ref[1], 0.0]),
            (0.0, 0.0),
            dpsi,
        )

    # The package's f9e2387 text, on this module's relative (that of the reference ICP).
    _odometry = rebound(wall_follow.WallFollowAgent._odometry, globals())

    def _fuse(
        self, measured: FloatArray, information: FloatArray, degenerate: FloatArray | None, r_key: FloatArray
    ) -> None:
        """Fuse a measured horizontal position in the directions a match constrains.

        Args:
            measured: Position from the match, odometry frame [m], shape ``(2,)``.
            information: Information of the match's ``(dx, dy, dtheta)``, keyframe axes, ``(3, 3)``.
            degenerate: The match's degenerate direction ``(dx, dy, dtheta)`` (keyframe axes), or ``None``.
            r_key: Rotation from the keyframe's axes to the odometry frame, ``(2, 2)``.
        """
        # The heading is estimated with the translation: its information marginalised out.
        h_tt, h_tr, h_rr = information[:2, :2], information[:2, 2], float(information[2, 2])
        marginal = h_tt - np.outer(h_tr, h_tr) / h_rr if h_rr > 1e-9 else h_tt
        w, vecs = np.linalg.eigh(0.5 * (marginal + marginal.T))
        rows: list[FloatArray] = []
        variances: list[float] = []
        along = None if degenerate is None else degenerate[:2]
        if along is not None and float(np.hypot(*along)) > 0.5:
            # Degenerate along ``along``: only the direction across it is measured.
            along = along / float(np.hypot(*along))
            self.degenerate_scans += 1
            e = np.array([-along[1], along[0]])
            w_e = float(e @ marginal @ e)
            if w_e >= 1.0 / self.odometry_sigma**2:
                rows.append(e)
                variances.append(1.0 / w_e)
        else:
            for i in range(2):
                if w[i] >= 1.0 / self.odometry_sigma**2:  # else too weakly constrained by the scene
                    rows.append(vecs[:, i])
                    variances.append(1.0 / float(w[i]))
        if not rows:
            return
        d = np.zeros((len(rows), 3))
        d[:, :2] = np.array(rows) @ r_key.T  # keyframe axes -> odometry frame
        z = d[:, :2] @ measured
        r = np.diag(self.odometry_sigma**2 + np.array(variances))
        h = np.zeros((len(rows), self.kf.dim))
        h[:, :3] = d
        nu = z - h @ self.kf.x
        s = h @ self.kf.P @ h.T + r
        nis = float(nu @ np.linalg.solve(s, nu))
        if nis > _GATE_THRESHOLD[len(rows)] and self.rejections < 3:  # a mismatch
            self.rejections += 1
            self.gated_scans += 1
            return
        if self.rejections >= 3:  # the filter has lost the scene: trust the match again
            p = self.kf.P
            p[[0, 1, 3, 4], [0, 1, 3, 4]] += [0.25, 0.25, 1.0, 1.0]
            self.kf.P = p
        self.rejections = 0
        self.kf.update_projection(d, z, r)
        self.fused_scans += 1


def as_reference(agent: wall_follow.WallFollowAgent) -> ReferenceWallFollowAgent:
    """The same agent (its settings and state) turned into the reference, with the reference ICP."""
    agent.__class__ = ReferenceWallFollowAgent
    agent.icp = reference_icp.Icp(agent.icp_config)
    agent.reset()
    return agent  # type: ignore[return-value]
