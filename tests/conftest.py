"""Suite-wide collection order: the slow target flights first.

``pytest -n 2`` hands tests to its workers in collection order, so a long flight collected last
can leave one worker running it alone at the end. Starting with the ``slow`` tests (a stable sort:
within each kind the order is the files' own) lets the many short tests fill in behind them.
"""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
