"""Cost of the SLAM baselines (thesis chapter 8).

- ``ekf_update_{10,50,200}lm_ms`` / ``ukf_update_{...}lm_ms``: one predict plus one update with
  five known-association observations, on a state of 10, 50 and 200 point landmarks (the EKF's
  cost grows with the square of the state, the UKF's with its cube: section 8.2.4);
- ``jcbb_ekf_200lm_ms``: the JCBB association of five observations against 200 landmarks;
- ``fastslam_100p_intel_ms`` / ``_mean_ms``: one FastSLAM update with 100 particles on a scan of
  the real Intel log (180 beams, the odometry fused with the features as in
  ``python -m baselines.slam``), median and mean over the log's first 300 scans; the feature
  extraction of the same scans is timed in the same run as ``features_intel_ms``, the reference
  against the machine's load (``fastslam_100p_intel_over_features``: the ratio of the means);
  ``fastslam_100p_intel_scans_per_s`` is the rate with the features included, next to the target
  ``fastslam_target_scans_per_s`` (10); absent when ``../shared/datasets`` is not there;
- ``fastslam_100p_lab1081_ms`` / ``_mean_ms``: the same on 1081-beam scans (UTM-30LX, 270 deg)
  of a simulated flight round ``lab_room``'s ``rectangle`` waypoints (:func:`simulated_flight`:
  the plan's solids ray-cast at the scan height, the data sheet's range noise, 6 cm a scan, 300
  scans, most of one lap), with the command line's default proposal (``--prior icp``: the prior
  as the proposal mean, 0.005 rad and 0.01 m of noise a scan) and, as the prior, the true
  increments with noise of ICP's size; ``features_lab1081_ms`` (median extraction of the same
  scans, same run), ``fastslam_100p_lab1081_scans_per_s`` (features included, from the means),
  ``fastslam_100p_lab1081_over_features`` and ``fastslam_100p_lab1081_ate_m`` (RMS position
  error of the best particle's path against the truth, a check that the filter tracked, beside
  the dead-reckoned prior's, ``odometry_lab1081_ate_m``). The first feature extraction of each
  log is made untimed before the others (the numba kernels compile or load on their first call).

Run on its own with ``python -m bench.slam_bench`` or with the others through ``uav-bench``.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from baselines.slam.ekf import EkfSlam, SlamNoise, UkfSlam
from baselines.slam.geometry import to_robot_frame

if TYPE_CHECKING:
    from baselines.datasets import LaserLog

#: The Intel log, relative to the project root (see ``../shared/datasets/README.md``).
INTEL = Path(__file__).resolve().parents[1].parent / "shared" / "datasets" / "intel" / "intel_gfs.json"


def _filled(cls: type[EkfSlam], n: int) -> tuple[EkfSlam, np.ndarray]:
    rng = np.random.default_rng(0)
    lm = rng.uniform(-20.0, 20.0, (n, 2))
    filt = cls(noise=SlamNoise(), association="known")
    filt.update(lm, labels=list(range(n)))
    return filt, lm


def filter_update_ms(cls: type[EkfSlam], n: int, repeats: int) -> float:
    """Median time of one predict + update (5 observations) with ``n`` landmarks [ms]."""
    filt, lm = _filled(cls, n)
    times = []
    for k in range(max(repeats, 3)):
        ids = [(k + j) % n for j in range(5)]
        z = to_robot_frame(filt.pose, lm[ids])
        t0 = time.perf_counter()
        filt.predict([0.1, 0.0, 0.01])
        filt.update(z, labels=ids)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def jcbb_ms(n: int, repeats: int) -> float:
    """Median time of one JCBB association of 5 observations against ``n`` landmarks [ms]."""
    filt, lm = _filled(EkfSlam, n)
    filt.association = "jcbb"
    filt.predict([0.1, 0.0, 0.01])
    z = to_robot_frame(filt.pose, lm[:5])
    times = []
    for _ in range(max(repeats, 3)):
        t0 = time.perf_counter()
        filt.associate(z)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def fastslam_intel(particles: int, scans: int = 300) -> dict[str, float] | None:
    """FastSLAM on the first ``scans`` Intel scans, with the feature extraction as the reference.

    Returns:
        ``fastslam_{M}p_intel_ms`` (median update), ``fastslam_{M}p_intel_mean_ms`` (mean update:
        the maps grow along the log), ``features_intel_ms`` (median feature extraction of the
        same scans, in the same run: the reference against the machine's load),
        ``fastslam_{M}p_intel_scans_per_s`` (scans a second, features included, from the means)
        and ``fastslam_{M}p_intel_over_features`` (mean update over mean extraction); ``None`` when
        the log is not there.
    """
    if not INTEL.exists():
        return None
    from baselines.datasets import read_log
    from baselines.slam.fastslam import FastSlam, FastSlamConfig
    from baselines.slam.pipeline import odometry_increments, scan_features

    log = read_log(INTEL).head(scans)
    # One untimed extraction first: the numba kernels compile (or load) on their first call.
    scan_features(log.ranges[0], log.angles, log.max_range)
    feat_t, frames = [], []
    for k in range(len(log)):
        t0 = time.perf_counter()
        frames.append(scan_features(log.ranges[k], log.angles, log.max_range))
        feat_t.append(time.perf_counter() - t0)
    assert log.odometry is not None
    odo = odometry_increments(log.odometry)
    slam = FastSlam(FastSlamConfig(particles=particles, motion="fused", alpha=(0.0, 0.015, 0.0, 0.035)))
    times = []
    for k, frame in enumerate(frames):
        t0 = time.perf_counter()
        slam.update(frame, None if k == 0 else odo[k - 1])
        times.append(time.perf_counter() - t0)
    mean_slam, mean_feat = statistics.fmean(times), statistics.fmean(feat_t)
    tag = f"fastslam_{particles}p_intel"
    return {
        f"{tag}_ms": 1e3 * statistics.median(times),
        f"{tag}_mean_ms": 1e3 * mean_slam,
        "features_intel_ms": 1e3 * statistics.median(feat_t),
        f"{tag}_scans_per_s": 1.0 / (mean_slam + mean_feat),
        f"{tag}_over_features": mean_slam / mean_feat,
    }


def simulated_flight(
    scans: int = 300, step: float = 0.06, seed: int = 0, odometry_std: tuple[float, float] = (0.01, 0.005)
) -> LaserLog:
    """A 1081-beam flight round ``lab_room``'s ``rectangle`` waypoints, as a :class:`LaserLog`.

    The route is followed at ``step`` metres a scan (10 Hz), facing the route point 0.5 m ahead
    (smooth turns at the corners), at the waypoints' height; each scan is the plan's solids
    ray-cast by Embree (:class:`uav_envs.world.raycast.EmbreeCaster`) at the UTM-30LX's beam
    angles, plus its data sheet's range noise, quantised to 1 mm, no return as ``max_range``.

    Args:
        scans: Number of scans.
        step: Distance between scans [m].
        seed: Seed of the range and odometry noise.
        odometry_std: ``(sigma_xy [m], sigma_theta [rad])`` per scan of the noisy increments that
            make the log's ``odometry`` (ICP's size on the real logs).

    Returns:
        The log, with ``reference`` the true poses ``(scans, 3)`` [m, m, rad].
    """
    from baselines.datasets import LaserLog
    from baselines.slam.geometry import compose, relative
    from uav_envs.maps import load_floor_plan
    from uav_envs.sensors.laser import LASER_PRESETS
    from uav_envs.world.raycast import EmbreeCaster

    rng = np.random.default_rng(seed)
    plan = load_floor_plan("lab_room")
    route = np.asarray(plan.waypoints["rectangle"], dtype=np.float64)
    height = float(route[0, 2])
    seg = np.diff(route[:, :2], axis=0)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(seg, axis=1))])

    def at(s: np.ndarray) -> np.ndarray:
        s = np.mod(s, cum[-1])
        return np.column_stack([np.interp(s, cum, route[:, 0]), np.interp(s, cum, route[:, 1])])

    dist = step * np.arange(scans)
    pos, ahead = at(dist), at(dist + 0.5)
    yaw = np.unwrap(np.arctan2(ahead[:, 1] - pos[:, 1], ahead[:, 0] - pos[:, 0]))
    truth = np.column_stack([pos, yaw])
    spec = LASER_PRESETS["UTM-30LX"]
    angles = spec.angles()
    caster = EmbreeCaster(plan.solids)
    ranges = np.empty((scans, len(angles)))
    for k, (x, y, th) in enumerate(truth):
        dirs = np.column_stack([np.cos(th + angles), np.sin(th + angles), np.zeros(len(angles))])
        r = caster.cast(np.array([x, y, -height]), dirs, spec.max_range)
        hit = np.isfinite(r) & (r >= spec.min_range)
        noisy = np.round(r + spec.noise_sigma(np.where(hit, r, 0.0)) * rng.standard_normal(len(r)), 3)
        ranges[k] = np.where(hit, np.clip(noisy, spec.min_range, spec.max_range), spec.max_range)
    inc = relative(truth[:-1], truth[1:])
    inc[:, :2] += rng.normal(0.0, odometry_std[0], (scans - 1, 2))
    inc[:, 2] += rng.normal(0.0, odometry_std[1], scans - 1)
    odo = [truth[0]]
    for u in inc:
        odo.append(np.asarray(compose(odo[-1], u), dtype=np.float64))
    stamps = 0.1 * np.arange(scans, dtype=np.float64)
    return LaserLog(
        "lab_room (simulated)", stamps, ranges, angles, spec.max_range * 0.999, np.array(odo), truth
    )


def fastslam_simulated(particles: int, scans: int = 300) -> dict[str, float]:
    """FastSLAM on the 1081-beam :func:`simulated_flight`, the feature extraction as the reference.

    Returns:
        ``fastslam_{M}p_lab1081_ms`` (median update), ``_mean_ms``, ``features_lab1081_ms`` (median
        extraction of the same scans, same run), ``_scans_per_s`` (features included, from the
        means), ``_over_features`` (mean update over mean extraction), ``_ate_m`` (RMS position
        error against the truth, in the first scan's frame) [m] and ``odometry_lab1081_ate_m``
        (the same of the noisy prior dead-reckoned, the figure the filter should come under) [m].
    """
    from baselines.slam.__main__ import ICP_STD, PROPOSAL_ICP
    from baselines.slam.fastslam import FastSlam, FastSlamConfig
    from baselines.slam.geometry import relative
    from baselines.slam.pipeline import odometry_increments, scan_features

    log = simulated_flight(scans)
    assert log.odometry is not None and log.reference is not None
    scan_features(log.ranges[0], log.angles, log.max_range)  # untimed: the kernels' first call
    feat_t, frames = [], []
    for k in range(len(log)):
        t0 = time.perf_counter()
        frames.append(scan_features(log.ranges[k], log.angles, log.max_range))
        feat_t.append(time.perf_counter() - t0)
    odo = odometry_increments(log.odometry)
    config = FastSlamConfig(
        particles=particles, motion="odometry", alpha=PROPOSAL_ICP["odometry"], odometry_std=ICP_STD
    )
    slam = FastSlam(config)
    times = []
    for k, frame in enumerate(frames):
        t0 = time.perf_counter()
        slam.update(frame, None if k == 0 else odo[k - 1])
        times.append(time.perf_counter() - t0)
    est = slam.trajectory()
    truth = relative(log.reference[0], log.reference)
    ate = float(np.sqrt(np.mean(np.sum((est[:, :2] - truth[:, :2]) ** 2, axis=1))))
    dead = relative(log.odometry[0], log.odometry)
    dead_ate = float(np.sqrt(np.mean(np.sum((dead[:, :2] - truth[:, :2]) ** 2, axis=1))))
    mean_slam, mean_feat = statistics.fmean(times), statistics.fmean(feat_t)
    tag = f"fastslam_{particles}p_lab1081"
    return {
        f"{tag}_ms": 1e3 * statistics.median(times),
        f"{tag}_mean_ms": 1e3 * mean_slam,
        "features_lab1081_ms": 1e3 * statistics.median(feat_t),
        f"{tag}_scans_per_s": 1.0 / (mean_slam + mean_feat),
        f"{tag}_over_features": mean_slam / mean_feat,
        f"{tag}_ate_m": ate,
        "odometry_lab1081_ate_m": dead_ate,
    }


#: The issue's target: 100 particles at 10 scans a second or faster on one core (180 beams).
TARGET_SCANS_PER_S = 10.0


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median costs [ms] of the SLAM filters, JCBB and FastSLAM (see the module docstring)."""
    out: dict[str, float] = {}
    for n in (10, 50, 200):
        out[f"ekf_update_{n}lm_ms"] = filter_update_ms(EkfSlam, n, repeats)
    for n in (10, 50, 200):
        out[f"ukf_update_{n}lm_ms"] = filter_update_ms(UkfSlam, n, repeats)
    out["jcbb_ekf_200lm_ms"] = jcbb_ms(200, repeats)
    found = fastslam_intel(100)
    if found is not None:
        out.update(found)
        out["fastslam_target_scans_per_s"] = TARGET_SCANS_PER_S
    out.update(fastslam_simulated(100))
    return out


if __name__ == "__main__":
    for key, value in benchmarks().items():
        unit = "ms" if key.endswith("_ms") else ""
        print(f"{key:<34} {value:10.3f} {unit}".rstrip())
