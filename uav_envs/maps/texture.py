"""A deterministic floor texture rich in corner features, for optical flow (chapter 6.1).

Lucas-Kanade tracking on "good features" needs corners: places where the image gradient is
strong in two directions. A plain or periodic floor gives none, or ambiguous ones. The
texture here is a grey base covered with randomly placed, randomly shaded, axis-aligned and
rotated rectangles of a few sizes around the plan's ``floor_texture.cell``, drawn from a
generator seeded by the plan's ``floor_texture.seed``: the same plan always gives the same
image, different seeds give different ones, and no pattern repeats.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numpy.typing import NDArray

from uav_envs.maps.compile import FLOOR_MARGIN
from uav_envs.maps.model import FloorPlan
from uav_envs.maps.schema import MAX_TEXTURE_RECTANGLES, MapError


def floor_extent(plan: FloorPlan) -> tuple[float, float, float, float]:
    """Horizontal extent of the floor slab ``(x_min, x_max, y_min, y_max)`` [m]."""
    (x0, x1), (y0, y1), _ = plan.bounds
    return x0 - FLOOR_MARGIN, x1 + FLOOR_MARGIN, y0 - FLOOR_MARGIN, y1 + FLOOR_MARGIN


def floor_texture(
    plan: FloorPlan, pixels_per_metre: float = 40.0, max_pixels: int = 4096
) -> NDArray[np.uint8]:
    """Grey floor texture covering :func:`floor_extent`.

    Row ``i`` runs along NED ``x`` from ``x_min`` (row 0) and column ``j`` along ``y`` from
    ``y_min`` (column 0); a pixel is ``1 / pixels_per_metre`` metres square (reduced if the
    image would exceed ``max_pixels`` on a side).

    Args:
        plan: The floor plan (its ``floor_texture`` gives ``seed`` and ``cell`` [m]).
        pixels_per_metre: Resolution [px/m].
        max_pixels: Cap on either image side [px].

    Returns:
        Image of shape ``(rows, cols)``, ``uint8``.

    Raises:
        MapError: If the cell is so small that the texture would need more than
            :data:`uav_envs.maps.schema.MAX_TEXTURE_RECTANGLES` rectangles (a plan loaded from
            YAML is refused earlier, at load).
    """
    x0, x1, y0, y1 = floor_extent(plan)
    ppm = min(pixels_per_metre, max_pixels / (x1 - x0), max_pixels / (y1 - y0))
    rows, cols = max(8, round((x1 - x0) * ppm)), max(8, round((y1 - y0) * ppm))
    rng = np.random.default_rng(int(plan.floor_texture["seed"]))
    cell = float(plan.floor_texture["cell"])
    img = np.full((rows, cols), 128, dtype=np.uint8)
    area = (x1 - x0) * (y1 - y0)
    n_float = 1.2 * area / (cell * cell)
    if not n_float <= MAX_TEXTURE_RECTANGLES:
        raise MapError(
            f"{plan.source}: floor_texture.cell: cell {cell:g} m needs {n_float:.3g} texture rectangles, "
            f"over the limit of {MAX_TEXTURE_RECTANGLES}"
        )
    n = int(n_float)
    centres = rng.uniform(0.0, 1.0, size=(n, 2)) * np.array([rows, cols])
    sizes = cell * ppm * rng.uniform(0.25, 1.0, size=(n, 2))
    angles = rng.choice(np.array([0.0, 0.0, 30.0, 45.0, 60.0]), size=n)
    shades = rng.integers(20, 236, size=n)
    for (r, c), (h, w), a, g in zip(centres, sizes, angles, shades, strict=True):
        box = cv2.boxPoints(((float(c), float(r)), (float(w), float(h)), float(a)))
        cv2.fillConvexPoly(img, np.round(box).astype(np.int32), int(g))
    # A light blur keeps corners sharp at camera resolution but removes aliasing stair-steps.
    k = max(1, math.ceil(ppm / 40.0))
    if k > 1:
        img = np.asarray(cv2.blur(img, (k, k)), dtype=np.uint8)
    return img
