"""Compiled per-beam loops of the corner estimator: levelled scan points and the known-wall fits.

The corner estimator (:class:`~baselines.estimation.wall_state.WallStateEstimator`) levels each
scan with the IMU's roll and pitch and fits the corner's known walls to it
(:class:`~baselines.localization.walls.WallLocator`, the local-wall frame of (4.65)-(4.69), three
association passes a scan). Written with numpy, one scan costs some forty array calls per pass
over ~1000 beams and two walls, and the per-call overhead (1-5 us a call), not the arithmetic,
dominated: about 1.6 ms a scan, more than the environment step it serves. The same algorithm
written as loops and compiled by numba costs tens of microseconds:

- :func:`level_points`: as :meth:`baselines.geometry.LaserGeometry.level_points` (the valid
  returns through the mount, (9.10)-(9.12), then turned level);
- :class:`CompiledWallLocator`: a :class:`~baselines.localization.walls.WallLocator` whose
  :meth:`~CompiledWallLocator.locate` runs all passes in one compiled call; each line fit is the
  total-least-squares fit of :func:`baselines.geometry.fit_line` with the 2 x 2 eigenproblem in
  closed form, and the position the least-squares solution of ``n_i . p = offset_i + d_i``
  written out for two unknowns.

The results equal the numpy implementations' to rounding (``tests/baselines/estimation``
compares them over simulated flights against the copies kept in
``tests/baselines/estimation/reference_estimation.py``). The first call of a process compiles
the loops, or loads them from numba's on-disk cache (``cache=True``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numba
import numpy as np
from numpy.typing import ArrayLike

from baselines.geometry import LaserGeometry
from baselines.localization.walls import KnownWall, WallFix, WallLocator
from uav_envs.frames import FloatArray, euler_to_rotation

_TWO_PI = 2.0 * math.pi


@numba.njit(cache=True)
def _level_kernel(
    ranges: np.ndarray,
    cos_a: np.ndarray,
    sin_a: np.ndarray,
    upper: float,
    mount_r: np.ndarray,
    mount_t: np.ndarray,
    level_r: np.ndarray,
) -> np.ndarray:  # pragma: no cover - compiled
    n = ranges.shape[0]
    keep = 0
    for i in range(n):
        r = ranges[i]
        if math.isfinite(r) and r > 0.0 and r < upper:
            keep += 1
    out = np.empty((keep, 2))
    j = 0
    for i in range(n):
        r = ranges[i]
        if not (math.isfinite(r) and r > 0.0 and r < upper):
            continue
        x = r * cos_a[i]
        y = r * sin_a[i]
        b0 = x * mount_r[0, 0] + y * mount_r[0, 1] + mount_t[0]
        b1 = x * mount_r[1, 0] + y * mount_r[1, 1] + mount_t[1]
        b2 = x * mount_r[2, 0] + y * mount_r[2, 1] + mount_t[2]
        out[j, 0] = b0 * level_r[0, 0] + b1 * level_r[0, 1] + b2 * level_r[0, 2]
        out[j, 1] = b0 * level_r[1, 0] + b1 * level_r[1, 1] + b2 * level_r[1, 2]
        j += 1
    return out


class ScanLeveller:
    """:meth:`LaserGeometry.level_points` of one laser, compiled, with the beams' cosines kept.

    Args:
        laser: The laser's beam angles, mount and range.
    """

    def __init__(self, laser: LaserGeometry) -> None:
        self.laser = laser
        angles = np.asarray(laser.angles, dtype=np.float64)
        self._cos = np.ascontiguousarray(np.cos(angles))
        self._sin = np.ascontiguousarray(np.sin(angles))
        self._upper = float(laser.max_range) * 0.999
        self._mount_r = np.ascontiguousarray(laser.mount_rotation, dtype=np.float64)
        self._mount_t = np.ascontiguousarray(laser.mount_position, dtype=np.float64)

    def level_points(self, ranges: ArrayLike, roll: float, pitch: float) -> FloatArray:
        """Valid returns in the heading frame, ``(x, y)`` relative to the CG [m], shape ``(k, 2)``.

        As :meth:`baselines.geometry.LaserGeometry.level_points`: returns at or below 0 (no
        return), at or beyond 0.999 of the maximum range and non-finite ones are dropped.

        Args:
            ranges: One scan [m], shape ``(n,)``.
            roll: Roll [rad].
            pitch: Pitch [rad].

        Raises:
            ValueError: If the scan does not have one range per beam.
        """
        r = np.ascontiguousarray(ranges, dtype=np.float64).reshape(-1)
        if r.shape != self._cos.shape:
            raise ValueError(f"scan has {r.size} beams, the laser geometry {self._cos.size}")
        level = euler_to_rotation(float(roll), float(pitch), 0.0)
        return np.asarray(
            _level_kernel(r, self._cos, self._sin, self._upper, self._mount_r, self._mount_t, level)
        )


def level_points(laser: LaserGeometry, ranges: ArrayLike, roll: float, pitch: float) -> FloatArray:
    """:meth:`baselines.geometry.LaserGeometry.level_points`, compiled (see :class:`ScanLeveller`)."""
    return ScanLeveller(laser).level_points(ranges, roll, pitch)


@numba.njit(cache=True)
def _wrap(a: float) -> float:  # pragma: no cover - compiled
    # math.remainder(a, 2 pi) of baselines.geometry.wrap_angle: exact within [-pi, pi], to
    # rounding outside.
    if -math.pi <= a <= math.pi:
        return a
    return a - float(round(a / _TWO_PI)) * _TWO_PI


@numba.njit(cache=True)
def _locate_once(
    q: np.ndarray,
    p0x: float,
    p0y: float,
    yaw: float,
    normals: np.ndarray,
    offsets: np.ndarray,
    starts: np.ndarray,
    units: np.ndarray,
    lengths: np.ndarray,
    gate: float,
    ambiguity: float,
    min_points: int,
    max_residual: float,
    dist: np.ndarray,
    counts: np.ndarray,
    pos: np.ndarray,
) -> tuple[int, float, int, int]:  # pragma: no cover - compiled
    """One pass of ``WallLocator._locate_once``: (yaw seen, yaw, position seen, error)."""
    k = q.shape[0]
    m = normals.shape[0]
    for i in range(m):
        dist[i] = np.nan
        counts[i] = 0
    if k == 0:
        return 0, 0.0, 0, 0
    c = math.cos(yaw)
    s = math.sin(yaw)
    owner = np.empty(k, dtype=np.int64)  # wall a point is an inlier of, -1 for none
    for j in range(k):
        wx = q[j, 0] * c + q[j, 1] * -s + p0x
        wy = q[j, 0] * s + q[j, 1] * c + p0y
        best = np.inf
        second = np.inf
        nearest = 0
        for i in range(m):
            ax = wx - starts[i, 0]
            ay = wy - starts[i, 1]
            along = ax * units[i, 0] + ay * units[i, 1]
            e = np.inf
            if along > -0.1 and along < lengths[i] + 0.1:
                e = abs(wx * normals[i, 0] + wy * normals[i, 1] - offsets[i])
            if e < best:
                second = best
                best = e
                nearest = i
            elif e < second:
                second = e
        owner[j] = -1
        if best < gate and second > best + ambiguity:
            owner[j] = nearest
    corr_num = 0.0
    corr_den = 0.0
    n_rows = 0
    ata00 = 0.0
    ata01 = 0.0
    ata11 = 0.0
    atb0 = 0.0
    atb1 = 0.0
    row0 = np.empty((m, 2))
    rhs0 = np.empty(m)
    for i in range(m):
        n_in = 0
        mx = 0.0
        my = 0.0
        for j in range(k):
            if owner[j] == i:
                n_in += 1
                mx += q[j, 0]
                my += q[j, 1]
        counts[i] = n_in
        if n_in < min_points:
            continue
        mx /= n_in
        my /= n_in
        sxx = 0.0
        sxy = 0.0
        syy = 0.0
        for j in range(k):
            if owner[j] == i:
                dx = q[j, 0] - mx
                dy = q[j, 1] - my
                sxx += dx * dx
                sxy += dx * dy
                syy += dy * dy
        sxx /= n_in
        sxy /= n_in
        syy /= n_in
        half = 0.5 * (sxx + syy)
        h = math.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy)
        lam1 = half + h
        lam0 = half - h
        if lam1 <= 1e-24:
            return 0, 0.0, 0, 1
        # Eigenvector of the smallest eigenvalue: the normal.
        v1x, v1y = sxy, lam0 - sxx
        v2x, v2y = lam0 - syy, sxy
        if v1x * v1x + v1y * v1y >= v2x * v2x + v2y * v2y:
            nx, ny = v1x, v1y
        else:
            nx, ny = v2x, v2y
        norm = math.sqrt(nx * nx + ny * ny)
        nx /= norm
        ny /= norm
        off = nx * mx + ny * my
        if off < 0.0:
            nx, ny, off = -nx, -ny, -off
        rms = math.sqrt(max(lam0, 0.0))
        if rms > max_residual:
            continue
        alpha = math.atan2(ny, nx)
        expected = math.atan2(-normals[i, 1], -normals[i, 0]) - yaw
        dalpha = _wrap(alpha - expected)
        if abs(dalpha) > math.pi / 2:
            continue
        corr_num += float(n_in) * -dalpha
        corr_den += float(n_in)
        dist[i] = off
        row0[n_rows, 0] = normals[i, 0]
        row0[n_rows, 1] = normals[i, 1]
        rhs0[n_rows] = offsets[i] + off
        n_rows += 1
    has_yaw = 0
    yaw_out = 0.0
    if corr_den > 0.0:
        has_yaw = 1
        yaw_out = _wrap(yaw + corr_num / corr_den)
    has_pos = 0
    if n_rows >= 2:
        for r in range(n_rows):
            ata00 += row0[r, 0] * row0[r, 0]
            ata01 += row0[r, 0] * row0[r, 1]
            ata11 += row0[r, 1] * row0[r, 1]
            atb0 += row0[r, 0] * rhs0[r]
            atb1 += row0[r, 1] * rhs0[r]
        # Rank 2 at tolerance 0.3: the smaller singular value of the rows above 0.3.
        half = 0.5 * (ata00 + ata11)
        h = math.sqrt(0.25 * (ata00 - ata11) ** 2 + ata01 * ata01)
        if math.sqrt(max(half - h, 0.0)) > 0.3:
            has_pos = 1
            if n_rows == 2:
                a00, a01, a10, a11 = row0[0, 0], row0[0, 1], row0[1, 0], row0[1, 1]
                det = a00 * a11 - a01 * a10
                pos[0] = (rhs0[0] * a11 - a01 * rhs0[1]) / det
                pos[1] = (a00 * rhs0[1] - a10 * rhs0[0]) / det
            else:
                det = ata00 * ata11 - ata01 * ata01
                pos[0] = (atb0 * ata11 - ata01 * atb1) / det
                pos[1] = (ata00 * atb1 - ata01 * atb0) / det
    return has_yaw, yaw_out, has_pos, 0


@numba.njit(cache=True)
def _locate_kernel(
    q: np.ndarray,
    gx: float,
    gy: float,
    yaw: float,
    normals: np.ndarray,
    offsets: np.ndarray,
    starts: np.ndarray,
    units: np.ndarray,
    lengths: np.ndarray,
    gate: float,
    ambiguity: float,
    min_points: int,
    max_residual: float,
    iterations: int,
    dist: np.ndarray,
    counts: np.ndarray,
    pos: np.ndarray,
) -> tuple[int, float, int, int]:  # pragma: no cover - compiled
    """``WallLocator.locate``: the passes, each from the previous pass's pose."""
    m = normals.shape[0]
    d2 = np.empty(m)
    c2 = np.empty(m, dtype=np.int64)
    p2 = np.empty(2)
    has_yaw, yaw_f, has_pos, err = _locate_once(
        q,
        gx,
        gy,
        yaw,
        normals,
        offsets,
        starts,
        units,
        lengths,
        gate,
        ambiguity,
        min_points,
        max_residual,
        dist,
        counts,
        pos,
    )
    if err:
        return 0, 0.0, 0, err
    for _ in range(iterations - 1):
        if not has_yaw:
            break
        sx, sy = (pos[0], pos[1]) if has_pos else (gx, gy)
        ny_, y2, np_, err = _locate_once(
            q,
            sx,
            sy,
            yaw_f,
            normals,
            offsets,
            starts,
            units,
            lengths,
            gate,
            ambiguity,
            min_points,
            max_residual,
            d2,
            c2,
            p2,
        )
        if err:
            return 0, 0.0, 0, err
        if not ny_:
            break
        has_yaw, yaw_f, has_pos = ny_, y2, np_
        dist[:] = d2
        counts[:] = c2
        pos[0] = p2[0]
        pos[1] = p2[1]
    return has_yaw, yaw_f, has_pos, 0


