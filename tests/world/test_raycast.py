"""The fast Embree caster against PyBullet's rayTestBatch and against analytic ranges."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_envs.frames import euler_to_rotation
from uav_envs.maps import Box, Cylinder, FloorPlan, load_floor_plan, packaged_floor_plans
from uav_envs.sensors.laser import Laser, LaserMount
from uav_envs.state import VehicleState
from uav_envs.world import MovingBoxes, World
from uav_envs.world.mesh import scene_mesh, solid_mesh

#: A small room exercising every kind of geometry: a window and a door, a cylinder pillar,
#: a rotated box pillar, a table top floating at 0.70-0.75 m, and a ceiling.
TEST_PLAN = {
    "name": "test_room",
    "description": "ray-casting test room",
    "bounds": {"x": [0.0, 10.0], "y": [0.0, 8.0], "height": [0.0, 3.0]},
    "ceiling": 3.0,
    "walls": [
        {
            "points": [[0, 0], [10, 0], [10, 8], [0, 8], [0, 0]],
            "thickness": 0.2,
            "height": 3.0,
            "openings": [
                {"segment": 1, "offset": 3.0, "width": 1.2, "bottom": 0.9, "top": 2.0, "kind": "window"},
                {"segment": 0, "offset": 4.0, "width": 0.9, "bottom": 0.0, "top": 2.0, "kind": "door"},
            ],
        }
    ],
    "pillars": [
        {"shape": "cylinder", "center": [6.0, 5.0], "radius": 0.3, "height": 3.0},
        {"shape": "box", "center": [3.0, 6.0], "size": [0.5, 0.5], "yaw_deg": 30, "height": 3.0},
    ],
    "obstacles": [
        {
            "name": "table",
            "shape": "box",
            "center": [3.0, 3.0],
            "size": [1.2, 0.6],
            "yaw_deg": 15,
            "z": [0.7, 0.75],
        },
        {"name": "stool", "shape": "cylinder", "center": [7.5, 2.0], "radius": 0.2, "z": [0.0, 0.45]},
    ],
    "starts": {"hover": {"position": [2.0, 2.0], "height": 1.0, "yaw_deg": 0}},
}


def _plans() -> list[FloorPlan]:
    return [FloorPlan.from_dict(TEST_PLAN), *(load_floor_plan(n) for n in packaged_floor_plans())]


@pytest.fixture(scope="module", params=_plans(), ids=lambda p: p.name)
def world(request):
    w = World(request.param)
    yield w
    w.close()


def _free_points(plan: FloorPlan, rng: np.random.Generator, n: int) -> np.ndarray:
    (x0, x1), (y0, y1), (h0, h1) = plan.bounds
    top = min(h1, plan.ceiling if plan.ceiling is not None else h1)
    out: list[np.ndarray] = []
    while len(out) < n:
        p = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), -rng.uniform(h0 + 0.05, top - 0.05)])
        if plan.is_free(p, clearance=0.02):
            out.append(p)
    return np.array(out)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _surface_targets(plan: FloorPlan, rng: np.random.Generator, per_solid: int) -> np.ndarray:
    """Points inside pillars and obstacles and in door/window openings, NED."""
    targets = []
    for s in plan.solids:
        if s.kind not in ("pillar", "obstacle"):
            continue
        for _ in range(per_solid):
            if isinstance(s, Box):
                c, sn = math.cos(s.yaw), math.sin(s.yaw)
                a, b = rng.uniform(-0.45, 0.45, 2) * np.array([s.length, s.width])
                xy = np.array(s.center) + np.array([c * a - sn * b, sn * a + c * b])
            else:
                xy = np.array(s.center) + rng.uniform(-0.6, 0.6, 2) * s.radius
            targets.append([xy[0], xy[1], -rng.uniform(s.z_min, s.z_max)])
    for wall in plan.walls:
        pts = np.asarray(wall.points, dtype=np.float64)
        for o in wall.openings:
            a, b = pts[o.segment], pts[o.segment + 1]
            u = (b - a) / np.linalg.norm(b - a)
            for _ in range(per_solid):
                xy = a + u * (o.offset + rng.uniform(0.05, 0.95) * o.width)
                targets.append([xy[0], xy[1], -rng.uniform(o.bottom + 0.02, o.top - 0.02)])
    return np.array(targets).reshape(-1, 3)


def test_embree_agrees_with_pybullet_on_random_rays(world) -> None:
    """Random rays from free space, in all directions: floor, ceiling, walls, windows, pillars."""
    rng = np.random.default_rng(10)
    origins = np.repeat(_free_points(world.plan, rng, 100), 20, axis=0)
    dirs = _unit(rng.normal(size=origins.shape))
    fast = world.cast(origins, dirs, 50.0, backend="embree")
    ref = world.cast(origins, dirs, 50.0, backend="pybullet")
    np.testing.assert_array_equal(np.isinf(fast), np.isinf(ref))
    finite = np.isfinite(ref)
    assert finite.mean() > 0.5
    np.testing.assert_allclose(fast[finite], ref[finite], rtol=0.0, atol=1e-3)


def test_embree_agrees_with_pybullet_on_aimed_rays(world) -> None:
    """Rays aimed at pillars, table tops, stools and through doors and windows."""
    rng = np.random.default_rng(11)
    targets = _surface_targets(world.plan, rng, 40)
    if len(targets) == 0:
        pytest.skip(f"plan {world.plan.name} has no pillars, obstacles or openings")
    origins = _free_points(world.plan, rng, len(targets))
    dirs = _unit(targets - origins)
    fast = world.cast(origins, dirs, 100.0, backend="embree")
    ref = world.cast(origins, dirs, 100.0, backend="pybullet")
    np.testing.assert_array_equal(np.isinf(fast), np.isinf(ref))
    finite = np.isfinite(ref)
    np.testing.assert_allclose(fast[finite], ref[finite], rtol=0.0, atol=1e-3)


def _crease_edges(plan: FloorPlan) -> tuple[np.ndarray, np.ndarray, float]:
    """The mesh edges where the surface folds (not face diagonals) and the longest triangle side.

    Returns:
        Edge end points, shape ``(m, 3)`` each, and the longest side of any triangle [m].
    """
    starts, ends = [], []
    longest = 0.0
    for solid in plan.solids:
        v, t = solid_mesh(solid)
        longest = max(longest, float(np.linalg.norm(v[t] - v[np.roll(t, 1, axis=1)], axis=2).max()))
        normals = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        faces: dict[tuple[int, int], list[int]] = {}
        for k, tri in enumerate(t):
            for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
                faces.setdefault((min(a, b), max(a, b)), []).append(k)
        for (a, b), ks in faces.items():
            if len(ks) != 2 or abs(normals[ks[0]] @ normals[ks[1]]) < 1.0 - 1e-9:
                starts.append(v[a])
                ends.append(v[b])
    return np.array(starts), np.array(ends), longest


def _segment_distances(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Shortest distance from the segment ``p0 p1`` (3,) to each segment ``q0 q1`` (m, 3)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e, f = d1 @ d1, np.einsum("ij,ij->i", d2, d2), np.einsum("ij,ij->i", d2, r)
    b, c = d2 @ d1, r @ d1
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12 * a * e, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (b * s + f) / e
        s = np.where(t < 0.0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a, 0.0, 1.0), s))
        t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm((p0 + s[:, None] * d1) - (q0 + t[:, None] * d2), axis=1)


def _free_poses(plan: FloorPlan, rng: np.random.Generator, n: int) -> list[VehicleState]:
    """Free positions at least 0.3 m from every solid, random yaw, roll and pitch up to 0.3 rad."""
    poses: list[VehicleState] = []
    while len(poses) < n:
        p = _free_points(plan, rng, 1)[0]
        if plan.is_free(p, clearance=0.3):
            euler = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-math.pi, math.pi))
            poses.append(VehicleState.from_euler(position=p, euler=euler))
    return poses


@pytest.mark.parametrize(
    "laser",
    [
        Laser("URG-04LX", mount=LaserMount.bottom_centre_inverted()),
        Laser("UTM-30LX", mount=LaserMount.top_centre()),
        Laser.height_scanner("UTM-30LX"),
        Laser.rotating_scanner("UTM-30LX"),
    ],
    ids=["URG-04LX inverted", "UTM-30LX top", "height scanner", "rotating scanner"],
)
def test_embree_agrees_with_pybullet_on_full_scans(world, laser) -> None:
    """Whole laser scans (their ray generation included) from several free poses of each plan."""
    rng = np.random.default_rng(13)
    poses = _free_poses(world.plan, rng, 8)
    edge_a, edge_b, longest = _crease_edges(world.plan)
    # Bullet's triangle ray test (btTriangleRaycastCallback) accepts hits up to about 1e-4 of a
    # triangle's size outside its edges (3 mm on the 30 m walls of hall_pillars), so near an
    # edge of a solid the reference itself is that far off.
    edge_tol = 1e-3 + 1e-4 * longest
    returns = grazing = 0
    for k, state in enumerate(poses):
        t = 0.37 * k  # turns the rotating scanner's servo
        origin, dirs = laser.rays(state, t)
        fast = world.cast(origin, dirs, laser.max_range, backend="embree")
        ref = world.cast(origin, dirs, laser.max_range, backend="pybullet")
        assert fast.shape == (laser.n_beams,)
        both_inf = np.isinf(fast) & np.isinf(ref)
        with np.errstate(invalid="ignore"):
            agree = both_inf | (np.abs(fast - ref) <= 1e-3)
        # A beam may disagree only where it passes within edge_tol of an edge of a solid, where
        # hit or miss (or which face) flips within the tolerance of either caster.
        for i in np.flatnonzero(~agree):
            reach = min(laser.max_range, max(x for x in (fast[i], ref[i]) if math.isfinite(x)) + 0.01)
            gap = _segment_distances(origin, origin + reach * dirs[i], edge_a, edge_b).min()
            assert gap < edge_tol, (
                f"pose {k} beam {i}: embree {fast[i]}, pybullet {ref[i]}, edge {gap} m away"
            )
            grazing += 1
        assert np.all(fast[np.isfinite(fast)] <= laser.max_range)
        returns += int(np.isfinite(ref).sum())
    assert returns > 0.2 * len(poses) * laser.n_beams
    assert grazing <= 0.002 * len(poses) * laser.n_beams


def test_max_range_cuts_hits_beyond_it(room) -> None:
    """A hit beyond ``max_range`` is ``inf``, one inside it is kept, for both casters."""
    o, d = np.array([2.0, 2.0, -1.0]), np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 1.9 m, 1.0 m
    for backend in ("embree", "pybullet"):
        for max_range, expected in [(1.89, [np.inf, 1.0]), (1.91, [1.9, 1.0]), (0.99, [np.inf, np.inf])]:
            got = room.cast(o, d, max_range=max_range, backend=backend)
            np.testing.assert_allclose(got, expected, atol=1e-5, err_msg=f"{backend} {max_range}")
        # Changing the range back and forth (the fast caster keeps its last ray length).
        assert math.isinf(room.cast(o, d, 1.89, backend=backend)[0])
        assert room.cast(o, d, backend=backend)[0] == pytest.approx(1.9, abs=1e-5)
    with pytest.raises(ValueError, match="max_range"):
        room.cast(o, d, max_range=-1.0)


@pytest.fixture(scope="module")
def room():
    w = World(FloorPlan.from_dict(TEST_PLAN))
    yield w
    w.close()


@pytest.mark.parametrize("backend", ["embree", "pybullet"])
def test_analytic_ranges_in_the_test_room(room, backend) -> None:
    # (origin, direction, expected distance): wall inner faces at x = 0.1 and 9.9, y = 0.1 and 7.9.
    cases = [
        ((2.0, 2.0, -1.0), (-1.0, 0.0, 0.0), 1.9),  # south wall
        ((2.0, 2.0, -1.0), (0.0, 0.0, 1.0), 1.0),  # floor
        ((2.0, 2.0, -1.0), (0.0, 0.0, -1.0), 2.0),  # ceiling at 3 m
        ((3.0, 3.0, -1.5), (0.0, 0.0, 1.0), 0.75),  # table top at 0.75 m
        ((3.0, 3.0, -0.5), (0.0, 0.0, 1.0), 0.5),  # under the table: the floor
        ((3.0, 3.0, -0.2), (0.0, 0.0, -1.0), 0.5),  # table bottom at 0.70 m
        ((9.0, 3.0, -0.5), (1.0, 0.0, 0.0), 0.9),  # below the window sill
        ((9.0, 3.0, -2.5), (1.0, 0.0, 0.0), 0.9),  # above the lintel
        ((6.0, 3.0, -1.0), (0.0, 1.0, 0.0), 2.0 - 0.3),  # the cylinder's prism vertex on +y... see below
    ]
    for origin, direction, expected in cases[:-1]:
        d = room.cast(np.array([origin]), np.array([direction]), backend=backend)[0]
        assert d == pytest.approx(expected, abs=1e-5), (origin, direction)
    # Through the window (sill 0.9 m, lintel 2.0 m at y 3..4.2): nothing within 20 m horizontally.
    assert math.isinf(room.cast([[9.0, 3.6, -1.5]], [[1.0, 0.0, 0.0]], 20.0, backend=backend)[0])
    # Through the door at y = 0 (x from 4 to 4.9): the ray leaves the room.
    assert math.isinf(room.cast([[4.45, 2.0, -1.0]], [[0.0, -1.0, 0.0]], 20.0, backend=backend)[0])


def test_cylinder_prism_is_within_its_sagitta_of_the_circle(room) -> None:
    """Rays towards the pillar's axis hit between r cos(pi / n) and r from the axis."""
    from uav_envs.maps.geometry import CYLINDER_SIDES

    c = np.array([6.0, 5.0])
    r = 0.3
    a = np.linspace(0.0, 2.0 * math.pi, 360, endpoint=False)
    origins = np.column_stack([c[0] + 2.0 * np.cos(a), c[1] + 2.0 * np.sin(a), np.full_like(a, -1.2)])
    dirs = np.column_stack([-np.cos(a), -np.sin(a), np.zeros_like(a)])
    d = room.cast(origins, dirs)
    radial = 2.0 - d
    assert np.all(radial <= r + 1e-6)
    assert np.all(radial >= r * math.cos(math.pi / CYLINDER_SIDES) - 1e-6)
    assert r * (1.0 - math.cos(math.pi / CYLINDER_SIDES)) < 1e-3


