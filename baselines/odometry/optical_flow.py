"""Sparse 2-D optical flow between consecutive camera frames, thesis section 6.1.1.

The thesis computes the flow with OpenCV: ``goodFeaturesToTrack`` picks corner-like points
(where the Lucas-Kanade system (6.5) is well conditioned and free of the aperture problem of
Fig. 6.2), and ``calcOpticalFlowPyrLK`` solves the brightness constancy equation (6.4) over a
window around each of them, coarse to fine on an image pyramid. Here a forward-backward check is
added: every point tracked from the previous frame into the current one is tracked back, and kept
only if it returns to within :attr:`OpticalFlowConfig.fb_threshold` pixels of where it started.

:class:`OpticalFlowTracker` takes frames one by one (``uint8`` arrays of shape ``(H, W)``, the
camera's reading) with their sample times and returns, from the second frame on, the matched
pixel positions in the previous and the current frame (:class:`FlowMatches`). By default features
are detected afresh in every frame, to be tracked into the next one; with
:attr:`OpticalFlowConfig.redetect_below` set, the points that survive a pair are tracked on into
the next frame and features are detected afresh only when fewer than that survive, which saves the
detector's cost on most frames.

Pixel coordinates are ``(u, v)`` = (column, row), counted from the centre of the top-left pixel,
the convention of :class:`uav_envs.sensors.camera.CameraIntrinsics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from uav_envs.frames import FloatArray


class OpticalFlowError(ValueError):
    """A frame, time or configuration the tracker cannot use."""


@dataclass(frozen=True)
class OpticalFlowConfig:
    """Settings of the feature detector and the pyramidal Lucas-Kanade tracker.

    Attributes:
        max_features: Most corners detected per frame (``maxCorners``).
        quality_level: Minimum corner quality relative to the best corner (``qualityLevel``).
        min_distance: Minimum distance between detected corners [px].
        block_size: Window of the corner measure [px].
        window: Lucas-Kanade window side [px] (``winSize``), odd.
        pyramid_levels: Pyramid levels above the full image (``maxLevel``).
        max_iterations: Iterations per pyramid level.
        epsilon: Convergence threshold of the iterations [px].
        fb_threshold: Largest forward-backward round-trip error of a kept point [px].
        border: Points whose tracked position lies closer than this to the image edge are
            dropped [px].
        redetect_below: When fewer tracked points than this survive into a frame, features are
            detected afresh in it for the next pair; otherwise the survivors are tracked on.
            ``None`` (the default): detect in every frame.
    """

    max_features: int = 150
    quality_level: float = 0.01
    min_distance: float = 8.0
    block_size: int = 5
    window: int = 11
    pyramid_levels: int = 3
    max_iterations: int = 20
    epsilon: float = 0.01
    fb_threshold: float = 0.5
    border: float = 2.0
    redetect_below: int | None = None

    def __post_init__(self) -> None:
        if self.max_features < 1:
            raise OpticalFlowError(f"OpticalFlowConfig: max_features must be >= 1, got {self.max_features}")
        if not 0.0 < self.quality_level < 1.0:
            raise OpticalFlowError(
                f"OpticalFlowConfig: quality_level must be in (0, 1), got {self.quality_level}"
            )
        if self.window < 3 or self.window % 2 == 0:
            raise OpticalFlowError(f"OpticalFlowConfig: window must be odd and >= 3, got {self.window}")
        if self.pyramid_levels < 0:
            raise OpticalFlowError(
                f"OpticalFlowConfig: pyramid_levels must be >= 0, got {self.pyramid_levels}"
            )
        for name in ("min_distance", "fb_threshold", "epsilon"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise OpticalFlowError(f"OpticalFlowConfig: {name} must be finite and > 0, got {value}")
        if self.redetect_below is not None and self.redetect_below < 0:
            raise OpticalFlowError(
                f"OpticalFlowConfig: redetect_below must be >= 0, got {self.redetect_below}"
            )
        if self.block_size < 1 or self.max_iterations < 1 or self.border < 0.0:
            raise OpticalFlowError("OpticalFlowConfig: block_size, max_iterations must be >= 1, border >= 0")


#: The survivors of each pair tracked on; features detected afresh when fewer than half of the
#: default 150 remain. Saves the detector on most frames with the default tracker settings.
TRACKED_FLOW = OpticalFlowConfig(redetect_below=75)
#: Faster still for a downward camera's method 2: 100 features tracked on (re-detected below 50),
#: a 9 px window and at most 10 iterations to 0.03 px. About 0.4 of the default's cost per frame,
#: at some cost in noise (see ``docs/visual_odometry.md``); method 1, which needs many features
#: near the laser plane, keeps the default.
FAST_FLOW = OpticalFlowConfig(max_features=100, window=9, max_iterations=10, epsilon=0.03, redetect_below=50)


@dataclass(frozen=True)
class FlowMatches:
    """Points matched between two frames.

    Attributes:
        prev: Pixel positions ``(u, v)`` in the previous frame [px], shape ``(n, 2)``.
        cur: The same points in the current frame [px], shape ``(n, 2)``.
        t_prev: Sample time of the previous frame [s].
        t_cur: Sample time of the current frame [s].
    """

    prev: FloatArray
    cur: FloatArray
    t_prev: float
    t_cur: float

    @property
    def dt(self) -> float:
        """Time between the two frames [s]."""
        return self.t_cur - self.t_prev

    @property
    def flow(self) -> FloatArray:
        """Displacement ``cur - prev`` [px], shape ``(n, 2)``."""
        return self.cur - self.prev

    def __len__(self) -> int:
        return int(self.prev.shape[0])


def check_frame(frame: object, what: str = "frame") -> NDArray[np.uint8]:
    """The frame as a C-contiguous ``uint8`` array of shape ``(H, W)``.

    Raises:
        OpticalFlowError: For anything else (the message names what was given).
    """
    a = np.asarray(frame)
    if a.ndim != 2 or a.dtype != np.uint8:
        raise OpticalFlowError(
            f"OpticalFlowTracker: {what} must be a uint8 grey image of shape (H, W), got "
            f"dtype {a.dtype} and shape {a.shape}"
        )
    if min(a.shape) < 8:
        raise OpticalFlowError(f"OpticalFlowTracker: {what} of shape {a.shape} is too small")
    return np.ascontiguousarray(a)


def detect_features(frame: NDArray[np.uint8], config: OpticalFlowConfig) -> NDArray[np.float32]:
    """Good features to track (Shi-Tomasi corners) in a grey frame.

    Args:
        frame: Grey image, ``uint8``, shape ``(H, W)``.
        config: Detector settings.

    Returns:
        Corner positions ``(u, v)`` [px], ``float32``, shape ``(n, 1, 2)`` (OpenCV's layout);
        ``n`` may be 0 on a featureless image.
    """
    pts = cv2.goodFeaturesToTrack(
        frame,
        maxCorners=config.max_features,
        qualityLevel=config.quality_level,
        minDistance=config.min_distance,
        blockSize=config.block_size,
    )
    if pts is None:
        return np.zeros((0, 1, 2), np.float32)
    return np.asarray(pts, dtype=np.float32)


class OpticalFlowTracker:
    """Lucas-Kanade flow of good features from each frame to the next (section 6.1.1).

    Example::

        >>> import numpy as np
        >>> rng = np.random.default_rng(0)
        >>> img = cv2.GaussianBlur(rng.integers(0, 256, (120, 160)).astype(np.uint8), (0, 0), 2)
        >>> tracker = OpticalFlowTracker()
        >>> tracker.track(img, 0.0) is None
        True
        >>> shifted = np.roll(img, 2, axis=1)
        >>> m = tracker.track(shifted, 0.1)
        >>> bool(abs(np.median(m.flow[:, 0]) - 2.0) < 0.05), round(m.dt, 3)
        (True, 0.1)

    Args:
        config: Detector and tracker settings.
    """

    def __init__(self, config: OpticalFlowConfig | None = None) -> None:
        self.config = config if config is not None else OpticalFlowConfig()
        c = self.config
        self._win = (c.window, c.window)
        self._criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, c.max_iterations, c.epsilon)
        self._prev_img: NDArray[np.uint8] | None = None
        self._prev_pts: NDArray[np.float32] = np.zeros((0, 1, 2), np.float32)
        self._prev_t = math.nan
        self._shape: tuple[int, int] | None = None

    def reset(self) -> None:
        """Forget the previous frame (the next :meth:`track` starts a new sequence)."""
        self._prev_img = None
        self._prev_pts = np.zeros((0, 1, 2), np.float32)
        self._prev_t = math.nan
        self._shape = None

    def match(
        self, prev: NDArray[np.uint8], cur: NDArray[np.uint8], t_prev: float = 0.0, t_cur: float = 1.0
    ) -> FlowMatches:
        """Matched features between two given frames, independent of the tracker's state.

        Args:
            prev: Previous grey frame, ``uint8``, shape ``(H, W)``.
            cur: Current grey frame, same shape.
            t_prev: Time of ``prev`` [s].
            t_cur: Time of ``cur`` [s].

        Returns:
            The features of ``prev`` that passed the tracking and the forward-backward check.
        """
        a = check_frame(prev, "prev")
        b = check_frame(cur, "cur")
        if a.shape != b.shape:
            raise OpticalFlowError(f"OpticalFlowTracker: frames of shapes {a.shape} and {b.shape}")
        return self._track_pair(a, detect_features(a, self.config), b, float(t_prev), float(t_cur))

    def track(self, frame: object, t: float) -> FlowMatches | None:
        """Take the next frame; return its matches with the previous one.

        Args:
            frame: Grey image, ``uint8``, shape ``(H, W)`` (the same shape every call).
            t: Its sample time [s], later than the previous frame's.

        Returns:
            ``None`` for the first frame (after construction or :meth:`reset`), otherwise the
            matched points of the previous and this frame (possibly empty, ``n = 0``).

        Raises:
            OpticalFlowError: For a frame that is not a ``uint8`` ``(H, W)`` array, a change of
                shape, or a time that does not increase.
        """
        img = check_frame(frame)
        t = float(t)
        if not math.isfinite(t):
            raise OpticalFlowError(f"OpticalFlowTracker: time must be finite, got {t}")
        if self._shape is not None and img.shape != self._shape:
            raise OpticalFlowError(
                f"OpticalFlowTracker: frame shape changed from {self._shape} to {img.shape}"
            )
        if self._prev_img is not None and not t > self._prev_t:
            raise OpticalFlowError(f"OpticalFlowTracker: time must increase, got {t} after {self._prev_t}")
        result = None
        if self._prev_img is not None:
            result = self._track_pair(self._prev_img, self._prev_pts, img, self._prev_t, t)
        self._prev_img = img
        below = self.config.redetect_below
        if result is not None and below is not None and len(result) >= below:
            # Track the survivors on; their positions in this frame start the next pair.
            self._prev_pts = result.cur.astype(np.float32).reshape(-1, 1, 2)
        else:
            self._prev_pts = detect_features(img, self.config)
        self._prev_t = t
        self._shape = (int(img.shape[0]), int(img.shape[1]))
        return result

    def _track_pair(
        self,
        img_a: NDArray[np.uint8],
        pts_a: NDArray[np.float32],
        img_b: NDArray[np.uint8],
        t_a: float,
        t_b: float,
    ) -> FlowMatches:
        c = self.config
        empty = np.zeros((0, 2))
        if pts_a.shape[0] == 0:
            return FlowMatches(empty, empty.copy(), t_a, t_b)
        kw = {"winSize": self._win, "maxLevel": c.pyramid_levels, "criteria": self._criteria}
        # Forward (6.5) on the pyramid, then back from where the points landed.
        pts_b, st_f, _ = cv2.calcOpticalFlowPyrLK(img_a, img_b, pts_a, None, **kw)  # type: ignore[call-overload]
        back, st_b, _ = cv2.calcOpticalFlowPyrLK(img_b, img_a, pts_b, None, **kw)  # type: ignore[call-overload]
        a = pts_a.reshape(-1, 2).astype(np.float64)
        b = pts_b.reshape(-1, 2).astype(np.float64)
        fb = np.linalg.norm(back.reshape(-1, 2) - a, axis=1)
        h, w = img_b.shape
        inside = (
            (b[:, 0] >= c.border)
            & (b[:, 0] <= w - 1 - c.border)
            & (b[:, 1] >= c.border)
            & (b[:, 1] <= h - 1 - c.border)
        )
        keep = (st_f.ravel() == 1) & (st_b.ravel() == 1) & (fb < c.fb_threshold) & inside
        return FlowMatches(a[keep], b[keep], t_a, t_b)
