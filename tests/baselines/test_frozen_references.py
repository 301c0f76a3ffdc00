"""What the frozen references import from the package is still the text of their commit.

``tests/baselines/estimation/reference_estimation.py`` (the estimators at 904608e),
``tests/baselines/features/reference_extraction.py`` (the feature extraction at aef8045),
``tests/baselines/odometry/reference_icp.py`` (the ICP at f9e2387) and
``tests/baselines/odometry/reference_wall_follow.py`` (the wall follower's per-scan steps at
f9e2387) keep the code that a speed-up replaced, as yardsticks. Where the package's code is still
that commit's text they import it (the estimator, ICP and wall-follower references also inherit
methods of the package classes) instead of copying it, and list each such object in
``UNCHANGED`` with a hash of its source at that commit (``git show <commit>:<file>``; the
``repr`` of a constant). When the package's text changes, a reference would silently follow it
and stop being the old behaviour: these tests fail and name the object whose old text must be
copied back into the reference. A package function still of the old text that calls a changed
one is run on the reference's globals (``tests/baselines/frozen.py``), and hashed the same way. A
method a reference inherits although its text changed is listed, with the reason, in the
reference's ``CURRENT``.
"""

from __future__ import annotations

import builtins
import dis
import hashlib
import importlib
import inspect
import textwrap
import types
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

import baselines
import uav_envs
from baselines.agents import wall_follow
from baselines.estimation import wall_state
from baselines.odometry import icp
from tests.baselines.estimation import reference_estimation
from tests.baselines.features import reference_extraction
from tests.baselines.odometry import reference_icp, reference_wall_follow

REFERENCES = (reference_estimation, reference_extraction, reference_icp, reference_wall_follow)
#: How many package functions each reference runs on its own globals (``tests/baselines/frozen.py``).
REBOUND = {
    "reference_estimation": 0,
    "reference_extraction": 0,
    "reference_icp": 3,
    "reference_wall_follow": 1,
}
#: ``(reference class, the package class it subclasses, the reference module)``.
SUBCLASSES = (
    (reference_estimation.WallStateEstimator, wall_state.WallStateEstimator, reference_estimation),
    (reference_icp.Icp, icp.Icp, reference_icp),
    (reference_wall_follow.ReferenceWallFollowAgent, wall_follow.WallFollowAgent, reference_wall_follow),
)


def _resolve(name: str) -> Any:
    module, _, qualname = name.partition(":")
    obj: Any = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def _source(obj: Any) -> str:
    """The text hashed in ``UNCHANGED``: the dedented source, or the ``repr`` of a constant."""
    if isinstance(obj, property):
        obj = obj.fget
    if isinstance(obj, (bool, int, float, str, tuple, list, dict, frozenset)):
        return repr(obj)
    return textwrap.dedent(inspect.getsource(obj))


@pytest.mark.parametrize(
    ("reference", "name"),
    [(ref, name) for ref in REFERENCES for name in sorted(ref.UNCHANGED)],
    ids=lambda v: v if isinstance(v, str) else v.__name__.rpartition(".")[2],
)
def test_imported_package_code_is_the_reference_commits_text(reference: ModuleType, name: str) -> None:
    digest = hashlib.sha256(_source(_resolve(name)).encode("utf-8")).hexdigest()[:16]
    assert digest == reference.UNCHANGED[name], (
        f"{name} is no longer its {reference.UNCHANGED_SINCE} text: copy that text (git show "
        f"{reference.UNCHANGED_SINCE}:<file>) into {reference.__file__} instead of importing it"
    )


def test_a_changed_text_fails_the_hash() -> None:
    # The check can fail: the ICP reference's own align is f9e2387's, the package's is not.
    def digest(obj: Any) -> str:
        return hashlib.sha256(_source(obj).encode("utf-8")).hexdigest()[:16]

    assert digest(icp.align) != digest(reference_icp.align)
    assert digest(icp.Icp.reset) == reference_icp.UNCHANGED["baselines.odometry.icp:Icp.reset"]


