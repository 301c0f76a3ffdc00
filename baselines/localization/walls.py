"""Known-map planar localization against the walls of the floor plan (thesis sections 4.6 and 9.2).

With only a laser scanner for positioning, the coaxial helicopter knows its position relative to
the walls, not in NED (section 4.6, Fig. 4.28). :class:`WallLocator` fits lines to the levelled
scan points near known walls (:class:`KnownWall`) of the floor plan, tracks the heading against
walls at known directions ((9.1)-(9.3)) and takes the position from the distances to two
non-parallel walls, the local-wall frame of (4.65)-(4.69) written in NED; each scan gives a
:class:`WallFix`.

Pure numpy; takes no ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from baselines.geometry import fit_line, wrap_angle
from uav_envs.frames import FloatArray


@dataclass(frozen=True)
class KnownWall:
    """A straight wall face of the floor plan: ``n . p = offset`` on it, free space where ``n . p > offset``.

    Attributes:
        normal: Unit normal pointing into the free space, NED ``(x, y)``, shape ``(2,)``.
        offset: ``n . p`` on the face [m].
        start: One end point ``(x, y)`` [m].
        end: The other end point ``(x, y)`` [m].
    """

    normal: FloatArray
    offset: float
    start: FloatArray
    end: FloatArray

    @staticmethod
    def from_segment(a: ArrayLike, b: ArrayLike) -> KnownWall:
        """From a line of :meth:`uav_envs.maps.FloorPlan.wall_lines` (solid on the left, free on the right).

        Args:
            a: Start ``(x, y)`` [m].
            b: End ``(x, y)`` [m].
        """
        pa = np.asarray(a, dtype=np.float64)[:2]
        pb = np.asarray(b, dtype=np.float64)[:2]
        d = pb - pa
        length = float(np.hypot(d[0], d[1]))
        if length <= 0.0:
            raise ValueError("a wall segment needs two distinct end points")
        # The lines keep the solid on the left of d in the (x, y) plane, (-d_y, d_x); the free side
        # is the other one.
        n = np.array([d[1], -d[0]]) / length
        return KnownWall(n, float(n @ pa), pa, pb)

    def distance(self, p: ArrayLike) -> float:
        """Signed distance of a point from the face, positive on the free side [m]."""
        q = np.asarray(p, dtype=np.float64)[:2]
        return float(self.normal @ q - self.offset)


@dataclass
class WallFix:
    """The result of one :meth:`WallLocator.locate`.

    Attributes:
        position: Estimated NED ``(x, y)`` of the CG [m], or ``None`` if fewer than two
            non-parallel walls were seen.
        yaw: Heading from the wall directions [rad], or ``None`` if no wall was seen.
        distances: Measured distance to each known wall [m] (NaN where unseen), shape ``(m,)``.
        n_points: Inlier points per wall, shape ``(m,)``.
    """

    position: FloatArray | None
    yaw: float | None
    distances: FloatArray
    n_points: np.ndarray


class WallLocator:
    """Position and heading from laser lines fitted to known walls (local-wall frame, (4.65)-(4.69)).

    Each scan, the levelled points are turned by the predicted heading into NED directions and
    shifted by the predicted position; points within ``gate`` of a known wall face (and along
    it) are its inliers. A total-least-squares line through them gives the wall's normal angle
    in the heading frame, hence a heading correction (walls lie at known directions, as in
    (9.1)-(9.3)), and the perpendicular distance ``d``. With two walls of independent normals
    the position solves ``n_i . p = offset_i + d_i``.

    Args:
        walls: The walls to track.
        gate: Largest distance of an inlier from the predicted face [m].
        min_points: Fewest inliers for a wall to count.
        ambiguity: A point counts for a face only if every other face is this much farther [m].
        max_residual: Fits with a larger RMS residual are rejected [m].
    """

    def __init__(
        self,
        walls: Sequence[KnownWall],
        gate: float = 0.35,
        min_points: int = 8,
        ambiguity: float = 0.3,
        max_residual: float = 0.06,
    ) -> None:
        if len(walls) == 0:
            raise ValueError("WallLocator needs at least one wall")
        self.walls = list(walls)
        self.gate = float(gate)
        self.min_points = int(min_points)
        self.ambiguity = float(ambiguity)
        self.max_residual = float(max_residual)

    def locate(
        self, points_heading: ArrayLike, position_guess: ArrayLike, yaw_guess: float, iterations: int = 3
    ) -> WallFix:
        """Fit the known walls in one scan, re-associating the points with each new pose.

        Args:
            points_heading: Levelled scan points in the heading frame [m], shape ``(k, 2)``.
            position_guess: Predicted NED ``(x, y)`` [m].
            yaw_guess: Predicted heading [rad].
            iterations: Association passes (each starts from the previous pass's pose).

        Returns:
            The :class:`WallFix` of the last pass that saw a wall.
        """
        fix = self._locate_once(points_heading, position_guess, yaw_guess)
        for _ in range(iterations - 1):
            if fix.yaw is None:
                break
            guess = fix.position if fix.position is not None else position_guess
            nxt = self._locate_once(points_heading, guess, fix.yaw)
            if nxt.yaw is None:
                break
            fix = nxt
        return fix

    def _locate_once(self, points_heading: ArrayLike, position_guess: ArrayLike, yaw_guess: float) -> WallFix:
        """One association and fit pass.

        Args:
            points_heading: Levelled scan points in the heading frame [m], shape ``(k, 2)``.
            position_guess: Predicted NED ``(x, y)`` [m].
            yaw_guess: Predicted heading [rad].

        Returns:
            The :class:`WallFix`.
        """
        q = np.asarray(points_heading, dtype=np.float64)
        p0 = np.asarray(position_guess, dtype=np.float64)[:2]
        c, s = math.cos(yaw_guess), math.sin(yaw_guess)
        rot = np.array([[c, -s], [s, c]])  # heading frame -> NED, about down
        world = q @ rot.T + p0
        m = len(self.walls)
        dist = np.full(m, math.nan)
        counts = np.zeros(m, dtype=int)
        yaw_corrections: list[tuple[float, int]] = []
        rows: list[FloatArray] = []
        rhs: list[float] = []
        if len(world) == 0:
            return WallFix(None, None, dist, counts)
        # Signed distance of every point from every face; a point belongs to the nearest face only,
        # and not at all where two faces are about as near (the corner region is ambiguous).
        err = world @ np.array([w.normal for w in self.walls]).T - np.array([w.offset for w in self.walls])
        along_ok = np.zeros_like(err, dtype=bool)
        for i, wall in enumerate(self.walls):
            t_dir = wall.end - wall.start
            length = float(np.hypot(*t_dir))
            along = (world - wall.start) @ (t_dir / length)
            along_ok[:, i] = (along > -0.1) & (along < length + 0.1)
        abs_err = np.where(along_ok, np.abs(err), np.inf)
        nearest = np.argmin(abs_err, axis=1)
        best = abs_err[np.arange(len(world)), nearest]
        second = np.partition(abs_err, 1, axis=1)[:, 1] if m > 1 else np.full(len(world), np.inf)
        for i, wall in enumerate(self.walls):
            sel = (nearest == i) & (best < self.gate) & (second > best + self.ambiguity)
            counts[i] = int(sel.sum())
            if counts[i] < self.min_points:
                continue
            line = fit_line(q[sel])
            alpha, off = line.normal_angle, line.distance
            if line.rms > self.max_residual:
                continue
            # The wall's normal seen from the vehicle points from the CG to the wall, i.e. -n.
            expected = math.atan2(-float(wall.normal[1]), -float(wall.normal[0])) - yaw_guess
            dalpha = wrap_angle(alpha - expected)
            if abs(dalpha) > math.pi / 2:  # the fit chose the opposite normal (vehicle behind the face)
                continue
            yaw_corrections.append((-dalpha, counts[i]))
            dist[i] = off
            rows.append(wall.normal)
            rhs.append(wall.offset + off)
        yaw = None
        if yaw_corrections:
            w = np.array([n for _, n in yaw_corrections], dtype=np.float64)
            corr = float(np.sum(w * np.array([d for d, _ in yaw_corrections])) / np.sum(w))
            yaw = wrap_angle(yaw_guess + corr)
        position = None
        if len(rows) >= 2:
            a = np.array(rows)
            if np.linalg.matrix_rank(a, tol=0.3) >= 2:
                position = np.linalg.lstsq(a, np.array(rhs), rcond=None)[0]
        return WallFix(position, yaw, dist, counts)
