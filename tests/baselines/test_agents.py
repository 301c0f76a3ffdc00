"""The classical agents: interface, sensor-only enforcement, their building blocks and short flights."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401
from baselines import metrics
from baselines.agents import (
    AGENTS,
    Agent,
    AgentError,
    OracleAccessError,
    SensorInfoView,
    make_agent,
    run_agent_step,
)
from baselines.agents.base import Measures
from baselines.agents.hover import corner_heading, corner_walls
from baselines.agents.wall_follow import nearest_structure
from baselines.agents.waypoints import WaypointTrajectory
from baselines.estimation import PositionVelocityFilter, TiltFilter, baro_height
from baselines.geometry import LaserGeometry
from baselines.localization import KnownWall, WallLocator
from baselines.odometry import match_scans
from uav_envs.frames import euler_to_rotation
from uav_envs.maps import load_floor_plan
from uav_envs.sensors.barometer import pressure_to_height
from uav_envs.sensors.laser import LaserMount, laser_spec


# --------------------------------------------------------------------------- sensor-only guard
class _Peeker(Agent):
    """A sensor-only agent that cheats: it reads the ground truth."""

    measures: ClassVar[Measures] = "sensors"
    airframe = "quadrotor"

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> np.ndarray:
        _ = info["state"]["position"]
        return np.zeros(4)


class _OraclePeeker(_Peeker):
    measures: ClassVar[Measures] = "oracle"


def test_sensor_info_view_hides_the_state_and_keeps_the_rest() -> None:
    info = {"t": 1.5, "state": {"position": np.zeros(3)}, "sample_time": {"laser": 1.4}}
    view = SensorInfoView(info, "demo")
    assert "state" not in view
    assert sorted(view) == ["sample_time", "t"]
    assert len(view) == 2
    assert view["t"] == 1.5 and view.get("sample_time") == {"laser": 1.4}
    with pytest.raises(OracleAccessError, match=r"demo.*sensors"):
        view["state"]
    with pytest.raises(OracleAccessError):
        view.get("state")


def test_a_sensor_agent_that_reads_the_state_fails_and_an_oracle_one_may() -> None:
    info = {"t": 0.0, "state": {"position": np.zeros(3)}}
    with pytest.raises(OracleAccessError, match="info\\['state'\\]"):
        run_agent_step(_Peeker(), {}, info)
    assert run_agent_step(_OraclePeeker(), {}, info).shape == (4,)


def test_bad_actions_are_refused() -> None:
    class Broken(_OraclePeeker):
        def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> np.ndarray:
            return np.array([0.0, math.nan, 0.0, 0.0])

    with pytest.raises(AgentError, match="4 finite sticks"):
        run_agent_step(Broken(), {}, {"state": {}})


@pytest.mark.parametrize("name", [n for n, s in AGENTS.items() if s.measures == "sensors"])
def test_registered_sensor_agents_never_touch_the_state(name: str) -> None:
    # run_agent_step hands them a SensorInfoView, which raises on any access to "state".
    spec = AGENTS[name]
    env = gymnasium.make(spec.env_id, **spec.env_kwargs)  # the agent's own keywords too
    try:
        agent = make_agent(name, env)
        obs, info = env.reset(seed=3)
        agent.reset(seed=3)
        for _ in range(20):
            obs, _, term, trunc, info = env.step(run_agent_step(agent, obs, info))
            assert not (term or trunc)
    finally:
        env.close()


def test_registry_checks_airframe_and_names() -> None:
    env = gymnasium.make("uav_envs/QuadHover-v0")
    try:
        with pytest.raises(AgentError, match=r"coaxial.*quadrotor"):
            make_agent("coaxial-hover-sensors", env)
        with pytest.raises(AgentError, match="known agents"):
            make_agent("no-such-agent", env)
    finally:
        env.close()


def test_every_agent_declares_what_it_measures() -> None:
    for spec in AGENTS.values():
        assert spec.measures in ("sensors", "oracle")
        assert spec.airframe in ("coaxial", "quadrotor")
        assert spec.env_id in gymnasium.registry


# ------------------------------------------------------------------------------ building blocks
def test_corner_walls_and_heading_of_the_corner_plan() -> None:
    plan = load_floor_plan("corner")
    a, b = corner_walls(plan.wall_lines(1.0), (2.0, 2.0))
    # The inner faces are x = 0 and y = 0 with free space on the positive side: 2 m from each.
    assert {tuple(np.round(a.normal, 9)), tuple(np.round(b.normal, 9))} == {(1.0, 0.0), (0.0, 1.0)}
    assert a.distance((2.0, 2.0)) == pytest.approx(2.0) and b.distance((2.0, 2.0)) == pytest.approx(2.0)
    # One wall in front (west, y = 0) and the other on the left (south, x = 0): facing west.
    assert corner_heading((a, b)) == pytest.approx(-math.pi / 2)


def _scan_of_walls(
    position: np.ndarray, yaw: float, walls: list[KnownWall], angles: np.ndarray
) -> np.ndarray:
    """Ideal ranges of a level scanner at the CG to infinite wall faces (a second implementation)."""
    r = np.full(len(angles), np.inf)
    for w in walls:
        d = w.distance(position)
        for i, a in enumerate(angles):
            u = np.array([math.cos(yaw + a), math.sin(yaw + a)])
            den = -float(w.normal @ u)
            if den > 1e-9:
                r[i] = min(r[i], d / den)
    return r


def test_wall_locator_recovers_position_and_heading() -> None:
    walls = [KnownWall.from_segment((6.0, 0.0), (0.0, 0.0)), KnownWall.from_segment((0.0, 0.0), (0.0, 6.0))]
    angles = np.linspace(-3 * math.pi / 4, 3 * math.pi / 4, 541)
    truth, yaw = np.array([1.7, 2.3]), -1.4
    r = _scan_of_walls(truth, yaw, walls, angles)
    ok = np.isfinite(r) & (r < 5.0)
    pts = np.column_stack([r[ok] * np.cos(angles[ok]), r[ok] * np.sin(angles[ok])])
    fix = WallLocator(walls, gate=1.0).locate(pts, truth + np.array([0.3, -0.2]), yaw + 0.05)
    assert fix.position is not None and fix.yaw is not None
    assert fix.position == pytest.approx(truth, abs=1e-6)
    assert fix.yaw == pytest.approx(yaw, abs=1e-6)


def test_laser_geometry_mirrors_the_inverted_mount() -> None:
    spec = laser_spec("URG-04LX")
    mount = LaserMount.bottom_centre_inverted(0.0)
    geo = LaserGeometry(spec.angles(), mount.rotation, mount.position, spec.max_range)
    ranges = np.zeros(spec.n_beams, dtype=np.float32)
    ranges[np.argmin(np.abs(spec.angles() - math.pi / 2))] = 2.0  # scanner +90 deg
    pts = geo.level_points(ranges, 0.0, 0.0)
    assert pts == pytest.approx(np.array([[0.0, -2.0]]), abs=1e-9)  # the body's left


def test_level_points_undo_roll() -> None:
    spec = laser_spec("UTM-30LX")
    geo = LaserGeometry(spec.angles(), np.eye(3), np.zeros(3), spec.max_range)
    ranges = np.zeros(spec.n_beams)
    i = int(np.argmin(np.abs(spec.angles() - math.pi / 2)))
    ranges[i] = 2.0
    roll = 0.2
    pts = geo.level_points(ranges, roll, 0.0)
    expected = euler_to_rotation(roll, 0.0, 0.0) @ np.array([0.0, 2.0, 0.0])
    assert pts[0] == pytest.approx(expected[:2])


def test_baro_height_matches_the_sensor_module() -> None:
    p = np.array([101300.0, 101200.0, 100000.0])
    assert [baro_height(float(x), 101325.0) for x in p] == pytest.approx(pressure_to_height(p, 101325.0))


def test_kalman_filter_finds_a_constant_velocity() -> None:
    kf = PositionVelocityFilter(0.02, n_axes=2, accel_sigma=0.3, position_sigma=0.01)
    kf.reset()
    v = np.array([0.4, -0.3])
    for k in range(500):
        kf.predict(np.zeros(2))
        if k % 5 == 0:
            kf.update(v * 0.02 * k)
    assert kf.velocity == pytest.approx(v, abs=1e-3)


def test_scan_matching_recovers_a_translation_and_knows_a_corridor_is_degenerate() -> None:
    walls = [
        KnownWall.from_segment((20.0, 0.0), (-20.0, 0.0)),
        KnownWall.from_segment((0.0, -20.0), (0.0, 20.0)),
    ]
    angles = np.linspace(-2.3, 2.3, 700)

    def points(p: np.ndarray) -> np.ndarray:
        r = _scan_of_walls(p, 0.0, walls, angles)
        ok = np.isfinite(r) & (r < 8.0)
        return np.column_stack([r[ok] * np.cos(angles[ok]), r[ok] * np.sin(angles[ok])])

    a, b = np.array([3.0, 2.0]), np.array([3.12, 1.95])
    m = match_scans(points(a), points(b), 0.0)
    assert m is not None
    assert m.translation == pytest.approx(b - a, abs=1e-4)
    # One wall only (y = 0 face): along it (x) the scene constrains nothing.
    walls[:] = walls[:1]
    m1 = match_scans(points(a), points(b), 0.0)
    assert m1 is not None
    w, v = np.linalg.eigh(m1.information)
    assert abs(v[0, 0]) == pytest.approx(1.0, abs=1e-6)  # weakest direction is x
    assert w[0] < 1e-6 * w[1]
    assert m1.translation[1] == pytest.approx(-0.05, abs=1e-4)


def test_nearest_structure_beside_and_at_a_corner() -> None:
    x = np.linspace(-3.0, 3.0, 301)
    wall = np.column_stack([x, np.full_like(x, -1.4)])  # a wall 1.4 m on the left
    d, n = nearest_structure(wall, "left")  # type: ignore[misc]
    assert d == pytest.approx(1.4, abs=1e-3)
    assert n == pytest.approx([0.0, -1.0], abs=1e-3)
    # An inside corner, 1.4 m from both walls, seen symmetrically: by symmetry the nearest
    # structure lies along the diagonal to the corner.
    s = np.linspace(0.0, 3.0, 151)
    left = np.column_stack([s, np.full_like(s, -1.4)])
    ahead = np.column_stack([np.full_like(s, 1.4), -s])
    _, n2 = nearest_structure(np.vstack([left, ahead]), "left")  # type: ignore[misc]
    assert n2 == pytest.approx(np.array([1.0, -1.0]) / math.sqrt(2.0), abs=1e-9)


def test_waypoint_trajectory_visits_the_waypoints_at_rest() -> None:
    wps = np.array([[0.0, 0.0, 1.0], [4.0, 0.0, 1.0], [4.0, 0.1, 1.0]])
    tr = WaypointTrajectory(wps, speed=0.5, acceleration=0.25, start_delay=1.0)
    # First segment: trapezoid, 4 / 0.5 + 0.5 / 0.25 = 10 s; second: triangle, 2 sqrt(0.1 / 0.25).
    assert tr.durations == pytest.approx([10.0, 2.0 * math.sqrt(0.4)])
    p, v, _ = tr.at(11.0)
    assert p == pytest.approx([4.0, 0.0, -1.0]) and v == pytest.approx(np.zeros(3))
    p, v, a = tr.at(6.0)  # cruising
    assert v == pytest.approx([0.5, 0.0, 0.0]) and a == pytest.approx(np.zeros(3))
    assert p[0] == pytest.approx(0.5 * 0.25 * 4.0 + 0.5 * 3.0)
    assert tr.at(100.0)[0] == pytest.approx([4.0, 0.1, -1.0])


# ------------------------------------------------------------------------------ short flights
def _fly(
    name: str, seconds: float, seed: int = 0, **env_kwargs: Any
) -> tuple[np.ndarray, np.ndarray, Any, dict[str, Any]]:
    spec = AGENTS[name]
    env = gymnasium.make(spec.env_id, **env_kwargs)
    try:
        agent = make_agent(name, env)
        obs, info = env.reset(seed=seed)
        agent.reset(seed=seed)
        ts, ps = [], []
        for _ in range(round(seconds * 50)):
            obs, _, term, trunc, info = env.step(run_agent_step(agent, obs, info))
            ts.append(info["t"])
            ps.append(info["state"]["position"])
            assert not info["collision"], info["crash_reason"]
            if term or trunc:
                break
        return np.array(ts), np.array(ps), env.unwrapped.task, info  # type: ignore[attr-defined]
    finally:
        env.close()


@pytest.mark.parametrize(
    "name",
    [
        "coaxial-hover-sensors-lqr",
        "coaxial-hover-oracle",
        "quadrotor-hover-sensors",
        "quadrotor-hover-oracle",
    ],
)
def test_hover_agents_hold_the_corner_point(name: str) -> None:
    # Within the 0.5 m circle of the thesis's coaxial corner hover (section 4.7) after 5 s.
    t, p, task, _ = _fly(name, 8.0)
    e = metrics.horizontal_distance(p, task.goal_point())
    assert np.max(e[t >= 5.0]) < 0.5


def test_coaxial_thesis_hover_stays_in_the_air_on_sensors() -> None:
    t, p, task, _ = _fly("coaxial-hover-sensors", 8.0)
    assert len(t) == 400
    assert np.max(metrics.horizontal_distance(p, task.goal_point())[t >= 5.0]) < 1.0


def test_waypoint_agent_tracks_the_first_leg() -> None:
    t, p, task, _ = _fly("quadrotor-waypoints-oracle", 12.0)
    e = metrics.distance_to_segments(p, metrics.path_segments(task.path(), closed=False))
    assert np.max(e[t >= 5.0]) < 0.2  # the 0.20 m RMS target, here as a bound


def test_quadrotor_wall_follower_holds_its_distance() -> None:
    # Within the +-0.5 m of the thesis's wall following (section 4.7), moving along the wall.
    t, p, task, _ = _fly("quadrotor-wallfollow-sensors", 10.0)
    e = metrics.distance_to_segments(p, metrics.path_segments(task.path(), closed=False))
    assert np.max(e[t >= 5.0]) < 0.5
    assert p[-1, 0] - p[0, 0] > 2.0


@pytest.mark.slow
def test_coaxial_wall_follower_holds_its_distance_with_the_long_range_laser() -> None:
    # With the UTM-30LX the scene constrains the along-track motion (docs/evaluation.md).
    t, p, task, _ = _fly("coaxial-wallfollow-sensors-lqr", 12.0, laser="UTM-30LX")
    e = metrics.distance_to_segments(p, metrics.path_segments(task.path(), closed=False))
    assert np.max(e[t >= 5.0]) < 0.5
    assert p[-1, 0] - p[0, 0] > 1.0


def test_tilt_filter_learns_a_gyro_bias_and_ignores_a_leaning_ahrs() -> None:
    # At rest, gyros reading a constant bias: the filter learns it and stays level.
    f = TiltFilter(0.02)
    bias = np.array([0.01, -0.006, 0.0])
    for _ in range(3000):
        roll, pitch = f.update(bias, 0.0, 0.0)
    assert f.bias == pytest.approx(bias[:2], abs=1e-4)
    assert (roll, pitch) == pytest.approx((0.0, 0.0), abs=1e-4)
    # The unit then leans by 0.05 rad for 0.5 s (as an AHRS does under acceleration) while the
    # gyros show no rotation: the filter moves by about 0.5 s / 2 s of it, far less than the unit.
    for _ in range(25):
        roll, _ = f.update(bias, 0.05, 0.0)
    assert 0.0 < roll < 0.25 * 0.05


def test_local_wall_reference_points_at_the_hover_point() -> None:
    # (4.68)-(4.69) from the walls as seen from any pose give the hover point 2 m from both walls.
    from baselines.agents.hover import corner_roles, wall_line
    from baselines.control.reference import corner_reference
    from baselines.control.stick import heading_rotation

    plan = load_floor_plan("corner")
    front, side = corner_roles(corner_walls(plan.wall_lines(1.0), (2.0, 2.0)))
    for p, yaw in (((2.6, 1.3), -1.2), ((1.1, 2.9), 0.4)):
        ref = corner_reference(wall_line(front, p, yaw), wall_line(side, p, yaw), 2.0, 2.0)
        goal = np.asarray(p) + heading_rotation(yaw).T @ ref.position[:2]
        assert goal == pytest.approx([2.0, 2.0], abs=1e-9)


class _Reader(Agent):
    """A sensor-only agent that reads one given entry of ``obs`` or ``info``."""

    measures: ClassVar[Measures] = "sensors"
    airframe = "quadrotor"

    def __init__(self, where: str, key: str) -> None:
        self.where, self.key = where, key

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> np.ndarray:
        source = obs if self.where == "obs" else info
        source[self.key]
        return np.zeros(4)


@pytest.mark.parametrize("key", ["reward_position", "wind", "is_success", "crash_reason", "state"])
def test_sensor_agents_see_no_info_derived_from_the_truth(key: str) -> None:
    env = gymnasium.make("uav_envs/QuadHover-v0")
    try:
        obs, info = env.reset(seed=0)
        obs, _, _, _, info = env.step(np.zeros(4, np.float32))
        assert key in info
        with pytest.raises(OracleAccessError, match=key):
            run_agent_step(_Reader("info", key), obs, info)
        run_agent_step(_Reader("info", "sample_time"), obs, info)
        run_agent_step(_Reader("info", "t"), obs, info)
    finally:
        env.close()


def test_sensor_agents_get_the_sensor_entries_but_not_the_goal() -> None:
    env = gymnasium.make("uav_envs/QuadHover-v0")
    try:
        obs, info = env.reset(seed=0)
        assert "goal" in obs
        with pytest.raises(KeyError, match="goal"):
            run_agent_step(_Reader("obs", "goal"), obs, info)
        for key in ("laser", "imu", "baro"):
            run_agent_step(_Reader("obs", key), obs, info)
    finally:
        env.close()
