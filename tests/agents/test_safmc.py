"""The SAFMC mission agents: the reference, the release decision, the sensor-only estimator, the
registry, flights."""

from __future__ import annotations

import dataclasses
import math

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401
from baselines.agents import envinfo
from baselines.agents.base import AgentError, SensorInfoView, run_agent_step
from baselines.agents.registry import AGENTS, make_agent
from baselines.agents.safmc import OracleSAFMCAgent, ReleaseRule, SAFMCReference, SensorSAFMCAgent
from baselines.evaluate import EvaluationError, agent_env_kwargs, forward_release
from uav_envs.maps import load_floor_plan
from uav_envs.maps.model import Pose

ENV_ID = "uav_envs/QuadSAFMC-v0"
#: The mode the SAFMC agents need: the environment releases only when asked.
ACTION = {"payload_release": "action"}


def _trapezoid(length: float, v: float = 0.5, a: float = 0.3) -> float:
    """Duration of a rest-to-rest move with speed limit v and acceleration a [s]."""
    return 2.0 * math.sqrt(length / a) if length <= v * v / a else length / v + v / a


def test_reference_climbs_flies_the_path_holds_then_lands_beside_the_target() -> None:
    plan = load_floor_plan("safmc2013")
    start = plan.start("takeoff").ned
    path = np.asarray(plan.waypoints["mission"], float)
    ref = SAFMCReference(start, path, hold=3.0, landing=(11.0, -3.2), touchdown_height=0.1)
    pts = np.vstack([[start[0], start[1], -start[2]], path])
    lengths = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert ref.hold_start == pytest.approx(1.0 + sum(_trapezoid(float(L)) for L in lengths))
    p, v, _ = ref.at(0.5)  # on the floor before the climb
    assert np.allclose(p, start) and np.allclose(v, 0.0)
    for t in (ref.hold_start, ref.hold_start + 1.5, ref.hold_end - 1e-6):
        p, v, a = ref.at(t)
        assert np.allclose(p, [10.0, -2.0, -1.5]) and np.allclose(v, 0.0) and np.allclose(a, 0.0)
    # The way to the landing point at 0.3 m/s, then the descent.
    away = math.hypot(1.0, 1.2)
    assert ref.total - ref.hold_end == pytest.approx(_trapezoid(away, 0.3) + _trapezoid(1.4, 0.3))
    p, _, _ = ref.at(ref.total)
    assert np.allclose(p, [11.0, -3.2, -0.1])
    assert not ref.finished(ref.total + 0.5) and ref.finished(ref.total + 1.0)
    with pytest.raises(AgentError, match="hold"):
        SAFMCReference(start, path, hold=0.0)


def test_both_agents_are_registered_for_the_mission() -> None:
    assert AGENTS["quadrotor-safmc-sensors"].measures == "sensors"
    assert AGENTS["quadrotor-safmc-oracle"].measures == "oracle"
    for name in ("quadrotor-safmc-sensors", "quadrotor-safmc-oracle"):
        assert AGENTS[name].env_id == ENV_ID and AGENTS[name].task == "safmc"
        assert dict(AGENTS[name].env_kwargs) == ACTION
    env = gymnasium.make(ENV_ID, **ACTION)
    agent = make_agent("quadrotor-safmc-sensors", env)
    assert isinstance(agent, SensorSAFMCAgent) and agent.estimator.height is not None
    # The release rule is the task's: its target goal, release radius and speed.
    assert agent.release == ReleaseRule((10.0, -2.0), 0.15, 0.1)
    assert isinstance(make_agent("quadrotor-safmc-oracle", env), OracleSAFMCAgent)
    env.close()
    # With the automatic release the environment would drop from the true state: refused.
    env = gymnasium.make(ENV_ID)
    for name in ("quadrotor-safmc-sensors", "quadrotor-safmc-oracle"):
        with pytest.raises(AgentError, match="payload_release='action'"):
            make_agent(name, env)
    env.close()
    # Without the height laser the estimator falls back on the barometer.
    env = gymnasium.make(ENV_ID, height_laser=False, **ACTION)
    agent = make_agent("quadrotor-safmc-sensors", env)
    assert isinstance(agent, SensorSAFMCAgent) and agent.estimator.height is None
    env.close()


