"""Cost of generating a procedural floor plan (done at every reset of a navigation environment).

``plan_generate_16x12_ms`` and ``plan_generate_20x18_ms`` are the median over seeds of one call of
:func:`uav_envs.maps.generate_floor_plan` at the default size and at 20 x 18 m.

Run on its own with ``python -m bench.maps_bench`` or with the others through ``uav-bench``.
"""

from __future__ import annotations

import statistics
import time

from uav_envs.maps import generate_floor_plan

#: Seeds timed per repeat.
SEEDS_PER_REPEAT = 10


def generate_ms(size: tuple[float, float], repeats: int) -> float:
    """Median over ``repeats * SEEDS_PER_REPEAT`` seeds of one plan generation [ms]."""
    generate_floor_plan(0, size=size)  # warm-up (imports, caches)
    times: list[float] = []
    for seed in range(repeats * SEEDS_PER_REPEAT):
        t0 = time.perf_counter()
        generate_floor_plan(seed, size=size)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median generation times [ms] at the default and at a larger plan size."""
    return {
        "plan_generate_16x12_ms": generate_ms((16.0, 12.0), repeats),
        "plan_generate_20x18_ms": generate_ms((20.0, 18.0), repeats),
    }


if __name__ == "__main__":
    for key, value in benchmarks().items():
        print(f"{key:<28} {value:8.3f} ms")
