"""Tests of the pinhole camera: intrinsics against the rendered image, mounts, timing, noise.

The central check renders small boxes placed at known NED positions and finds them in the
image: a box's silhouette is the convex hull of its eight projected corners, so the centroid of
that hull, computed with :meth:`Camera.project`, must be the centroid of the box's pixels within
1 pixel. The boxes are found by rendering twice, once white and once black: only their pixels
change, whatever the floor texture behind them.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator

import cv2
import numpy as np
import pybullet
import pytest

from uav_envs.frames import euler_to_rotation
from uav_envs.maps.texture import floor_extent, floor_texture
from uav_envs.sensors.base import Mount, SensorContext, SensorError
from uav_envs.sensors.camera import (
    CAMERA_PRESETS,
    DEFAULT_LIGHT_DIRECTION,
    DEFAULT_OFFSET,
    LIGHT_AMBIENT,
    LIGHT_DIFFUSE,
    Camera,
    CameraIntrinsics,
    camera_spec,
)
from uav_envs.sensors.presets import UnknownPresetError, preset_names
from uav_envs.state import VehicleState
from uav_envs.world import World

NO_OFFSET = (0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    w = World("corner")
    yield w
    w.close()


def ctx(world: World | None, state: VehicleState, t: float = 0.0) -> SensorContext:
    return SensorContext(t=t, world=world, state=state)


def quiet(camera: Camera) -> Camera:
    camera.reset(np.random.default_rng(0))
    return camera


# ---------------------------------------------------------------------------- intrinsics
def test_defaults_are_the_thesis_camera() -> None:
    cam = Camera()
    assert (cam.width, cam.height, cam.rate_hz) == (320, 240, 10.0)  # section 3.6
    assert cam.observation_space.shape == (240, 320) and cam.observation_space.dtype == np.uint8
    k = cam.intrinsics
    f = 160.0 / math.tan(math.radians(30.0))  # 60 deg horizontal field of view of the preset
    assert math.isclose(k.fx, f) and math.isclose(k.fy, f)
    assert (k.cx, k.cy) == (159.5, 119.5)
    assert np.allclose(k.matrix, [[f, 0.0, 159.5], [0.0, f, 119.5], [0.0, 0.0, 1.0]])
    assert math.isclose(k.hfov, math.radians(60.0))
    assert math.isclose(k.vfov, 2.0 * math.atan(120.0 / f))
    caspa = Camera("CaspaVL", width=160, height=120)
    assert math.isclose(caspa.intrinsics.fx, 80.0 / math.tan(math.radians(35.0)))
    assert (caspa.intrinsics.cx, caspa.intrinsics.cy) == (79.5, 59.5)


def test_intrinsics_project_is_the_pinhole_formula() -> None:
    k = CameraIntrinsics(width=100, height=80, fx=120.0, fy=110.0, cx=50.0, cy=39.0)
    uv = k.project([[0.2, -0.1, 2.0], [0.0, 0.0, 1.0], [1.0, 1.0, -1.0], [1.0, 1.0, 0.0]])
    assert np.allclose(uv[0], [50.0 + 120.0 * 0.1, 39.0 - 110.0 * 0.05])
    assert np.allclose(uv[1], [50.0, 39.0])
    assert np.isnan(uv[2:]).all()  # behind the camera and in its plane


def test_down_mount_projection_analytic() -> None:
    # Level, heading north, camera 1.5 m above a point: north is up in the image, east is right.
    cam = Camera(mount="down", offset=NO_OFFSET)
    state = VehicleState.from_euler(position=(2.0, 3.0, -1.5))
    f, cx, cy = cam.intrinsics.fx, cam.intrinsics.cx, cam.intrinsics.cy
    pts = [(2.0, 3.0, 0.0), (2.3, 3.0, 0.0), (2.0, 2.8, 0.0), (2.0, 3.0, -2.0)]
    uv = cam.project(pts, state)
    assert np.allclose(uv[0], [cx, cy])
    assert np.allclose(uv[1], [cx, cy - f * 0.3 / 1.5])
    assert np.allclose(uv[2], [cx - f * 0.2 / 1.5, cy])
    assert np.isnan(uv[3]).all()  # above the camera
    # Heading east (yaw 90 deg): east is now up in the image and south is right.
    east = VehicleState.from_euler(position=(2.0, 3.0, -1.5), euler=(0.0, 0.0, math.pi / 2))
    uv = cam.project([(2.0, 3.3, 0.0), (1.7, 3.0, 0.0)], east)
    assert np.allclose(uv, [[cx, cy - f * 0.2], [cx + f * 0.2, cy]])


def test_forward_mount_projection_analytic() -> None:
    cam = Camera(mount="forward", offset=NO_OFFSET)
    f, cx, cy = cam.intrinsics.fx, cam.intrinsics.cx, cam.intrinsics.cy
    level = VehicleState.from_euler(position=(0.0, 0.0, -1.0))
    uv = cam.project([(2.0, 0.3, -0.9), (-2.0, 0.0, -1.0)], level)
    assert np.allclose(uv[0], [cx + f * 0.15, cy + f * 0.05])  # right and below
    assert np.isnan(uv[1]).all()  # behind
    # Rolled 90 deg right wing down: the image's right points down in the world.
    rolled = VehicleState.from_euler(position=(0.0, 0.0, -1.0), euler=(math.pi / 2, 0.0, 0.0))
    uv = cam.project([(2.0, 0.0, -0.8), (2.0, 0.2, -1.0)], rolled)
    assert np.allclose(uv, [[cx + f * 0.1, cy], [cx, cy - f * 0.1]])


def test_offset_moves_the_camera_with_the_body() -> None:
    cam = Camera(mount="down")
    state = VehicleState.from_euler(position=(1.0, 2.0, -1.0), euler=(0.0, 0.0, math.pi / 2))
    pos, r_nc = cam.pose(state)
    ox, oy, oz = DEFAULT_OFFSET  # forward is east at yaw 90 deg, right is south
    assert np.allclose(pos, [1.0 - oy, 2.0 + ox, -1.0 + oz])
    assert np.allclose(r_nc[:, 2], [0.0, 0.0, 1.0])  # looking down
    assert np.allclose(r_nc[:, 1], [0.0, -1.0, 0.0])  # image down = body backward = west


def test_view_matrix_matches_pybullet_look_at() -> None:
    # A second implementation of the view matrix: PyBullet's own look-at, in its z-up world.
    cam = Camera(mount="forward", offset=NO_OFFSET)
    yaw = 0.7
    state = VehicleState.from_euler(position=(1.0, 2.0, -1.2), euler=(0.0, 0.0, yaw))
    eye = [1.0, -2.0, 1.2]
    target = [1.0 + math.cos(yaw), -2.0 - math.sin(yaw), 1.2]
    ref = pybullet.computeViewMatrix(eye, target, [0.0, 0.0, 1.0])
    assert np.allclose(cam.view_matrix(state), ref, atol=1e-6)
    # Projection: PyBullet's from the vertical field of view, apart from the half-pixel
    # principal-point terms that place pixel centres (checked against images below).
    near, far = cam.near, cam.far
    ref_p = np.array(
        pybullet.computeProjectionMatrixFOV(math.degrees(cam.intrinsics.vfov), 320 / 240, near, far)
    ).reshape(4, 4)
    mine = np.array(cam.projection_matrix).reshape(4, 4)
    same = np.ones((4, 4), dtype=bool)
    same[2, 0] = same[2, 1] = False  # column-major: entries (0, 2) and (1, 2) of the matrix
    assert np.allclose(mine[same], ref_p[same], rtol=1e-5)


# ------------------------------------------------------------------ the image and project()
def place_markers(cam: Camera, state: VehicleState, targets: list[tuple[float, float, float]]) -> np.ndarray:
    """NED centres of boxes seen at pixel ``(u, v)`` at optical depth ``d`` (back-projection)."""
    pos, r_nc = cam.pose(state)
    k = cam.intrinsics
    rays = np.array([[(u - k.cx) / k.fx * d, (v - k.cy) / k.fy * d, d] for u, v, d in targets])
    return pos + rays @ r_nc.T


def silhouette_centroids(
    cam: Camera, state: VehicleState, centres: np.ndarray, half: np.ndarray, rotations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Centroids ``(u, v)`` and areas [px] of the convex hulls of the projected box corners.

    ``rotations`` are box-to-NED, shape ``(n, 3, 3)``. Every corner must fall inside the image.
    """
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    out, areas = [], []
    for c, h, r in zip(centres, half, rotations, strict=True):
        uv = cam.project(c + (signs * h) @ r.T, state)
        assert np.isfinite(uv).all()
        assert (uv[:, 0] > 1.0).all() and (uv[:, 0] < cam.width - 2.0).all()
        assert (uv[:, 1] > 1.0).all() and (uv[:, 1] < cam.height - 2.0).all()
        m = cv2.moments(cv2.convexHull(uv.astype(np.float32)))
        out.append([m["m10"] / m["m00"], m["m01"] / m["m00"]])
        areas.append(m["m00"])
    return np.array(out), np.array(areas)


