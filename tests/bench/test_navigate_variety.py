"""The Navigate variety sweep's scoring (bench/navigate_variety.py): pure functions, no flight."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bench.navigate_variety import PACKAGED, build_cases, episode_score, markdown_table, summarise


def test_episode_score_measures_the_estimate_against_the_truth() -> None:
    truth = np.column_stack([np.linspace(0.0, 4.0, 5), np.zeros(5)])
    estimate = truth + np.array([[0.0, 0.0], [0.3, 0.4], [0.0, 0.1], [0.0, 0.2], [0.0, 0.0]])
    s = episode_score(True, False, 12.5, truth, estimate)
    assert s["success"] and not s["collision"] and s["time"] == 12.5
    assert s["err_max"] == pytest.approx(0.5)  # the 3-4-5 step
    assert s["err_median"] == pytest.approx(0.1)
    failed = episode_score(False, True, 7.0)
    assert failed["time"] is None and failed["err_median"] is None


def test_summarise_pools_successes_times_and_errors() -> None:
    eps = [
        dict(episode_score(True, False, 10.0, np.zeros((2, 2)), np.full((2, 2), 0.1)), name="a"),
        dict(episode_score(True, False, 20.0, np.zeros((2, 2)), np.full((2, 2), 0.3)), name="b"),
        dict(episode_score(False, True, 5.0, np.zeros((2, 2)), np.full((2, 2), 3.0)), name="c"),
    ]
    s = summarise(eps)
    assert (s["episodes"], s["success"], s["collisions"]) == (3, 2, 1)
    assert s["time_mean"] == pytest.approx(15.0) and s["time_range"] == (10.0, 20.0)
    assert s["err_median"] == pytest.approx(0.3 * math.sqrt(2.0))
    assert s["err_max"] == pytest.approx(3.0 * math.sqrt(2.0))
    assert s["failed"] == ["c"]
    table = markdown_table([("x-navigate-sensors", "plans", s)])
    assert "| `x-navigate-sensors` | plans | 2/3 | 1 | 15.0 s (10.0-20.0) |" in table
    assert table.endswith("| c |")


def test_the_packaged_cases_start_and_end_in_free_space() -> None:
    """Each packaged case's start and goal lie inside its plan's flight bounds, at least 0.5 m
    from every solid at flight height (the planner would refuse them otherwise)."""
    from baselines.agents.navigate import clearance_grid

    cases = {c.name: c for c in build_cases(["packaged"], [0])}
    assert set(cases) == {name for name, *_ in PACKAGED}
    for name, _, start, goal in PACKAGED:
        plan = cases[name].plan()  # type: ignore[misc]
        assert tuple(plan.start().position) == start[:2]
        assert tuple(next(iter(plan.goals.values()))) == goal
        for x, y, h in (start, goal):
            grid = clearance_grid(plan, h, 0.5)
            assert grid.distance[grid.cell((x, y))] >= 0.5, (name, x, y)


def test_navigate_overrides_are_parsed_as_json_fields_of_the_config() -> None:
    """``--navigate FIELD=VALUE``: JSON values for NavigateConfig fields; an unknown field or a
    value that is not JSON is refused with the field named."""
    from bench.navigate_variety import _config_fields

    assert _config_fields(["face_walls=false", "blind_budget=2.5", "heading_candidates=12"]) == {
        "face_walls": False,
        "blind_budget": 2.5,
        "heading_candidates": 12,
    }
    with pytest.raises(SystemExit, match="no_such_field"):
        _config_fields(["no_such_field=1"])
    with pytest.raises(SystemExit, match="face_walls=yes"):
        _config_fields(["face_walls=yes"])


def test_the_door_and_corner_cases_have_the_door_and_free_ends_they_claim() -> None:
    """Each door plan's opening is as wide as named (the laser-height section through the door's
    middle is free for half the width less 1 mm either side and blocked 1 cm beyond), and every
    door and furnished-corner case starts and ends 0.5 m or more from every solid."""
    from baselines.agents.navigate import clearance_grid

    cases = build_cases(["doors", "corners"], [500, 501])
    assert {c.name.split("/")[0] for c in cases} == {"door1.0", "door1.1", "diag1.1", "corner"}
    for case in cases:
        plan = case.plan()  # type: ignore[misc]
        start, goal = plan.start(), next(iter(plan.goals.values()))
        grid = clearance_grid(plan, 1.0, 0.5)
        for x, y in (start.position, goal[:2]):
            assert grid.distance[grid.cell((x, y))] >= 0.5, (case.name, x, y)
        if case.name.startswith("corner"):
            continue
        width = float(case.name[4:7])
        wall = plan.walls[1]
        (ax, ay), (bx, by) = wall.points[0], wall.points[1]
        opening = wall.openings[0]
        u = np.array([bx - ax, by - ay]) / math.hypot(bx - ax, by - ay)
        mid = np.array([ax, ay]) + (opening.offset + 0.5 * width) * u
        for s, free in ((0.5 * width - 0.001, True), (0.5 * width + 0.01, False)):
            for side in (-1.0, 1.0):
                x, y = mid + side * s * u
                assert plan.is_free((x, y, -1.0)) is free, (case.name, s, side)


def test_plan_only_bounds_the_held_heading_by_every_heading() -> None:
    """``--plan-only`` on the packaged corridor (30 m x 2.5 m, the goal 20 m down it): the flown
    heading is one of the candidates, so the stretch blind at every heading is no longer than the
    one blind at it; on the corridor's centre line the side walls alone fix one direction, so
    most of the route is blind whichever way the laser looks (at least the 20 m less twice the
    3 m reach); one straight leg, so nothing to turn at a corner even with ``leg_headings``."""
    from bench.navigate_variety import plan_only

    case = next(c for c in build_cases(["packaged"], [0]) if c.name == "corridor")
    r = plan_only("coaxial", case, {"leg_headings": True})
    assert r["blind_any_heading"] <= r["blind_flown"]
    assert r["blind_any_heading"] >= 20.0 - 2 * 3.0 - 1.0
    assert r["legs"] == 1 and r["corner_turns_deg"] == {} and r["holds"] == []


def test_bias_summary_by_hand() -> None:
    """Steps 0.02 s apart: the deviation 0.2 falling to 0.11 at step 3, then a blind stretch
    (no fix for steps 5-6) where it grows to 0.15, and fixed again at 0.12 and 0.11. The floor is
    0.11 from 0.06 s; with a fix from then on 0.11, 0.11, 0.12, 0.11 (median 0.11, max 0.12); at
    most 0.15 from then on."""
    from bench.navigate_variety import bias_summary

    t = [0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.14, 0.16]
    sigma = [0.2, 0.16, 0.13, 0.11, 0.11, 0.13, 0.15, 0.12, 0.11]
    inertial = [0.0, 0.0, 0.0, 0.0, 0.0, 0.04, 0.06, 0.0, 0.0]
    b = bias_summary(t, sigma, inertial, 0.02)
    assert b == {
        "start": 0.2,
        "floor": 0.11,
        "floor_t": 0.06,
        "fixed_median": 0.11,
        "fixed_max": 0.12,
        "max_after": 0.15,
    }
    with pytest.raises(ValueError, match="as long"):
        bias_summary([0.0], [0.1, 0.2], [0.0], 0.02)


def test_the_case_options_choose_the_named_groups_seeds_and_limit() -> None:
    import argparse

    from bench.navigate_variety import add_case_arguments, build_cases, selected_cases

    p = argparse.ArgumentParser()
    add_case_arguments(p)
    every = selected_cases(p.parse_args(["--groups", "all", "--seeds", "500-501", "--duration", "30"]))
    five = build_cases(["generated", "sizes", "open", "cluttered", "packaged"], [500, 501])
    assert [c.name for c in every] == [c.name for c in five] and {c.duration for c in every} == {30.0}
    doors = selected_cases(p.parse_args(["--groups", "doors", "--seeds", "502,504", "--only", "1.1"]))
    assert [c.name for c in doors] == ["door1.1/502", "door1.1/504", "diag1.1/502", "diag1.1/504"]