def test_max_range_and_shapes(room) -> None:
    d = room.cast(np.array([2.0, 2.0, -1.0]), np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), max_range=1.5)
    assert d.shape == (2,) and d.dtype == np.float64
    assert math.isinf(d[0]) and d[1] == pytest.approx(1.0, abs=1e-6)
    with pytest.raises(ValueError, match="directions"):
        room.cast(np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="origins"):
        room.cast(np.zeros((2, 3)), np.ones((3, 3)))
    with pytest.raises(KeyError, match="known"):
        room.caster("optix")


def test_mesh_triangulates_solids_exactly() -> None:
    box = Box((1.0, 2.0), 2.0, 1.0, 0.3, 0.5, 1.5, "obstacle", "b")
    v, t = solid_mesh(box)
    assert v.shape == (8, 3) and t.shape == (12, 3)
    # The box's vertices are its footprint corners at both heights (NED z = -height).
    np.testing.assert_allclose(np.sort(v[:, 2]), [-1.5] * 4 + [-0.5] * 4)
    # Total face area of a box: 2 (lw + lh + wh).
    tri = v[t]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    assert area == pytest.approx(2 * (2.0 * 1.0 + 2.0 * 1.0 + 1.0 * 1.0))
    cyl = Cylinder((0.0, 0.0), 0.5, 0.0, 2.0, "pillar", "c")
    v, t = solid_mesh(cyl, sides=12)
    assert v.shape == (24, 3) and t.shape == (44, 3)
    np.testing.assert_allclose(np.hypot(v[:, 0], v[:, 1]), 0.5)
    verts, tris, owner = scene_mesh([box, cyl], sides=12)
    assert len(verts) == 32 and len(tris) == 56 and owner.tolist() == [0] * 12 + [1] * 44


