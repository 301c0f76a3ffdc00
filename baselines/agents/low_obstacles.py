"""Obstacles under the scan plane, seen by the vertical laser and remembered in the odometry frame.

A planar laser sees only what crosses its scan plane. The quadrotor's scans 0.1 m above its CG
and its body (0.35 m tall) reaches 0.175 m below it, so a crate whose top lies between the two
(0.825-1.1 m at a 1 m flight height) is invisible to it and in its way. The thesis's vehicles
carry a second laser with its scan plane in the body ``x``-``z`` plane for the height (section
9.2.2, ``height_laser=True``); looking ahead and down it also sees such a crate ahead.

:func:`low_returns` takes the vertical scan's returns ahead that lie in the height band of the
body (above its bottom, with a margin, and below the main scan plane, which sees everything
higher) and in front of the wall the main laser sees ahead (beyond it they are that wall, or
behind it), less the faces that go on above the band (a shelf, a pillar, a crate taller than
the scan plane: the main laser sees those). The vertical plane sees only along the heading, so
what it has seen is kept:
:class:`LowObstacleMemory` holds those returns in the odometry frame, on a grid of ``cell``
metres, with the highest top seen in each cell, counted once seen in ``min_hits`` scans. The
wall follower climbs over the highest within reach (:meth:`LowObstacleMemory.highest`); the
returns can also be had back in the current heading frame (:meth:`LowObstacleMemory.points`).
They are forgotten after ``memory_time`` or beyond ``max_distance``; the odometry's drift over
that time is a few centimetres (``bench/wallfollow_variety.py``: 0.002-0.026 m per metre flown).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from baselines.agents.base import AgentError
from uav_envs.frames import FloatArray


def level_body_points(body: ArrayLike, roll: float, pitch: float) -> FloatArray:
    """Body FRD points turned level, in the heading frame ``(x forward, y right, z down)`` [m].

    Args:
        body: Points in the body frame (FRD), shape ``(k, 3)`` [m].
        roll: Roll [rad].
        pitch: Pitch [rad].

    Returns:
        ``R_y(pitch) R_x(roll) p`` for each point (the ZYX Euler rotation less the heading),
        shape ``(k, 3)``.
    """
    p = np.asarray(body, dtype=np.float64).reshape(-1, 3)
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    r = np.array([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])
    return np.asarray(p @ r.T)


def low_returns(
    levelled: ArrayLike,
    top: float,
    bottom: float,
    wall_ahead: float = math.inf,
    wall_margin: float = 0.15,
    min_distance: float = 0.3,
    max_distance: float = 4.0,
    tall_gap: float = 0.1,
) -> FloatArray:
    """The horizontal positions of the returns ahead in the body's height band, before the wall ahead.

    Args:
        levelled: Vertical-laser returns, heading frame ``(x, y, z down)`` relative to the CG,
            shape ``(k, 3)`` [m] (:func:`level_body_points`).
        top: Upper end of the band, as ``z`` (down) [m]: the main scan plane's (higher returns
            are the main laser's to see), e.g. ``-0.1`` for the quadrotor's top mount.
        bottom: Lower end of the band, as ``z`` (down) [m]: the body's bottom plus a margin.
        wall_ahead: Distance to the structure the main laser sees straight ahead [m]; returns
            from ``wall_ahead - wall_margin`` on are left out (that structure, or beyond it).
        wall_margin: See ``wall_ahead`` [m].
        min_distance: Returns nearer than this (horizontally) are left out (the vehicle's own
            legs, a return straight down) [m].
        max_distance: Returns further than this are left out [m].
        tall_gap: Returns of a face that goes on above the band are left out: those within
            this horizontal distance of a return at most this far above the band's top [m]
            (0: none left out).

    Returns:
        Those returns ``(x, y, z)``, shape ``(m, 3)`` [m].
    """
    p = np.asarray(levelled, dtype=np.float64).reshape(-1, 3)
    if not top < bottom:
        raise AgentError(f"low_returns: the band's top {top} must be above (less than) its bottom {bottom}")
    horizontal = np.hypot(p[:, 0], p[:, 1])
    z = p[:, 2]
    keep = (
        (z > top)
        & (z < bottom)
        & (horizontal >= min_distance)
        & (horizontal <= max_distance)
        & (p[:, 0] > 0.0)
        & (p[:, 0] < wall_ahead - wall_margin)
    )
    if tall_gap > 0.0 and np.any(keep):
        # A face that goes on above the band (a shelf, a crate taller than the scan plane, a
        # pillar) is the main laser's: left out, where a return within tall_gap above the band
        # stands within tall_gap of it.
        above = np.sort(horizontal[(z <= top) & (z > top - tall_gap) & (p[:, 0] > 0.0)])
        if above.size:
            h = horizontal[keep]
            j = np.clip(np.searchsorted(above, h), 1, above.size) - 1
            near = np.minimum(np.abs(above[j] - h), np.abs(above[np.minimum(j + 1, above.size - 1)] - h))
            idx = np.flatnonzero(keep)
            keep[idx[near < tall_gap]] = False
    return np.ascontiguousarray(p[keep])


class LowObstacleMemory:
    """Returns of low obstacles kept in the odometry frame and given back in the heading frame.

    Args:
        cell: Grid cell the returns are merged on [m] (one point per cell, the latest).
        memory_time: A cell not seen again for this long is forgotten [s].
        max_distance: A cell further than this from the vehicle is forgotten [m].
        max_cells: At most this many cells are kept (the oldest go first).
        min_hits: A cell is given back once seen in this many scans (a stray return is not).
    """

    def __init__(
        self,
        cell: float = 0.05,
        memory_time: float = 30.0,
        max_distance: float = 5.0,
        max_cells: int = 2000,
        min_hits: int = 2,
    ) -> None:
        if not (cell > 0.0 and memory_time > 0.0 and max_distance > 0.0 and max_cells > 0 and min_hits > 0):
            raise AgentError(
                f"LowObstacleMemory: cell, memory_time, max_distance, max_cells and min_hits must be "
                f"positive, got {cell}, {memory_time}, {max_distance}, {max_cells}, {min_hits}"
            )
        self.cell = float(cell)
        self.memory_time = float(memory_time)
        self.max_distance = float(max_distance)
        self.max_cells = int(max_cells)
        self.min_hits = int(min_hits)
        self.reset()

    def reset(self) -> None:
        """Forget everything."""
        #: cell -> (x, y, top, time seen): odometry-frame position [m], height above the floor [m], [s].
        self._cells: dict[tuple[int, int], tuple[float, float, float, float]] = {}
        self._hits: dict[tuple[int, int], int] = {}

    def __len__(self) -> int:
        return len(self._cells)

    def add(self, points: ArrayLike, position: ArrayLike, yaw: float, t: float, height: float = 0.0) -> None:
        """Remember returns seen now.

        Args:
            points: Heading-frame ``(x, y, z down from the CG)`` [m], shape ``(k, 3)``.
            position: The vehicle's horizontal position, odometry frame [m], shape ``(2,)``.
            yaw: Its heading in the odometry frame [rad].
            t: Time [s].
            height: The vehicle's height above the floor [m]: a return's height is ``height - z``.
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if p.size:
            c, s = math.cos(yaw), math.sin(yaw)
            pos = np.asarray(position, dtype=np.float64).reshape(2)
            world = p[:, :2] @ np.array([[c, s], [-s, c]]) + pos
            seen = set()
            for (x, y), z in zip(world.tolist(), p[:, 2].tolist(), strict=True):
                key = (round(x / self.cell), round(y / self.cell))
                top = height - z
                if key in self._cells:  # the highest return seen in the cell
                    top = max(top, self._cells[key][2])
                self._cells[key] = (x, y, top, float(t))
                seen.add(key)
            for key in seen:  # scans, not returns: a face's returns share a cell
                self._hits[key] = self._hits.get(key, 0) + 1
        self._forget(np.asarray(position, dtype=np.float64).reshape(2), float(t))

    def _forget(self, position: FloatArray, t: float) -> None:
        px, py = float(position[0]), float(position[1])
        old = [
            k
            for k, (x, y, _, seen) in self._cells.items()
            if t - seen > self.memory_time or math.hypot(x - px, y - py) > self.max_distance
        ]
        if len(self._cells) - len(old) > self.max_cells:
            by_age = sorted(self._cells, key=lambda k: self._cells[k][3])
            old = by_age[: len(self._cells) - self.max_cells]
        for k in old:
            del self._cells[k]
            del self._hits[k]

    def points(self, position: ArrayLike, yaw: float) -> FloatArray:
        """The remembered returns in the heading frame of a vehicle at ``position``, ``yaw``.

        Returns:
            ``(x, y)`` [m], shape ``(m, 2)``.
        """
        seen = [(x, y) for k, (x, y, _, _) in self._cells.items() if self._hits[k] >= self.min_hits]
        if not seen:
            return np.zeros((0, 2))
        w = np.array(seen)
        c, s = math.cos(yaw), math.sin(yaw)
        offset = w - np.asarray(position, dtype=np.float64).reshape(2)
        return np.asarray(offset @ np.array([[c, -s], [s, c]]))

    def highest(self, position: ArrayLike, radius: float, below: float = math.inf) -> float:
        """The highest top [m above the floor] under ``below`` [m] of the counted cells within
        ``radius`` [m] of ``position`` (odometry frame, shape ``(2,)``); ``-inf`` where there is none."""
        px, py = (float(v) for v in np.asarray(position, dtype=np.float64).reshape(2))
        best = -math.inf
        for k, (x, y, top, _) in self._cells.items():
            if best < top < below and self._hits[k] >= self.min_hits and math.hypot(x - px, y - py) <= radius:
                best = top
        return best


__all__ = ["LowObstacleMemory", "level_body_points", "low_returns"]
