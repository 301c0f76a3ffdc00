"""A 3-D occupancy voxel grid with log-odds updates (thesis section 9.3.2).

The map is a fixed 3-D array over a bounded volume, as section 9.3.2 argues for indoor flight:
a point ``p`` (NED [m]) falls in voxel ``floor((p - origin) / resolution)``, the constant
``origin`` being the offset that keeps the indices non-negative. The thesis suggests 5-15 cm
(:class:`VoxelGridConfig` enforces that range) and a probabilistic entry compared against a
threshold; here each voxel holds the log-odds of being occupied:

- the voxel of each return gets ``+l_hit``;
- every voxel the beam crosses before it gets ``l_miss`` (``< 0``), each at most once per scan,
  and not if it also holds a return of the same scan (hits win, as in OctoMap);
- values are clamped to ``[l_min, l_max]`` so that a changed scene can be relearnt.

The beam traversal is sampled: points at ``step = traversal_step * resolution`` along every ray
(from the origin to ``step`` short of the return), all rays at once. With ``traversal_step <=
0.5`` no voxel whose interior the ray crosses by more than half a voxel is missed; grazing a
corner may be. Rays that end outside the grid still clear the voxels inside it; returns outside
the grid are dropped.

:func:`boxes_to_voxels` rasterises upright (yaw-rotated) boxes into the same grid, and
:func:`surface_voxels` keeps the solid voxels that touch free space (26-neighbourhood), which
is what a laser can see: :func:`iou` of the map against those is the score used in the tests
and the docs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class VoxelGridConfig:
    """Extent, resolution and log-odds parameters of a :class:`VoxelGrid`.

    Attributes:
        origin: NED corner of voxel ``(0, 0, 0)`` (its smallest ``x``, ``y``, ``z``) [m].
        shape: Voxels along NED ``x``, ``y``, ``z``.
        resolution: Edge of a voxel [m], in ``[0.05, 0.15]`` (section 9.3.2).
        l_hit: Log-odds added to a voxel with a return, ``> 0``.
        l_miss: Log-odds added to a voxel a beam crosses, ``< 0``.
        l_min: Lower clamp, ``< 0``.
        l_max: Upper clamp, ``> 0``.
        threshold: A voxel is occupied when its log-odds exceed this.
        traversal_step: Sample spacing along a beam as a fraction of ``resolution``, in ``(0, 1]``.
    """

    origin: tuple[float, float, float]
    shape: tuple[int, int, int]
    resolution: float = 0.1
    l_hit: float = 0.85
    l_miss: float = -0.4
    l_min: float = -2.0
    l_max: float = 3.5
    threshold: float = 0.0
    traversal_step: float = 0.5

    def __post_init__(self) -> None:
        checks = {
            "origin": len(self.origin) == 3 and all(math.isfinite(v) for v in self.origin),
            "shape": len(self.shape) == 3 and all(int(v) == v and v >= 1 for v in self.shape),
            "resolution": 0.05 - 1e-12 <= self.resolution <= 0.15 + 1e-12,
            "l_hit": self.l_hit > 0.0,
            "l_miss": self.l_miss < 0.0,
            "l_min": self.l_min < 0.0,
            "l_max": self.l_max > 0.0,
            "threshold": self.l_min <= self.threshold < self.l_max,
            "traversal_step": 0.0 < self.traversal_step <= 1.0,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            values = ", ".join(f"{name}={getattr(self, name)!r}" for name in bad)
            raise ValueError(
                f"VoxelGridConfig: invalid {values} (resolution must be 0.05-0.15 m, section 9.3.2; "
                "l_hit > 0 > l_miss; l_min < 0 < l_max; l_min <= threshold < l_max; 0 < traversal_step <= 1)"
            )

    @classmethod
    def covering(
        cls, lower: ArrayLike, upper: ArrayLike, resolution: float = 0.1, align: float = 0.0, **kwargs: float
    ) -> VoxelGridConfig:
        """A grid covering the NED box ``[lower, upper]``.

        Args:
            lower: Smallest NED ``(x, y, z)`` to cover [m], shape ``(3,)``.
            upper: Largest NED ``(x, y, z)`` to cover [m], shape ``(3,)``.
            resolution: Voxel edge [m].
            align: Voxel faces lie at ``align + k * resolution``; ``align = resolution / 2``
                puts voxel centres on the multiples of ``resolution`` (so that surfaces at such
                coordinates fall inside one voxel, not on a face between two) [m].
            **kwargs: The other fields of :class:`VoxelGridConfig`.
        """
        lo = np.asarray(lower, dtype=np.float64)
        hi = np.asarray(upper, dtype=np.float64)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi > lo):
            raise ValueError(f"covering: need lower < upper, 3 numbers each, got {lower!r}, {upper!r}")
        start = align + np.floor((lo - align) / resolution) * resolution
        n = np.ceil((hi - start) / resolution - 1e-9).astype(int)
        return cls(
            tuple(float(v) for v in start),  # type: ignore[arg-type]
            tuple(int(v) for v in np.maximum(n, 1)),  # type: ignore[arg-type]
            resolution,
            **kwargs,
        )


class VoxelGrid:
    """Occupancy log-odds over a :class:`VoxelGridConfig` volume (section 9.3.2).

    Args:
        config: Extent, resolution and log-odds settings.

    Attributes:
        log_odds: Log-odds of each voxel, shape ``config.shape``, 0 = unknown.
        scans: Number of scans integrated.
    """

    def __init__(self, config: VoxelGridConfig) -> None:
        self.config = config
        self.origin: FloatArray = np.asarray(config.origin, dtype=np.float64)
        self.shape: tuple[int, int, int] = tuple(int(v) for v in config.shape)  # type: ignore[assignment]
        self.resolution = float(config.resolution)
        self.log_odds: NDArray[np.float32] = np.zeros(self.shape, dtype=np.float32)
        self.scans = 0
        self._mark = np.zeros(self.log_odds.size, dtype=bool)  # scratch, all False between updates

    # ---------------------------------------------------------------------------- indices
    def index_of(self, points: ArrayLike) -> tuple[IntArray, BoolArray]:
        """Voxel indices of NED points: ``floor((p - origin) / resolution)``.

        Args:
            points: NED [m], shape ``(n, 3)``.

        Returns:
            Indices ``(n, 3)`` and the mask of points inside the grid ``(n,)``.
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        idx = np.floor((p - self.origin) / self.resolution).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < np.asarray(self.shape)), axis=1)
        return idx, inside

    def centers(self, index: ArrayLike) -> FloatArray:
        """NED centres [m] of voxels, shape ``(n, 3)`` from indices ``(n, 3)``."""
        return self.origin + (np.asarray(index, dtype=np.float64).reshape(-1, 3) + 0.5) * self.resolution

    def _flat(self, idx: IntArray) -> IntArray:
        return np.ravel_multi_index((idx[:, 0], idx[:, 1], idx[:, 2]), self.shape)

    # ----------------------------------------------------------------------------- update
    def update(self, origin: ArrayLike, points: ArrayLike) -> None:
        """Integrate one scan: hits at ``points``, misses along the beams from ``origin``.

        Args:
            origin: Scanner origin NED [m], shape ``(3,)`` (eq. (9.16) and the mount offset).
            points: Returns NED [m], shape ``(n, 3)`` (:func:`~baselines.mapping.transforms.scan_to_world`).

        Raises:
            ValueError: For a wrong shape or non-finite values.
        """
        o = np.asarray(origin, dtype=np.float64)
        p = np.asarray(points, dtype=np.float64)
        if o.shape != (3,) or not np.all(np.isfinite(o)):
            raise ValueError(f"VoxelGrid.update: origin must be 3 finite numbers, got {origin!r}")
        if p.ndim != 2 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
            raise ValueError(f"VoxelGrid.update: points must be a finite (n, 3) array, got shape {p.shape}")
        cfg = self.config
        flat = self.log_odds.reshape(-1)
        hit_idx, hit_in = self.index_of(p)
        hits = self._flat(hit_idx[hit_in])
        misses = self._traverse(o, p)
        # Hits win over misses of the same scan; a voxel crossed by many beams is cleared once
        # (fancy-index ``+=`` applies once per distinct index).
        self._mark[hits] = True
        misses = misses[~self._mark[misses]]
        self._mark[hits] = False
        flat[misses] += np.float32(cfg.l_miss)
        flat[hits] += np.float32(cfg.l_hit)
        touched = np.concatenate([misses, hits])
        flat[touched] = np.clip(flat[touched], cfg.l_min, cfg.l_max)
        self.scans += 1

    def _traverse(self, origin: FloatArray, points: FloatArray) -> IntArray:
        """Flat indices (with repeats) of the voxels the beams cross before their returns.

        Samples are computed in voxel units in float32 (a few 1e-5 voxel of rounding at 30 m,
        which only moves samples that lie on a voxel face), one axis at a time.
        """
        if len(points) == 0:
            return np.zeros(0, dtype=np.int64)
        step = self.config.traversal_step  # in voxels
        d = (points - origin) / self.resolution  # beams in voxel units
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        n = np.maximum(np.floor((length - step) / step).astype(np.int64) + 1, 0)  # samples 0 .. length-step
        total = int(n.sum())
        if total == 0:
            return np.zeros(0, dtype=np.int64)
        inc = (d * (step / np.maximum(length, 1e-12))[:, None]).astype(np.float32)
        ray = np.repeat(np.arange(len(points), dtype=np.int32), n)
        first = np.repeat((np.cumsum(n) - n).astype(np.int32), n)
        k = (np.arange(total, dtype=np.int32) - first).astype(np.float32)
        g = ((origin - self.origin) / self.resolution).astype(np.float32)
        inside = np.ones(total, dtype=bool)
        cols = []
        for axis, size in enumerate(self.shape):
            v = inc[:, axis][ray]
            v *= k
            v += g[axis]
            iv = np.floor(v).astype(np.int32)
            inside &= iv.view(np.uint32) < size  # negative indices wrap to large unsigned ones
            cols.append(iv)
        _, ny, nz = self.shape
        flat = (cols[0].astype(np.int64) * ny + cols[1]) * nz + cols[2]
        return np.asarray(flat[inside])

    # ------------------------------------------------------------------------------ query
    def occupied(self) -> BoolArray:
        """Voxels whose log-odds exceed ``config.threshold``, shape ``config.shape``."""
        return np.asarray(self.log_odds > self.config.threshold)

    def free(self) -> BoolArray:
        """Voxels observed free (log-odds below ``-abs(config.threshold)`` and non-zero)."""
        return np.asarray(self.log_odds < min(0.0, -abs(self.config.threshold)))

    def occupied_points(self) -> FloatArray:
        """NED centres [m] of the occupied voxels, shape ``(k, 3)``."""
        return self.centers(np.argwhere(self.occupied()))

    def probability(self) -> NDArray[np.float32]:
        """Occupancy probability ``1 - 1 / (1 + exp(l))`` of each voxel, shape ``config.shape``."""
        return np.asarray(1.0 - 1.0 / (1.0 + np.exp(self.log_odds)), dtype=np.float32)


