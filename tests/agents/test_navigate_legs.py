"""One heading per leg of the sensor-only Navigate agent's route (``NavigateConfig.leg_headings``)
and the holds before its blind stretches (``blind_hold``): the route's split into legs, the
per-leg pick of the blind score, the turns at the corners, the holds' places and their timing."""

from __future__ import annotations

import math
from dataclasses import replace

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import AgentError, make_agent
from baselines.agents.navigate import CornerTurns, NavigateConfig, ReadyHold, SettleHold
from baselines.agents.navigate_sensors import (
    ROUTE_SPACING,
    SensorNavigateAgent,
    blind_score,
    blind_stretches,
    hold_arcs,
    insert_corners,
    leg_heading_choice,
    pick_heading,
    route_points,
    sample_legs,
)
from baselines.agents.waypoints import WaypointTrajectory
from uav_envs.maps import FloorPlan


def test_sample_legs_on_an_l() -> None:
    """An L of 1 m then 0.55 m sampled every 0.1 m: the 17 points of :func:`route_points` at arcs
    0, 0.1, ..., 1.5 and 1.55 m; those before 1.0 m on the first leg (10), the one on the corner
    and the 6 after it on the second. A zero-length leg holds no point; the end counts to the last."""
    corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.55]]
    legs = sample_legs(corners, 0.1)
    assert len(legs) == len(route_points(corners, 0.1)) == 17
    assert legs.tolist() == [0] * 10 + [1] * 7
    legs = sample_legs([[0.0, 0.0], [0.3, 0.0], [0.3, 0.0], [0.3, 0.2]], 0.1)
    assert legs.tolist() == [0, 0, 0, 2, 2, 2]
    with pytest.raises(AgentError, match="corners"):
        sample_legs([[0.0, 0.0]], 0.1)
    with pytest.raises(AgentError, match="spacing"):
        sample_legs(corners, -0.1)


def test_pick_heading_keeps_the_held_heading_unless_the_margin_is_gained() -> None:
    """Eight headings 45 degrees apart, the held one first. Scores 1.0 against a best of 0.5: a gain
    of 0.5 m^2, under the margin of 1, keeps it. Scores 4 against 0 at headings 3, 4, 5: a gain of
    4 turns to heading 4, the one whose two neighbours are within half the margin too; with only
    headings 2 and 6 at 0 (no such neighbours) the shorter turn of the two (90 degrees either way:
    the first) is taken."""
    cands = [math.radians(45.0 * k) for k in range(8)]
    assert pick_heading([1.0, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0], cands, 1.0) == 0
    assert pick_heading([4.0, 4.0, 4.0, 0.0, 0.0, 0.0, 4.0, 4.0], cands, 1.0) == 4
    assert pick_heading([4.0, 4.0, 0.0, 4.0, 4.0, 4.0, 0.0, 4.0], cands, 1.0) == 2
    with pytest.raises(AgentError, match="scores"):
        pick_heading([], [], 1.0)


def test_leg_heading_choice_by_hand() -> None:
    """Eight headings, a route of three legs of 1.0, 2.0 and 0.9 m (10, 20, 9 points 0.1 m apart).
    Leg 0 is seen everywhere at the held heading 0; leg 1 is blind for 1.5 m at headings 0-2 and
    6-7 (2.25 m^2 > the margin 1) and seen at 3-5: it turns to 4. Leg 2 is blind for the whole
    0.9 m at 4 (0.81 m^2 < 1) and seen at 0: it keeps 4. With the margin 3 m^2 nothing turns."""
    n, legs = 8, np.array([0] * 10 + [1] * 20 + [2] * 9)
    seen = np.ones((n, len(legs)), dtype=bool)
    for k in (0, 1, 2, 6, 7):
        seen[k, 10:25] = False  # 1.5 m of leg 1
    seen[4, 30:] = False  # all of leg 2
    cands = [math.radians(45.0 * k) for k in range(n)]
    assert leg_heading_choice(seen, legs, cands, 1.0, 0.1) == [0, 4, 4]
    assert leg_heading_choice(seen, legs, cands, 3.0, 0.1) == [0, 0, 0]
    # The same with the candidates taken from heading 4 round: the picks name the same headings.
    rolled = [(4 + j) % n for j in range(n)]
    picks = leg_heading_choice(seen[rolled], legs, [cands[k] for k in rolled], 1.0, 0.1)
    assert [rolled[k] for k in picks] == [4, 4, 4]
    with pytest.raises(AgentError, match="seen"):
        leg_heading_choice(seen[:, :5], legs, cands, 1.0, 0.1)


