"""Environment throughput on Ray: steps per second with 1 and 2 Ray workers, against the same loop here.

Each worker is a Ray actor (one CPU) that owns one ``QuadHover-v0`` and steps it :data:`STEPS` times
with a seeded random small-sticks policy (the hover trim sticks plus Gaussian noise of
:data:`STICK_NOISE`, clipped to the action space; resets after an episode's end included). The same
loop also runs in this process, without Ray, in the same call. Figures are medians over the repeats
of wall-clock steps per second seen by the caller (a Ray call's overhead included):

* ``ray_inprocess_steps_per_s``: the loop in this process;
* ``ray_workers1_steps_per_s``: one actor;
* ``ray_workers2_steps_per_s``: two actors stepping at the same time (steps of both);
* ``ray_workers2_scaling``: their ratio, 2 workers / 1 worker (2 is perfect scaling);
* ``ray_workers1_overhead``: in-process / 1 worker (1 is no overhead);
* ``ray_inprocess_cpu_steps_per_s``, ``ray_workers1_cpu_steps_per_s``,
  ``ray_workers2_cpu_steps_per_s``: the same per worker over the CPU time the worker's process
  spent in its steps, i.e. the cost of a step without the waiting for a CPU (on a shared machine
  the wall-clock scaling is bounded by the free cores, this one is not).

The Ray instance is the one already connected, or a local one of 2 CPUs started (and shut down)
here; without the ``ray`` extra the suite gives no figures. Run on its own with
``python -m bench.ray_bench`` or through ``uav-bench --suite ray``.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

#: Control steps per worker in each timed run.
STEPS = 1000
#: Untimed steps before the first timed run (first-use costs).
WARMUP = 50
#: Standard deviation of the stick noise around the hover trim (the sticks span [-1, 1] or so).
STICK_NOISE = 0.05
ENV_ID = "uav_envs/QuadHover-v0"


class Stepper:
    """One environment stepped by the seeded random small-sticks policy.

    Args:
        env_id: registered id.
        seed: reset seed and seed of the stick noise.
    """

    def __init__(self, env_id: str = ENV_ID, seed: int = 0) -> None:
        import gymnasium

        import uav_envs  # noqa: F401  (registers the ids)

        self.env = gymnasium.make(env_id)
        self.env.reset(seed=seed)
        sticks, _ = self.env.unwrapped.airframe.trim()  # type: ignore[attr-defined]
        self.trim = np.asarray(sticks, dtype=np.float32)
        self.rng = np.random.default_rng(seed)
        space = self.env.action_space
        self.low = np.asarray(space.low, dtype=np.float32)  # type: ignore[attr-defined]
        self.high = np.asarray(space.high, dtype=np.float32)  # type: ignore[attr-defined]
        self.run(WARMUP)

    def run(self, steps: int) -> tuple[float, float]:
        """Step ``steps`` times.

        Returns:
            ``(wall time, CPU time of this process)`` of the steps [s].
        """
        t0, c0 = time.perf_counter(), time.process_time()
        noise = self.rng.normal(0.0, STICK_NOISE, size=(steps, self.trim.size)).astype(np.float32)
        for k in range(steps):
            action = np.clip(self.trim + noise[k], self.low, self.high)
            _, _, terminated, truncated, _ = self.env.step(action)
            if terminated or truncated:
                self.env.reset()
        return time.perf_counter() - t0, time.process_time() - c0


def ray_rates(repeats: int = 5, steps: int = STEPS) -> dict[str, float]:
    """Steps per second in process and with 1 and 2 Ray actors (Ray connected or started here).

    Args:
        repeats: timed runs each median is taken over.
        steps: control steps per worker and run.

    Returns:
        The figures of the module docstring.
    """
    import ray

    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        here = Stepper(seed=0)
        remote: Any = ray.remote(num_cpus=1)(Stepper)
        actors = [remote.remote(ENV_ID, seed) for seed in (1, 2)]
        ray.get([a.run.remote(1) for a in actors])  # both built and warm
        inproc, one, two = [], [], []
        cpu: dict[str, list[float]] = {"inprocess": [], "workers1": [], "workers2": []}
        for _ in range(repeats):
            t0 = time.perf_counter()
            _, c = here.run(steps)
            inproc.append(steps / (time.perf_counter() - t0))
            cpu["inprocess"].append(steps / max(c, 1e-9))
            t0 = time.perf_counter()
            _, c = ray.get(actors[0].run.remote(steps))
            one.append(steps / (time.perf_counter() - t0))
            cpu["workers1"].append(steps / max(c, 1e-9))
            t0 = time.perf_counter()
            both = ray.get([a.run.remote(steps) for a in actors])
            two.append(2 * steps / (time.perf_counter() - t0))
            cpu["workers2"].extend(steps / max(c, 1e-9) for _, c in both)
        here.env.close()
        for actor in actors:
            ray.kill(actor)
    finally:
        if started:
            ray.shutdown()
    rates = {
        "ray_inprocess_steps_per_s": statistics.median(inproc),
        "ray_workers1_steps_per_s": statistics.median(one),
        "ray_workers2_steps_per_s": statistics.median(two),
    }
    rates["ray_workers2_scaling"] = rates["ray_workers2_steps_per_s"] / rates["ray_workers1_steps_per_s"]
    rates["ray_workers1_overhead"] = rates["ray_inprocess_steps_per_s"] / rates["ray_workers1_steps_per_s"]
    rates.update({f"ray_{k}_cpu_steps_per_s": statistics.median(v) for k, v in cpu.items()})
    return rates


def benchmarks(repeats: int = 5) -> dict[str, float]:
    """The suite's figures, or none without the ``ray`` extra.

    Args:
        repeats: timed runs each median is taken over.

    Returns:
        ``{name: steps per second or ratio}``.
    """
    try:
        import ray  # noqa: F401
    except ImportError:
        return {}
    return ray_rates(repeats)


def _main() -> None:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m bench.ray_bench", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per median, >= 1 (default 5)")
    parser.add_argument(
        "--steps", type=int, default=STEPS, help=f"steps per worker and run (default {STEPS})"
    )
    args = parser.parse_args()
    if args.repeats < 1 or args.steps < 1:
        parser.error(f"--repeats and --steps must be at least 1, got {args.repeats} and {args.steps}")
    for key, value in ray_rates(args.repeats, args.steps).items():
        print(f"{key:<32} {value:10.2f}")


if __name__ == "__main__":
    _main()