@pytest.mark.parametrize(
    ("reference_class", "package_class", "reference"),
    SUBCLASSES,
    ids=lambda v: v.__name__.rpartition(".")[2] if isinstance(v, ModuleType) else v.__qualname__,
)
def test_a_reference_class_inherits_only_recorded_methods(
    reference_class: type, package_class: type, reference: ModuleType
) -> None:
    # Every method (or property) the reference class does not define itself comes from the package
    # class and is one of the hashed methods of the reference's commit, or one listed in CURRENT;
    # a hashed method the class defines is the package's code rebound to the reference's globals.
    assert reference_class.__bases__ == (package_class,)
    own = set(vars(reference_class))
    inherited = {
        name
        for name, value in vars(package_class).items()
        if (callable(value) or isinstance(value, property)) and name not in own
    }
    prefix = f"{package_class.__module__}:{package_class.__qualname__}."
    listed = set(reference.UNCHANGED) | set(getattr(reference, "CURRENT", {}))
    recorded = {key.removeprefix(prefix) for key in listed if key.startswith(prefix)}
    assert inherited == recorded - own
    for name in inherited:
        assert getattr(reference_class, name) is getattr(package_class, name)
    for name in recorded & own:
        assert vars(reference_class)[name].__code__ is vars(package_class)[name].__code__, name


def _functions(reference: ModuleType) -> dict[str, types.FunctionType]:
    """The functions a reference defines: at its top level and in its classes, by qualified name."""
    out = {}
    for attr, value in vars(reference).items():
        if isinstance(value, types.FunctionType):
            out[attr] = value
        elif inspect.isclass(value) and value.__module__ == reference.__name__:
            for name, member in vars(value).items():
                if isinstance(member, types.FunctionType):
                    out[f"{attr}.{name}"] = member
    return out


def _globals_read(function: types.FunctionType) -> set[str]:
    names: set[str] = set()
    codes = [function.__code__]
    while codes:
        code = codes.pop()
        codes += [c for c in code.co_consts if isinstance(c, types.CodeType)]
        names |= {i.argval for i in dis.get_instructions(code) if i.opname == "LOAD_GLOBAL"}
    return names


@pytest.mark.parametrize("reference", REFERENCES, ids=lambda m: m.__name__.rpartition(".")[2])
def test_rebound_package_functions_are_recorded_and_find_their_names(reference: ModuleType) -> None:
    # A function of the reference whose code is the package's (tests.baselines.frozen.rebound) is
    # hashed in UNCHANGED, runs on the reference's globals and finds every global it reads there.
    package_dirs = [Path(m.__file__).resolve().parent for m in (baselines, uav_envs)]  # type: ignore[arg-type]
    namespace = vars(reference)
    codes = {}
    for key in reference.UNCHANGED:
        obj = _resolve(key)
        if isinstance(obj, types.FunctionType):
            codes[obj.__code__] = key
    rebound = 0
    for name, function in _functions(reference).items():
        source = Path(function.__code__.co_filename).resolve()
        if function.__module__ != reference.__name__ or not any(
            source.is_relative_to(d) for d in package_dirs
        ):
            continue  # the reference's own code, or a package function imported as it is
        assert function.__code__ in codes, f"{reference.__name__}.{name} is package code not in UNCHANGED"
        assert function.__globals__ is namespace, name
        missing = {g for g in _globals_read(function) if g not in namespace and not hasattr(builtins, g)}
        assert not missing, f"{reference.__name__}.{name} reads {sorted(missing)}, which the reference lacks"
        rebound += 1
    assert rebound == REBOUND[reference.__name__.rpartition(".")[2]]


def test_the_wall_follower_reference_keeps_its_own_steps() -> None:
    # What changed since f9e2387 (and _odometry, which calls the changed relative) is its own.
    own = set(vars(reference_wall_follow.ReferenceWallFollowAgent))
    assert {"act", "guidance", "_odometry", "_fuse"} <= own
    assert set(reference_wall_follow.CURRENT).isdisjoint(reference_wall_follow.UNCHANGED)


@pytest.mark.parametrize("reference", REFERENCES, ids=lambda m: m.__name__.rpartition(".")[2])
def test_every_package_object_a_reference_imports_is_recorded(reference: ModuleType) -> None:
    # The package classes and functions bound at the reference's top level are all hashed, but
    # for MapStateEstimator: the current estimator, subclassed with its old fusion method.
    recorded = {id(_resolve(name)) for name in reference.UNCHANGED}
    current_by_design = {"MapStateEstimator"}
    for attr, value in vars(reference).items():
        module = getattr(value, "__module__", None)
        if attr in current_by_design or not (inspect.isclass(value) or inspect.isfunction(value)):
            continue
        if module is not None and module.startswith(("baselines.", "uav_envs.")):
            assert id(value) in recorded, f"{reference.__name__}.{attr} ({module}) is not in UNCHANGED"
