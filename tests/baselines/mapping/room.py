"""An analytic box room and its exact rotating-laser scans, independent of the simulator."""

from __future__ import annotations

import math

import numpy as np

from baselines.mapping import OrientedBox

#: Room interior (NED): x 0..4, y 0..3, floor at z = 0, ceiling at z = -2.5 [m].
ROOM_LO = np.array([0.0, 0.0, -2.5])
ROOM_HI = np.array([4.0, 3.0, 0.0])
#: An axis-aligned block standing on the floor: x 1.5..2.5, y 1..2, 0.8 m tall [m].
BLOCK_LO = np.array([1.5, 1.0, -0.8])
BLOCK_HI = np.array([2.5, 2.0, 0.0])
WALL = 0.2


def solids() -> list[OrientedBox]:
    """The room's walls, floor, ceiling and the block as boxes (NED)."""
    (x0, y0, z0), (x1, y1, z1) = ROOM_LO, ROOM_HI
    w = WALL
    cx, cy, lx, ly = 0.5 * (x0 + x1), 0.5 * (y0 + y1), x1 - x0 + 2 * w, y1 - y0 + 2 * w
    return [
        OrientedBox((x0 - w / 2, cy), w, ly, 0.0, z0 - w, z1 + w),
        OrientedBox((x1 + w / 2, cy), w, ly, 0.0, z0 - w, z1 + w),
        OrientedBox((cx, y0 - w / 2), lx, w, 0.0, z0 - w, z1 + w),
        OrientedBox((cx, y1 + w / 2), lx, w, 0.0, z0 - w, z1 + w),
        OrientedBox((cx, cy), lx, ly, 0.0, z1, z1 + w),  # floor slab
        OrientedBox((cx, cy), lx, ly, 0.0, z0 - w, z0),  # ceiling slab
        OrientedBox(
            (0.5 * (BLOCK_LO[0] + BLOCK_HI[0]), 0.5 * (BLOCK_LO[1] + BLOCK_HI[1])),
            BLOCK_HI[0] - BLOCK_LO[0],
            BLOCK_HI[1] - BLOCK_LO[1],
            0.0,
            BLOCK_LO[2],
            BLOCK_HI[2],
        ),
    ]


def cast(origin: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Exact ranges from ``origin`` (inside the room, outside the block) along unit ``dirs`` (n, 3)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dirs
        # Leaving the interior box: the nearest exit over the three slabs.
        t_exit = np.min(np.maximum((ROOM_LO - origin) * inv, (ROOM_HI - origin) * inv), axis=1)
        # Entering the block (slab method).
        t1, t2 = (BLOCK_LO - origin) * inv, (BLOCK_HI - origin) * inv
        t_in = np.max(np.minimum(t1, t2), axis=1)
        t_out = np.min(np.maximum(t1, t2), axis=1)
    hit_block = (t_in <= t_out) & (t_in > 0.0)
    return np.where(hit_block, np.minimum(t_in, t_exit), t_exit)


def vertical_mount() -> np.ndarray:
    """Scanner-to-body rotation of the simulator's vertical mount (scanner x down, y forward)."""
    return np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


ANGLES = np.linspace(-math.radians(135.0), math.radians(135.0), 1081)
