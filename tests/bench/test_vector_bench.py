"""bench.vector_bench: the profile's components name real functions and each of them is seen."""

from __future__ import annotations

import re
from pathlib import Path

import pybullet

from bench.vector_bench import COMPONENTS, profile

ROOT = Path(__file__).resolve().parents[2]


def test_components_name_existing_functions() -> None:
    # A renamed function would silently drop out of the breakdown: each entry must exist.
    for component, entries in COMPONENTS.items():
        for suffix, name in entries:
            if suffix == "~":  # a built-in: one of PyBullet's functions
                assert name.startswith("<built-in method pybullet.") and name.endswith(">"), name
                assert callable(getattr(pybullet, name[len("<built-in method pybullet.") : -1])), name
                continue
            source = (ROOT / suffix.lstrip("-=")).read_text()
            assert re.search(rf"^\s*def {name}\(", source, re.MULTILINE), (component, suffix, name)


def test_profile_sees_every_component() -> None:
    text = profile(n=2, steps=4, top=0)
    shares = {
        m.group(2): float(m.group(1)) for m in re.finditer(r"^\s+(-?[\d.]+) %  (.+)$", text, re.MULTILINE)
    }
    assert set(COMPONENTS) <= set(shares)
    for component in COMPONENTS:
        assert shares[component] > 0.0, (component, text)
    assert abs(sum(shares.values()) - 100.0) < 0.5


def test_summary_reads_each_figure_against_its_target() -> None:
    from bench.vector_bench import TARGETS, summary

    # The figures of the idle run in docs/environments.md: the scan's target met, the others not.
    figures = {
        "vector_n16_speedup": 1.597,
        "vector_2x16_speedup": 3.95,
        "vector_scan_embree_speedup": 21.257,
        "vector_ceiling_speedup": 5.157,
        "vector_floor_us": 143.102,
        "vector_single_cpu_step_us": 737.954,
    }
    lines = summary(figures)
    assert len(lines) == len(TARGETS) + 1
    assert lines[0] == "16 vehicles in one process, times one environment: 1.60 (target at least 6: not met)"
    assert lines[1].endswith("3.95 (target at least 10: not met)")
    assert lines[2].endswith("21.26 (target at least 10: met)")
    assert lines[3] == (
        "ceiling of the engine-and-cast floor: 5.16 times one environment "
        "(143 us a vehicle step against 738 us)"
    )
    # A target exactly reached is met; figures a run did not measure give no line.
    assert summary({"vector_n16_speedup": 6.0}) == [
        "16 vehicles in one process, times one environment: 6.00 (target at least 6: met)"
    ]
    assert summary({}) == []


def test_engine_costs_time_a_flying_vehicle_and_a_resting_one() -> None:
    from bench.vector_bench import engine_costs

    # The floor's engine figure is the benchmark's case, a vehicle in the air; the resting case
    # touches the floor. Each is checked by the contacts PyBullet reports after its timing.
    figures = engine_costs(repeats=1, n=3, loops=20)
    assert figures["vector_engine_flight_contacts"] == 0.0
    assert figures["vector_engine_resting_contacts"] >= 1.0
    for key in (
        "vector_engine_step_1_us",
        "vector_engine_step_shared3_per_vehicle_us",
        "vector_engine_reads_us",
    ):
        assert figures[key] > 0.0, key