def _l_corridors() -> FloorPlan:
    """Two 2 m corridors in an L (inner faces: x 0-2 for y 0-6, then y 4-6 for x 0-8)."""
    return FloorPlan.from_dict(
        {
            "name": "l_corridors",
            "description": "two 2 m corridors in an L",
            "bounds": {"x": [0.1, 7.9], "y": [0.1, 5.9], "height": [0.0, 2.8]},
            "walls": [
                {
                    "points": [[0, 0], [0, 6], [8, 6], [8, 4], [2, 4], [2, 0], [0, 0]],
                    "thickness": 0.1,
                    "height": 3.0,
                }
            ],
            "starts": {"start": {"position": [1.0, 0.6], "height": 1.0, "yaw_deg": 0}},
            "goals": {"goal": {"position": [7.4, 5.0], "height": 1.0}},
        }
    )


@pytest.fixture(scope="module")
def l_agent() -> tuple[SensorNavigateAgent, FloorPlan]:
    """The coaxial's sensor agent (URG-04LX: 4 m, 240 degrees) with ``leg_headings`` on the L."""
    env = gymnasium.make("uav_envs/CoaxialNavigate-v0", floor_plan=_l_corridors())
    env.reset(seed=0)
    agent = make_agent("coaxial-navigate-sensors", env)
    assert isinstance(agent, SensorNavigateAgent)
    agent.config = replace(agent.config, leg_headings=True)
    plan = env.unwrapped.plan  # type: ignore[attr-defined]
    env.close()
    return agent, plan


L_ROUTE = np.array([[1.0, 0.6, 1.0], [1.0, 5.0, 1.0], [7.4, 5.0, 1.0]])
L_GOAL = np.array([7.4, 5.0, -1.0])


def test_leg_headings_on_an_l_of_corridors(l_agent: tuple[SensorNavigateAgent, FloorPlan]) -> None:
    """Along the first corridor (east, from 0.6 m off its end wall) and up the second (north, to
    0.6 m off its end wall), the first leg entered at heading 0 (north). The picks are checked
    against the per-leg scores recomputed here from the coverage rows: each leg keeps the heading
    it is entered with unless one scores more than the margin less on that leg alone, and then
    turns to one within half the margin of that leg's best. Entered at north, the first leg is
    seen all along and keeps it, the second turns (2.4 m blind at north, against 0.5 m at best).
    With a margin past every gain both legs keep the route's heading (:meth:`choose_heading`'s),
    with its longest blind stretch."""
    agent, plan = l_agent
    cands, seen = agent.heading_coverage(plan, L_GOAL, L_ROUTE, 0.0)  # type: ignore[misc]
    legs = sample_legs(L_ROUTE[:, :2], ROUTE_SPACING)
    assert seen.shape == (24, len(route_points(L_ROUTE[:, :2], ROUTE_SPACING)))
    scores = [
        [blind_score(blind_stretches(~seen[k, legs == i], ROUTE_SPACING)) for k in range(24)] for i in (0, 1)
    ]
    headings, longest = agent.choose_leg_headings(plan, L_GOAL, L_ROUTE, 0.0)
    assert headings.shape == (2,) and headings[0] == 0.0 and headings[1] != 0.0
    assert longest < max(blind_stretches(~seen[0], ROUTE_SPACING))
    held = 0
    for i, h in enumerate(headings):
        k = cands.index(float(h))
        gain = scores[i][held] - min(scores[i])
        if gain <= agent.config.leg_margin:
            assert k == held
        else:
            assert scores[i][k] <= min(scores[i]) + 0.5 * agent.config.leg_margin
        held = k
    whole, whole_longest = agent.choose_heading(plan, L_GOAL, L_ROUTE, 0.0)
    keep = replace(agent.config, leg_margin=1e6)
    agent.config, saved = keep, agent.config
    try:
        same, same_longest = agent.choose_leg_headings(plan, L_GOAL, L_ROUTE, whole)
    finally:
        agent.config = saved
    assert same.tolist() == [whole, whole] and same_longest == whole_longest


