"""What the estimators' reference imports from the package is still the 904608e text.

``reference_estimation`` keeps the estimators as they were at 904608e; where the package's code
is still that text it imports it (or, for five methods of ``WallStateEstimator``, inherits it)
instead of copying it. Its ``FROM_904608E`` holds a hash of each such object's source at
904608e, taken from ``git show 904608e:<file>``; when the package's text changes, the
reference would silently follow it and stop being the old behaviour, so these tests fail and
name the object whose 904608e text must be copied back into the reference.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import textwrap
from typing import Any

import pytest

from baselines.estimation import wall_state
from tests.baselines.estimation import reference_estimation as ref


def _resolve(name: str) -> Any:
    module, _, qualname = name.partition(":")
    obj: Any = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


@pytest.mark.parametrize("name", sorted(ref.FROM_904608E))
def test_imported_package_code_is_the_904608e_text(name: str) -> None:
    text = textwrap.dedent(inspect.getsource(_resolve(name)))
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    assert digest == ref.FROM_904608E[name], (
        f"{name} is no longer its 904608e text: copy that text (git show 904608e:<file>) into "
        "tests/baselines/estimation/reference_estimation.py instead of importing it"
    )


def test_the_reference_estimator_inherits_only_recorded_methods() -> None:
    # Every method the reference WallStateEstimator does not define itself comes from the
    # package class and is one of the hashed 904608e methods; __init__ and update are its own.
    own = set(vars(ref.WallStateEstimator))
    assert {"__init__", "update"} <= own
    inherited = {
        name
        for name, value in vars(wall_state.WallStateEstimator).items()
        if callable(value) and name not in own and not name.startswith("__")
    }
    recorded = {
        key.rpartition(".")[2]
        for key in ref.FROM_904608E
        if key.startswith("baselines.estimation.wall_state:WallStateEstimator.")
    }
    assert inherited == recorded
    for name in inherited:
        assert getattr(ref.WallStateEstimator, name) is getattr(wall_state.WallStateEstimator, name)
