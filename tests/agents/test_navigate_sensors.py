"""The sensor-only Navigate agents: they never read the ground truth, track it, and reach the goal."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import AGENTS, AgentError, make_agent
from baselines.agents.base import SENSOR_OBS_KEYS
from baselines.agents.navigate_sensors import MapEstimatorConfig, MapStateEstimator, SensorNavigateAgent


class _NoState(Mapping[str, Any]):
    """An ``info`` that fails the test on any look-up of ``"state"`` (or anything but the timing keys)."""

    def __init__(self, info: Mapping[str, Any]) -> None:
        self._info = {k: v for k, v in info.items() if k in ("t", "sample_time")}

    def __getitem__(self, key: str) -> Any:
        if key not in self._info:
            raise AssertionError(f"the sensor-only agent read info[{key!r}]")
        return self._info[key]

    def get(self, key: str, default: Any = None) -> Any:
        if key not in ("t", "sample_time"):
            raise AssertionError(f"the sensor-only agent read info.get({key!r})")
        return self._info.get(key, default)

    def __contains__(self, key: object) -> bool:
        if key == "state":
            raise AssertionError("the sensor-only agent asked whether info has 'state'")
        return key in self._info

    def __iter__(self) -> Any:
        return iter(self._info)

    def __len__(self) -> int:
        return len(self._info)


@pytest.mark.parametrize(
    ("env_id", "agent"),
    [
        ("uav_envs/QuadNavigate-v0", "quadrotor-navigate-sensors"),
        ("uav_envs/CoaxialNavigate-v0", "coaxial-navigate-sensors"),
    ],
)
def test_sensor_agent_flies_without_the_state_and_tracks_it(env_id: str, agent: str) -> None:
    """25 steps (0.5 s) on an 8 m x 6 m plan: the agent sees only the sensor entries and an info
    whose 'state' fails the test; its estimate, checked against the truth here, is within 0.1 m and
    0.05 rad."""
    env = gymnasium.make(env_id, plan_size=(8.0, 6.0))
    pilot = make_agent(agent, env)
    assert isinstance(pilot, SensorNavigateAgent) and pilot.measures == "sensors"
    assert AGENTS[agent].measures == "sensors" and AGENTS[agent].task == "navigate"
    obs, info = env.reset(seed=1)
    pilot.reset(1)
    for _ in range(25):
        sensors = {k: v for k, v in obs.items() if k in SENSOR_OBS_KEYS}
        assert "goal" not in sensors
        sticks = pilot.act(sensors, _NoState(info))
        assert sticks.shape == (4,) and np.all(np.isfinite(sticks))
        obs, _, terminated, _, info = env.step(np.clip(sticks, -1, 1).astype(np.float32))
        assert not terminated, info.get("crash_reason")
    env.close()
    est = pilot.last_estimate
    assert est is not None
    truth = info["state"]
    assert np.linalg.norm(est.position[:2] - truth["position"][:2]) < 0.1  # [m]
    assert abs(math.remainder(float(est.euler[2] - truth["euler"][2]), math.tau)) < 0.05  # [rad]
    assert pilot.diagnostics["map_fixes"] >= 1
    # The route starts at the mission's start point (the plan's), not at the true position.
    assert pilot.route is not None and np.allclose(pilot.route[0, :2], env.unwrapped.plan.start().ned[:2])


def test_estimator_fuses_a_position_only_along_the_observed_direction() -> None:
    """A localizer fix whose covariance pins only east (side walls of a corridor along north) moves
    the east estimate onto it and leaves north alone; a fix that pins nothing is not fused."""
    from baselines.geometry import LaserGeometry
    from baselines.localization.planar import KnownMap, LocalizationResult

    class Localizer:
        """Returns a set result whatever the scan."""

        def __init__(self, pose: list[float], sd: tuple[float, float]) -> None:
            cov = np.zeros((3, 3))
            cov[0, 0], cov[1, 1], cov[2, 2] = sd[0] ** 2, sd[1] ** 2, math.inf
            self.result = LocalizationResult(np.array(pose), cov, 0, 2, False, False, True)

        def reset(self, pose: Any) -> None:
            pass

        def update(self, *args: Any) -> LocalizationResult:
            return self.result

    laser = LaserGeometry(np.linspace(-2.0, 2.0, 11), np.eye(3), np.zeros(3), 30.0)
    known = KnownMap(np.zeros((0, 2)), math.pi / 2)
    est = MapStateEstimator(0.02, laser, known, 101325.0, config=MapEstimatorConfig(start_sigma=0.3))
    est.reset([0.5, 0.3, -1.0])
    est.localizer = Localizer([-3.0, 0.0, 0.0], (3.0, 0.01))  # type: ignore[assignment]
    imu = np.array([0, 0, -9.81, 0, 0, 0, 0, 0, 0.0])
    obs = {"imu": imu, "baro": np.array([101313.0]), "laser": np.ones(11)}
    out = est.update(obs, {})
    assert est.status.partial == 1 and est.status.fixes == 1
    # East: the Kalman update of a 0.3 m prior by a 0.01 m fix (+ the 0.03 m model error) at 0.
    w = 0.3**2 / (0.3**2 + 0.01**2 + 0.03**2)
    assert out.position[1] == pytest.approx(0.3 * (1.0 - w), abs=1e-9)
    assert out.position[0] == pytest.approx(0.5, abs=1e-9)  # north untouched by the -3 m
    est.localizer = Localizer([-3.0, 0.0, 0.0], (3.0, 2.0))  # type: ignore[assignment]
    est.update({**obs, "laser": np.full(11, 2.0)}, {})
    assert est.status.no_fix == 1 and est.status.fixes == 1
    with pytest.raises(AgentError, match="imu"):
        est.update({"baro": obs["baro"]}, {})
    with pytest.raises(AgentError, match="max_fix_sigma"):
        MapEstimatorConfig(max_fix_sigma=0.0)


@pytest.mark.slow
def test_sensor_agent_reaches_the_goal() -> None:
    """Seed 0 on an 8 m x 6 m plan: the coaxial reaches the goal on its sensors in about 12 s.

    One seed that it flies (10/10 on seeds 0-9 of the packaged plan; see docs/evaluation.md,
    Navigate): the check is that the localization, the filter and the loops work together to the
    goal, with no collision.
    """
    from baselines.evaluate import run_episode

    env = gymnasium.make("uav_envs/CoaxialNavigate-v0", plan_size=(8.0, 6.0), max_episode_steps=900)
    pilot = make_agent("coaxial-navigate-sensors", env)
    log = run_episode(env, pilot, seed=0)
    env.close()
    assert log.success and not log.collision
    assert log.goal is not None and np.linalg.norm(np.array(log.position[-1]) - log.goal) <= 0.5


def _cast(segments: np.ndarray, pose: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
    """Exact ranges from ``pose`` ``(x, y, yaw)`` to the nearest segment (``(k, 2, 2)``), 0 for none."""
    x, y, yaw = pose
    phi = yaw + angles
    u = np.stack([np.cos(phi), np.sin(phi)], -1)[:, None, :]
    a = segments[None, :, 0, :] - np.array([x, y])
    e = segments[None, :, 1, :] - segments[None, :, 0, :]
    den = u[..., 0] * e[..., 1] - u[..., 1] * e[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (a[..., 0] * e[..., 1] - a[..., 1] * e[..., 0]) / den
        v = (a[..., 0] * u[..., 1] - a[..., 1] * u[..., 0]) / den
    hit = (np.abs(den) > 1e-12) & (s > 1e-9) & (v >= 0.0) & (v <= 1.0)
    r = np.where(hit, s, np.inf).min(axis=1)
    return np.where(r < max_range, r, 0.0)


@pytest.mark.parametrize(
    ("pose", "offset"),
    [((2.0, 2.5, 0.4), (0.0, -0.75)), ((3.5, 2.0, 2.0), (0.7, 0.0)), ((3.5, 2.0, 2.0), (0.5, 0.5))],
)
def test_estimator_recovers_a_displaced_estimate_from_a_window_of_starts(
    pose: tuple[float, float, float], offset: tuple[float, float]
) -> None:
    """An estimate 0.7-0.75 m off (beyond the localizer's 0.5 m corner and 0.3 m wall gates) at
    rest in an L-shaped room with a 0.6 m pillar, seen by a 4 m, 240-degree laser: without the
    search no scan pairs and the estimate stays off; with it, after 0.5 s without a fix, one scan
    brings it back within 0.02 m of the pose the scans were cast from.

    (Other offsets, e.g. 0.6 m along a pillar side, pair an observed pillar corner with its
    neighbour: a self-consistent wrong fix the ordinary scans take, so no search starts.)"""
    from baselines.geometry import LaserGeometry
    from baselines.localization.planar import KnownMap

    room = np.array([[0.0, 0.0], [8.0, 0.0], [8.0, 4.0], [5.0, 4.0], [5.0, 6.0], [0.0, 6.0]])
    pillar = np.array([[2.5, 3.5], [3.1, 3.5], [3.1, 4.1], [2.5, 4.1]])
    segments = np.concatenate([np.stack([c, np.roll(c, -1, axis=0)], axis=1) for c in (room, pillar)])
    convex = np.array([False, False, False, True, False, False, True, True, True, True])
    known = KnownMap(np.concatenate([room, pillar]), math.pi / 2, convex, segments)
    angles = np.linspace(-2.0 / 3.0 * math.pi, 2.0 / 3.0 * math.pi, 682)
    laser = LaserGeometry(angles, np.eye(3), np.zeros(3), 4.0)
    truth = np.array(pose)
    ranges = _cast(segments, truth, angles, 4.0)
    imu = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.0, 0.0, truth[2]])
    start = [truth[0] + offset[0], truth[1] + offset[1], -1.0]

    def fly(config: MapEstimatorConfig, steps: int) -> MapStateEstimator:
        est = MapStateEstimator(0.02, laser, known, 101325.0, config=config)
        est.reset(start)
        for k in range(steps):
            obs = {"imu": imu, "baro": np.array([101313.0]), "laser": ranges}
            est.update(obs, {"sample_time": {"laser": 0.02 * k}})
        return est

    # (Without one-direction fixes: a wall alone may pair and fix the direction across it.)
    off = fly(MapEstimatorConfig(recover_after=math.inf, one_direction_fixes=False), 40)
    assert off.status.fixes == 0 and off.status.searches == 0
    assert np.linalg.norm(off.filter.x[:2] - truth[:2]) > 0.5
    est = fly(MapEstimatorConfig(), 40)
    assert est.status.recoveries == 1 and est.status.ambiguous == 0
    assert np.linalg.norm(est.filter.x[:2] - truth[:2]) < 0.02  # [m]
    # Once back, the ordinary scans fix it: no further search.
    assert est.status.searches == 1 and est.status.fixes > 10


def _one_wall_scene(pose: tuple[float, float, float]) -> tuple[Any, Any, np.ndarray, np.ndarray]:
    """A 20 m x 12 m room seen by a 4 m, 240-degree laser from ``pose``: known map, laser, truth, scan."""
    from baselines.geometry import LaserGeometry
    from baselines.localization.planar import KnownMap

    room = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 12.0], [0.0, 12.0]])
    segments = np.stack([room, np.roll(room, -1, axis=0)], axis=1)
    known = KnownMap(room, math.pi / 2, np.zeros(4, dtype=bool), segments)
    angles = np.linspace(-2.0 / 3.0 * math.pi, 2.0 / 3.0 * math.pi, 682)
    laser = LaserGeometry(angles, np.eye(3), np.zeros(3), 4.0)
    truth = np.array(pose)
    return known, laser, truth, _cast(segments, truth, angles, 4.0)


def _fly_static(
    known: Any,
    laser: Any,
    truth: np.ndarray,
    ranges: np.ndarray,
    start: list[float],
    config: MapEstimatorConfig,
    steps: int,
    position_sigma: tuple[float, float] | None = None,
) -> MapStateEstimator:
    """The estimator at rest (exact IMU, the same scan each step) from ``start``."""
    imu = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.0, 0.0, truth[2]])
    est = MapStateEstimator(0.02, laser, known, 101325.0, config=config)
    est.reset(start)
    if position_sigma is not None:
        pp = est.filter.P
        pp[0, 0], pp[1, 1] = position_sigma[0] ** 2, position_sigma[1] ** 2
        est.filter.P = pp
    for k in range(steps):
        est.update(
            {"imu": imu, "baro": np.array([101313.0]), "laser": ranges}, {"sample_time": {"laser": 0.02 * k}}
        )
    return est


def test_a_single_wall_fixes_the_position_across_it() -> None:
    """1 m from one wall of a 20 m x 12 m room, every other wall beyond the 4 m range: the localizer
    pairs one wall (no ``position_valid``). Started 0.2 m off across the wall and 0.4 m along it, the
    estimator without one-direction fixes fuses nothing and stays off; with them the distance to the
    wall is the scan's (within 0.02 m) and the position along the wall, which the scan cannot tell,
    is left where it was (within 0.05 m of 0.4 m off)."""
    known, laser, truth, ranges = _one_wall_scene((10.0, 1.0, 0.0))
    start = [truth[0] + 0.4, truth[1] + 0.2, -1.0]
    old = _fly_static(known, laser, truth, ranges, start, MapEstimatorConfig(one_direction_fixes=False), 30)
    assert old.status.fixes == 0
    assert old.last_result is not None and not old.last_result.position_valid
    assert abs(old.filter.x[1] - truth[1] - 0.2) < 0.01
    new = _fly_static(known, laser, truth, ranges, start, MapEstimatorConfig(), 30)
    assert new.status.one_direction == 30 and new.status.recoveries == 0
    assert abs(new.filter.x[1] - truth[1]) < 0.02  # [m]
    assert abs(new.filter.x[0] - truth[0] - 0.4) < 0.05  # [m]


def test_search_window_follows_the_covariance_along_a_wall() -> None:
    """A corner 2 m ahead and 1 m to the side, the estimate 1.5 m off along the side wall (as after a
    drift that the side wall's one-direction fixes held across) with a 0.6 m standard deviation
    along it: the fixed 0.8 m window finds no start within the gates and the estimate stays off; the
    window stretched to three standard deviations along the covariance recovers it (0.02 m)."""
    known, laser, truth, ranges = _one_wall_scene((18.0, 1.0, 0.0))
    start = [truth[0] + 1.5, truth[1], -1.0]
    sigma = (0.6, 0.05)
    fixed = MapEstimatorConfig(recover_sigmas=math.inf)
    old = _fly_static(known, laser, truth, ranges, start, fixed, 40, sigma)
    assert old.status.searches > 0 and old.status.recoveries == 0
    assert abs(old.filter.x[0] - truth[0]) > 1.0
    new = _fly_static(known, laser, truth, ranges, start, MapEstimatorConfig(), 40, sigma)
    assert new.status.recoveries == 1 and new.status.ambiguous == 0
    assert np.linalg.norm(new.filter.x[:2] - truth[:2]) < 0.02  # [m]


def test_recovery_settings_are_checked() -> None:
    for bad in (
        {"recover_after": 0.0},
        {"recover_step": -1.0},
        {"recover_radius": math.nan},
        {"recover_min_fit": 1.5},
        {"recover_tolerance": 0.0},
        {"recover_sigmas": math.nan},
        {"recover_max_radius": 0.5},
        {"bias_rate_time_constant": -1.0},
        {"bias_rate_time_constant": math.inf},
    ):
        with pytest.raises(AgentError, match=next(iter(bad))):
            MapEstimatorConfig(**bad)


def test_recovery_refuses_a_pose_outside_the_walls_bounding_box(monkeypatch: pytest.MonkeyPatch) -> None:
    """A scan that the outside of a 10 m square room's corner explains exactly (cast from
    (-1.5, -1.5), facing the corner (0, 0); the known walls are lines, paired from either side),
    the estimate started 0.8 m from that pose (beyond the localizer's gates, so that only the
    wall y = 0 pairs and the search starts after 0.5 s). The search finds the outside pose, which
    fits every point; it lies outside the bounding box of the known walls, where the vehicle
    cannot be, so it is refused and the estimate keeps its x. Without the guard it is fused."""
    from baselines.geometry import LaserGeometry
    from baselines.localization.planar import KnownMap

    room = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    segments = np.stack([room, np.roll(room, -1, axis=0)], axis=1)
    known = KnownMap(room, math.pi / 2, np.array([False, False, False, False]), segments)
    angles = np.linspace(-2.0 / 3.0 * math.pi, 2.0 / 3.0 * math.pi, 682)
    laser = LaserGeometry(angles, np.eye(3), np.zeros(3), 4.0)
    outside = np.array([-1.5, -1.5, math.pi / 4])
    ranges = _cast(segments, outside, angles, 4.0)
    imu = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.0, 0.0, outside[2]])
    start = [outside[0] - 0.8, outside[1], -1.0]

    def fly() -> MapStateEstimator:
        est = MapStateEstimator(0.02, laser, known, 101325.0, config=MapEstimatorConfig())
        est.reset(start)
        for k in range(40):
            obs = {"imu": imu, "baro": np.array([101313.0]), "laser": ranges}
            est.update(obs, {"sample_time": {"laser": 0.02 * k}})
        return est

    guarded = fly()
    assert guarded.status.searches > 0 and guarded.status.recoveries == 0
    assert abs(guarded.filter.x[0] - start[0]) < 0.05  # [m] x not moved to the outside pose
    monkeypatch.setattr(MapStateEstimator, "_inside_walls", lambda self, pose: True)
    unguarded = fly()
    assert unguarded.status.recoveries >= 1
    assert np.linalg.norm(unguarded.filter.x[:2] - outside[:2]) < 0.05  # [m]


def test_the_tilt_bias_is_carried_on_at_its_learnt_rate_between_fixes() -> None:
    """At rest 1.5 m from two walls of a 10 m room (4 m, 240-degree laser), level, with a gyro
    pitch-rate bias of 0.01 rad/s (0.57 deg/s; the ArduIMU's turn-on bias is 0.5 deg/s per axis)
    that the tilt filter has not learnt: its pitch, and with it the thrust-tilt acceleration, runs
    off, and the fixes of the first 6 s hold the position by an acceleration bias that grows by
    about 0.04 m/s^2 a second. Then 3 s without a scan. Held constant (``bias_rate_time_constant``
    0, the estimator before) the bias falls behind and the estimate ends 0.40 m off the pose;
    carried on at the rate learnt under the fixes (3 s time constant), 0.28 m (measured; the
    rate, learnt over a growth that slows as the tilt filter's integral takes up the gyro bias, is
    about 0.03 m/s^3)."""
    from dataclasses import replace

    from baselines.agents.navigate_sensors import NAVIGATE_AHRS_CONFIG
    from baselines.geometry import LaserGeometry
    from baselines.localization.planar import KnownMap

    room = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    segments = np.stack([room, np.roll(room, -1, axis=0)], axis=1)
    known = KnownMap(room, math.pi / 2, np.zeros(4, dtype=bool), segments)
    angles = np.linspace(-2.0 / 3.0 * math.pi, 2.0 / 3.0 * math.pi, 682)
    laser = LaserGeometry(angles, np.eye(3), np.zeros(3), 4.0)
    truth = np.array([1.5, 1.5, -3.0 * math.pi / 4.0])  # facing the corner
    ranges = _cast(segments, truth, angles, 4.0)
    imu = np.array([0.0, 0.0, -9.81, 0.0, 0.01, 0.0, 0.0, 0.0, truth[2]])

    def drift(rate_time_constant: float) -> float:
        config = replace(
            NAVIGATE_AHRS_CONFIG, bias_rate_time_constant=rate_time_constant, fix_time_offset=None
        )
        est = MapStateEstimator(0.02, laser, known, 101325.0, tilt_filter=True, config=config)
        est.reset([truth[0], truth[1], -1.0])
        for k in range(450):
            obs: dict[str, Any] = {"imu": imu, "baro": np.array([101313.0])}
            if k < 300:
                obs["laser"] = ranges
            est.update(obs, {"sample_time": {"laser": 0.02 * min(k, 299)}})
        assert est.status.fixes > 250 and est.status.recoveries == 0
        return float(np.linalg.norm(est.filter.x[:2] - truth[:2]))

    held, carried = drift(0.0), drift(3.0)
    assert held > 0.35  # [m]
    assert carried < 0.8 * held


def _swaying_flight(gyro_bias: tuple[float, float], config: MapEstimatorConfig) -> tuple[Any, float]:
    """10 s of a synthetic flight, 1.5 m from two walls of a 10 m room (4 m, 240-degree laser), facing
    the corner: pitch ``0.03 sin(t)`` rad, the thrust holding the height, so that the vehicle sways
    along its heading by its thrust-only acceleration (6.22) (about 0.3 m). The IMU reads that
    thrust, the true body rates plus ``gyro_bias`` (roll, pitch) [rad/s], and the attitude of a
    DCM unit (section 3.6; :class:`~uav_envs.sensors.attitude.ComplementaryAttitudeModel` with its
    0.5 s pull): integrated rates pulled to the tilt of the specific force, which for the
    thrust-only force is level, so the unit leans to the level whatever the pitch. A scan every
    step from the true pose. Returns the estimator and the RMS of its roll and pitch error over
    the last 3 s [rad] (the larger axis)."""
    from dataclasses import replace

    from baselines.estimation.kalman import ned_acceleration
    from baselines.geometry import LaserGeometry
    from baselines.localization.planar import KnownMap

    room = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    segments = np.stack([room, np.roll(room, -1, axis=0)], axis=1)
    known = KnownMap(room, math.pi / 2, np.zeros(4, dtype=bool), segments)
    angles = np.linspace(-2.0 / 3.0 * math.pi, 2.0 / 3.0 * math.pi, 682)
    laser = LaserGeometry(angles, np.eye(3), np.zeros(3), 4.0)
    yaw, dt, g = -3.0 * math.pi / 4.0, 0.02, 9.81
    config = replace(config, fix_time_offset=None)
    est = MapStateEstimator(dt, laser, known, 101325.0, tilt_filter=True, config=config)
    p, v = np.array([1.5, 1.5]), np.zeros(2)
    est.reset([p[0], p[1], -1.0])
    unit = np.zeros(2)
    errors = []
    for k in range(500):
        t = k * dt
        pitch, pitch_rate = 0.03 * math.sin(t), 0.03 * math.cos(t)
        f = np.array([0.0, 0.0, -g / math.cos(pitch)])
        rates = np.array([gyro_bias[0], pitch_rate + gyro_bias[1], 0.0])
        unit += dt * (rates[:2] - 2.0 * unit)  # the unit's pull to the (level) specific-force tilt
        imu = np.array([*f, *rates, unit[0], unit[1], yaw])
        ranges = _cast(segments, np.array([p[0], p[1], yaw]), angles, 4.0)
        e = est.update(
            {"imu": imu, "baro": np.array([101313.0]), "laser": ranges}, {"sample_time": {"laser": t}}
        )
        if t >= 7.0:
            errors.append(np.asarray(e.euler[:2]) - np.array([0.0, pitch]))
        a = ned_acceleration(f, [0.0, pitch, yaw])[:2]
        p, v = p + dt * v + 0.5 * dt * dt * a, v + dt * a
    assert est.status.fixes > 450 and est.status.recoveries == 0
    return est, float(np.sqrt(np.mean(np.square(errors), axis=0)).max())


@pytest.mark.parametrize("gyro_bias", [(0.0, 0.0), (-0.013, 0.01)])
def test_the_rate_state_learns_the_gyro_bias_and_not_the_units_lean(gyro_bias: tuple[float, float]) -> None:
    """The tilt filter's error ramps at the gyro bias it has not learnt and moves by its pull to the
    leaning unit; with the pull entered as a known input the filter's rate state
    (``tilt_rate_sigma``, :data:`NAVIGATE_RATE_STATE_CONFIG`) is the unlearnt bias, which it moves
    into the tilt filter. On the swaying flight of :func:`_swaying_flight` (the unit's pitch errs by
    up to 0.03 rad, the lean) the gyro bias is learnt within 1.5 mrad/s in 10 s (the ArduIMU's
    turn-on bias is 8.7 mrad/s per axis), a zero bias stays zero, and the roll and pitch the loops
    fly on err by less than 1.5 mrad RMS over the last 3 s (with the pull left out of the model,
    3.2-3.4 mrad and 1.7 mrad/s). Without the rate state (:data:`NAVIGATE_AHRS_CONFIG`, registered)
    the tilt filter's own integral, pulled to the unit over 16 s, has learnt under half of a
    0.01 rad/s bias."""
    from baselines.agents.navigate_sensors import NAVIGATE_RATE_STATE_CONFIG

    est, tilt_rms = _swaying_flight(gyro_bias, NAVIGATE_RATE_STATE_CONFIG)
    np.testing.assert_allclose(est.gyro_bias_estimate(), gyro_bias, atol=1.5e-3)  # [rad/s]
    assert tilt_rms < 1.5e-3  # [rad]
    if gyro_bias[1] != 0.0:
        from baselines.agents.navigate_sensors import NAVIGATE_AHRS_CONFIG

        before, _ = _swaying_flight(gyro_bias, NAVIGATE_AHRS_CONFIG)
        assert abs(before.gyro_bias_estimate()[1]) < 0.5 * gyro_bias[1]
