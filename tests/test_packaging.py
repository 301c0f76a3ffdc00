"""Packaging: every package folder is installed, and the data files travel inside the wheel."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _package_dirs() -> set[str]:
    found = set()
    for top in ("uav_envs", "baselines", "bench"):
        for init in (ROOT / top).rglob("__init__.py"):
            found.add(".".join(init.parent.relative_to(ROOT).parts))
    return found


# What a wheel build reads from the source tree (pyproject.toml's packages, package-dir and readme).
_SOURCES = ("pyproject.toml", "README.md", "LICENSE", "uav_envs", "baselines", "bench", "maps")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A wheel built from a copy of the sources.

    Building from a copy keeps setuptools' ``build/`` folder private to this worker: two xdist
    workers building from the repository itself at the same time race on ``build/bdist.*``.
    """
    source = tmp_path_factory.mktemp("source")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc", "*.egg-info")
    for name in _SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, source / name, ignore=ignore)
        elif path.exists():
            shutil.copy2(path, source / name)
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(source)],
        check=True,
    )
    (built,) = out.glob("uav_envs-*.whl")
    return built


def test_every_package_folder_is_listed() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    assert _package_dirs() <= listed, f"not listed in pyproject.toml: {sorted(_package_dirs() - listed)}"
    assert config["package-dir"]["uav_envs.plans"] == "maps"


@pytest.mark.slow
def test_wheel_contains_plans_and_parameter_files(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    plans = {p.name for p in (ROOT / "maps").glob("*.yaml")}
    assert plans, "no packaged floor plans"
    for plan in plans:
        assert f"uav_envs/plans/{plan}" in names
    for yaml_file in (ROOT / "uav_envs").rglob("*.yaml"):
        assert yaml_file.relative_to(ROOT).as_posix() in names


@pytest.mark.slow
def test_installed_wheel_works_from_any_directory(wheel: Path, tmp_path: Path) -> None:
    """A non-editable install finds its plans and parameter files through importlib.resources."""
    site = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
        check=True,
    )
    script = (
        "import uav_envs, baselines\n"
        "from uav_envs.maps import load_floor_plan, packaged_floor_plans\n"
        "from uav_envs.vehicles.coaxial import CoaxialHelicopter\n"
        "from uav_envs.vehicles.quadrotor import Quadrotor\n"
        f"assert uav_envs.__file__.startswith({str(site)!r}), uav_envs.__file__\n"
        "assert 'corner' in packaged_floor_plans()\n"
        "print(load_floor_plan('corner').name, CoaxialHelicopter().mass, Quadrotor().mass)\n"
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = subprocess.run(
        [sys.executable, "-c", script],
        cwd=elsewhere,
        env={**os.environ, "PYTHONPATH": str(site)},
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    assert out.split()[-1] == "2.9"  # the quadrotor's take-off mass, from its packaged parameters
