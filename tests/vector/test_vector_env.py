"""The native vector environments against N separate environments, to the bit.

The reference is Gymnasium's own :class:`gymnasium.vector.SyncVectorEnv` over
``gymnasium.make(id)`` (every single environment with its registration's wrappers and time limit,
and Gymnasium's autoreset and ``info`` merging), and for one id a hand-written loop over plain
``gymnasium.make`` environments. Episodes are cut short (``max_episode_steps``) so that each run
crosses autoresets; the sticks are random, beyond ``[-1, 1]`` at times (clipped by the airframe).
"""

from __future__ import annotations

from typing import SupportsFloat

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import uav_envs
from tests.vector.bits import assert_bit_equal
from uav_envs.vector import UavVectorEnv

ENV_IDS: list[str] = sorted(uav_envs.ENVIRONMENTS)
N = 3  # at least lockstep.MIN_BATCHED_PHYSICS: the batched physics runs for every id
LIMIT = 4
STEPS = 10


def _actions(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(-1.2, 1.2, size=(n, 4)).astype(np.float32)


def _pair(
    env_id: str, mode: AutoresetMode, n: int = N
) -> tuple[gymnasium.vector.VectorEnv, gymnasium.vector.VectorEnv]:
    vec = gymnasium.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        max_episode_steps=LIMIT,
        autoreset_mode=mode,
    )
    ref = gymnasium.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        max_episode_steps=LIMIT,
    )
    return vec, ref


@pytest.mark.parametrize(
    "env_id", [pytest.param(i, marks=pytest.mark.slow) if "Navigate" in i else i for i in ENV_IDS]
)
def test_vector_equals_sync_vector_of_single_envs(env_id: str) -> None:
    vec, ref = _pair(env_id, AutoresetMode.NEXT_STEP)
    try:
        assert isinstance(vec.unwrapped, UavVectorEnv)
        assert vec.single_observation_space == ref.single_observation_space
        assert vec.observation_space == ref.observation_space
        assert vec.action_space == ref.action_space
        assert vec.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
        assert_bit_equal(vec.reset(seed=7), ref.reset(seed=7), "reset")
        rng = np.random.default_rng(1)
        ended = 0
        for k in range(STEPS):
            a = _actions(rng, N)
            out, expected = vec.step(a), ref.step(a)
            assert_bit_equal(out, expected, f"step {k}")
            assert vec.observation_space.contains(out[0])
            ended += int(np.sum(out[2] | out[3]))
        assert ended >= N  # every vehicle crossed at least one autoreset
    finally:
        vec.close()
        ref.close()


def test_vector_equals_single_environments_by_hand() -> None:
    """Vehicle i against ``gymnasium.make`` reset with seed s + i, NEXT_STEP autoreset by hand."""
    env_id = "uav_envs/QuadHover-v0"
    n = 3
    vec = gymnasium.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=LIMIT
    )
    singles = [gymnasium.make(env_id, max_episode_steps=LIMIT) for _ in range(n)]
    try:
        obs, info = vec.reset(seed=3)
        for i, env in enumerate(singles):
            o, inf = env.reset(seed=3 + i)
            assert_bit_equal({k: v[i] for k, v in obs.items()}, o, f"reset obs {i}")
            assert info["state"]["position"][i].tobytes() == inf["state"]["position"].tobytes()
        done = [False] * n
        rng = np.random.default_rng(5)
        for k in range(2 * LIMIT + 2):
            a = _actions(rng, n)
            obs, rew, term, trunc, info = vec.step(a)
            for i, env in enumerate(singles):
                r: SupportsFloat
                if done[i]:
                    o, inf = env.reset()
                    r, te, tr = 0.0, False, False
                else:
                    o, r, te, tr, inf = env.step(a[i])
                done[i] = te or tr
                assert_bit_equal({key: v[i] for key, v in obs.items()}, o, f"step {k} obs {i}")
                assert (float(rew[i]), bool(term[i]), bool(trunc[i])) == (float(r), te, tr), f"step {k} {i}"
                assert info["t"][i] == inf["t"]
                for key, value in inf["state"].items():
                    assert info["state"][key][i].tobytes() == value.tobytes(), f"step {k} {key}"
    finally:
        vec.close()
        for env in singles:
            env.close()