def blob_centroids(world: World, cam: Camera, state: VehicleState, bodies: list[int]) -> tuple:
    """Centroids ``(u, v)`` and pixel counts of the markers found in the rendered image."""
    client = world.client
    for b in bodies:
        client.changeVisualShape(b, -1, rgbaColor=[1.0, 1.0, 1.0, 1.0])
    white = cam.sample(ctx(world, state)).astype(np.int16)
    for b in bodies:
        client.changeVisualShape(b, -1, rgbaColor=[0.0, 0.0, 0.0, 1.0])
    black = cam.sample(ctx(world, state)).astype(np.int16)
    mask = (np.abs(white - black) > 40).astype(np.uint8)
    _, _, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    return centroids[1:], stats[1:, cv2.CC_STAT_AREA]


#: Where the markers should appear, as fractions of the image ``(u / W, v / H)``, and their
#: depth along the optical axis [m]; deliberately off the pixel grid.
TARGETS = [(0.18, 0.22, 1.0), (0.77, 0.19, 0.8), (0.503, 0.497, 1.2), (0.26, 0.79, 0.9), (0.84, 0.73, 1.1)]

CASES = {
    "down-level": ("FireFly", "down", 320, 240, (2.5, 2.5, -1.6), (0.0, 0.0, 0.0)),
    "down-yawed-rolled": ("FireFly", "down", 320, 240, (3.0, 2.5, -1.7), (0.2, -0.12, 2.3)),
    "down-small-caspa": ("CaspaVL", "down", 160, 120, (2.5, 3.0, -1.6), (-0.1, 0.05, -0.6)),
    "forward-level": ("FireFly", "forward", 320, 240, (3.0, 3.0, -1.2), (0.0, 0.0, math.radians(-135.0))),
    "forward-rolled": ("FireFly", "forward", 320, 240, (3.0, 2.8, -1.3), (0.35, 0.1, math.radians(-120.0))),
    "forward-small": ("CaspaVL", "forward", 160, 120, (3.2, 3.0, -1.0), (-0.25, -0.05, math.radians(-150))),
}


