"""Every wrapper, alone and composed: both environment checkers, pickling, AsyncVectorEnv.

The checkers are run on the wrapper itself (``env.unwrapped`` would not see it). Gymnasium's
checker then warns once that the environment "is different from the unwrapped version", which is
what a wrapper is; no other warning is allowed.
"""

from __future__ import annotations

import pickle
import warnings
from collections.abc import Callable

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import uav_envs  # noqa: F401  (registers the ids)
from baselines.wrappers import (
    CornerEstimatedState,
    EstimatedPositionCommand,
    EstimatedVelocityCommand,
    LaserFeatures,
    MapEstimatedState,
    OdometryEstimatedState,
    OraclePositionCommand,
    OracleVelocityCommand,
)


def _velocity() -> gymnasium.Env:
    return OracleVelocityCommand(gymnasium.make("uav_envs/CoaxialHover-v0"), frame="heading")


def _position() -> gymnasium.Env:
    return OraclePositionCommand(gymnasium.make("uav_envs/QuadHover-v0"))


def _laser() -> gymnasium.Env:
    return LaserFeatures(gymnasium.make("uav_envs/QuadHover-v0"), k_lines=3, k_corners=2)


def _estimated() -> gymnasium.Env:
    return CornerEstimatedState(gymnasium.make("uav_envs/CoaxialHover-v0"))


def _composed() -> gymnasium.Env:
    return LaserFeatures(OracleVelocityCommand(gymnasium.make("uav_envs/QuadWaypoints-v0")), k_lines=2)


def _estimated_velocity() -> gymnasium.Env:
    return EstimatedVelocityCommand(gymnasium.make("uav_envs/CoaxialHover-v0"))


def _map_position() -> gymnasium.Env:
    env = gymnasium.make("uav_envs/QuadNavigate-v0", plan_size=(8.0, 6.0))
    return EstimatedPositionCommand(env, state="map")


def _composed_sensors() -> gymnasium.Env:
    """The sensor-only stack: the corner estimate observed, the command closed on it, sectors."""
    inner = EstimatedVelocityCommand(CornerEstimatedState(gymnasium.make("uav_envs/QuadHover-v0")))
    return LaserFeatures(inner)


def _map_estimated() -> gymnasium.Env:
    return MapEstimatedState(gymnasium.make("uav_envs/CoaxialWallFollow-v0"))


def _composed_map() -> gymnasium.Env:
    """The known-map stack: the estimate observed, the command closed on the same estimator, sectors."""
    env = gymnasium.make("uav_envs/QuadNavigate-v0", plan_size=(8.0, 6.0))
    return LaserFeatures(MapEstimatedState(EstimatedVelocityCommand(env, state="map", frame="heading")))


def _composed_odometry() -> gymnasium.Env:
    """The laser-odometry estimate observed over the corner-closed command, under the sectors."""
    return LaserFeatures(
        OdometryEstimatedState(EstimatedVelocityCommand(gymnasium.make("uav_envs/CoaxialHover-v0")))
    )


FACTORIES: dict[str, Callable[[], gymnasium.Env]] = {
    "velocity": _velocity,
    "position": _position,
    "laser": _laser,
    "estimated": _estimated,
    "composed": _composed,
    "estimated_velocity": _estimated_velocity,
    "map_position": _map_position,
    "composed_sensors": _composed_sensors,
    "map_estimated": _map_estimated,
    "composed_map": _composed_map,
    "composed_odometry": _composed_odometry,
}


@pytest.fixture(params=list(FACTORIES))
def make(request: pytest.FixtureRequest) -> Callable[[], gymnasium.Env]:
    return FACTORIES[request.param]


def _rollout(env: gymnasium.Env, n: int = 15) -> list[dict]:
    obs, _ = env.reset(seed=4)
    rng = np.random.default_rng(0)
    out = [obs]
    for _ in range(n):
        obs, *_ = env.step(rng.uniform(-0.5, 0.5, 4).astype(np.float32))
        assert obs in env.observation_space
        out.append(obs)
    return out


def test_gymnasium_checker_passes(make: Callable[[], gymnasium.Env]) -> None:
    env = make()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env, skip_render_check=True)
        messages = [str(w.message) for w in caught]
        assert all("is different from the unwrapped version" in m for m in messages), messages
    finally:
        env.close()


def test_sb3_checker_passes(make: Callable[[], gymnasium.Env]) -> None:
    env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = make()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            env_checker.check_env(env, warn=True)
        assert [str(w.message) for w in caught if issubclass(w.category, UserWarning)] == []
    finally:
        env.close()


def test_pickled_wrapper_repeats_the_rollout(make: Callable[[], gymnasium.Env]) -> None:
    env = make()
    try:
        ref = _rollout(env)
        clone = pickle.loads(pickle.dumps(env))
        try:
            assert type(clone) is type(env)
            got = _rollout(clone)
            for a, b in zip(ref, got, strict=True):
                assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
        finally:
            clone.close()
    finally:
        env.close()


@pytest.mark.slow
@pytest.mark.parametrize("factory", [_composed, _composed_sensors, _composed_map, _composed_odometry])
def test_async_vector_env_with_two_workers(factory: Callable[[], gymnasium.Env]) -> None:
    envs = gymnasium.vector.AsyncVectorEnv([factory] * 2)
    try:
        obs, _ = envs.reset(seed=[1, 2])
        if factory in (_composed_map, _composed_odometry):
            assert obs["estimate"].shape == (2, 9) and obs["estimate_std"].shape == (2, 6)
        assert obs["laser_sectors"].shape == (2, 36)
        for _ in range(5):
            obs, reward, _, _, _ = envs.step(envs.action_space.sample())
        assert reward.shape == (2,)
        assert obs in envs.observation_space
    finally:
        envs.close()


def test_close_twice(make: Callable[[], gymnasium.Env]) -> None:
    env = make()
    env.reset(seed=0)
    env.close()
    env.close()
