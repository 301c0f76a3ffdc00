"""Cost of the visual odometry and the Kalman filter of thesis section 6.1, per frame or step.

* ``vo_flow_320x240_ms``: :class:`~baselines.odometry.optical_flow.OpticalFlowTracker` on one new
  320 x 240 frame (feature detection in it, Lucas-Kanade forward and back from the previous one);
* ``vo_method2_ms``: :class:`~baselines.odometry.visual.DownwardVisualOdometry` on those matches
  (RANSAC homography and (6.21));
* ``vo_flow_method2_320x240_ms``: both, the downward camera's whole work per frame (the thesis
  ran it at 10 Hz on a fit-PC2), with the tracker's default settings (detection in every frame);
  target :data:`FLOW_METHOD2_TARGET_MS` on an idle core;
* ``vo_flow_method2_tracked_320x240_ms`` and ``vo_flow_method2_fast_320x240_ms``: the same with
  :data:`~baselines.odometry.optical_flow.TRACKED_FLOW` (survivors tracked on, detection only when
  few remain) and :data:`~baselines.odometry.optical_flow.FAST_FLOW` (also fewer features, a
  smaller window and fewer iterations);
* ``vo_reference_320x240_ms``: the same frames through plain OpenCV calls as the tracker first
  did them, the reference measured in the same run: ``goodFeaturesToTrack`` (150 corners) in every
  frame, ``calcOpticalFlowPyrLK`` (11 px window, 3 levels, 20 iterations) forward and back, and
  method 2; ``vo_flow_method2*_ratio`` are the tracker's figures over it, against the target ratio
  :data:`FLOW_METHOD2_TARGET_RATIO` (5 ms against the 16.6 ms this reference took on the machine
  the 5 ms target was set on), so that a loaded machine can still judge the target; both targets
  are printed with the figures (``vo_flow_method2_target_ms``, ``vo_flow_method2_target_ratio``);
* ``vo_method1_ms``: :class:`~baselines.odometry.visual.ForwardVisualOdometry` on 150 synthetic
  matches and a 683-beam scan (depth association, null space (6.16), scale (6.17));
* ``kf_predict_update_ms``: one :class:`~baselines.estimation.kalman.NedKalmanFilter` predict
  with a height and a horizontal velocity update (the 50 Hz loop with every sensor due).

The downward frames (twelve, cycled) are a random floor texture warped into the simulator's
downward camera at 1.5 m, moving at 0.5 m/s with a slight turn; no renderer is involved. Times
are processor time on one thread (OpenCV is set to one thread while timing), so that other
processes on a shared machine count less.

Run on its own with ``python -m bench.vo_bench`` or with the others through ``uav-bench``.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable

import cv2
import numpy as np

from baselines.estimation.kalman import NedKalmanFilter
from baselines.odometry.optical_flow import (
    FAST_FLOW,
    TRACKED_FLOW,
    FlowMatches,
    OpticalFlowConfig,
    OpticalFlowTracker,
)
from baselines.odometry.visual import CameraGeometry, DownwardVisualOdometry, ForwardVisualOdometry
from uav_envs.frames import euler_to_rotation

#: Calls in each timed repeat (their mean is one repeat's figure).
CALLS_PER_REPEAT = 10

#: Frame interval of the camera [s] (10 Hz).
DT = 0.1
#: Optical flow + method 2 per 320 x 240 frame on an idle core [ms] (issue target).
FLOW_METHOD2_TARGET_MS = 5.0
#: The same target over the plain OpenCV reference (5 ms / 16.6 ms).
FLOW_METHOD2_TARGET_RATIO = 5.0 / 16.6
#: Frames of the cycled downward sequence.
FRAMES = 12


def median_ms(fn: Callable[[], object], repeats: int, calls: int = CALLS_PER_REPEAT) -> float:
    """Median over ``repeats`` of the mean processor time of ``calls`` calls [ms], OpenCV on one thread."""
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        fn()
        times: list[float] = []
        for _ in range(repeats):
            t0 = time.process_time()
            for _ in range(calls):
                fn()
            times.append((time.process_time() - t0) / calls)
    finally:
        cv2.setNumThreads(threads)
    return 1e3 * statistics.median(times)


def floor_frames(
    n: int = 2, seed: int = 0
) -> tuple[list[np.ndarray], list[tuple[float, float, float]], float]:
    """Downward-camera frames of a textured floor along a short straight flight.

    Returns:
        The frames (``uint8``, 240 x 320), their attitudes and the height [m].
    """
    cam = CameraGeometry.named("down")
    size, scale, origin = 1400, 400.0, -1.75
    rng = np.random.default_rng(seed)
    noise = rng.uniform(0.0, 255.0, (size, size)).astype(np.float32)
    tex = np.zeros_like(noise)
    for s in (3.0, 6.0, 12.0):
        tex += s * cv2.GaussianBlur(noise, (0, 0), s)
    texture = cv2.normalize(tex, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    corners = np.array([[0, 0], [size - 1, 0], [size - 1, size - 1], [0, size - 1]], float)
    floor = np.column_stack([origin + corners[:, 1] / scale, origin + corners[:, 0] / scale, np.zeros(4)])
    height = 1.5
    frames, eulers = [], []
    for k in range(n):
        euler = (0.02, -0.03 + 0.01 * k, 0.3 + 0.02 * k)
        r_nb = euler_to_rotation(*euler)
        centre = np.array([0.05 * k, -0.02 * k, -height]) + r_nb @ cam.offset
        pc = (floor - centre) @ (r_nb @ cam.rotation)
        uvw = pc @ cam.K.T
        g = cv2.getPerspectiveTransform(
            corners.astype(np.float32), (uvw[:, :2] / uvw[:, 2:]).astype(np.float32)
        )
        frames.append(cv2.warpPerspective(texture, g, (cam.width, cam.height), flags=cv2.INTER_LINEAR))
        eulers.append(euler)
    return frames, eulers, height


def reference_flow(prev: np.ndarray, cur: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The plain OpenCV pipeline the tracker is measured against: detect in ``prev``, LK forward and back.

    Returns:
        The kept points in ``prev`` and ``cur`` [px], each ``(n, 2)``.
    """
    pts = cv2.goodFeaturesToTrack(prev, maxCorners=150, qualityLevel=0.01, minDistance=8.0, blockSize=5)
    kw = {
        "winSize": (11, 11),
        "maxLevel": 3,
        "criteria": (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 20, 0.01),
    }
    nxt, st, _ = cv2.calcOpticalFlowPyrLK(prev, cur, pts, None, **kw)  # type: ignore[call-overload]
    back, st_b, _ = cv2.calcOpticalFlowPyrLK(cur, prev, nxt, None, **kw)  # type: ignore[call-overload]
    a, b = pts.reshape(-1, 2), nxt.reshape(-1, 2)
    keep = (st.ravel() == 1) & (st_b.ravel() == 1) & (np.linalg.norm(back.reshape(-1, 2) - a, axis=1) < 0.5)
    return a[keep].astype(np.float64), b[keep].astype(np.float64)


