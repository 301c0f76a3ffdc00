"""The ends of several vehicles' control steps, with the observation and ``info`` as columns.

:func:`end_steps` is :meth:`uav_envs.envs.base.UavEnv._end_step` of several environments after
their physics and sensors: the same crash, bounds and task calls, the same rewards and flags,
but the observation and ``info`` are built across the vehicles instead of as one dict per
vehicle:

* the tilt and the bounds checks are one ``numpy`` comparison each over the vehicles (the
  single code's ``abs(roll) > max_tilt`` and ``x0 <= x <= x1 ...``: the same comparisons of the
  same floats); the crash rules, the task's rewards, end, success and goal run per vehicle, with
  the task's own code and in the single code's order (rewards, end, success, goal), since a task
  may keep state between them;
* the observation is one stacked array per sensor key (the held values, as
  :meth:`~uav_envs.envs.suite.SensorSuite.observation` copies them) and the goal clipped to its
  box with ``numpy`` comparisons (what ``min(b, max(-b, g))`` does, NaN included);
* the ``info`` of the vehicles is kept as its raw parts (time, state, sample times, crash, wind,
  reward terms, success): :meth:`StepEnds.columns` gives each ``info`` entry's values over the
  vehicles, which :meth:`uav_envs.vector.info.InfoBatcher.batch_columns` turns into the vector
  ``info``, and :meth:`StepEnds.info` builds vehicle ``j``'s own dict, equal to ``_end_step``'s,
  only when it is asked for (an adapter to a list-of-dicts API).

Every value equals the single environment's to the bit: the same floats, compared or copied,
never recomputed in another order.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uav_envs.envs.base import Obs, UavEnv, step_success
from uav_envs.state import VehicleState
from uav_envs.tasks.base import StepContext
from uav_envs.tasks.crash import crash_reason
from uav_envs.world.world import StepResult

#: One vehicle's step result: ``(obs, reward, terminated, truncated, info)``.
StepOutput = tuple[Obs, Any, bool, bool, dict[str, Any]]


class StepEnds:
    """The ends of ``B`` vehicles' steps (:func:`end_steps`).

    Attributes:
        obs: The observation rows, ``{key: array (B, ...)}`` (fresh arrays).
        rewards: Each vehicle's reward (Python floats, as ``_end_step`` returns them).
        terminated: Each vehicle's termination flag.
    """

    __slots__ = ("_parts", "_success", "_term_keys", "_times_keys", "obs", "rewards", "terminated")

    def __init__(
        self,
        obs: Obs,
        rewards: list[float],
        terminated: list[bool],
        parts: list[
            tuple[float, VehicleState, list[float], str | None, bool, NDArray[np.float64], dict[str, float]]
        ],
        times_keys: tuple[str, ...],
        term_keys: tuple[tuple[str, str], ...],
        success: list[bool] | None,
    ) -> None:
        self.obs = obs
        self.rewards = rewards
        self.terminated = terminated
        self._parts = parts
        self._times_keys = times_keys
        self._term_keys = term_keys
        self._success = success

    def __len__(self) -> int:
        return len(self.rewards)

    def info(self, j: int) -> dict[str, Any]:
        """Vehicle ``j``'s ``info``, equal to the dict ``_end_step`` returns (copies)."""
        t, state, times, reason, out_of_bounds, wind, terms = self._parts[j]
        info: dict[str, Any] = {
            "t": float(t),
            "state": state.as_info(),
            "sample_time": dict(zip(self._times_keys, times, strict=True)),
            "collision": reason is not None and reason != "tipped over",
            "crash_reason": reason or "",
            "out_of_bounds": bool(out_of_bounds),
            "wind": wind.copy(),
        }
        for term, key in self._term_keys:
            info[key] = float(terms.get(term, 0.0))
        if self._success is not None:
            info["is_success"] = self._success[j]
        return info

    def output(self, j: int) -> StepOutput:
        """Vehicle ``j``'s step result, equal to its ``_end_step``'s (the observation copied)."""
        obs = {key: value[j].copy() for key, value in self.obs.items()}
        return obs, self.rewards[j], self.terminated[j], False, self.info(j)

    def columns(self) -> dict[str, Any]:
        """Each ``info`` entry's values over the vehicles, ``{key: list (B)}`` (nested dicts for
        ``state`` and ``sample_time``), the values of the same types as in :meth:`info`."""
        parts = self._parts
        states = [p[1] for p in parts]
        reasons = [p[3] for p in parts]
        out: dict[str, Any] = {
            "t": [float(p[0]) for p in parts],
            "state": {
                "position": [s.position for s in states],
                "velocity": [s.velocity for s in states],
                "euler": [s.euler for s in states],
                "body_rates": [s.body_rates for s in states],
            },
            "sample_time": {key: [p[2][k] for p in parts] for k, key in enumerate(self._times_keys)},
            "collision": [r is not None and r != "tipped over" for r in reasons],
            "crash_reason": [r or "" for r in reasons],
            "out_of_bounds": [bool(p[4]) for p in parts],
            "wind": [p[5] for p in parts],
        }
        for term, key in self._term_keys:
            out[key] = [float(p[6].get(term, 0.0)) for p in parts]
        if self._success is not None:
            out["is_success"] = list(self._success)
        return out


