"""A helper of the frozen references: a package function still of the old text, run on their globals.

A frozen reference (``tests/baselines/*/reference_*.py``) keeps the code of an earlier commit. A
package function whose text is still that commit's is imported rather than copied, unless it
calls something that changed (a function the reference keeps its own copy of): imported, it
would call the package's new version. :func:`rebound` gives such a function's code object, the
package's own, with the reference module's globals, so that it calls the reference's copies:
what a copy of its text into the reference would do, without the copy. The text is still pinned
by the reference's ``UNCHANGED`` hash (``tests/baselines/test_frozen_references.py``).
"""

from __future__ import annotations

import types
from collections.abc import Callable
from typing import Any


def rebound(function: Callable[..., Any], namespace: dict[str, Any]) -> Callable[..., Any]:
    """``function``'s code with the module globals ``namespace`` (a reference's ``globals()``).

    Args:
        function: A plain package function or method (no closure: no zero-argument ``super()``).
        namespace: The globals it is to look its names up in.

    Returns:
        A new function of the same code, name, defaults and docstring; its ``__module__`` is the
        namespace's module.
    """
    if not isinstance(function, types.FunctionType):
        raise TypeError(f"rebound takes a plain function, got {type(function).__name__}")
    if function.__closure__:
        raise ValueError(f"{function.__qualname__} has a closure; its cells would still be the package's")
    new = types.FunctionType(function.__code__, namespace, function.__name__, function.__defaults__)
    new.__kwdefaults__ = function.__kwdefaults__
    new.__qualname__ = function.__qualname__
    new.__doc__ = function.__doc__
    new.__annotations__ = dict(function.__annotations__)
    return new