@dataclass(frozen=True)
class OrientedBox:
    """An upright box rotated about the vertical, in NED.

    Attributes:
        center: Horizontal centre ``(x, y)`` NED [m].
        length: Extent along ``yaw`` [m].
        width: Extent across ``yaw`` [m].
        yaw: Heading of the length axis from north towards east [rad].
        z_min: Smallest NED ``z`` (the top face; ``-height``) [m].
        z_max: Largest NED ``z`` (the bottom face) [m].
    """

    center: tuple[float, float]
    length: float
    width: float
    yaw: float
    z_min: float
    z_max: float

    def __post_init__(self) -> None:
        if not (self.length > 0.0 and self.width > 0.0 and self.z_max > self.z_min):
            raise ValueError(f"OrientedBox: need length, width > 0 and z_max > z_min, got {self!r}")


def boxes_to_voxels(boxes: list[OrientedBox], config: VoxelGridConfig, tolerance: float = 1e-6) -> BoolArray:
    """Voxels whose centre lies in any of the boxes (closed, grown by ``tolerance``).

    Args:
        boxes: The solids.
        config: The grid to rasterise into.
        tolerance: Growth of each box on every side [m], so that a face through voxel centres
            counts as inside.

    Returns:
        Boolean occupancy, shape ``config.shape``.
    """
    res = config.resolution
    axes = [config.origin[i] + (np.arange(config.shape[i]) + 0.5) * res for i in range(3)]
    out = np.zeros(config.shape, dtype=bool)
    for b in boxes:
        kz = (axes[2] >= b.z_min - tolerance) & (axes[2] <= b.z_max + tolerance)
        if not kz.any():
            continue
        c, s = math.cos(b.yaw), math.sin(b.yaw)
        dx = axes[0][:, None] - b.center[0]
        dy = axes[1][None, :] - b.center[1]
        along = c * dx + s * dy
        across = -s * dx + c * dy
        kxy = (np.abs(along) <= 0.5 * b.length + tolerance) & (np.abs(across) <= 0.5 * b.width + tolerance)
        out |= kxy[:, :, None] & kz[None, None, :]
    return out


def surface_voxels(solid: BoolArray) -> BoolArray:
    """Solid voxels with at least one free voxel among their 26 neighbours in the grid.

    These are the voxels that can hold a laser return: with faces through voxel centres, a
    voxel on an inside edge or corner of a room touches free space only diagonally, and a
    return near that edge still falls in it. The grid's border counts as solid.

    Args:
        solid: Boolean occupancy, 3-D.

    Returns:
        Boolean, same shape.
    """
    s = np.asarray(solid, dtype=bool)
    if s.ndim != 3:
        raise ValueError(f"surface_voxels: need a 3-D array, got shape {s.shape}")
    interior = ndimage.binary_erosion(s, structure=np.ones((3, 3, 3), dtype=bool), border_value=1)
    return np.asarray(s & ~interior)


def iou(a: BoolArray, b: BoolArray) -> float:
    """Intersection over union of two boolean voxel sets of the same shape (1 for two empty sets)."""
    x, y = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    if x.shape != y.shape:
        raise ValueError(f"iou: shapes differ, {x.shape} and {y.shape}")
    union = int(np.count_nonzero(x | y))
    return 1.0 if union == 0 else int(np.count_nonzero(x & y)) / union
