"""The wall follower's passage bridges, on synthetic scans and plans with known answers.

A box standing less than twice the set distance (2 x 1.4 m) from the followed wall leaves a
passage in which 1.4 m cannot be held from both; the route of ``bench/wallfollow_variety.py``
(the free space eroded by 1.4 m, here computed with shapely in the test) goes round the box's far
side. :func:`~baselines.agents.wall_follow.bridge_passages` bridges such a passage, so the
follower goes round it too. The guidance is flown as a point (its velocity reference plus its
position reference per second, its heading change at 1.5 per second) through the plan, each
step's scan cast analytically from the plan's faces, so the truth is the plan's geometry alone.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, box

from baselines.agents import wall_follow
from baselines.agents.base import AgentError
from baselines.agents.wall_follow import WallFollowAgent, bridge_passages, nearest_structure
from baselines.geometry import LaserGeometry

FOV = math.radians(270.0)
N_BEAMS = 1081
ANGLES = np.linspace(-FOV / 2, FOV / 2, N_BEAMS)
SET_DISTANCE = 1.4


def _agent(**kwargs: float) -> WallFollowAgent:
    laser = LaserGeometry(ANGLES, np.eye(3), np.zeros(3), 30.0)
    agent = WallFollowAgent("quadrotor", 0.02, laser, 101325.0, **kwargs)  # type: ignore[arg-type]
    agent.planner = None  # the potential field only steers far from everything
    return agent


def _faces(polys: list) -> np.ndarray:
    """The polygons' edges, shape ``(m, 2, 2)`` (plan frame: ``x`` north, ``y`` east) [m]."""
    out = []
    for p in polys:
        c = np.asarray(p.exterior.coords)
        out += [(c[i], c[i + 1]) for i in range(len(c) - 1)]
    return np.array(out, dtype=np.float64)


def _cast(faces: np.ndarray, position: np.ndarray, yaw: float, max_range: float = 30.0) -> np.ndarray:
    """The returns of the 270-deg scan from ``position`` with heading ``yaw`` (from north to east)
    on ``faces``, heading frame (``x`` forward, ``y`` right), beam order; misses dropped [m]."""
    a = yaw + ANGLES
    d = np.stack([np.cos(a), np.sin(a)], axis=1)
    p1 = faces[:, 0] - position
    e = faces[:, 1] - faces[:, 0]
    den = -d[:, None, 0] * e[None, :, 1] + d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (-p1[None, :, 0] * e[None, :, 1] + p1[None, :, 1] * e[None, :, 0]) / den
        u = (d[:, None, 0] * p1[None, :, 1] - d[:, None, 1] * p1[None, :, 0]) / den
    hit = (np.abs(den) > 1e-12) & (t > 0.0) & (u >= 0.0) & (u <= 1.0)
    r = np.where(hit, t, np.inf).min(axis=1)
    keep = r < max_range
    return np.stack([r[keep] * np.cos(ANGLES[keep]), r[keep] * np.sin(ANGLES[keep])], axis=1)


def _room(gap: float) -> list:
    """A 16 x 12 m room (inner faces x = 0, 16, y = 0, 12) and a 1 x 0.6 m box ``gap`` m east of
    the west wall, north from x = 7 m."""
    t = 0.2
    walls = [
        box(-t, -t, 16 + t, 0),
        box(-t, 12, 16 + t, 12 + t),
        box(-t, -t, 0, 12 + t),
        box(16, -t, 16 + t, 12 + t),
    ]
    return [*walls, box(7.0, gap, 8.0, gap + 0.6)]


def _fly(agent: WallFollowAgent, polys: list, duration: float = 24.0, dt: float = 0.05) -> np.ndarray:
    """The guidance flown as a point from 1.4 m off the west wall heading north: positions ``(n, 2)``."""
    faces = _faces(polys)
    agent.reset()
    agent.t0 = 0.0
    position, yaw = np.array([3.0, SET_DISTANCE]), 0.0
    out = []
    for k in range(round(duration / dt)):
        agent.t = 5.0 + k * dt  # cruising
        p_ref, v_ref, dpsi = agent.guidance(_cast(faces, position, yaw), np.zeros(0))
        v = np.asarray(v_ref) + np.asarray(p_ref)
        c, s = math.cos(yaw), math.sin(yaw)
        position = position + dt * np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
        yaw += dt * 1.5 * dpsi
        out.append(position.copy())
    return np.array(out)


