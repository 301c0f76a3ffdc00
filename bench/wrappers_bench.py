"""Cost per step of the learned-policy wrappers (:mod:`baselines.wrappers`) against the environment step.

The budget (issue 13): learning needs millions of steps, so a wrapper may cost at most one
environment step of CPU time (median). Each wrapper is put over its environment with a timing
layer between the two, so that one step gives both the CPU time spent inside the environment's
``step`` and the CPU time of the whole wrapped ``step``; the wrapper's own cost is their
difference, and its budget is the environment step of the same steps. Figures are medians over
the steps of all repeats (``time.process_time``, CPU time of this process; :data:`STEPS` steps
of zero command after a reset and :data:`WARMUP` untimed steps, per repeat):

- ``wrappers_<case>_ms``: the wrapper's own work per step;
- ``wrappers_<case>_env_step_ms``: the step of the environment it wraps, in the same steps;
- ``wrappers_<case>_per_env_step``: their ratio (at most 1 meets the budget);
- ``wrappers_env_step_ms``: the step of ``QuadWaypoints-v0`` (``lab_room``, 1081-beam UTM-30LX,
  nominal noise), the environment of the oracle cases.

The cases:

- ``velocity_command``: :class:`~baselines.wrappers.OracleVelocityCommand` on ``QuadWaypoints-v0``
  (the quadrotor's RPT outer loop and command generator);
- ``velocity_command_coaxial``: the same on ``CoaxialWaypoints-v0`` (RPT outer loops, (4.64) and
  the observer-based inner loop);
- ``position_command``: :class:`~baselines.wrappers.OraclePositionCommand` on ``QuadWaypoints-v0``;
- ``laser_sectors``: :class:`~baselines.wrappers.LaserFeatures` with 36 sectors only;
- ``laser_lines_corners``: the same with the 4 longest lines and 2 corners (the line extraction
  of :mod:`baselines.features` whenever the scan changes);
- ``estimated_state``: :class:`~baselines.wrappers.CornerEstimatedState` on ``QuadHover-v0``;
- ``velocity_command_corner``: :class:`~baselines.wrappers.EstimatedVelocityCommand` closed on the
  corner estimator (``state="corner"``) on ``QuadHover-v0``;
- ``velocity_command_map``: the same closed on the known-map localization estimator
  (``state="map"``) on ``QuadNavigate-v0`` (a localization of every 40 Hz scan, so on 4 of 5
  control steps), split into ``wrappers_velocity_command_map_localization_ms`` (the calls of the
  :class:`~baselines.localization.planar.PlanarLocalizer`: line and corner extraction, pairing,
  the pose; median over the steps) and ``wrappers_velocity_command_map_rest_ms`` (the wrapper's
  own work less those calls: the Kalman filter, heading, tilt, the outer loop; median over the
  steps); the two medians need not add up to the total's. The split cases also give the means
  over the steps (``wrappers_<case>_mean_ms`` and ``_mean_env_step_ms``): a localization on some
  steps only (a slower scanner) moves the mean more than the median;
- ``map_estimated_state``: :class:`~baselines.wrappers.MapEstimatedState` (the same known-map
  estimator observed, with its standard deviations, under zero sticks) on ``QuadNavigate-v0``,
  split the same way (``wrappers_map_estimated_state_localization_ms``, ``_rest_ms``);
  ``map_estimated_state_coaxial``: the same on ``CoaxialWaypoints-v0`` (the URG-04LX's scans and
  the tilt filter for its ArduIMU);
- ``odometry_estimated_state`` and ``odometry_estimated_state_coaxial``:
  :class:`~baselines.wrappers.OdometryEstimatedState` (the wall followers' laser odometry and
  Kalman filter, run as the agent's whole step) on ``QuadWallFollow-v0`` and ``CoaxialWallFollow-v0``.

Beside them, the sensor-only hover and wall-follow agents of both airframes, flown by their own
guidance on their default environments (:func:`baselines.agents.base.run_agent_step` against the
environment's ``step``): ``wrappers_agent_quadrotor_hover_sensors_ms`` (on ``QuadHover-v0``),
``wrappers_agent_quadrotor_wallfollow_sensors_ms`` (``QuadWallFollow-v0``) and the coaxial's
``wrappers_agent_coaxial_hover_sensors_ms`` and ``wrappers_agent_coaxial_wallfollow_sensors_ms``,
each with its ``_env_step_ms`` and ``_per_env_step``.

Run on its own with ``python -m bench.wrappers_bench`` (a table with the verdicts) or through
``uav-bench --suite wrappers``.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

#: Steps timed per repeat (after a reset and :data:`WARMUP` untimed steps).
STEPS = 40
#: Untimed steps after each reset (first-use costs: numba's compiled loops, caches).
WARMUP = 3
#: The sensor-only hover and wall-follow agents of both airframes, with their default environments.
AGENTS = {
    "quadrotor_hover_sensors": ("quadrotor-hover-sensors", "uav_envs/QuadHover-v0"),
    "quadrotor_wallfollow_sensors": ("quadrotor-wallfollow-sensors", "uav_envs/QuadWallFollow-v0"),
    "coaxial_hover_sensors": ("coaxial-hover-sensors", "uav_envs/CoaxialHover-v0"),
    "coaxial_wallfollow_sensors": ("coaxial-wallfollow-sensors", "uav_envs/CoaxialWallFollow-v0"),
}


def _timed_layer() -> Any:
    import gymnasium

    class Timed(gymnasium.Wrapper[Any, Any, Any, Any]):
        """Records the CPU time of each inner ``step`` [s]."""

        last = 0.0

        def step(self, action: Any) -> Any:
            t0 = time.process_time()
            out = self.env.step(action)
            self.last = time.process_time() - t0
            return out

    return Timed


class _CallTimer:
    """Adds the CPU time of some bound methods of an object to :attr:`total` [s]."""

    def __init__(self) -> None:
        self.total = 0.0

    def wrap(self, obj: Any, *names: str) -> None:
        for name in names:
            method = getattr(obj, name)

            def timed(*args: Any, _method: Any = method, **kwargs: Any) -> Any:
                t0 = time.process_time()
                try:
                    return _method(*args, **kwargs)
                finally:
                    self.total += time.process_time() - t0

            setattr(obj, name, timed)

    def take(self) -> float:
        """The time added since the last call [s]."""
        t, self.total = self.total, 0.0
        return t


def _localizer_split(env: Any, timer: _CallTimer) -> None:
    """Time the known-map estimator's localizer calls (after each reset: it is rebuilt there)."""
    estimator = env._source.estimator
    timer.wrap(estimator.localizer, "reset", "update")


