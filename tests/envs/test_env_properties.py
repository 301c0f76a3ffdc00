"""Properties every registered environment must have (parametrised over all ids)."""

from __future__ import annotations

import copy
import gc
import os
import pickle
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker

import uav_envs
from uav_envs.envs.base import has_display
from uav_envs.vehicles.base import StickInputError


def _rollout(env: gymnasium.Env, seed: int, n: int = 60) -> tuple[list[dict], list[float]]:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(1234)
    observations, rewards = [obs], []
    for _ in range(n):
        action = rng.uniform(-0.3, 0.3, size=4).astype(np.float32)
        obs, reward, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        rewards.append(float(reward))
        if terminated or truncated:
            break
    return observations, rewards


def _same(a: list[dict], b: list[dict]) -> bool:
    return len(a) == len(b) and all(
        x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x) for x, y in zip(a, b, strict=True)
    )


def test_registered_with_time_limit(env_id: str) -> None:
    spec = gymnasium.spec(env_id)
    assert spec.namespace == "uav_envs"
    assert isinstance(spec.entry_point, str)
    assert spec.max_episode_steps == uav_envs.ENVIRONMENTS[env_id][2] > 0


def test_gymnasium_check_env_without_warnings(env: gymnasium.Env) -> None:
    # The render check makes every listed mode; "human" needs a display (tested separately).
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=not has_display())
    messages = [str(w.message) for w in caught]
    assert messages == []


def test_rgb_array_render_passes_the_render_checker(env_id: str) -> None:
    env = gymnasium.make(env_id, render_mode="rgb_array")
    try:
        env.reset(seed=0)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            env_render_passive_checker(env.unwrapped)
        assert [str(w.message) for w in caught] == []
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    finally:
        env.close()


def test_sb3_check_env_without_warnings(env: gymnasium.Env) -> None:
    env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env_checker.check_env(env.unwrapped, warn=True)
    messages = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert messages == []


def test_spaces(env: gymnasium.Env) -> None:
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (4,), np.float32)
    space = env.observation_space
    assert isinstance(space, gymnasium.spaces.Dict)
    assert {"imu", "baro", "laser"} <= set(space.spaces)
    task = env.unwrapped.task
    assert ("goal" in space.spaces) == task.has_goal


def test_same_seed_same_trajectory_different_seed_differs(env_id: str) -> None:
    a, b = gymnasium.make(env_id), gymnasium.make(env_id)
    try:
        obs_a, rew_a = _rollout(a, seed=7)
        obs_b, rew_b = _rollout(b, seed=7)
        assert _same(obs_a, obs_b)
        assert rew_a == rew_b
        # The same environment again after other episodes: history does not leak in.
        _rollout(a, seed=99)
        obs_c, rew_c = _rollout(a, seed=7)
        assert _same(obs_a, obs_c) and rew_a == rew_c
        obs_d, _ = _rollout(b, seed=8)
        assert not _same(obs_a, obs_d)
    finally:
        a.close()
        b.close()


def test_reward_is_sum_of_terms_and_observations_in_space(env: gymnasium.Env) -> None:
    obs, info = env.reset(seed=3)
    terms = env.unwrapped.task.terms
    assert obs in env.observation_space
    rng = np.random.default_rng(5)
    for _ in range(150):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        for key, value in obs.items():
            assert np.all(np.isfinite(value)), key
        assert obs in env.observation_space
        parts = [info[f"reward_{t}"] for t in terms]
        assert reward == pytest.approx(sum(parts), abs=1e-12)
        assert set(info["state"]) == {"position", "velocity", "euler", "body_rates"}
        assert isinstance(info["collision"], bool)
        assert ("is_success" in info) == env.unwrapped.task.has_success
        assert truncated is False
        if terminated:
            obs, info = env.reset(seed=int(rng.integers(100)))


def test_pickle_and_deepcopy_rebuild_the_environment(env_id: str) -> None:
    env = gymnasium.make(env_id, noise=0.5)
    try:
        ref, ref_rewards = _rollout(env, seed=11, n=20)
        for clone in (pickle.loads(pickle.dumps(env)), copy.deepcopy(env)):
            try:
                assert clone.unwrapped.world is not env.unwrapped.world
                assert clone.unwrapped.noise_scale == 0.5
                obs, rewards = _rollout(clone, seed=11, n=20)
                assert _same(ref, obs) and rewards == ref_rewards
            finally:
                clone.close()
    finally:
        env.close()


