"""Known-map localization (thesis section 9.2): position and heading from laser lines on known walls."""

from baselines.localization.walls import KnownWall, WallFix, WallLocator

__all__ = ["KnownWall", "WallFix", "WallLocator"]

from baselines.localization.planar import (
    KnownMap,
    LocalizationResult,
    PlanarLocalizer,
    PlanarLocalizerConfig,
    known_map_from_plan,
)

__all__ += [
    "KnownMap",
    "LocalizationResult",
    "PlanarLocalizer",
    "PlanarLocalizerConfig",
    "known_map_from_plan",
]
