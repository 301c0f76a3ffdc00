"""What the sensor-only agents make of their sensors: laser points, wall fits, height and a velocity filter.

Thesis background: with only a laser scanner for positioning, the coaxial helicopter knows its
position relative to the walls, not in NED (section 4.6, Fig. 4.28); the relative velocity comes
from differencing those positions with "simple filtering"; heights come from the barometer
(6.22) or the height laser (section 9.2.2). Here:

- :class:`LaserGeometry` turns a scan into body-frame points through the scanner mount
  (eqs. (9.10)-(9.13)) and levels them with the IMU's roll and pitch;
- :func:`fit_line` is a total-least-squares line fit (normal angle and offset);
- :class:`WallLocator` fits lines to the points near known walls of the floor plan, heading
  tracking against walls at known directions ((9.1)-(9.3)) and a position from the distances
  to two non-parallel walls, the local-wall frame of (4.65)-(4.69) written in NED;
- :class:`PositionVelocityFilter` is a filterpy Kalman filter per horizontal axis, position and
  velocity, driven by the IMU's specific force turned into NED acceleration and updated by the
  laser positions, optionally with an acceleration-bias state per axis.

All functions are pure numpy and take no ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from filterpy.kalman import KalmanFilter
from numpy.typing import ArrayLike

from uav_envs.frames import GRAVITY, FloatArray, euler_to_rotation

#: Reading of a laser beam without a return (as :data:`uav_envs.sensors.laser.NO_RETURN`) [m].
NO_RETURN = 0.0


def wrap(angle: float) -> float:
    """Angle wrapped to ``[-pi, pi)`` [rad]."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class LaserGeometry:
    """Beam angles and mount of a scanning laser.

    Attributes:
        angles: Beam angles in the scanner frame [rad], shape ``(n,)`` (positive towards the
            scanner's ``y`` axis).
        mount_rotation: Scanner-to-body rotation, shape ``(3, 3)``.
        mount_position: Scanner origin in the body frame, FRD [m], shape ``(3,)``.
        max_range: Longest valid range [m]; readings at or beyond it are treated as no return.
    """

    angles: FloatArray
    mount_rotation: FloatArray
    mount_position: FloatArray
    max_range: float

    def body_points(self, ranges: ArrayLike) -> FloatArray:
        """Body-frame FRD points of the valid returns (eqs. (9.10)-(9.12)).

        Args:
            ranges: One scan [m], shape ``(n,)``; :data:`NO_RETURN` and max-range beams are dropped.

        Returns:
            Points [m], shape ``(k, 3)``.
        """
        r = np.asarray(ranges, dtype=np.float64).reshape(-1)
        if r.shape != self.angles.shape:
            raise ValueError(f"scan has {r.size} beams, the laser geometry {self.angles.size}")
        ok = (r > NO_RETURN) & (r < self.max_range * 0.999)
        a = self.angles[ok]
        pts = np.column_stack([r[ok] * np.cos(a), r[ok] * np.sin(a), np.zeros(int(ok.sum()))])
        return np.asarray(pts @ self.mount_rotation.T + self.mount_position)

    def level_points(self, ranges: ArrayLike, roll: float, pitch: float) -> FloatArray:
        """Scan points in the heading frame (body turned level: x forward, y right), horizontal part.

        Args:
            ranges: One scan [m], shape ``(n,)``.
            roll: Roll [rad] (from the IMU).
            pitch: Pitch [rad].

        Returns:
            ``(x, y)`` [m], shape ``(k, 2)``, relative to the CG.
        """
        pb = self.body_points(ranges)
        r_level = euler_to_rotation(roll, pitch, 0.0)  # body -> heading frame, eq. (4.1) with psi = 0
        return np.asarray((pb @ r_level.T)[:, :2])


