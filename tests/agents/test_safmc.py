"""The SAFMC mission agents: the reference, the sensor-only estimator, the registry, one flight."""

from __future__ import annotations

import dataclasses
import math

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401
from baselines.agents import envinfo
from baselines.agents.base import AgentError, run_agent_step
from baselines.agents.registry import AGENTS, make_agent
from baselines.agents.safmc import OracleSAFMCAgent, SAFMCReference, SensorSAFMCAgent
from uav_envs.maps import load_floor_plan
from uav_envs.maps.model import Pose

ENV_ID = "uav_envs/QuadSAFMC-v0"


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
    env = gymnasium.make(ENV_ID)
    agent = make_agent("quadrotor-safmc-sensors", env)
    assert isinstance(agent, SensorSAFMCAgent) and agent.estimator.height is not None
    assert isinstance(make_agent("quadrotor-safmc-oracle", env), OracleSAFMCAgent)
    env.close()
    # Without the height laser the estimator falls back on the barometer.
    env = gymnasium.make(ENV_ID, height_laser=False)
    agent = make_agent("quadrotor-safmc-sensors", env)
    assert isinstance(agent, SensorSAFMCAgent) and agent.estimator.height is None
    env.close()


def test_sensor_estimate_finds_the_perturbed_start_on_the_floor() -> None:
    # The task puts the vehicle up to 0.1 m (per axis) and 0.1 rad from the nominal take-off
    # point where the estimator starts; the known-map fixes must pull it there, and the
    # height laser must see the floor 0.18 m below the CG.
    env = gymnasium.make(ENV_ID)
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