@pytest.mark.parametrize("case", list(CASES))
def test_rendered_markers_land_where_project_says(world: World, case: str) -> None:
    preset, mount, w, h, position, euler = CASES[case]
    cam = quiet(Camera(preset, mount=mount, width=w, height=h, noise_scale=0.0))
    state = VehicleState.from_euler(position=position, euler=euler)
    targets = [(fu * w, fv * h, d) for fu, fv, d in TARGETS]
    centres = place_markers(cam, state, targets)
    half = np.array([[0.025 * d] * 3 for _, _, d in targets])  # about 14 px across (6 px at 160 x 120)
    eulers = [(0.3 * i, 0.2, 0.5 * i) for i in range(len(targets))]
    rotations = np.array([euler_to_rotation(*e) for e in eulers])  # eq. (4.1), box to NED
    expected, areas = silhouette_centroids(cam, state, centres, half, rotations)
    names = [f"marker {case} {i}" for i in range(len(targets))]
    bodies = [
        world.add_moving_box(n, 2.0 * hh, c, euler=e)
        for n, c, hh, e in zip(names, centres, half, eulers, strict=True)
    ]
    try:
        found, counts = blob_centroids(world, cam, state, bodies)
    finally:
        for n in names:
            world.remove_moving_box(n)
    assert len(found) == len(expected), f"found {len(found)} blobs, expected {len(expected)}"
    errors = []
    for e, a in zip(expected, areas, strict=True):
        d = np.linalg.norm(found - e, axis=1)
        k = int(np.argmin(d))
        errors.append(d[k])
        assert d[k] < 1.0, f"marker at {e} found at {found[k]} ({d[k]:.2f} px off)"
        # The pixel count is the silhouette's area up to its boundary pixels.
        assert abs(counts[k] - a) < 0.25 * a + 6.0
    # No systematic offset either (a half-pixel convention error would show as about 0.5 px).
    assert float(np.mean(errors)) < 0.3
    # The markers sit where they were aimed: project() is the inverse of the placement.
    assert np.allclose(cam.project(centres, state), [t[:2] for t in targets], atol=1e-9)


