"""Planar known-map localization (section 9.2.1) on analytic scans of segment rooms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from baselines.localization.planar import (
    KnownMap,
    PlanarLocalizer,
    PlanarLocalizerConfig,
    angle_remainder,
)

FloatArray = NDArray[np.float64]
#: UTM-30LX beams: 1081 over 270 deg (Table 3.2).
ANGLES = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 1081)


def cast(
    segments: ArrayLike, pose: ArrayLike, angles: FloatArray = ANGLES, max_range: float = 30.0
) -> FloatArray:
    """Exact ranges from ``pose`` ``(x, y, yaw)`` to the nearest segment, 0 for no hit.

    A beam at scanner angle ``a`` points along ``yaw + a`` in the map (x forward, y right, yaw
    from x towards y, as the NED plane). Solves ``o + s u = p + v (q - p)``.
    """
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)
    x, y, yaw = np.asarray(pose, dtype=np.float64)
    phi = yaw + angles
    u = np.stack([np.cos(phi), np.sin(phi)], -1)[:, None, :]
    a = seg[None, :, 0, :] - np.array([x, y])
    e = seg[None, :, 1, :] - seg[None, :, 0, :]
    den = u[..., 0] * e[..., 1] - u[..., 1] * e[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (a[..., 0] * e[..., 1] - a[..., 1] * e[..., 0]) / den
        v = (a[..., 0] * u[..., 1] - a[..., 1] * u[..., 0]) / den
    hit = (np.abs(den) > 1e-12) & (s > 1e-9) & (v >= 0.0) & (v <= 1.0)
    s = np.where(hit, s, np.inf).min(axis=1)
    return np.where(s <= max_range, s, 0.0)


def polygon(vertices: ArrayLike) -> FloatArray:
    """Closed polygon as segments, shape ``(n, 2, 2)``."""
    c = np.asarray(vertices, dtype=np.float64)
    return np.stack([c, np.roll(c, -1, axis=0)], axis=1)


# An L-shaped room (8 x 6 m less a 3 x 2 m notch) and a 0.6 m square pillar.
ROOM = np.array([[0.0, 0.0], [8.0, 0.0], [8.0, 4.0], [5.0, 4.0], [5.0, 6.0], [0.0, 6.0]])
PILLAR = np.array([[2.5, 3.5], [3.1, 3.5], [3.1, 4.1], [2.5, 4.1]])
SEGMENTS = np.concatenate([polygon(ROOM), polygon(PILLAR)])
# Seen from inside, the room's vertices are concave except the notch's (5, 4); the pillar's convex.
CORNERS = np.concatenate([ROOM, PILLAR])
CONVEX = np.array([False, False, False, True, False, False, True, True, True, True])
KNOWN = KnownMap(CORNERS, math.pi / 2, CONVEX, SEGMENTS)


@pytest.fixture
def config() -> PlanarLocalizerConfig:
    """The localizer's default settings."""
    return PlanarLocalizerConfig()


def noisy(ranges: FloatArray, rng: np.random.Generator, accuracy: float = 0.01) -> FloatArray:
    return np.where(ranges > 0, ranges * (1.0 + accuracy * rng.standard_normal(ranges.shape)), 0.0)


def test_angle_remainder_is_eq_9_2() -> None:
    a = math.pi / 2
    got = angle_remainder(np.array([0.1, 0.7, 1.5, -0.1, 2 * math.pi + 0.2]), a)
    np.testing.assert_allclose(got, [0.1, 0.7, 1.5 - a, -0.1, 0.2], atol=1e-12)


