"""The motion bound of ICP (IcpConfig.motion_bound, MotionLimits): back-to-front corridor matches."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.odometry.icp import Icp, IcpConfig, _start_candidates, relative, rotation_2d
from baselines.odometry.laser_run import MotionLimits
from tests.baselines.odometry.laser_scenes import box, cast

#: A closed 12 m x 3 m corridor, symmetric under a half turn about its centre [m].
SYMMETRIC_CORRIDOR = box(-6.0, -1.5, 6.0, 1.5)
#: Full-circle scanner, so that the reference also holds what lies behind the sensor.
ANGLES = np.linspace(-math.pi, math.pi, 720, endpoint=False)
TRUE = (0.8, 0.1, 0.05)
#: The same scan seen from the half-turned pose: (-0.8, -0.1, 0.05 + pi) from the centre.
FLIPPED = relative((0.0, 0.0, 0.0), (-TRUE[0], -TRUE[1], TRUE[2] + math.pi))
#: The heading search tries the half turn too, as the far-apart scans of a corridor can lead it to.
SEARCH = (-math.pi / 2, math.pi / 2, math.pi)


def _pair() -> tuple[np.ndarray, np.ndarray]:
    return cast(SYMMETRIC_CORRIDOR, (0.0, 0.0, 0.0), angles=ANGLES), cast(
        SYMMETRIC_CORRIDOR, TRUE, angles=ANGLES
    )


def _register(config: IcpConfig, guess: tuple[float, float, float]) -> tuple[np.ndarray, bool]:
    first, second = _pair()
    icp = Icp(config)
    icp.register_frame(first)
    result = icp.register_frame(second, initial_guess=guess)
    return result.increment, result.guarded


def test_the_back_to_front_match_fits_as_well_as_the_true_one() -> None:
    first, second = _pair()
    # The scan from the half-turned pose is the same scan (the geometry is point-symmetric).
    flipped_scan = cast(SYMMETRIC_CORRIDOR, (-TRUE[0], -TRUE[1], TRUE[2] + math.pi), angles=ANGLES)
    assert np.allclose(flipped_scan, second, atol=1e-9)
    icp = Icp(IcpConfig(heading_search=SEARCH))
    icp.register_frame(first)
    reference = icp._reference
    assert reference is not None

    def points_on_walls(pose: np.ndarray) -> int:
        moved = second @ rotation_2d(float(pose[2])).T + pose[:2]
        dist, _ = reference.tree.query(moved, distance_upper_bound=0.1)
        return int(np.count_nonzero(dist < 0.1))

    assert points_on_walls(np.array(TRUE)) == points_on_walls(FLIPPED) == len(second)
    # The heading search proposes both, with the same fit (along the walls it leaves x unresolved).
    candidates = _start_candidates(reference, second, np.zeros(3), icp.config)

    def best_at(heading: float) -> int:
        return max(
            (f for c, f, _ in candidates if abs(math.remainder(c[2] - heading, 2 * math.pi)) < 0.01),
            default=-1,
        )

    true_fit, flipped_fit = best_at(TRUE[2]), best_at(float(FLIPPED[2]))
    assert true_fit > 0.3 * len(second) and abs(true_fit - flipped_fit) <= 0.02 * len(second)


def test_the_guard_returns_the_true_motion_where_the_prediction_points_back_to_front() -> None:
    # After one flipped match the constant-velocity prediction is itself half-turned.
    prediction = (-0.5, 0.0, 2.9)
    unguarded, flagged = _register(IcpConfig(heading_search=SEARCH), prediction)
    assert abs(unguarded[2]) > 3.0 and not flagged  # without the bound: the look-alike nearest the prediction
    guarded, flagged = _register(IcpConfig(heading_search=SEARCH, motion_bound=(1.5, 1.5)), prediction)
    assert np.allclose(guarded, TRUE, atol=2e-3) and flagged


def test_the_guard_leaves_a_plausible_registration_alone() -> None:
    # A constant-velocity prediction near the motion (along the walls the scans leave x at it).
    free, _ = _register(IcpConfig(heading_search=SEARCH), (0.7, 0.0, 0.0))
    bounded, flagged = _register(IcpConfig(heading_search=SEARCH, motion_bound=(1.5, 1.5)), (0.7, 0.0, 0.0))
    assert np.allclose(free, TRUE, atol=2e-3) and np.allclose(bounded, free) and not flagged


def test_motion_limits_bound_follows_the_interval_the_floor_and_the_field_of_view() -> None:
    limits = MotionLimits(max_speed=1.0, max_yaw_rate=0.8, margin=1.5, floor=(0.5, 0.5))
    assert limits.bound(2.0, 2 * math.pi) == pytest.approx((3.0, 2.4))
    assert limits.bound(0.01, 2 * math.pi) == pytest.approx((0.5, 0.5))  # the floor
    assert limits.bound(2.0, math.pi) == pytest.approx((3.0, math.pi / 2))  # half a 180 deg view
    assert limits.bound(-1.0) == pytest.approx((0.5, 0.5))


@pytest.mark.parametrize(
    "kwargs", [{"max_speed": 0.0}, {"max_yaw_rate": -1.0}, {"margin": 0.5}, {"floor": (0.0, 0.5)}]
)
def test_motion_limits_reject_bad_settings(kwargs: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        MotionLimits(**kwargs)  # type: ignore[arg-type]


def test_config_rejects_a_bad_motion_bound() -> None:
    with pytest.raises(ValueError, match="motion_bound"):
        IcpConfig(motion_bound=(1.0, 0.0))
    with pytest.raises(ValueError, match="candidate_margin"):
        IcpConfig(candidate_margin=1.0)
