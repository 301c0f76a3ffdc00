"""Optical-flow position hold (thesis Figs. 6.22-6.29): the quadrotor on camera, IMU and barometer only."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401
from baselines.agents import AGENTS, AgentError, OracleAccessError, info_view, make_agent, run_agent_step
from baselines.agents.visual_hover import VisualHoverAgent, VisualHoverConfig, start_offset


def test_registered_as_sensor_only_quadrotor_hover() -> None:
    spec = AGENTS["quadrotor-hover-vo"]
    assert (spec.airframe, spec.task, spec.measures) == ("quadrotor", "hover", "sensors")


def test_needs_the_downward_camera() -> None:
    env = gymnasium.make("uav_envs/QuadHover-v0", laser=None)
    try:
        with pytest.raises(AgentError, match="camera"):
            make_agent("quadrotor-hover-vo", env)
    finally:
        env.close()


def test_flies_its_registered_environment_as_uav_evaluate_builds_it() -> None:
    # uav-evaluate --agent quadrotor-hover-vo builds QuadHover-v0 with the agent's env_kwargs only;
    # without camera="down" there the agent raised AgentError before the first step.
    from baselines.evaluate import evaluate

    name = "quadrotor-hover-vo"
    report, logs, *_ = evaluate(AGENTS[name].env_id, name, episodes=1, duration=0.3)
    assert len(logs) == 1 and len(report["episodes"]) == 1
    # The episode ran to its 0.3 s limit (no crash before it).
    assert logs[0].t[-1] == pytest.approx(0.3)


def test_bad_arguments_are_named() -> None:
    with pytest.raises(AgentError, match="height"):
        VisualHoverAgent(0.02, 101325.0, 0.0)
    with pytest.raises(AgentError, match="vo_sigma"):
        VisualHoverConfig(vo_sigma=-1.0)
    agent = VisualHoverAgent(0.02, 101325.0, 1.0)
    with pytest.raises(AgentError, match="offset"):
        start_offset(agent, [1.0, float("nan")])
    with pytest.raises(AgentError, match="camera"):
        agent.act({"imu": np.zeros(9), "baro": np.array([101325.0])}, {"t": 0.0, "sample_time": {}})


def test_the_view_refuses_the_state_to_it() -> None:
    # The agent reads only sensors; a SensorInfoView would refuse the truth if it tried.
    agent = VisualHoverAgent(0.02, 101325.0, 1.0)
    assert agent.measures == "sensors"
    with pytest.raises(OracleAccessError):
        info_view(agent, {"t": 0.0, "state": {}})["state"]


@pytest.mark.slow
def test_holds_the_start_point_on_visual_odometry() -> None:
    # 12 s under 0.3 m/s wind with sensor noise, no laser: the quadrotor must stay near where it
    # started (the thesis's optical-flow position hold). The bound is on the truth, which the
    # agent never sees: run_agent_step gives it a SensorInfoView that raises on info["state"].
    seconds = 12.0
    env = gymnasium.make("uav_envs/QuadHover-v0", camera="down", laser=None, wind=0.3)
    try:
        agent = make_agent("quadrotor-hover-vo", env)
        assert isinstance(agent, VisualHoverAgent)
        obs, info = env.reset(seed=7)
        agent.reset(seed=7)
        start = np.array(info["state"]["position"], dtype=np.float64)
        drift, est_err = [], []
        for _ in range(round(seconds * 50)):
            obs, _, term, trunc, info = env.step(run_agent_step(agent, obs, info))
            assert not info["collision"], info["crash_reason"]
            assert not term, info["crash_reason"]
            p = np.array(info["state"]["position"], dtype=np.float64)
            drift.append(p[:2] - start[:2])
            est_err.append(agent.position[:2] - (p[:2] - start[:2]))
            if trunc:
                break
    finally:
        env.close()
    assert len(drift) == round(seconds * 50)
    rms_drift = float(np.sqrt(np.mean(np.sum(np.square(drift), axis=1))))
    assert rms_drift < 0.25
    # The estimate tracks the true displacement from the start (dead reckoning on the VO velocity).
    assert float(np.max(np.linalg.norm(est_err, axis=1))) < 0.3
    # Method 2 ran on nearly every frame pair (10 Hz camera).
    assert agent.n_frames >= 0.9 * seconds * 10 and agent.n_valid >= 0.9 * agent.n_frames
    # The hover height is the mission's (1 m) from the barometer.
    assert abs(-p[2] - 1.0) < 0.3