def fit_line(points: ArrayLike) -> tuple[float, float, float]:
    """Total-least-squares line through 2-D points.

    The line is ``{q : n . q = c}`` with unit normal ``n = (cos alpha, sin alpha)``.

    Args:
        points: Shape ``(k, 2)``, ``k >= 2``.

    Returns:
        ``(alpha, c, rms)``: normal angle [rad], offset [m] and RMS orthogonal residual [m]. The
        normal is chosen so that ``c >= 0`` (pointing from the origin towards the line).
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise ValueError(f"fit_line needs (k, 2) points with k >= 2, got shape {p.shape}")
    mean = p.mean(axis=0)
    cov = np.cov((p - mean).T, bias=True)
    w, v = np.linalg.eigh(cov)
    n = v[:, 0]  # smallest eigenvalue: the normal
    c = float(n @ mean)
    if c < 0.0:
        n, c = -n, -c
    return math.atan2(float(n[1]), float(n[0])), c, math.sqrt(max(float(w[0]), 0.0))


@dataclass(frozen=True)
class KnownWall:
    """A straight wall face of the floor plan: ``n . p = offset`` on it, free space where ``n . p > offset``.

    Attributes:
        normal: Unit normal pointing into the free space, NED ``(x, y)``, shape ``(2,)``.
        offset: ``n . p`` on the face [m].
        start: One end point ``(x, y)`` [m].
        end: The other end point ``(x, y)`` [m].
    """

    normal: FloatArray
    offset: float
    start: FloatArray
    end: FloatArray

    @staticmethod
    def from_segment(a: ArrayLike, b: ArrayLike) -> KnownWall:
        """From a line of :meth:`uav_envs.maps.FloorPlan.wall_lines` (solid on the left, free on the right).

        Args:
            a: Start ``(x, y)`` [m].
            b: End ``(x, y)`` [m].
        """
        pa = np.asarray(a, dtype=np.float64)[:2]
        pb = np.asarray(b, dtype=np.float64)[:2]
        d = pb - pa
        length = float(np.hypot(d[0], d[1]))
        if length <= 0.0:
            raise ValueError("a wall segment needs two distinct end points")
        # The lines keep the solid on the left of d in the (x, y) plane, (-d_y, d_x); the free side
        # is the other one.
        n = np.array([d[1], -d[0]]) / length
        return KnownWall(n, float(n @ pa), pa, pb)

    def distance(self, p: ArrayLike) -> float:
        """Signed distance of a point from the face, positive on the free side [m]."""
        q = np.asarray(p, dtype=np.float64)[:2]
        return float(self.normal @ q - self.offset)


@dataclass
class WallFix:
    """The result of one :meth:`WallLocator.locate`.

    Attributes:
        position: Estimated NED ``(x, y)`` of the CG [m], or ``None`` if fewer than two
            non-parallel walls were seen.
        yaw: Heading from the wall directions [rad], or ``None`` if no wall was seen.
        distances: Measured distance to each known wall [m] (NaN where unseen), shape ``(m,)``.
        n_points: Inlier points per wall, shape ``(m,)``.
    """

    position: FloatArray | None
    yaw: float | None
    distances: FloatArray
    n_points: np.ndarray


class WallLocator:
    """Position and heading from laser lines fitted to known walls (local-wall frame, (4.65)-(4.69)).

    Each scan, the levelled points are turned by the predicted heading into NED directions and
    shifted by the predicted position; points within ``gate`` of a known wall face (and along
    it) are its inliers. A total-least-squares line through them gives the wall's normal angle
    in the heading frame, hence a heading correction (walls lie at known directions, as in
    (9.1)-(9.3)), and the perpendicular distance ``d``. With two walls of independent normals
    the position solves ``n_i . p = offset_i + d_i``.

    Args:
        walls: The walls to track.
        gate: Largest distance of an inlier from the predicted face [m].
        min_points: Fewest inliers for a wall to count.
        ambiguity: A point counts for a face only if every other face is this much farther [m].
        max_residual: Fits with a larger RMS residual are rejected [m].
    """

    def __init__(
        self,
        walls: Sequence[KnownWall],
        gate: float = 0.35,
        min_points: int = 8,
        ambiguity: float = 0.3,
        max_residual: float = 0.06,
    ) -> None:
        if len(walls) == 0:
            raise ValueError("WallLocator needs at least one wall")
        self.walls = list(walls)
        self.gate = float(gate)
        self.min_points = int(min_points)
        self.ambiguity = float(ambiguity)
        self.max_residual = float(max_residual)

    def locate(
        self, points_heading: ArrayLike, position_guess: ArrayLike, yaw_guess: float, iterations: int = 3
    ) -> WallFix:
        """Fit the known walls in one scan, re-associating the points with each new pose.

        Args:
            points_heading: Levelled scan points in the heading frame [m], shape ``(k, 2)``.
            position_guess: Predicted NED ``(x, y)`` [m].
            yaw_guess: Predicted heading [rad].
            iterations: Association passes (each starts from the previous pass's pose).

        Returns:
            The :class:`WallFix` of the last pass that saw a wall.
        """
        fix = self._locate_once(points_heading, position_guess, yaw_guess)
        for _ in range(iterations - 1):
            if fix.yaw is None:
                break
            guess = fix.position if fix.position is not None else position_guess
            nxt = self._locate_once(points_heading, guess, fix.yaw)
            if nxt.yaw is None:
                break
            fix = nxt
        return fix

    def _locate_once(self, points_heading: ArrayLike, position_guess: ArrayLike, yaw_guess: float) -> WallFix:
        """One association and fit pass.

        Args:
            points_heading: Levelled scan points in the heading frame [m], shape ``(k, 2)``.
            position_guess: Predicted NED ``(x, y)`` [m].
            yaw_guess: Predicted heading [rad].

        Returns:
            The :class:`WallFix`.
        """
        q = np.asarray(points_heading, dtype=np.float64)
        p0 = np.asarray(position_guess, dtype=np.float64)[:2]
        c, s = math.cos(yaw_guess), math.sin(yaw_guess)
        rot = np.array([[c, -s], [s, c]])  # heading frame -> NED, about down
        world = q @ rot.T + p0
        m = len(self.walls)
        dist = np.full(m, math.nan)
        counts = np.zeros(m, dtype=int)
        yaw_corrections: list[tuple[float, int]] = []
        rows: list[FloatArray] = []
        rhs: list[float] = []
        if len(world) == 0:
            return WallFix(None, None, dist, counts)
        # Signed distance of every point from every face; a point belongs to the nearest face only,
        # and not at all where two faces are about as near (the corner region is ambiguous).
        err = world @ np.array([w.normal for w in self.walls]).T - np.array([w.offset for w in self.walls])
        along_ok = np.zeros_like(err, dtype=bool)
        for i, wall in enumerate(self.walls):
            t_dir = wall.end - wall.start
            length = float(np.hypot(*t_dir))
            along = (world - wall.start) @ (t_dir / length)
            along_ok[:, i] = (along > -0.1) & (along < length + 0.1)
        abs_err = np.where(along_ok, np.abs(err), np.inf)
        nearest = np.argmin(abs_err, axis=1)
        best = abs_err[np.arange(len(world)), nearest]
        second = np.partition(abs_err, 1, axis=1)[:, 1] if m > 1 else np.full(len(world), np.inf)
        for i, wall in enumerate(self.walls):
            sel = (nearest == i) & (best < self.gate) & (second > best + self.ambiguity)
            counts[i] = int(sel.sum())
            if counts[i] < self.min_points:
                continue
            alpha, off, resid = fit_line(q[sel])
            if resid > self.max_residual:
                continue
            # The wall's normal seen from the vehicle points from the CG to the wall, i.e. -n.
            expected = math.atan2(-float(wall.normal[1]), -float(wall.normal[0])) - yaw_guess
            dalpha = wrap(alpha - expected)
            if abs(dalpha) > math.pi / 2:  # the fit chose the opposite normal (vehicle behind the face)
                continue
            yaw_corrections.append((-dalpha, counts[i]))
            dist[i] = off
            rows.append(wall.normal)
            rhs.append(wall.offset + off)
        yaw = None
        if yaw_corrections:
            w = np.array([n for _, n in yaw_corrections], dtype=np.float64)
            corr = float(np.sum(w * np.array([d for d, _ in yaw_corrections])) / np.sum(w))
            yaw = wrap(yaw_guess + corr)
        position = None
        if len(rows) >= 2:
            a = np.array(rows)
            if np.linalg.matrix_rank(a, tol=0.3) >= 2:
                position = np.linalg.lstsq(a, np.array(rhs), rcond=None)[0]
        return WallFix(position, yaw, dist, counts)


class PositionVelocityFilter:
    """Kalman filter of position and velocity per axis, acceleration in, position fixes out.

    State per axis ``(p, v)``; :meth:`predict` integrates a known acceleration (the IMU's
    specific force turned into NED, :meth:`ned_acceleration`, the structure of (6.23)),
    :meth:`update` fuses a position fix (laser walls, barometer height). The axes share one
    filterpy :class:`~filterpy.kalman.KalmanFilter` with state ``(p_1, v_1, p_2, v_2, ...)``.

    With ``bias_sigma`` the state of each axis is ``(p, v, b)``: the true acceleration is the
    input plus a slowly varying bias ``b`` (a random walk), which the position fixes make
    observable. A constant error of the acceleration input then biases neither the velocity
    nor the position (without it the velocity is off by ``L1 / L2`` times the input error, with
    ``L1``, ``L2`` the filter's steady position and velocity gains).

    Args:
        dt: Prediction step [s].
        n_axes: Number of axes (2 for the horizontal plane, 1 for height).
        accel_sigma: Standard deviation of the acceleration input error [m/s^2].
        position_sigma: Standard deviation of a position fix [m].
        bias_sigma: Random-walk density of the acceleration bias [m/s^2/sqrt(s)]; ``None`` (the
            default) for no bias state.
        bias_initial: Standard deviation of the bias at the first fix [m/s^2].
    """

    def __init__(
        self,
        dt: float,
        n_axes: int = 2,
        accel_sigma: float = 0.6,
        position_sigma: float = 0.03,
        bias_sigma: float | None = None,
        bias_initial: float = 0.3,
    ) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt must be positive, got {dt}")
        if n_axes < 1:
            raise ValueError(f"n_axes must be >= 1, got {n_axes}")
        if bias_sigma is not None and not (math.isfinite(bias_sigma) and bias_sigma > 0.0):
            raise ValueError(f"bias_sigma must be positive and finite or None, got {bias_sigma}")
        if not (math.isfinite(bias_initial) and bias_initial > 0.0):
            raise ValueError(f"bias_initial must be positive and finite, got {bias_initial}")
        self.dt = float(dt)
        self.n = int(n_axes)
        self.has_bias = bias_sigma is not None
        #: States per axis (2, or 3 with the bias).
        self.stride = 3 if self.has_bias else 2
        self.bias_initial = float(bias_initial)
        eye = np.eye(self.n)
        q_pv = accel_sigma**2 * np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]])
        if self.has_bias:
            f_axis = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
            b_axis = np.array([[0.5 * dt * dt], [dt], [0.0]])
            h_axis = np.array([[1.0, 0.0, 0.0]])
            q_axis = np.zeros((3, 3))
            q_axis[:2, :2] = q_pv
            q_axis[2, 2] = float(bias_sigma) ** 2 * dt  # type: ignore[arg-type]
        else:
            f_axis = np.array([[1.0, dt], [0.0, 1.0]])
            b_axis = np.array([[0.5 * dt * dt], [dt]])
            h_axis = np.array([[1.0, 0.0]])
            q_axis = q_pv
        kf = KalmanFilter(dim_x=self.stride * self.n, dim_z=self.n, dim_u=self.n)
        kf.F = np.kron(eye, f_axis)
        kf.B = np.kron(eye, b_axis)
        kf.H = np.kron(eye, h_axis)
        kf.Q = np.kron(eye, q_axis)
        kf.R = eye * position_sigma**2
        self.kf = kf
        self.initialised = False

    def _initial_covariance(self, position_variance: float) -> FloatArray:
        diag = [position_variance, 0.25] + ([self.bias_initial**2] if self.has_bias else [])
        return np.asarray(np.kron(np.eye(self.n), np.diag(diag)))

    def reset(self, position: ArrayLike | None = None) -> None:
        """Forget the state; start at ``position`` (shape ``(n_axes,)``) [m] at rest if given."""
        self.kf.x = np.zeros((self.stride * self.n, 1))
        self.kf.P = self._initial_covariance(1.0)
        self.initialised = position is not None
        if position is not None:
            p = np.asarray(position, dtype=np.float64).reshape(self.n)
            self.kf.x[0 :: self.stride, 0] = p
            self.kf.P = self._initial_covariance(0.01)

    @staticmethod
    def ned_acceleration(specific_force: ArrayLike, euler: ArrayLike) -> FloatArray:
        """NED acceleration ``R(euler) f + g e_3`` [m/s^2], shape ``(3,)`` (eq. (4.3) at the CG)."""
        e = np.asarray(euler, dtype=np.float64)
        r = euler_to_rotation(float(e[0]), float(e[1]), float(e[2]))
        return np.asarray(r @ np.asarray(specific_force, dtype=np.float64) + np.array([0.0, 0.0, GRAVITY]))

    def predict(self, acceleration: ArrayLike) -> None:
        """Propagate one ``dt`` with the acceleration [m/s^2], shape ``(n_axes,)``."""
        a = np.asarray(acceleration, dtype=np.float64).reshape(self.n, 1)
        self.kf.predict(u=a)

    def update(self, position: ArrayLike | None) -> None:
        """Fuse a position fix [m], shape ``(n_axes,)``; ``None`` when there is none this step."""
        if position is None:
            return
        p = np.asarray(position, dtype=np.float64).reshape(self.n)
        if not self.initialised:
            self.reset(p)
            return
        self.kf.update(p.reshape(self.n, 1))

    def update_projection(self, direction: ArrayLike, value: float, sigma: float | None = None) -> None:
        """Fuse one scalar fix of ``direction . p`` [m] (e.g. the distance to a single wall).

        Args:
            direction: Unit vector of the measured component, shape ``(n_axes,)``.
            value: Measured ``direction . p`` [m].
            sigma: Its standard deviation [m] (default: that of a position fix).
        """
        u = np.asarray(direction, dtype=np.float64).reshape(self.n)
        kf = self.kf
        h = np.zeros((1, self.stride * self.n))
        h[0, 0 :: self.stride] = u
        r = float(kf.R[0, 0]) if sigma is None else float(sigma) ** 2
        innovation = float(value) - float((h @ kf.x)[0, 0])
        s = float((h @ kf.P @ h.T)[0, 0]) + r
        k = (kf.P @ h.T) / s  # Kalman gain of a scalar measurement
        kf.x = kf.x + k * innovation
        i_kh = np.eye(self.stride * self.n) - k @ h
        kf.P = i_kh @ kf.P @ i_kh.T + r * (k @ k.T)  # Joseph form

    @property
    def position(self) -> FloatArray:
        """Estimated position [m], shape ``(n_axes,)``."""
        return np.asarray(self.kf.x[0 :: self.stride, 0].copy())

    @property
    def velocity(self) -> FloatArray:
        """Estimated velocity [m/s], shape ``(n_axes,)``."""
        return np.asarray(self.kf.x[1 :: self.stride, 0].copy())

    @property
    def bias(self) -> FloatArray:
        """Estimated acceleration bias (true minus input) [m/s^2], shape ``(n_axes,)`` (zeros without it)."""
        if not self.has_bias:
            return np.zeros(self.n)
        return np.asarray(self.kf.x[2 :: self.stride, 0].copy())


def baro_height(pressure: float, p0: float) -> float:
    """Height above the floor from pressure by (6.22) [m].

    Args:
        pressure: Reading [Pa].
        p0: Pressure at the floor [Pa].
    """
    return 44307.0 * (1.0 - (float(pressure) / float(p0)) ** 0.1902)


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

    def update(self, body_rates: ArrayLike, unit_roll: float, unit_pitch: float) -> tuple[float, float]:
        """One step: returns the filtered ``(roll, pitch)`` [rad].

        Args:
            body_rates: ``(p, q, r)`` [rad/s].
            unit_roll: The IMU's roll [rad].
            unit_pitch: The IMU's pitch [rad].
        """
        w = np.asarray(body_rates, dtype=np.float64)
        self.elapsed += self.dt
        if self.tilt is None:
            self.tilt = np.array([unit_roll, unit_pitch], dtype=np.float64)
            return float(self.tilt[0]), float(self.tilt[1])
        phi, theta = float(self.tilt[0]), float(self.tilt[1])
        # Roll and pitch rows of the Euler kinematics (4.2).
        dphi = w[0] + math.tan(theta) * (math.sin(phi) * w[1] + math.cos(phi) * w[2])
        dtheta = math.cos(phi) * w[1] - math.sin(phi) * w[2]
        err = np.array([wrap(unit_roll - phi), wrap(unit_pitch - theta)])
        kp = self.kp
        if self.warmup > 0.0:
            if self.elapsed <= self.warmup:
                if self._n == 0:
                    self._warm_start = np.array([unit_roll, unit_pitch], dtype=np.float64)
                self._rate_sum += np.array([dphi, dtheta])
                self._n += 1
                self.tilt = np.array([unit_roll, unit_pitch], dtype=np.float64)
                return unit_roll, unit_pitch
            if self._n:
                # Mean gyro Euler rate minus the mean true one (the unit's tilt change, right on
                # average when the vehicle holds still).
                change = (np.asarray(self.tilt) - self._warm_start) / (self._n * self.dt)
                self.bias = self._rate_sum / self._n - change
                self._n = 0
            kp = self.kp_slow
        ki = self.ki_slow if self.warmup > 0.0 else self.ki
        self.bias -= ki * err * self.dt
        self.tilt = self.tilt + self.dt * (np.array([dphi, dtheta]) - self.bias + kp * err)
        return float(self.tilt[0]), float(self.tilt[1])


@dataclass
class ScanMatch:
    """Result of :func:`match_scans`.

    Attributes:
        translation: Displacement of the vehicle between the scans, in the earlier scan's frame [m], ``(2,)``.
        information: Inverse covariance of the translation, ``sum w n n^T`` with the pair weights
            ``w`` [1/m^2], shape ``(2, 2)``.
        n_pairs: Number of matched pairs in the last iteration.
    """

    translation: FloatArray
    information: FloatArray
    n_pairs: int


def _normals(points: FloatArray, k: int = 6) -> tuple[FloatArray, FloatArray]:
    """Unit normals of a scan's points from the principal axes of ``k`` neighbours; and the planarity."""
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    _, idx = tree.query(points, k=min(k, len(points)))
    nb = points[idx]  # (n, k, 2)
    centred = nb - nb.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", centred, centred) / nb.shape[1]
    w, v = np.linalg.eigh(cov)
    normal = v[:, :, 0]
    flat = w[:, 0] / np.maximum(w[:, 1], 1e-12)
    return normal, flat


def match_scans(
    reference: ArrayLike,
    current: ArrayLike,
    rotation: float,
    guess: ArrayLike = (0.0, 0.0),
    iterations: int = 6,
    max_pair_distance: float = 0.3,
    range_accuracy: float = 0.01,
) -> ScanMatch | None:
    """Point-to-line ICP of two levelled scans for the translation, the rotation known from the gyros.

    Minimises ``sum_i (n_i . (R q_i + t - p_i))^2`` over ``t``, with ``p_i`` the nearest reference
    point of each rotated current point ``q_i`` and ``n_i`` its normal (a linear least-squares
    problem per iteration; the reflection and rotation parts of the full ICP of (6.32)-(6.51) are
    not needed when the heading change is measured). The information matrix ``sum n n^T`` tells
    which directions the geometry constrains: along a single straight wall only its normal is.

    Args:
        reference: Earlier scan, heading frame ``(x, y)`` [m], shape ``(m, 2)``.
        current: Later scan, its own heading frame, shape ``(k, 2)``.
        rotation: Heading change from the earlier to the later scan [rad].
        guess: Initial translation [m].
        iterations: ICP iterations.
        max_pair_distance: Pairs farther apart are dropped [m].
        range_accuracy: Range noise as a fraction of the range (1 %, section 3.6): each pair is
            weighted by the inverse variance of its two ranges.

    Returns:
        The match, or ``None`` with fewer than 10 pairs.
    """
    from scipy.spatial import cKDTree

    p = np.asarray(reference, dtype=np.float64)
    q = np.asarray(current, dtype=np.float64)
    if len(p) < 10 or len(q) < 10:
        return None
    normals, flat = _normals(p)
    tree = cKDTree(p)
    c, s = math.cos(rotation), math.sin(rotation)
    qr = q @ np.array([[c, -s], [s, c]]).T
    t = np.asarray(guess, dtype=np.float64).copy()
    info = np.zeros((2, 2))
    n_pairs = 0
    for _ in range(iterations):
        d, j = tree.query(qr + t, distance_upper_bound=max_pair_distance)
        ok = np.isfinite(d)
        ok[ok] &= flat[j[ok]] < 0.05  # only points on locally straight structure
        n_pairs = int(ok.sum())
        if n_pairs < 10:
            return None
        n = normals[j[ok]]
        r = np.einsum("ij,ij->i", n, qr[ok] + t - p[j[ok]])
        sigma2 = range_accuracy**2 * (np.sum(q[ok] ** 2, axis=1) + np.sum(p[j[ok]] ** 2, axis=1)) + 1e-6
        wgt = 1.0 / sigma2
        info = (n * wgt[:, None]).T @ n
        # Weighted least squares on the constrained subspace (the pseudo-inverse drops a degenerate
        # direction, such as along a single straight wall).
        w, v = np.linalg.eigh(info)
        keep = w > 1e-3 * max(float(w[-1]), 1e-12)
        g = (n * wgt[:, None]).T @ r
        dt = -(v[:, keep] @ ((v[:, keep].T @ g) / w[keep]))
        t = t + dt
        if float(np.hypot(*dt)) < 1e-4:
            break
    return ScanMatch(t, info, n_pairs)


def new_sample(info: Mapping[str, Any], key: str, last_time: float) -> tuple[bool, float]:
    """Whether ``info["sample_time"][key]`` is a sample newer than ``last_time``.

    Sensors hold their value between samples; an agent that fuses a measurement once per sample
    asks this every step.

    Args:
        info: The step's ``info`` (or a sensor-only view of it).
        key: Observation entry, e.g. ``"laser"``.
        last_time: Sample time of the last sample used [s] (``-inf`` before the first).

    Returns:
        ``(is_new, time)`` with ``time`` the sample time to remember. Without a sample time in
        ``info`` every step counts as new and ``last_time`` is kept.
    """
    times = info.get("sample_time", {})
    t = float(times.get(key, math.nan)) if isinstance(times, Mapping) else math.nan
    if math.isnan(t):
        return True, last_time
    if t > last_time + 1e-9:
        return True, t
    return False, last_time
