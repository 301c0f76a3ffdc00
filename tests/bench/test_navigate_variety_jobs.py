"""``python -m bench.navigate_variety --jobs N``: the cases flown in N processes score as in one.

Each case builds its own environment, so the order of flights does not matter; one process
flying the cases in turn is the independent answer.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bench.navigate_variety import main


def test_jobs_fly_the_cases_of_one_process(tmp_path: Path) -> None:
    # A fixed plan (the corner case, built before it is sent) and a drawn one (generated).
    common = ["--airframes", "quadrotor", "--agents", "oracle", "--groups", "corners,generated"]
    common += ["--seeds", "500", "--duration", "2", "--no-progress"]
    assert main([*common, "--jobs", "1", "--json", str(tmp_path / "one.json")]) == 0
    assert main([*common, "--jobs", "2", "--json", str(tmp_path / "two.json")]) == 0
    one = json.loads((tmp_path / "one.json").read_text())
    two = json.loads((tmp_path / "two.json").read_text())
    assert [e["name"] for e in one["episodes"]] == ["corner/500", "16x12/500"]
    assert one == two


def test_jobs_below_one_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--jobs", "0"])
    assert "--jobs must be at least 1, got 0" in capsys.readouterr().err
