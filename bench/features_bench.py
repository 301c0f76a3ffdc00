"""Cost of extracting the laser line and corner features of one scan (thesis section 8.3.2).

``features_utm30lx_1081_ms``: :func:`baselines.features.extract_features` on noisy 1081-beam
UTM-30LX scans of the ``lab_room`` plan (walls, a door, windows, furniture), taken from
``QuadWaypoints-v0`` at reset for a few seeds. ``features_intel_180_ms``: the same on 180-beam
scans of the Intel Research Lab log (skipped when ``../shared/datasets`` is absent). Each figure
is the median over the scans and repeats of one call, in wall-clock time; ``..._cpu_ms`` is the
same in the calling thread's CPU time (``time.thread_time``), which the waiting on a loaded
machine does not inflate.

Same-run reference, so that a figure can be judged on a loaded machine:
``features_ref_kdtree_1081_ms`` is one ``scipy.spatial.cKDTree`` build over a 1081-beam scan's
points and a query of all of them (the inner step of a scan matcher), timed in the same run and
the same way; ``features_utm30lx_1081_per_kdtree`` is the ratio of the two CPU-time medians
(and ``features_intel_180_per_kdtree`` for the Intel scans against the same reference).

Targets: none is set for the features alone. They are extracted once per scan for every use:
FastSLAM's target is 100 particles at 10 scans a second (``features_fastslam_budget_ms``, 100 ms
a scan for everything, 180 beams), and the known-map localization's is 1 ms a scan for
everything including the features (``bench.localization_bench``; the thesis: about 12 ms on its
1.6 GHz Atom).

Run on its own with ``python -m bench.features_bench`` or with the others through ``uav-bench``.
"""

from __future__ import annotations

import json
import statistics
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from baselines.features import LineExtractionConfig, extract_features, range_sigma

#: The Intel log, relative to the project root.
INTEL = Path(__file__).resolve().parents[1] / ".." / "shared" / "datasets" / "intel" / "intel_gfs.json"
#: Scans timed per figure.
SCANS = 5
#: Calls per scan and repeat.
CALLS = 10
#: FastSLAM's target, 100 particles at 10 scans a second: the time of one scan for everything [ms].
FASTSLAM_BUDGET_MS = 100.0


def simulated_scans(n: int = SCANS) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` noisy UTM-30LX scans ``(ranges, angles)`` of ``lab_room`` at reset."""
    import gymnasium

    import uav_envs  # noqa: F401  (registers the environments)
    from baselines.agents.envinfo import laser_geometry

    env = gymnasium.make("uav_envs/QuadWaypoints-v0", noise=True, floor_plan="lab_room")
    try:
        angles = laser_geometry(env).angles
        scans = []
        for seed in range(n):
            obs, _ = env.reset(seed=seed)
            scans.append((np.asarray(obs["laser"], dtype=np.float64), angles))
    finally:
        env.close()
    return scans


def intel_scans(n: int = SCANS) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` Intel scans spread over the log, or none if the log is absent."""
    if not INTEL.is_file():
        return []
    data = json.loads(INTEL.read_text())["map"]
    keys = sorted(data, key=float)
    angles = np.radians(np.arange(-90.0, 90.0, 1.0))
    step = max(len(keys) // n, 1)
    return [(np.asarray(data[k]["range"], dtype=np.float64), angles) for k in keys[::step][:n]]


def _median_ms(calls: list[Callable[[], object]], repeats: int) -> tuple[float, float]:
    """Median (wall, thread CPU) time of one call [ms] over the calls and repeats."""
    wall: list[float] = []
    cpu: list[float] = []
    for call in calls:
        call()  # warm-up
    for _ in range(repeats):
        for call in calls:
            t0, c0 = time.perf_counter(), time.thread_time()
            for _ in range(CALLS):
                call()
            wall.append((time.perf_counter() - t0) / CALLS)
            cpu.append((time.thread_time() - c0) / CALLS)
    return 1e3 * statistics.median(wall), 1e3 * statistics.median(cpu)


def extract_ms(
    scans: list[tuple[np.ndarray, np.ndarray]], repeats: int, config: LineExtractionConfig, accuracy: float
) -> tuple[float, float]:
    """Median (wall, thread CPU) time of one :func:`extract_features` call over scans and repeats [ms]."""
    prepared = [(r, a, range_sigma(np.where(r > 0, r, 1.0), accuracy)) for r, a in scans]
    return _median_ms([partial(extract_features, r, a, s, config) for r, a, s in prepared], repeats)


def kdtree_ms(scans: list[tuple[np.ndarray, np.ndarray]], repeats: int) -> tuple[float, float]:
    """Median time of one ``cKDTree`` build over a scan's points and a query of them all [ms]."""
    points = []
    for r, a in scans:
        ok = r > 0
        points.append(np.column_stack([r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])]))

    def call(p: np.ndarray) -> object:
        return cKDTree(p).query(p + 0.01)

    return _median_ms([partial(call, p) for p in points], repeats)


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median extraction times [ms] for a simulated 1081-beam and a real 180-beam scan, and the reference."""
    sim = simulated_scans()
    ref_wall, ref_cpu = kdtree_ms(sim, repeats)
    wall, cpu = extract_ms(sim, repeats, LineExtractionConfig(max_range=30.0), 0.01)
    out = {
        "features_utm30lx_1081_ms": wall,
        "features_utm30lx_1081_cpu_ms": cpu,
        "features_ref_kdtree_1081_ms": ref_wall,
        "features_ref_kdtree_1081_cpu_ms": ref_cpu,
        "features_utm30lx_1081_per_kdtree": cpu / ref_cpu,
    }
    intel = intel_scans()
    if intel:
        wall, cpu = extract_ms(intel, repeats, LineExtractionConfig(max_range=80.0), 0.01)
        out["features_intel_180_ms"] = wall
        out["features_intel_180_cpu_ms"] = cpu
        out["features_intel_180_per_kdtree"] = cpu / ref_cpu
    out["features_fastslam_budget_ms"] = FASTSLAM_BUDGET_MS
    return out


if __name__ == "__main__":
    for key, value in benchmarks().items():
        unit = "ms" if key.endswith("_ms") else ""
        print(f"{key:<34} {value:8.3f} {unit}".rstrip())