def test_axis_aligned_box_silhouette_helper_agrees(world: World) -> None:
    # The same check with unrotated boxes and another pose of the downward camera.
    cam = quiet(Camera(mount="down", noise_scale=0.0))
    state = VehicleState.from_euler(position=(2.0, 4.0, -1.4), euler=(0.05, 0.0, 0.9))
    targets = [(70.3, 60.6, 0.9), (250.2, 180.9, 1.0)]
    centres = place_markers(cam, state, targets)
    half = np.full((2, 3), 0.02)
    bodies = [world.add_moving_box(f"plain {i}", 2.0 * half[i], c) for i, c in enumerate(centres)]
    try:
        expected, _ = silhouette_centroids(cam, state, centres, half, np.array([np.eye(3)] * 2))
        found, _ = blob_centroids(world, cam, state, bodies)
    finally:
        for i in range(2):
            world.remove_moving_box(f"plain {i}")
    assert len(found) == 2
    for e in expected:
        assert np.min(np.linalg.norm(found - e, axis=1)) < 1.0


def test_floor_texture_is_seen_where_the_rays_hit_the_floor(world: World) -> None:
    # Independent model of the downward image: cast each pixel's ray to the floor (z = 0) and
    # look the floor texture up there (row along NED x from x_min, column along y from y_min).
    cam = quiet(Camera(mount="down", noise_scale=0.0))
    tex = floor_texture(world.plan)
    x0, x1, y0, y1 = floor_extent(world.plan)
    k = cam.intrinsics
    jj, ii = np.meshgrid(np.arange(k.width), np.arange(k.height))
    for position, euler in [((2.5, 2.5, -1.2), (0.0, 0.0, 0.0)), ((3.5, 4.0, -1.0), (0.1, 0.05, 2.0))]:
        state = VehicleState.from_euler(position=position, euler=euler)
        image = cam.sample(ctx(world, state)).astype(np.float64)
        assert image.std() > 20.0  # a textured floor, not a flat grey
        pos, r_nc = cam.pose(state)
        rays = np.stack([(jj - k.cx) / k.fx, (ii - k.cy) / k.fy, np.ones(jj.shape)], axis=-1) @ r_nc.T
        hit = pos + (-pos[2] / rays[..., 2])[..., None] * rays
        rows = np.clip(((hit[..., 0] - x0) / (x1 - x0) * tex.shape[0]).astype(int), 0, tex.shape[0] - 1)
        cols = np.clip(((hit[..., 1] - y0) / (y1 - y0) * tex.shape[1]).astype(int), 0, tex.shape[1] - 1)
        model = tex[rows, cols].astype(np.float64)
        assert np.corrcoef(image.ravel(), model.ravel())[0, 1] > 0.99
        # The floor (facing up) is shaded the same from every pose: brightness constancy.
        gain = float(np.sum(image * model) / np.sum(model * model))
        assert math.isclose(gain, shade((0.0, 0.0, -1.0)), abs_tol=0.01)


