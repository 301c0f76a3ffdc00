"""What the frozen references import from the package is still the text of their commit.

``tests/baselines/estimation/reference_estimation.py`` (the estimators at 904608e) and
``tests/baselines/features/reference_extraction.py`` (the feature extraction at aef8045) keep
the code that a speed-up replaced, as yardsticks. Where the package's code is still that
commit's text they import it (the estimator reference also inherits five methods of
``WallStateEstimator``) instead of copying it, and list each such object in ``UNCHANGED`` with a
hash of its source at that commit (``git show <commit>:<file>``). When the package's text
changes, a reference would silently follow it and stop being the old behaviour: these tests
fail and name the object whose old text must be copied back into the reference.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import textwrap
from types import ModuleType
from typing import Any

import pytest

from baselines.estimation import wall_state
from tests.baselines.estimation import reference_estimation
from tests.baselines.features import reference_extraction

REFERENCES = (reference_estimation, reference_extraction)


def _resolve(name: str) -> Any:
    module, _, qualname = name.partition(":")
    obj: Any = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


@pytest.mark.parametrize(
    ("reference", "name"),
    [(ref, name) for ref in REFERENCES for name in sorted(ref.UNCHANGED)],
    ids=lambda v: v if isinstance(v, str) else v.__name__.rpartition(".")[2],
)
def test_imported_package_code_is_the_reference_commits_text(reference: ModuleType, name: str) -> None:
    text = textwrap.dedent(inspect.getsource(_resolve(name)))
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    assert digest == reference.UNCHANGED[name], (
        f"{name} is no longer its {reference.UNCHANGED_SINCE} text: copy that text (git show "
        f"{reference.UNCHANGED_SINCE}:<file>) into {reference.__file__} instead of importing it"
    )


def test_the_reference_estimator_inherits_only_recorded_methods() -> None:
    # Every method the reference WallStateEstimator does not define itself comes from the
    # package class and is one of the hashed 904608e methods; __init__ and update are its own.
    ref = reference_estimation
    own = set(vars(ref.WallStateEstimator))
    assert {"__init__", "update"} <= own
    inherited = {
        name
        for name, value in vars(wall_state.WallStateEstimator).items()
        if callable(value) and name not in own and not name.startswith("__")
    }
    recorded = {
        key.rpartition(".")[2]
        for key in ref.UNCHANGED
        if key.startswith("baselines.estimation.wall_state:WallStateEstimator.")
    }
    assert inherited == recorded
    for name in inherited:
        assert getattr(ref.WallStateEstimator, name) is getattr(wall_state.WallStateEstimator, name)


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
