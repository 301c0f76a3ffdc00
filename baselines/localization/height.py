"""Height above the floor from the vertical laser (thesis section 9.2.2, eqs. (9.8)-(9.9)).

The second scanner is mounted with its scan plane vertical (in the body ``x``-``z`` plane for
the simulator's :meth:`~uav_envs.sensors.laser.LaserMount.vertical`), so one scan cuts the floor,
and whatever stands on it, along a line below the vehicle. The algorithm of Fig. 9.6:

1. Extract line features from the scan by split-and-merge
   (:func:`baselines.features.lines.extract_lines`).
2. Keep the lines that are level: the thesis compensates the line's normal angle by the pitch,
   ``delta_alpha = alpha + theta - pi / 2`` (9.8), for a scan plane that contains the body ``x``
   and ``z`` axes. Here the line direction is rotated by the full scanner -> body -> level
   rotation ``R(phi, theta, 0) R_b/s``, which is (9.8) for that mount and holds for any mount and
   both tilts; ``delta_alpha`` is the angle of that direction out of the level plane.
3. Of the level lines below the scanner, keep the furthest ones (those within
   ``furthest_band`` of the deepest) and take the longest of them as the floor; nearer level
   lines are table tops, chairs and window sills.
4. Re-fit that floor from all its points by least squares and return its depth below the CG.
   The thesis writes this as ``h = r cos(phi) - h~`` (9.9), with ``r`` the line's distance from
   the scanner and ``h~`` the scanner's offset from the CG; here every point is rotated into the
   level frame (``q = R(phi, theta, 0) (T_b/s + R_b/s p_s)``, CG at the origin, ``z`` down) and
   the height is the weighted mean of their ``q_z``: the least-squares level line through the
   points, which is (9.9) with the lever arm of the mount and the pitch included.

Frames: beam angles and the scanner frame are those of :mod:`uav_envs.sensors.laser` (a return
at ``(r cos a, r sin a, 0)``); the body is FRD and the level frame is the body frame rotated by
roll and pitch only (``z`` down along gravity). The result is the CG's height above the floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.features.lines import LineExtractionConfig, LineSegment, extract_lines, range_sigma
from baselines.mapping.transforms import euler_matrix

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class HeightConfig:
    """Settings of :class:`HeightEstimator`.

    Attributes:
        max_tilt: Largest ``|delta_alpha|`` of (9.8) for a level line [rad].
        min_depth: A level line must be at least this far below the CG [m] (the ceiling and
            anything above are not the floor).
        furthest_band: Level lines within this of the deepest one are "the furthest ones" of
            section 9.2.2, among which the longest is the floor [m].
        min_length: Shortest floor line [m].
        range_accuracy: Range noise as a fraction of the range (Table 3.2: 1 %).
        range_resolution: Range quantisation [m].
        attitude_sigma: Standard deviation of the IMU's roll and pitch [rad]. A tilt error moves
            a floor return by its horizontal distance from the CG times the error, so the fit
            weights each return by ``1 / (s_range^2 + (d_horizontal attitude_sigma)^2)`` and the
            height's sigma includes ``mean d_horizontal * attitude_sigma``.
        max_range: Readings at or beyond this are no return [m].
        lines: Line extraction settings (``max_range`` is taken from above).
    """

    max_tilt: float = math.radians(5.0)
    min_depth: float = 0.05
    furthest_band: float = 0.05
    min_length: float = 0.3
    range_accuracy: float = 0.01
    range_resolution: float = 0.001
    attitude_sigma: float = math.radians(0.5)
    max_range: float = math.inf
    lines: LineExtractionConfig = field(default_factory=LineExtractionConfig)

    def __post_init__(self) -> None:
        checks = {
            "max_tilt": 0.0 < self.max_tilt < math.pi / 4,
            "min_depth": self.min_depth >= 0.0,
            "furthest_band": self.furthest_band >= 0.0,
            "min_length": self.min_length >= 0.0,
            "range_accuracy": self.range_accuracy >= 0.0,
            "range_resolution": self.range_resolution > 0.0,
            "attitude_sigma": self.attitude_sigma >= 0.0,
            "max_range": self.max_range > 0.0,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            values = ", ".join(f"{name}={getattr(self, name)!r}" for name in bad)
            raise ValueError(f"HeightConfig: invalid {values}")


@dataclass(frozen=True)
class LevelLine:
    """A level line found in the scan.

    Attributes:
        depth: Mean depth of its returns below the CG in the level frame [m] (the height of the
            CG above it).
        length: Length [m].
        tilt: ``delta_alpha`` of (9.8): the line's angle out of the level plane [rad].
        line: The extracted line (scanner frame).
    """

    depth: float
    length: float
    tilt: float
    line: LineSegment


@dataclass(frozen=True)
class HeightEstimate:
    """Result of one scan.

    Attributes:
        height: Height of the CG above the floor [m] (NaN when not valid).
        sigma: Its standard deviation [m] (NaN when not valid).
        valid: Whether a floor line was found.
        n_points: Returns on the floor line.
        levels: Every level line below the CG, deepest first (the floor, when valid, is one of
            the first).
    """

    height: float
    sigma: float
    valid: bool
    n_points: int
    levels: tuple[LevelLine, ...]


class HeightEstimator:
    """Floor height from one vertical scan (section 9.2.2).

    Args:
        angles: Beam angles of the scanner [rad], shape ``(n,)``, increasing.
        mount_rotation: Scanner-to-body rotation ``R_b/s``, shape ``(3, 3)``.
        mount_position: Scanner origin in the body frame, FRD [m], shape ``(3,)`` (``T_b/s``).
        config: Settings.

    Raises:
        ValueError: For bad angles or mount.
    """

    def __init__(
        self,
        angles: ArrayLike,
        mount_rotation: ArrayLike,
        mount_position: ArrayLike,
        config: HeightConfig | None = None,
    ) -> None:
        a = np.asarray(angles, dtype=np.float64)
        if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)) or not np.all(np.diff(a) > 0.0):
            raise ValueError(
                f"HeightEstimator: angles must be a finite increasing 1-D array, got shape {a.shape}"
            )
        r = np.asarray(mount_rotation, dtype=np.float64)
        if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0.0:
            raise ValueError("HeightEstimator: mount_rotation must be a proper 3x3 rotation matrix")
        t = np.asarray(mount_position, dtype=np.float64)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise ValueError(
                f"HeightEstimator: mount_position must be 3 finite numbers, got {mount_position!r}"
            )
        self.angles = a
        self.r_bs = r
        self.t_bs = t
        self.config = config if config is not None else HeightConfig()
        self._line_cfg = _with_max_range(self.config.lines, self.config.max_range)
        self._dirs = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])

    def estimate(self, ranges: ArrayLike, roll: float, pitch: float) -> HeightEstimate:
        """Height from one scan and the IMU's roll and pitch.

        Args:
            ranges: Ranges [m], shape ``(n,)``; 0 (no return), non-finite or ``>= max_range``
                readings are ignored.
            roll: phi [rad].
            pitch: theta [rad].

        Returns:
            The estimate; ``valid`` is ``False`` when no level line lies below the CG.

        Raises:
            ValueError: For a scan of the wrong shape or a non-finite attitude.
        """
        cfg = self.config
        rho = np.asarray(ranges, dtype=np.float64)
        if rho.shape != self.angles.shape:
            raise ValueError(
                f"HeightEstimator.estimate: ranges must have shape {self.angles.shape}, got {rho.shape}"
            )
        if not (math.isfinite(roll) and math.isfinite(pitch)):
            raise ValueError(f"HeightEstimator.estimate: roll and pitch must be finite, got {roll}, {pitch}")
        sigma = range_sigma(np.where(np.isfinite(rho), rho, 0.0), cfg.range_accuracy, cfg.range_resolution)
        lines = extract_lines(rho, self.angles, sigma, self._line_cfg)
        m = euler_matrix(roll, pitch, 0.0) @ self.r_bs  # scanner -> level
        lever = euler_matrix(roll, pitch, 0.0) @ self.t_bs  # scanner origin in the level frame
        # Every return in the level frame, CG at the origin (no-return beams give the lever arm).
        q_all = (np.where(np.isfinite(rho), rho, 0.0)[:, None] * self._dirs) @ m.T + lever
        levels: list[LevelLine] = []
        for line in lines:
            d = m @ np.array([-math.sin(line.alpha), math.cos(line.alpha), 0.0])
            tilt = math.asin(min(1.0, abs(float(d[2]))))  # |delta_alpha| of (9.8)
            if tilt > cfg.max_tilt:
                continue
            # The mean depth of its returns (not of the line's foot point, which a line fitted
            # across two surfaces can put anywhere).
            depth = float(np.mean(q_all[line.indices, 2]))
            if depth < cfg.min_depth:
                continue
            levels.append(LevelLine(depth, line.length, tilt, line))
        levels.sort(key=lambda v: -v.depth)
        candidates = [v for v in levels if v.length >= cfg.min_length]
        if not candidates:
            return HeightEstimate(math.nan, math.nan, False, 0, tuple(levels))
        deepest = candidates[0].depth
        floor = max((v for v in candidates if v.depth >= deepest - cfg.furthest_band), key=lambda v: v.length)
        idx = floor.line.indices
        q = q_all[idx]
        # Per-point sigma of q_z: the range noise along the beam's vertical component and the
        # attitude error times the point's horizontal distance from the CG (far, grazing returns
        # are the least affected by range noise and the most by a tilt error).
        s_noise = sigma[idx] * np.abs(self._dirs[idx] @ m.T[:, 2])
        horizontal = np.hypot(q[:, 0], q[:, 1])
        w = 1.0 / np.maximum(s_noise**2 + (horizontal * cfg.attitude_sigma) ** 2, 1e-12)
        height = float(np.sum(w * q[:, 2]) / np.sum(w))
        # Noise averages out over the points; the attitude error is common to all of them.
        var_noise = float(np.sum(w**2 * s_noise**2)) / float(np.sum(w)) ** 2
        offset = float(np.sum(w * horizontal) / np.sum(w))
        var = var_noise + (offset * cfg.attitude_sigma) ** 2
        return HeightEstimate(height, math.sqrt(var), True, len(idx), tuple(levels))


def _with_max_range(cfg: LineExtractionConfig, max_range: float) -> LineExtractionConfig:
    if max_range >= cfg.max_range:
        return cfg
    from dataclasses import replace

    return replace(cfg, max_range=max_range)
