"""``MapEstimatedState``: the Navigate agents' known-map estimate as an observation, from the sensors only.

Checked against three independent things: the sensor-only Navigate agent's own estimator fed the
same observations (bit for bit), the ground truth ``info["state"]`` it never reads (error bounds
and the filter's standard deviations), and itself with the truth hidden or falsified below it
(identical estimates).
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.wrappers import FilterObservation

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import SensorInfoView, make_agent
from baselines.agents.navigate_sensors import SensorNavigateAgent
from baselines.wrappers import (
    EstimatedVelocityCommand,
    LaserFeatures,
    MapEstimatedState,
    ObservationDelta,
    OracleVelocityCommand,
)
from tests.baselines.wrappers.state_views import (
    FalseState,
    HideState,
    clone_rollouts,
    estimates,
    true_state_sticks,
)

NAV = {"plan_size": (8.0, 6.0)}


def test_the_estimate_never_reads_the_state() -> None:
    """The same sticks with ``info["state"]`` hidden (reading it raises) and falsified: identical
    estimates at every step."""
    env_id = "uav_envs/QuadWaypoints-v0"
    sticks = true_state_sticks(env_id, 2, 40, {})
    hidden = estimates(MapEstimatedState(HideState(gymnasium.make(env_id))), 2, sticks)
    false = estimates(MapEstimatedState(FalseState(gymnasium.make(env_id))), 2, sticks)
    assert np.array_equal(hidden, false)
    assert np.ptp(hidden[:, 0:2], axis=0).max() > 0.05  # [m]: it moved and the estimate followed


@pytest.mark.parametrize(
    ("env_id", "agent_name"),
    [
        ("uav_envs/CoaxialNavigate-v0", "coaxial-navigate-sensors"),
        ("uav_envs/QuadNavigate-v0", "quadrotor-navigate-sensors"),
    ],
)
def test_estimate_is_the_navigate_agents_estimate(env_id: str, agent_name: str) -> None:
    """60 control steps (1.2 s) flown forward on the true state: the entries are the agent's
    estimator's, bit for bit, on the same observations (its position, velocity and attitude, the
    square roots of its covariance's diagonal)."""
    env = MapEstimatedState(OracleVelocityCommand(gymnasium.make(env_id, **NAV), frame="heading"))
    raw = env.env.env
    agent = make_agent(agent_name, raw)
    assert isinstance(agent, SensorNavigateAgent)
    agent.reset(seed=1)
    obs, info = env.reset(seed=1)
    fixes = 0
    for k in range(60):
        sensors = {key: obs[key] for key in ("imu", "baro", "laser", "goal")}
        agent.act(sensors, SensorInfoView(info, "test"))  # builds its estimator at k == 0
        est, mine = agent.last_estimate, env.source.last
        assert est is not None
        for key in ("position", "velocity", "euler", "body_rates", "covariance"):
            assert np.array_equal(getattr(est, key), getattr(mine, key)), (k, key)
        want = np.concatenate([est.position, est.velocity, est.euler]).astype(np.float32)
        assert np.array_equal(obs["estimate"], want), k
        assert np.array_equal(obs["estimate_std"], np.sqrt(np.diagonal(est.covariance)).astype(np.float32))
        fixes += bool(est.fix)
        obs, _, terminated, _, info = env.step(np.array([0.3, 0.0, 0.0, 0.0], np.float32))
        assert not terminated
    assert fixes >= 10  # localizer positions took part (measured: coaxial 12, quadrotor 48)
    env.close()


