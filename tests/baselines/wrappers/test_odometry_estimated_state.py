"""``OdometryEstimatedState``: the wall followers' laser-odometry estimate as an observation, sensors only.

Checked against the sensor-only wall-follow agent's own estimate while it flies (bit for bit), the
ground truth it never reads (moved into the odometry frame: origin and heading of the start), and
itself with the truth hidden or falsified below it (identical estimates).
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import make_agent
from baselines.agents.base import run_agent_step
from baselines.agents.wall_follow import WallFollowAgent
from baselines.wrappers import OdometryEstimatedState, OracleVelocityCommand
from tests.baselines.wrappers.state_views import (
    FalseState,
    HideState,
    clone_rollouts,
    estimates,
    true_state_sticks,
)


def test_the_estimate_never_reads_the_state() -> None:
    """The same sticks with ``info["state"]`` hidden (reading it raises) and falsified: identical
    estimates at every step."""
    env_id = "uav_envs/QuadHover-v0"
    sticks = true_state_sticks(env_id, 2, 40, {})
    hidden = estimates(OdometryEstimatedState(HideState(gymnasium.make(env_id))), 2, sticks)
    false = estimates(OdometryEstimatedState(FalseState(gymnasium.make(env_id))), 2, sticks)
    assert np.array_equal(hidden, false)
    assert np.ptp(hidden[:, 0:2], axis=0).max() > 0.05  # [m]: it moved and the estimate followed


@pytest.mark.parametrize("airframe", ["quadrotor", "coaxial"])
def test_estimate_is_the_flying_wall_followers(airframe: str) -> None:
    """The agent ``<airframe>-wallfollow-sensors`` flies its own sticks for 60 steps; the wrapper
    over the same environment gives its filter's state, heading and covariance, bit for bit."""
    env_id = f"uav_envs/{'Quad' if airframe == 'quadrotor' else 'Coaxial'}WallFollow-v0"
    env = OdometryEstimatedState(gymnasium.make(env_id))
    pilot = make_agent(f"{airframe}-wallfollow-sensors", env.env)
    assert isinstance(pilot, WallFollowAgent)
    obs, info = env.reset(seed=1)
    pilot.reset(1)
    for k in range(60):
        sticks = run_agent_step(pilot, obs, info)
        mine = env.agent
        assert np.array_equal(pilot.kf.x, mine.kf.x) and np.array_equal(pilot.kf.P, mine.kf.P), k
        assert pilot.yaw == mine.yaw
        want = np.concatenate([pilot.kf.position, pilot.kf.velocity]).astype(np.float32)
        assert np.array_equal(obs["estimate"][:6], want) and obs["estimate"][8] == np.float32(pilot.yaw)
        obs, _, terminated, _, info = env.step(sticks)
        assert not terminated
    assert pilot.fused_scans >= 10  # scan matches took part
    env.close()


@pytest.mark.parametrize(
    ("env_id", "seed"),
    [("uav_envs/QuadWallFollow-v0", 3), ("uav_envs/CoaxialWaypoints-v0", 3), ("uav_envs/QuadSAFMC-v0", 1)],
)
def test_estimate_tracks_the_truth_in_the_odometry_frame(env_id: str, seed: int) -> None:
    """Flown on the true state, 0.3 m/s forward for 1 s then 1 s of hold (nominal noise): the
    estimate against ``info["state"]`` moved into the odometry frame.

    Measured: QuadWallFollow seed 3 horizontal error 0.0200 m median, 0.0325 m at most, velocity
    0.030 / 0.106 m/s, heading 0.002 rad; CoaxialWaypoints seed 3 0.0029 / 0.0149 m,
    0.023 / 0.053 m/s, 0.013 rad; QuadSAFMC seed 1 (from the floor) 0.0151 / 0.0193 m,
    0.031 / 0.067 m/s, 0.002 rad; every error within 2.9 of the filter's standard deviations.
    """
    env = OdometryEstimatedState(OracleVelocityCommand(gymnasium.make(env_id), frame="heading"))
    _, info = env.reset(seed=seed)
    p0, yaw0 = info["state"]["position"].copy(), float(info["state"]["euler"][2])
    c, s = math.cos(yaw0), math.sin(yaw0)
    to_odometry = np.array([[c, s], [-s, c]])
    ep, ev, ey, z = [], [], [], []
    for k in range(100):
        obs, _, terminated, _, info = env.step(np.array([0.3 if k < 50 else 0.0, 0, 0, 0], np.float32))
        assert not terminated
        e, sd, st = obs["estimate"].astype(np.float64), obs["estimate_std"].astype(np.float64), info["state"]
        p = np.r_[to_odometry @ (st["position"][:2] - p0[:2]), st["position"][2]]
        v = np.r_[to_odometry @ st["velocity"][:2], st["velocity"][2]]
        d = np.concatenate([e[:3] - p, e[3:6] - v])
        ep.append(np.hypot(d[0], d[1]))
        ev.append(np.hypot(d[3], d[4]))
        ey.append(abs((e[8] - (st["euler"][2] - yaw0) + np.pi) % (2 * np.pi) - np.pi))
        z.append(np.abs(d) / sd)
    env.close()
    assert np.hypot(*p[:2]) > 0.15  # [m]: it moved
    assert np.max(ep) < 0.06  # [m]
    assert np.median(ev) < 0.1 and np.max(ev) < 0.2  # [m/s]
    assert np.max(ey) < 0.03  # [rad]
    assert np.max(z) < 4.0


def test_pickles_and_deep_copies() -> None:
    """A pickled and a deep-copied wrapper repeat the original's rollout after ``reset``."""
    outs = clone_rollouts(OdometryEstimatedState(gymnasium.make("uav_envs/CoaxialHover-v0")))
    assert all(np.array_equal(outs[0], o) for o in outs[1:])


def test_refuses_an_observation_without_the_sensors() -> None:
    no_laser = gymnasium.make("uav_envs/QuadWallFollow-v0", laser=None)
    with pytest.raises(ValueError, match="'laser'"):
        OdometryEstimatedState(no_laser)
    no_laser.close()
