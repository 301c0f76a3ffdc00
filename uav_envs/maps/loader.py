"""Loading and saving floor plans: packaged names resolve to ``uav_envs.plans``, paths to user files."""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from uav_envs.maps.model import FloorPlan
from uav_envs.maps.schema import MapError, short_repr

_PACKAGE = "uav_envs.plans"


def packaged_floor_plans() -> list[str]:
    """Names of the floor plans shipped with the package, sorted."""
    root = resources.files(_PACKAGE)
    return sorted(p.name[: -len(".yaml")] for p in root.iterdir() if p.name.endswith(".yaml"))


#: Largest floor-plan file accepted [bytes]; the packaged plans are under 4 kB.
MAX_PLAN_BYTES = 1_000_000
#: Deepest nesting of lists and mappings accepted; a plan needs 4 (walls[i].points[j][k]).
MAX_PLAN_NESTING = 32


class _YamlLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """libyaml's parser where PyYAML was built with it (about 100 times faster), else pure
    Python; numbers in exponent form (``2e-1``, ``1e9``, ``1.5e3``: floats in YAML 1.2
    and in most writers) are read as numbers, not as the strings YAML 1.1 makes of them."""


#: Numbers in exponent form, which YAML 1.1 leaves as strings (its floats need a point and a sign).
_EXPONENT_FLOAT = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9][0-9_]*(?:\.[0-9_]*)?)[eE][-+]?[0-9]+$")

#: The characters such a number can start with (the resolver's first-character index).
_EXPONENT_FIRST = list("-+.0123456789")

_YamlLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT, _EXPONENT_FIRST)


def load_floor_plan(name_or_path: str | Path) -> FloorPlan:
    """Load and validate a floor plan.

    Untrusted files are safe to load: a file over :data:`MAX_PLAN_BYTES`, text that is not
    UTF-8, YAML aliases (``*name``, which can expand a short file into an enormous document),
    nesting deeper than :data:`MAX_PLAN_NESTING` and plans over the limits of
    :mod:`uav_envs.maps.schema` are each refused with a one-line :class:`MapError`.

    Args:
        name_or_path: A packaged plan name (``"corner"``, see :func:`packaged_floor_plans`) or a
            path to a YAML file.

    Returns:
        The validated plan.

    Raises:
        MapError: If ``name_or_path`` is neither a string nor a path, the name is unknown, the
            file is missing, unreadable, too large or not
            UTF-8, the YAML is invalid (the message gives the line and column) or uses
            aliases, or the plan is malformed (the message names the file, the entry and the
            fault).
    """
    text_source: str
    if not isinstance(name_or_path, str | Path):
        hint = " (a plan as a dict: FloorPlan.from_dict)" if isinstance(name_or_path, dict) else ""
        raise MapError(
            f"a floor plan is a packaged plan's name or a path to a YAML file, got "
            f"{type(name_or_path).__name__} {short_repr(name_or_path)}{hint}"
        )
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
            size = path.stat().st_size
            if size > MAX_PLAN_BYTES:
                raise MapError(
                    f"{path}: file is {size} bytes, over the limit of {MAX_PLAN_BYTES} bytes for a floor plan"
                )
            with path.open("rb") as f:
                raw = f.read(MAX_PLAN_BYTES + 1)
        except OSError as exc:
            raise MapError(f"{path}: cannot read floor plan ({exc})") from exc
        if len(raw) > MAX_PLAN_BYTES:
            raise MapError(f"{path}: file is over the limit of {MAX_PLAN_BYTES} bytes for a floor plan")
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise MapError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
        text_source = str(path)
    else:
        name = str(name_or_path)
        res = resources.files(_PACKAGE).joinpath(f"{name}.yaml")
        if not res.is_file():
            raise MapError(
                f"unknown floor plan {short_repr(name)}; packaged plans are {packaged_floor_plans()} "
                "(or give a path to a YAML file)"
            )
        text = res.read_text(encoding="utf-8")
        text_source = f"{name}.yaml (packaged)"
    return FloorPlan.from_dict(parse_yaml(text, text_source), source=text_source)