class CompiledWallLocator(WallLocator):
    """:class:`~baselines.localization.walls.WallLocator` with :meth:`locate` compiled.

    Same arguments, attributes and results (to rounding) as the numpy class; the walls are
    read into arrays once, so :attr:`walls` must not be changed after construction (the gates
    and thresholds may be).
    """

    def __init__(self, walls: Sequence[KnownWall], **kwargs: Any) -> None:
        super().__init__(walls, **kwargs)
        self._normals = np.ascontiguousarray([w.normal for w in self.walls], dtype=np.float64)
        self._offsets = np.array([w.offset for w in self.walls], dtype=np.float64)
        self._starts = np.ascontiguousarray([w.start for w in self.walls], dtype=np.float64)
        units, lengths = [], []
        for w in self.walls:
            t_dir = w.end - w.start
            length = float(np.hypot(*t_dir))
            units.append(t_dir / length)
            lengths.append(length)
        self._units = np.ascontiguousarray(units, dtype=np.float64)
        self._lengths = np.array(lengths, dtype=np.float64)

    def locate(
        self, points_heading: ArrayLike, position_guess: ArrayLike, yaw_guess: float, iterations: int = 3
    ) -> WallFix:
        """Fit the known walls in one scan, re-associating the points with each new pose.

        As :meth:`baselines.localization.walls.WallLocator.locate`.

        Raises:
            ValueError: If the inliers of a wall all coincide (as :func:`baselines.geometry.fit_line`).
        """
        q = np.ascontiguousarray(points_heading, dtype=np.float64).reshape(-1, 2)
        p0 = np.asarray(position_guess, dtype=np.float64)[:2]
        m = len(self.walls)
        dist = np.empty(m)
        counts = np.zeros(m, dtype=np.int64)
        pos = np.empty(2)
        has_yaw, yaw, has_pos, err = _locate_kernel(
            q,
            float(p0[0]),
            float(p0[1]),
            float(yaw_guess),
            self._normals,
            self._offsets,
            self._starts,
            self._units,
            self._lengths,
            self.gate,
            self.ambiguity,
            self.min_points,
            self.max_residual,
            int(iterations),
            dist,
            counts,
            pos,
        )
        if err:
            raise ValueError("fit_line: all points coincide, the line direction is undefined")
        return WallFix(pos if has_pos else None, float(yaw) if has_yaw else None, dist, counts)


__all__ = ["CompiledWallLocator", "ScanLeveller", "level_points"]
