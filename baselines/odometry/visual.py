"""Visual odometry from sparse optical flow, thesis sections 6.1.2 (method 1) and 6.1.3 (method 2).

Both methods turn the matched features of two frames (:mod:`baselines.odometry.optical_flow`) into
the vehicle's velocity, using what the rest of the avionics know: the attitude from the IMU, and
either laser ranges (method 1, forward camera) or the height above a flat floor (method 2,
downward camera).

Frames and conventions (those of ``uav_envs``)
    * World: North-East-Down (NED). Body: forward-right-down (FRD). Attitude: roll, pitch, yaw
      of eq. (4.1); ``R_nb(phi, theta, psi)`` maps body vectors to NED
      (:func:`uav_envs.frames.euler_to_rotation`) and ``R_bn = R_nb^T``.
    * Camera: the optical frame, ``x`` to the image right, ``y`` to the image bottom, ``z`` along
      the optical axis; a point ``(X, Y, Z)`` is seen at pixel ``u = f_x X / Z + c_x``,
      ``v = f_y Y / Z + c_y`` (6.6)-(6.7). :class:`CameraGeometry` holds the intrinsics ``K``, the
      camera-to-body rotation ``M`` (columns: the optical axes in FRD) and the camera centre on the
      body ``r`` (FRD) [m]; its defaults are those of :mod:`uav_envs.sensors.camera` (the
      ``"down"`` and ``"forward"`` mounts, 320 x 240 at 60 deg horizontal field of view).
    * The two frames of a pair are "1" (previous, time ``t1``) and "2" (current, ``t2``).
      Velocities are averages over ``[t1, t2]`` of the vehicle's centre of gravity: the camera's
      displacement less the lever-arm term ``(R_nb(t2) - R_nb(t1)) r``; the body-frame velocity is
      resolved in the body axes at ``t2``.

Method 2, downward camera (section 6.1.3)
    Floor points seen in both frames obey ``P2 = R P1 + T`` with the plane ``N^T P1 = d``, so
    normalised image points are related by the homography (6.18) ``H = R + T N^T / d``. ``R`` is
    the inter-frame rotation (6.20) ``R_bn(t2) R_nb(t1)``, ``N`` the floor normal in frame 1
    (6.19), which is the third row of ``R_bn(t1)``, and ``d`` the camera's height above the floor;
    here all three are resolved in the camera frame (``M^T R M``, ``M^T N``). With ``H`` estimated
    from the matches, (6.21) ``T = d (H - R) N`` (because ``N^T N = 1``). ``T`` is the translation
    of point coordinates, that is minus the camera's displacement, in camera frame 2: the camera
    moved by ``-R_nb(t2) M T`` in NED. ``cv2.findHomography`` (RANSAC) returns ``H`` up to scale;
    it is normalised to the true scale by its middle singular value, which is 1 for every
    ``R + T N^T / d`` with ``|N| = 1`` (Ma, Soatto, Kosecka and Sastry, *An Invitation to 3-D
    Vision*, lemma 5.18), and its sign by the positive depths of the matches. With
    ``solver="translation"`` the three components of ``T`` are instead solved linearly from
    ``x2 x (R + T N^T / d) x1 = 0`` over the RANSAC inliers, with ``R``, ``N`` and ``d`` held at
    their known values (three unknowns instead of eight).

Method 1, forward camera (section 6.1.2)
    The rotation between the frames is taken out of the flow first: each previous point ``x1`` is
    moved to where the rotation alone would put it, ``x1' = pi(R x1)``. This is (6.12)-(6.13) with
    the rotational flow computed exactly from the IMU attitudes instead of to first order from the
    rates; for the record, the thesis's (6.11) has the signs of all rotational terms of ``v_y``
    reversed (differentiating (6.7) with (6.10) gives ``+omega_x f - omega_z x - omega_y x y / f +
    omega_x y^2 / f``), which the exact form avoids. What remains, ``V = x2 - x1'``, is the flow of
    a pure translation ``T`` (the camera's displacement in camera frame 2), and for normalised
    coordinates (``f = 1``) it satisfies (6.14) exactly, ``T_z x - T_x - Z V_x = 0`` and
    ``T_z y - T_y - Z V_y = 0``, with ``(x, y) = x1'`` and ``Z`` the point's depth in frame 2.
    Eliminating ``Z`` gives one row of (6.16) per feature, ``[-V_y, V_x, x V_y - y V_x] T = 0``,
    whose null space (the last right singular vector of the stacked rows) is the direction ``t`` of
    (6.17). The scale ``k`` comes from the features whose depth the laser knows (Fig. 6.6): the
    beam end points are projected into image 2, each feature takes the depth of the nearest
    projected beam within :attr:`ForwardVOConfig.depth_gate` pixels, and ``k`` is the least-squares
    solution of (6.14) with ``T = k t`` over those features. Rows whose residual is far above the
    median are dropped once and the fit repeated (the flow has occasional outliers).

    With fewer than :attr:`ForwardVOConfig.min_depth_features` features of known depth the scale
    is unknown: the result has ``scaled = False``, the unit direction ``t`` (the sign of which is
    then arbitrary) and NaN velocities, so that a filter skips the update
    (:meth:`baselines.estimation.kalman.NedKalmanFilter.update_velocity` takes ``None``).

All functions are pure numpy/OpenCV/scipy; no image or sensor is read here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from uav_envs.frames import FloatArray, euler_to_rotation


class VisualOdometryError(ValueError):
    """Input a visual-odometry method cannot use."""


#: Camera-to-body rotations of the simulator's named camera mounts (columns: optical x, y, z in
#: FRD), the same as ``uav_envs.sensors.camera.MOUNT_ROTATIONS`` (a test checks it); repeated
#: here so that this module does not import the renderer.
MOUNT_ROTATIONS: dict[str, FloatArray] = {
    "down": np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    "forward": np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
}

#: The simulator's default camera position on the body, FRD [m] (``uav_envs.sensors.camera``).
DEFAULT_OFFSET: tuple[float, float, float] = (0.10, 0.0, 0.05)


def _vec3(value: ArrayLike, what: str) -> FloatArray:
    v = np.asarray(value, dtype=np.float64).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise VisualOdometryError(f"{what} must be 3 finite numbers, got {value!r}")
    return v


def _points(value: ArrayLike, what: str) -> FloatArray:
    p = np.asarray(value, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise VisualOdometryError(f"{what} must have shape (n, 2), got {p.shape}")
    return p


def pinhole_matrix(width: int, height: int, hfov: float) -> FloatArray:
    """Camera matrix ``K`` of square pixels and a centred principal point.

    As ``uav_envs.sensors.camera.CameraIntrinsics.from_fov``: ``f = W / (2 tan(hfov / 2))``,
    ``c = ((W - 1) / 2, (H - 1) / 2)``.

    Args:
        width: Image width [px].
        height: Image height [px].
        hfov: Horizontal field of view [rad].

    Returns:
        ``K``, shape ``(3, 3)``.
    """
    f = 0.5 * width / math.tan(0.5 * hfov)
    return np.array([[f, 0.0, 0.5 * (width - 1)], [0.0, f, 0.5 * (height - 1)], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class CameraGeometry:
    """Intrinsics and mounting of a camera on the body.

    Attributes:
        K: Camera matrix ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` [px], shape ``(3, 3)``.
        rotation: Camera-to-body rotation ``M`` (optical frame to FRD), shape ``(3, 3)``.
        offset: Camera centre on the body ``r``, FRD [m], shape ``(3,)``.
        width: Image width [px] (for the field-of-view test of laser points).
        height: Image height [px].
    """

    K: FloatArray = field(default_factory=lambda: pinhole_matrix(320, 240, math.radians(60.0)))
    rotation: FloatArray = field(default_factory=lambda: MOUNT_ROTATIONS["down"].copy())
    offset: FloatArray = field(default_factory=lambda: np.array(DEFAULT_OFFSET))
    width: int = 320
    height: int = 240

    def __post_init__(self) -> None:
        k = np.array(self.K, dtype=np.float64)
        m = np.array(self.rotation, dtype=np.float64)
        if k.shape != (3, 3) or not np.all(np.isfinite(k)) or k[0, 0] <= 0 or k[1, 1] <= 0:
            raise VisualOdometryError(f"CameraGeometry: K must be a 3x3 camera matrix, got {self.K!r}")
        if m.shape != (3, 3) or not np.allclose(m @ m.T, np.eye(3), atol=1e-9) or np.linalg.det(m) < 0:
            raise VisualOdometryError("CameraGeometry: rotation must be a proper 3x3 rotation")
        object.__setattr__(self, "K", k)
        object.__setattr__(self, "rotation", m)
        object.__setattr__(self, "offset", _vec3(self.offset, "CameraGeometry: offset"))

    @staticmethod
    def named(
        mount: Literal["down", "forward"] = "down",
        width: int = 320,
        height: int = 240,
        hfov_deg: float = 60.0,
        offset: ArrayLike = DEFAULT_OFFSET,
    ) -> CameraGeometry:
        """The geometry of the simulator's camera on a named mount (the FireFly preset by default).

        Args:
            mount: ``"down"`` or ``"forward"``.
            width: Image width [px].
            height: Image height [px].
            hfov_deg: Horizontal field of view [deg].
            offset: Camera centre on the body, FRD [m], shape ``(3,)``.
        """
        if mount not in MOUNT_ROTATIONS:
            raise VisualOdometryError(
                f"CameraGeometry: unknown mount {mount!r}; known: {sorted(MOUNT_ROTATIONS)}"
            )
        k = pinhole_matrix(width, height, math.radians(hfov_deg))
        return CameraGeometry(k, MOUNT_ROTATIONS[mount].copy(), np.asarray(offset, float), width, height)

    def normalise(self, uv: ArrayLike) -> FloatArray:
        """Normalised image coordinates ``((u - cx) / fx, (v - cy) / fy)``, shape ``(n, 2)``."""
        p = _points(uv, "pixel points")
        k = self.K
        return np.column_stack([(p[:, 0] - k[0, 2]) / k[0, 0], (p[:, 1] - k[1, 2]) / k[1, 1]])

    def pixels(self, xy: FloatArray) -> FloatArray:
        """Inverse of :meth:`normalise`, shape ``(n, 2)`` [px]."""
        k = self.K
        return np.column_stack([xy[:, 0] * k[0, 0] + k[0, 2], xy[:, 1] * k[1, 1] + k[1, 2]])


def attitude_rotation(euler: ArrayLike) -> FloatArray:
    """Body-to-NED rotation ``R_nb`` of eq. (4.1) from ``(roll, pitch, yaw)`` [rad], shape ``(3, 3)``."""
    e = _vec3(euler, "attitude (roll, pitch, yaw)")
    return euler_to_rotation(float(e[0]), float(e[1]), float(e[2]))


def inter_frame_rotation(euler1: ArrayLike, euler2: ArrayLike) -> FloatArray:
    """Rotation of body-1 coordinates into body-2 coordinates, eq. (6.20): ``R_bn(t2) R_nb(t1)``.

    Args:
        euler1: ``(roll, pitch, yaw)`` at ``t1`` [rad].
        euler2: ``(roll, pitch, yaw)`` at ``t2`` [rad].

    Returns:
        ``R``, shape ``(3, 3)``, with ``p_b2 = R p_b1`` for a direction fixed in the world.
    """
    return attitude_rotation(euler2).T @ attitude_rotation(euler1)


def floor_normal(roll: float, pitch: float) -> FloatArray:
    """Unit normal of a level floor, pointing down, in the body frame, eq. (6.19).

    Args:
        roll: phi [rad].
        pitch: theta [rad].

    Returns:
        ``(-sin(theta), sin(phi) cos(theta), cos(phi) cos(theta))``, shape ``(3,)``.
    """
    return np.array([-math.sin(pitch), math.sin(roll) * math.cos(pitch), math.cos(roll) * math.cos(pitch)])


def plane_homography(
    rotation: ArrayLike, translation: ArrayLike, normal: ArrayLike, distance: float
) -> FloatArray:
    """Homography of a plane between two views, eq. (6.18): ``H = R + T N^T / d``.

    Args:
        rotation: ``R``, frame 1 to frame 2, shape ``(3, 3)``.
        translation: ``T`` with ``P2 = R P1 + T`` [m], shape ``(3,)``.
        normal: Unit plane normal in frame 1, shape ``(3,)``.
        distance: ``d``, distance of camera 1 from the plane along ``N`` [m], > 0.

    Returns:
        ``H`` on normalised image coordinates, shape ``(3, 3)``.
    """
    r = np.asarray(rotation, dtype=np.float64)
    return r + np.outer(_vec3(translation, "T"), _vec3(normal, "N")) / float(distance)


def translation_from_homography(
    homography: ArrayLike, rotation: ArrayLike, normal: ArrayLike, distance: float
) -> FloatArray:
    """Eq. (6.21): ``T = d (H - R) N`` for a homography of the true scale.

    Args:
        homography: ``H`` (6.18) on normalised coordinates, shape ``(3, 3)``.
        rotation: ``R`` of (6.20), shape ``(3, 3)``.
        normal: Unit plane normal ``N`` in frame 1, shape ``(3,)``.
        distance: ``d`` [m].

    Returns:
        ``T`` [m], shape ``(3,)``.
    """
    h = np.asarray(homography, dtype=np.float64)
    r = np.asarray(rotation, dtype=np.float64)
    return float(distance) * (h - r) @ _vec3(normal, "N")


def normalise_homography(homography: ArrayLike, x1: FloatArray, x2: FloatArray) -> FloatArray:
    """Scale an up-to-scale plane homography to ``R + T N^T / d`` (middle singular value 1).

    Args:
        homography: Estimated ``H`` on normalised coordinates, shape ``(3, 3)``.
        x1: Normalised points in frame 1, shape ``(n, 2)``.
        x2: The matching points in frame 2, shape ``(n, 2)``.

    Returns:
        ``H / sigma_2``, its sign chosen so that the matches have positive depth
        (``x2^T H x1 > 0`` on the whole).
    """
    h = np.asarray(homography, dtype=np.float64)
    s = np.linalg.svd(h, compute_uv=False)
    h = h / s[1]
    ones = np.ones((x1.shape[0], 1))
    p1 = np.hstack([x1, ones])
    p2 = np.hstack([x2, ones])
    if np.sum(np.einsum("ij,ij->i", p2, p1 @ h.T)) < 0.0:
        h = -h
    return h


@dataclass(frozen=True)
class DownwardVOConfig:
    """Settings of method 2.

    Attributes:
        camera: Intrinsics and mount (default: the simulator's downward camera).
        ransac_threshold: RANSAC reprojection threshold of ``cv2.findHomography`` [px].
        min_inliers: Fewest homography inliers for a valid estimate.
        solver: ``"homography"``: (6.21) on the full RANSAC homography (the thesis);
            ``"translation"``: the three components of ``T`` by linear least squares on the
            inliers, ``R``, ``N``, ``d`` known.
    """

    camera: CameraGeometry = field(default_factory=lambda: CameraGeometry.named("down"))
    ransac_threshold: float = 1.0
    min_inliers: int = 8
    solver: Literal["homography", "translation"] = "homography"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ransac_threshold) and self.ransac_threshold > 0.0):
            raise VisualOdometryError(
                f"DownwardVOConfig: ransac_threshold must be > 0, got {self.ransac_threshold}"
            )
        if self.min_inliers < 4:
            raise VisualOdometryError(f"DownwardVOConfig: min_inliers must be >= 4, got {self.min_inliers}")
        if self.solver not in ("homography", "translation"):
            raise VisualOdometryError(
                f"DownwardVOConfig: solver must be 'homography' or 'translation', got {self.solver!r}"
            )


@dataclass(frozen=True)
class VOResult:
    """One frame pair's visual-odometry estimate.

    Attributes:
        valid: Whether a velocity was estimated (enough matches, and for method 1 the scale).
        velocity_ned: Mean velocity of the CG over the pair, NED [m/s], shape ``(3,)``; NaN when
            not valid.
        velocity_body: The same in the body axes at ``t2`` (FRD) [m/s], shape ``(3,)``.
        translation: ``T`` in camera frame 2 [m], shape ``(3,)``: for method 2 the translation of
            (6.18)/(6.21) (minus the camera displacement), for method 1 the camera displacement
            ``k t`` of (6.17); NaN when unknown.
        inliers: Which of the given matches were used, shape ``(n,)``, bool.
        direction: Method 1: the unit direction ``t`` of (6.17) (camera frame 2); method 2: ``T``
            normalised. NaN when unknown.
        scaled: Method 1: whether enough features had laser depth for the scale ``k``.
        n_depth: Method 1: features with a laser depth.
        homography: Method 2: ``H`` of (6.18) at the true scale, shape ``(3, 3)``; ``None`` otherwise.
    """

    valid: bool
    velocity_ned: FloatArray
    velocity_body: FloatArray
    translation: FloatArray
    inliers: np.ndarray
    direction: FloatArray
    scaled: bool = True
    n_depth: int = 0
    homography: FloatArray | None = None


def _nan3() -> FloatArray:
    return np.full(3, np.nan)


def _invalid(n: int, **kw: object) -> VOResult:
    base: dict[str, object] = {
        "valid": False,
        "velocity_ned": _nan3(),
        "velocity_body": _nan3(),
        "translation": _nan3(),
        "inliers": np.zeros(n, bool),
        "direction": _nan3(),
    }
    base.update(kw)
    return VOResult(**base)  # type: ignore[arg-type]


def _check_pair(prev: ArrayLike, cur: ArrayLike, dt: float) -> tuple[FloatArray, FloatArray, float]:
    p = _points(prev, "prev points")
    c = _points(cur, "cur points")
    if p.shape != c.shape:
        raise VisualOdometryError(f"prev and cur points differ in shape: {p.shape} and {c.shape}")
    dt = float(dt)
    if not (math.isfinite(dt) and dt > 0.0):
        raise VisualOdometryError(f"dt must be finite and > 0, got {dt}")
    return p, c, dt


def _cg_velocity(
    camera_displacement_ned: FloatArray, r1: FloatArray, r2: FloatArray, offset: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray]:
    # CG displacement = camera displacement less the lever-arm change (R_nb2 - R_nb1) r.
    v_ned = (camera_displacement_ned - (r2 - r1) @ offset) / dt
    return v_ned, r2.T @ v_ned


class DownwardVisualOdometry:
    """Method 2 (section 6.1.3): velocity from the floor homography with ``R``, ``N``, ``d`` known.

    Args:
        config: Camera and estimator settings.
    """

    def __init__(self, config: DownwardVOConfig | None = None) -> None:
        self.config = config if config is not None else DownwardVOConfig()

    def camera_height(self, height: float, euler1: ArrayLike) -> float:
        """Height of the camera centre above the floor at ``t1`` [m], from the CG height [m]."""
        r1 = attitude_rotation(euler1)
        return float(height) - float((r1 @ self.config.camera.offset)[2])

    def estimate(
        self, prev: ArrayLike, cur: ArrayLike, euler1: ArrayLike, euler2: ArrayLike, height: float, dt: float
    ) -> VOResult:
        """Velocity from one frame pair.

        Args:
            prev: Matched pixels in frame 1 ``(u, v)`` [px], shape ``(n, 2)``.
            cur: The same features in frame 2 [px], shape ``(n, 2)``.
            euler1: Attitude ``(roll, pitch, yaw)`` at ``t1`` (IMU) [rad].
            euler2: Attitude at ``t2`` [rad].
            height: Height of the CG above the floor at ``t1`` (barometer (6.22) or height laser),
                > 0 [m].
            dt: ``t2 - t1`` [s], > 0.

        Returns:
            The estimate; ``valid`` is False with fewer than ``min_inliers`` RANSAC inliers.

        Raises:
            VisualOdometryError: For points of the wrong shape, a non-positive ``dt`` or camera
                height.
        """
        p, c, dt = _check_pair(prev, cur, dt)
        cfg = self.config
        cam = cfg.camera
        n = p.shape[0]
        d = self.camera_height(height, euler1)
        if not (math.isfinite(d) and d > 0.0):
            raise VisualOdometryError(f"DownwardVisualOdometry: camera height must be > 0, got {d} m")
        if n < cfg.min_inliers:
            return _invalid(n)
        r1 = attitude_rotation(euler1)
        r2 = attitude_rotation(euler2)
        m = cam.rotation
        r_cam = m.T @ (r2.T @ r1) @ m  # (6.20) in the camera frame
        n_cam = m.T @ (r1.T[:, 2])  # (6.19) in the camera frame: R_bn(t1) e_3
        x1 = cam.normalise(p)
        x2 = cam.normalise(c)
        thr = cfg.ransac_threshold / float(cam.K[0, 0])
        h_est, mask = cv2.findHomography(x1, x2, cv2.RANSAC, thr)
        if h_est is None or mask is None:
            return _invalid(n)
        inl = mask.ravel().astype(bool)
        if int(inl.sum()) < cfg.min_inliers:
            return _invalid(n, inliers=inl)
        if cfg.solver == "homography":
            h = normalise_homography(h_est, x1[inl], x2[inl])
            t = translation_from_homography(h, r_cam, n_cam, d)  # (6.21)
        else:
            t = self._solve_translation(x1[inl], x2[inl], r_cam, n_cam, d)
            h = plane_homography(r_cam, t, n_cam, d)
        disp_ned = -(r2 @ m) @ t
        v_ned, v_body = _cg_velocity(disp_ned, r1, r2, cam.offset, dt)
        norm = float(np.linalg.norm(t))
        direction = t / norm if norm > 0.0 else _nan3()
        return VOResult(True, v_ned, v_body, t, inl, direction, homography=h)

    @staticmethod
    def _solve_translation(
        x1: FloatArray, x2: FloatArray, r: FloatArray, n: FloatArray, d: float
    ) -> FloatArray:
        # x2 ~ (R + T N^T / d) x1  =>  [x2]_x T (N^T x1 / d) = -[x2]_x R x1, two independent rows each.
        ones = np.ones((x1.shape[0], 1))
        p1 = np.hstack([x1, ones])
        p2 = np.hstack([x2, ones])
        s = (p1 @ n) / d
        rp = p1 @ r.T
        # [x2]_x rows 1 and 2 for x2 = (a, b, 1): (0, -1, b) and (1, 0, -a).
        a, b = p2[:, 0], p2[:, 1]
        zeros = np.zeros_like(a)
        row1 = np.column_stack([zeros, -np.ones_like(a), b]) * s[:, None]
        row2 = np.column_stack([np.ones_like(a), zeros, -a]) * s[:, None]
        rhs1 = -(-rp[:, 1] + b * rp[:, 2])
        rhs2 = -(rp[:, 0] - a * rp[:, 2])
        a_mat = np.vstack([row1, row2])
        rhs = np.concatenate([rhs1, rhs2])
        sol, *_ = np.linalg.lstsq(a_mat, rhs, rcond=None)
        return np.asarray(sol, dtype=np.float64)


@dataclass(frozen=True)
class ForwardVOConfig:
    """Settings of method 1.

    Attributes:
        camera: Intrinsics and mount (default: the simulator's forward camera).
        depth_gate: Largest pixel distance between a feature (in frame 2) and the projected laser
            point whose depth it takes [px].
        min_features: Fewest features for the direction (6.16).
        min_depth_features: Fewest features with a laser depth for the scale ``k``.
        outlier_factor: Rows with a residual above this many times the median are dropped before
            the second fit.
    """

    camera: CameraGeometry = field(default_factory=lambda: CameraGeometry.named("forward"))
    depth_gate: float = 3.0
    min_features: int = 8
    min_depth_features: int = 3
    outlier_factor: float = 4.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.depth_gate) and self.depth_gate > 0.0):
            raise VisualOdometryError(f"ForwardVOConfig: depth_gate must be > 0, got {self.depth_gate}")
        if self.min_features < 3 or self.min_depth_features < 1:
            raise VisualOdometryError("ForwardVOConfig: need min_features >= 3 and min_depth_features >= 1")
        if not self.outlier_factor > 1.0:
            raise VisualOdometryError(
                f"ForwardVOConfig: outlier_factor must be > 1, got {self.outlier_factor}"
            )


def derotate(x1: FloatArray, rotation: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """Where a rotation alone would move normalised points: ``pi(R [x, y, 1])``.

    Args:
        x1: Normalised points in frame 1, shape ``(n, 2)``.
        rotation: Camera-1 to camera-2 rotation, shape ``(3, 3)``.

    Returns:
        The points in frame 2, shape ``(n, 2)``, and which of them stay in front, shape ``(n,)``.
    """
    p = np.hstack([x1, np.ones((x1.shape[0], 1))]) @ rotation.T
    ok = p[:, 2] > 1e-6
    z = np.where(ok, p[:, 2], 1.0)
    return p[:, :2] / z[:, None], ok


def null_space_direction(x: FloatArray, flow: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Direction of translation from derotated flow, eqs. (6.15)-(6.17).

    Args:
        x: Derotated normalised positions ``(x, y)`` (f = 1), shape ``(n, 2)``.
        flow: Translational flow ``(V_x, V_y)`` in normalised units, shape ``(n, 2)``.

    Returns:
        The unit vector ``t`` spanning the null space of (6.16), shape ``(3,)`` (sign arbitrary),
        and each row's residual ``|A_i t|``, shape ``(n,)``.
    """
    vx, vy = flow[:, 0], flow[:, 1]
    a = np.column_stack([-vy, vx, x[:, 0] * vy - x[:, 1] * vx])  # (6.16) with f = 1
    _, _, vt = np.linalg.svd(a, full_matrices=False)
    t = vt[-1]
    return t, np.abs(a @ t)


def least_squares_scale(
    t: FloatArray, x: FloatArray, flow: FloatArray, depth: FloatArray
) -> tuple[float, FloatArray]:
    """Scale ``k`` of (6.17) from features of known depth, by least squares on (6.14).

    Args:
        t: Unit direction, shape ``(3,)``.
        x: Derotated normalised positions, shape ``(m, 2)``.
        flow: Their translational flow, shape ``(m, 2)``.
        depth: Their depth ``Z`` in frame 2 [m], shape ``(m,)``.

    Returns:
        ``k`` [m] and each feature's residual norm [m], shape ``(m,)``.
    """
    # k (t_z x - t_x) = Z V_x and k (t_z y - t_y) = Z V_y
    a = np.column_stack([t[2] * x[:, 0] - t[0], t[2] * x[:, 1] - t[1]])
    b = depth[:, None] * flow
    den = float(np.sum(a * a))
    k = float(np.sum(a * b)) / den if den > 0.0 else 0.0
    return k, np.linalg.norm(k * a - b, axis=1)


class ForwardVisualOdometry:
    """Method 1 (section 6.1.2): direction from the flow's null space, scale from laser depths.

    Args:
        config: Camera and estimator settings.
    """

    def __init__(self, config: ForwardVOConfig | None = None) -> None:
        self.config = config if config is not None else ForwardVOConfig()

    def project_beams(self, beam_points_body: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Laser end points in the camera image (Fig. 6.6).

        Args:
            beam_points_body: Beam end points at ``t2`` in the body frame, FRD [m], shape ``(m, 3)``.

        Returns:
            Pixel positions ``(u, v)`` [px], shape ``(k, 2)``, and depths ``Z`` [m], shape ``(k,)``,
            of the points in front of the camera and inside the image.
        """
        b = np.asarray(beam_points_body, dtype=np.float64)
        if b.ndim != 2 or b.shape[1] != 3:
            raise VisualOdometryError(f"beam points must have shape (m, 3), got {b.shape}")
        cam = self.config.camera
        pc = (b - cam.offset) @ cam.rotation  # M^T (p_b - r), row-wise
        front = pc[:, 2] > 1e-3
        pc = pc[front & np.all(np.isfinite(pc), axis=1)]
        uv = cam.pixels(pc[:, :2] / pc[:, 2:3])
        inside = (
            (uv[:, 0] >= -0.5)
            & (uv[:, 0] <= cam.width - 0.5)
            & (uv[:, 1] >= -0.5)
            & (uv[:, 1] <= cam.height - 0.5)
        )
        return uv[inside], pc[inside, 2]

    def feature_depths(self, cur: FloatArray, beam_points_body: ArrayLike | None) -> FloatArray:
        """Depth of each feature from the nearest projected beam within the pixel gate.

        Args:
            cur: Feature pixels in frame 2 [px], shape ``(n, 2)``.
            beam_points_body: Beam end points in the body frame at ``t2`` [m], shape ``(m, 3)``,
                or ``None``.

        Returns:
            Depths [m], shape ``(n,)``; NaN for features without a beam within the gate.
        """
        depth = np.full(cur.shape[0], np.nan)
        if beam_points_body is None or cur.shape[0] == 0:
            return depth
        uv, z = self.project_beams(beam_points_body)
        if uv.shape[0] == 0:
            return depth
        dist, idx = cKDTree(uv).query(cur, k=1, distance_upper_bound=self.config.depth_gate)
        hit = np.isfinite(dist)
        depth[hit] = z[idx[hit]]
        return depth

    def estimate(
        self,
        prev: ArrayLike,
        cur: ArrayLike,
        euler1: ArrayLike,
        euler2: ArrayLike,
        dt: float,
        beam_points_body: ArrayLike | None = None,
    ) -> VOResult:
        """Velocity from one frame pair and the laser scan at ``t2``.

        Args:
            prev: Matched pixels in frame 1 ``(u, v)`` [px], shape ``(n, 2)``.
            cur: The same features in frame 2 [px], shape ``(n, 2)``.
            euler1: Attitude ``(roll, pitch, yaw)`` at ``t1`` (IMU) [rad].
            euler2: Attitude at ``t2`` [rad].
            dt: ``t2 - t1`` [s], > 0.
            beam_points_body: Laser beam end points at ``t2``, body frame FRD [m], shape ``(m, 3)``
                (only returns, no "no return" beams); ``None`` for no scan.

        Returns:
            The estimate. With fewer than ``min_features`` matches: ``valid = False`` and no
            direction. With fewer than ``min_depth_features`` features of laser depth: ``valid =
            False``, ``scaled = False``, the unit ``direction`` set (arbitrary sign) and NaN
            velocities and translation.
        """
        p, c, dt = _check_pair(prev, cur, dt)
        cfg = self.config
        cam = cfg.camera
        n = p.shape[0]
        r1 = attitude_rotation(euler1)
        r2 = attitude_rotation(euler2)
        m = cam.rotation
        r_cam = m.T @ (r2.T @ r1) @ m
        xr, front = derotate(cam.normalise(p), r_cam)  # (6.12)-(6.13), exact
        x2 = cam.normalise(c)
        flow = x2 - xr
        use = front.copy()
        if int(use.sum()) < cfg.min_features:
            return _invalid(n, scaled=False)
        t, res = null_space_direction(xr[use], flow[use])
        med = float(np.median(res))
        if med > 0.0:
            keep = res <= cfg.outlier_factor * med + 1e-12
            if int(keep.sum()) >= cfg.min_features:
                idx = np.flatnonzero(use)
                use[idx[~keep]] = False
                t, _ = null_space_direction(xr[use], flow[use])
        depth = self.feature_depths(c, beam_points_body)
        with_depth = use & np.isfinite(depth)
        n_depth = int(with_depth.sum())
        if n_depth < cfg.min_depth_features:
            return _invalid(n, inliers=use, direction=t, scaled=False, n_depth=n_depth)
        k, res_k = least_squares_scale(t, xr[with_depth], flow[with_depth], depth[with_depth])
        med_k = float(np.median(res_k))
        if med_k > 0.0:
            keep_k = res_k <= cfg.outlier_factor * med_k + 1e-12
            if int(keep_k.sum()) >= cfg.min_depth_features:
                idx = np.flatnonzero(with_depth)
                with_depth[idx[~keep_k]] = False
                k, _ = least_squares_scale(t, xr[with_depth], flow[with_depth], depth[with_depth])
        translation = k * t  # camera displacement in camera frame 2, (6.17)
        disp_ned = (r2 @ m) @ translation
        v_ned, v_body = _cg_velocity(disp_ned, r1, r2, cam.offset, dt)
        return VOResult(True, v_ned, v_body, translation, use, t, scaled=True, n_depth=int(with_depth.sum()))