def _right_angle() -> tuple[SettleHold, WaypointTrajectory]:
    traj = WaypointTrajectory([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 3.0, 1.0]], 0.7, 0.4, 0.5)
    return SettleHold(traj, np.zeros(2, dtype=bool), NavigateConfig()), traj


def test_corner_turns_hold_the_reference_while_the_heading_turns_at_the_rate() -> None:
    """A right-angle route, the heading 3.0 rad on the first leg and -2.5 rad on the second: the
    shorter turn is +0.783 rad (through pi). At 1 rad/s and 0.5 s settling the reference rests at
    the corner (2, 0) for 1.283 s from the second leg's start, the heading moving by at most
    1 rad/s times the step and ending at -2.5; then the position, velocity and acceleration
    references are the trajectory's 1.283 s late, in the map frame (the second leg's velocity
    points east whatever the heading). Without a change of heading the trajectory is passed on."""
    hold, traj = _right_angle()
    turns = CornerTurns(hold, [3.0, -2.5], 1.0, 0.5)
    turn = math.remainder(-2.5 - 3.0, math.tau)
    assert turns.turns == {1: pytest.approx(turn)} and turn == pytest.approx(0.7832, abs=1e-4)
    dur = turn + 0.5
    dt = 0.02
    corner = float(traj.starts[1])
    yaws, held_at = [], []
    for step in range(int((corner + dur + 4.0) / dt)):
        tau = step * dt
        p, v, a, yaw = turns.reference(tau, dt, np.zeros(3), np.zeros(3))
        yaws.append(yaw)
        if corner + dt <= tau < corner + dur - dt:
            np.testing.assert_allclose(p, [2.0, 0.0, -1.0])
            assert not np.any(v) and not np.any(a)
            held_at.append(tau)
        elif tau < corner:
            assert yaw == 3.0
            for x, y in zip((p, v, a), traj.at(tau), strict=True):
                np.testing.assert_allclose(x, y)
        elif tau > corner + dur + dt:
            assert yaw == -2.5
            late = traj.at(tau - dur)
            for x, y in zip((p, v, a), late, strict=True):
                np.testing.assert_allclose(x, y, atol=0.7 * dt)
            assert abs(v[0]) < 1e-9
    steps = np.abs(np.remainder(np.diff(yaws) + math.pi, math.tau) - math.pi)
    assert steps.max() <= 1.0 * dt + 1e-9
    assert held_at and dur <= turns.delay < dur + dt  # the hold, and the step it overran the corner by
    # No turn: the reference is the trajectory's, untouched.
    hold, traj = _right_angle()
    flat = CornerTurns(hold, [1.0, 1.0], 1.0, 0.5)
    assert flat.turns == {}
    for tau in (0.0, 3.0, float(traj.starts[1]), 9.0):
        p, v, a, yaw = flat.reference(tau, dt, np.zeros(3), np.zeros(3))
        assert yaw == 1.0
        for x, y in zip((p, v, a), traj.at(tau), strict=True):
            np.testing.assert_array_equal(x, y)
    with pytest.raises(AgentError, match="headings"):
        CornerTurns(hold, [1.0], 1.0, 0.5)
    with pytest.raises(AgentError, match="turn_rate"):
        CornerTurns(hold, [1.0, 2.0], 0.0, 0.5)


def test_leg_headings_need_face_walls_and_are_off_by_default() -> None:
    """The option is off in the defaults and in the registered agents' settings, and asks for
    ``face_walls`` (its headings are that score's)."""
    from baselines.agents.navigate_sensors import COAXIAL_NAVIGATE_CONFIG

    assert not NavigateConfig().leg_headings and not COAXIAL_NAVIGATE_CONFIG.leg_headings
    with pytest.raises(AgentError, match="leg_headings"):
        NavigateConfig(leg_headings=True)
    with pytest.raises(AgentError, match="leg_margin"):
        NavigateConfig(leg_margin=-1.0)


