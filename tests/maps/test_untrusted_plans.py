"""Untrusted floor-plan files: none can hang the loader, blow up memory or raise a raw exception.

Each case is refused with a one-line :class:`MapError` naming the file, the entry (or the limit)
and the fault, and quickly; the packaged and generated plans still load unchanged.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from uav_envs.maps import FloorPlan, MapError, load_floor_plan, loader, packaged_floor_plans, schema
from uav_envs.maps.compile import FLOOR_MARGIN
from uav_envs.maps.generator import generate_floor_plan
from uav_envs.maps.texture import floor_texture

#: A valid room 6 m x 4 m with one start and one goal, which each case breaks.
BASE: dict[str, Any] = {
    "name": "base",
    "bounds": {"x": [0.2, 5.8], "y": [0.2, 3.8], "height": [0.0, 2.5]},
    "walls": [
        {
            "points": [[-0.1, -0.1], [6.1, -0.1], [6.1, 4.1], [-0.1, 4.1], [-0.1, -0.1]],
            "thickness": 0.2,
            "height": 3.0,
        }
    ],
    "starts": {"hover": {"position": [1.0, 1.0], "height": 1.0}},
    "goals": {"target": {"position": [5.0, 3.0], "height": 1.0}},
}


def _doc(**changes: Any) -> dict[str, Any]:
    doc = copy.deepcopy(BASE)
    doc.update(changes)
    return doc


def _refused(path: Path, *needles: str, seconds: float = 2.0) -> str:
    """Load ``path``, expect a one-line MapError naming the file and each needle, within ``seconds``."""
    t0 = time.perf_counter()
    with pytest.raises(MapError) as info:
        load_floor_plan(path)
    elapsed = time.perf_counter() - t0
    msg = str(info.value)
    assert elapsed < seconds, f"took {elapsed:.1f} s"
    assert "\n" not in msg and len(msg) < 500, msg
    assert msg.startswith(str(path)), msg
    for needle in needles:
        assert needle in msg, msg
    return msg


def _write(tmp_path: Path, text: str | bytes, name: str = "plan.yaml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def test_base_plan_loads(tmp_path: Path) -> None:
    plan = load_floor_plan(_write(tmp_path, yaml.safe_dump(BASE)))
    assert plan.name == "base" and set(plan.starts) == {"hover"}


def test_nested_aliases_are_refused_at_once(tmp_path: Path) -> None:
    """The 545-byte "billion laughs" plan: 7 levels of 9 aliases each (9**7 = 4.8 million strings)."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 8):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    body = yaml.safe_dump({k: v for k, v in BASE.items() if k != "name"})
    path = _write(tmp_path, "\n".join(lines) + "\nname: *a7\n" + body)
    _refused(path, "aliases", "line 1, column 5: the value anchored here")


def test_a_single_alias_or_merge_key_is_refused(tmp_path: Path) -> None:
    body = yaml.safe_dump({k: v for k, v in BASE.items() if k != "goals"})
    path = _write(tmp_path, body + "goals:\n  g: &g {position: [5, 3], height: 1}\n  h: *g\n")
    _refused(path, "aliases")
    path = _write(tmp_path, body + "goals:\n  g: &g {position: [5, 3], height: 1}\n  h: {<<: *g}\n")
    _refused(path, "aliases")


def test_long_values_are_cut_in_messages() -> None:
    with pytest.raises(MapError) as info:
        FloorPlan.from_dict(_doc(name=[["lol"] * 1000] * 1000))
    msg = str(info.value)
    assert msg.startswith("<dict>: name: expected a non-empty string") and msg.endswith("...")
    assert len(msg) < 200


def test_file_over_the_size_limit_is_refused_unread(tmp_path: Path) -> None:
    comments = "# padding\n" * (schema.MAX_WALLS * 200)  # 2 MB of comments
    path = _write(tmp_path, yaml.safe_dump(BASE) + comments)
    assert path.stat().st_size > loader.MAX_PLAN_BYTES
    _refused(path, f"over the limit of {loader.MAX_PLAN_BYTES} bytes", seconds=0.5)


