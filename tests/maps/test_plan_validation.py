"""Validation: every fault is reported with the file, the entry and what is wrong, and nothing is built."""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pybullet
import pytest
import yaml

from uav_envs.maps import FloorPlan, MapError, load_floor_plan
from uav_envs.world import World

#: A valid plan that each case below breaks in one place.
BASE: dict[str, Any] = {
    "name": "base",
    "bounds": {"x": [0.2, 5.8], "y": [0.2, 3.8], "height": [0.0, 2.5]},
    "walls": [
        {
            "points": [[-0.1, -0.1], [6.1, -0.1], [6.1, 4.1], [-0.1, 4.1], [-0.1, -0.1]],
            "thickness": 0.2,
            "height": 3.0,
            "openings": [
                {"segment": 1, "offset": 1.0, "width": 1.0, "bottom": 0.9, "top": 2.0, "kind": "window"}
            ],
        }
    ],
    "pillars": [{"name": "column", "shape": "cylinder", "center": [4.0, 2.0], "radius": 0.3, "height": 3.0}],
    "obstacles": [
        {"name": "desk", "shape": "box", "center": [2.0, 3.0], "size": [1.2, 0.6], "z": [0.7, 0.75]}
    ],
    "starts": {"hover": {"position": [1.0, 1.0], "height": 1.0, "yaw_deg": 0}},
    "goals": {"target": {"position": [5.0, 3.0], "height": 1.0}},
    "magnetic_disturbances": [{"center": [4.0, 2.0], "radius": 1.0, "yaw_error_deg": 10}],
}


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """A mutation that sets ``value`` at a dotted path (list indices as numbers; one past the end appends)."""

    def mutate(doc: dict[str, Any]) -> None:
        *parents, last = path.split(".")
        node: Any = doc
        for key in parents:
            node = node[int(key)] if isinstance(node, list) else node[key]
        if isinstance(node, list) and int(last) == len(node):
            node.append(value)
        elif isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value

    return mutate


def _both(*mutations: Callable[[dict[str, Any]], None]) -> Callable[[dict[str, Any]], None]:
    def mutate(doc: dict[str, Any]) -> None:
        for m in mutations:
            m(doc)

    return mutate


def _drop(path: str) -> Callable[[dict[str, Any]], None]:
    def mutate(doc: dict[str, Any]) -> None:
        *parents, last = path.split(".")
        node: Any = doc
        for key in parents:
            node = node[int(key)] if isinstance(node, list) else node[key]
        del node[last]

    return mutate


# (case id, mutation, the entry the message must name, a phrase it must contain)
CASES: list[tuple[str, Callable[[dict[str, Any]], None], str, str]] = [
    ("unknown top key", _set("colour", "red"), "top level", "unknown key(s) ['colour']"),
    ("unknown wall key", _set("walls.0.colour", "red"), "walls[0]", "unknown key(s) ['colour']"),
    ("unknown start key", _set("starts.hover.heading", 0), "starts.hover", "unknown key(s) ['heading']"),
    ("unknown opening key", _set("walls.0.openings.0.sill", 1), "walls[0].openings[0]", "unknown key(s)"),
    ("zero-length wall", _set("walls.0.points", [[1.0, 1.0], [1.0, 1.0]]), "walls[0].points", "zero length"),
    ("one-point wall", _set("walls.0.points", [[1.0, 1.0]]), "walls[0].points", "at least 2 points"),
    (
        "start inside a pillar",
        _set("starts.hover.position", [4.1, 2.0]),
        "starts.hover",
        "inside an obstacle (pillar 'column')",
    ),
    (
        "start inside a desk top",
        _set("starts.hover", {"position": [2.0, 3.0], "height": 0.72}),
        "starts.hover",
        "inside an obstacle (obstacle 'desk')",
    ),
    ("goal outside bounds", _set("goals.target.position", [6.05, 2.0]), "goals.target", "outside the bounds"),
    (
        # Bounds wide enough that the wall, not the bounds, is the fault.
        "goal inside a wall",
        _both(_set("bounds.x", [-1.0, 7.0]), _set("goals.target.position", [6.05, 2.0])),
        "goals.target",
        "inside an obstacle (wall 'walls[0] segment 1",
    ),
    ("start outside bounds", _set("starts.hover.height", 2.9), "starts.hover", "outside the bounds"),
    ("missing wall height", _drop("walls.0.height"), "walls[0]", "missing field(s) ['height']"),
    ("missing starts", _drop("starts"), "top level", "missing field(s) ['starts']"),
    ("missing radius", _drop("pillars.0.radius"), "pillars[0]", "missing field 'radius'"),
    ("missing z", _drop("obstacles.0.z"), "obstacles[0]", "missing field 'z'"),
    ("missing goal height", _drop("goals.target.height"), "goals.target", "missing field(s) ['height']"),
    (
        "missing zone radius",
        _drop("magnetic_disturbances.0.radius"),
        "magnetic_disturbances[0]",
        "['radius']",
    ),
    ("no starts", _set("starts", {}), "starts", "at least one named start"),
    (
        "off-angle wall",
        _set("walls.1", {"points": [[1.0, 2.0], [3.0, 3.0]], "height": 3.0}),
        "walls[1].points",
        "runs at 26.57 deg, not a multiple of wall_angle_deg 90",
    ),
    ("bad wall angle", _set("wall_angle_deg", 50), "wall_angle_deg", "must divide 90"),
    ("opening too long", _set("walls.0.openings.0.width", 4.0), "walls[0].openings[0]", "past the segment"),
    (
        "overlapping openings",
        _set(
            "walls.0.openings",
            [{"segment": 1, "offset": 1.0, "width": 1.0}, {"segment": 1, "offset": 1.5, "width": 1.0}],
        ),
        "walls[0].openings",
        "openings overlap on segment 1",
    ),
    ("sill above lintel", _set("walls.0.openings.0.bottom", 2.2), "walls[0].openings[0]", "bottom < top"),
    ("bad segment index", _set("walls.0.openings.0.segment", 7), "walls[0].openings[0].segment", "[0, 3]"),
    ("unknown opening kind", _set("walls.0.openings.0.kind", "arch"), "walls[0].openings[0].kind", "'arch'"),
    ("unknown shape", _set("pillars.0.shape", "sphere"), "pillars[0].shape", "unknown shape 'sphere'"),
    ("cylinder with size", _set("pillars.0.size", [1, 1]), "pillars[0]", "takes 'radius'"),
    ("z and height", _set("obstacles.0.height", 1.0), "obstacles[0]", "either 'z'"),
    ("z below floor", _set("obstacles.0.z", [-0.5, 0.75]), "obstacles[0].z", "at or above the floor"),
    ("not a number", _set("walls.0.thickness", "thick"), "walls[0].thickness", "expected a number"),
    ("negative radius", _set("pillars.0.radius", -0.3), "pillars[0].radius", "must be positive"),
    ("reversed bounds", _set("bounds.x", [5.8, 0.2]), "bounds.x", "low < high"),
    ("short vector", _set("starts.hover.position", [1.0]), "starts.hover.position", "list of 2 numbers"),
    ("low ceiling", _set("ceiling", 2.0), "ceiling", "below the top of the flight bounds"),
    ("bad colour", _set("wall_texture", {"color": [1.5, 0, 0]}), "wall_texture.color", "in [0, 1]"),
    ("bad texture seed", _set("floor_texture", {"seed": -1}), "floor_texture.seed", "non-negative integer"),
    ("walls not a list", _set("walls", {"a": 1}), "walls", "expected a list"),
]


