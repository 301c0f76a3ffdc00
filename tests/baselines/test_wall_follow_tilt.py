"""The wall follower's estimator: the AHRS-lean bias turns with the heading and corrects roll and
pitch by bias over thrust (worked out by hand), and laser odometry drops the direction that a
single wall leaves unobservable (section 6.2.1)."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents import make_agent
from baselines.agents.wall_follow import WallFollowAgent
from uav_envs.frames import GRAVITY


@pytest.fixture(scope="module")
def agent() -> WallFollowAgent:
    env = gymnasium.make("uav_envs/CoaxialWallFollow-v0")
    try:
        a = make_agent("coaxial-wallfollow-sensors", env)
    finally:
        env.close()
    assert isinstance(a, WallFollowAgent)
    return a


def test_the_coaxial_follower_estimates_the_lean_and_the_quadrotor_does_not(agent: WallFollowAgent) -> None:
    assert agent.thrust_tilt and agent.kf.dim == 9  # NED position, velocity and bias
    env = gymnasium.make("uav_envs/QuadWallFollow-v0")
    try:
        quad = make_agent("quadrotor-wallfollow-sensors", env)
    finally:
        env.close()
    assert isinstance(quad, WallFollowAgent) and not quad.thrust_tilt and quad.kf.dim == 6


def test_bias_turns_with_the_heading_and_corrects_roll_and_pitch(agent: WallFollowAgent) -> None:
    agent.reset()
    x = agent.kf.x
    # The filter subtracts its bias from the input: a bias of -0.2 m/s^2 north is a lean that
    # pushes the vehicle north by 0.2 m/s^2 while heading north.
    x[6:9] = [-0.2, 0.0, 0.0]
    agent.kf.x = x
    p_before = agent.kf.P.copy()
    agent.yaw = math.pi / 2  # the vehicle turned east ...
    agent._turn_bias(math.pi / 2)  # ... and the body-fixed bias with it
    assert agent.kf.bias == pytest.approx([0.0, -0.2, 0.0], abs=1e-12)
    assert agent.kf.P[:6, :6] == pytest.approx(p_before[:6, :6])
    # Heading east, the push points ahead: 0.2 m/s^2 forward in the heading frame, so the pitch
    # is corrected by -0.2 / T and the roll not at all (T = g in level flight).
    corr = agent._tilt_correction(-GRAVITY)
    assert corr == pytest.approx([0.0, -0.2 / GRAVITY], abs=1e-12)
    # The correction is bounded.
    x = agent.kf.x
    x[7] = -5.0
    agent.kf.x = x
    assert agent._tilt_correction(-GRAVITY)[1] == pytest.approx(-agent.max_tilt_correction)


def _wall(y: float, n: int = 240) -> np.ndarray:
    """Returns of a straight wall at ``y`` [m] on the left (heading frame, y right), x in [-3, 3]."""
    x = np.linspace(-3.0, 3.0, n)
    return np.column_stack([x, np.full(n, y)])


def test_beside_a_single_wall_only_the_distance_to_it_is_fused(agent: WallFollowAgent) -> None:
    # A single straight wall constrains the position across it only. The filter believes it
    # has moved 0.3 m along the wall and 0.1 m towards it since the keyframe; the scans say it
    # moved 0.05 m away from the wall (and nothing about along).
    agent.reset()
    agent._new_key(_wall(-1.4))
    x = agent.kf.x
    x[0:2] = [0.3, -0.1]
    agent.kf.x = x
    p = agent.kf.P
    p[0, 0] = p[1, 1] = 0.04
    agent.kf.P = p
    agent._odometry(_wall(-1.45))  # the wall is 0.05 m farther: the vehicle moved 0.05 m right
    assert agent.diagnostics["odometry_degenerate_scans"] == 1
    assert agent.diagnostics["odometry_fused_scans"] == 1
    assert agent.kf.position[0] == pytest.approx(0.3, abs=1e-6)  # along the wall: the prediction
    assert agent.kf.position[1] == pytest.approx(0.05, abs=0.01)  # across: the scan (P >> R)


def test_in_a_room_both_directions_are_fused(agent: WallFollowAgent) -> None:
    # A corner of two walls constrains both directions: the match pulls the position to the
    # scans' 0.2 m forward and 0.05 m right.
    agent.reset()
    ahead = np.column_stack([np.full(150, 2.0), np.linspace(-2.0, 1.0, 150)])
    agent._new_key(np.vstack([_wall(-1.4), ahead]))
    x = agent.kf.x
    x[0:2] = [0.1, 0.0]
    agent.kf.x = x
    p = agent.kf.P
    p[0, 0] = p[1, 1] = 0.04
    agent.kf.P = p
    moved = np.vstack([_wall(-1.45), ahead - [0.2, 0.0]])
    agent._odometry(moved)
    assert agent.diagnostics["odometry_degenerate_scans"] == 0
    assert agent.diagnostics["odometry_fused_scans"] == 1
    assert agent.kf.position[:2] == pytest.approx([0.2, 0.05], abs=0.01)
