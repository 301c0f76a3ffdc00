"""Parameter files: every entry carries its value, its unit and its source, or the file is rejected."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from uav_envs.params import ParameterError, load_params, param


@dataclass(frozen=True)
class _Params:
    mass: float = param("kg")
    offset: float = param("m", "any")


GOOD = """
mass: {value: 1.5, unit: kg, source: Table 4.2}
offset: {value: -0.1, unit: m, source: measured}
"""


OFFSET = "\noffset: {value: 0, unit: m, source: x}"


def _load(tmp_path: Path, text: str) -> _Params:
    path = tmp_path / "params.yaml"
    path.write_text(text)
    return load_params(_Params, path)


def test_a_complete_file_loads(tmp_path: Path) -> None:
    assert _load(tmp_path, GOOD) == _Params(mass=1.5, offset=-0.1)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("mass: 1.5" + OFFSET, "'mass' must be a mapping"),
        ("mass: {value: 977, units: g, source: x}" + OFFSET, "unknown key"),
        ("mass: {value: 1.5, unit: kg}" + OFFSET, "has no ['source']"),
        ("mass: {value: 1.5, source: x}" + OFFSET, "has no ['unit']"),
        ("mass: {value: 1.5, unit: g, source: x}" + OFFSET, "expected 'kg'"),
        ("mass: {value: 1.5, unit: kg, source: ''}" + OFFSET, "empty 'source'"),
        ("mass: {value: -1, unit: kg, source: x}" + OFFSET, "must be positive"),
        ("mass: {value: 1.5, unit: kg, source: x}", "missing parameter(s) ['offset']"),
    ],
)
def test_malformed_entries_are_rejected_naming_file_and_entry(
    tmp_path: Path, text: str, message: str
) -> None:
    with pytest.raises(ParameterError) as err:
        _load(tmp_path, text)
    assert message in str(err.value)
    assert str(tmp_path / "params.yaml") in str(err.value)