@pytest.mark.parametrize("mode", [AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_other_autoreset_modes_equal_sync_vector(mode: AutoresetMode) -> None:
    vec, ref = _pair("uav_envs/CoaxialHover-v0", mode)
    try:
        assert vec.metadata["autoreset_mode"] is mode
        assert_bit_equal(vec.reset(seed=11), ref.reset(seed=11), "reset")
        rng = np.random.default_rng(2)
        finals = 0
        for k in range(STEPS):
            a = _actions(rng, N)
            out, expected = vec.step(a), ref.step(a)
            assert_bit_equal(out, expected, f"step {k}")
            if "final_obs" in out[4]:
                finals += int(out[4]["_final_obs"].sum())
            if mode is AutoresetMode.DISABLED and np.any(out[2] | out[3]):
                mask = out[2] | out[3]
                assert_bit_equal(
                    vec.reset(options={"reset_mask": mask}),
                    ref.reset(options={"reset_mask": mask.copy()}),
                    "mask",
                )
        if mode is AutoresetMode.SAME_STEP:
            assert finals >= N
    finally:
        vec.close()
        ref.close()


def test_disabled_mode_refuses_a_step_past_the_end() -> None:
    vec = gymnasium.make_vec(
        "uav_envs/QuadHover-v0",
        num_envs=1,
        vectorization_mode="vector_entry_point",
        max_episode_steps=1,
        autoreset_mode="Disabled",
    )
    try:
        vec.reset(seed=0)
        assert vec.step(np.zeros((1, 4), np.float32))[3][0]
        with pytest.raises(RuntimeError, match="reset_mask"):
            vec.step(np.zeros((1, 4), np.float32))
    finally:
        vec.close()


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match="num_envs"):
        gymnasium.make_vec("uav_envs/QuadHover-v0", num_envs=0, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="autoreset_mode"):
        gymnasium.make_vec(
            "uav_envs/QuadHover-v0",
            num_envs=1,
            vectorization_mode="vector_entry_point",
            autoreset_mode="later",
        )
    with pytest.raises(ValueError, match="human"):
        gymnasium.make_vec(
            "uav_envs/QuadHover-v0", num_envs=2, vectorization_mode="vector_entry_point", render_mode="human"
        )
    with pytest.raises(TypeError, match="no_such_keyword"):
        gymnasium.make_vec(
            "uav_envs/QuadHover-v0", num_envs=1, vectorization_mode="vector_entry_point", no_such_keyword=1
        )
    vec = gymnasium.make_vec("uav_envs/QuadHover-v0", num_envs=2, vectorization_mode="vector_entry_point")
    try:
        with pytest.raises(RuntimeError, match="reset"):
            vec.step(np.zeros((2, 4), np.float32))
        vec.reset(seed=0)
        with pytest.raises(ValueError, match=r"\(2, 4\)"):
            vec.step(np.zeros((3, 4), np.float32))
        with pytest.raises(ValueError, match="seeds"):
            vec.reset(seed=[1, 2, 3])  # type: ignore[arg-type]
    finally:
        vec.close()
        vec.close()  # twice is fine


def test_keywords_reach_every_vehicle() -> None:
    vec = gymnasium.make_vec(
        "uav_envs/CoaxialHover-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        laser=None,
        control_hz=25,
    )
    try:
        assert "laser" not in vec.single_observation_space.spaces  # type: ignore[attr-defined]
        assert vec.unwrapped.get_attr("control_hz") == (25.0, 25.0)  # type: ignore[attr-defined]
        obs, _ = vec.reset(seed=0)
        assert obs["imu"].shape == (2, 9)
    finally:
        vec.close()


def test_a_step_of_every_vehicle_builds_the_dicts_only_when_asked() -> None:
    """The columns path (every vehicle stepped): the vector ``info`` and, on request, the
    per-vehicle dicts equal the single environments' ``info``."""
    env_id, n = "uav_envs/QuadWaypoints-v0", 3
    vec = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    singles = [gymnasium.make(env_id) for _ in range(n)]
    try:
        vec.reset(seed=5)
        for i, env in enumerate(singles):
            env.reset(seed=5 + i)
        rng = np.random.default_rng(3)
        for k in range(4):
            a = _actions(rng, n) * 0.2
            vec.step(a)
            assert vec.unwrapped._ends is not None  # not built yet
            expected = tuple(env.step(a[i])[4] for i, env in enumerate(singles))
            assert_bit_equal(vec.unwrapped.env_infos, expected, f"step {k}")
            assert vec.unwrapped._ends is None
    finally:
        vec.close()
        for env in singles:
            env.close()
