"""``uav-evaluate --jobs``: the episodes shared over processes give the report of one process.

Each worker builds the environment and the agent once and flies the episodes it is given, each
reset with its own seed; the serial run, where one environment flies them all in turn, is the
independent answer (an episode does not depend on those flown before it).
"""

from __future__ import annotations

import math
from typing import Any

import pytest

from baselines import evaluate


def _same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Equal dicts, a NaN equal to a NaN (the figures a task does not have)."""

    def equal(x: Any, y: Any) -> bool:
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            return True
        return bool(x == y)

    return a.keys() == b.keys() and all(equal(a[k], b[k]) for k in a)


def test_episodes_over_two_processes_give_the_serial_report() -> None:
    # Navigate: each episode a new generated plan, so the plan returned must be the last one's.
    env_id, agent = "uav_envs/QuadNavigate-v0", "quadrotor-navigate-sensors"
    serial, serial_logs, _, serial_plan, hz = evaluate.evaluate(env_id, agent, 3, seed=4, duration=3.0)
    shared, logs, frames, plan, shared_hz = evaluate.evaluate(env_id, agent, 3, seed=4, duration=3.0, jobs=2)
    assert [e["seed"] for e in shared["episodes"]] == [4, 5, 6]
    assert all(_same(a, b) for a, b in zip(serial["episodes"], shared["episodes"], strict=True))
    assert _same(serial["summary"], shared["summary"])
    assert {k: v for k, v in serial.items() if k not in ("episodes", "summary")} == {
        k: v for k, v in shared.items() if k not in ("episodes", "summary")
    }
    for a, b in zip(serial_logs, logs, strict=True):
        assert a.seed == b.seed and (a.arrays()[1] == b.arrays()[1]).all()
    assert [s.polygon().wkt for s in plan.solids] == [s.polygon().wkt for s in serial_plan.solids]
    assert frames == [] and shared_hz == hz


def test_jobs_is_checked_before_anything_flies() -> None:
    with pytest.raises(evaluate.EvaluationError, match="--jobs must be at least 1, got 0"):
        evaluate.evaluate("uav_envs/CoaxialHover-v0", "coaxial-hover-oracle", 2, jobs=0)
    with pytest.raises(evaluate.EvaluationError, match="--jobs: a video is rendered in one process"):
        evaluate.evaluate("uav_envs/CoaxialHover-v0", "coaxial-hover-oracle", 2, video=True, jobs=2)


def test_the_command_names_a_bad_jobs_value(capsys: pytest.CaptureFixture[str]) -> None:
    assert evaluate.main(["--jobs", "0", "--episodes", "1", "--no-progress"]) == 2
    assert "uav-evaluate: error: --jobs must be at least 1, got 0" in capsys.readouterr().err