def test_a_plan_just_under_the_size_limit_loads_quickly(tmp_path: Path) -> None:
    comments = "# padding\n" * ((loader.MAX_PLAN_BYTES - 2000) // 10)
    path = _write(tmp_path, yaml.safe_dump(BASE) + comments)
    t0 = time.perf_counter()
    assert load_floor_plan(path).name == "base"
    assert time.perf_counter() - t0 < 3.0


def test_the_c_loader_is_used_and_agrees_with_the_python_one() -> None:
    if yaml.__with_libyaml__:
        assert issubclass(loader._YamlLoader, yaml.CSafeLoader)
    for name in packaged_floor_plans():
        text = (Path(__file__).parents[2] / "maps" / f"{name}.yaml").read_text()
        assert loader.parse_yaml(text) == yaml.load(text, Loader=yaml.SafeLoader)


def _many(n: int, item: Any) -> list[Any]:
    return [copy.deepcopy(item) for _ in range(n)]


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"obstacles": _many(schema.MAX_SOLIDS + 1, {})}, f"{schema.MAX_SOLIDS + 1} pillars and obstacles"),
        ({"walls": _many(schema.MAX_WALLS + 1, {})}, f"over the limit of {schema.MAX_WALLS}"),
        (
            {"walls": [{"points": [[0, 0]] * (schema.MAX_WALL_POINTS + 1), "height": 1}]},
            f"wall points in all, over the limit of {schema.MAX_WALL_POINTS}",
        ),
        (
            {
                "walls": [
                    {"points": [[0, 0], [1, 0]], "height": 1, "openings": [{}] * (schema.MAX_OPENINGS + 1)}
                ]
            },
            f"openings in all, over the limit of {schema.MAX_OPENINGS}",
        ),
        (
            {"waypoints": {"p": [[1, 1, 1]] * (schema.MAX_WAYPOINT_POINTS + 1)}},
            f"waypoints in all, over the limit of {schema.MAX_WAYPOINT_POINTS}",
        ),
        (
            {"goals": {f"g{i}": {"position": [5, 3], "height": 1} for i in range(schema.MAX_NAMED + 1)}},
            f"goals: {schema.MAX_NAMED + 1} entries, over the limit of {schema.MAX_NAMED}",
        ),
    ],
)
def test_plans_over_the_size_limits_are_refused_before_parsing(changes: dict[str, Any], needle: str) -> None:
    t0 = time.perf_counter()
    with pytest.raises(MapError, match=r"^<dict>: ") as info:
        FloorPlan.from_dict(_doc(**changes))
    assert needle in str(info.value) and "\n" not in str(info.value)
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("cell", [0.001, 0.01, 0.019])
def test_tiny_texture_cells_are_refused_at_load(cell: float) -> None:
    t0 = time.perf_counter()
    with pytest.raises(MapError, match=r"floor_texture.cell: cell .* texture rectangles"):
        FloorPlan.from_dict(_doc(floor_texture={"cell": cell}))
    assert time.perf_counter() - t0 < 1.0


