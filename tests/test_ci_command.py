"""CI (``.ci/run``) runs the README's test command, string for string."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV = "python3 -m venv .venv && . .venv/bin/activate && "


def test_ci_runs_the_readme_test_command() -> None:
    """The README's test command is the fresh venv of ``.ci/run`` followed by the command it runs."""
    lines = (ROOT / ".ci/run").read_text().splitlines()
    script = [line for line in lines if line and not line.startswith("#")]
    ci_command = script[-1]
    readme = [line for line in (ROOT / "README.md").read_text().splitlines() if "pytest" in line]
    assert ci_command.startswith("pip install torch==2.13.0") and "pytest" in ci_command
    assert VENV + ci_command in readme, f"README has no line {VENV + ci_command!r}"
    assert "python3 -m venv .venv" in script and ". .venv/bin/activate" in script
