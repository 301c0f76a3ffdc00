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
    names = {"env_step", "velocity_command", "velocity_command_coaxial", "position_command"}
    names |= {"laser_sectors", "laser_lines_corners", "estimated_state"}
    names |= {"velocity_command_corner", "velocity_command_map"}
    assert set(out) == {f"wrappers_{n}_ms" for n in names}
    assert all(math.isfinite(v) and v >= 0.0 for v in out.values())
    assert out["wrappers_env_step_ms"] > 0.0