def _write(tmp_path: Path, doc: Any) -> Path:
    path = tmp_path / "plan.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_base_plan_is_valid(tmp_path: Path) -> None:
    plan = load_floor_plan(_write(tmp_path, BASE))
    assert plan.name == "base"
    assert plan.source == str(tmp_path / "plan.yaml")


@pytest.mark.parametrize(("mutate", "entry", "phrase"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_error_names_file_entry_and_fault(tmp_path: Path, mutate, entry: str, phrase: str) -> None:
    doc = copy.deepcopy(BASE)
    mutate(doc)
    path = _write(tmp_path, doc)
    with pytest.raises(MapError) as err:
        load_floor_plan(path)
    message = str(err.value)
    assert message.startswith(f"{path}: {entry}: "), message
    assert phrase in message, message
    # The same document given as a dict is named by the source it is given.
    with pytest.raises(MapError, match=r"^my-source: "):
        FloorPlan.from_dict(doc, source="my-source")


def test_file_level_faults(tmp_path: Path) -> None:
    bad_yaml = tmp_path / "broken.yaml"
    bad_yaml.write_text("name: x\nwalls: [[0, 0]\n")
    with pytest.raises(MapError, match=rf"^{bad_yaml}: not valid YAML"):
        load_floor_plan(bad_yaml)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(MapError, match=rf"^{empty}: top level: expected a mapping, got NoneType"):
        load_floor_plan(empty)
    missing = tmp_path / "missing.yaml"
    with pytest.raises(MapError, match=rf"^{missing}: floor plan file not found"):
        load_floor_plan(missing)
    with pytest.raises(MapError, match=r"unknown floor plan 'no_such_plan'.*corner"):
        load_floor_plan("no_such_plan")


def _connected_clients() -> set[int]:
    return {i for i in range(64) if pybullet.isConnected(physicsClientId=i)}


def test_malformed_plan_builds_no_world(tmp_path: Path) -> None:
    doc = copy.deepcopy(BASE)
    doc["walls"][0]["points"] = [[0.0, 0.0], [0.0, 0.0]]
    path = _write(tmp_path, doc)
    before = _connected_clients()
    with pytest.raises(MapError, match="zero length"):
        World(path)
    assert _connected_clients() == before


def test_documented_example_is_a_valid_plan() -> None:
    text = (Path(__file__).resolve().parents[2] / "docs" / "floor_plans.md").read_text()
    block = text.split("```yaml\n", 1)[1].split("```", 1)[0]
    plan = FloorPlan.from_dict(yaml.safe_load(block), source="docs/floor_plans.md")
    assert plan.name == "office"
    kinds = sorted(o.kind for w in plan.walls for o in w.openings)
    assert kinds == ["door", "door", "window"]
    # The example's two rooms are joined by the partition's door at 1 m.
    assert plan.is_free([6.0, 3.0, -1.0]) and not plan.is_free([6.0, 1.0, -1.0])
