"""A plan that lacks a start, goal or path its task needs fails at construction, naming the file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from shapely.geometry import Point, box

import uav_envs  # noqa: F401  (registers the environments)
from uav_envs.envs.config import EnvConfigError
from uav_envs.maps import FloorPlan, load_floor_plan
from uav_envs.maps.geometry import cross_section
from uav_envs.maps.loader import save_floor_plan
from uav_envs.tasks import PlanUse, TaskError


def _plan_file(tmp_path: Path, base: str, **changes: Any) -> Path:
    """A copy of a packaged plan with some top-level entries replaced, written to a YAML file."""
    doc = load_floor_plan(base).to_dict()
    doc.update(changes)
    out = tmp_path / f"{base}_edited.yaml"
    save_floor_plan(FloorPlan.from_dict(doc), out)
    return out


@pytest.mark.parametrize(
    ("env_id", "base", "changes", "missing"),
    [
        ("uav_envs/QuadHover-v0", "corner", {"goals": {"elsewhere": {"position": [3.0, 3.0], "height": 1.0}}},
         "no goal 'hover_point'"),
        ("uav_envs/CoaxialHover-v0", "corner", {"starts": {"other": {"position": [3.0, 3.0], "height": 1.0}}},
         "no start 'hover'"),
        ("uav_envs/QuadWallFollow-v0", "hall_pillars", {"waypoints": {}}, "no waypoint path 'wall_loop'"),
        ("uav_envs/QuadWaypoints-v0", "lab_room", {"waypoints": {}}, "no waypoint path 'rectangle'"),
        ("uav_envs/QuadNavigate-v0", "lab_room", {"goals": {}}, "has no goal"),
    ],
)  # fmt: skip
def test_make_names_the_file_and_the_missing_part(
    tmp_path: Path, env_id: str, base: str, changes: dict[str, Any], missing: str
) -> None:
    path = _plan_file(tmp_path, base, **changes)
    with pytest.raises(TaskError) as info:
        gymnasium.make(env_id, floor_plan=str(path))
    message = str(info.value)
    assert message.startswith(str(path))
    assert missing in message


@pytest.mark.parametrize("env_id", ["uav_envs/QuadWallFollow-v0", "uav_envs/CoaxialWallFollow-v0"])
def test_a_plan_without_a_route_gets_one_1_4_m_from_the_walls(env_id: str) -> None:
    """``lab_room`` has no ``wall_loop`` nor ``wall_follow``: the environment lays a loop whose
    pieces lie 1.4 m (section 4.7) from the nearest solid at flight height or bound of the flight
    volume (the distance to their outline, sampled along each piece), the start on it, and flies it; the
    packaged hall keeps its own route."""
    env = gymnasium.make(env_id, floor_plan="lab_room")
    plan = env.unwrapped.plan
    assert "wall_loop" not in load_floor_plan("lab_room").waypoints
    loop = np.asarray(plan.waypoints["wall_loop"])
    # The structure, and the flight volume's bounds widened to the wall faces (0.2 m).
    (x0, x1), (y0, y1), _ = plan.bounds
    outline = cross_section(list(plan.solids), 1.0).boundary.union(
        box(x0 - 0.2, y0 - 0.2, x1 + 0.2, y1 + 0.2).boundary
    )
    gaps = [
        outline.distance(Point(*(a + u * (b - a))))
        for a, b in zip(loop[:-1, :2], loop[1:, :2], strict=True)
        for u in np.linspace(0.0, 1.0, 9)
    ]
    assert len(loop) >= 5 and np.allclose(gaps, 1.4, atol=0.06), (min(gaps), max(gaps))
    assert np.allclose(loop[:, 2], 1.0) and np.array_equal(loop[0], loop[-1])
    start = plan.start("wall_follow")
    assert np.allclose(start.ned[:2], loop[0, :2]) and start.height == 1.0
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros(4, dtype=np.float32))
    env.close()
    hall = gymnasium.make(env_id)
    assert np.array_equal(
        hall.unwrapped.plan.waypoints["wall_loop"], load_floor_plan("hall_pillars").waypoints["wall_loop"]
    )
    hall.close()


def test_a_plan_with_no_room_for_a_route_is_refused_by_name(tmp_path: Path) -> None:
    """A 2 m x 2 m room leaves no free space 1.4 m from its walls."""
    doc = {
        "name": "closet",
        "description": "a 2 m square room",
        "bounds": {"x": [0.2, 1.8], "y": [0.2, 1.8], "height": [0.0, 2.8]},
        "walls": [{"points": [[-0.1, -0.1], [2.1, -0.1], [2.1, 2.1], [-0.1, 2.1], [-0.1, -0.1]],
                   "thickness": 0.2, "height": 3.0}],
        "starts": {"hover": {"position": [1.0, 1.0], "height": 1.0}},
    }  # fmt: skip
    path = tmp_path / "closet.yaml"
    save_floor_plan(FloorPlan.from_dict(doc), path)
    with pytest.raises(
        EnvConfigError, match=r"closet\.yaml.*no wall_loop path and wall_follow start.*1\.4 m"
    ):
        gymnasium.make("uav_envs/QuadWallFollow-v0", floor_plan=str(path))


def _t_building(stem_width: float) -> FloorPlan:
    """A T of corridors in its bounding box: a stem 12 m long running east into a crossbar 2.2 m
    wide and 20 m long; outside the T, the box is free space no route may follow."""
    lo, hi = 10.0 - stem_width / 2.0, 10.0 + stem_width / 2.0
    outline = [
        [-0.1, lo - 0.1],
        [11.9, lo - 0.1],
        [11.9, -0.1],
        [14.1, -0.1],
        [14.1, 20.1],
        [11.9, 20.1],
        [11.9, hi + 0.1],
        [-0.1, hi + 0.1],
        [-0.1, lo - 0.1],
    ]
    doc = {
        "name": f"t_{stem_width:g}",
        "description": "a T of corridors",
        "bounds": {"x": [0.2, 13.8], "y": [0.2, 19.8], "height": [0.0, 2.6]},
        "walls": [{"points": outline, "thickness": 0.2, "height": 3.0}],
        "starts": {"nav": {"position": [1.5, 10.0], "height": 1.0}},
    }  # fmt: skip
    return FloorPlan.from_dict(doc)


def test_a_route_is_laid_inside_the_building_not_in_its_bounding_box() -> None:
    from shapely.geometry import Polygon

    from uav_envs.maps.routes import with_wall_loop

    # Corridors 2 m wide leave nothing 1.4 m from both walls: refused, as a closet is; the free
    # space of the bounding box outside the T (where the route used to go) does not count.
    with pytest.raises(EnvConfigError, match=r"none can be laid .*no free space 1.4 m from the walls"):
        gymnasium.make("uav_envs/QuadWallFollow-v0", floor_plan=_t_building(2.0))
    # With a stem 6 m wide there is room: the route lies inside the T's walls.
    plan = with_wall_loop(_t_building(6.0))
    inside = Polygon(np.asarray(plan.walls[0].points)).buffer(-0.1)
    loop = np.asarray(plan.waypoints["wall_loop"])[:, :2]
    assert all(inside.contains(Point(*p)) for p in loop)
    assert inside.exterior.distance(Point(*loop[0])) == pytest.approx(1.4, abs=0.06)


def test_navigate_refuses_a_first_goal_at_the_first_start() -> None:
    # In the hover plan the first (only) goal, hover_point, is the start pose itself: 0 m apart.
    with pytest.raises(TaskError, match=r"first goal 'hover_point'.* 0\.00 m from its first start 'hover'"):
        gymnasium.make("uav_envs/QuadNavigate-v0", floor_plan="corner")


def test_navigate_uses_the_first_start_and_the_first_goal(tmp_path: Path) -> None:
    goals = {"far": {"position": [5.0, 5.0], "height": 1.0}, "near": {"position": [2.0, 2.0], "height": 1.0}}
    env = gymnasium.make(
        "uav_envs/QuadNavigate-v0", floor_plan=str(_plan_file(tmp_path, "corner", goals=goals))
    )
    try:
        assert env.unwrapped.plan_use == PlanUse(starts=("hover",), goals=("far",))  # type: ignore[attr-defined]
        env.reset(seed=0)
        assert env.unwrapped.task.goal_point().tolist() == [5.0, 5.0, -1.0]  # type: ignore[attr-defined]
    finally:
        env.close()


@pytest.mark.parametrize(
    ("env_id", "expected"),
    [
        ("uav_envs/QuadHover-v0", PlanUse(starts=("hover",), goals=("hover_point",))),
        ("uav_envs/CoaxialWallFollow-v0", PlanUse(starts=("wall_follow",), paths=("wall_loop",))),
        ("uav_envs/QuadWaypoints-v0", PlanUse(paths=("rectangle",))),
    ],
)
def test_the_registered_ids_report_what_they_fly(env_id: str, expected: PlanUse) -> None:
    env = gymnasium.make(env_id)
    try:
        assert env.unwrapped.plan_use == expected  # type: ignore[attr-defined]
    finally:
        env.close()
