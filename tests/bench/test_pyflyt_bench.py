"""bench.pyflyt_bench: without PyFlyt it says so and gives QuadHover-v0's figures only; the ratios,
the control rates and the reset accounting checked on a stand-in second environment.

PyFlyt itself is not installed for the tests (its import is made to fail here even where it is)."""

from __future__ import annotations

import os
import sys

import gymnasium
import pytest

from bench import pyflyt_bench
from bench.pyflyt_bench import UAV_ID, Contender, benchmarks, compare, uav_contender


def test_without_pyflyt_only_quadhover_figures(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # A None entry in sys.modules makes the import raise ImportError, installed or not.
    monkeypatch.setitem(sys.modules, "PyFlyt", None)
    monkeypatch.setitem(sys.modules, "PyFlyt.gym_envs", None)
    figures = benchmarks(repeats=1, steps=10, warmup=1)
    assert figures["pyflyt_installed"] == 0.0
    assert not any("quadx" in key or "speedup" in key for key in figures), figures
    for key in ("steps_per_s", "cpu_steps_per_s", "step_only_cpu_steps_per_s", "reset_ms"):
        assert figures[f"pyflyt_uav_{key}"] > 0.0, key
    env = gymnasium.make(UAV_ID)
    try:
        # The rate read from the environment's clock is the control rate it was made with.
        assert figures["pyflyt_uav_control_hz"] == pytest.approx(env.unwrapped.control_hz)  # type: ignore[attr-defined]
    finally:
        env.close()
    assert figures["pyflyt_uav_episodes_per_run"] == 0.0
    printed = capsys.readouterr().out.splitlines()
    assert [line for line in printed if "PyFlyt" in line] == [
        f"PyFlyt is not installed: no PyFlyt/QuadX-Hover-v4 figures "
        f"(QuadHover-v0 alone: {figures['pyflyt_uav_steps_per_s']:.0f} steps/s)"
    ]


def test_ratios_rates_and_resets_on_a_stand_in() -> None:
    # QuadHover-v0 at 25 Hz with 5-step episodes in PyFlyt's place: 12 steps end 2 episodes.
    stand_in = Contender(
        name="quadx",
        make=lambda: gymnasium.make(UAV_ID, control_hz=25, max_episode_steps=5),
        centre=uav_contender().centre,
        clock=lambda env, info: float(info["t"]),
    )
    figures = compare(repeats=1, steps=12, warmup=1, contenders=(uav_contender(), stand_in))
    assert figures["pyflyt_uav_control_hz"] == pytest.approx(50.0)
    assert figures["pyflyt_quadx_control_hz"] == pytest.approx(25.0)
    assert figures["pyflyt_quadx_episodes_per_run"] == 2.0
    assert figures["pyflyt_uav_episodes_per_run"] == 0.0
    # Without the resets' time a run is faster; without resets it is the same.
    assert figures["pyflyt_quadx_step_only_cpu_steps_per_s"] > figures["pyflyt_quadx_cpu_steps_per_s"]
    assert figures["pyflyt_uav_step_only_cpu_steps_per_s"] == figures["pyflyt_uav_cpu_steps_per_s"]
    # One repeat: the median ratio is the ratio of the two rates; a 25 Hz step covers twice the time.
    speedup = figures["pyflyt_uav_steps_per_s"] / figures["pyflyt_quadx_steps_per_s"]
    assert figures["pyflyt_speedup"] == pytest.approx(speedup)
    cpu = figures["pyflyt_uav_cpu_steps_per_s"] / figures["pyflyt_quadx_cpu_steps_per_s"]
    assert figures["pyflyt_cpu_speedup"] == pytest.approx(cpu)
    assert figures["pyflyt_sim_time_speedup"] == pytest.approx(speedup / 2.0)
    assert figures["pyflyt_sim_time_cpu_speedup"] == pytest.approx(cpu / 2.0)


def test_bad_counts_are_rejected() -> None:
    with pytest.raises(ValueError, match="repeats and steps"):
        compare(repeats=0, steps=10, contenders=())


def test_silenced_stdout_drops_only_what_is_written_inside(capfd: pytest.CaptureFixture[str]) -> None:
    os.write(1, b"before\n")
    with pyflyt_bench._silenced_stdout(True):
        os.write(1, b"argv[0]=\n")  # what PyBullet prints from C at a connect
    os.write(1, b"after\n")
    assert capfd.readouterr().out == "before\nafter\n"
