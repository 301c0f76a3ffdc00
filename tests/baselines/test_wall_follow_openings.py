"""The wall follower's openings rule and its scan-match normals, on synthetic scans with known answers.

- :func:`~baselines.agents.wall_follow.close_openings`: a door narrower than the limit in a
  wall reads as that wall (every return on the wall line), a wider one and a pillar standing off
  a wall are left as they are; the guidance before a closed door is the guidance before the
  plain wall.
- The scan match (the agent's ``icp_config``) in a 3.1 x 6.2 m room, the UTM-30LX's 0.25 deg
  beams and 30 mm range noise, the vehicle turning on the spot: the measured translation is
  zero within a centimetre (7-neighbour normals, as before, are several times worse).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from baselines.agents.base import AgentError
from baselines.agents.wall_follow import WallFollowAgent, close_openings
from baselines.geometry import LaserGeometry
from baselines.odometry.icp import Icp

FOV = math.radians(270.0)
N_BEAMS = 1081


def _cast(
    segments: list[tuple[tuple[float, float], tuple[float, float]]],
    n: int = N_BEAMS,
    fov: float = FOV,
    sigma: float = 0.0,
    seed: int = 0,
) -> np.ndarray:
    """Returns of beams from the origin (``x`` forward, ``y`` right) on line segments, in beam order.

    Beams that hit nothing are dropped, as the levelled scan drops them. Shape ``(k, 2)`` [m].
    """
    rng = np.random.default_rng(seed)
    out = []
    for a in np.linspace(-fov / 2, fov / 2, n):
        d = np.array([math.cos(a), math.sin(a)])
        best = math.inf
        for (x1, y1), (x2, y2) in segments:
            e = np.array([x2 - x1, y2 - y1])
            m = np.array([[d[0], -e[0]], [d[1], -e[1]]])
            if abs(np.linalg.det(m)) < 1e-12:
                continue
            t, u = np.linalg.solve(m, np.array([x1, y1]))
            if t > 0.0 and 0.0 <= u <= 1.0:
                best = min(best, t)
        if math.isfinite(best):
            out.append((best + sigma * rng.standard_normal()) * d)
    return np.array(out)


def _door_ahead(width: float, far: float = 6.0) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """A wall 2 m ahead (``x = 2``) with a door from ``y = -0.5`` of ``width``, a wall ``far`` ahead
    behind it, and the followed wall 1.4 m on the left (``y = -1.4``)."""
    return [
        ((2.0, -1.4), (2.0, -0.5)),
        ((2.0, -0.5 + width), (2.0, 8.0)),
        ((far, -8.0), (far, 8.0)),
        ((-3.0, -1.4), (2.0, -1.4)),
    ]


@pytest.mark.parametrize("sigma", [0.0, 0.03])
def test_a_door_narrower_than_the_limit_reads_as_the_wall(sigma: float) -> None:
    pts = _cast(_door_ahead(1.95), sigma=sigma)
    through = pts[:, 0] > 3.0
    assert through.sum() > 50  # the scan sees through the door
    out = close_openings(pts, 2.8)
    assert out.shape[0] > pts.shape[0]  # points added across the door
    # Every return is now on the wall line x = 2 or the followed wall, none beyond it.
    assert np.all(out[:, 0] < 2.0 + 4 * sigma + 0.02)
    moved = out[: len(pts)][through]
    np.testing.assert_allclose(moved[:, 0], 2.0, atol=4 * sigma + 0.02)
    # The added points span the door (-0.5 .. 1.45) on the line.
    added = out[len(pts) :]
    np.testing.assert_allclose(added[:, 0], 2.0, atol=4 * sigma + 0.02)
    assert added[:, 1].min() < -0.4 and added[:, 1].max() > 1.3


def test_a_door_in_a_thick_wall_near_a_corner_seen_from_within_its_width_is_closed() -> None:
    # generated_1's door: a 0.2 m thick wall 0.9 m ahead, its 1.95 m door from y = -0.75 to
    # 1.2 (the vehicle within its width sees both reveals), 0.75 m of wall between the door and
    # the corner with the followed wall (y = -1.5); the next room's wall 5 m ahead.
    segs = [
        ((0.9, -1.5), (0.9, -0.75)),  # the short piece's face
        ((0.9, -0.75), (1.1, -0.75)),  # its reveal
        ((0.9, 1.2), (0.9, 6.0)),  # the face beyond the door
        ((0.9, 1.2), (1.1, 1.2)),  # its reveal
        ((5.0, -8.0), (5.0, 8.0)),
        ((-4.0, -1.5), (0.9, -1.5)),  # the followed wall
    ]
    pts = _cast(segs, sigma=0.03, seed=2)
    assert np.sum(pts[:, 0] > 2.0) > 50
    out = close_openings(pts, 2.8)
    assert np.all(out[:, 0] < 1.1 + 0.15)  # nothing seen beyond the wall any more
    added = out[len(pts) :]
    np.testing.assert_allclose(added[:, 0], 0.9, atol=0.15)
    assert added[:, 1].min() < -0.6 and added[:, 1].max() > 1.0


def test_a_door_wider_than_the_limit_and_a_pillar_off_a_wall_are_left_open() -> None:
    wide = _cast(_door_ahead(3.2), sigma=0.03)
    np.testing.assert_array_equal(close_openings(wide, 2.8), wide)
    # A 0.6 m pillar standing 1.2 m off the wall ahead: the gap behind it is no opening of a wall.
    pillar = [
        ((2.0, -8.0), (2.0, 8.0)),
        ((0.2, 0.5), (0.8, 0.5)),
        ((0.8, 0.5), (0.8, 1.1)),
        ((0.2, 0.5), (0.2, 1.1)),
    ]
    pts = _cast(pillar, sigma=0.03)
    np.testing.assert_array_equal(close_openings(pts, 2.8), pts)


def test_an_opening_in_the_followed_wall_is_closed_too() -> None:
    # The followed wall on the left (y = -1.4) with a 1.5 m gap from x = 0.5 to 2.0; a wall behind it.
    segs = [((-4.0, -1.4), (0.5, -1.4)), ((2.0, -1.4), (6.0, -1.4)), ((-4.0, -4.0), (6.0, -4.0))]
    pts = _cast(segs, sigma=0.03, seed=1)
    out = close_openings(pts, 2.8)
    assert np.all(out[:, 1] > -1.4 - 0.15)
    assert np.any(pts[:, 1] < -3.0)


def _laser() -> LaserGeometry:
    """A level top-mounted 270-deg laser of 1081 beams at the CG."""
    return LaserGeometry(np.linspace(-FOV / 2, FOV / 2, N_BEAMS), np.eye(3), np.zeros(3), 30.0)


def _agent() -> WallFollowAgent:
    return WallFollowAgent("quadrotor", 0.02, _laser(), 101325.0)


def test_the_guidance_before_a_closed_door_is_the_guidance_before_the_wall() -> None:
    agent = _agent()
    agent.t, agent.t0 = 10.0, 0.0  # cruising
    ranges = np.zeros(N_BEAMS)  # the planner's input; the door is in the points only
    door = _cast(_door_ahead(1.95))
    plain = _cast([((2.0, -1.4), (2.0, 8.0)), ((-3.0, -1.4), (2.0, -1.4))])
    agent.planner = None
    want = agent.guidance(plain, ranges)
    got = agent.guidance(door, ranges)
    for g, w in zip(got[:2], want[:2], strict=True):
        np.testing.assert_allclose(g, w, atol=0.03)
    assert got[2] == pytest.approx(want[2], abs=0.03)
    agent.min_opening = 0.0  # the passage bridges alone: the door reads as structure as well
    bridged = agent.guidance(door, ranges)
    assert float(np.hypot(*bridged[1])) < float(np.hypot(*want[1])) + 0.05
    agent.min_passage = 0.0  # every opening and passage open: the vehicle heads for the door
    open_door = agent.guidance(door, ranges)
    assert float(np.hypot(*open_door[1])) > float(np.hypot(*want[1])) + 0.2


def test_bad_settings_are_errors() -> None:
    with pytest.raises(AgentError, match="max_width"):
        close_openings(np.zeros((3, 2)), 0.1, min_width=0.3)
    with pytest.raises(AgentError, match="normal_neighbours"):
        WallFollowAgent("quadrotor", 0.02, _laser(), 101325.0, normal_neighbours=2)
    with pytest.raises(AgentError, match="min_opening"):
        WallFollowAgent("quadrotor", 0.02, _laser(), 101325.0, min_opening=-1.0)


def _room_scan(x0: float, y0: float, yaw: float, rng: np.random.Generator, sigma: float = 0.03) -> np.ndarray:
    """The UTM-30LX's scan in a 3.1 x 6.2 m room from ``(x0, y0)`` at ``yaw``, sensor frame [m]."""
    ang = np.linspace(-FOV / 2, FOV / 2, N_BEAMS)
    c, s = np.cos(ang + yaw), np.sin(ang + yaw)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.stack([(0.0 - x0) / c, (3.1 - x0) / c, (0.0 - y0) / s, (6.2 - y0) / s])
    t[~(t > 0)] = np.inf
    r = t.min(axis=0) + rng.normal(0.0, sigma, N_BEAMS)
    return np.column_stack([r * np.cos(ang), r * np.sin(ang)])


