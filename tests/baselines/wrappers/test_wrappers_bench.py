"""The wrapper benchmark runs through ``uav-bench`` and reports every figure."""

from __future__ import annotations

import math

import pytest

from bench.run import SUITES


@pytest.mark.slow
def test_wrappers_suite_reports_every_figure(monkeypatch: pytest.MonkeyPatch) -> None:
    import bench.wrappers_bench as wb

    assert "bench.wrappers_bench" in SUITES
    monkeypatch.setattr(wb, "STEPS", 3)
    out = wb.benchmarks(repeats=1)
    cases = {"velocity_command", "velocity_command_coaxial", "position_command"}
    cases |= {"laser_sectors", "laser_lines_corners", "estimated_state"}
    cases |= {"velocity_command_corner", "velocity_command_map"}
    split = ("velocity_command_map", "map_estimated_state", "map_estimated_state_coaxial")
    cases |= set(split) | {"odometry_estimated_state", "odometry_estimated_state_coaxial"}
    cases |= {f"agent_{a}" for a in wb.AGENTS}
    names = {"env_step_ms"}
    names |= {f"{c}_{s}" for c in split for s in ("localization_ms", "rest_ms", "rest_per_env_step")}
    names |= {f"{c}_{s}" for c in split for s in ("mean_ms", "mean_env_step_ms")}
    names |= {f"{c}_{s}" for c in cases for s in ("ms", "env_step_ms", "per_env_step")}
    assert set(out) == {f"wrappers_{n}" for n in names}
    assert all(math.isfinite(v) and v >= 0.0 for v in out.values())
    for c in cases:
        assert out[f"wrappers_{c}_per_env_step"] == pytest.approx(
            out[f"wrappers_{c}_ms"] / out[f"wrappers_{c}_env_step_ms"]
        )
    for c in split:
        localization = out[f"wrappers_{c}_localization_ms"]
        if c.endswith("coaxial"):  # its scans come on about one step in five: the median may be 0
            assert 0.0 <= localization <= out[f"wrappers_{c}_ms"]
        else:
            assert 0.0 < localization <= out[f"wrappers_{c}_ms"]
        assert out[f"wrappers_{c}_mean_ms"] > 0.0
    text = wb.table(out)
    assert text.count("of which localization") == len(split)
    # header, a row per case, per split case its localization, rest and mean
    assert text.count("\n") == len(cases) + 3 * len(split)


def test_table_gives_the_verdict_against_one_environment_step() -> None:
    import bench.wrappers_bench as wb

    figures = {
        "wrappers_a_ms": 0.5,
        "wrappers_a_env_step_ms": 1.0,
        "wrappers_a_per_env_step": 0.5,
        "wrappers_b_ms": 3.0,
        "wrappers_b_env_step_ms": 1.5,
        "wrappers_b_per_env_step": 2.0,
    }
    rows = wb.table(figures).splitlines()
    assert rows[1].split()[0] == "a" and rows[1].endswith("within one env step")
    assert rows[2].split()[0] == "b" and rows[2].endswith("over (2.0 env steps)")
