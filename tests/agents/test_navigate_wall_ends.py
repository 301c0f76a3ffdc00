"""The known-map localizer's wall ends (``PlanarLocalizerConfig.wall_end_gate``) on the flights
that lost the coaxial's position along the walls.

With its 4 m URG-04LX the coaxial often sees only parallel walls: a corridor, the two faces of a
doorway, a room's side. Those fix one direction; the other ran on the IMU until it hit a jamb or
a core. The wall ends in view (a jamb, a core's convex corner seen from one side) fix it. Each
case flies the registered agent as it is and with the ends left out: the simulator's contacts
and the task are the judge, and the flight without the ends is the counterfactual that shows the
case needs them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from baselines.evaluate import evaluate

FIXTURES = Path(__file__).parent / "fixtures"

#: (plan, seed): a generated plan whose route turns into a door after a corridor (seed 1011); a
#: 0.9 m door in a 0.4 m wall, flown through from a room whose far wall is out of range; a 3 m
#: corridor loop round a trapezoid core (walls at 30 degrees).
CASES = [(None, 1011), (FIXTURES / "three_rooms.yaml", 0), (FIXTURES / "trapezoid_loop.yaml", 0)]


@pytest.mark.slow
@pytest.mark.parametrize(("plan", "seed"), CASES, ids=["generated-1011", "three_rooms", "trapezoid_loop"])
def test_the_wall_ends_keep_the_coaxial_on_its_route(
    plan: Path | None, seed: int, leave_out_wall_ends: Callable[[], None]
) -> None:
    kwargs = None if plan is None else {"floor_plan": str(plan)}

    def fly() -> dict[str, object]:
        report, *_ = evaluate(
            "uav_envs/CoaxialNavigate-v0", "coaxial-navigate-sensors", 1, seed, env_kwargs=kwargs
        )
        (episode,) = report["episodes"]
        return episode

    registered = fly()
    assert registered["success"] and not registered["collision"]
    leave_out_wall_ends()
    lost = fly()
    assert lost["collision"] and not lost["success"]
