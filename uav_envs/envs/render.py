"""Top-down ``rgb_array`` view of an episode, drawn with OpenCV on a pre-rendered background.

The view is a map: north (NED ``x``) up, east (NED ``y``) to the right, the plan's flight bounds
filling the image with a margin. The background (floor, the solids' footprints coloured by kind,
the flight bounds) is drawn once per floor plan; each frame copies it and draws the task's
reference path, the path flown so far, the current laser returns, the goal and the vehicle with
its heading.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_envs.frames import FloatArray
from uav_envs.maps import FloorPlan

#: BGR-free RGB colours of the solid kinds (those cut by the laser plane are darker).
KIND_RGB: dict[str, tuple[int, int, int]] = {
    "wall": (70, 70, 70),
    "pillar": (91, 111, 138),
    "obstacle": (154, 107, 63),
}
#: Colour of solids wholly below or above ``height`` (table tops, lintels).
LOW_RGB = (205, 190, 170)
FLOOR_RGB = (238, 238, 232)
BOUNDS_RGB = (150, 150, 150)
PATH_RGB = (40, 120, 220)
REF_RGB = (120, 190, 120)
LASER_RGB = (220, 30, 30)
VEHICLE_RGB = (20, 20, 160)
GOAL_RGB = (230, 150, 0)


class TopDownRenderer:
    """Draws frames of a floor plan seen from above.

    Args:
        plan: The floor plan.
        size: Length of the image's longer side [px].
        margin: Border around the flight bounds and solids [m].
        height: Height of the plane that decides which solids count as obstacles [m].

    Attributes:
        scale: Pixels per metre.
        shape: ``(H, W, 3)`` of the frames.
    """

    def __init__(self, plan: FloorPlan, size: int = 480, margin: float = 0.5, height: float = 1.0) -> None:
        (x0, x1), (y0, y1), _ = plan.bounds
        xs, ys = [x0, x1], [y0, y1]
        for s in plan.solids:
            if s.kind in ("floor", "ceiling"):
                continue
            fp = s.footprint()
            xs += [float(fp[:, 0].min()), float(fp[:, 0].max())]
            ys += [float(fp[:, 1].min()), float(fp[:, 1].max())]
        # Clamp the view to the bounds plus a few metres, so long outer walls do not shrink it.
        self.x_min = max(min(xs), x0 - 3.0) - margin
        self.x_max = min(max(xs), x1 + 3.0) + margin
        self.y_min = max(min(ys), y0 - 3.0) - margin
        self.y_max = min(max(ys), y1 + 3.0) + margin
        extent = max(self.x_max - self.x_min, self.y_max - self.y_min)
        self.scale = float(size) / extent
        w = max(16, round((self.y_max - self.y_min) * self.scale))
        h = max(16, round((self.x_max - self.x_min) * self.scale))
        self.shape = (int(h), int(w), 3)
        self.background = self._draw_background(plan, height)

    def to_pixels(self, xy: ArrayLike) -> NDArray[np.int32]:
        """NED ``(x, y)`` points [m], shape ``(n, 2)``, to pixel ``(column, row)``, shape ``(n, 2)``."""
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        col = (p[:, 1] - self.y_min) * self.scale
        row = (self.x_max - p[:, 0]) * self.scale
        return np.column_stack([col, row]).round().astype(np.int32)

    def _draw_background(self, plan: FloorPlan, height: float) -> NDArray[np.uint8]:
        img = np.full(self.shape, 255, dtype=np.uint8)
        (x0, x1), (y0, y1), _ = plan.bounds
        corners = self.to_pixels([[x1, y0], [x0, y1]])
        cv2.rectangle(img, tuple(corners[0].tolist()), tuple(corners[1].tolist()), FLOOR_RGB, -1)
        cv2.rectangle(img, tuple(corners[0].tolist()), tuple(corners[1].tolist()), BOUNDS_RGB, 1)
        solids = [s for s in plan.solids if s.kind not in ("floor", "ceiling")]
        # Solids off the plane first, so those that block the vehicle are drawn on top.
        for cut in (False, True):
            for s in solids:
                is_cut = s.z_min <= height <= s.z_max
                if is_cut != cut:
                    continue
                poly = self.to_pixels(s.footprint()[:, :2])
                colour = KIND_RGB.get(s.kind, KIND_RGB["obstacle"]) if cut else LOW_RGB
                cv2.fillPoly(img, [poly], colour, lineType=cv2.LINE_AA)
        return img

    def draw(
        self,
        position: FloatArray,
        yaw: float,
        trail: list[tuple[float, float]] | None = None,
        laser_points: FloatArray | None = None,
        goal: FloatArray | None = None,
        reference: FloatArray | None = None,
    ) -> NDArray[np.uint8]:
        """One frame.

        Args:
            position: Vehicle NED position [m], shape ``(3,)``.
            yaw: Heading [rad].
            trail: NED ``(x, y)`` points flown so far [m].
            laser_points: NED ``(x, y)`` of the current laser returns [m], shape ``(k, 2)``.
            goal: Goal NED point [m], shape ``(3,)``.
            reference: The task's reference path, NED, shape ``(n, 2)`` or ``(n, 3)``.

        Returns:
            ``uint8`` RGB image, shape :attr:`shape`.
        """
        img = self.background.copy()
        if reference is not None and len(reference) >= 2:
            cv2.polylines(img, [self.to_pixels(np.asarray(reference)[:, :2])], False, REF_RGB, 1, cv2.LINE_AA)
        if trail is not None and len(trail) >= 2:
            cv2.polylines(img, [self.to_pixels(trail)], False, PATH_RGB, 1, cv2.LINE_AA)
        if laser_points is not None and len(laser_points):
            px = self.to_pixels(laser_points)
            h, w = self.shape[:2]
            ok = (px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)
            px = px[ok]
            img[px[:, 1], px[:, 0]] = LASER_RGB
        if goal is not None:
            g = self.to_pixels(np.asarray(goal)[:2])[0]
            cv2.drawMarker(img, (int(g[0]), int(g[1])), GOAL_RGB, cv2.MARKER_STAR, 12, 2)
        c = self.to_pixels(np.asarray(position)[:2])[0]
        radius = max(3, round(0.3 * self.scale))
        centre = (int(c[0]), int(c[1]))
        cv2.circle(img, centre, radius, VEHICLE_RGB, 2, cv2.LINE_AA)
        tip = (
            round(float(c[0]) + 2.0 * radius * math.sin(yaw)),
            round(float(c[1]) - 2.0 * radius * math.cos(yaw)),
        )
        cv2.line(img, centre, tip, VEHICLE_RGB, 2, cv2.LINE_AA)
        return img