def shade(normal_ned: tuple[float, float, float]) -> float:
    """Lambert shading of a face with that outward normal under the camera's fixed light."""
    return LIGHT_AMBIENT + LIGHT_DIFFUSE * max(0.0, float(np.dot(normal_ned, DEFAULT_LIGHT_DIRECTION)))


def test_forward_camera_sees_both_walls_in_their_own_shades(world: World) -> None:
    cam = quiet(Camera(mount="forward", noise_scale=0.0, width=160, height=120))
    # From (4, 4) 1 m up, facing the corner (south-west): the south wall (x = 0, facing north)
    # fills the upper left, the west wall (y = 0, facing east) the upper right, the floor the bottom.
    state = VehicleState.from_euler(position=(4.0, 4.0, -1.0), euler=(0.0, 0.0, math.radians(-135.0)))
    image = cam.sample(ctx(world, state)).astype(np.float64)
    r, g, b = world.plan.wall_color
    wall = 255.0 * (0.299 * r + 0.587 * g + 0.114 * b)  # ITU-R 601 luma of the wall colour
    south, west = image[35:55, 10:60], image[35:55, 100:150]
    assert south.std() < 1.0 and west.std() < 1.0  # plain walls
    assert abs(float(south.mean()) - wall * shade((1.0, 0.0, 0.0))) < 2.0
    assert abs(float(west.mean()) - wall * shade((0.0, 1.0, 0.0))) < 2.0
    assert image[-15:].std() > 20.0  # the textured floor


# -------------------------------------------------------------------- space, timing, noise
def test_sample_shape_dtype_space(world: World) -> None:
    cam = quiet(Camera())
    img = cam.sample(ctx(world, VehicleState.from_euler(position=(2.0, 2.0, -1.0))))
    assert img.shape == (240, 320) and img.dtype == np.uint8
    assert cam.observation_space.contains(img)
    assert cam.last.shape == (240, 320) and not cam.last.any()  # zeros before the first update


def test_sample_and_hold_at_10_hz(world: World) -> None:
    cam = quiet(Camera(width=80, height=60, noise_scale=0.0))
    taken, frames = [], []
    for k in range(50):  # 1 s of 50 Hz control steps while flying north at 1 m/s
        t = k / 50.0
        state = VehicleState.from_euler(position=(1.5 + t, 2.5, -1.0))
        if cam.update(ctx(world, state, t)):
            taken.append(t)
            frames.append(cam.last)
        assert cam.last_time == taken[-1]
        assert np.array_equal(cam.last, frames[-1])  # held between samples
    assert np.allclose(taken, np.arange(10) / 10.0)
    assert all(not np.array_equal(a, b) for a, b in itertools.pairwise(frames))


def test_noise_off_is_deterministic_and_the_clean_render(world: World) -> None:
    state = VehicleState.from_euler(position=(2.2, 2.7, -1.1), euler=(0.1, -0.1, 0.4))
    a = quiet(Camera(noise_scale=0.0))
    b = Camera(noise_scale=0.0)
    b.reset(np.random.default_rng(123))
    img = a.sample(ctx(world, state))
    assert np.array_equal(img, a.sample(ctx(world, state)))
    assert np.array_equal(img, b.sample(ctx(world, state)))
    assert np.array_equal(img, a.render(world.client, state))