def test_texture_cell_limit_follows_the_floor_area() -> None:
    """1.2 * area / cell**2 rectangles over the floor slab (the bounds plus the floor margin)."""
    x0, x1, y0, y1 = -FLOOR_MARGIN, 100 + FLOOR_MARGIN, -FLOOR_MARGIN, 50 + FLOOR_MARGIN
    smallest = math.sqrt(1.2 * (x1 - x0) * (y1 - y0) / schema.MAX_TEXTURE_RECTANGLES)
    big = _doc(bounds={"x": [0, 100], "y": [0, 50], "height": [0, 2.5]})
    big["walls"] = [{"points": [[-0.2, -0.2], [100.2, -0.2]], "height": 3.0}]
    FloorPlan.from_dict({**big, "floor_texture": {"cell": smallest * 1.001}})
    with pytest.raises(MapError, match=rf"cell >= {smallest:.3g} m here"):
        FloorPlan.from_dict({**big, "floor_texture": {"cell": smallest * 0.999}})
    # A 1 m x 1 m room (a 5 m x 5 m floor slab): 75,000 rectangles at the smallest cell.
    tiny = _doc(bounds={"x": [0, 1], "y": [0, 1], "height": [0, 2.5]}, walls=[], goals={})
    tiny["starts"] = {"s": {"position": [0.5, 0.5], "height": 1.0}}
    plan = FloorPlan.from_dict({**tiny, "floor_texture": {"cell": schema.MIN_TEXTURE_CELL}})
    assert plan.floor_texture["cell"] == schema.MIN_TEXTURE_CELL
    with pytest.raises(MapError, match=r"need cell >= 0.02 m"):
        FloorPlan.from_dict({**tiny, "floor_texture": {"cell": 0.019}})


def test_floor_texture_refuses_a_directly_built_plan_with_a_tiny_cell() -> None:
    plan = FloorPlan.from_dict(_doc())
    tiny = dataclasses.replace(plan, floor_texture={"seed": 0.0, "cell": 0.001})
    with pytest.raises(MapError, match="over the limit of"):
        floor_texture(tiny)


@pytest.mark.parametrize(
    ("text_or_bytes", "needles"),
    [
        (yaml.safe_dump(_doc(ceiling=10**400)), ("ceiling: number too large",)),
        (yaml.safe_dump(_doc(wall_angle_deg=1.0e-320)), ("wall_angle_deg: must divide 90",)),
        (
            yaml.safe_dump(_doc(floor_texture={"seed": 10**400})),
            ("floor_texture.seed: must be a non-negative integer at most 2**53",),
        ),
        (b"name: caf\xe9\n", ("not UTF-8 text (byte 9",)),
        ("name: " + "[" * 5000 + "]" * 5000 + "\n", ("line 1, column",)),
        (
            "name:\n" + "".join("  " * i + "- \n" for i in range(1, 200)),
            (f"deeper than {loader.MAX_PLAN_NESTING}",),
        ),
        (
            "name: [1, 2\nbounds: {x: [0, 1]\n",
            ("not valid YAML: line 2, column 7: while parsing a flow sequence: did not find",),
        ),
        ("name: x\n  bad: indent\n", ("not valid YAML: line 2, column",)),
        ("a: !!python/object:os.system {}\n", ("not valid YAML: line 1, column 4",)),
    ],
)
def test_odd_files_give_one_line_map_errors(
    tmp_path: Path, text_or_bytes: str | bytes, needles: tuple[str, ...]
) -> None:
    _refused(_write(tmp_path, text_or_bytes), *needles)


def test_a_start_in_a_narrow_gap_is_refused_naming_it(tmp_path: Path) -> None:
    """A start in a 2 cm gap between two pillars lies 1 cm from each: inside any airframe."""
    pillars = [
        {"name": "left", "shape": "box", "center": [2.0, 1.0], "size": [0.98, 0.98], "height": 3.0},
        {"name": "right", "shape": "box", "center": [3.0, 1.0], "size": [0.98, 0.98], "height": 3.0},
    ]
    doc = _doc(pillars=pillars, starts={"gap": {"position": [2.5, 1.0], "height": 1.0}})
    with pytest.raises(
        MapError, match=r"^<dict>: starts.gap: position \[2.5, 1.0, 1.0\] is 0.010 m from pillar"
    ):
        FloorPlan.from_dict(doc)
    doc = _doc(
        pillars=pillars,
        goals={
            "far": {"position": [5.0, 3.0], "height": 1.0},
            "gap": {"position": [2.0, 1.6], "height": 1.0},
        },
    )
    with pytest.raises(MapError, match=r"goals.gap: .* m from pillar 'left'"):
        FloorPlan.from_dict(doc)
    # Over the top of a low obstacle, or with the clearance, the same place is fine.
    low = [{"name": "bench", "shape": "box", "center": [2.0, 1.0], "size": [1.0, 0.98], "z": [0.0, 0.4]}]
    FloorPlan.from_dict(_doc(obstacles=low, starts={"s": {"position": [2.0, 1.0], "height": 1.0}}))
    clear = 0.49 + schema.POINT_CLEARANCE + 0.01  # half the pillar, the clearance, 1 cm
    FloorPlan.from_dict(
        _doc(pillars=pillars[:1], starts={"s": {"position": [2.0, 1.0 + clear], "height": 1.0}})
    )


