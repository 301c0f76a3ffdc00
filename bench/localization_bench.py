"""Cost of the planar known-map localization of one scan (thesis section 9.2.1, Table 9.1).

``localization_update_ms``: one :meth:`PlanarLocalizer.update` (levelling, line and corner
extraction, heading (9.1)-(9.3), association (9.4)-(9.5), increment (9.6)-(9.7)) on noisy
1081-beam UTM-30LX scans of ``lab_room`` from ``QuadWaypoints-v0`` at reset.
``localization_features_ms``: the levelling and feature extraction alone
(:meth:`PlanarLocalizer.features`); ``localization_match_ms``: the rest alone
(:meth:`PlanarLocalizer.update_features`). Medians over scans and repeats in wall-clock time;
the ``..._cpu_ms`` figures are the same in the calling thread's CPU time (``time.thread_time``),
which the waiting on a loaded machine does not inflate.

Same-run reference: ``localization_ref_kdtree_ms``, one ``scipy.spatial.cKDTree`` build over the
points of one of these scans and a query of all of them, timed the same way, and
``localization_update_per_kdtree`` the ratio of the update's CPU time to its CPU time.

Targets, printed with the figures: ``localization_target_ms`` (1 ms a scan for everything, the
issue's goal) and ``localization_thesis_atom_ms`` (about 12 ms a scan on the thesis's 1.6 GHz
Atom flight computer, section 9.2.1, for context: a different machine). The verdict:
``localization_update_per_target`` is the update's CPU time over the target and
``localization_target_met`` is 1 when that is at most 1, else 0 (CPU time, so that the waiting
of a loaded machine does not count; its slower cores still do, hence the same-run reference).

The feature kernels (:mod:`baselines.features.kernels`) are compiled, or loaded from numba's
cache, before anything is timed (the first call of the warm-up).

Run on its own with ``python -m bench.localization_bench`` or through ``uav-bench``.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

from baselines.localization.planar import PlanarLocalizer, PlanarLocalizerConfig, known_map_from_plan

#: Scans timed.
SCANS = 5
#: Calls per scan and repeat.
CALLS = 5
#: The goal for one update, everything included [ms].
TARGET_MS = 1.0
#: The thesis's cost of one frame on its 1.6 GHz Atom [ms] (section 9.2.1), for context.
THESIS_ATOM_MS = 12.0


def _median_ms(calls: list[Callable[[], object]], repeats: int) -> tuple[float, float]:
    """Median (wall, thread CPU) time of one call [ms] over the calls and repeats."""
    return _interleaved_ms([calls], repeats)[0]


def _interleaved_ms(sets: list[list[Callable[[], object]]], repeats: int) -> list[tuple[float, float]]:
    """:func:`_median_ms` of several sets of calls, timed in turn call by call (so that a change
    of the machine's load during the run affects all sets alike)."""
    wall: list[list[float]] = [[] for _ in sets]
    cpu: list[list[float]] = [[] for _ in sets]
    for calls in sets:
        for call in calls:
            call()  # warm-up
    for _ in range(repeats):
        for k in range(len(sets[0])):
            for s, calls in enumerate(sets):
                t0, c0 = time.perf_counter(), time.thread_time()
                for _ in range(CALLS):
                    calls[k]()
                wall[s].append((time.perf_counter() - t0) / CALLS)
                cpu[s].append((time.thread_time() - c0) / CALLS)
    return [(1e3 * statistics.median(w), 1e3 * statistics.median(c)) for w, c in zip(wall, cpu, strict=True)]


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

    def update(ranges: np.ndarray, pose: np.ndarray, loc: PlanarLocalizer = loc) -> Callable[[], object]:
        def call() -> object:
            loc.reset(pose)
            return loc.update(ranges, angles)

        return call

    def features(ranges: np.ndarray, loc: PlanarLocalizer = loc) -> Callable[[], object]:
        return lambda: loc.features(ranges, angles)

    def match(ranges: np.ndarray, pose: np.ndarray) -> Callable[[], object]:
        lines, corners = loc.features(ranges, angles)

        def call() -> object:
            loc.reset(pose)
            return loc.update_features(lines, corners)

        return call

    def kdtree(ranges: np.ndarray) -> Callable[[], object]:
        ok = (ranges > 0) & (ranges < geometry.max_range)
        p = np.column_stack([ranges[ok] * np.cos(angles[ok]), ranges[ok] * np.sin(angles[ok])])
        return lambda: cKDTree(p).query(p + 0.01)

    ref_wall, ref_cpu = _median_ms([kdtree(r) for r, _ in scans], repeats)
    update_wall, update_cpu = _median_ms([update(r, p) for r, p in scans], repeats)
    features_wall, features_cpu = _median_ms([features(r) for r, _ in scans], repeats)
    match_wall, match_cpu = _median_ms([match(r, p) for r, p in scans], repeats)
    return {
        "localization_update_ms": update_wall,
        "localization_update_cpu_ms": update_cpu,
        "localization_features_ms": features_wall,
        "localization_features_cpu_ms": features_cpu,
        "localization_match_ms": match_wall,
        "localization_match_cpu_ms": match_cpu,
        "localization_ref_kdtree_ms": ref_wall,
        "localization_ref_kdtree_cpu_ms": ref_cpu,
        "localization_update_per_kdtree": update_cpu / ref_cpu,
        "localization_target_ms": TARGET_MS,
        "localization_update_per_target": update_cpu / TARGET_MS,
        "localization_target_met": float(update_cpu <= TARGET_MS),
        "localization_thesis_atom_ms": THESIS_ATOM_MS,
    }


if __name__ == "__main__":
    for key, value in benchmarks().items():
        unit = "ms" if key.endswith("_ms") else ""
        print(f"{key:<32} {value:8.3f} {unit}".rstrip())