def _route(polys: list) -> shapely.LineString:
    """The free space eroded by the set distance, its outer boundary (the bench's route)."""
    free = box(0.0, 0.0, 16.0, 12.0).difference(shapely.union_all(polys))
    return free.buffer(-SET_DISTANCE, quad_segs=16).exterior


@pytest.mark.parametrize("gap", [1.6, 2.0, 2.5])
def test_a_box_nearer_the_wall_than_twice_the_distance_is_gone_round_on_the_route(gap: float) -> None:
    polys = _room(gap)
    route, solid = _route(polys), shapely.union_all(polys)
    path = _fly(_agent(), polys)
    off = np.array([route.distance(Point(*p)) for p in path])
    clearance = np.array([solid.distance(Point(*p)) for p in path])
    beside = (path[:, 0] > 7.0) & (path[:, 0] < 8.0)  # abeam of the box
    assert beside.any()
    # Round the box's far side, 1.4 m from its east face, and along the route all the way.
    np.testing.assert_allclose(path[beside, 1], gap + 0.6 + SET_DISTANCE, atol=0.1)
    # (The point rounds the route's square inside corners, 0.33 m off at most.)
    assert np.sqrt(np.mean(off**2)) < 0.15 and np.max(off) < 0.4 and clearance.min() > 1.2
    # Holding the passage's middle instead (no bridges): over 1 m off the route abeam of the
    # box, as near as the middle of the gap to both. (The 1.6 m gap's box is 0.2 m to the side
    # of the path at 1.4 m, within the 0.5 m the wall ahead is looked for in: gone round alike.)
    before = _fly(_agent(min_passage=0.0), polys)
    abeam = (before[:, 0] > 7.0) & (before[:, 0] < 8.0)
    if gap - SET_DISTANCE > 0.5:
        assert np.all(before[abeam, 1] < gap)  # between the box and the wall
        assert max(route.distance(Point(*p)) for p in before[abeam]) > 1.0
        assert min(solid.distance(Point(*p)) for p in before) < 0.5 * gap + 0.05


def test_a_passage_wider_than_twice_the_distance_is_not_bridged() -> None:
    polys = _room(3.0)
    faces = _faces(polys)
    for x in (3.0, 5.0, 7.5):
        assert len(bridge_passages(_cast(faces, np.array([x, SET_DISTANCE]), 0.0), 2.0 * SET_DISTANCE)) == 0
    # Flown between the box and the wall, as without the rule, 1.4 m from the wall.
    path = _fly(_agent(), polys, duration=16.0)
    np.testing.assert_array_equal(path, _fly(_agent(min_passage=0.0), polys, duration=16.0))
    beside = (path[:, 0] > 7.0) & (path[:, 0] < 8.0)
    np.testing.assert_allclose(path[beside, 1], SET_DISTANCE, atol=0.05)


def test_the_bridges_lie_in_the_gap_on_the_closing_discs_arcs() -> None:
    # From 3 m south of the box's front, 1.4 m off the wall: the passage between the box's west
    # face (y = 1.8, x = 7..8) and the wall (y = 0) is bridged by arcs of radius 1.4 through
    # both ends, bulging away from the vehicle: the structure closed by a disc of 1.4 m, whose
    # boundary across the passage's mouth is the arc centred 1.07 m south of it.
    position = np.array([4.0, SET_DISTANCE])
    pts = bridge_passages(_cast(_faces(_room(1.8)), position, 0.0), 2.0 * SET_DISTANCE)
    assert len(pts) > 50
    plan = pts + position  # heading north: the heading frame's (x, y) is the plan's (north, east)
    sagitta = SET_DISTANCE - math.sqrt(SET_DISTANCE**2 - 0.9**2)  # of the 1.8 m chord: 0.33 m
    assert np.all((plan[:, 1] > 0.0) & (plan[:, 1] < 1.8 + 1e-9))  # between the wall and the box
    # Along the wall from the box's front (less s where s^2 / 2 g, the wall return's distance to
    # the box corner beyond 1.8 m, is within the 0.02 m tolerance: s < 0.27 m) to its back.
    assert np.all((plan[:, 0] > 7.0 - 0.28) & (plan[:, 0] < 8.0 + sagitta + 0.02))
    middle = plan[np.abs(plan[:, 1] - 0.9) < 0.1]
    assert middle[:, 0].min() == pytest.approx(7.0 + sagitta, abs=0.08)


