"""The coaxial's sensor agent on CoaxialNavigate-v0 seed 108: the cruise speed of
``COAXIAL_NAVIGATE_CONFIG`` against the 0.7 m/s it flew before.

With its 4 m URG-04LX the coaxial crosses stretches where the laser fixes no position, and its
estimate then drifts with the square of the time spent there. On seed 108 the route has such a
stretch: at 0.7 m/s the vehicle reaches a wall with its estimate off, at the registered speed it
spends less time blind and reaches the goal. Only the speed differs between the two flights (the
route, the heading and the estimator are the same); the simulator's contacts and the task's goal
are the judge. Both fly the heading choice that counted a door's jambs as walls
(``sight_min_face=0``): the registered one turns to a heading that avoids the stretch, and then
either speed reaches the goal. Both leave out the localizer's wall ends
(``PlanarLocalizerConfig.wall_end_gate=0``), which fix the stretch's along-track position at either
speed (tests/agents/test_navigate_wall_ends.py).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import pytest


@pytest.mark.slow
@pytest.mark.parametrize(("speed", "reaches"), [(None, True), (0.7, False)])
def test_the_registered_speed_takes_the_coaxial_across_a_blind_stretch(
    speed: float | None,
    reaches: bool,
    monkeypatch: pytest.MonkeyPatch,
    leave_out_wall_ends: Callable[[], None],
) -> None:
    import baselines.agents.navigate_sensors as navigate_sensors
    from baselines.evaluate import evaluate

    leave_out_wall_ends()

    assert navigate_sensors.COAXIAL_NAVIGATE_CONFIG.speed > 0.7
    config = dataclasses.replace(navigate_sensors.COAXIAL_NAVIGATE_CONFIG, sight_min_face=0.0)
    if speed is not None:
        config = dataclasses.replace(config, speed=speed)
    monkeypatch.setattr(navigate_sensors, "COAXIAL_NAVIGATE_CONFIG", config)
    report, *_ = evaluate("uav_envs/CoaxialNavigate-v0", "coaxial-navigate-sensors", 1, seed=108)
    (episode,) = report["episodes"]
    assert bool(episode["success"]) is reaches
    assert bool(episode["collision"]) is not reaches