def _observed_localizer_split(env: Any, timer: _CallTimer) -> None:
    """:func:`_localizer_split` for :class:`~baselines.wrappers.MapEstimatedState`."""
    timer.wrap(env.source.estimator.localizer, "reset", "update")


def _measure(
    make: Callable[[Any], Any],
    env_id: str,
    repeats: int,
    split: Callable[[Any, _CallTimer], None] | None = None,
) -> dict[str, float]:
    """Median CPU time of the environment step, of the wrapper's own work and of a split part [ms]."""
    import gymnasium

    import uav_envs  # noqa: F401  (registers the environments)

    timed = _timed_layer()(gymnasium.make(env_id))
    env = make(timed)
    inner: list[float] = []
    own: list[float] = []
    part: list[float] = []
    timer = _CallTimer()
    action = np.zeros(4, np.float32)
    try:
        for seed in range(repeats):
            env.reset(seed=seed)
            if split is not None:
                split(env, timer)
            for _ in range(WARMUP):
                env.step(action)
            timer.take()
            for _ in range(STEPS):
                t0 = time.process_time()
                _, _, terminated, truncated, _ = env.step(action)
                total = time.process_time() - t0
                inner.append(timed.last)
                own.append(total - timed.last)
                part.append(timer.take())
                if terminated or truncated:
                    break
    finally:
        env.close()
    out = {"env": 1e3 * statistics.median(inner), "own": 1e3 * statistics.median(own)}
    if split is not None:
        out["part"] = 1e3 * statistics.median(part)
        out["rest"] = 1e3 * statistics.median(o - p for o, p in zip(own, part, strict=True))
        out["mean"] = 1e3 * statistics.fmean(own)
        out["mean_env"] = 1e3 * statistics.fmean(inner)
    return out


