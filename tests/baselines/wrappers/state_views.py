"""Views of a flight for the estimated-state tests: ``info["state"]`` hidden or falsified below a
wrapper, the sticks of a true-state flight, and the estimate entries of a replay of them."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np

from baselines.agents import SensorInfoView
from baselines.wrappers import OracleVelocityCommand


class HideState(gymnasium.Wrapper[Any, Any, Any, Any]):
    """``info`` behind a :class:`SensorInfoView`: reading ``info["state"]`` raises."""

    def reset(self, **kwargs: Any) -> Any:
        obs, info = self.env.reset(**kwargs)
        return obs, SensorInfoView(info, "test")

    def step(self, action: Any) -> Any:
        obs, r, term, trunc, info = self.env.step(action)
        return obs, r, term, trunc, SensorInfoView(info, "test")


class FalseState(gymnasium.Wrapper[Any, Any, Any, Any]):
    """``info["state"]`` replaced by a state 5 m and 1 m/s off, turned by 1 rad."""

    @staticmethod
    def _falsify(info: Mapping[str, Any]) -> dict[str, Any]:
        st = info["state"]
        false = {k: np.asarray(v, dtype=np.float64).copy() for k, v in st.items() if k != "euler"}
        false["position"] = np.asarray(st["position"]) + 5.0
        false["velocity"] = np.asarray(st["velocity"]) + 1.0
        false["euler"] = np.asarray(st["euler"]) + 1.0
        return {**info, "state": false}

    def reset(self, **kwargs: Any) -> Any:
        obs, info = self.env.reset(**kwargs)
        return obs, self._falsify(info)

    def step(self, action: Any) -> Any:
        obs, r, term, trunc, info = self.env.step(action)
        return obs, r, term, trunc, self._falsify(info)


def true_state_sticks(env_id: str, seed: int, steps: int, kwargs: Mapping[str, Any]) -> list[np.ndarray]:
    """The sticks of a true-state flight: 0.3 m/s forward for 1 s, then hold."""
    env = OracleVelocityCommand(gymnasium.make(env_id, **kwargs), frame="heading")
    env.reset(seed=seed)
    out = []
    for k in range(steps):
        env.step(np.array([0.3 if k < 50 else 0.0, 0.0, 0.0, 0.0], np.float32))
        out.append(env.last_sticks.astype(np.float32))
    env.close()
    return out


def estimates(env: gymnasium.Env[Any, Any], seed: int, sticks: list[np.ndarray]) -> np.ndarray:
    """The ``estimate`` and ``estimate_std`` entries, a row per step, of a flight of ``sticks``."""
    obs, _ = env.reset(seed=seed)
    rows = [np.concatenate([obs["estimate"], obs["estimate_std"]])]
    for a in sticks:
        obs, _, terminated, _, _ = env.step(a)
        assert not terminated
        rows.append(np.concatenate([obs["estimate"], obs["estimate_std"]]))
    env.close()
    return np.array(rows)


def clone_rollouts(env: gymnasium.Env[Any, Any], seed: int = 5, steps: int = 10) -> list[np.ndarray]:
    """The estimate rows of ``env``, its pickled and its deep-copied clone, each reset with ``seed``.

    Every copy flies ``steps`` steps of the same sticks (0.1 on each stick) from its own reset;
    each rollout is an array ``(steps, 15)`` of ``estimate`` and ``estimate_std`` per step. The
    copies are closed.
    """
    import copy
    import pickle

    env.reset(seed=seed)
    clones = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    a = np.full(4, 0.1, np.float32)
    outs = []
    for c in (env, *clones):
        c.reset(seed=seed)
        rows = []
        for _ in range(steps):
            obs = c.step(a)[0]
            rows.append(np.concatenate([obs["estimate"], obs["estimate_std"]]))
        outs.append(np.array(rows))
    for c in (env, *clones):
        c.close()
    return outs
