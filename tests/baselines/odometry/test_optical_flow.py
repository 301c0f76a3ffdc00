"""Optical flow (section 6.1.1) against known image shifts."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from baselines.odometry.optical_flow import (
    OpticalFlowConfig,
    OpticalFlowError,
    OpticalFlowTracker,
    detect_features,
)


def texture(shape: tuple[int, int] = (240, 320), seed: int = 0) -> np.ndarray:
    """Random texture with content at several scales (blobs of 2-8 px), uint8."""
    rng = np.random.default_rng(seed)
    noise = rng.uniform(0.0, 255.0, shape).astype(np.float32)
    img = sum(s * cv2.GaussianBlur(noise, (0, 0), s) for s in (1.5, 3.0, 6.0))
    return cv2.normalize(img, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)


@pytest.mark.parametrize("shift", [(0.3, -0.45), (2.7, 1.2), (-6.25, 4.5)])
def test_subpixel_shift_is_recovered(shift: tuple[float, float]) -> None:
    img = texture()
    m = np.array([[1.0, 0.0, shift[0]], [0.0, 1.0, shift[1]]])
    moved = cv2.warpAffine(img, m, (img.shape[1], img.shape[0]), flags=cv2.INTER_CUBIC)
    tracker = OpticalFlowTracker()
    assert tracker.track(img, 0.0) is None
    matches = tracker.track(moved, 0.1)
    assert matches is not None
    assert len(matches) > 80
    assert matches.t_prev == 0.0 and matches.t_cur == 0.1
    err = np.linalg.norm(matches.flow - np.array(shift), axis=1)
    assert np.median(err) < 0.1
    assert np.percentile(err, 90) < 0.2


def test_forward_backward_check_drops_points_in_a_changed_region() -> None:
    img = texture()
    moved = np.roll(img, 3, axis=1)
    moved[:, 150:] = texture(seed=7)[:, 150:]  # the right half is a different scene
    checked = OpticalFlowTracker().match(img, moved)
    unchecked = OpticalFlowTracker(OpticalFlowConfig(fb_threshold=1e6)).match(img, moved)
    right_checked = checked.prev[:, 0] > 155
    right_unchecked = unchecked.prev[:, 0] > 155
    # Without the check, LK "tracks" most features of the replaced half; with it, few survive.
    assert right_unchecked.sum() > 30
    assert right_checked.sum() <= 0.1 * right_unchecked.sum()
    # The consistent half keeps its features and carries the true shift.
    assert (~right_checked).sum() > 40
    assert np.median(np.abs(checked.flow[~right_checked, 0] - 3.0)) < 0.05


def test_sequence_pairs_consecutive_frames() -> None:
    base = texture((300, 400))
    frames = [np.ascontiguousarray(base[20:260, 20 + k : 340 + k]) for k in range(4)]  # 1 px a frame
    tracker = OpticalFlowTracker()
    out = [tracker.track(f, 0.1 * k) for k, f in enumerate(frames)]
    assert out[0] is None
    for k, m in enumerate(out[1:], start=1):
        assert m is not None
        assert m.t_prev == pytest.approx(0.1 * (k - 1)) and m.t_cur == pytest.approx(0.1 * k)
        assert np.median(m.flow[:, 0]) == pytest.approx(-1.0, abs=0.05)
    tracker.reset()
    assert tracker.track(frames[0], 0.0) is None


def test_survivors_are_tracked_on_and_features_redetected_when_few_remain() -> None:
    base = texture((300, 400))
    frames = [np.ascontiguousarray(base[20:260, 20 + 2 * k : 340 + 2 * k]) for k in range(3)]
    config = OpticalFlowConfig(redetect_below=75)
    tracker = OpticalFlowTracker(config)
    out = [tracker.track(f, 0.1 * k) for k, f in enumerate(frames)]
    assert out[1] is not None and out[2] is not None
    # Enough survived the first pair: the second pair starts from where they landed, at 2 px a frame.
    assert len(out[1]) >= 75
    on = {tuple(p) for p in np.round(out[1].cur, 3)}
    assert all(tuple(p) in on for p in np.round(out[2].prev, 3))
    assert np.median(out[2].flow[:, 0]) == pytest.approx(-2.0, abs=0.05)
    # The default detects in every frame: the second pair starts from the detector's corners.
    fresh = OpticalFlowTracker()
    fresh_out = [fresh.track(f, 0.1 * k) for k, f in enumerate(frames)]
    assert fresh_out[2] is not None
    corners = {tuple(p) for p in np.round(detect_features(frames[1], fresh.config).reshape(-1, 2), 3)}
    assert {tuple(p) for p in np.round(fresh_out[2].prev, 3)} <= corners
    assert not {tuple(p) for p in np.round(out[2].prev, 3)} <= corners
    # A scene change loses the tracks; the frame after it is detected afresh.
    cut = texture(seed=9)
    lost = tracker.track(cut, 0.3)
    assert lost is not None and len(lost) < 75
    again = tracker.track(cut, 0.4)
    assert again is not None and len(again) > 0.7 * config.max_features


def test_featureless_frame_gives_no_matches() -> None:
    flat = np.full((240, 320), 128, np.uint8)
    assert detect_features(flat, OpticalFlowConfig()).shape == (0, 1, 2)
    tracker = OpticalFlowTracker()
    tracker.track(flat, 0.0)
    m = tracker.track(flat, 0.1)
    assert m is not None and len(m) == 0 and m.prev.shape == (0, 2)


def test_bad_input_is_named() -> None:
    tracker = OpticalFlowTracker()
    with pytest.raises(OpticalFlowError, match="uint8"):
        tracker.track(np.zeros((240, 320), np.float32), 0.0)
    with pytest.raises(OpticalFlowError, match="shape"):
        tracker.track(np.zeros((240, 320, 3), np.uint8), 0.0)
    tracker.track(texture(), 1.0)
    with pytest.raises(OpticalFlowError, match="increase"):
        tracker.track(texture(), 1.0)
    with pytest.raises(OpticalFlowError, match="changed"):
        tracker.track(texture((120, 160)), 2.0)
    with pytest.raises(OpticalFlowError, match="window"):
        OpticalFlowConfig(window=14)
