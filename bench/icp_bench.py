"""Cost of one ICP registration (thesis 6.2) on a simulated-style and on a real scan.

- ``icp_1081_beams_ms``: a 1081-beam, 270-degree scan (the UTM-30LX of the simulated laser) of a
  synthetic room, registered to the scan 12 cm and 2 degrees away;
- ``icp_180_beams_real_ms``: consecutive 180-beam scans of the Intel Research Lab log with the
  odometry increment as the guess (skipped when ``../shared/datasets`` is absent);
- ``icp_*_p2p_ms``: the same with the point-to-point error (6.33);
- ``icp_naive_*_ms``: a plain point-to-point loop on the same scans (:func:`naive_icp`: tree, query
  and SVD, up to 40 iterations, no rejection), the cost the options above are measured against;
- ``small_gicp_*_ms``: the same scans registered by ``small_gicp`` (its point-to-point ICP in
  C++; its point-to-plane error needs 3-D normals, which a flat scan does not have), a reference
  for speed, when it is installed (``pip install small_gicp``; a benchmark-only package, not a
  project dependency), with ``small_gicp_1081_beams_err_mm`` its translation error against the
  truth next to ``icp_1081_beams_err_mm``;
- ``icp_*_ratio_small_gicp`` and ``icp_*_ratio_naive``: the point-to-line figure over the two
  references measured in the same run, so that a loaded machine can still judge the targets;
  ``icp_*_target_ms`` and ``icp_*_target_ratio_small_gicp`` are the targets (5 ms for 1081 beams and
  2 ms for 180, on an idle core; as ratios, over the 10.7 ms and 1.34 ms that small_gicp took in the
  run on an idle machine where the figures that set them were taken).

Each figure is the median over repeats of the processor time of one call, the reference's tree and
normals included: in an odometry run each scan is registered and then made the next reference.
Run on its own with ``python -m bench.icp_bench`` or with the others through ``uav-bench``.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from baselines.odometry.icp import IcpConfig, align, make_reference, relative, rotation_2d

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "datasets" / "intel" / "intel_gfs.json"
#: Scan pairs of the Intel log timed per repeat.
REAL_PAIRS = 20
#: Targets on an idle core [ms] (issue 10), and as ratios over small_gicp on the same scans (the
#: 10.7 ms and 1.34 ms it took in the idle-machine run of the first figures).
TARGET_MS = {"icp_1081_beams": 5.0, "icp_180_beams_real": 2.0}
TARGET_RATIO_SMALL_GICP = {"icp_1081_beams": 5.0 / 10.7, "icp_180_beams_real": 2.0 / 1.34}
ROOM = [
    (-3.0, -2.5, 5.0, -2.5), (5.0, -2.5, 5.0, 3.5), (5.0, 3.5, -3.0, 3.5), (-3.0, 3.5, -3.0, -2.5),
    (1.5, 0.8, 2.1, 0.8), (2.1, 0.8, 2.1, 1.4), (2.1, 1.4, 1.5, 1.4), (1.5, 1.4, 1.5, 0.8),
    (-2.0, -1.0, -1.2, -2.2),
]  # fmt: skip


def room_scan(pose: tuple[float, float, float], beams: int = 1081) -> np.ndarray:
    """Points ``(k, 2)`` [m] of a 270-degree scan of :data:`ROOM` from ``pose`` (rays against segments)."""
    fov = math.radians(270.0)
    angles = -fov / 2 + np.arange(beams) * fov / (beams - 1)
    d = np.stack([np.cos(angles + pose[2]), np.sin(angles + pose[2])], axis=1)
    seg = np.asarray(ROOM)
    a, e = seg[:, :2], seg[:, 2:] - seg[:, :2]
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    ao = a[None] - np.array(pose[:2])
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (ao[..., 0] * e[None, :, 1] - ao[..., 1] * e[None, :, 0]) / den
        u = (ao[..., 0] * d[:, None, 1] - ao[..., 1] * d[:, None, 0]) / den
    r = np.where((np.abs(den) > 1e-12) & (s > 0) & (u >= 0) & (u <= 1), s, np.inf).min(axis=1)
    ok = np.isfinite(r)
    return np.column_stack([r[ok] * np.cos(angles[ok]), r[ok] * np.sin(angles[ok])])


def _median_ms(call: Callable[[], object], repeats: int) -> float:
    call()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        call()
        times.append(time.process_time() - t0)
    return 1e3 * statistics.median(times)


def _small_gicp(src: np.ndarray, dst: np.ndarray, guess: np.ndarray) -> np.ndarray | None:
    """``(dx, dy, dtheta)`` of ``src`` in ``dst``'s frame by small_gicp, or ``None`` if not installed."""
    try:
        import small_gicp
    except ImportError:
        return None
    init = np.eye(4)
    init[:2, :2] = rotation_2d(float(guess[2]))
    init[:2, 3] = guess[:2]
    pad = np.zeros((len(src), 1))
    res = small_gicp.align(
        np.hstack([dst, np.zeros((len(dst), 1))]),
        np.hstack([src, pad]),
        init_T_target_source=init,
        registration_type="ICP",  # point-to-point: plane normals of a flat (z = 0) cloud are vertical
        downsampling_resolution=0.02,
        max_correspondence_distance=1.0,
        num_threads=1,
    )
    t = res.T_target_source
    return np.array([t[0, 3], t[1, 3], math.atan2(t[1, 0], t[0, 0])])