def test_doors_and_narrow_passages_the_vehicle_is_in_keep_their_guidance() -> None:
    # A 1.95 m door in the wall ahead (closed by the openings rule), a 3.2 m one (open), and a
    # 2.2 m corridor the vehicle is in (both walls abeam: the passage's middle held): the same
    # guidance as without bridges.
    agent, plain = _agent(), _agent(min_passage=0.0)
    for a in (agent, plain):
        a.t, a.t0 = 10.0, 0.0
    t = 0.2
    for width in (1.95, 3.2):
        walls = [box(-3.0, -1.4 - t, 2.0, -1.4), box(2.0, -1.4 - t, 2.0 + t, -0.5)]
        walls += [box(2.0, -0.5 + width, 2.0 + t, 8.0), box(6.0, -8.0, 6.0 + t, 8.0)]
        scan = _cast(_faces(walls), np.zeros(2), 0.0)
        for got, want in zip(
            agent.guidance(scan, np.zeros(0)), plain.guidance(scan, np.zeros(0)), strict=True
        ):
            np.testing.assert_allclose(got, want, atol=1e-9)
    corridor = [box(-6.0, -1.1 - t, 10.0, -1.1), box(-6.0, 1.1, 10.0, 1.1 + t)]  # open at both ends
    scan = _cast(_faces(corridor), np.zeros(2), 0.0)
    assert len(bridge_passages(scan, 2.8)) > 0  # the corridor's far end would be bridged
    for got, want in zip(agent.guidance(scan, np.zeros(0)), plain.guidance(scan, np.zeros(0)), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-12)
    assert agent.bridged == 0


def test_at_a_passages_mouth_the_bridge_stays(monkeypatch: pytest.MonkeyPatch) -> None:
    # 1.4 m off the wall and 1.25 m from the corner of a box 2 m from the wall, heading north
    # (turning in front of the box, a little inside the route): the corner is 29 deg to the
    # right. Taken for the passage's other side (20-160 deg, as the squeeze measures it) the
    # box would put the vehicle in a passage under 2.8 m, and it would stop bridging and fly
    # in; abeam (45-135 deg) nothing is near on the right.
    agent = _agent()
    agent.t, agent.t0 = 10.0, 0.0
    x = 7.0 - math.sqrt(1.25**2 - 0.6**2)
    scan = _cast(_faces(_room(2.0)), np.array([x, SET_DISTANCE]), 0.0)
    wall = nearest_structure(scan, "left")
    corner = nearest_structure(scan, "right", sector=(-2.8, -0.35))
    assert wall is not None and corner is not None
    assert wall[0] == pytest.approx(SET_DISTANCE, abs=0.01) and wall[0] + corner[0] < 2.0 * SET_DISTANCE
    agent.guidance(scan, np.zeros(0))
    assert agent.bridged > 0
    monkeypatch.setattr(wall_follow, "_ABEAM_SECTOR", (-2.8, -0.35))  # the squeeze's sectors
    agent.guidance(scan, np.zeros(0))
    assert agent.bridged == 0


def test_bad_settings_are_errors() -> None:
    with pytest.raises(AgentError, match="min_passage"):
        _agent(min_passage=0.1)
    with pytest.raises(AgentError, match="min_jump"):
        bridge_passages(np.zeros((3, 2)), 0.2)