def downward_ms(repeats: int) -> dict[str, float]:
    """Medians of the optical flow, method 2, both, and the plain OpenCV reference, per frame [ms]."""
    frames, eulers, height = floor_frames(FRAMES)
    vo = DownwardVisualOdometry()

    def flow_calls(config: OpticalFlowConfig | None) -> tuple[Callable[[], object], Callable[[], object]]:
        tracker = OpticalFlowTracker(config)
        count = [0]

        def flow() -> FlowMatches | None:
            count[0] += 1
            k = count[0] % FRAMES
            if k == 0:  # back to the start of the flight: a new sequence
                tracker.reset()
            return tracker.track(frames[k], count[0] * DT)

        def both() -> object:
            m = flow()
            if m is None:
                return None
            k = count[0] % FRAMES
            return vo.estimate(m.prev, m.cur, eulers[k - 1], eulers[k], height, m.dt)

        return flow, both

    matches = OpticalFlowTracker().match(frames[0], frames[1], 0.0, DT)

    def method2() -> object:
        return vo.estimate(matches.prev, matches.cur, eulers[0], eulers[1], height, DT)

    ref_count = [0]

    def reference() -> object:
        ref_count[0] += 1
        k = ref_count[0] % (FRAMES - 1) + 1
        a, b = reference_flow(frames[k - 1], frames[k])
        return vo.estimate(a, b, eulers[k - 1], eulers[k], height, DT)

    flow, both = flow_calls(None)
    _, tracked = flow_calls(TRACKED_FLOW)
    _, fast = flow_calls(FAST_FLOW)
    out = {
        "vo_flow_320x240_ms": median_ms(flow, repeats),
        "vo_method2_ms": median_ms(method2, repeats),
        "vo_flow_method2_320x240_ms": median_ms(both, repeats),
        "vo_flow_method2_tracked_320x240_ms": median_ms(tracked, repeats),
        "vo_flow_method2_fast_320x240_ms": median_ms(fast, repeats),
        "vo_reference_320x240_ms": median_ms(reference, repeats),
    }
    for name in ("", "_tracked", "_fast"):
        out[f"vo_flow_method2{name}_ratio"] = (
            out[f"vo_flow_method2{name}_320x240_ms"] / out["vo_reference_320x240_ms"]
        )
    out["vo_flow_method2_target_ms"] = FLOW_METHOD2_TARGET_MS
    out["vo_flow_method2_target_ratio"] = FLOW_METHOD2_TARGET_RATIO
    return out


