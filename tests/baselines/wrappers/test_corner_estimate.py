"""The command wrapper's corner estimate against the truth and against the hover agent's estimate.

``EstimatedVelocityCommand(state="corner")`` under a zero command on cases where it used to fail:
``CoaxialHover-v0`` seed 4 (the estimate 0.44 m off at the start, the vehicle crashed: the
wrapper held the start heading, where the coaxial's 240 deg laser has the corner's second wall
behind it) and ``QuadHover-v0`` on the generated furnished corner 10, seed 0 (0.27 m off at the
start, 0.78 m after 6 s: the inlier-gate wall fits took furniture for the walls). The bound is
what the sensor-only hover agent achieves on the same case, flown in the test: after the start
transient (the first second, in which both the agent and the wrapper converge from the goal to
the perturbed start), the wrapper's error must not exceed the agent's largest by more than 2 cm,
nor 0.05 m (the agent's worst median over the packaged and generated corners, seeds 0-9 and
100-109, is below 0.02 m: docs/wrappers.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the environments)
from baselines.agents import make_agent
from baselines.agents.base import run_agent_step
from baselines.wrappers import EstimatedVelocityCommand
from uav_envs.maps.generator import generate_furnished_corner
from uav_envs.maps.loader import save_floor_plan

STEPS = 150  # 3 s at 50 Hz
TRANSIENT = 50  # the first second


def _horizontal_error(estimate: Any, truth: Any) -> float:
    return float(np.linalg.norm(np.asarray(estimate)[:2] - np.asarray(truth)[:2]))


def _wrapper_errors(env_id: str, seed: int, **kwargs: Any) -> np.ndarray:
    env = EstimatedVelocityCommand(gymnasium.make(env_id, **kwargs), state="corner", max_speed=0.5)
    _obs, info = env.reset(seed=seed)
    errors = []
    for k in range(STEPS):
        _obs, _, terminated, _, info = env.step(np.zeros(4, np.float32))
        assert not terminated, f"{env_id} seed {seed}: the zero command crashed at step {k}"
        errors.append(_horizontal_error(env._state["position"], info["state"]["position"]))  # type: ignore[index]
    env.close()
    return np.array(errors)


def _agent_errors(env_id: str, name: str, seed: int, **kwargs: Any) -> np.ndarray:
    env = gymnasium.make(env_id, **kwargs)
    agent = make_agent(name, env)
    obs, info = env.reset(seed=seed)
    agent.reset(seed)
    errors = []
    for _ in range(STEPS):
        obs, _, terminated, _, info = env.step(run_agent_step(agent, obs, info))
        assert not terminated
        errors.append(_horizontal_error(agent.last_estimate.position, info["state"]["position"]))  # type: ignore[attr-defined]
    env.close()
    return np.array(errors)


def _check(wrapper: np.ndarray, agent: np.ndarray) -> None:
    w, a = wrapper[TRANSIENT:], agent[TRANSIENT:]
    assert w.max() <= min(a.max() + 0.02, 0.05), (
        f"wrapper estimate error after the first second up to {w.max():.3f} m, the agent's {a.max():.3f} m"
    )


@pytest.mark.parametrize("seed", [4])
def test_coaxial_corner_estimate_holds_on_a_seed_that_crashed(seed: int) -> None:
    env_id = "uav_envs/CoaxialHover-v0"
    _check(_wrapper_errors(env_id, seed), _agent_errors(env_id, "coaxial-hover-sensors", seed))


def test_quadrotor_corner_estimate_holds_on_a_generated_corner(tmp_path: Path) -> None:
    path = save_floor_plan(generate_furnished_corner(10), tmp_path / "furnished_corner_10.yaml")
    env_id = "uav_envs/QuadHover-v0"
    _check(
        _wrapper_errors(env_id, 0, floor_plan=str(path)),
        _agent_errors(env_id, "quadrotor-hover-sensors", 0, floor_plan=str(path)),
    )


def test_corner_command_turns_to_the_corner_heading_and_then_holds_it() -> None:
    """The start turn ends at the agents' heading; a zero yaw rate then holds it (true yaw)."""
    from baselines.wrappers.estimated_state import corner_heading_of

    env = EstimatedVelocityCommand(gymnasium.make("uav_envs/CoaxialHover-v0"), state="corner")
    heading = corner_heading_of(env.env)
    _obs, info = env.reset(seed=1)
    start = float(info["state"]["euler"][2])
    assert abs(np.angle(np.exp(1j * (start - heading)))) > 1.0  # a real turn (-pi/2 from about 0)
    for _ in range(STEPS):
        _obs, _, terminated, _, info = env.step(np.zeros(4, np.float32))
        assert not terminated
    assert env.heading_goal is None
    assert abs(np.angle(np.exp(1j * (float(info["state"]["euler"][2]) - heading)))) < 0.05