def test_uav_evaluate_adds_the_release_mode_and_refuses_another() -> None:
    assert agent_env_kwargs("quadrotor-safmc-sensors", {"wind": 0.3}) == {"wind": 0.3, **ACTION}
    assert agent_env_kwargs("quadrotor-safmc-oracle", ACTION) == ACTION
    assert agent_env_kwargs("quadrotor-hover-sensors", {"wind": 0.3}) == {"wind": 0.3}
    with pytest.raises(EvaluationError, match=r"payload_release='action'.*'auto_over_target'"):
        agent_env_kwargs("quadrotor-safmc-sensors", {"payload_release": "auto_over_target"})
    with pytest.raises(AgentError, match="unknown agent"):
        agent_env_kwargs("no-such-agent", {})


def test_release_is_asked_once_in_the_hold_when_over_the_target_and_slow() -> None:
    # The oracle on hand-made states (no physics): the rule is tested on the state it is given.
    ref = SAFMCReference((9.0, -2.0, -1.5), ((10.0, -2.0, 1.5),), hold=2.0)
    rule = ReleaseRule((10.0, -2.0), radius=0.15, speed=0.1)
    agent = OracleSAFMCAgent("quadrotor", 0.02, ref, release=rule)
    agent.reset()

    def act(t: float, position, velocity=(0.0, 0.0, 0.0)) -> bool:
        z = np.zeros(3)
        state = {"position": np.asarray(position, float), "velocity": np.asarray(velocity, float)}
        agent.act({}, {"t": t, "state": {**state, "euler": z, "body_rates": z}})
        return agent.release_requested()

    over = (10.05, -2.05, -1.5)  # 0.071 m off the centre
    assert not act(0.0, over)  # over the target, slow, but before the hold: not yet
    assert not act(ref.hold_start - 0.01, over)
    assert not act(ref.hold_start, (10.1, -2.12, -1.5))  # 0.156 m off
    assert not act(ref.hold_start + 0.02, over, (0.08, 0.0, 0.07))  # 0.106 m/s
    # The hold lasts until the agent has asked: long past its end the reference still holds.
    t = ref.hold_end + 10.0
    assert not act(t, (10.3, -2.0, -1.5))
    assert np.allclose(agent.reference.at(t - agent.t0)[0], [10.0, -2.0, -1.5])  # type: ignore[operator]
    assert act(t + 0.02, over, (0.07, 0.0, 0.07))  # 0.099 m/s
    assert agent.release_time == t + 0.02 and np.allclose(agent.release_state[0], over)  # type: ignore[index]
    assert not act(t + 0.04, over)  # once only
    # After the request the mission goes on: hold_end is reached and the descent begins.
    p, _, _ = agent.reference.at(t + 0.04 + ref.hold - agent.t0)  # type: ignore[operator]
    assert p[2] > -1.5
    # Without a rule the agent never asks (for the environment's automatic release).
    plain = OracleSAFMCAgent("quadrotor", 0.02, ref)
    plain.reset()
    z = np.zeros(3)
    state = {"position": np.array(over), "velocity": z, "euler": z, "body_rates": z}
    plain.act({}, {"t": ref.hold_start, "state": state})
    assert not plain.release_requested()
    with pytest.raises(AgentError, match="radius"):
        ReleaseRule((10.0, -2.0), radius=0.0)
    with pytest.raises(AgentError, match="target"):
        ReleaseRule((10.0, math.nan))