def test_all_packaged_and_50_generated_plans_still_load() -> None:
    for name in packaged_floor_plans():
        plan = load_floor_plan(name)
        assert FloorPlan.from_dict(plan.to_dict()).to_dict() == plan.to_dict()
    for seed in range(50):
        plan = generate_floor_plan(seed=seed)
        assert FloorPlan.from_dict(plan.to_dict(), source=f"<seed {seed}>").to_dict() == plan.to_dict()


def test_a_key_given_twice_is_refused_with_both_lines(tmp_path: Path) -> None:
    # YAML keeps the last of two equal keys without a word: the plan would silently lose one.
    text = yaml.safe_dump(BASE, sort_keys=False)
    path = _write(tmp_path, text + f"name: {BASE['name']}_again\n")
    with pytest.raises(
        MapError, match=r"the key 'name' is given twice in one mapping \(first at line 1, column 1\)"
    ):
        load_floor_plan(path)
    flow = _write(
        tmp_path, text.replace("starts:\n", "starts:\n  twice: {position: [1, 1], position: [2, 2]}\n")
    )
    with pytest.raises(MapError, match=r"the key 'position' is given twice"):
        load_floor_plan(flow)


def test_solids_of_the_same_name_are_refused(tmp_path: Path) -> None:
    pillar = {"name": "p", "shape": "box", "center": [4.0, 4.0], "size": [0.4, 0.4], "height": 1.0}
    other = {**copy.deepcopy(pillar), "center": [5.0, 5.0]}
    for changes, where in (
        ({"pillars": [pillar, other]}, "pillars[1].name"),
        ({"pillars": [pillar], "obstacles": [other]}, "obstacles[0].name"),
    ):
        path = _write(tmp_path, yaml.safe_dump({**BASE, **changes}))
        with pytest.raises(MapError, match=re.escape(where) + r".*'p' is already the name of pillars\[0\]"):
            load_floor_plan(path)


def test_numbers_in_exponent_form_are_numbers() -> None:
    # YAML 1.1 reads 2e-1 and 1.5e3 as strings; YAML 1.2 and most writers mean numbers.
    doc = loader.parse_yaml("a: 2e-1\nb: 1.5e3\nc: -3E+2\nd: .5e1\ne: '2e-1'\nf: e5\ng: 10\n")
    assert doc == {"a": 0.2, "b": 1500.0, "c": -300.0, "d": 5.0, "e": "2e-1", "f": "e5", "g": 10}


def test_text_that_reads_as_a_number_is_quoted_when_saved(tmp_path: Path) -> None:
    from uav_envs.maps.loader import save_floor_plan

    # A plan named 1e3 keeps its name through a save and a load: the writer quotes it.
    plan = load_floor_plan(
        _write(tmp_path, yaml.safe_dump(BASE).replace(f"name: {BASE['name']}", "name: '1e3'"))
    )
    saved = save_floor_plan(plan, tmp_path / "saved.yaml")
    assert "name: '1e3'" in saved.read_text()
    assert load_floor_plan(saved).name == "1e3"


def test_equal_keys_of_different_types_are_two_keys() -> None:
    assert loader.parse_yaml("1: a\n'1': b\n") == {1: "a", "1": "b"}