def test_moving_boxes_seen_by_both_casters(room) -> None:
    room.add_moving_box("crate", size=(1.0, 0.6, 1.2), position=(5.0, 4.0, -1.0), euler=(0.2, -0.1, 0.6))
    room.add_moving_box("door", size=(0.9, 0.05, 2.0), position=(4.45, 0.1, -1.0))
    try:
        rng = np.random.default_rng(12)
        for pose in [((5.0, 4.0, -1.0), (0.2, -0.1, 0.6)), ((4.0, 5.5, -1.8), (0.0, 0.4, -1.0))]:
            room.set_moving_pose("crate", *pose)
            centre = np.asarray(pose[0])
            origins = _free_points(room.plan, rng, 300)
            keep = np.array([np.linalg.norm(o - centre) > 1.0 for o in origins])
            origins = origins[keep]
            dirs = _unit(centre + rng.uniform(-0.6, 0.6, size=origins.shape) - origins)
            fast = room.cast(origins, dirs, backend="embree")
            ref = room.cast(origins, dirs, backend="pybullet")
            np.testing.assert_allclose(fast, ref, rtol=0.0, atol=1e-3)
        # Analytic: an axis-aligned pose, the ray along +x hits the face at x = 4.5.
        room.set_moving_pose("crate", (5.0, 4.0, -1.0), euler=(0.0, 0.0, 0.0))
        for backend in ("embree", "pybullet"):
            assert room.cast([[2.0, 4.0, -1.0]], [[1.0, 0.0, 0.0]], backend=backend)[0] == pytest.approx(2.5)
            # The closed door blocks the doorway.
            assert room.cast([[4.45, 2.0, -1.0]], [[0.0, -1.0, 0.0]], 20.0, backend=backend)[
                0
            ] == pytest.approx(2.0 - 0.125)
    finally:
        room.remove_moving_box("crate")
        room.remove_moving_box("door")
    assert math.isinf(room.cast([[4.45, 2.0, -1.0]], [[0.0, -1.0, 0.0]], 20.0)[0])


