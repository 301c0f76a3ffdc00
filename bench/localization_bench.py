"""Cost of the planar known-map localization of one scan (thesis section 9.2.1, Table 9.1).

``localization_update_ms``: one :meth:`PlanarLocalizer.update` (levelling, line and corner
extraction, heading (9.1)-(9.3), association (9.4)-(9.5), increment (9.6)-(9.7)) on noisy
1081-beam UTM-30LX scans of ``lab_room`` from ``QuadWaypoints-v0`` at reset.
``localization_features_ms``: the levelling and feature extraction alone
(:meth:`PlanarLocalizer.features`); ``localization_match_ms``: the rest alone
(:meth:`PlanarLocalizer.update_features`), the part the thesis's 1 ms budget concerns once the
features are given. Medians over scans and repeats.

Run on its own with ``python -m bench.localization_bench`` or through ``uav-bench``.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from baselines.localization.planar import PlanarLocalizer, PlanarLocalizerConfig, known_map_from_plan

#: Scans timed.
SCANS = 5
#: Calls per scan and repeat.
CALLS = 5


def _median_ms(calls: list[Callable[[], object]], repeats: int) -> float:
    times: list[float] = []
    for call in calls:
        call()  # warm-up
    for _ in range(repeats):
        for call in calls:
            t0 = time.perf_counter()
            for _ in range(CALLS):
                call()
            times.append((time.perf_counter() - t0) / CALLS)
    return 1e3 * statistics.median(times)


def benchmarks(repeats: int = 5) -> dict[str, float]:
    """Median times [ms] of one localization update, its feature extraction and its matching."""
    import gymnasium

    import uav_envs  # noqa: F401  (registers the environments)
    from baselines.agents import envinfo

    env = gymnasium.make("uav_envs/QuadWaypoints-v0", noise=True, floor_plan="lab_room")
    try:
        laser = envinfo.sensor(env, "laser")
        geometry = envinfo.laser_geometry(env)
        config = PlanarLocalizerConfig(
            mount_rotation=geometry.mount_rotation,
            mount_position=geometry.mount_position,
            max_range=geometry.max_range,
        )
        scans = []
        for seed in range(SCANS):
            obs, info = env.reset(seed=seed)
            state = info["state"]
            yaw = float(state["euler"][2])
            x, y, z = np.asarray(state["position"], dtype=np.float64)
            scans.append((np.asarray(obs["laser"], dtype=np.float64), np.array([x, y, yaw])))
        known = known_map_from_plan(envinfo.plan(env), -z - float(laser.mount.position[2]))
    finally:
        env.close()
    angles = geometry.angles
    loc = PlanarLocalizer(known, config)

    def update(ranges: np.ndarray, pose: np.ndarray) -> Callable[[], object]:
        def call() -> object:
            loc.reset(pose)
            return loc.update(ranges, angles)

        return call

    def features(ranges: np.ndarray) -> Callable[[], object]:
        return lambda: loc.features(ranges, angles)

    def match(ranges: np.ndarray, pose: np.ndarray) -> Callable[[], object]:
        lines, corners = loc.features(ranges, angles)

        def call() -> object:
            loc.reset(pose)
            return loc.update_features(lines, corners)

        return call

    return {
        "localization_update_ms": _median_ms([update(r, p) for r, p in scans], repeats),
        "localization_features_ms": _median_ms([features(r) for r, _ in scans], repeats),
        "localization_match_ms": _median_ms([match(r, p) for r, p in scans], repeats),
    }


if __name__ == "__main__":
    for key, value in benchmarks().items():
        print(f"{key:<28} {value:8.3f} ms")
