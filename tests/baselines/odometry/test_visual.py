"""Visual odometry methods 1 and 2 (sections 6.1.2-6.1.3) on synthetic views with known motion.

The views are made with the simulator's own camera model (``uav_envs.sensors.camera.Camera.project``),
not with the equations under test: method 2 sees a textured floor warped into each view by the
perspective map of four projected floor corners, method 1 sees 3-D points projected into each view.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from baselines.odometry.optical_flow import OpticalFlowTracker
from baselines.odometry.visual import (
    DEFAULT_OFFSET,
    MOUNT_ROTATIONS,
    CameraGeometry,
    DownwardVisualOdometry,
    DownwardVOConfig,
    ForwardVisualOdometry,
    VisualOdometryError,
    floor_normal,
    inter_frame_rotation,
    normalise_homography,
    plane_homography,
    translation_from_homography,
)
from uav_envs.frames import euler_to_rotation
from uav_envs.sensors import camera as sim_camera
from uav_envs.state import VehicleState

DT = 0.1


def state(position: np.ndarray, euler: tuple[float, float, float]) -> VehicleState:
    return VehicleState.from_euler(position=position, euler=euler)


def test_geometry_matches_the_simulator_camera() -> None:
    for mount in ("down", "forward"):
        np.testing.assert_array_equal(MOUNT_ROTATIONS[mount], sim_camera.MOUNT_ROTATIONS[mount])
        cam = sim_camera.Camera("FireFly", mount=mount)
        geo = CameraGeometry.named(mount)
        np.testing.assert_allclose(geo.K, cam.intrinsics.matrix, rtol=1e-12)
        assert (geo.width, geo.height) == (cam.width, cam.height)
    assert DEFAULT_OFFSET == sim_camera.DEFAULT_OFFSET


def test_floor_normal_and_inter_frame_rotation() -> None:
    roll, pitch, yaw = 0.2, -0.3, 1.1
    r_nb = euler_to_rotation(roll, pitch, yaw)
    # (6.19) is NED "down" in the body frame.
    np.testing.assert_allclose(floor_normal(roll, pitch), r_nb.T @ np.array([0.0, 0.0, 1.0]), atol=1e-12)
    e1, e2 = (0.1, 0.05, 0.3), (0.12, 0.02, 0.5)
    r = inter_frame_rotation(e1, e2)  # (6.20)
    d_ned = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(
        r @ (euler_to_rotation(*e1).T @ d_ned), euler_to_rotation(*e2).T @ d_ned, atol=1e-12
    )


def test_homography_round_trip_and_scale() -> None:
    rng = np.random.default_rng(5)
    r = cv2.Rodrigues(np.array([0.03, -0.02, 0.05]))[0]
    t = np.array([0.05, -0.02, 0.01])
    n = np.array([0.1, -0.05, 1.0])
    n /= np.linalg.norm(n)
    d = 1.4
    h = plane_homography(r, t, n, d)  # (6.18)
    np.testing.assert_allclose(translation_from_homography(h, r, n, d), t, atol=1e-12)  # (6.21)
    # Points on the plane in front of both cameras, and the homography known up to scale only.
    x1 = rng.uniform(-0.4, 0.4, (30, 2))
    p1 = np.column_stack([x1, np.ones(30)])
    p1 *= (d / (p1 @ n))[:, None]
    p2 = p1 @ r.T + t
    x2 = p2[:, :2] / p2[:, 2:]
    np.testing.assert_allclose(normalise_homography(-3.7 * h, x1, x2), h, atol=1e-12)


class FloorScene:
    """A textured floor (z = 0) and the simulator's downward camera above it."""

    SCALE = 400.0  # texture pixels per metre
    SIZE = 1400
    ORIGIN = (-1.75, -1.75)  # NED north, east of texture pixel (0, 0) [m]

    def __init__(self, seed: int = 1) -> None:
        rng = np.random.default_rng(seed)
        noise = rng.uniform(0.0, 255.0, (self.SIZE, self.SIZE)).astype(np.float32)
        tex = sum(s * cv2.GaussianBlur(noise, (0, 0), s) for s in (3.0, 6.0, 12.0))
        self.texture = cv2.normalize(tex, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
        self.camera = sim_camera.Camera("FireFly", mount="down")

    def render(self, position: np.ndarray, euler: tuple[float, float, float]) -> np.ndarray:
        corners = np.array(
            [[0, 0], [self.SIZE - 1, 0], [self.SIZE - 1, self.SIZE - 1], [0, self.SIZE - 1]], float
        )
        # texture column -> east, row -> north
        ned = np.column_stack(
            [
                self.ORIGIN[0] + corners[:, 1] / self.SCALE,
                self.ORIGIN[1] + corners[:, 0] / self.SCALE,
                np.zeros(4),
            ]
        )
        uv = self.camera.project(ned, state(position, euler))
        g = cv2.getPerspectiveTransform(corners.astype(np.float32), uv.astype(np.float32))
        return cv2.warpPerspective(
            self.texture, g, (self.camera.width, self.camera.height), flags=cv2.INTER_LINEAR
        )


@pytest.fixture(scope="module")
def floor() -> FloorScene:
    return FloorScene()


MOTIONS = [
    # height [m], NED velocity [m/s], attitude at t1 and t2 [rad]
    (1.5, (0.5, -0.3, 0.1), (0.02, -0.03, 0.3), (0.03, -0.015, 0.32)),
    (1.0, (-0.2, 0.4, 0.0), (-0.05, 0.04, -1.2), (-0.04, 0.05, -1.19)),
    (2.0, (0.8, 0.1, -0.2), (0.0, -0.08, 2.0), (0.01, -0.07, 2.02)),
]


@pytest.mark.parametrize("solver", ["homography", "translation"])
@pytest.mark.parametrize(("height", "velocity", "e1", "e2"), MOTIONS)
def test_method2_recovers_translation_on_a_rendered_floor(
    floor: FloorScene,
    solver: str,
    height: float,
    velocity: tuple[float, float, float],
    e1: tuple[float, float, float],
    e2: tuple[float, float, float],
) -> None:
    v = np.array(velocity)
    p1 = np.array([0.1, -0.2, -height])
    p2 = p1 + v * DT
    tracker = OpticalFlowTracker()
    tracker.track(floor.render(p1, e1), 0.0)
    m = tracker.track(floor.render(p2, e2), DT)
    assert m is not None and len(m) > 40
    vo = DownwardVisualOdometry(DownwardVOConfig(solver=solver))  # type: ignore[arg-type]
    est = vo.estimate(m.prev, m.cur, e1, e2, height, m.dt)
    assert est.valid
    # The camera's own translation (6.21), from the simulator's poses: T = R_cn2 (c1 - c2).
    pos1, _ = floor.camera.pose(state(p1, e1))
    pos2, r_nc2 = floor.camera.pose(state(p2, e2))
    t_true = r_nc2.T @ (pos1 - pos2)
    assert np.linalg.norm(est.translation - t_true) < 0.02 * np.linalg.norm(t_true)
    assert np.linalg.norm(est.velocity_ned - v) < 0.02 * np.linalg.norm(v)
    r_nb2 = euler_to_rotation(*e2)
    np.testing.assert_allclose(est.velocity_body, r_nb2.T @ est.velocity_ned, atol=1e-12)
    assert est.homography is not None


def test_method2_pure_rotation_gives_zero_velocity(floor: FloorScene) -> None:
    p = np.array([0.0, 0.0, -1.2])
    e1, e2 = (0.0, 0.0, 0.0), (0.03, -0.02, 0.04)
    m = OpticalFlowTracker().match(floor.render(p, e1), floor.render(p, e2), 0.0, DT)
    est = DownwardVisualOdometry().estimate(m.prev, m.cur, e1, e2, 1.2, DT)
    assert est.valid
    assert np.linalg.norm(est.velocity_ned) < 0.02  # 2 mm over the frame, against 8 px of flow


def test_method2_reports_invalid_with_too_few_points() -> None:
    pts = np.array([[10.0, 10.0], [50.0, 20.0], [30.0, 80.0]])
    est = DownwardVisualOdometry().estimate(pts, pts + 1.0, (0, 0, 0), (0, 0, 0), 1.0, DT)
    assert not est.valid and np.all(np.isnan(est.velocity_ned))
    with pytest.raises(VisualOdometryError, match="height"):
        DownwardVisualOdometry().estimate(pts, pts, (0, 0, 0), (0, 0, 0), -1.0, DT)
    with pytest.raises(VisualOdometryError, match="dt"):
        DownwardVisualOdometry().estimate(pts, pts, (0, 0, 0), (0, 0, 0), 1.0, 0.0)
    with pytest.raises(VisualOdometryError, match=r"\(n, 2\)"):
        DownwardVisualOdometry().estimate(pts[:, :1], pts, (0, 0, 0), (0, 0, 0), 1.0, DT)


class PointScene:
    """3-D points ahead of the simulator's forward camera; a laser fan sees a band of them."""

    def __init__(self, seed: int = 3, n: int = 160) -> None:
        rng = np.random.default_rng(seed)
        self.points = np.column_stack(
            [rng.uniform(2.0, 6.0, n), rng.uniform(-3.0, 3.0, n), rng.uniform(-2.5, 0.5, n)]
        )
        self.camera = sim_camera.Camera("FireFly", mount="forward")

    def views(
        self, p1: np.ndarray, e1: tuple[float, float, float], p2: np.ndarray, e2: tuple[float, float, float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        uv1 = self.camera.project(self.points, state(p1, e1))
        uv2 = self.camera.project(self.points, state(p2, e2))
        w, h = self.camera.width, self.camera.height
        ok = np.all(np.isfinite(uv1) & np.isfinite(uv2), axis=1)
        for uv in (uv1, uv2):
            ok &= (uv[:, 0] > 0) & (uv[:, 0] < w - 1) & (uv[:, 1] > 0) & (uv[:, 1] < h - 1)
        return uv1[ok], uv2[ok], self.points[ok]


FORWARD_MOTIONS = [
    ((0.4, 0.3, -0.1), (0.01, -0.02, 0.0), (0.02, -0.01, 0.03)),
    ((-0.3, 0.5, 0.2), (-0.03, 0.02, 0.5), (-0.02, 0.03, 0.46)),
]


@pytest.mark.parametrize(("velocity", "e1", "e2"), FORWARD_MOTIONS)
def test_method1_recovers_velocity_from_laser_depths(
    velocity: tuple[float, float, float], e1: tuple[float, float, float], e2: tuple[float, float, float]
) -> None:
    scene = PointScene()
    v = np.array(velocity)
    p1 = np.array([0.0, 0.0, -1.0])
    p2 = p1 + v * DT
    uv1, uv2, pts = scene.views(p1, e1, p2, e2)
    assert len(pts) > 60
    # The laser returns from 25 of the seen points, as end points in the body frame at t2.
    beams = (pts[:25] - p2) @ euler_to_rotation(*e2)
    vo = ForwardVisualOdometry()
    exact = vo.estimate(uv1, uv2, e1, e2, DT, beams)
    assert exact.valid and exact.scaled and exact.n_depth >= 20
    np.testing.assert_allclose(exact.velocity_ned, v, atol=1e-6)
    # With 0.1 px of tracking noise; the direction along the optical axis is the weak one (section 6.1.3).
    rng = np.random.default_rng(0)
    noisy = vo.estimate(
        uv1 + rng.normal(0, 0.1, uv1.shape), uv2 + rng.normal(0, 0.1, uv2.shape), e1, e2, DT, beams
    )
    assert noisy.valid
    err_body = np.abs(noisy.velocity_body - euler_to_rotation(*e2).T @ v)
    assert err_body[0] < 0.1 * np.linalg.norm(v)
    assert np.all(err_body[1:] < 0.05 * np.linalg.norm(v))


def test_method1_without_laser_depth_gives_direction_only() -> None:
    scene = PointScene()
    v = np.array([0.4, 0.3, -0.1])
    e1, e2 = (0.01, -0.02, 0.0), (0.02, -0.01, 0.03)
    p1 = np.array([0.0, 0.0, -1.0])
    uv1, uv2, _ = scene.views(p1, e1, p1 + v * DT, e2)
    vo = ForwardVisualOdometry()
    for beams in (None, np.zeros((0, 3)), np.array([[-3.0, 0.0, 0.0], [-2.0, 1.0, 0.0]])):  # none, or behind
        est = vo.estimate(uv1, uv2, e1, e2, DT, beams)
        assert not est.valid and not est.scaled and est.n_depth == 0
        assert np.all(np.isnan(est.velocity_ned)) and np.all(np.isnan(est.translation))
        # The direction of the camera's displacement (6.17) is still known, up to sign.
        d_cam = scene.camera.mount.rotation.T @ euler_to_rotation(*e2).T @ v
        assert abs(float(est.direction @ d_cam)) / np.linalg.norm(d_cam) > 0.999


def test_beam_projection_agrees_with_the_simulator_camera() -> None:
    cam = sim_camera.Camera("FireFly", mount="forward")
    s = state(np.array([1.0, 2.0, -1.3]), (0.05, -0.1, 0.7))
    rng = np.random.default_rng(2)
    r_nb = euler_to_rotation(0.05, -0.1, 0.7)
    body = np.column_stack(
        [rng.uniform(1.0, 5.0, 50), rng.uniform(-1.0, 1.0, 50), rng.uniform(-0.5, 0.5, 50)]
    )
    ned = s.position + body @ r_nb.T
    uv, depth = ForwardVisualOdometry().project_beams(body)
    ref = cam.project(ned, s)
    inside = (
        (ref[:, 0] >= -0.5)
        & (ref[:, 0] <= cam.width - 0.5)
        & (ref[:, 1] >= -0.5)
        & (ref[:, 1] <= cam.height - 0.5)
    )
    np.testing.assert_allclose(uv, ref[inside], atol=1e-9)
    pos, r_nc = cam.pose(s)
    np.testing.assert_allclose(depth, ((ned[inside] - pos) @ r_nc)[:, 2], atol=1e-9)
    assert math.isclose(float(np.min(depth)), float(np.min(depth[depth > 0])))
