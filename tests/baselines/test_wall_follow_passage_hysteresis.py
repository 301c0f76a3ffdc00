"""The in-passage decision's hysteresis (``passage_enter_margin``, ``passage_leave_margin``).

Synthetic scans of a straight corridor, the followed (left) wall and the other at known
perpendicular distances, so the passage's width is known by construction: the decision follows
from the thresholds alone, ``min_passage`` (2 x 1.4 m) less the enter margin outside a passage and
plus the leave margin inside one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.agents.base import AgentError
from baselines.agents.wall_follow import WallFollowAgent, nearest_structure
from baselines.geometry import LaserGeometry

FOV = math.radians(270.0)
ANGLES = np.linspace(-FOV / 2, FOV / 2, 1081)
LEFT = 1.3  # the followed wall's distance [m]


def _agent(**kwargs: float) -> WallFollowAgent:
    laser = LaserGeometry(ANGLES, np.eye(3), np.zeros(3), 30.0)
    return WallFollowAgent("quadrotor", 0.02, laser, 101325.0, **kwargs)  # type: ignore[arg-type]


def _corridor(width: float, left: float = LEFT) -> np.ndarray:
    """Returns of a scan between two parallel walls along the heading, the left one ``left`` m
    off and the right one ``width - left`` m off, heading frame (``x`` forward, ``y`` right),
    beam order, those within 30 m [m]."""
    s = np.sin(ANGLES)
    with np.errstate(divide="ignore"):
        r = np.where(s < 0.0, left / -s, (width - left) / s)
    keep = np.isfinite(r) & (r < 30.0)
    return np.stack([r[keep] * np.cos(ANGLES[keep]), r[keep] * s[keep]], axis=1)


def _decisions(agent: WallFollowAgent, widths: list[float]) -> list[bool]:
    return [agent._in_passage(_corridor(w)) for w in widths]


def test_corridor_scan_gives_the_width() -> None:
    # The abeam soft minimum on a straight wall is its perpendicular distance: the sum is the width.
    for width in (2.6, 2.85):
        p = _corridor(width)
        sector = (-0.75 * math.pi, -0.25 * math.pi)
        left = nearest_structure(p, "left", sector=sector)
        right = nearest_structure(p, "right", sector=sector)
        assert left is not None and right is not None
        assert left[0] == pytest.approx(LEFT, abs=0.005)
        assert left[0] + right[0] == pytest.approx(width, abs=0.01)


def test_without_margins_each_scan_decides_alone() -> None:
    widths = [2.6, 2.85, 2.75, 2.85, 2.75, 3.05]
    assert _decisions(_agent(), widths) == [w < 2.8 for w in widths]


def test_leave_margin_keeps_a_passage_until_it_widens_past_it() -> None:
    # In at 2.6 m; 2.85 and 2.95 m are under 2.8 + 0.2: still in; out at 3.05 m; then 2.85 m is
    # over 2.8: out; in again at 2.75 m.
    agent = _agent(passage_leave_margin=0.2)
    assert _decisions(agent, [2.6, 2.85, 2.95, 3.05, 2.85, 2.75]) == [True, True, True, False, False, True]


def test_enter_margin_takes_a_passage_only_well_under_the_width() -> None:
    # Out at 2.75 m (over 2.8 - 0.1); in at 2.65 m; 2.75 m is under 2.8: still in; out at 2.85 m.
    agent = _agent(passage_enter_margin=0.1)
    assert _decisions(agent, [2.75, 2.65, 2.75, 2.85]) == [False, True, True, False]


def test_a_side_lost_leaves_the_passage_and_reset_forgets_it() -> None:
    agent = _agent(passage_leave_margin=0.2)
    assert agent._in_passage(_corridor(2.6))
    only_left = _corridor(2.6)
    only_left = only_left[only_left[:, 1] < 0.0]  # nothing on the right
    assert not agent._in_passage(only_left)
    assert not agent._in_passage(_corridor(2.85))  # out, and 2.85 > 2.8
    assert agent._in_passage(_corridor(2.6))
    agent.reset()
    assert not agent._in_passage(_corridor(2.85))


def test_guidance_keeps_bridges_off_while_in_the_passage() -> None:
    # A corridor 2.6 m wide, then a 2.9 m one with returns of a box 1.3 m from its right wall:
    # the latched decision (in, 2.9 < 2.8 + 0.2) lays no bridge; the plain one bridges that gap.
    latched, plain = _agent(passage_leave_margin=0.2), _agent()
    for agent in (latched, plain):
        agent.guidance(_corridor(2.6), np.full(ANGLES.size, 30.0))
    scan = _bridged_scan()
    latched.guidance(scan, np.full(ANGLES.size, 30.0))
    plain.guidance(scan, np.full(ANGLES.size, 30.0))
    assert latched.bridged == 0
    assert plain.bridged > 0


def _bridged_scan() -> np.ndarray:
    """A 2.9 m corridor (not a passage) with a 0.4 m blob of returns 0.3 m right of the track,
    1.5-1.9 m ahead: the blob and the right wall, 1.3 m apart, are a passage to bridge."""
    wide = _corridor(2.9)
    blob = np.array([[1.5 + 0.02 * k, 0.3] for k in range(20)])
    return np.vstack([wide[wide[:, 1] < 0.0], blob, wide[wide[:, 1] >= 0.0]])


def test_bridges_hold_the_vehicle_out_of_a_passage() -> None:
    # After a scan that laid bridges, a 2.6 m corridor (under 2.8 m) is not taken for a passage
    # the vehicle is in (and is bridged across); after one that laid none it is, as it is by the
    # plain rule throughout.
    ranges = np.full(ANGLES.size, 30.0)
    held, plain = _agent(bridges_hold_passage=True), _agent()
    for agent in (held, plain):
        agent.guidance(_bridged_scan(), ranges)
        assert agent.bridged > 0 and not agent.passage
        agent.guidance(_corridor(2.6), ranges)
    assert not held.passage and held.bridged > 0
    assert plain.passage and plain.bridged == 0
    single = _corridor(2.6)
    held.guidance(single[single[:, 1] < 0.0], ranges)  # one wall only: nothing to bridge
    assert held.bridged == 0
    held.guidance(_corridor(2.6), ranges)
    assert held.passage and held.bridged == 0
    # In the passage already, the leave rule alone takes it out.
    held.guidance(_bridged_scan(), ranges)  # 2.9 m: over 2.8 m, out
    assert not held.passage


@pytest.mark.parametrize("key", ["passage_enter_margin", "passage_leave_margin"])
@pytest.mark.parametrize("value", [-0.1, math.nan, 1.4])
def test_bad_margins_are_refused(key: str, value: float) -> None:
    with pytest.raises(AgentError, match=key):
        _agent(**{key: value})
