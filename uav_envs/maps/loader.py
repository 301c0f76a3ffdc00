"""Loading and saving floor plans: packaged names resolve to ``uav_envs.plans``, paths to user files."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from uav_envs.maps.model import FloorPlan
from uav_envs.maps.schema import MapError

_PACKAGE = "uav_envs.plans"


def packaged_floor_plans() -> list[str]:
    """Names of the floor plans shipped with the package, sorted."""
    root = resources.files(_PACKAGE)
    return sorted(p.name[: -len(".yaml")] for p in root.iterdir() if p.name.endswith(".yaml"))


def load_floor_plan(name_or_path: str | Path) -> FloorPlan:
    """Load and validate a floor plan.

    Args:
        name_or_path: A packaged plan name (``"corner"``, see :func:`packaged_floor_plans`) or a
            path to a YAML file.

    Returns:
        The validated plan.

    Raises:
        MapError: If the name is unknown, the file is missing or unreadable, or the plan is
            malformed (the message names the file, the entry and the fault).
    """
    text_source: str
    if (
        isinstance(name_or_path, Path)
        or any(c in str(name_or_path) for c in "/\\")
        or str(name_or_path).endswith((".yaml", ".yml"))
    ):
        path = Path(name_or_path)
        if path.is_dir():
            raise MapError(f"{path}: is a folder, not a floor plan file")
        if not path.is_file():
            raise MapError(f"{path}: floor plan file not found")
        try:
            text = path.read_text()
        except OSError as exc:
            raise MapError(f"{path}: cannot read floor plan ({exc})") from exc
        text_source = str(path)
    else:
        name = str(name_or_path)
        res = resources.files(_PACKAGE).joinpath(f"{name}.yaml")
        if not res.is_file():
            raise MapError(
                f"unknown floor plan {name!r}; packaged plans are {packaged_floor_plans()} "
                "(or give a path to a YAML file)"
            )
        text = res.read_text()
        text_source = f"{name}.yaml (packaged)"
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MapError(f"{text_source}: not valid YAML ({exc})") from exc
    return FloorPlan.from_dict(data, source=text_source)


class _PlanDumper(yaml.SafeDumper):
    """Writes lists of numbers (and lists of such lists, as wall points) on one line."""


def _represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> yaml.Node:
    def flat(v: Any) -> bool:
        return isinstance(v, int | float | str | bool) or (
            isinstance(v, list) and all(isinstance(u, int | float) for u in v)
        )

    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=all(flat(v) for v in data))


_PlanDumper.add_representer(list, _represent_list)


def dump_floor_plan(plan: FloorPlan) -> str:
    """The plan as YAML text (the format of ``docs/floor_plans.md``), from :meth:`FloorPlan.to_dict`."""
    header = f"# Floor plan '{plan.name}' written from {plan.source}.\n"
    body = yaml.dump(plan.to_dict(), Dumper=_PlanDumper, sort_keys=False, allow_unicode=True, width=110)
    return header + body


def save_floor_plan(plan: FloorPlan, path: str | Path) -> Path:
    """Write a plan (a generated one, say) as a YAML file that :func:`load_floor_plan` reads back.

    Loading the file gives a plan with the same :meth:`FloorPlan.to_dict` and solids.

    Args:
        plan: The plan.
        path: Target file; a missing ``.yaml`` suffix is added.

    Returns:
        The path written.
    """
    path = Path(path)
    if path.suffix not in (".yaml", ".yml"):
        path = path.with_name(path.name + ".yaml")
    path.write_text(dump_floor_plan(plan))
    return path
