"""Cost of extracting the laser line and corner features of one scan (thesis section 8.3.2).

``features_utm30lx_1081_ms``: :func:`baselines.features.extract_features` on noisy 1081-beam
UTM-30LX scans of the ``lab_room`` plan (walls, a door, windows, furniture), taken from
``QuadWaypoints-v0`` at reset for a few seeds. ``features_intel_180_ms``: the same on 180-beam
scans of the Intel Research Lab log (skipped when ``../shared/datasets`` is absent). Each figure
is the median over the scans and repeats of one call. The known-map localization of section 9.2
has about 1 ms per scan for everything.

Run on its own with ``python -m bench.features_bench`` or with the others through ``uav-bench``.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

import numpy as np

from baselines.features import LineExtractionConfig, extract_features, range_sigma

#: The Intel log, relative to the project root.
INTEL = Path(__file__).resolve().parents[1] / ".." / "shared" / "datasets" / "intel" / "intel_gfs.json"
#: Scans timed per figure.
SCANS = 5
#: Calls per scan and repeat.
CALLS = 10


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


def extract_ms(
    scans: list[tuple[np.ndarray, np.ndarray]], repeats: int, config: LineExtractionConfig, accuracy: float
) -> float:
    """Median time of one :func:`extract_features` call over scans and repeats [ms]."""
    times: list[float] = []
    prepared = [(r, a, range_sigma(np.where(r > 0, r, 1.0), accuracy)) for r, a in scans]
    for r, a, s in prepared:
        extract_features(r, a, s, config)  # warm-up
    for _ in range(repeats):
        for r, a, s in prepared:
            t0 = time.perf_counter()
            for _ in range(CALLS):
                extract_features(r, a, s, config)
            times.append((time.perf_counter() - t0) / CALLS)
    return 1e3 * statistics.median(times)


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median extraction times [ms] for a simulated 1081-beam and a real 180-beam scan."""
    out = {
        "features_utm30lx_1081_ms": extract_ms(
            simulated_scans(), repeats, LineExtractionConfig(max_range=30.0), 0.01
        )
    }
    intel = intel_scans()
    if intel:
        out["features_intel_180_ms"] = extract_ms(intel, repeats, LineExtractionConfig(max_range=80.0), 0.01)
    return out


if __name__ == "__main__":
    for key, value in benchmarks().items():
        print(f"{key:<28} {value:8.3f} ms")
