"""Which known face a scan segment can be: the first face hit along the segment's bearings.

A scan segment parallel to a wall matches every known face of that direction whose predicted
distance is near it: the wall, and the front of a cabinet standing against it. Both explain the
segment's distance ``r`` if the vehicle is where that face puts it (``n . p = offset + r`` along
the face's normal), but only one of them can be *seen* there: the laser returns the nearest
surface along each ray. :func:`first_hit_fraction` casts the segment's bearings from the position
a face implies and counts the rays whose nearest face is that face (or a piece on the same
line, a wall split by a door); the wall behind a cabinet is hidden along the cabinet's span, and
a cabinet front is not on the rays of a segment that lies on the open wall beside it. This is
the association of the known-map localization (section 9.2) with the map's occlusion.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from baselines.features.lines import LineSegment
from baselines.localization.wall_segments import SegmentLocatorConfig, SegmentWallLocator, WallCandidate
from baselines.localization.walls import KnownWall
from uav_envs.frames import FloatArray

#: Bearings cast per segment, evenly between its end points.
VISIBILITY_RAYS = 7


def same_line_groups(faces: Sequence[KnownWall], tolerance: float = 0.05) -> list[int]:
    """A group index per face: faces with the same normal and offsets within ``tolerance`` [m] share one."""
    groups: list[int] = []
    for i, f in enumerate(faces):
        g = i
        for j in range(i):
            o = faces[j]
            if float(f.normal @ o.normal) > 0.999 and abs(f.offset - o.offset) < tolerance:
                g = groups[j]
                break
        groups.append(g)
    return groups


def first_hits(faces: Sequence[KnownWall], origin: FloatArray, directions: FloatArray) -> FloatArray:
    """Index of the nearest face hit along each ray (``-1``: none).

    Args:
        faces: Face segments (``start``-``end``), seen from either side.
        origin: Ray origin ``(x, y)`` [m].
        directions: Ray directions, shape ``(m, 2)`` (need not be unit).

    Returns:
        Face indices, shape ``(m,)``.
    """
    if len(faces) == 0:
        raise ValueError("first_hits needs at least one face")
    a = np.array([f.start for f in faces], dtype=np.float64)  # (k, 2)
    e = np.array([f.end - f.start for f in faces], dtype=np.float64)  # (k, 2)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 2)  # (m, 2)
    w = a - np.asarray(origin, dtype=np.float64)[:2]  # (k, 2)
    # origin + t d = a + s e:  t = cross(w, e) / cross(d, e),  s = cross(w, d) / cross(d, e)
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]  # (m, k)
    t_num = w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]
    s_num = w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = t_num / den
        s = s_num / den
    ok = (np.abs(den) > 1e-12) & (t > 0.0) & (s >= 0.0) & (s <= 1.0)
    t = np.where(ok, t, np.inf)
    idx = np.argmin(t, axis=1)
    return np.where(np.isfinite(t[np.arange(len(d)), idx]), idx, -1)


def first_hit_fraction(
    faces: Sequence[KnownWall],
    groups: Sequence[int],
    face: int,
    position: FloatArray,
    rays: FloatArray,
    distance: float,
) -> float:
    """Fraction of a segment's rays whose nearest face is ``face`` (or one on its line).

    The rays are cast from where ``face`` puts the vehicle.

    Args:
        faces: All known faces (occluders and candidates).
        groups: :func:`same_line_groups` of ``faces``.
        face: Index of the candidate face.
        position: Predicted vehicle ``(x, y)`` [m]; it is moved along the face's normal to
            ``n . p = offset + distance``.
        rays: Directions of the segment's returns in NED, from the vehicle, shape ``(m, 2)``.
        distance: The segment's distance from the vehicle [m].

    Returns:
        The fraction in ``[0, 1]``.
    """
    f = faces[face]
    p = np.asarray(position, dtype=np.float64)[:2]
    p = p + f.normal * (f.offset + distance - float(f.normal @ p))
    hits = first_hits(faces, p, rays)
    g = np.asarray(groups)
    seen = (hits >= 0) & (g[np.maximum(hits, 0)] == groups[face])
    return float(np.mean(seen)) if len(hits) else 0.0


class VisibleSegmentLocator(SegmentWallLocator):
    """A segment locator whose segments go only to the faces they can be seen on.

    A :class:`~baselines.localization.wall_segments.SegmentWallLocator` with the visibility rule.

    A segment that matches parallel faces on different lines (a wall and a cabinet front
    against it) is kept on those with the largest :func:`first_hit_fraction` among them, the
    known faces being the occluders; a segment whose candidates are all on one line, or that is
    the first hit on none of them, is kept as the parent class gives it. The faces are the
    landmarks alone (the plan's faces parallel to the corner's walls): a face of another
    direction does not hide one.

    Args:
        walls: The known faces.
        config: Settings (default :class:`SegmentLocatorConfig`).
        rays: Bearings cast per segment.
    """

    def __init__(
        self,
        walls: Sequence[KnownWall],
        config: SegmentLocatorConfig | None = None,
        rays: int = VISIBILITY_RAYS,
    ) -> None:
        super().__init__(walls, config)
        if rays < 1:
            raise ValueError(f"VisibleSegmentLocator: rays must be at least 1, got {rays}")
        self.rays = int(rays)
        self.groups = same_line_groups(self.walls)
        # Faces with the same normal belong to one wall; only those compete for a segment.
        self.direction = same_line_groups(self.walls, tolerance=math.inf)

    def candidates(
        self,
        points_heading: ArrayLike,
        position_guess: ArrayLike,
        yaw_guess: float,
        gate: float | None = None,
        segments: list[LineSegment] | None = None,
    ) -> list[list[WallCandidate]]:
        """As :meth:`SegmentWallLocator.candidates`, each segment only on its visible faces."""
        segs = self.segments(points_heading) if segments is None else segments
        p0 = np.asarray(position_guess, dtype=np.float64)[:2]
        every = super().candidates(points_heading, p0, yaw_guess, gate, segs)
        lines = {(self.direction[k], self.groups[k]) for k, cl in enumerate(every) if cl}
        if len(lines) == len({d for d, _ in lines}):
            # No direction has candidates on two lines: no segment has a choice to make.
            return every
        c, s = math.cos(yaw_guess), math.sin(yaw_guess)
        rot = np.array([[c, -s], [s, c]])  # heading frame -> NED
        u = np.linspace(0.0, 1.0, self.rays)[:, None]
        out: list[list[WallCandidate]] = [[] for _ in self.walls]
        for seg in segs:
            per = super().candidates(points_heading, p0, yaw_guess, gate, [seg])
            found = [k for k, cl in enumerate(per) if cl]
            for d in {self.direction[k] for k in found}:
                mine = [k for k in found if self.direction[k] == d]
                keep = mine
                if len({self.groups[k] for k in mine}) > 1:
                    rays = ((1.0 - u) * seg.end_points[0] + u * seg.end_points[1]) @ rot.T
                    frac = {
                        k: first_hit_fraction(self.walls, self.groups, k, p0, rays, per[k][0].distance)
                        for k in mine
                    }
                    best = max(frac.values())
                    if best > 0.0:
                        keep = [k for k in mine if frac[k] >= best - 1e-9]
                for k in keep:
                    out[k].extend(per[k])
        for cands in out:
            cands.sort(key=lambda cd: -cd.distance)
        return out


__all__ = ["VISIBILITY_RAYS", "VisibleSegmentLocator", "first_hit_fraction", "first_hits", "same_line_groups"]
