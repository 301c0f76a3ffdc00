"""The packaged plans' parts added for issue 12: the SAFMC mission's take-off and landing in
``safmc2013``, the hover start and point of ``lab_room``."""

from __future__ import annotations

import math

import gymnasium
import numpy as np

import uav_envs  # noqa: F401
from uav_envs.maps import load_floor_plan
from uav_envs.maps.schema import POINT_CLEARANCE
from uav_envs.tasks import PlanUse


def test_lab_room_flies_quad_hover_as_packaged() -> None:
    plan = load_floor_plan("lab_room")
    assert plan.start("hover").position == (4.2, 2.6)
    assert plan.goals["hover_point"] == (4.2, 2.6, 1.2)
    # The start holds the rotor clearance to every solid (the loader checks it; a second look).
    assert plan.obstacle_at(plan.start("hover").ned, POINT_CLEARANCE, floor_and_ceiling=False) is None
    # Over table_3 (x 3.9-4.5, y 2.0-3.2, top 0.75 m): a solid right below the start.
    assert plan.obstacle_at(np.array([4.2, 2.6, -0.72]), 0.0, floor_and_ceiling=False) is not None
    env = gymnasium.make("uav_envs/QuadHover-v0", floor_plan="lab_room")
    assert env.unwrapped.plan_use == PlanUse(starts=("hover",), goals=("hover_point",))  # type: ignore[attr-defined]
    _, info = env.reset(seed=0)
    p = info["state"]["position"]
    assert math.hypot(p[0] - 4.2, p[1] - 2.6) <= 0.5 * math.sqrt(2) + 1e-9
    env.close()


def test_lab_room_additions_leave_navigation_on_its_first_start_and_goal() -> None:
    # The hover parts are listed after the plan's first start and goal, which navigation flies.
    plan = load_floor_plan("lab_room")
    assert next(iter(plan.starts)) == "default" and next(iter(plan.goals)) == "over_desk"


def test_safmc2013_takeoff_and_landing() -> None:
    plan = load_floor_plan("safmc2013")
    start = plan.start("takeoff")
    assert start.position == plan.start("default").position and start.height == 0.18
    lx, ly, _ = plan.goals["landing"]
    tx, ty, _ = plan.goals["drop_target"]
    # Landing beside the 0.5 m mat with the quadrotor's 0.43 m radius to spare.
    assert math.hypot(lx - tx, ly - ty) > 0.5 + 0.43
    assert plan.is_free(np.array([lx, ly, -1.0]), 0.43)  # walls and pillars: full height
    env = gymnasium.make("uav_envs/QuadSAFMC-v0")
    assert env.unwrapped.plan_use == PlanUse(  # type: ignore[attr-defined]
        starts=("takeoff",), goals=("drop_target", "landing"), paths=("mission",)
    )
    env.close()
