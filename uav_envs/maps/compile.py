"""Compiling a floor plan to static solids: the floor and ceiling slabs, the walls split around
their doors and windows, the pillars and the obstacles.

The solids (:mod:`uav_envs.maps.geometry`) are what the world builds in PyBullet, what the ray
caster meshes and what :class:`~uav_envs.maps.model.FloorPlan`'s geometry queries cut.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from uav_envs.maps.geometry import Box, Solid

if TYPE_CHECKING:
    from uav_envs.maps.model import FloorPlan, Wall

#: Thickness of the floor slab below height 0 [m].
FLOOR_THICKNESS = 0.2
#: Margin by which the floor slab extends past the flight bounds [m].
FLOOR_MARGIN = 2.0
#: Overlap of a window sill or lintel with the wall pieces beside it [m].
_SEAM = 1e-9


def compile_solids(plan: FloorPlan) -> list[Solid]:
    """Turn the plan into static solids: floor, walls split around openings, pillars, obstacles."""
    (x0, x1), (y0, y1), _ = plan.bounds
    m = FLOOR_MARGIN
    solids: list[Solid] = [
        Box(
            center=(0.5 * (x0 + x1), 0.5 * (y0 + y1)),
            length=x1 - x0 + 2 * m,
            width=y1 - y0 + 2 * m,
            yaw=0.0,
            z_min=-FLOOR_THICKNESS,
            z_max=0.0,
            kind="floor",
            name="floor",
        )
    ]
    if plan.ceiling is not None:
        solids.append(
            Box(
                center=(0.5 * (x0 + x1), 0.5 * (y0 + y1)),
                length=x1 - x0 + 2 * m,
                width=y1 - y0 + 2 * m,
                yaw=0.0,
                z_min=plan.ceiling,
                z_max=plan.ceiling + FLOOR_THICKNESS,
                kind="ceiling",
                name="ceiling",
            )
        )
    for wi, wall in enumerate(plan.walls):
        solids.extend(wall_solids(wall, f"walls[{wi}]"))
    solids.extend(plan.pillars)
    solids.extend(plan.obstacles)
    return solids


def wall_solids(wall: Wall, name: str) -> list[Box]:
    """Boxes of one wall polyline; each segment is extended by half the thickness at both ends
    so that consecutive segments close their corner."""
    out: list[Box] = []
    pts = np.asarray(wall.points, dtype=np.float64)
    t = wall.thickness
    for si in range(len(pts) - 1):
        a, b = pts[si], pts[si + 1]
        d = b - a
        seg_len = float(np.linalg.norm(d))
        u = d / seg_len
        yaw = math.atan2(u[1], u[0])
        # Intervals along the segment [s0, s1] with vertical extents [z0, z1].
        openings = sorted((o for o in wall.openings if o.segment == si), key=lambda o: o.offset)
        pieces: list[tuple[float, float, float, float]] = []
        s = -0.5 * t
        for o in openings:
            pieces.append((s, o.offset, 0.0, wall.height))
            # The sill and the lintel reach _SEAM into the full-height pieces beside them: boxes
            # that only touch can leave a float-rounding crack between them, in cross-sections
            # (a zero-width passage through the wall) and in the ray-casting meshes.
            if o.bottom > 0.0:
                pieces.append((o.offset - _SEAM, o.offset + o.width + _SEAM, 0.0, o.bottom))
            if o.top < wall.height:
                pieces.append((o.offset - _SEAM, o.offset + o.width + _SEAM, o.top, wall.height))
            s = o.offset + o.width
        pieces.append((s, seg_len + 0.5 * t, 0.0, wall.height))
        for pi, (s0, s1, z0, z1) in enumerate(pieces):
            if s1 - s0 <= 1e-9 or z1 - z0 <= 1e-9:
                continue
            mid = a + u * (0.5 * (s0 + s1))
            out.append(
                Box(
                    center=(float(mid[0]), float(mid[1])),
                    length=s1 - s0,
                    width=t,
                    yaw=yaw,
                    z_min=z0,
                    z_max=z1,
                    kind="wall",
                    name=f"{name} segment {si} piece {pi}",
                )
            )
    return out