@pytest.mark.parametrize("truth", [(1.5, 1.2, 0.3), (6.5, 2.0, -2.0), (3.0, 5.0, 1.2)])
def test_noise_free_scan_converges_to_the_true_pose(
    truth: tuple[float, float, float], config: PlanarLocalizerConfig
) -> None:
    loc = PlanarLocalizer(KNOWN, config)
    loc.reset(np.add(truth, [0.2, -0.15, 0.08]))  # a small error, as after a 10 Hz frame
    ranges = cast(SEGMENTS, truth)
    for _ in range(3):
        res = loc.update(ranges, ANGLES)
    assert res.heading_valid and res.position_valid and not res.heading_ambiguous
    assert res.n_corners_matched >= 2
    np.testing.assert_allclose(res.pose[:2], truth[:2], atol=2e-3)
    assert abs(math.remainder(res.pose[2] - truth[2], 2 * math.pi)) < math.radians(0.05)


def test_noisy_scans_track_a_moving_pose_within_centimetres(config: PlanarLocalizerConfig) -> None:
    rng = np.random.default_rng(3)
    loc = PlanarLocalizer(KNOWN, config)
    start = np.array([1.5, 1.5, 0.0])
    loc.reset(start)
    errors = []
    for k in range(40):  # 0.5 m/s and 20 deg/s at 10 Hz
        truth = start + k * np.array([0.05, 0.03, math.radians(2.0)])
        res = loc.update(noisy(cast(SEGMENTS, truth), rng), ANGLES)
        assert res.position_valid
        errors.append(np.r_[res.pose[:2] - truth[:2], math.remainder(res.pose[2] - truth[2], 2 * math.pi)])
    e = np.array(errors)
    rms = np.sqrt(np.mean(e**2, axis=0))
    assert np.all(rms[:2] < 0.02) and rms[2] < math.radians(0.3), rms


def test_rotation_beyond_half_the_wall_angle_is_reported(config: PlanarLocalizerConfig) -> None:
    # 0.6 alpha between two scans: (9.1) reads it as -0.4 alpha. Without the IMU the step is
    # flagged; with the IMU's yaw change it is tracked.
    truth0 = np.array([1.5, 1.2, 0.0])
    truth1 = np.add(truth0, [0.0, 0.0, 0.6 * math.pi / 2])
    loc = PlanarLocalizer(KNOWN, config)
    loc.reset(truth0)
    res = loc.update(cast(SEGMENTS, truth1), ANGLES)
    assert res.heading_ambiguous and not res.heading_valid
    # The candidate headings one alpha apart are tried; the corners pick the right one here.
    assert abs(math.remainder(res.pose[2] - truth1[2], 2 * math.pi)) < math.radians(0.1)
    # Without the corners to decide, the wrong multiple is kept, and still flagged.
    lines_only = PlanarLocalizer(KnownMap(np.zeros((0, 2)), math.pi / 2), config)
    lines_only.reset(truth0)
    res = lines_only.update(cast(SEGMENTS, truth1), ANGLES)
    assert res.heading_ambiguous and not res.heading_valid and not res.position_valid
    assert abs(math.remainder(res.pose[2] - (truth1[2] - math.pi / 2), 2 * math.pi)) < math.radians(0.1)
    # The IMU's yaw change predicts the turn; the lines then correct only the residual.
    loc.reset(truth0)
    loc.update(cast(SEGMENTS, truth0), ANGLES, yaw_imu=0.5)
    res = loc.update(cast(SEGMENTS, truth1), ANGLES, yaw_imu=0.5 + 0.6 * math.pi / 2 + 0.01)
    assert res.heading_valid and not res.heading_ambiguous
    assert abs(math.remainder(res.pose[2] - truth1[2], 2 * math.pi)) < math.radians(0.1)