def parse_yaml(text: str, source: str = "<string>") -> Any:
    """Parse one YAML document of a floor plan, refusing what could make it large or deep.

    Args:
        text: The YAML text.
        source: Where it came from, for messages.

    Returns:
        The document (mappings, lists and scalars; ``None`` for an empty one).

    Raises:
        MapError: One line naming ``source``: invalid YAML (with its line and column), an alias,
            or nesting deeper than :data:`MAX_PLAN_NESTING`.
    """
    loader = _YamlLoader(text)
    try:
        try:
            node = loader.get_single_node()
        except yaml.MarkedYAMLError as exc:
            raise MapError(f"{source}: not valid YAML: {_yaml_problem(exc)}") from None
        except yaml.YAMLError as exc:
            raise MapError(f"{source}: not valid YAML: {' '.join(str(exc).split())[:160]}") from None
        except RecursionError:
            raise MapError(f"{source}: nested deeper than {MAX_PLAN_NESTING} levels") from None
        if node is None:
            return None
        _check_nodes(node, source)
        try:
            return loader.construct_document(node)
        except yaml.MarkedYAMLError as exc:
            raise MapError(f"{source}: not valid YAML: {_yaml_problem(exc)}") from None
        except (yaml.YAMLError, ValueError, OverflowError) as exc:
            raise MapError(f"{source}: bad YAML value ({short_repr(str(exc))})") from None
    finally:
        loader.dispose()


def _yaml_problem(exc: yaml.MarkedYAMLError) -> str:
    """A PyYAML error on one line: ``line L, column C: <context>: <problem>``."""
    mark = exc.problem_mark or exc.context_mark
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    parts = [p for p in (exc.context, exc.problem) if p]
    text = " ".join((": ".join(parts) or "syntax error").split())
    return where + (text if len(text) <= 160 else text[:157] + "...")


def _check_distinct_keys(node: yaml.MappingNode, source: str) -> None:
    """Refuse a mapping that gives a key twice (YAML would keep the last value silently)."""
    first: dict[tuple[str, str], str] = {}
    for key, _ in node.value:
        if not isinstance(key, yaml.ScalarNode):
            continue
        mark = key.start_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}"
        tagged = (key.tag, key.value)  # the resolved tag: 1 and '1' are two keys
        if tagged in first:
            raise MapError(
                f"{source}: {where}: the key {short_repr(key.value)} is given twice in one mapping "
                f"(first at {first[tagged]}); keep one"
            )
        first[tagged] = where


def _check_nodes(root: yaml.Node, source: str) -> None:
    """Refuse aliases and deep nesting in a composed document (iteratively, so no recursion)."""
    seen: set[int] = set()
    stack: list[tuple[yaml.Node, int]] = [(root, 1)]
    while stack:
        node, depth = stack.pop()
        if id(node) in seen:
            mark = node.start_mark
            raise MapError(
                f"{source}: line {mark.line + 1}, column {mark.column + 1}: the value anchored here is "
                "reused through an alias; YAML aliases (*name) and merge keys are not allowed in plans, "
                "write the value out"
            )
        seen.add(id(node))
        if isinstance(node, yaml.MappingNode):
            _check_distinct_keys(node, source)
        if isinstance(node, yaml.SequenceNode | yaml.MappingNode):
            if depth > MAX_PLAN_NESTING:
                mark = node.start_mark
                raise MapError(
                    f"{source}: line {mark.line + 1}, column {mark.column + 1}: nested deeper than "
                    f"{MAX_PLAN_NESTING} levels"
                )
            children = (
                node.value if isinstance(node, yaml.SequenceNode) else [n for kv in node.value for n in kv]
            )
            stack.extend((child, depth + 1) for child in children)


class _PlanDumper(yaml.SafeDumper):
    """Writes lists of numbers (and lists of such lists, as wall points) on one line, and quotes
    text that the loader would read as a number (a name ``1e3``)."""


_PlanDumper.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT, _EXPONENT_FIRST)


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
