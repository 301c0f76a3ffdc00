"""Environment throughput: steps per second of the registered environments.

Each figure is the median over ``repeats`` of the steps per second of one timed run of
:data:`STEPS` control steps (resets after an episode's end are included), with the default
sensors (laser, IMU, barometer; camera off) at 50 Hz control unless the name says otherwise:

* ``env_<id>_steps_per_s``: one environment made with ``gymnasium.make`` (its default wrappers
  included), flown at the airframe's hover trim sticks;
* ``env_quadhover_camera_down_steps_per_s``: ``QuadHover-v0`` with ``camera="down"`` (10 Hz);
* ``env_quadhover_vector{1,2}_steps_per_s``: ``gymnasium.vector.AsyncVectorEnv`` with one and two
  worker processes (environment steps, i.e. vector steps times workers), and
  ``env_quadhover_vector2_speedup``, their ratio.

``*_cpu_steps_per_s`` figures divide by the process's CPU time instead of the wall time: on a
shared machine they show the cost of a step without the waiting for the CPU.

Run on its own with ``python -m bench.env_bench`` or with the others through ``uav-bench``
(which labels every figure "ms"; these are steps per second).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import gymnasium
import numpy as np

import uav_envs

#: Control steps in each timed run.
STEPS = 1000
#: Steps run before timing (first-use costs).
WARMUP = 50


def _trim_action(env: gymnasium.Env) -> np.ndarray:
    sticks, _ = env.unwrapped.airframe.trim()
    return np.asarray(sticks, dtype=np.float32)


def single_env_rates(
    env_id: str, repeats: int = 5, steps: int = STEPS, **kwargs: object
) -> tuple[float, float]:
    """Median wall-clock and CPU-time steps per second of one environment.

    Args:
        env_id: Registered id.
        repeats: Timed runs the medians are taken over.
        steps: Control steps per run.
        **kwargs: Keywords for ``gymnasium.make``.

    Returns:
        ``(wall steps/s, cpu steps/s)``.
    """
    env = gymnasium.make(env_id, **kwargs)
    try:
        env.reset(seed=0)
        action = _trim_action(env)
        for _ in range(WARMUP):
            env.step(action)
        wall: list[float] = []
        cpu: list[float] = []
        for r in range(repeats):
            env.reset(seed=r)
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(steps):
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    env.reset()
            wall.append(steps / (time.perf_counter() - t0))
            cpu.append(steps / max(time.process_time() - c0, 1e-9))
        return statistics.median(wall), statistics.median(cpu)
    finally:
        env.close()


def vector_env_rate(env_id: str, workers: int, repeats: int = 3, steps: int = STEPS // 2) -> float:
    """Median environment steps per second (wall clock) of an ``AsyncVectorEnv``.

    Args:
        env_id: Registered id.
        workers: Worker processes.
        repeats: Timed runs.
        steps: Vector steps per run (each is ``workers`` environment steps).
    """
    envs = gymnasium.vector.AsyncVectorEnv([lambda: gymnasium.make(env_id)] * workers)
    try:
        envs.reset(seed=list(range(workers)))
        action = np.zeros((workers, 4), dtype=np.float32)
        for _ in range(WARMUP):
            envs.step(action)
        rates = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(steps):
                envs.step(action)
            rates.append(steps * workers / (time.perf_counter() - t0))
        return statistics.median(rates)
    finally:
        envs.close()


def _short(env_id: str) -> str:
    return env_id.split("/")[-1].split("-v")[0].lower()


def benchmarks(repeats: int = 5) -> dict[str, float]:
    """Steps per second of every registered environment and the camera and vector cases.

    Args:
        repeats: Timed runs each median is taken over.

    Returns:
        ``{name: steps per second}`` (and the vector speed-up, a ratio).
    """
    out: dict[str, float] = {}
    for env_id in sorted(uav_envs.ENVIRONMENTS):
        steps = STEPS if "Navigate" not in env_id else STEPS // 2
        wall, cpu = single_env_rates(env_id, repeats, steps)
        out[f"env_{_short(env_id)}_steps_per_s"] = wall
        out[f"env_{_short(env_id)}_cpu_steps_per_s"] = cpu
    wall, cpu = single_env_rates("uav_envs/QuadHover-v0", repeats, STEPS // 2, camera="down")
    out["env_quadhover_camera_down_steps_per_s"] = wall
    out["env_quadhover_camera_down_cpu_steps_per_s"] = cpu
    one = vector_env_rate("uav_envs/QuadHover-v0", 1, max(1, repeats // 2))
    two = vector_env_rate("uav_envs/QuadHover-v0", 2, max(1, repeats // 2))
    out["env_quadhover_vector1_steps_per_s"] = one
    out["env_quadhover_vector2_steps_per_s"] = two
    out["env_quadhover_vector2_speedup"] = two / one
    return out


def _main() -> None:
    run: Callable[..., dict[str, float]] = benchmarks
    for key, value in run().items():
        print(f"{key:<45} {value:10.1f}")


if __name__ == "__main__":
    _main()