def test_a_box_not_in_the_map_does_not_pull_the_estimate(config: PlanarLocalizerConfig) -> None:
    # A 1.0 x 0.6 m cabinet near the pose, 12 deg off the walls, absent from the known map: its
    # convex corners lie more than the gate from every known convex corner, and its faces are
    # shorter than the wall lines that set the heading.
    c, s = math.cos(0.2), math.sin(0.2)
    box = np.array([[0, 0], [1.0, 0], [1.0, 0.6], [0, 0.6]]) @ np.array([[c, s], [-s, c]]) + [5.5, 1.0]
    scene = np.concatenate([SEGMENTS, polygon(box)])
    rng = np.random.default_rng(5)
    truth = np.array([4.0, 2.0, 0.1])
    loc = PlanarLocalizer(KNOWN, config)
    loc.reset(np.add(truth, [0.1, 0.1, 0.03]))
    for _ in range(20):
        res = loc.update(noisy(cast(scene, truth), rng), ANGLES)
    assert res.position_valid
    assert np.hypot(*(res.pose[:2] - truth[:2])) < 0.03
    assert abs(res.pose[2] - truth[2]) < math.radians(0.5)


def test_few_corners_fall_back_to_known_walls(config: PlanarLocalizerConfig) -> None:
    # A long corridor seen without any corner: the walls fix the cross-track position only.
    walls = np.array([[[0.0, 0.0], [40.0, 0.0]], [[40.0, 2.0], [0.0, 2.0]]])
    known = KnownMap(np.zeros((0, 2)), math.pi / 2, None, walls)
    angles = np.linspace(-0.6, 0.6, 400) + math.pi / 2  # a narrow fan sideways
    angles = np.concatenate([angles - math.pi, angles])[np.argsort(np.r_[angles - math.pi, angles])]
    truth = np.array([20.0, 0.8, 0.0])
    loc = PlanarLocalizer(known, config)
    loc.reset(np.add(truth, [0.0, 0.1, 0.0]))
    res = loc.update(cast(walls, truth, angles), angles)
    assert res.n_corners_matched == 0 and res.n_walls_matched == 2
    assert not res.position_valid  # along the corridor it is not observed
    assert abs(res.pose[1] - truth[1]) < 2e-3


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match="wall_angle"):
        KnownMap(CORNERS, 0.7)
    with pytest.raises(ValueError, match="corners"):
        KnownMap(np.zeros((3, 3)), math.pi / 2)
    with pytest.raises(ValueError, match="corner_gate"):
        PlanarLocalizerConfig(corner_gate=0.0)
    # The removed line-extraction option: a config that still passes it is refused by name.
    with pytest.raises(TypeError, match="extraction"):
        PlanarLocalizerConfig(extraction="fast")  # type: ignore[call-arg]
    loc = PlanarLocalizer(KNOWN)
    with pytest.raises(RuntimeError, match="reset"):
        loc.update(cast(SEGMENTS, (1, 1, 0)), ANGLES)
    with pytest.raises(ValueError, match="pose"):
        loc.reset([1.0, 2.0])
    loc.reset([1.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="beam_angles"):
        loc.update(np.ones(10), ANGLES)


def test_the_longest_line_off_the_wall_grid_does_not_set_the_heading(config: PlanarLocalizerConfig) -> None:
    # Four room corners with 1.5 m arms and a 6 m board at 24 deg, the longest line seen; the
    # thesis's longest-line rule would turn the heading by 24 deg, the consensus of the arms not.
    vertices = np.array([[3.0, 3.0], [3.0, -3.0], [-3.0, 3.0], [-3.0, -3.0]])
    arms = np.array(
        [[[x, y], [x - 1.5 * np.sign(x), y]] for x, y in vertices]
        + [[[x, y], [x, y - 1.5 * np.sign(y)]] for x, y in vertices]
    )
    board = np.array([[[4.0, -2.0], [9.5, 0.5]]])
    known = KnownMap(vertices, math.pi / 2, np.zeros(4, dtype=bool), arms)
    truth = np.array([0.0, 0.0, 0.05])
    scene = np.concatenate([arms, board])
    loc = PlanarLocalizer(known, config)
    lines, _ = loc.features(cast(scene, truth), ANGLES)
    longest = max(lines, key=lambda ln: ln.length)
    # Its normal in the map is the board's: perpendicular to (5.5, 2.5).
    assert abs(math.remainder(longest.alpha + truth[2] - math.atan2(-5.5, 2.5), math.pi)) < 0.01
    loc.reset(np.add(truth, [0.05, -0.05, 0.02]))
    for _ in range(3):
        res = loc.update(cast(scene, truth), ANGLES)
    assert res.heading_valid and res.position_valid
    assert abs(res.pose[2] - truth[2]) < math.radians(0.05)
    np.testing.assert_allclose(res.pose[:2], truth[:2], atol=5e-3)


def test_a_short_tilted_piece_far_from_the_map_origin_does_not_pull_the_wall_fix() -> None:
    # A room 20 m from the map origin along its end wall x = 30. The vehicle at (28, 21), yaw 0,
    # sees the long wall y = 20 exactly and a 0.4 m piece of the end wall whose direction is off
    # by 0.5 deg, its middle exactly on the wall. The piece's residual must be measured at the
    # piece (0 m), not along its tilted normal from the map origin (30 - n . M = -0.18 m, which
    # passed the 0.3 m gate and moved the fix by as much).
    from baselines.features import LineSegment

    walls = np.array([[[0.0, 20.0], [40.0, 20.0]], [[30.0, 20.0], [30.0, 22.0]], [[40.0, 22.0], [0.0, 22.0]]])
    known = KnownMap(np.zeros((0, 2)), math.pi / 2, None, walls)
    truth = np.array([28.0, 21.0, 0.0])

    def line(alpha: float, middle: tuple[float, float], half: float) -> LineSegment:
        n, d = np.array([math.cos(alpha), math.sin(alpha)]), np.array([-math.sin(alpha), math.cos(alpha)])
        ends = np.array([np.add(middle, -half * d), np.add(middle, half * d)])
        return LineSegment(
            alpha=alpha,
            r=float(n @ np.asarray(middle)),
            covariance=np.diag([1e-4, 1e-6]),
            end_points=ends,
            n_points=40,
            indices=np.arange(40),
            pieces=ends,
        )

    # Heading frame = map less the position (yaw 0): the long wall 1 m to -y, the piece 2 m ahead.
    lines = [line(-math.pi / 2, (0.0, -1.0), 10.0), line(math.radians(0.5), (2.0, 0.2), 0.2)]
    loc = PlanarLocalizer(known)
    loc.reset(truth)
    res = loc.update_features(lines, [])
    assert res.n_corners_matched == 0 and res.n_walls_matched == 2 and res.position_valid
    np.testing.assert_allclose(res.pose[:2], truth[:2], atol=1e-9)


# A corridor 2 m wide along x: the wall at y = 0 ends at x = 22 in a 0.2 m end cap (a doorway
# beyond it), the wall at y = 2 runs on. The known walls are the faces the scan plane cuts.
DOOR_WALLS = np.array([[[0.0, 0.0], [22.0, 0.0]], [[22.0, 0.0], [22.0, -0.2]], [[40.0, 2.0], [0.0, 2.0]]])
#: The URG-04LX's beams: 683 over 240 deg, 4 m (Table 3.2).
URG = np.linspace(-2.0 * math.pi / 3.0, 2.0 * math.pi / 3.0, 683)


def corridor_localizer(gate: float) -> PlanarLocalizer:
    known = KnownMap(np.array([[22.0, 0.0], [22.0, -0.2]]), math.pi / 2, np.array([True, True]), DOOR_WALLS)
    return PlanarLocalizer(known, PlanarLocalizerConfig(max_range=4.0, wall_end_gate=gate))


@pytest.mark.parametrize("x", [20.5, 21.0, 21.3])
def test_an_open_wall_end_fixes_the_position_along_a_corridor(x: float) -> None:
    # Without the end only the cross-track position is observed (the along-track error stays);
    # with it the fix is within the beams' spacing at the end (under 2 cm at 1-2 m), both ways.
    truth = np.array([x, 1.0, 0.3])
    ranges = cast(DOOR_WALLS, truth, URG, max_range=4.0)
    for gate, valid in ((0.0, False), (0.4, True)):
        loc = corridor_localizer(gate)
        loc.reset(np.add(truth, [0.3, 0.05, 0.0]))
        res = loc.update(ranges, URG)
        assert res.n_corners_matched == 0 and res.n_walls_matched == 2
        assert res.position_valid is valid and res.n_ends_matched == (1 if valid else 0)
        assert abs(res.pose[1] - truth[1]) < 2e-3
        along = abs(res.pose[0] - truth[0])
        assert (along < 0.02) if valid else (abs(along - 0.3) < 1e-6)


def test_the_end_is_half_a_beam_gap_beyond_the_last_return() -> None:
    # The wall's end lies between the last return and the next beam's crossing of the wall line:
    # the midpoint, with the uniform distribution's variance gap^2 / 12 along the line.
    truth = np.array([21.0, 1.0, 0.0])
    ranges = cast(DOOR_WALLS, truth, URG, max_range=4.0)
    loc = corridor_localizer(0.4)
    lines, _ = loc.features(ranges, URG)
    points, var = loc.open_ends(lines, ranges, URG, 0.0, 0.0)
    (k, side), *rest = np.argwhere(np.isfinite(var))
    assert not rest  # the one wall end in view; the other lines run out of range or the view
    hits = np.flatnonzero(ranges > 0)
    b = hits[np.abs(URG[hits] - np.arctan2(-1.0, 1.0)).argmin()]  # about the end, 45 deg left
    # The exact last beam on the wall y = 0 (heading frame y = -1) before x = 22 (1 m ahead).
    near = range(b - 40, b + 40)
    on_wall = [i for i in near if ranges[i] > 0 and abs(ranges[i] * math.sin(URG[i]) + 1) < 1e-9]
    last = max(on_wall, key=lambda i: ranges[i] * math.cos(URG[i]))
    x_last = ranges[last] * math.cos(URG[last])
    step = 1 if math.cos(URG[last + 1]) * -1.0 / math.sin(URG[last + 1]) > x_last else -1
    x_next = -math.cos(URG[last + step]) / math.sin(URG[last + step])
    assert x_last <= 1.0 <= x_next
    np.testing.assert_allclose(points[k, side], [0.5 * (x_last + x_next), -1.0], atol=1e-9)
    np.testing.assert_allclose(var[k, side], (x_next - x_last) ** 2 / 12.0, rtol=1e-9)


def test_an_occluded_or_out_of_range_end_stays_closed() -> None:
    # A 0.4 m box between the vehicle and the wall's end hides the end (its shadow on the wall
    # runs from x = 21.36 m past 22 m): the beams beyond the wall line's last return read the
    # box, nearer, so that end is closed; the box's own free ends are open. From 18 m the wall's
    # continuation leaves the 4 m range before its end: closed too. Then the along-track error
    # stays (nothing else fixes it).
    box = polygon([[21.1, 0.3], [21.5, 0.3], [21.5, 0.7], [21.1, 0.7]])
    cases = ((np.concatenate([DOOR_WALLS, box]), (20.5, 1.0, 0.0)), (DOOR_WALLS, (18.0, 1.0, 0.0)))
    for scene, truth in cases:
        ranges = cast(scene, truth, URG, max_range=4.0)
        loc = corridor_localizer(0.4)
        lines, _ = loc.features(ranges, URG)
        _, var = loc.open_ends(lines, ranges, URG, 0.0, 0.0)
        facing = [abs(ln.alpha + math.pi / 2) < 0.01 and abs(ln.r - 1) < 0.01 for ln in lines]
        wall = np.flatnonzero(facing)
        assert len(wall) == 1 and np.all(np.isinf(var[wall])), truth
        loc.reset(np.add(truth, [0.3, 0.0, 0.0]))
        res = loc.update(ranges, URG)
        assert res.n_ends_matched == 0 and abs(res.pose[0] - truth[0] - 0.3) < 1e-6
