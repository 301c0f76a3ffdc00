"""The floor-plan names are one and the same object under every import path they have had."""

from __future__ import annotations

import uav_envs.maps as maps
from uav_envs.maps import compile as compile_mod
from uav_envs.maps import model, plan, schema


def test_former_plan_module_re_exports_the_same_objects() -> None:
    assert plan.FloorPlan is model.FloorPlan is maps.FloorPlan
    assert plan.MapError is schema.MapError is maps.MapError
    for name in ("MagneticZone", "Opening", "Pose", "Wall"):
        assert getattr(plan, name) is getattr(model, name) is getattr(maps, name)
    assert plan.FLOOR_MARGIN == compile_mod.FLOOR_MARGIN == 2.0
    assert plan.FLOOR_THICKNESS == compile_mod.FLOOR_THICKNESS == 0.2
    assert plan.WALL_ANGLE_TOL_DEG == schema.WALL_ANGLE_TOL_DEG == 0.05
    assert set(plan.__all__) <= set(dir(plan))


def test_from_dict_and_to_dict_go_through_the_schema() -> None:
    plan_ = maps.load_floor_plan("corner")
    doc = plan_.to_dict()
    assert doc == schema.floor_plan_to_dict(plan_)
    again = schema.parse_floor_plan(doc, plan_.source)
    assert again == plan_
    assert list(again.solids) == compile_mod.compile_solids(plan_) == list(plan_.solids)