def test_seeded_pixel_noise(world: World) -> None:
    state = VehicleState.from_euler(position=(2.5, 2.5, -1.3))
    clean = quiet(Camera(noise_scale=0.0)).sample(ctx(world, state)).astype(np.float64)
    assert clean.min() > 5.0 and clean.max() < 250.0  # no clipping in this view

    def noisy(seed: int, scale: float = 1.0) -> np.ndarray:
        cam = Camera("FireFly", noise_scale=scale)
        cam.reset(np.random.default_rng(seed))
        return cam.sample(ctx(world, state))

    assert np.array_equal(noisy(5), noisy(5))
    assert not np.array_equal(noisy(5), noisy(6))
    sigma = CAMERA_PRESETS["FireFly"].pixel_noise
    for scale in (1.0, 2.5):
        err = noisy(7, scale).astype(np.float64) - clean
        # Gaussian of sigma grey levels, rounded to integers (adding 1/12 of variance).
        expected = math.sqrt((scale * sigma) ** 2 + 1.0 / 12.0)
        assert math.isclose(float(err.std()), expected, rel_tol=0.03)
        assert abs(float(err.mean())) < 0.05


def test_needs_reset_and_a_client(world: World) -> None:
    state = VehicleState.from_euler(position=(2.0, 2.0, -1.0))
    with pytest.raises(RuntimeError, match="reset"):
        Camera().sample(ctx(world, state))
    with pytest.raises(SensorError, match="client"):
        quiet(Camera()).sample(ctx(None, state))
    own = quiet(Camera(client=world.client, noise_scale=0.0, width=40, height=30))
    assert np.array_equal(own.sample(ctx(None, state)), own.render(world.client, state))


# ---------------------------------------------------------------------- presets and errors
def test_preset_lookup() -> None:
    assert preset_names("camera") == ("CaspaVL", "FireFly")
    assert camera_spec("firefly") is CAMERA_PRESETS["FireFly"]
    assert Camera("caspa-vl").spec.name == "CaspaVL"
    with pytest.raises(UnknownPresetError, match=r"known camera presets: \['CaspaVL', 'FireFly'\]"):
        Camera("GoPro")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"width": 0}, "width"),
        ({"width": 5000}, "width"),
        ({"width": 32.5}, "width"),
        ({"width": True}, "width"),
        ({"height": -3}, "height"),
        ({"height": "240"}, "height"),
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"rate_hz": -10.0}, "rate_hz"),
        ({"rate_hz": math.inf}, "rate_hz"),
        ({"rate_hz": "10"}, "rate_hz"),
        ({"hfov_deg": 0.0}, "hfov"),
        ({"hfov_deg": 180.0}, "hfov"),
        ({"near": 0.0}, "near"),
        ({"near": 2.0, "far": 1.0}, "near"),
        ({"noise_scale": -1.0}, "noise_scale"),
        ({"mount": "sideways"}, "mount"),
        ({"mount": 3}, "mount"),
        ({"mount": Mount(), "offset": (0.0, 0.0, 0.0)}, "offset"),
        ({"light_direction": (0.0, 0.0, 0.0)}, "light_direction"),
        ({"light_direction": (1.0, 2.0)}, "light_direction"),
    ],
)
def test_invalid_settings_are_rejected(kwargs: dict, match: str) -> None:
    with pytest.raises(SensorError, match=match):
        Camera(**kwargs)


def test_custom_mount_is_used() -> None:
    # A custom mount looking backwards (optical axis along body -x).
    back = Mount(np.zeros(3), np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))
    cam = Camera(mount=back)
    assert cam.mount_name == "custom"
    state = VehicleState.from_euler(position=(0.0, 0.0, -1.0))
    uv = cam.project([(-2.0, 0.0, -1.0), (2.0, 0.0, -1.0)], state)
    assert np.allclose(uv[0], [cam.intrinsics.cx, cam.intrinsics.cy]) and np.isnan(uv[1]).all()