def test_hold_arcs_before_long_blind_stretches() -> None:
    """Points 0.1 m apart: runs of 3 (0.3 m, from point 2) and 6 (0.6 m, from point 8) blind
    points. Past 0.4 m only the second counts, and the wait is at its last seen point, 7 (0.7 m);
    past 0.2 m both (0.1 m and 0.7 m). A run from the first point has no point seen before it."""
    blind = [False, False, True, True, True, False, False, False] + [True] * 6 + [False]
    assert hold_arcs(blind, 0.1, 0.4) == pytest.approx([0.7])
    assert hold_arcs(blind, 0.1, 0.2) == pytest.approx([0.1, 0.7])
    assert hold_arcs([True] * 10 + [False], 0.1, 0.2) == []
    assert hold_arcs([False] * 5, 0.1, 0.0) == []


def test_insert_corners_splits_the_legs_at_the_arcs() -> None:
    """An L of 2 m (north) then 3 m (east), the height 1.0 m then rising to 1.5 m along the second
    leg: an arc of 1.0 m splits the first leg at its middle, one of 2.1 m is within the 0.3 m
    tolerance after the corner and holds there, one of 3.5 m splits the second leg halfway
    (1.5 m along it, height 1.25 m). No arcs: the route as it was; an arc at the start holds there."""
    route = np.array([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 3.0, 1.5]])
    new, parent, holds = insert_corners(route, [3.5, 1.0, 2.1], 0.3)
    np.testing.assert_allclose(new, [[0, 0, 1], [1, 0, 1], [2, 0, 1], [2, 1.5, 1.25], [2, 3, 1.5]])
    assert parent.tolist() == [0, 0, 1, 1]
    assert holds == [1, 2, 3]
    same, parent, holds = insert_corners(route, [], 0.3)
    np.testing.assert_array_equal(same, route)
    assert parent.tolist() == [0, 1] and holds == []
    assert insert_corners(route, [0.1], 0.3)[2] == [0]
    with pytest.raises(AgentError, match="route"):
        insert_corners(route[:1], [1.0], 0.3)


def test_ready_hold_waits_until_ready_or_the_longest_hold() -> None:
    """On the right-angle route a hold at the corner (index 1): the reference rests there while
    not ready; told ready after 1.0 s it goes on, the trajectory 1.0 s late; a second hold at the
    start that is never ready ends after its longest 0.6 s."""
    dt = 0.02
    hold, traj = _right_angle()
    ready = ReadyHold(hold, [1], 5.0)
    corner = float(traj.starts[1])
    for step in range(int((corner + 3.0) / dt)):
        tau = step * dt
        ready.ready = tau >= corner + 1.0
        p, v, a = ready.reference(tau, dt, np.zeros(3), np.zeros(3))
        if corner + dt <= tau < corner + 1.0 - dt:
            np.testing.assert_allclose(p, [2.0, 0.0, -1.0])
            assert not np.any(v)
        elif tau > corner + 1.0 + dt:
            for x, y in zip((p, v, a), traj.at(tau - ready.delay), strict=True):
                np.testing.assert_allclose(x, y)
            assert 1.0 - dt <= ready.delay <= 1.0 + dt
    assert len(ready.held) == 1 and ready.held[0] == pytest.approx(1.0, abs=2 * dt)
    hold, traj = _right_angle()
    never = ReadyHold(hold, [0], 0.6)
    for step in range(int(3.0 / dt)):
        never.reference(step * dt, dt, np.zeros(3), np.zeros(3))
    assert never.held == [pytest.approx(0.6, abs=dt)]
    with pytest.raises(AgentError, match="corners"):
        ReadyHold(hold, [2], 1.0)