def naive_icp(
    reference: np.ndarray, points: np.ndarray, guess: np.ndarray, iterations: int = 40
) -> np.ndarray:
    """The plain loop for comparison: tree per call, point-to-point SVD, no rejection or weights."""
    from scipy.spatial import cKDTree

    tree = cKDTree(reference)
    r, t = rotation_2d(float(guess[2])), np.asarray(guess[:2], dtype=np.float64)
    for _ in range(iterations):
        moved = points @ r.T + t
        _, j = tree.query(moved)
        q = reference[j]
        pm, qm = moved.mean(0), q.mean(0)
        u, _, vt = np.linalg.svd((moved - pm).T @ (q - qm))
        dr = vt.T @ np.diag([1.0, np.linalg.det(vt.T @ u.T)]) @ u.T
        dt = qm - dr @ pm
        r, t = dr @ r, dr @ t + dt
        if np.hypot(*dt) < 1e-6:
            break
    return np.array([t[0], t[1], math.atan2(r[1, 0], r[0, 0])])


def _icp_call(pair: tuple[np.ndarray, np.ndarray, np.ndarray], cfg: IcpConfig) -> Callable[[], object]:
    return lambda: align(make_reference(pair[0], cfg), pair[1], pair[2], cfg)


def _naive_call(pair: tuple[np.ndarray, np.ndarray, np.ndarray]) -> Callable[[], object]:
    return lambda: naive_icp(pair[0], pair[1], pair[2])


def _gicp_call(pair: tuple[np.ndarray, np.ndarray, np.ndarray]) -> Callable[[], object]:
    return lambda: _small_gicp(pair[1], pair[0], pair[2])


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median ICP times [ms] and translation errors [mm] (see the module docstring)."""
    out: dict[str, float] = {}
    pose_a = (0.3, -0.2, 0.1)
    inc = np.array([0.12, -0.03, math.radians(2.0)])
    c, s = math.cos(pose_a[2]), math.sin(pose_a[2])
    pose_b = (pose_a[0] + c * inc[0] - s * inc[1], pose_a[1] + s * inc[0] + c * inc[1], pose_a[2] + inc[2])
    a, b = room_scan(pose_a), room_scan(pose_b)
    zero = np.zeros(3)
    for name, cfg in (
        ("icp_1081_beams", IcpConfig()),
        ("icp_1081_beams_p2p", IcpConfig(error="point_to_point")),
    ):
        out[f"{name}_ms"] = _median_ms(_icp_call((a, b, zero), cfg), repeats)
        est = align(make_reference(a, cfg), b, zero, cfg).increment
        out[f"{name}_err_mm"] = 1e3 * float(np.hypot(*(est[:2] - inc[:2])))
    out["icp_naive_1081_beams_ms"] = _median_ms(_naive_call((a, b, zero)), repeats)
    if _small_gicp(b, a, zero) is not None:
        out["small_gicp_1081_beams_ms"] = _median_ms(lambda: _small_gicp(b, a, zero), repeats)
        ref_est = _small_gicp(b, a, zero)
        assert ref_est is not None
        out["small_gicp_1081_beams_err_mm"] = 1e3 * float(np.hypot(*(ref_est[:2] - inc[:2])))
    if DATA.is_file():
        from baselines.datasets import read_log

        log = read_log(DATA)
        assert log.odometry is not None
        pairs = [
            (log.points(i), log.points(i + 1), relative(log.odometry[i], log.odometry[i + 1]))
            for i in range(100, 100 + REAL_PAIRS)
        ]
        for name, cfg in (
            ("icp_180_beams_real", IcpConfig()),
            ("icp_180_beams_real_p2p", IcpConfig(error="point_to_point")),
        ):
            per = [_median_ms(_icp_call(p, cfg), repeats) for p in pairs]
            out[f"{name}_ms"] = statistics.median(per)
        per = [_median_ms(_naive_call(p), repeats) for p in pairs]
        out["icp_naive_180_beams_real_ms"] = statistics.median(per)
        if _small_gicp(pairs[0][1], pairs[0][0], pairs[0][2]) is not None:
            per = [_median_ms(_gicp_call(p), repeats) for p in pairs]
            out["small_gicp_180_beams_real_ms"] = statistics.median(per)
    for name, suffix in (("icp_1081_beams", "1081_beams"), ("icp_180_beams_real", "180_beams_real")):
        if f"{name}_ms" not in out:
            continue
        out[f"{name}_target_ms"] = TARGET_MS[name]
        if f"small_gicp_{suffix}_ms" in out:
            out[f"{name}_ratio_small_gicp"] = out[f"{name}_ms"] / out[f"small_gicp_{suffix}_ms"]
            out[f"{name}_target_ratio_small_gicp"] = TARGET_RATIO_SMALL_GICP[name]
        out[f"{name}_ratio_naive"] = out[f"{name}_ms"] / out[f"icp_naive_{suffix}_ms"]
    return out


if __name__ == "__main__":
    for key, value in benchmarks().items():
        unit = "ms" if key.endswith("_ms") else "mm" if key.endswith("_mm") else ""
        print(f"{key:<40} {value:8.3f} {unit}")