@pytest.mark.parametrize(
    ("env_id", "seed"), [("uav_envs/QuadWallFollow-v0", 3), ("uav_envs/CoaxialWaypoints-v0", 3)]
)
def test_estimate_tracks_the_truth(env_id: str, seed: int) -> None:
    """Flown on the true state, 0.3 m/s forward for 1 s then 1 s of hold (nominal noise): the
    estimate against ``info["state"]``, and each error within 3 of the filter's standard deviations.

    Measured: QuadWallFollow seed 3 horizontal error 0.0065 m median, 0.0145 m at most; velocity
    0.028 / 0.045 m/s; yaw 0.006 rad; CoaxialWaypoints seed 3 0.019 / 0.031 m, 0.056 / 0.079 m/s,
    0.003 rad; every error at most 2.0 standard deviations.
    """
    env = MapEstimatedState(OracleVelocityCommand(gymnasium.make(env_id), frame="heading"))
    env.reset(seed=seed)
    ep, ev, ey, z = [], [], [], []
    for k in range(100):
        obs, _, terminated, _, info = env.step(np.array([0.3 if k < 50 else 0.0, 0, 0, 0], np.float32))
        assert not terminated
        e, s, st = obs["estimate"].astype(np.float64), obs["estimate_std"].astype(np.float64), info["state"]
        d = np.concatenate([e[:3] - st["position"], e[3:6] - st["velocity"]])
        ep.append(np.hypot(d[0], d[1]))
        ev.append(np.hypot(d[3], d[4]))
        ey.append(abs((e[8] - st["euler"][2] + np.pi) % (2 * np.pi) - np.pi))
        z.append(np.abs(d) / s)
    env.close()
    assert np.max(ep) < 0.06  # [m]
    assert np.median(ev) < 0.1 and np.max(ev) < 0.15  # [m/s]
    assert np.max(ey) < 0.02  # [rad]
    assert np.max(z) < 3.0


def test_rebuilt_on_each_navigate_plan() -> None:
    """Navigate draws a new plan at each reset: the estimator is rebuilt on it, at its start."""
    env = MapEstimatedState(gymnasium.make("uav_envs/QuadNavigate-v0", **NAV))
    maps = []
    for seed in (1, 2):
        obs, info = env.reset(seed=seed)
        assert env.estimator is not None
        maps.append(env.estimator.localizer.known.walls.copy())
        assert np.linalg.norm(obs["estimate"][:2] - info["state"]["position"][:2]) < 0.05  # [m]
    assert maps[0].shape != maps[1].shape or not np.array_equal(maps[0], maps[1])
    env.close()


def test_composes_with_the_command_and_feature_wrappers() -> None:
    """Under ``LaserFeatures`` (which drops the scan), ``ObservationDelta`` and ``FilterObservation``,
    over ``EstimatedVelocityCommand(state="map")``: the command flies on the same estimate."""
    inner = EstimatedVelocityCommand(gymnasium.make("uav_envs/QuadNavigate-v0", **NAV), state="map")
    mapped = MapEstimatedState(inner)
    env = FilterObservation(
        ObservationDelta(LaserFeatures(mapped), ["estimate"]),
        ["estimate", "estimate_std", "estimate_delta", "laser_sectors", "imu"],
    )
    obs, _ = env.reset(seed=1)
    assert set(obs) == {"estimate", "estimate_std", "estimate_delta", "laser_sectors", "imu"}
    for _ in range(10):
        obs, *_ = env.step(np.array([0.5, 0.0, 0.0, 0.0], np.float32))
        assert obs in env.observation_space
        state = inner._state
        assert state is not None
        want = np.concatenate([state["position"], state["velocity"], state["euler"]]).astype(np.float32)
        assert np.array_equal(obs["estimate"], want)
    env.close()


def test_pickles_and_deep_copies() -> None:
    """A pickled and a deep-copied wrapper repeat the original's rollout after ``reset``."""
    outs = clone_rollouts(MapEstimatedState(gymnasium.make("uav_envs/CoaxialWallFollow-v0")))
    assert all(np.array_equal(outs[0], o) for o in outs[1:])


def test_refuses_tasks_it_would_start_lost_on() -> None:
    hover = gymnasium.make("uav_envs/QuadHover-v0")
    with pytest.raises(
        ValueError, match=r"HoverTask perturbs its start by up to 0\.71 m.*wall gate \(0\.3 m\)"
    ):
        MapEstimatedState(hover)
    with pytest.raises(ValueError, match="HoverTask perturbs"):  # the command wrappers share the check
        EstimatedVelocityCommand(hover, state="map")
    hover.close()
    safmc = gymnasium.make("uav_envs/QuadSAFMC-v0")
    with pytest.raises(ValueError, match=r"SAFMCTask starts at height 0\.18 m"):
        MapEstimatedState(safmc)
    safmc.close()
    no_laser = gymnasium.make("uav_envs/QuadWaypoints-v0", laser=None)
    with pytest.raises(ValueError, match="'laser'"):
        MapEstimatedState(no_laser)
    no_laser.close()