@pytest.mark.slow
def test_the_flown_heading_reference_is_continuous_through_a_corner_turn() -> None:
    """The coaxial's sensor agent with ``leg_headings`` on the packaged ``safmc2013`` case of
    ``bench.navigate_variety`` (its one development case with a turn at a corner, 30 degrees at
    the third corner): over the flight (20 s at most) the heading reference never steps by more than
    ``turn_rate`` times the control period (the start's turn and the corner's), and it reaches
    each leg's heading. The heading choice counts every face (``sight_min_face=0``), as when the
    case was found: with the jambs left out it holds one heading there."""
    from baselines.agents.base import run_agent_step
    from bench.navigate_variety import AIRFRAMES, build_cases, case_env

    case = next(c for c in build_cases(["packaged"], [0]) if c.name == "safmc2013")
    env = case_env(case, AIRFRAMES["coaxial"][0])
    try:
        agent = make_agent("coaxial-navigate-sensors", env)
        assert isinstance(agent, SensorNavigateAgent)
        agent.config = replace(agent.config, leg_headings=True, sight_min_face=0.0)
        obs, info = env.reset(seed=case.seed)
        agent.reset(seed=case.seed)
        yaws = []
        for _ in range(1000):
            obs, _, terminated, truncated, info = env.step(run_agent_step(agent, obs, info))
            yaws.append(agent.yaw_ref)
            if terminated or truncated:
                break
    finally:
        env.close()
    turns = agent.corner_turns
    assert turns is not None and len(turns.turns) == 1
    steps = np.abs(np.remainder(np.diff(yaws) + math.pi, math.tau) - math.pi)
    assert steps.max() <= agent.config.turn_rate * agent.dt + 1e-9
    assert not turns.pending  # the corner's turn was flown
    for h in turns.headings:
        assert np.min(np.abs(np.remainder(np.asarray(yaws) - h + math.pi, math.tau) - math.pi)) < 1e-9


def test_ready_hold_on_a_leg_of_no_length() -> None:
    """A route whose corner 1 is doubled (a leg of no length, no time): the hold at the doubled
    corner still happens, the reference at rest at (2, 0) until the longest 0.4 s has passed, and
    then the route runs on 0.4 s late. A hold whose longest is 0 ends at once, without delay."""
    dt = 0.02
    traj = WaypointTrajectory(
        [[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 3.0, 1.0]], 0.7, 0.4, 0.5
    )
    assert traj.durations[1] == 0.0 and traj.starts[1] == traj.starts[2]
    ready = ReadyHold(SettleHold(traj, np.zeros(3, dtype=bool), NavigateConfig()), [1], 0.4)
    corner = float(traj.starts[1])
    last_held = math.nan
    for step in range(int((corner + 2.0) / dt)):
        tau = step * dt
        p, v, _ = ready.reference(tau, dt, np.zeros(3), np.zeros(3))
        if corner + dt <= tau < corner + 0.4 - dt:
            np.testing.assert_allclose(p, [2.0, 0.0, -1.0])
            assert not np.any(v)
        if ready.pending:
            last_held = tau
    assert ready.held == [pytest.approx(0.4, abs=dt)] and 0.4 - dt <= ready.delay <= 0.4 + dt
    # The route goes on from the corner's instant: held from that instant to the last held step.
    assert ready.delay == pytest.approx(last_held - corner, abs=1e-12)
    hold, traj = _right_angle()
    at_once = ReadyHold(hold, [1], 0.0)
    for tau in np.arange(0.0, 8.0, dt):
        for x, y in zip(
            at_once.reference(float(tau), dt, np.zeros(3), np.zeros(3)), traj.at(float(tau)), strict=True
        ):
            np.testing.assert_array_equal(x, y)
    assert at_once.held == [0.0] and at_once.delay == 0.0
    with pytest.raises(AgentError, match="longest"):
        ReadyHold(hold, [1], math.nan)


def test_insert_corners_at_a_corner_to_rounding_and_at_the_ends() -> None:
    """The arc of the 12th route point, 11 * 0.1 m, against a corner 1.1 m along whose summed
    length rounds 2 ulp above it: the hold is at the corner (the route unchanged), not on a leg of
    no length split off before it. An arc past the end holds nowhere; one before the start holds at
    the start. A negative tolerance or an arc that is not finite is refused."""
    x = 0.5 + 0.6  # 1.1000000000000001
    corner = np.nextafter(np.nextafter(x, 2.0), 2.0)
    route = np.array([[0.0, 0.0, 1.0], [corner, 0.0, 1.0], [corner, 2.0, 1.0]])
    arc = float(np.arange(0.0, 3.0, 0.1)[11])
    assert arc < corner
    new, parent, holds = insert_corners(route, [arc], 0.3)
    np.testing.assert_array_equal(new, route)
    assert parent.tolist() == [0, 1] and holds == [1]
    new, _, holds = insert_corners(route, [corner + 2.0, corner + 5.0], 0.3)
    np.testing.assert_array_equal(new, route)
    assert holds == []
    assert insert_corners(route, [-1.0], 0.3)[2] == [0]
    with pytest.raises(AgentError, match="tolerance"):
        insert_corners(route, [1.0], -0.1)
    with pytest.raises(AgentError, match="arcs"):
        insert_corners(route, [math.nan], 0.3)