def test_sensor_agent_releases_where_its_estimate_is_over_the_target() -> None:
    # A short mission: start hovering 0.22 m from the release point, one leg, the hold. The
    # agent sees a SensorInfoView (info["state"] raises) and the environment, in the "action"
    # mode, releases only when the loop forwards the agent's request.
    plan = load_floor_plan("safmc2013")
    plan = dataclasses.replace(
        plan,
        starts={**plan.starts, "takeoff": Pose((9.8, -2.1), 1.5, 0.0)},
        waypoints={**plan.waypoints, "mission": ((10.0, -2.0, 1.5),)},
    )
    env = gymnasium.make(ENV_ID, floor_plan=plan, **ACTION)
    agent = make_agent("quadrotor-safmc-sensors", env)
    assert isinstance(agent, SensorSAFMCAgent) and agent.release is not None
    task = envinfo.task(env)
    obs, info = env.reset(seed=1)
    agent.reset(1)
    asked_at = None
    # run_agent_step hands the agent a SensorInfoView: a read of info["state"] would raise.
    assert "state" not in SensorInfoView(info) and "state" in info
    for k in range(300):
        action = run_agent_step(agent, obs, info)
        if forward_release(agent, env):
            assert asked_at is None
            asked_at, truth = k, info["state"]["position"].copy()
            est = agent.last_estimate
            assert est is not None
        obs, _, terminated, _, info = env.step(action)
        assert info["payload_released"] == (asked_at is not None)
        assert not terminated
        if asked_at is not None and k > asked_at + 5:
            break
    assert asked_at is not None and agent.release_state is not None
    assert agent.release_time == pytest.approx(asked_at * 0.02)  # in the hold, not before it
    assert agent.release_time >= agent.reference.hold_start
    # Released at the step the agent asked, from the true state of that step ...
    assert np.array_equal(task.release_point, truth)
    # ... where its estimate put it over the target and slow (the rule's 0.15 m, within the
    # mat's 0.5 m radius), and the estimate is the one it held then.
    p, v = agent.release_state
    assert np.array_equal(p, est.position) and np.array_equal(v, est.velocity)
    assert math.hypot(p[0] - 10.0, p[1] + 2.0) <= 0.15 and np.linalg.norm(v) <= 0.1
    offset = math.hypot(p[0] - 10.0, p[1] + 2.0)
    assert agent.diagnostics["release_estimate_offset_m"] == pytest.approx(offset)
    # The estimate is the agent's own: not the truth it was kept from.
    assert 0.0 < math.hypot(*(p[:2] - truth[:2])) < 0.1
    env.close()


def test_sensor_estimate_finds_the_perturbed_start_on_the_floor() -> None:
    # The task puts the vehicle up to 0.1 m (per axis) and 0.1 rad from the nominal take-off
    # point where the estimator starts; the known-map fixes must pull it there, and the
    # height laser must see the floor 0.18 m below the CG.
    env = gymnasium.make(ENV_ID, **ACTION)
    agent = make_agent("quadrotor-safmc-sensors", env)
    assert isinstance(agent, SensorSAFMCAgent)
    obs, info = env.reset(seed=4)
    agent.reset(4)
    truth = info["state"]["position"]
    assert math.hypot(truth[0], truth[1]) > 0.05  # a start the estimate has to correct
    for _ in range(40):  # on the floor: the climb begins after 1 s
        obs, _, _, _, info = env.step(run_agent_step(agent, obs, info))
    est = agent.last_estimate
    assert est is not None
    p = info["state"]["position"]
    assert math.hypot(est.position[0] - p[0], est.position[1] - p[1]) < 0.03
    assert est.position[2] == pytest.approx(p[2], abs=0.03)
    assert abs(math.remainder(est.euler[2] - info["state"]["euler"][2], 2 * math.pi)) < math.radians(2)
    assert agent.diagnostics["safmc_fixes"] >= 1
    env.close()


@pytest.mark.slow
def test_oracle_agent_drops_on_the_target_and_lands() -> None:
    # A short mission (take off next to the target, one leg, drop, land) on the packaged arena.
    plan = load_floor_plan("safmc2013")
    plan = dataclasses.replace(
        plan,
        starts={**plan.starts, "takeoff": Pose((9.0, -3.0), 0.18, 0.0)},
        waypoints={**plan.waypoints, "mission": ((9.0, -3.0, 1.0), (10.0, -2.0, 1.0))},
    )
    env = gymnasium.make(ENV_ID, floor_plan=plan, height_laser=False)
    task = envinfo.task(env)
    ref = SAFMCReference(plan.start("takeoff").ned, plan.waypoints["mission"], hold=2.0, landing=(11.0, -3.2))
    agent = OracleSAFMCAgent("quadrotor", envinfo.control_dt(env), ref)
    obs, info = env.reset(seed=0)
    agent.reset(0)
    for _ in range(2000):
        obs, _, terminated, truncated, info = env.step(run_agent_step(agent, obs, info))
        if terminated or truncated:
            break
    assert terminated and not info["crash_reason"]
    assert info["is_success"] and task.phase == "landed"
    assert info["drop_error_m"] < 0.2
    env.close()