def test_moving_boxes_analytic_edge_cases() -> None:
    boxes = MovingBoxes()
    boxes.add("b", (0.5, 0.5, 0.5), (0.0, 0.0, 0.0), euler_to_rotation(0.0, 0.0, 0.0))
    o = np.array([[-2.0, 0.0, 0.0], [-2.0, 0.5, 0.0], [-2.0, 0.6, 0.0], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    d = np.array([[1.0, 0.0, 0.0]] * 5)
    # Through the centre; in the plane of a face (grazing, counts as a hit); parallel outside;
    # starting inside (0); pointing away.
    np.testing.assert_allclose(boxes.cast(o, d), [1.5, 1.5, np.inf, 0.0, np.inf])
    with pytest.raises(ValueError, match="already"):
        boxes.add("b", (1, 1, 1), (0, 0, 0), np.eye(3))


def test_shared_origin_layouts_and_alternating_sizes_give_the_same_ranges(room) -> None:
    """One origin or one per ray, row- or column-major directions, scans of two sizes in turn."""
    rng = np.random.default_rng(14)
    origin = np.array([2.0, 2.0, -1.2])
    small = _unit(rng.normal(size=(683, 3)))
    large = _unit(rng.normal(size=(1081, 3)))
    first = room.cast(origin, small, 4.0)
    for _ in range(2):
        big = room.cast(origin, large, 30.0)
        np.testing.assert_array_equal(room.cast(np.tile(origin, (1081, 1)), large, 30.0), big)
        np.testing.assert_array_equal(room.cast(origin, np.asfortranarray(large), 30.0), big)
        np.testing.assert_array_equal(room.cast(origin, small, 4.0), first)
    # The 4 m cut keeps exactly the hits the 30 m cast finds within 4 m.
    far = room.cast(origin, small, 30.0)
    np.testing.assert_array_equal(np.isfinite(first), far <= 4.0)
    np.testing.assert_array_equal(first[np.isfinite(first)], far[far <= 4.0])
    ref = room.cast(origin, large, 30.0, backend="pybullet")
    np.testing.assert_allclose(big, ref, atol=1e-3)