def forward_ms(repeats: int, n_features: int = 150, n_beams: int = 683) -> float:
    """Median of method 1 on synthetic matches and a full URG-04LX scan [ms]."""
    cam = CameraGeometry.named("forward")
    rng = np.random.default_rng(1)
    pts = np.column_stack(
        [
            rng.uniform(2.0, 6.0, n_features),
            rng.uniform(-2.0, 2.0, n_features),
            rng.uniform(-1.2, 1.2, n_features),
        ]
    )
    e1, e2 = (0.01, -0.02, 0.0), (0.02, -0.01, 0.03)
    v = np.array([0.4, 0.3, -0.1])

    def view(p: np.ndarray, e: tuple[float, float, float]) -> np.ndarray:
        r_nb = euler_to_rotation(*e)
        pc = (pts - p - r_nb @ cam.offset) @ (r_nb @ cam.rotation)
        uvw = pc @ cam.K.T
        return uvw[:, :2] / uvw[:, 2:]

    p1 = np.array([0.0, 0.0, -1.0])
    p2 = p1 + DT * v
    uv1, uv2 = view(p1, e1), view(p2, e2)
    # A level scan at the camera's height: a 240 deg fan at 3 m, and the features in it.
    a = np.linspace(-2.0 * math.pi / 3.0, 2.0 * math.pi / 3.0, n_beams)
    beams = np.column_stack([3.0 * np.cos(a), 3.0 * np.sin(a), np.full(n_beams, 0.05)])
    beams[: n_features // 5] = (pts[: n_features // 5] - p2) @ euler_to_rotation(*e2)
    vo = ForwardVisualOdometry()
    return median_ms(lambda: vo.estimate(uv1, uv2, e1, e2, DT, beams), repeats)


def kalman_ms(repeats: int) -> float:
    """Median of one predict with a height and a horizontal velocity update [ms]."""
    kf = NedKalmanFilter()
    a = np.array([0.1, -0.05, 0.02])
    v = np.array([0.3, 0.1])

    def step() -> None:
        kf.predict(a, 0.02)
        kf.update_height(1.0, 0.05)
        kf.update_velocity(v, 0.05, axes=(0, 1))

    return median_ms(step, repeats, calls=100)


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median milliseconds per frame of the visual odometry and per step of the filter.

    Args:
        repeats: Timed repeats each median is taken over.

    Returns:
        ``{"vo_flow_320x240_ms", "vo_method2_ms", "vo_flow_method2{,_tracked,_fast}_320x240_ms",
        "vo_reference_320x240_ms", "vo_flow_method2{,_tracked,_fast}_ratio",
        "vo_flow_method2_target_ms", "vo_flow_method2_target_ratio", "vo_method1_ms",
        "kf_predict_update_ms"}`` (ratios without a unit).
    """
    results = downward_ms(repeats)
    results["vo_method1_ms"] = forward_ms(repeats)
    results["kf_predict_update_ms"] = kalman_ms(repeats)
    return results


if __name__ == "__main__":
    for key, value in benchmarks().items():
        print(f"{key:<30}{value:8.3f}{' ms' if key.endswith('_ms') else ''}")