def can_end_together(envs: Sequence[UavEnv]) -> bool:
    """Whether :func:`end_steps` serves these environments: one class (one ``info`` layout:
    the same sensors, task terms, goal and success) and no GUI."""
    first = envs[0]
    keys = tuple(first.suite.sensors)
    return all(
        type(env) is type(first)
        and env.render_mode != "human"
        and tuple(env.suite.sensors) == keys
        and env._term_keys == first._term_keys
        and env.task.has_goal == first.task.has_goal
        and env.task.has_success == first.task.has_success
        for env in envs
    )


def _task_end(
    env: UavEnv, result: StepResult, stick: Any, tilted: bool, out_of_bounds: bool
) -> tuple[str | None, dict[str, float], float, bool]:
    """One vehicle's crash rules, reward terms and end, as ``_end_step`` computes them:
    ``(crash reason, terms, reward, terminated)``; the sticks become the previous ones."""
    state, contacts = result.state, result.contacts
    reason = crash_reason(contacts, state, env.crash_rules) if contacts or tilted else None
    crashed = reason is not None
    terms = env.task.rewards(StepContext(state, stick, env._prev_action, env.dt, crashed, out_of_bounds))
    env._prev_action = stick
    return reason, terms, float(sum(terms.values())), crashed or out_of_bounds or env.task.done(state)


def end_steps(envs: Sequence[UavEnv], sticks: Sequence[Any], results: Sequence[StepResult]) -> StepEnds:
    """``[env._end_step(s, r) ...]`` of environments whose sensors have delivered, as columns.

    Args:
        envs: The environments (:func:`can_end_together`).
        sticks: Each one's held sticks of the step.
        results: Each one's physics result of the step.

    Returns:
        The :class:`StepEnds`; vehicle ``j``'s :meth:`StepEnds.output` equals
        ``envs[j]._end_step(sticks[j], results[j])`` to the bit, and the environments are left
        as ``_end_step`` leaves them.
    """
    first = envs[0]
    states = [r.state for r in results]
    # UavEnv._tilted and FloorPlan.in_bounds over the vehicles: the same comparisons.
    euler = np.array([s.euler for s in states], dtype=np.float64).reshape(-1, 3)
    max_tilt = np.array([env.crash_rules.max_tilt for env in envs], dtype=np.float64)
    tilted = ((np.abs(euler[:, 0]) > max_tilt) | (np.abs(euler[:, 1]) > max_tilt)).tolist()
    position = np.array([s.position for s in states], dtype=np.float64).reshape(-1, 3)
    bounds = np.array([[b for pair in env.plan.bounds for b in pair] for env in envs], dtype=np.float64)
    x, y, up = position[:, 0], position[:, 1], -position[:, 2]
    inside = (
        (bounds[:, 0] <= x)
        & (x <= bounds[:, 1])
        & (bounds[:, 2] <= y)
        & (y <= bounds[:, 3])
        & (bounds[:, 4] <= up)
        & (up <= bounds[:, 5])
    ).tolist()
    has_goal, has_success = first.task.has_goal, first.task.has_success
    rewards: list[float] = []
    terminated: list[bool] = []
    success: list[bool] | None = [] if has_success else None
    goals: list[Any] = []
    parts = []
    for j, (env, stick, result) in enumerate(zip(envs, sticks, results, strict=True)):
        state = result.state
        t = env._world().t
        env._state = state
        out_of_bounds = not inside[j]
        reason, terms, reward, done = _task_end(env, result, stick, tilted[j], out_of_bounds)
        rewards.append(reward)
        terminated.append(done)
        task = env.task
        if env.render_mode == "rgb_array":
            env._trail.append((float(state.position[0]), float(state.position[1])))
        if success is not None:
            success.append(step_success(task, state, reason, out_of_bounds))
        if has_goal:
            goals.append(task.goal(state))
        parts.append(
            (t, state, list(env.suite.sample_time.values()), reason, out_of_bounds, env._wind_velocity, terms)
        )
    # np.stack's rows, copied by one np.array call (np.stack's own checks cost about three times
    # the copy of 16 rows).
    obs: Obs = {key: np.array([env.suite.values[key] for env in envs]) for key in first.suite.values}
    if has_goal:
        # UavEnv._observation's min(b, max(-b, g)) per entry, then float32.
        g = np.array([[float(v) for v in goal[:3]] for goal in goals], dtype=np.float64).reshape(-1, 3)
        b = np.array([env._goal_limit for env in envs], dtype=np.float64)[:, None]
        g = np.where(g > -b, g, -b)
        obs["goal"] = np.where(g < b, g, b).astype(np.float32)
    times_keys = tuple(first.suite.sample_time)
    return StepEnds(obs, rewards, terminated, parts, times_keys, first._term_keys, success)


__all__ = ["StepEnds", "StepOutput", "can_end_together", "end_steps"]
