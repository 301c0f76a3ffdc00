"""The benchmark command: one flat JSON object of named figures (values are not checked: timing
belongs to the benchmarks, not to tests)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bench.run import main


def test_world_suite_writes_flat_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "bench.json"
    assert main(["--suite", "world", "--suite", "maps", "--repeats", "1", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    expected = {
        "laser_urg04lx_fast_ms",
        "laser_urg04lx_pybullet_ms",
        "laser_utm30lx_fast_ms",
        "laser_utm30lx_pybullet_ms",
        "laser_urg04lx_speedup",
        "laser_utm30lx_speedup",
        "physics_step_ms",
        "plan_generate_16x12_ms",
        "plan_generate_20x18_ms",
    }
    assert set(figures) == expected
    assert all(isinstance(v, float) and v > 0.0 for v in figures.values())
    ratio = figures["laser_utm30lx_pybullet_ms"] / figures["laser_utm30lx_fast_ms"]
    assert figures["laser_utm30lx_speedup"] == pytest.approx(ratio)
    printed = capsys.readouterr().out
    assert all(name in printed for name in expected)


def test_unknown_suite_is_rejected(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--suite", "nope"])
    assert "invalid choice" in capsys.readouterr().err