def _measure_agent(name: str, env_id: str, repeats: int) -> dict[str, float]:
    """Median CPU time of an agent's step and of its environment's step [ms]."""
    import gymnasium

    import uav_envs  # noqa: F401  (registers the environments)
    from baselines.agents import make_agent
    from baselines.agents.base import run_agent_step

    env = gymnasium.make(env_id)
    agent = make_agent(name, env)
    act: list[float] = []
    step: list[float] = []
    try:
        for seed in range(repeats):
            obs, info = env.reset(seed=seed)
            agent.reset(seed)
            for k in range(WARMUP + STEPS):
                t0 = time.process_time()
                sticks = run_agent_step(agent, obs, info)
                t1 = time.process_time()
                obs, _, terminated, truncated, info = env.step(sticks)
                t2 = time.process_time()
                if k >= WARMUP:
                    act.append(t1 - t0)
                    step.append(t2 - t1)
                if terminated or truncated:
                    break
    finally:
        env.close()
    return {"env": 1e3 * statistics.median(step), "own": 1e3 * statistics.median(act)}


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median CPU time per step [ms] of each wrapper's own work, its environment's step and their ratio."""
    from baselines.wrappers import (
        CornerEstimatedState,
        EstimatedVelocityCommand,
        LaserFeatures,
        MapEstimatedState,
        OdometryEstimatedState,
        OraclePositionCommand,
        OracleVelocityCommand,
    )

    quad, coax = "uav_envs/QuadWaypoints-v0", "uav_envs/CoaxialWaypoints-v0"
    cases: dict[str, tuple[Callable[[Any], Any], str, Any]] = {
        "velocity_command": (OracleVelocityCommand, quad, None),
        "velocity_command_coaxial": (OracleVelocityCommand, coax, None),
        "position_command": (OraclePositionCommand, quad, None),
        "laser_sectors": (LaserFeatures, quad, None),
        "laser_lines_corners": (lambda e: LaserFeatures(e, k_lines=4, k_corners=2), quad, None),
        "estimated_state": (CornerEstimatedState, "uav_envs/QuadHover-v0", None),
        "velocity_command_corner": (EstimatedVelocityCommand, "uav_envs/QuadHover-v0", None),
        "velocity_command_map": (
            lambda e: EstimatedVelocityCommand(e, state="map"),
            "uav_envs/QuadNavigate-v0",
            _localizer_split,
        ),
        "map_estimated_state": (MapEstimatedState, "uav_envs/QuadNavigate-v0", _observed_localizer_split),
        "map_estimated_state_coaxial": (MapEstimatedState, coax, _observed_localizer_split),
        "odometry_estimated_state": (OdometryEstimatedState, "uav_envs/QuadWallFollow-v0", None),
        "odometry_estimated_state_coaxial": (OdometryEstimatedState, "uav_envs/CoaxialWallFollow-v0", None),
    }
    out: dict[str, float] = {}
    steps: list[float] = []
    for name, (make, env_id, split) in cases.items():
        m = _measure(make, env_id, repeats, split)
        if env_id == quad:
            steps.append(m["env"])
        out[f"wrappers_{name}_ms"] = m["own"]
        out[f"wrappers_{name}_env_step_ms"] = m["env"]
        out[f"wrappers_{name}_per_env_step"] = m["own"] / m["env"]
        if split is not None:
            out[f"wrappers_{name}_localization_ms"] = m["part"]
            out[f"wrappers_{name}_rest_ms"] = m["rest"]
            out[f"wrappers_{name}_rest_per_env_step"] = m["rest"] / m["env"]
            out[f"wrappers_{name}_mean_ms"] = m["mean"]
            out[f"wrappers_{name}_mean_env_step_ms"] = m["mean_env"]
    for key, (agent, env_id) in AGENTS.items():
        m = _measure_agent(agent, env_id, repeats)
        out[f"wrappers_agent_{key}_ms"] = m["own"]
        out[f"wrappers_agent_{key}_env_step_ms"] = m["env"]
        out[f"wrappers_agent_{key}_per_env_step"] = m["own"] / m["env"]
    return {"wrappers_env_step_ms": statistics.median(steps), **out}


def table(results: dict[str, float]) -> str:
    """The figures as a table: cost, environment step, ratio and the verdict against the budget."""
    rows = [f"{'case':<36} {'own [ms]':>9} {'env step [ms]':>14} {'ratio':>6}  verdict"]
    for key in results:
        if not key.endswith("_per_env_step"):
            continue
        base = key.removesuffix("_per_env_step")
        env = results[
            base.removesuffix("_rest") + "_env_step_ms" if base.endswith("_rest") else base + "_env_step_ms"
        ]
        ratio = results[key]
        verdict = "within one env step" if ratio <= 1.0 else f"over ({ratio:.1f} env steps)"
        name = base.removeprefix("wrappers_")
        rows.append(f"{name:<36} {results[base + '_ms']:>9.3f} {env:>14.3f} {ratio:>6.2f}  {verdict}")
        if base + "_localization_ms" in results:
            loc = results[base + "_localization_ms"]
            label = "  of which localization (median)"
            rows.append(f"{label:<36} {loc:>9.3f} {env:>14.3f} {loc / env:>6.2f}")
        if base + "_mean_ms" in results:
            mean, mean_env = results[base + "_mean_ms"], results[base + "_mean_env_step_ms"]
            label = "  mean over the steps"
            rows.append(f"{label:<36} {mean:>9.3f} {mean_env:>14.3f} {mean / mean_env:>6.2f}")
    return "\n".join(rows)


if __name__ == "__main__":
    figures = benchmarks()
    print(table(figures))
