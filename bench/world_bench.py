"""Cost of one laser scan with each ray caster, and of one physics step.

A scan is :meth:`uav_envs.sensors.laser.Laser.true_ranges`: the beams rotated scanner -> body
-> NED for the vehicle state (:meth:`~uav_envs.sensors.laser.Laser.rays`) and cast against the
world, by the fast Embree caster (``*_fast_ms``) or PyBullet's ``rayTestBatch``
(``*_pybullet_ms``), in the packaged ``lab_room`` (walls with a door and windows, tables, a
cabinet, a column) from the middle of the room, 1.2 m up, slightly banked. Both casters time
the same scan in the same run, so their ratio is meaningful on any machine. The physics step
is one :meth:`uav_envs.world.World.step` with one quadrotor hovering in the same room.

Run on its own with ``python -m bench.world_bench`` or with the others through ``uav-bench``.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

from uav_envs.sensors.laser import Laser, LaserMount
from uav_envs.state import VehicleState
from uav_envs.vehicles.quadrotor import Quadrotor
from uav_envs.world import World

#: The floor plan the scans and steps run in.
PLAN = "lab_room"

#: Scans (or steps) timed one by one in each repeat.
SCANS_PER_REPEAT = 50
STEPS_PER_REPEAT = 100


def _median_ms(run: Callable[[], object], per_repeat: int, repeats: int) -> float:
    """Median time of one call of ``run()`` over ``repeats`` x ``per_repeat`` calls [ms].

    Each call is timed on its own and the median taken over all of them, so that the odd call
    stretched by the operating system (a time slice lost on a shared machine is several
    milliseconds, dozens of scans) does not move the figure, as it would move a mean.
    """
    run()  # warm-up
    times: list[float] = []
    clock = time.perf_counter
    for _ in range(repeats * per_repeat):
        t0 = clock()
        run()
        times.append(clock() - t0)
    return 1e3 * statistics.median(times)


def scan_ms(world: World, preset: str, backend: str, repeats: int = 7) -> float:
    """Median time of one full scan (ray generation and cast) [ms].

    Args:
        world: The world to scan.
        preset: Laser preset name.
        backend: ``"embree"`` or ``"pybullet"``.
        repeats: Timed repeats the median is taken over.
    """
    laser = Laser(preset, mount=LaserMount.top_centre(), noise_scale=0.0, backend=backend)
    (x0, x1), (y0, y1), _ = world.plan.bounds
    state = VehicleState.from_euler(
        position=(0.5 * (x0 + x1), 0.5 * (y0 + y1), -1.2), euler=(0.05, -0.03, 0.4)
    )
    per_repeat = SCANS_PER_REPEAT if backend == "embree" else max(5, SCANS_PER_REPEAT // 10)
    return _median_ms(lambda: laser.true_ranges(world, state), per_repeat, repeats)


def step_ms(world: World, repeats: int = 7) -> float:
    """Median time of one physics sub-step with one quadrotor hovering (centred sticks) [ms]."""
    world.reset()
    start = world.plan.start()
    airframe = Quadrotor()
    world.add_vehicle(airframe, (start.position[0], start.position[1], -start.height))
    return _median_ms(world.step, STEPS_PER_REPEAT, repeats)


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median milliseconds per laser scan (both presets, both casters) and per physics step.

    Args:
        repeats: Timed repeats each median is taken over.

    Returns:
        ``laser_urg04lx_fast_ms``, ``laser_urg04lx_pybullet_ms``, ``laser_utm30lx_fast_ms``,
        ``laser_utm30lx_pybullet_ms``, ``physics_step_ms``, and ``laser_urg04lx_speedup`` and
        ``laser_utm30lx_speedup``: how many times faster the fast caster's scan is than
        ``rayTestBatch`` on the same scan, in the same run (a ratio, not milliseconds).
    """
    world = World(PLAN)
    try:
        out: dict[str, float] = {}
        for preset, key in (("URG-04LX", "urg04lx"), ("UTM-30LX", "utm30lx")):
            out[f"laser_{key}_fast_ms"] = scan_ms(world, preset, "embree", repeats)
            out[f"laser_{key}_pybullet_ms"] = scan_ms(world, preset, "pybullet", repeats)
        out["physics_step_ms"] = step_ms(world, repeats)
        for key in ("urg04lx", "utm30lx"):
            out[f"laser_{key}_speedup"] = out[f"laser_{key}_pybullet_ms"] / out[f"laser_{key}_fast_ms"]
        return out
    finally:
        world.close()


if __name__ == "__main__":
    results = benchmarks()
    for name, value in results.items():
        print(f"{name}  {value:8.4f}{' ms' if name.endswith('_ms') else ''}")
