"""The quadrotor's sensor agent through a 1.0 m door: the slow leg of ``QUADROTOR_NAVIGATE_CONFIG``.

The door leaves the quadrotor (radius 0.43 m) 0.07 m either side; on its sensors it wanders about
0.06 m across its estimate. The case is ``bench/navigate_variety.py``'s door1.0/503 (two 4 m rooms
joined by a 1.0 m door): at the earlier 0.3 m/s the vehicle hits a jamb, at the registered 0.15 m/s
it reaches the goal. The plan's geometry and the simulator's contacts are the judge.
"""

from __future__ import annotations

import pytest


@pytest.mark.slow
@pytest.mark.parametrize(("narrow_speed", "reaches"), [(None, True), (0.3, False)])
def test_the_slow_leg_takes_the_quadrotor_through_a_one_metre_door(
    narrow_speed: float | None, reaches: bool
) -> None:
    from bench.navigate_variety import build_cases, fly

    (case,) = [c for c in build_cases(["doors"], [503]) if c.name == "door1.0/503"]
    navigate = None if narrow_speed is None else {"narrow_speed": narrow_speed}
    score = fly("quadrotor", "sensors", case, navigate=navigate)
    assert bool(score["success"]) is reaches
    assert bool(score["collision"]) is not reaches