def test_corner_turns_of_half_a_turn_and_a_route_of_one_leg() -> None:
    """Turns by the shorter way, by hand: 0 to pi and pi to 0 are half a turn (either sign), 1.0 to
    -0.5 is -1.5 rad and -3.0 to 3.0 is -(2 pi - 6) = -0.283 rad (through -pi). Each takes its
    size / rate plus the settling, the heading moving by at most the rate times the step, the
    first step's way the turn's sign, and ending on the new heading. A route of one leg has nothing
    to turn and passes the trajectory on."""
    dt = 0.02
    for before, after, turn in (
        (0.0, math.pi, math.pi),
        (math.pi, 0.0, -math.pi),
        (1.0, -0.5, -1.5),
        (-3.0, 3.0, 6.0 - math.tau),
    ):
        hold, _ = _right_angle()
        turns = CornerTurns(hold, [before, after], 2.0, 0.25)
        assert abs(turns.turns[1]) == pytest.approx(abs(turn))
        if abs(turn) < math.pi:
            assert turns.turns[1] == pytest.approx(turn)
        assert turns.duration(turns.turns[1]) == pytest.approx(abs(turn) / 2.0 + 0.25)
        yaws = [turns.reference(s * dt, dt, np.zeros(3), np.zeros(3))[3] for s in range(int(12.0 / dt))]
        moves = np.remainder(np.diff(yaws) + math.pi, math.tau) - math.pi
        assert np.abs(moves).max() <= 2.0 * dt + 1e-9
        assert math.copysign(1.0, moves[np.flatnonzero(moves)[0]]) == math.copysign(1.0, turns.turns[1])
        assert yaws[0] == before and yaws[-1] == after
        assert abs(turn) / 2.0 + 0.25 <= turns.delay < abs(turn) / 2.0 + 0.25 + dt
    one = WaypointTrajectory([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0]], 0.7, 0.4, 0.5)
    single = CornerTurns(SettleHold(one, np.zeros(1, dtype=bool), NavigateConfig()), [0.3], 1.0, 0.5)
    assert single.turns == {}
    for tau in (0.0, 2.0, 9.0):
        p, _, _, yaw = single.reference(tau, dt, np.zeros(3), np.zeros(3))
        np.testing.assert_array_equal(p, one.at(tau)[0])
        assert yaw == 0.3
    assert sample_legs([[0.0, 0.0], [0.25, 0.0]], 0.1).tolist() == [0, 0, 0, 0]
    assert leg_heading_choice(np.ones((4, 4), dtype=bool), np.zeros(4), [0.0, 1.0, 2.0, 3.0], 1.0, 0.1) == [0]


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("leg_margin", math.nan),
        ("blind_hold", -1.0),
        ("blind_hold", math.nan),
        ("blind_hold", math.inf),
        ("blind_hold_sigma", -0.1),
        ("blind_hold_sigma", math.nan),
    ],
)
def test_leg_and_hold_fields_out_of_range_are_named(field: str, value: float) -> None:
    """Each new field refuses a negative or not finite value with an error naming it."""
    with pytest.raises(AgentError, match=f"NavigateConfig.{field} must be >= 0"):
        NavigateConfig(face_walls=True, **{field: value})


def test_blind_hold_needs_face_walls_and_pick_heading_a_margin() -> None:
    """``blind_hold`` asks for ``face_walls`` (its stretches are that score's); the heading pick
    refuses a negative margin (no heading would be within half of it of the best) and NaN scores."""
    with pytest.raises(AgentError, match="blind_hold needs face_walls"):
        NavigateConfig(blind_hold=2.0)
    assert NavigateConfig(face_walls=True, blind_hold=2.0).blind_hold == 2.0
    with pytest.raises(AgentError, match="margin"):
        pick_heading([3.0, 1.0, 2.0], [0.0, 2.0, 4.0], -0.5)
    with pytest.raises(AgentError, match="scores"):
        pick_heading([math.nan, 1.0, 2.0], [0.0, 2.0, 4.0], 1.0)
    with pytest.raises(AgentError, match="spacing"):
        hold_arcs([True, False], 0.0, 0.1)