def test_the_scan_match_of_a_turn_in_a_small_room_measures_no_translation() -> None:
    cfg = _agent().icp_config
    old = dataclasses.replace(cfg, normal_neighbours=7, max_line_spread=0.05)
    errors: dict[str, list[float]] = {"agent": [], "old": []}
    for k in range(12):
        for name, c in (("agent", cfg), ("old", old)):
            rng = np.random.default_rng(k)
            p0 = _room_scan(1.41, 3.3, -1.72, rng)
            p1 = _room_scan(1.41, 3.3, -1.69, rng)  # turned 0.03 rad on the spot
            icp = Icp(c)
            icp.register_frame(p0)
            icp.register_frame(p1, initial_guess=np.array([0.0, 0.0, 0.03]))
            errors[name].append(math.hypot(*icp.pose[:2]))
    assert max(errors["agent"]) < 0.015
    assert np.median(errors["old"]) > 2.0 * np.median(errors["agent"])


def test_the_heading_correction_learns_a_yaw_rate_bias_from_the_matched_turns() -> None:
    # A gyro reading 0.01 rad/s high: over each 0.5 s keyframe it turns 0.005 rad more than the
    # scans (information 1e8 on the turn: sigma 0.1 mrad, floored at 2 mrad). The learnt bias
    # tends to 0.01 rad/s and the heading takes most of each difference at first.
    agent = _agent()
    info = np.diag([1e6, 1e6, 1e8])
    bias, dt = 0.01, 0.5
    yaw0 = agent.yaw
    for k in range(40):
        agent.key_time, agent.t = k * dt, (k + 1) * dt
        residual = bias - agent.yaw_rate_bias  # what the corrected gyros still add
        agent._correct_heading(0.0, residual * dt, info)
        if k == 0:  # the gyros' variance over the interval (0.02 rad/s * 0.5 s)^2 against (2 mrad)^2
            var_gyro = (0.02**2 + 1e-8 * dt) * dt * dt
            assert agent.yaw - yaw0 == pytest.approx(-bias * dt * var_gyro / (var_gyro + 0.002**2), rel=1e-9)
    assert agent.yaw_rate_bias == pytest.approx(bias, rel=0.05)
    # A difference beyond 4 sigma of the two is a mismatch: nothing changes.
    before = (agent.yaw, agent.yaw_rate_bias)
    agent.key_time, agent.t = 100.0, 100.5
    agent._correct_heading(0.5, 0.0, info)
    assert (agent.yaw, agent.yaw_rate_bias) == before