def test_close_twice_is_safe(env: gymnasium.Env) -> None:
    env.reset(seed=0)
    env.close()
    env.close()
    assert env.unwrapped.world.closed


def _rss_bytes() -> int:
    return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE")


# A new floor plan every episode means a new PyBullet world every reset (slower, hence slow).
_RESET_IDS = [
    pytest.param(i, marks=pytest.mark.slow) if "Navigate" in i else i for i in sorted(uav_envs.ENVIRONMENTS)
]


@pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="needs /proc (Linux)")
@pytest.mark.parametrize("env_id", _RESET_IDS)
def test_resets_do_not_grow_bodies_or_memory(env_id: str) -> None:
    env = gymnasium.make(env_id)
    try:
        for i in range(10):
            env.reset(seed=i)
            env.step(env.action_space.sample())
        gc.collect()
        before = _rss_bytes()
        for i in range(100):
            env.reset(seed=i)
            env.step(env.action_space.sample())
            # One body per static solid of the plan, plus the vehicle.
            assert env.unwrapped.world.client.getNumBodies() == len(env.unwrapped.plan.solids) + 1
        gc.collect()
        growth = _rss_bytes() - before
        assert growth < 2_000_000, f"memory grew by {growth} bytes over 100 resets"
    finally:
        env.close()


@pytest.mark.slow
def test_async_vector_env_with_two_workers(env_id: str) -> None:
    envs = gymnasium.vector.AsyncVectorEnv([lambda: gymnasium.make(env_id)] * 2)
    try:
        obs, _ = envs.reset(seed=[1, 2])
        assert obs["imu"].shape == (2, 9)
        for _ in range(5):
            obs, reward, _, _, info = envs.step(envs.action_space.sample())
        assert reward.shape == (2,)
        assert obs in envs.observation_space
        # Different seeds in the two workers give different starts.
        assert not np.array_equal(info["state"]["position"][0], info["state"]["position"][1])
    finally:
        envs.close()


def test_bad_actions_raise(env: gymnasium.Env) -> None:
    env.reset(seed=0)
    with pytest.raises(StickInputError, match="not finite"):
        env.step(np.array([0.0, np.nan, 0.0, 0.0], dtype=np.float32))
    with pytest.raises(StickInputError, match=r"shape \(4,\)"):
        env.step(np.zeros(3, dtype=np.float32))


SPEC_SECTIONS = (
    "## Description",
    "## Action Space",
    "## Observation Space",
    "## Rewards",
    "## Starting State",
    "## Episode End",
    "## Arguments",
    "## Version History",
)


def test_class_docstring_is_a_full_spec_sheet(env: gymnasium.Env) -> None:
    doc = type(env.unwrapped).__doc__ or ""
    positions = [doc.find(section) for section in SPEC_SECTIONS]
    assert all(p >= 0 for p in positions), [s for s, p in zip(SPEC_SECTIONS, positions, strict=True) if p < 0]
    assert positions == sorted(positions)
    # Every reward term and every constructor keyword is documented.
    for term in env.unwrapped.task.terms:
        assert f"``{term} =" in doc or f"``{term}``" in doc, term
    for keyword in env.unwrapped.keywords:
        assert keyword in doc, keyword


@pytest.mark.parametrize(
    "kwargs",
    [{"wind": 1.0, "domain_randomization": True}, {"camera": "down", "height_laser": True}],
    ids=["wind+randomization", "camera+height_laser"],
)
def test_determinism_with_every_random_source(kwargs: dict) -> None:
    a = gymnasium.make("uav_envs/CoaxialHover-v0", **kwargs)
    b = gymnasium.make("uav_envs/CoaxialHover-v0", **kwargs)
    try:
        obs_a, rew_a = _rollout(a, seed=21, n=30)
        obs_b, rew_b = _rollout(b, seed=21, n=30)
        assert _same(obs_a, obs_b) and rew_a == rew_b
        obs_c, _ = _rollout(b, seed=22, n=30)
        assert not _same(obs_a, obs_c)
    finally:
        a.close()
        b.close()
