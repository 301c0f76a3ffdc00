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
