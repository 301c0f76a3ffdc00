"""The multi-start search after a turn on the spot: a corridor where ICP from the guess stays put.

ACES (no odometry, scans a metre apart) drives straight down its corridors after turning on the
spot. The constant-velocity guess is then no translation (and the last turn), and in a corridor
whose walls barely change along it, ICP started there stays near zero motion. These scenes have
the same property: two long walls 3 m apart with a few 2 m wide, 0.3 m deep doorways, a 180 degree
scanner of 181 beams, 30 m range (the corridor's ends are out of range).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import baselines.odometry.icp as icp_module
from baselines.odometry.icp import Icp, IcpConfig, IcpResult, relative
from tests.baselines.odometry.laser_scenes import cast

HEADINGS = (-1.0, -0.6, -0.3, 0.3, 0.6, 1.0)
ANGLES = np.linspace(-math.pi / 2, math.pi / 2, 181)


def _wall(
    side: int, doors: list[float], width: float = 2.0, depth: float = 0.3
) -> list[tuple[float, float, float, float]]:
    """A wall along x at ``y = 1.5 side`` [m] with doorways starting at ``doors`` [m]."""
    xs = [-40.0, *[x for d in doors for x in (d, d + width)], 40.0]
    y, back = 1.5 * side, 1.5 * side + side * depth
    segments = [(xs[i], y, xs[i + 1], y) for i in range(0, len(xs), 2)]
    for d in doors:
        segments += [(d, y, d, back), (d, back, d + width, back), (d + width, back, d + width, y)]
    return segments


CORRIDOR = _wall(1, [-7.3, 3.1, 12.2]) + _wall(-1, [-5.2, 8.9])


def _last(config: IcpConfig, poses: list[tuple[float, float, float]]) -> IcpResult:
    icp = Icp(config)
    result = None
    for pose in poses:
        result = icp.register_frame(cast(CORRIDOR, pose, angles=ANGLES))
    assert result is not None
    return result


def test_after_a_turn_on_the_spot_the_shifted_starts_find_the_drive() -> None:
    # Turned 0.5 rad on the spot, then drove 1 m: the guess is (0, 0, 0.5).
    poses = [(0.0, 0.0, -0.5), (0.0, 0.0, 0.0), (1.0, 0.05, 0.02)]
    true = relative(poses[1], poses[2])
    stuck = _last(IcpConfig(heading_search=HEADINGS, translation_search=(), refine_candidates=1), poses)
    assert abs(stuck.increment[0]) < 0.2  # stays near no motion, a metre short
    found = _last(IcpConfig(heading_search=HEADINGS), poses)
    np.testing.assert_allclose(found.increment, true, atol=0.01)
    # The true motion is the better fit: more of the scan on the reference's walls.
    assert found.support > stuck.support + 5


def test_an_explicit_guess_is_searched_around_its_heading_only() -> None:
    # The scans of the first test, with the guess (0, 0, 0.5) given as odometry (the simulated
    # flights' IMU heading with no translation): the shifted starts, the no-motion starts and the
    # refinement of several candidates are for the constant-velocity prediction only, so the
    # registration is the heading search's alone (which here stays near no motion).
    scans = [cast(CORRIDOR, p, angles=ANGLES) for p in [(0.0, 0.0, -0.5), (0.0, 0.0, 0.0), (1.0, 0.05, 0.02)]]
    out = []
    for config in (
        IcpConfig(heading_search=HEADINGS),
        IcpConfig(heading_search=HEADINGS, translation_search=(), refine_candidates=1),
    ):
        icp = Icp(config)
        icp.register_frame(scans[0])
        icp.register_frame(scans[1], initial_guess=(0.0, 0.0, 0.5))
        out.append(icp.register_frame(scans[2], initial_guess=(0.0, 0.0, 0.5)).increment)
    np.testing.assert_array_equal(out[0], out[1])
    assert abs(out[0][0]) < 0.2


def test_after_a_long_turn_the_no_motion_heading_is_searched_too(monkeypatch: pytest.MonkeyPatch) -> None:
    # Turned -1.3 rad on the spot, then drove 1 m turning +0.3: the guess's heading (-1.3) is
    # 1.6 rad off, beyond the heading offsets around it.
    poses = [(0.0, 0.0, 1.3), (0.0, 0.0, 0.0), (1.0, 0.05, 0.3)]
    true = relative(poses[1], poses[2])
    config = IcpConfig(heading_search=HEADINGS, motion_bound=(1.5, 1.5))
    found = _last(config, poses)
    np.testing.assert_allclose(found.increment, true, atol=0.01)
    # Without the starts around no motion the search ends elsewhere.
    original = icp_module._start_candidates
    monkeypatch.setattr(
        icp_module,
        "_start_candidates",
        lambda ref, pts, guess, cfg, still=None: original(ref, pts, guess, cfg),
    )
    other = _last(config, poses)
    assert np.hypot(*(other.increment[:2] - true[:2])) > 0.3


def test_a_good_guess_is_kept_by_the_search() -> None:
    # With the motion as the guess, plain ICP and the search agree on it.
    first, second = (cast(CORRIDOR, p, angles=ANGLES) for p in [(0.0, 0.0, 0.0), (1.0, 0.05, 0.02)])
    out = []
    for config in (IcpConfig(), IcpConfig(heading_search=HEADINGS)):
        icp = Icp(config)
        icp.register_frame(first)
        out.append(icp.register_frame(second, initial_guess=(0.95, 0.0, 0.0)).increment)
    np.testing.assert_allclose(out[0], (1.0, 0.05, 0.02), atol=0.01)
    np.testing.assert_allclose(out[1], out[0], atol=0.005)


def test_bad_search_settings_are_rejected() -> None:
    with pytest.raises(ValueError, match="translation_search"):
        IcpConfig(translation_search=((1.0, math.nan),))
    with pytest.raises(ValueError, match="refine_candidates"):
        IcpConfig(refine_candidates=0)
    with pytest.raises(ValueError, match="support_margin"):
        IcpConfig(support_margin=1.0)