def test_blind_along_takes_each_legs_heading(l_agent: tuple[SensorNavigateAgent, FloorPlan]) -> None:
    """On the L, blind at two headings (one per leg) is, point by point, :meth:`heading_coverage`'s
    row of the first heading on the first leg's points and of the second on the second's (computed
    there for the whole route at each heading); one heading for both legs is that heading's row."""
    agent, plan = l_agent
    cands, seen = agent.heading_coverage(plan, L_GOAL, L_ROUTE, 0.0)  # type: ignore[misc]
    legs = sample_legs(L_ROUTE[:, :2], ROUTE_SPACING)
    a, b = 0, 6
    blind = agent.blind_along(plan, L_GOAL, L_ROUTE, [cands[a], cands[b]])
    np.testing.assert_array_equal(blind, np.where(legs == 0, ~seen[a], ~seen[b]))
    assert blind.any() and not np.array_equal(blind, ~seen[a]) and not np.array_equal(blind, ~seen[b])
    np.testing.assert_array_equal(agent.blind_along(plan, L_GOAL, L_ROUTE, [cands[b]] * 2), ~seen[b])


def test_bias_known_on_the_filters_horizontal_bias() -> None:
    """The coaxial's sensor agent after its first step (the estimator built): the bias starts at a
    0.2 m/s^2 deviation per axis, so not known within 0.05 m/s^2. With the horizontal bias block
    set to [[2.5, 1.5], [1.5, 2.5]] 1e-3 (m/s^2)^2, eigenvalues 4e-3 and 1e-3 by hand, the larger
    deviation is 0.0632 m/s^2 (not the diagonal's 0.05): known within 0.065, not within 0.06, and
    not without a fix for a second. No estimator yet: not known."""
    from baselines.agents.base import run_agent_step

    env = gymnasium.make("uav_envs/CoaxialNavigate-v0")
    try:
        agent = make_agent("coaxial-navigate-sensors", env)
        assert isinstance(agent, SensorNavigateAgent)
        agent.config = replace(agent.config, blind_hold=3.0, blind_hold_sigma=0.05)
        obs, info = env.reset(seed=0)
        agent.reset(seed=0)
        assert not agent.bias_known()
        run_agent_step(agent, obs, info)
    finally:
        env.close()
    est = agent.estimator
    assert est is not None and est.filter.dim >= 9
    assert not agent.bias_known()
    est.status.inertial_s = 0.0
    p = np.array(est.filter.P, dtype=np.float64)
    p[6:8, 6:8] = [[2.5e-3, 1.5e-3], [1.5e-3, 2.5e-3]]
    est.filter.P = p
    for sigma, known in ((0.06, False), (0.065, True)):
        agent.config = replace(agent.config, blind_hold_sigma=sigma)
        assert agent.bias_known() is known
    est.status.inertial_s = 1.0
    assert not agent.bias_known()


def test_a_split_first_leg_keeps_its_speed() -> None:
    """Three legs all narrower than the inflation: only the inner one is a narrow passage (the first
    and last join a route end). Split the first in two for a hold: by the legs' own flags (what the
    agent passes) the speeds stay ``speed``, ``speed``, ``narrow_speed``, ``speed``; taken afresh
    from the split route's clearances the first leg's second half would be an inner narrow leg."""
    from baselines.agents.navigate import route_trajectory, tight_legs

    c = NavigateConfig(speed=0.7, narrow_speed=0.3)
    legs = np.array([0.1, 0.1, 0.1])
    route = np.array([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 2.0, 1.0], [4.0, 2.0, 1.0]])
    split, parent, holds = insert_corners(route, [1.0], 0.3)
    assert parent.tolist() == [0, 0, 1, 2] and holds == [1]
    tight = tight_legs(legs, 0.2, c)[parent]
    assert tight.tolist() == [False, False, True, False]
    assert tight_legs(legs[parent], 0.2, c).tolist() == [False, True, True, False]
    traj = route_trajectory(split, legs[parent], 0.2, c, tight)
    np.testing.assert_array_equal(traj.speeds, [0.7, 0.7, 0.3, 0.7])
    np.testing.assert_array_equal(route_trajectory(route, legs, 0.2, c).speeds, [0.7, 0.3, 0.7])
