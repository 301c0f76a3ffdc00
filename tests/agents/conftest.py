"""Fixtures of the Navigate agents' flight tests."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import pytest


@pytest.fixture
def leave_out_wall_ends(monkeypatch: pytest.MonkeyPatch) -> Callable[[], None]:
    """Call it to build every known-map localizer from then on without the wall ends
    (``PlanarLocalizerConfig.wall_end_gate=0``), the rest of its settings as given."""
    import baselines.localization.planar as planar

    init = planar.PlanarLocalizer.__init__

    def without_ends(
        self: planar.PlanarLocalizer,
        known: planar.KnownMap,
        config: planar.PlanarLocalizerConfig | None = None,
    ) -> None:
        base = config if config is not None else planar.PlanarLocalizerConfig()
        init(self, known, dataclasses.replace(base, wall_end_gate=0.0))

    def apply() -> None:
        monkeypatch.setattr(planar.PlanarLocalizer, "__init__", without_ends)

    return apply
