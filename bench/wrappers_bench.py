"""Cost per step of the learned-policy wrappers (:mod:`baselines.wrappers`) beside the environment step.

Each wrapper is put over ``QuadWaypoints-v0`` (``lab_room``, the 1081-beam UTM-30LX, nominal
noise) with a timing layer between it and the environment, so that one step gives both the CPU
time spent inside the environment's ``step`` and the CPU time of the whole wrapped ``step``; the
wrapper's own cost is their difference. Figures are medians over steps of the repeats
(``time.process_time``, CPU time of this process):

- ``wrappers_env_step_ms``: the environment step;
- ``wrappers_velocity_command_ms``: :class:`~baselines.wrappers.OracleVelocityCommand` (the
  quadrotor's RPT outer loop and command generator);
- ``wrappers_velocity_command_coaxial_ms``: the same on ``CoaxialWaypoints-v0`` (RPT outer loops,
  (4.64) and the observer-based inner loop);
- ``wrappers_position_command_ms``: :class:`~baselines.wrappers.OraclePositionCommand`;
- ``wrappers_laser_sectors_ms``: :class:`~baselines.wrappers.LaserFeatures` with 36 sectors only;
- ``wrappers_laser_lines_corners_ms``: the same with the 4 longest lines and 2 corners (the
  line extraction of :mod:`baselines.features` whenever the scan changes);
- ``wrappers_estimated_state_ms``: :class:`~baselines.wrappers.CornerEstimatedState` on
  ``QuadHover-v0`` (its own environment step is not in ``wrappers_env_step_ms``);
- ``wrappers_velocity_command_corner_ms``: :class:`~baselines.wrappers.EstimatedVelocityCommand`
  closed on the corner estimator (``state="corner"``) on ``QuadHover-v0``;
- ``wrappers_velocity_command_map_ms``: the same closed on the known-map localization estimator
  (``state="map"``) on ``QuadNavigate-v0`` (a localization of every 40 Hz scan).

The target is a wrapper costing at most one environment step. Run on its own with
``python -m bench.wrappers_bench`` or through ``uav-bench --suite wrappers``.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

#: Steps timed per repeat (after a reset and a few untimed steps).
STEPS = 40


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


def _measure(make: Callable[[Any], Any], env_id: str, repeats: int) -> tuple[float, float]:
    """Median CPU time of the environment step and of the wrapper's own work [ms]."""
    import gymnasium

    import uav_envs  # noqa: F401  (registers the environments)

    timed = _timed_layer()(gymnasium.make(env_id))
    env = make(timed)
    inner: list[float] = []
    own: list[float] = []
    action = np.zeros(4, np.float32)
    try:
        for seed in range(repeats):
            env.reset(seed=seed)
            for _ in range(3):
                env.step(action)
            for _ in range(STEPS):
                t0 = time.process_time()
                _, _, terminated, truncated, _ = env.step(action)
                total = time.process_time() - t0
                inner.append(timed.last)
                own.append(total - timed.last)
                if terminated or truncated:
                    break
    finally:
        env.close()
    return 1e3 * statistics.median(inner), 1e3 * statistics.median(own)


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median CPU time per step [ms] of the environment and of each wrapper's own work."""
    from baselines.wrappers import (
        CornerEstimatedState,
        EstimatedVelocityCommand,
        LaserFeatures,
        OraclePositionCommand,
        OracleVelocityCommand,
    )

    quad, coax = "uav_envs/QuadWaypoints-v0", "uav_envs/CoaxialWaypoints-v0"
    cases: dict[str, tuple[Callable[[Any], Any], str]] = {
        "velocity_command": (OracleVelocityCommand, quad),
        "velocity_command_coaxial": (OracleVelocityCommand, coax),
        "position_command": (OraclePositionCommand, quad),
        "laser_sectors": (LaserFeatures, quad),
        "laser_lines_corners": (lambda e: LaserFeatures(e, k_lines=4, k_corners=2), quad),
        "estimated_state": (CornerEstimatedState, "uav_envs/QuadHover-v0"),
        "velocity_command_corner": (EstimatedVelocityCommand, "uav_envs/QuadHover-v0"),
        "velocity_command_map": (
            lambda e: EstimatedVelocityCommand(e, state="map"),
            "uav_envs/QuadNavigate-v0",
        ),
    }
    out: dict[str, float] = {}
    steps: list[float] = []
    for name, (make, env_id) in cases.items():
        env_ms, own_ms = _measure(make, env_id, repeats)
        if env_id == quad:
            steps.append(env_ms)
        out[f"wrappers_{name}_ms"] = own_ms
    return {"wrappers_env_step_ms": statistics.median(steps), **out}


if __name__ == "__main__":
    for key, value in benchmarks().items():
        print(f"{key:<40} {value:8.3f} ms")
