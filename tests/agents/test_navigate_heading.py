"""The sensor-only Navigate agent's held heading: the route's blind stretches and the heading that
sees two crossing walls along it (``NavigateConfig.face_walls``)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import AgentError, make_agent
from baselines.agents.navigate import NavigateConfig
from baselines.agents.navigate_sensors import (
    SensorNavigateAgent,
    blind_score,
    blind_stretches,
    route_points,
)
from baselines.planning.coverage import fix_coverage, points_coverage
from uav_envs.maps import load_floor_plan

REPO = Path(__file__).resolve().parents[2]


def test_route_points_blind_stretches_and_score() -> None:
    """An L of 1 m and 0.55 m sampled every 0.1 m: 16 points to 1.5 m plus the end; the point at
    1.2 m of arc is 0.2 m up the second leg. Runs of blind samples 0.1 m apart are their counts
    times 0.1 m, and the score is the sum of their squares."""
    pts = route_points([[0.0, 0.0], [1.0, 0.0], [1.0, 0.55]], 0.1)
    assert pts.shape == (17, 2)
    np.testing.assert_allclose(pts[12], [1.0, 0.2], atol=1e-12)
    np.testing.assert_allclose(pts[-1], [1.0, 0.55])
    assert route_points([[2.0, 3.0]], 0.1).tolist() == [[2.0, 3.0]]
    assert blind_stretches([True, True, False, False, True, False, True, True, True], 0.1) == pytest.approx(
        [0.2, 0.1, 0.3]
    )
    assert blind_stretches([False, False], 0.1) == []
    assert blind_score([0.2, 0.1, 0.3]) == pytest.approx(0.04 + 0.01 + 0.09)
    with pytest.raises(AgentError, match="spacing"):
        route_points([[0.0, 0.0], [1.0, 0.0]], 0.0)
    with pytest.raises(AgentError, match="corners"):
        route_points(np.zeros((2, 3)), 0.1)


def _corridor_walls() -> np.ndarray:
    c = np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 2.5], [0.0, 2.5]])
    return np.stack([c, np.roll(c, -1, axis=0)], axis=1)


def test_points_coverage_on_a_corridor_centre_line() -> None:
    """On a 30 m x 2.5 m corridor's centre line with a 3 m reach the side walls fix one direction
    only, so a point is covered exactly where an end wall is within reach (x <= 3 or x >= 27 m, up
    to the rays' sampling); facing north with a +-60 degree view the south end wall near x = 0 is
    behind and not seen. At the grid's cell centres the points give the grid's answer but at the
    reach's edge (each rasterises the faces on its own cells)."""
    walls = _corridor_walls()
    x = np.arange(0.25, 29.8, 0.1)
    pts = np.column_stack([x, np.full_like(x, 1.25)])
    cov = points_coverage(walls, pts, 3.0)
    assert np.all(cov[(x < 2.6) | (x > 27.4)])
    assert not np.any(cov[(x > 3.4) & (x < 26.6)])
    ahead = points_coverage(walls, pts, 3.0, heading=0.0, field_of_view=(-math.pi / 3, math.pi / 3))
    assert not np.any(ahead[x < 3.0])
    assert np.all(ahead[(x > 27.4) & (x < 29.0)])
    grid = fix_coverage(walls, (0.2, 0.2), (296, 21), 0.1, 3.0, stride=1)
    centres = np.column_stack([0.2 + (np.arange(296) + 0.5) * 0.1, np.full(296, 0.2 + 10.5 * 0.1)])
    differ = points_coverage(walls, centres, 3.0) != grid[:, 10]
    # Each rasterises the faces on its own cells: they may differ only at the reach's edge.
    assert np.all(np.minimum(np.abs(centres[differ, 0] - 3.0), np.abs(centres[differ, 0] - 27.0)) < 0.2)
    with pytest.raises(Exception, match="points"):
        points_coverage(walls, np.zeros((3, 3)), 3.0)


@pytest.fixture(scope="module")
def corridor_agent() -> SensorNavigateAgent:
    """The coaxial's sensor agent (URG-04LX: 4 m, 240 degrees) on the packaged 30 m x 2.5 m corridor."""
    env = gymnasium.make(
        "uav_envs/CoaxialNavigate-v0", floor_plan=load_floor_plan(REPO / "maps/corridor.yaml")
    )
    env.reset(seed=0)
    agent = make_agent("coaxial-navigate-sensors", env)
    assert isinstance(agent, SensorNavigateAgent)
    agent.config = replace(agent.config, face_walls=True)
    agent.plan_for_test = env.unwrapped.plan  # type: ignore[attr-defined]
    env.close()
    return agent


def test_the_chosen_heading_sees_the_end_wall_behind(corridor_agent: SensorNavigateAgent) -> None:
    """A route of 2 m along the corridor's centre line (y = 1.25 m) from 0.6 m off its south end
    wall: facing north (heading 0) the end wall lies in the laser's 120-degree blind sector from
    all but the first points and the side walls alone fix one direction, so most of the route is
    blind. The heading chosen must see the end wall from the route's far end (2.6 m), where it
    subtends pi +- atan(1.25 / 2.6): the view of 240 degrees about the heading must reach into
    that, and no stretch is left blind. Facing south already, the heading is kept."""
    agent = corridor_agent
    plan = agent.plan_for_test  # type: ignore[attr-defined]
    goal = np.array([2.6, 1.25, -1.0])
    route = np.array([[0.6, 1.25, 1.0], [2.6, 1.25, 1.0]])
    half_view = float(np.max(np.abs(agent.laser.angles)))
    assert half_view == pytest.approx(math.radians(120.0), abs=0.01)
    h, longest = agent.choose_heading(plan, goal, route, 0.0)
    assert h != 0.0
    assert abs(math.remainder(math.pi - h, math.tau)) < half_view + math.atan2(1.25, 2.6)
    assert longest == 0.0
    assert agent.choose_heading(plan, goal, route, math.pi) == (math.pi, 0.0)


def test_the_heading_reference_turns_at_the_turn_rate() -> None:
    """From 3.0 rad a turn of +0.5 rad at 0.5 rad/s: 3.25 rad (past pi: 3.25 - 2 pi) after 0.5 s,
    then held at 3.5 rad wrapped to 3.5 - 2 pi; no turn holds the start heading."""
    agent = SensorNavigateAgent.__new__(SensorNavigateAgent)
    agent.config = NavigateConfig(turn_rate=0.5)
    agent.yaw_start, agent.turn, agent.turn_t0 = 3.0, 0.5, 10.0
    assert agent.heading_reference(9.0) == pytest.approx(3.0)
    assert agent.heading_reference(10.5) == pytest.approx(3.25 - math.tau)
    assert agent.heading_reference(30.0) == pytest.approx(3.5 - math.tau)
    agent.turn = 0.0
    assert agent.heading_reference(30.0) == 3.0
    with pytest.raises(AgentError, match="turn_rate"):
        NavigateConfig(turn_rate=0.0)
    with pytest.raises(AgentError, match="heading_candidates"):
        NavigateConfig(heading_candidates=0)


def test_only_the_coaxial_sensor_agent_faces_the_walls() -> None:
    """The coaxial's registered sensor agent (4 m laser) takes COAXIAL_NAVIGATE_CONFIG; the
    quadrotor's (30 m laser) QUADROTOR_NAVIGATE_CONFIG, the defaults (its start heading and
    clearance route, as before) but for the slower leg through a narrow passage."""
    import dataclasses

    from baselines.agents.navigate_sensors import COAXIAL_NAVIGATE_CONFIG, QUADROTOR_NAVIGATE_CONFIG

    default = NavigateConfig()
    changed = {
        f.name
        for f in dataclasses.fields(NavigateConfig)
        if getattr(QUADROTOR_NAVIGATE_CONFIG, f.name) != getattr(default, f.name)
    }
    assert changed == {"narrow_speed"} and QUADROTOR_NAVIGATE_CONFIG.narrow_speed < default.narrow_speed
    for env_id, name, config in (
        ("uav_envs/CoaxialNavigate-v0", "coaxial-navigate-sensors", COAXIAL_NAVIGATE_CONFIG),
        ("uav_envs/QuadNavigate-v0", "quadrotor-navigate-sensors", QUADROTOR_NAVIGATE_CONFIG),
    ):
        env = gymnasium.make(env_id, plan_size=(8.0, 6.0))
        agent = make_agent(name, env)
        env.close()
        assert isinstance(agent, SensorNavigateAgent) and agent.config == config
    assert COAXIAL_NAVIGATE_CONFIG.face_walls and not NavigateConfig().face_walls
    assert NavigateConfig().blind_weight == 0.0
    with pytest.raises(AgentError, match="blind_budget"):
        NavigateConfig(blind_budget=math.nan)


def test_a_door_jamb_is_no_crossing_wall() -> None:
    """Approaching a door in a partition, the partition is the only wall within the 3 m reach
    (0.75 of the URG-04LX's 4 m): the door's jambs, faces of 0.13 m, are shorter than any line
    the extractor gives (``LineExtractionConfig.min_length``, 0.3 m), so the localizer fixes the
    position across the partition alone and the approach is blind along it. Counting the jambs
    (``sight_min_face=0``) called it seen."""
    from baselines.features import LineExtractionConfig

    plan = load_floor_plan(REPO / "tests/agents/fixtures/door_partition.yaml")
    env = gymnasium.make("uav_envs/CoaxialNavigate-v0", floor_plan=plan)
    env.reset(seed=0)
    agent = make_agent("coaxial-navigate-sensors", env)
    assert isinstance(agent, SensorNavigateAgent)
    env.close()
    assert agent.config.sight_min_face == LineExtractionConfig().min_length
    goal = np.array([9.771, 2.337, -1.0])
    # The last 1.5 m before the door's middle (x = 6.137, y = 3.80), heading north-west-ish.
    route = np.array([[4.8, 4.3, 1.0], [6.0, 3.85, 1.0]])
    heading = math.atan2(3.85 - 4.3, 6.0 - 4.8)
    seen_now = agent.heading_coverage(plan, goal, route, heading)
    agent.config = replace(agent.config, sight_min_face=0.0)
    seen_jambs = agent.heading_coverage(plan, goal, route, heading)
    assert seen_now is not None and seen_jambs is not None
    assert not seen_now[1][0].any()  # blind all along
    assert seen_jambs[1][0, -3:].all()  # the jambs in view near the door


@pytest.mark.slow
@pytest.mark.parametrize("scaled", [True, False])
def test_a_noisier_laser_is_weighted_as_noisy(scaled: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """``noise=2`` doubles every sensor's data-sheet noise. The known-map localizer weights its
    features with the range accuracy, which the estimator setup scales by the noise factor (never
    below the data sheet's). At the nominal weights the coaxial on CoaxialNavigate-v0 seed 0 took
    a fix 0.2 m off near a door for a precise one, refused the right ones after it and hit the wall
    at 2.7 s; scaled, it reaches the goal. The simulator's contacts and the task are the judge."""
    from baselines.agents import envinfo
    from baselines.agents.registry import navigate_estimator_setup
    from baselines.evaluate import evaluate

    env = gymnasium.make("uav_envs/CoaxialNavigate-v0", noise=2.0)
    nominal = gymnasium.make("uav_envs/CoaxialNavigate-v0")
    accuracy = navigate_estimator_setup(env).config.localizer.range_accuracy
    assert accuracy == pytest.approx(2.0 * navigate_estimator_setup(nominal).config.localizer.range_accuracy)
    env.close()
    nominal.close()
    if not scaled:
        monkeypatch.setattr(envinfo, "noise_scale", lambda env: 1.0)
    report, *_ = evaluate(
        "uav_envs/CoaxialNavigate-v0", "coaxial-navigate-sensors", 1, seed=0, env_kwargs={"noise": 2.0}
    )
    (episode,) = report["episodes"]
    assert bool(episode["success"]) is scaled
    assert bool(episode["collision"]) is not scaled
